"""`static`: the static analyses by load, checked against closed forms."""

import json
import math

import numpy as np
import pytest

from tools_helpers import read_csv, tools


@pytest.mark.parametrize("preset, z, m", [("locomotive", (53, 65), 12.0), ("nasa", (28, 28), 3.175)])
def test_ideal_profiles_without_corner_contact_have_eps_t_equal_to_eps_alpha(tmp_path, preset, z, m):
    out = tmp_path / "static"
    assert tools(["static", "--preset", preset, "--set", "C_a1=0um", "--set", "C_a2=0um",
                  "--set", "corner_contact=false", "--load", "50,300,900", "--out", str(out)]) == 0
    d = read_csv(out / "static.csv")
    np.testing.assert_array_equal(d["load (N/mm)"], [50, 300, 900])
    # ε_α of standard gears in closed form (ISO 21771), mm.
    a = math.radians(20)
    r1, r2 = z[0] * m / 2, z[1] * m / 2
    g_a = (math.sqrt((r1 + m) ** 2 - (r1 * math.cos(a)) ** 2) + math.sqrt((r2 + m) ** 2 - (r2 * math.cos(a)) ** 2)
           - (r1 + r2) * math.sin(a))
    eps_alpha = g_a / (math.pi * m * math.cos(a))
    # Ideal profiles touch along the whole path A..E at any load: ε_t = ε_α.
    np.testing.assert_allclose(d["eps_t (1)"], eps_alpha, rtol=1e-6)
    rep = json.loads((out / "static.json").read_text())
    assert rep["eps_alpha"] == pytest.approx(eps_alpha, rel=1e-9)
    # Linear pair law (wb_linear): the static transmission error grows with the load.
    assert np.all(np.diff(d["ste_mean (µm)"]) > 0)
    for name in ("static.png", "static_tables/contact_function.csv", "static_tables/stiffness_300.csv"):
        assert (out / name).stat().st_size > 1000


def test_relief_lowers_the_contact_ratio_at_low_load(tmp_path):
    out = tmp_path / "static"
    assert tools(["static", "--load", "50,700", "--out", str(out)]) == 0
    d = read_csv(out / "static.csv")
    eps_t = d["eps_t (1)"]
    # Long relief 50 µm: at 50 N/mm mostly one pair at a time (ε_t < 1), at 700 near ε_α.
    assert eps_t[0] < 1.0 < eps_t[1]
    assert d["c_gamma (N/(mm·µm))"][0] < d["c_gamma (N/(mm·µm))"][1]
    assert d["C1/C0 (1)"][0] > d["C1/C0 (1)"][1]  # the excitation falls with the load
