"""The packaged FMU against the independent reference runs of tests/reference (scipy DOP853
at rtol 1e-10 on the same mesh tables, made by tests/reference/make_reference.py)."""

import json
from pathlib import Path

import numpy as np
import pytest

from gearmesh.metrics import response_period

REF = Path(__file__).resolve().parents[1] / "reference"
CASES = json.loads((REF / "cases.json").read_text())["cases"]
# The classic mesh (contact on A..E only) by its own closed-form solver, classic_solver.py.
CLASSIC = json.loads((REF / "classic_cases.json").read_text())["cases"]


def _run_fmu(fmu, case):
    s, c = fmu.start(case["load_N_per_mm"], case["rpm"], params=case["params"], name=case["name"])
    ds0 = fmu.get(s, ["dsigma"])["dsigma"]
    t_m, m = case["mesh_period_s"], case["samples_per_period"]
    # Settle in steps of one mesh period: the trajectory does not depend on the step.
    for k in range(case["n_settle"]):
        s.doStep(k * t_m, t_m)
    t0 = case["n_settle"] * t_m
    d = fmu.run(s, t0 + case["n_rec"] * t_m, t_m / m, outputs=("F_mesh", "V_Sigma", "dsigma"), t0=t0)
    s.freeInstance()
    return ds0, d


# Relative agreement required on V_Σ,max and peak-to-peak Δσ: what the two solvers agree to
# on these converged states (tests/reference/README.md has the measured figures), with a
# margin of about three. A numerical change that moves a converged answer by more fails.
CLASSIC_TOL = 1e-5
# The reference runs on the mesh tables of `gearmesh static` (reference_solver.py).
TABLE_TOL = 1e-4


def _check_against(fmu, case, tol):
    """Runs the FMU on the case's grid and checks it against the stored reference: the static
    start to 1e-9, V_Σ,max and peak-to-peak Δσ to `tol`, the mean force to 1e-5, the same
    response period (which must be one: the reference is periodic); returns the run."""
    ref = case["results"]
    ds0, d = _run_fmu(fmu, case)
    assert abs(ds0 / case["dsigma_start"] - 1) < 1e-9
    assert ref["period"] > 0, "the reference run is not periodic"
    v_max = d["V_Sigma"].max()
    assert abs(v_max / ref["v_sigma_max"] - 1) < tol, (v_max, ref["v_sigma_max"])
    pp = np.ptp(d["dsigma"])
    assert abs(pp / ref["dsigma_pp"] - 1) < tol, (pp, ref["dsigma_pp"])
    mean_f = d["F_mesh"][:-1].mean()
    assert abs(mean_f / ref["mean_force"] - 1) < 1e-5, (mean_f, ref["mean_force"])
    assert response_period(d["dsigma"], case["samples_per_period"]) == ref["period"]
    return d


@pytest.mark.parametrize("case", CLASSIC, ids=[c["name"] for c in CLASSIC])
def test_classic_mesh_matches_its_closed_form_solver(fmu, case):
    """Strongly loaded states near the main resonance in which pairs enter abruptly at A and
    leave at E while the flanks lose contact and close again (issue 19)."""
    d = _check_against(fmu, case, CLASSIC_TOL)
    sep, ref_sep = np.mean(d["F_mesh"] == 0.0), case["results"]["separated_fraction"]
    assert abs(sep - ref_sep) <= 2.0 / len(d["F_mesh"]), (sep, ref_sep)


@pytest.mark.parametrize("case", CASES, ids=[c["name"] for c in CASES])
def test_steady_state_matches_the_reference(fmu, case):
    _check_against(fmu, case, TABLE_TOL)


def test_reference_cases_cover_the_operating_points():
    names = {c["name"] for c in CASES}
    assert len(CASES) >= 12
    for profile in ("ideal", "long"):
        for model in ("lin", "non"):
            for load in (50, 200, 700):
                assert any(n.startswith(f"{profile}-{model}-{load}-") for n in names)
    ns = [c["N"] for c in CASES]
    assert min(ns) < 0.4 and max(ns) > 1.2
    assert any(abs(n - 0.5) < 0.05 for n in ns) and any(abs(n - 1.0) < 0.05 for n in ns)
    assert any(c["results"]["min_force"] < 0 for c in CASES), "no case with back-flank impacts"


@pytest.mark.parametrize("params", [{}, {"C_a1": 0.0, "C_a2": 0.0}], ids=["long-relief", "ideal-corner"])
def test_quasi_static_limit(fmu, params):
    s, c = fmu.start(500.0, 5.0, params=params)
    d = fmu.run(s, 0.5, 1e-3, outputs=("V_Sigma", "V_Sigma_max"))
    s.freeInstance()
    k = np.searchsorted(d["time"], 0.05)  # after the start transient
    assert d["V_Sigma"][k:].max() <= 1.02
    assert d["V_Sigma_max"][k:].max() <= 1.02
    assert d["V_Sigma"][k:].min() > 0.98
