"""`runup`: the resonance curve in runup.csv, checked by its numbers."""

import json

import numpy as np
import pytest

from gearmesh import RPM
from tools_helpers import read_csv, tools


def test_ideal_profiles_at_high_load_peak_near_n_E1(fmu, tmp_path):
    # n_E1 of ideal profiles at 700 N/mm, from the FMU's calculated parameters (ω_s / z1).
    s, c = fmu.start(700.0, 0.0, params={"C_a1": 0.0, "C_a2": 0.0})
    s.freeInstance()
    n_e1 = c["n_E1"] / RPM
    out = tmp_path / "runup"
    assert tools(["runup", "--set", "C_a1=0um", "--set", "C_a2=0um", "--load", "700",
                  "--from", f"{0.6 * n_e1:.1f}", "--to", f"{1.3 * n_e1:.1f}", "--seconds", "1.5",
                  "--bins", "140", "--out", str(out)]) == 0
    d = read_csv(out / "runup.csv")
    n, ratio, v = d["n1 (rpm)"], d["N (1)"], d["V_Sigma_max (1)"]
    assert len(n) > 100 and n.min() > 0.6 * n_e1 and n.max() < 1.3 * n_e1
    np.testing.assert_allclose(ratio, n / n_e1, rtol=1e-9)  # N = n1 / n_E1
    i = int(np.argmax(v))
    # Near-linear response of ideal profiles under high load: the main resonance at N ≈ 1.
    assert abs(ratio[i] - 1.0) < 0.06, ratio[i]
    assert v[i] > 1.3 and v[i] > 1.2 * max(v[0], v[-1])
    summary = json.loads((out / "runup.json").read_text())
    assert summary["n_E1_rpm"] == pytest.approx(n_e1, rel=1e-12)
    assert summary["peak_rpm"] == pytest.approx(n[i], rel=1e-9)
    assert (out / "runup.png").stat().st_size > 10_000


def test_runup_marks_and_default_interval_follow_the_mesh_period(fmu, tmp_path):
    from gearmesh.commands import default_step

    # One output per mesh period at the top speed (2π / (z1 ω)), capped at 1 ms.
    assert default_step(fmu, {}, 3000.0) == pytest.approx(2 * np.pi / (53 * 3000 * RPM))
    assert default_step(fmu, {}, 100.0) == 1e-3
    assert default_step(fmu, {"z1": 28}, 20000.0) == pytest.approx(60 / (28 * 20000))
