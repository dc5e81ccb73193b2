"""`steady`: the transient is waited out, the period detected, the CSV spans it."""

import json

import numpy as np
import pytest

from tools_helpers import ROOT, read_csv, tools


def test_period_two_response_at_50_N_per_mm_650_rpm(tmp_path):
    # The independent reference solver finds period 2 for this case (tests/reference/cases.json).
    ref = json.loads((ROOT / "tests" / "reference" / "cases.json").read_text())
    case = next(c for c in ref["cases"] if c["name"] == "long-lin-50-650rpm-period2")
    assert case["results"]["period"] == 2
    out = tmp_path / "steady"
    assert tools(["steady", "--load", "50", "--rpm", "650", "--out", str(out)]) == 0
    s = json.loads((out / "steady.json").read_text())
    assert s["period_mesh_cycles"] == 2
    d = read_csv(out / "steady.csv")
    m = 100  # samples per mesh period
    assert len(d["t (s)"]) == 2 * m + 1
    # The CSV spans one response period: two mesh periods of the pinion (360°/53 each).
    assert d["phi1 (deg)"][-1] == pytest.approx(2 * 360 / 53, rel=2e-3)
    assert d["t (s)"][-1] - d["t (s)"][0] == pytest.approx(2 * 60 / (53 * 650), rel=1e-7)  # 12 digits in the CSV
    v, ds = d["V_Sigma (1)"], d["dsigma (µm)"]
    # Periodic over two mesh cycles, not over one.
    assert abs(ds[-1] - ds[0]) < 1e-2 * np.ptp(ds)
    assert np.max(np.abs(ds[m:2 * m] - ds[:m])) > 0.05 * np.ptp(ds)
    assert s["V_Sigma_max"] == pytest.approx(v.max())
    # With one pair at a time at 50 N/mm the pair factors add up to V_Σ.
    total = d["V_F_1 (1)"] + d["V_F_2 (1)"] + d["V_F_3 (1)"]
    np.testing.assert_allclose(total, v, atol=1e-9 + 1e-9 * v.max())
    assert 0.3 < s["separated_fraction"] < 0.9
    # Realised stiffness: the mean of c_mesh over the period.
    assert s["c_realised_N_per_mm_um"] == pytest.approx(np.mean(d["c_mesh (N/(mm·µm))"][:-1]), rel=1e-9)


def test_period_one_at_high_load(tmp_path):
    out = tmp_path / "steady"
    assert tools(["steady", "--load", "500", "--rpm", "600", "--periods", "6", "--out", str(out)]) == 0
    s = json.loads((out / "steady.json").read_text())
    assert s["period_mesh_cycles"] == 1 and s["separated_fraction"] == 0
    d = read_csv(out / "steady.csv")
    assert len(d["t (s)"]) == 101
    # The mean of V_Σ over a mesh period of a steady state is 1 (the mean force is the load).
    assert np.mean(d["V_Sigma (1)"][:-1]) == pytest.approx(1.0, abs=2e-3)
