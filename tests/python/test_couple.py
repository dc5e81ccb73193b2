"""GearMesh coupled to LocoDrive through the fmpy master (gearmesh.coupling.fmpy_master,
docs/COUPLING.md): steady running against the torque balance, the energy and power balances,
the communication-step study, a too-long step, and the `couple` command."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import warnings

import numpy as np
import pytest

from gearmesh import coupling as couple
from gearmesh.config import ParameterError, parse_assignment
from gearmesh.fmu import GearMeshFMU
from tools_helpers import FMU, ROOT, read_csv, tools

LD_FMU = ROOT / "dist" / "LocoDrive.fmu"

# The tests that do not look at V_Σ,max run at 1e-4 s, above the step recommended for it.
pytestmark = pytest.mark.filterwarnings("ignore:communication step .* mesh natural period")


@pytest.fixture(scope="module")
def units():
    """Both FMUs unpacked once for the module."""
    assert LD_FMU.is_file(), "dist/LocoDrive.fmu is missing: python3 package.py --no-run builds it"
    with GearMeshFMU(FMU) as gm, GearMeshFMU(LD_FMU) as ld:
        yield gm, ld


#: The steady case settles (LocoDrive's default PI on the light engine: closed-loop time
#: constant about 1.1 s) before this time, s; the means are taken from here to the end.
# The steady run: 20 s, averaged from 12 s on. The light engine at 12 N/mm rattles, and its
# means over the settled time scatter with the chaotic trajectory: over 8–10 s by up to 0.4 %
# from tol 1e-8 to 1e-12 (the speed controller has not quite settled either: 0.8 % at 5 s),
# over 12–20 s within 0.1 % (measured, issue 19).
T_SETTLED = 12.0
T_STEADY = 20.0


def steady_case(units):
    """The light engine of the study held at v_set = 20 m/s by LocoDrive's default speed
    controller, started at that speed with untwisted shafts."""
    gm_f, ld_f = units
    gm, ld = couple.startup_case()
    ld.update({"v_set": 20.0})
    lp = couple.parameters_of(ld_f, ld)
    gm["w1_start"] = couple.start_speed(20.0, lp)
    return gm, ld, couple.parameters_of(gm_f, gm), lp


@pytest.fixture(scope="module")
def steady(units):
    gm, ld, gp, lp = steady_case(units)
    r = couple.run_fmpy(units[0], units[1], gm, ld, T_STEADY, 1e-4)
    return r, gp, lp


def test_coupled_defaults_are_parameters_of_the_two_fmus(units):
    gm_f, ld_f = units
    for params, f in zip(couple.coupled_defaults(), units):
        for name in params:
            assert f.vars[name].causality == "parameter", name
    gm, ld = couple.coupled_defaults()
    s, c = gm_f.initialize(gm, (0.0, 0.0), None, "calc")
    s.freeInstance()
    # F_nom is the rated mesh force t_max / r_b1 of the FMU's own base radius.
    t_max = couple.parameters_of(ld_f, ld)["t_max"]
    assert gm["F_nom"] == pytest.approx(t_max / c["r_b1"], rel=1e-9)
    assert ld["control"] == couple.CONTROL_SPEED
    # LocoDrive's display units are accepted on the command line (couple --ld-set).
    assert parse_assignment("m_train=120t", ld_f.variables) == ("m_train", pytest.approx(120e3))
    assert parse_assignment("v_set=180km/h", ld_f.variables) == ("v_set", pytest.approx(50.0))


def test_drivetrain_modes_against_closed_forms(units):
    gp = {"J1": 12.10, "J2": 27.39, "z1": 53, "z2": 65}
    # The drivetrain by hand; the step-warning fraction is LocoDrive's own (its constants).
    published = couple.parameters_of(units[1], {})
    lp = {"j_m": 10.0, "k_ms": 2e6, "k_q": 1e6, "j_w": 500.0, "step_warn_fraction": published["step_warn_fraction"]}
    r = 53 / 65
    j_gear = 12.10 + 27.39 * r * r  # the rigid gear referred to the pinion
    # One shaft alone (the other 1e-9 as stiff): two inertias on a spring.
    w = couple.drivetrain_modes(gp, {**lp, "k_q": 1e-3})
    assert w[-1] == pytest.approx(math.sqrt(2e6 * (1 / 10.0 + 1 / j_gear)), rel=1e-6)
    w = couple.drivetrain_modes(gp, {**lp, "k_ms": 1e-3})
    assert w[-1] == pytest.approx(math.sqrt(1e6 * r * r * (1 / j_gear + 1 / (500.0 * r * r))), rel=1e-6)
    # Both: the product of the squared frequencies is det K / det J of the free chain.
    w = couple.drivetrain_modes(gp, lp)
    k1, k2 = 2e6, 1e6 * r * r
    j = [10.0, j_gear, 500.0 * r * r]
    assert (w[0] * w[1]) ** 2 == pytest.approx(k1 * k2 * sum(j) / (j[0] * j[1] * j[2]), rel=1e-9)
    info = couple.check_step(1e-3, gp, lp)
    assert info["message"] and "use step <=" in info["message"]
    assert not couple.check_step(1e-4, gp, lp)["message"]


def test_resonance_marks_are_n_e1_at_the_run_s_force_over_k(units):
    gm, _ = couple.startup_case()
    n1 = np.linspace(10.0, 150.0, 50)  # rad/s
    force = np.full_like(n1, 40e3)
    marks = couple.resonance_marks(units[0], gm, n1, force)
    n_e1 = couple.n_e1_at(units[0], gm, 40e3)
    assert [m["k"] for m in marks] == [k for k in (1, 2, 3, 4) if n1[0] <= n_e1 / k <= n1[-1]]
    for m in marks:
        assert m["n1_rad_s"] == pytest.approx(n_e1 / m["k"], rel=1e-9)
    # With tip relief n_E1 grows with the load: a force rising with speed moves the mark up.
    rising = couple.resonance_marks(units[0], gm, n1, np.linspace(20e3, 50e3, 50), orders=(1,))
    assert rising and couple.n_e1_at(units[0], gm, 20e3) < rising[0]["n1_rad_s"] < couple.n_e1_at(units[0], gm, 50e3)


def test_steady_running_settles_to_the_torque_balance(steady):
    r, gp, lp = steady
    # Started consistently at speed: the train at the wheel's rolling speed, the pinion at w1_start.
    assert r["ld.v"][0] == pytest.approx(20.0, rel=1e-9)
    assert r["gm.w2"][0] * lp["r_w"] == pytest.approx(20.0, rel=1e-9)
    assert r["gm.w1"][0] == pytest.approx(gp["w1_start"], rel=1e-12)
    t0 = T_SETTLED
    v = couple.mean_over(r, "ld.v", t0)
    assert v == pytest.approx(lp["v_set"], abs=1e-3)
    # Speeds in the gear ratio: over whole seconds the mesh's travel error does not drift.
    ratio = couple.mean_over(r, "gm.w1", t0) / couple.mean_over(r, "gm.w2", t0)
    assert ratio == pytest.approx(gp["z2"] / gp["z1"], rel=1e-5)
    # The torque balance: the creep force carries this axle's share of the running
    # resistance, T2 = R(v) r_w / n, T1 = T2 z1/z2, F_mean = T1/r_b1 = T2/r_b2.
    r_b1 = 0.5 * gp["z1"] * gp["m_n"] * math.cos(gp["alpha_n"])
    r_b2 = 0.5 * gp["z2"] * gp["m_n"] * math.cos(gp["alpha_n"])
    t2_pred = couple.davis_force(v, lp) / lp["n_axles"] * lp["r_w"]
    t1_pred = t2_pred * gp["z1"] / gp["z2"]
    f_pred = t2_pred / r_b2
    t1 = couple.mean_over(r, "ld.T1", t0)
    t2 = couple.mean_over(r, "ld.T2", t0)
    assert t2 == pytest.approx(t2_pred, rel=2e-3)
    assert t1 == pytest.approx(t1_pred, rel=2e-3)
    assert t1 / r_b1 == pytest.approx(t2 / r_b2, rel=1e-3)
    # The mesh force: its mean over the settled time (sampled at the communication points)
    # and GearMesh's own F_mean (the mean normal force of each mesh cycle) within 0.2 %, though
    # at 12 N/mm with 50 µm of tip relief the flanks separate most of the time (the mesh
    # rattles).
    assert couple.mean_over(r, "gm.F_mesh", t0) == pytest.approx(f_pred, rel=2e-3)
    assert couple.mean_over(r, "gm.F_mean", t0) == pytest.approx(f_pred, rel=2e-3)
    assert couple.mean_over(r, "ld.T_m", t0) == pytest.approx(t1, rel=1e-3)


def test_steady_power_balance_closes(steady):
    # Motor power = resistance power + creep loss + what the dampers and the mesh take,
    # all from the physics laws at the recorded state, over the settled second.
    r, gp, lp = steady
    t = r["time"]
    sel = t >= T_SETTLED
    p_motor = np.mean(r["ld.T_m"][sel] * r["ld.w_m"][sel])
    v = r["ld.v"][sel]
    p_resist = np.mean([couple.davis_force(x, lp) / lp["n_axles"] * x for x in v])
    p_creep = np.mean(r["ld.F_x"][sel] * (r["ld.w_w"][sel] * lp["r_w"] - v))
    assert p_motor > 0
    assert p_motor == pytest.approx(p_resist + p_creep, rel=1e-2)
    # and the energy ledger over that second says the same.
    eb = couple.energy_balance(r, gp)
    i0, i1 = int(np.argmax(sel)), len(t) - 1
    d = {k: v[i1] - v[i0] for k, v in eb.items()}
    assert d["E_resist"] + d["E_creep"] + d["E_damp"] + d["E_mesh"] == pytest.approx(d["E_motor"], rel=1e-2)


def test_energy_balance_closes_from_standstill(units):
    gm, ld = couple.startup_case()
    r = couple.run_fmpy(units[0], units[1], gm, ld, 2.0, 1e-4)
    gp = couple.parameters_of(units[0], gm)
    eb = couple.energy_balance(r, gp)
    e = eb["E_motor"][-1]
    assert e > 5e4  # the motor at full torque for 2 s
    for k in ("E_kin_ld", "E_kin_gears", "E_damp", "E_creep", "E_resist"):
        assert eb[k][-1] > 0, k
    assert abs(eb["residual"][-1]) < 1e-2 * e
    assert np.max(np.abs(eb["residual"])) < 1e-2 * np.max(eb["E_motor"]) + 1.0
    # The mesh takes energy (strain, damping), it does not make it.
    assert eb["E_mesh"][-1] > -1e-3 * e
    # The train gets going: from standstill, speeds in the ratio on average.
    assert r["ld.v"][-1] > 1.0
    assert r["gm.w1"][-1] / r["gm.w2"][-1] == pytest.approx(gp["z2"] / gp["z1"], rel=1e-2)


def test_coupling_error_falls_as_the_step_shrinks(units):
    st = couple.step_study(units[0], units[1], steps=(5e-4, 2e-4, 1e-4), schemes=("interpolate", "hold-new"),
                           t_end=0.2, h_ref=2e-5)
    rows = {(r["scheme"], r["step_s"]): r for r in st["rows"]}
    for scheme in ("interpolate", "hold-new"):
        e = [rows[(scheme, h)]["T1_rel"] for h in (5e-4, 2e-4, 1e-4)]
        p = [rows[(scheme, h)]["phi1_um"] for h in (5e-4, 2e-4, 1e-4)]
        assert e[0] > e[1] > e[2], (scheme, e)
        assert p[0] > p[1] > p[2], (scheme, p)
    # The recommended step (1e-4 s, interpolated torques): shaft torque within 0.2 % of the
    # fine run, energy residual below 1e-4 of the motor work.
    best = rows[("interpolate", 1e-4)]
    assert best["T1_rel"] < 2e-3
    assert abs(best["energy_rel"]) < 1e-4
    # The input derivatives help: interpolated torques beat held ones at the same step.
    for h in (5e-4, 2e-4, 1e-4):
        assert rows[("interpolate", h)]["T1_rel"] < 0.5 * rows[("hold-new", h)]["T1_rel"]


def test_a_step_too_long_for_the_shafts_warns_and_the_blow_up_is_a_clear_error(units):
    gm, ld = couple.step_case(40.0)
    lp = couple.parameters_of(units[1], ld)
    gm["w1_start"] = couple.start_speed(40.0, lp)
    with pytest.warns(couple.CouplingStepWarning, match="too long for the drivetrain"):
        with pytest.raises(couple.CouplingError, match="blew up at t = .* s") as e:
            couple.run_fmpy(units[0], units[1], gm, ld, 1.0, 5e-3, scheme="jacobi")
    assert "communication step 0.005 s" in str(e.value) and "use a step of at most" in str(e.value)
    # A fine step draws no warning.
    with warnings.catch_warnings():
        warnings.simplefilter("error", couple.CouplingStepWarning)
        couple.run_fmpy(units[0], units[1], gm, ld, 0.01, 1e-4)


def test_bad_master_arguments_are_refused(units):
    gm, ld = couple.coupled_defaults()
    with pytest.raises(ParameterError, match="scheme"):
        couple.run_fmpy(units[0], units[1], gm, ld, 0.01, 1e-4, scheme="implicit")
    with pytest.raises(ParameterError, match="whole number of steps"):
        couple.run_fmpy(units[0], units[1], gm, ld, 0.01, 3e-4)
    with pytest.raises(ParameterError, match="gm.nonsense"):
        couple.run_fmpy(units[0], units[1], gm, ld, 0.01, 1e-4, outputs=["gm.nonsense"])
    with pytest.raises(couple.CouplingError, match="LocoDrive"):
        couple.run_fmpy(units[0], units[1], gm, {**ld, "j_m": -1.0}, 0.01, 1e-4)


def test_couple_command_writes_csv_png_json(tmp_path):
    out = tmp_path / "couple"
    rc = tools(["couple", "--seconds", "0.4", "--step", "2e-4", "--out", str(out), "--ld-fmu", str(LD_FMU)])
    assert rc == 0
    for f in ("couple.png", "couple_speed.csv", "couple_time.csv", "couple.json"):
        assert (out / f).stat().st_size > 0, f
    sp = read_csv(out / "couple_speed.csv")
    assert {"n1 (rpm)", "V_Sigma_max relief (1)", "V_Sigma_max ideal (1)"} <= set(sp)
    tm = read_csv(out / "couple_time.csv")
    assert tm["t (s)"][-1] == pytest.approx(0.35) and np.all(np.diff(tm["v (km/h)"]) > 0)
    j = json.loads((out / "couple.json").read_text())
    assert j["step_s"] == 2e-4 and j["seconds"] == pytest.approx(0.4)
    assert set(j["peaks"]) == {"relief", "ideal"} and j["ld_params"]["control"] == couple.CONTROL_SPEED


def test_couple_command_refuses_bad_arguments(tmp_path, capsys):
    assert tools(["couple", "--ld-set", "nonsense=1", "--ld-fmu", str(LD_FMU), "--out", str(tmp_path)]) == 2
    assert "nonsense" in capsys.readouterr().err
    assert tools(["couple", "--ld-fmu", str(tmp_path / "missing.fmu"), "--out", str(tmp_path)]) == 2
    assert "missing" in capsys.readouterr().err
    assert tools(["couple", "--scheme", "implicit", "--ld-fmu", str(LD_FMU), "--out", str(tmp_path)]) == 2
    r = subprocess.run([sys.executable, "-m", "gearmesh", "couple", "--help"], capture_output=True, text=True,
                       cwd=ROOT, env={"PYTHONPATH": str(ROOT / "python"), "PATH": ""})
    assert r.returncode == 0 and "--ld-set" in r.stdout


@pytest.mark.parametrize(
    "doc, heading",
    [("docs/COUPLING.md", "## A minimal master loop"), ("README.md", "**A minimal master loop**")],
)
def test_the_minimal_master_loop_of_docs_coupling_runs(doc, heading):
    # The loop of docs/COUPLING.md and of the README, run for 0.05 s instead of 10 s: it must
    # start the train.
    text = (ROOT / doc).read_text()
    code = text.split(heading)[1].split("```python\n")[1].split("```")[0]
    assert "t_end, u = 0.0, 5e-5, 10.0" in code
    code = code.replace("t_end, u = 0.0, 5e-5, 10.0", "t_end, u = 0.0, 5e-5, 0.05")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    v = float(r.stdout.split("v =")[1].split("m/s")[0])
    assert 0.0 < v < 0.1  # 50 ms of full motor torque on the 600 t train
