"""The identification study (gearmesh.ident, docs/IDENTIFICATION.md): its cost function and a
seeded short form of the staged search on the packaged FMU."""

import csv
import json
import math

import pytest

from gearmesh import ident
from tools_helpers import ROOT

FMU = ROOT / "dist" / "GearMesh.fmu"


def _paper_like(model, scale=1.0, periods=None):
    ref = ident.PAPER[model]
    steady = {}
    for rpm in ref["speeds"]:
        want = ref["periods"].get(rpm, 1)
        p = (periods or {}).get(rpm, want if want > 0 else 1)
        steady[rpm] = {"period": p, "c_tan": ref["table1"].get(rpm, 10.0) * scale,
                       "c_sec": ref["table1"].get(rpm, 10.0) * scale * 0.5}
    return steady


def test_cost_is_zero_for_the_paper_and_counts_each_miss():
    c = ident.cost("WBlin", _paper_like("WBlin"), "tan", optimum=700.0)
    assert c["J"] == 0.0 and c["reproduced"] and c["table1_ok"] and c["periods_ok"]
    # 15 % too stiff everywhere: S = 1 by construction, still within the tolerance.
    c = ident.cost("WBlin", _paper_like("WBlin", 1.15), "tan")
    assert c["S"] == pytest.approx(1.0) and c["table1_ok"]
    c = ident.cost("WBlin", _paper_like("WBlin", 1.2), "tan")
    assert c["S"] > 1.0 and not c["table1_ok"] and not c["reproduced"]
    # Period 1 at 180 and 320 rpm (what the assumed set gives) and no period at 900: three misses.
    c = ident.cost("WBlin", _paper_like("WBlin", periods={180: 1, 320: 1, 900: 0}), "tan")
    assert c["P"] == 3.0 and c["periods_missed"] == [180, 320, 900] and not c["reproduced"]
    # The secant stiffness is half of the paper's here: ln 2 / ln 1.15 squared.
    c = ident.cost("WBlin", _paper_like("WBlin"), "sec")
    assert c["S"] == pytest.approx((math.log(0.5) / math.log(1.15)) ** 2)
    # WBHKp: the optimum within ±100 N/mm of 500 counts, 650 does not.
    assert ident.cost("WBHKp", _paper_like("WBHKp"), "tan", optimum=590.0)["reproduced"]
    assert not ident.cost("WBHKp", _paper_like("WBHKp"), "tan", optimum=650.0)["reproduced"]
    assert ident.cost("WBHKp", _paper_like("WBHKp"), "tan", optimum=650.0)["O"] == pytest.approx(2.25)


def test_optimum_load_from_the_mean_dynamic_factor():
    loads = [300, 400, 500, 600, 700]
    v = [(x - 540.0) ** 2 / 1e4 + 1.0 for x in loads]  # a parabola with its minimum at 540 N/mm
    assert ident.optimum_load(loads, v) == pytest.approx(540.0)
    assert ident.optimum_load(loads, [1.0, 2.0, 3.0, 4.0, 5.0]) == 300  # minimum at the edge: no extrapolation


def test_relief_start_diameter_gives_three_quarters_of_the_long_relief():
    d1, d2 = ident.D_CA
    # Tip diameters 660 and 804 mm; the start lies below the tip and above the single contact point.
    assert 640e-3 < d1 < 660e-3 and 780e-3 < d2 < 804e-3
    assert ident.to_params({"model": "WBlin", "C_a_um": 40, "zeta": 0.05, "start": "diameter"})["d_Ca1"] == d1
    p = ident.to_params({"model": "WBHKp", "C_a_um": 40, "zeta": 0.05, "j_bn_mm": None, "rim": "solid"})
    assert p["j_bn"] >= 0.01 and p["b_s"] == 0.0 and p["stiffness_model"] == "wb_nonlinear"


@pytest.mark.skipif(not FMU.is_file(), reason="dist/GearMesh.fmu not built")
def test_quick_study_relief_amount_decides_the_period(tmp_path):
    """The seeded short form (`gearmesh-tools ident --quick`, serial): WBlin, long relief,
    ζ = 0.05, C_a 10/30/50 µm at the paper's speeds, a refinement of ζ and j_bn around the
    best, the optimum over 500..700 N/mm and one always-damped case."""
    s = ident.study(tmp_path, FMU, serial=True, quick=True, progress=False, log=lambda _m: None)
    for name in ("screening.csv", "refinement.csv", "optimum.csv", "alternatives.csv", "ident.json",
                 "sensitivity_WBlin.png"):
        assert (tmp_path / name).stat().st_size > 0
    assert json.loads((tmp_path / "ident.json").read_text())["models"]["WBlin"] == s["models"]["WBlin"]
    rows = {int(r["C_a_um"]): r for r in csv.DictReader(open(tmp_path / "screening.csv"))}
    # docs/VALIDATION.md (issue 15's finding): at 900 rpm 10 µm gives period 1, 30 µm a
    # multi-period response, 50 µm no period; all three are period 1 at 180 and 320 rpm (the
    # paper: 3 and 2). The period of the 30 µm response depends on the integration (coexisting
    # attractors reached after a chaotic transient): 6 converged, 12 at tol 1e-8 (reported as
    # 0: longer than the 6 periods looked for; docs/DECISIONS.md has the earlier integrator's
    # figures); only "not period 1" is the model's.
    assert rows[10]["period_900"] == "1" and rows[50]["period_900"] == "0"
    assert rows[30]["period_900"] != "1"
    assert all(rows[c][f"period_{n}"] == "1" for c in (10, 30, 50) for n in (180, 320))
    # The single-pair state at 600 rpm: the realised stiffness is the paper's 5.05 within 15 %
    # for 30 and 50 µm (tangent definition), 10 µm keeps contact and is far stiffer.
    for c in (30, 50):
        assert abs(float(rows[c]["c_tan_600"]) / 5.05 - 1) < 0.15
    assert float(rows[10]["c_tan_600"]) > 2 * 5.05
    # Secant ≤ tangent wherever both are defined, i.e. over a response period (the relief gap
    # only adds deflection). A non-periodic state (period 0) has no response period: its window
    # is a piece of an impact sequence whose damping forces need not average out.
    checked = 0
    for r in rows.values():
        for n in (180, 320, 600, 900, 1200):
            if r[f"period_{n}"] != "0":
                assert float(r[f"c_sec_{n}"]) <= float(r[f"c_tan_{n}"]) + 1e-9
                checked += 1
    assert checked >= 10
    # Back flanks out of reach at 0.4 mm: the refinement's j_bn = 0.4 mm and "none" agree exactly.
    ref = list(csv.DictReader(open(tmp_path / "refinement.csv")))
    jb = {r["j_bn_mm"]: r for r in ref if r["zeta"] == "0.05" or r["j_bn_mm"] == "none"}
    a, b = jb["0.4"], jb["none"]
    assert all(a[k] == b[k] for k in a if k.startswith(("period_", "c_tan_", "c_sec_")))
    best = s["models"]["WBlin"]["best_tan"][0]
    curve = best["optimum_curve"]
    assert list(curve) == ["500", "600", "700"] and all(1.0 < v < 5.0 for v in curve.values())
    expected = ident.optimum_load([500, 600, 700], list(curve.values()))
    assert best["optimum_N_per_mm"] == pytest.approx(expected, abs=0.06)
    assert not s["models"]["WBlin"]["reproduced"]
