"""Every command on each of the three presets (small cases)."""

import json

import numpy as np
import pytest

from gearmesh import config
from tools_helpers import read_csv, tools


@pytest.mark.parametrize("preset", list(config.PRESETS))
def test_every_command_runs_on_the_preset(tmp_path, preset):
    p = config.PRESETS[preset]
    lo, hi = p.rpm_range
    common = ["--preset", preset]
    assert tools(["runup", *common, "--seconds", "0.5", "--bins", "60", "--out", str(tmp_path / "runup")]) == 0
    ru = json.loads((tmp_path / "runup" / "runup.json").read_text())
    d = read_csv(tmp_path / "runup" / "runup.csv")
    assert np.all(np.isfinite(d["V_Sigma_max (1)"])) and d["V_Sigma_max (1)"].min() >= 1.0
    assert lo <= d["n1 (rpm)"].min() < d["n1 (rpm)"].max() <= hi
    n_e1 = ru["n_E1_rpm"]
    assert lo < n_e1 < hi  # the preset's speed range holds its main resonance

    # Steady state well below the main resonance at the preset's load: period 1, mean V_Σ = 1.
    rpm = f"{0.4 * n_e1:.0f}"
    assert tools(["steady", *common, "--rpm", rpm, "--periods", "6", "--out", str(tmp_path / "steady")]) == 0
    st = json.loads((tmp_path / "steady" / "steady.json").read_text())
    assert st["period_mesh_cycles"] == 1
    v = read_csv(tmp_path / "steady" / "steady.csv")["V_Sigma (1)"]
    assert np.mean(v[:-1]) == pytest.approx(1.0, abs=5e-3)

    assert tools(["static", *common, "--load", "100,400", "--out", str(tmp_path / "static")]) == 0
    s = read_csv(tmp_path / "static" / "static.csv")
    assert np.all(s["eps_t (1)"] > 0.2) and np.all(s["c_gamma (N/(mm·µm))"] > 1)

    assert tools(["kv", *common, "--seconds", "0.5", "--out", str(tmp_path / "kv")]) == 0
    kv = json.loads((tmp_path / "kv" / "kv.json").read_text())
    # ISO's n_E1 (c_γα of ISO, the FMU's m_red) within 15 % of the model's (its own c_γ).
    assert kv["iso"]["n_E1_rpm"] == pytest.approx(kv["n_E1_model_rpm"], rel=0.15)
    assert 1.0 < kv["max_K_v_ISO"] < 4.0
