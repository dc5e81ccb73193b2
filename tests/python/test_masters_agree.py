"""The masters of the coupled system GearMesh + LocoDrive agree (docs/COUPLING-MASTERS.md):
a seeded start of the train from standstill, 1 s of simulated time at the communication step
0.25 ms (coupling/OspSystemStructure.xml's base step, below LocoDrive's h_max), run by
OSP libcosim, by fmpy's SSP support, as an fmpy FMU container and by the fmpy master
(gearmesh.coupling).

Tolerances, and why:
- libcosim, the SSP run and the fmpy master's "jacobi" scheme exchange the same values in the
  same order (both FMUs step from the values at t_k, outputs read after the step, inputs held):
  they must agree to round-off, 1e-6 of each signal's largest value (the only difference is
  how the communication times are summed; measured 7e-9 between libcosim and SSP, 9e-9
  against the fmpy master's "jacobi"; its samples of LocoDrive's torques, which depend
  directly on the motion, are taken after the exchange and so differ by the feedthrough);
- the FMU container hands LocoDrive the new motion before it reads the torques (LocoDrive's
  T1, T2 depend directly on it), and the fmpy master's default scheme interpolates the
  torques: different first-order schemes, which agree with libcosim within the coupling
  error. That error is measured, not assumed: for a first-order scheme X_h - X = c h + O(h²),
  so |X_h - X_h/2| = c h/2 and the error at h is about 2|X_h - X_h/2|; two masters at the
  same h may differ by the sum of their errors, 2(e_A + e_B) with e = max_t |X_h - X_h/2|.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))

from gearmesh import coupling as masters  # noqa: E402

T_END = 1.0
STEP = 2.5e-4
SIGNALS = ["gm.w1", "gm.w2", "gm.F_mesh", "ld.T1", "ld.T2", "ld.v", "ld.w_m", "ld.E_motor"]
ROUND_OFF = 1e-6
#: Outputs with direct feedthrough: their samples depend on when a master reads them.
TORQUE_SAMPLES = ("ld.T1", "ld.T2")


@pytest.fixture(scope="module")
def case():
    """The coupled defaults with a seeded tractive-effort command between 0.6 and 1 (the
    train starts from standstill; the demand saturates the motor either way under speed
    control, so the seed draws the effort of a tractive-effort start)."""
    gm, ld = masters.coupled_defaults()
    rng = np.random.default_rng(20261213)
    ld = dict(ld, control=1, command=round(float(rng.uniform(0.6, 1.0)), 4))
    return gm, ld


_runs = {}


def run(name, case, step=STEP):
    """One master's run (cached over the tests of this module)."""
    key = (name, step)
    if key not in _runs:
        gm, ld = case
        if name.startswith("fmpy"):
            couple = pytest.importorskip("gearmesh.coupling")
            scheme = name.split(":", 1)[1]
            r = couple.run_fmpy(masters.GM_FMU, masters.LD_FMU, gm, ld, T_END, step, SIGNALS, scheme=scheme)
            # The common format, sampled at step, 2 step, ..., t_end like the others.
            t = step * np.arange(1, round(T_END / step) + 1)
            r = {"time": t, **{k: np.interp(t, r["time"], r[k]) for k in SIGNALS}}
        else:
            f = {"libcosim": masters.run_libcosim, "ssp": masters.run_ssp,
                 "container": masters.run_container}[name]
            r = f(masters.GM_FMU, masters.LD_FMU, gm, ld, T_END, step, SIGNALS)
        _runs[key] = r
    return _runs[key]


def scale(r, k):
    return float(np.max(np.abs(r[k])))


def diff(a, b, k):
    assert np.allclose(a["time"], b["time"], rtol=0, atol=1e-9)
    return float(np.max(np.abs(a[k] - b[k])))


def coupling_error(name, case, k):
    """e = max_t |X_h - X_h/2| at the common times."""
    coarse, fine = run(name, case), run(name, case, STEP / 2)
    return float(np.max(np.abs(coarse[k] - fine[k][1::2])))


def test_the_start_is_a_real_one(case):
    """The runs compared are not trivial: the train moves, the motor shaft carries about the
    commanded torque and swings (the start excites the shaft modes)."""
    r = run("libcosim", case)
    t_max = 15_000.0
    command = case[1]["command"]
    assert r["ld.v"][-1] > 0.1 and np.all(np.diff(r["ld.v"]) > -1e-6)
    late = r["time"] > 0.5
    assert abs(r["ld.T1"][late].mean() / (command * t_max) - 1) < 0.1
    assert scale(r, "ld.T1") > 1.3 * command * t_max


def test_libcosim_and_ssp_agree_to_round_off(case):
    a, b = run("libcosim", case), run("ssp", case)
    for k in SIGNALS:
        assert diff(a, b, k) <= ROUND_OFF * scale(a, k), (k, diff(a, b, k), scale(a, k))


def test_container_agrees_with_libcosim_within_the_coupling_error(case):
    a, b = run("libcosim", case), run("container", case)
    for k in SIGNALS:
        bound = 2 * (coupling_error("libcosim", case, k) + coupling_error("container", case, k))
        d = diff(a, b, k)
        # The schemes do differ (the check is not vacuous) ...
        assert d > ROUND_OFF * scale(a, k), k
        # ... and by no more than their coupling errors.
        assert d <= bound, (k, d, bound)


def test_fmpy_master_agrees(case):
    """The fmpy master of gearmesh.coupling: its "jacobi" scheme to round-off, its default
    scheme within the coupling error."""
    couple = pytest.importorskip("gearmesh.coupling")
    a = run("libcosim", case)
    j = run("fmpy:jacobi", case)
    for k in SIGNALS:
        if k in TORQUE_SAMPLES:
            # The same torques reach GearMesh, but the fmpy master samples T1, T2 after
            # handing LocoDrive the new motion (direct feedthrough), libcosim and the SSP
            # run before: the samples differ by the feedthrough, within the coupling error.
            bound = 2 * (coupling_error("libcosim", case, k) + coupling_error("fmpy:jacobi", case, k))
            assert diff(a, j, k) <= bound, (k, diff(a, j, k), bound)
        else:
            assert diff(a, j, k) <= ROUND_OFF * scale(a, k), (k, diff(a, j, k))
    name = f"fmpy:{couple.DEFAULT_SCHEME}"
    b = run(name, case)
    for k in SIGNALS:
        bound = 2 * (coupling_error("libcosim", case, k) + coupling_error(name, case, k))
        assert diff(a, b, k) <= bound, (k, diff(a, b, k), bound)


def test_a_moving_start_is_consistent_or_refused(case):
    """GearMesh starting at 50 rad/s: libcosim passes its initial motion to LocoDrive during
    initialization and the container sets it as LocoDrive's port start values, so the motor
    starts with the pinion (no twist, no torque spike); fmpy's SSP support cannot (it feeds 0
    into every input at its first step) and run_ssp refuses such a start by name."""
    gm, ld = case
    gm = dict(gm, w1_start=50.0)
    names = ["gm.w1", "ld.w_m", "ld.T1", "ld.v"]
    runs = [f(masters.GM_FMU, masters.LD_FMU, gm, ld, 0.02, STEP, names)
            for f in (masters.run_libcosim, masters.run_container)]
    for r in runs:
        assert abs(r["ld.w_m"][0] / r["gm.w1"][0] - 1) < 0.01
        assert abs(r["ld.v"][0] / (50.0 * 53 / 65 * 0.625) - 1) < 1e-3
        # A held pinion port would have wound the shaft by 50 rad/s x STEP (25 kN.m).
        assert abs(r["ld.T1"][0]) < 0.05 * 15_000.0
    with pytest.raises(masters.CouplingError, match="feeds 0 into every input"):
        masters.run_ssp(masters.GM_FMU, masters.LD_FMU, gm, ld, 0.02, STEP, names)


def test_enumeration_parameters_reach_gearmesh_under_every_master(case):
    """libcosim ignores Enumeration variables; run_libcosim sets them through an
    Integer-declared copy of the FMU, make_ssp as ssv:Integer, make_container as Integer
    parameters. With GearMesh's constant stiffness model instead of wb_linear, the mesh force
    changes, the same way under libcosim and SSP (round-off) and the container (same
    FMU settings: its run differs only by its scheme)."""
    gm, ld = case
    names = ["gm.F_mesh", "gm.c_mesh"]
    t_end = 0.1
    base = masters.run_libcosim(masters.GM_FMU, masters.LD_FMU, gm, ld, t_end, STEP, names)
    gm_c = dict(gm, stiffness_model="constant")
    runs = {f.__name__: f(masters.GM_FMU, masters.LD_FMU, gm_c, ld, t_end, STEP, names)
            for f in (masters.run_libcosim, masters.run_ssp, masters.run_container)}
    def typical_stiffness(r):
        """Median realised mesh stiffness while the flanks touch (0 when separated)."""
        c = r["gm.c_mesh"]
        return float(np.median(c[c > 0]))

    # The stiffness model reached the FMU: the realised mesh stiffness differs from wb_linear's.
    lc = runs["run_libcosim"]
    c_lc, c_base = typical_stiffness(lc), typical_stiffness(base)
    assert abs(c_lc / c_base - 1) > 0.02, (c_lc, c_base)  # measured 3.4 %
    for k in names:
        assert diff(lc, runs["run_ssp"], k) <= ROUND_OFF * scale(lc, k), k
    # The container's GearMesh runs the same model (its scheme moves the contact times only).
    assert abs(typical_stiffness(runs["run_container"]) / c_lc - 1) < 2e-3


def test_the_repository_osp_structure_runs_as_it_is():
    """coupling/OspSystemStructure.xml, unmodified (its FMU paths relative to it, its base
    step and initial values), loads in libcosim and gives what run_libcosim gives with the
    FMUs' defaults (the structure's initial values are the FMUs' defaults)."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver

    ex = CosimExecution.from_osp_config_file(str(masters.OSP_STRUCTURE))
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    ld_index = ex.slave_index_from_instance_name("ld")
    vr = {v.name.decode(): v.reference for v in ex.slave_variables(ld_index)}
    n = 200
    t1 = []
    for _ in range(n):
        assert ex.step()
        t1.append(obs.last_real_values(ld_index, [vr["T1"]])[0])
    del obs, ex
    r = masters.run_libcosim(masters.GM_FMU, masters.LD_FMU, {}, {}, n * STEP, STEP, ["ld.T1"])
    assert np.max(np.abs(np.array(t1) - r["ld.T1"])) <= ROUND_OFF * np.max(np.abs(t1))
    assert max(t1) > 0.5 * 15_000.0  # the motor has wound its shaft up
