"""The claims of docs/IDENTIFICATION.md on the packaged FMU, at the tolerances claimed there:
periods exactly, realised stiffnesses within 2 % of the study's numbers (periodic states;
the same states at the integrator tolerance 1e-6 differ by less than 0.1 %) and within the
15 % of Table 1 where the study says so."""

import pytest

from gearmesh import ident
from tools_helpers import ROOT

FMU = ROOT / "dist" / "GearMesh.fmu"
pytestmark = pytest.mark.skipif(not FMU.is_file(), reason="dist/GearMesh.fmu not built")

#: The closest WBlin set: C_a 28 µm on both gears, relief from a diameter over 3/4 of the
#: long relief's length (d_Ca1 643.5 mm, d_Ca2 787.9 mm), ζ = 0.05, j_bn 0.4 mm.
CLOSEST_WBLIN = {"model": "WBlin", "C_a_um": 28, "start": "diameter", "zeta": 0.05}
#: rpm: (period, c_tan, c_sec) in N/(mm·µm), docs/validation/ident/ident.json
CLOSEST_WBLIN_STATES = {180: (1, 15.30, 11.73), 320: (2, 12.03, 8.72), 600: (1, 4.94, 4.41),
                        900: (1, 8.83, 8.07), 1200: (1, 10.27, 9.83)}


@pytest.fixture(scope="module")
def fmu_m():
    from gearmesh import GearMeshFMU

    with GearMeshFMU(FMU) as f:
        yield f


def test_closest_wblin_set_periods_and_realised_stiffness(fmu_m):
    prm = ident.to_params(CLOSEST_WBLIN)
    got = {rpm: ident.measure_steady(fmu_m, prm, rpm) for rpm in CLOSEST_WBLIN_STATES}
    for rpm, (period, c_tan, c_sec) in CLOSEST_WBLIN_STATES.items():
        assert got[rpm]["period"] == period, rpm
        assert got[rpm]["c_tan"] == pytest.approx(c_tan, rel=0.02), rpm
        assert got[rpm]["c_sec"] == pytest.approx(c_sec, rel=0.02), rpm
    # The paper's period 2 at 320 rpm and periodic responses at 900 and 1200 rpm: reproduced.
    # Its period 3 at 180 rpm: not (period 1, in contact throughout).
    assert got[180]["separated"] == 0.0
    table = ident.PAPER["WBlin"]["table1"]
    # Secant definition: within 15 % of Table 1 at 180, 320, 600 and 900 rpm, -16 % at 1200.
    for rpm in (180, 320, 600, 900):
        assert abs(got[rpm]["c_sec"] / table[rpm] - 1) < 0.15, rpm
    assert -0.17 < got[1200]["c_sec"] / table[1200] - 1 < -0.15
    # Tangent (project's) definition: within 15 % at 600, 900, 1200 rpm, 30-40 % too stiff at 180/320.
    for rpm in (600, 900, 1200):
        assert abs(got[rpm]["c_tan"] / table[rpm] - 1) < 0.15, rpm
    for rpm in (180, 320):
        assert 0.3 < got[rpm]["c_tan"] / table[rpm] - 1 < 0.4, rpm
    c = ident.cost("WBlin", got, "sec")
    assert c["periods_missed"] == [180] and not c["reproduced"]


def test_table1_within_15_percent_secant_with_a_shorter_relief(fmu_m):
    # C_a 30 µm over 0.7 of the long length: the secant stiffness meets Table 1 within 15 % at
    # the periodic speeds (320 rpm has no period there and is not tested). The period at 600 rpm
    # (apart 66 %) is not claimed: at the integrator tolerance 1e-6 it is no longer detected,
    # while the stiffness stays the same to 4 digits.
    inp = {"model": "WBlin", "C_a_um": 30, "start": "diameter", "frac": 0.7, "zeta": 0.05}
    prm = ident.to_params(inp)
    table = ident.PAPER["WBlin"]["table1"]
    for rpm, (period, c_sec) in {180: (1, 12.39), 600: (None, 4.42), 900: (1, 8.15), 1200: (1, 10.80)}.items():
        r = ident.measure_steady(fmu_m, prm, rpm)
        assert period is None or r["period"] == period, rpm
        assert r["c_sec"] == pytest.approx(c_sec, rel=0.02), rpm
        assert abs(r["c_sec"] / table[rpm] - 1) < 0.15, rpm


def test_wbhkp_optimum_near_500_with_a_thin_rim(fmu_m):
    # C_a 54 µm from a diameter (3/4 length), web 30 mm / rim 12 mm (C_R = 0.74), ζ = 0.1:
    # the mean V_Σ,max of the run-up is smallest between 300 and 700 N/mm (study: 457 N/mm).
    prm = ident.to_params({"model": "WBHKp", "C_a_um": 54, "start": "diameter", "zeta": 0.1,
                           "rim": "web30-rim12"})
    v = {load: ident.measure_optimum(fmu_m, prm, load)["mean_V"] for load in (300, 500, 700)}
    assert v[500] < v[300] and v[500] < v[700]
    assert v == pytest.approx({300: 1.3662, 500: 1.1323, 700: 1.2261}, rel=0.05)


def test_a_period_three_response_at_180_rpm_with_little_damping(fmu_m):
    # The targeted search (stage 6): C_a 40 µm over 0.55 of the long length, ζ = 0.005 (below the
    # issue's range), after a load pulse: period 3 with limited separation and c_tan within
    # 3 % of Table 1's 11.54; from the static equilibrium the same set stays period 1 in contact.
    prm = ident.to_params({"model": "WBlin", "C_a_um": 40, "start": "diameter", "frac": 0.55, "zeta": 0.005})
    r = ident.measure_steady_kicked(fmu_m, prm, 180, 1.0)
    assert r["period"] == 3
    assert r["c_tan"] == pytest.approx(11.21, rel=0.02)
    assert abs(r["c_tan"] / 11.54 - 1) < 0.05
    assert 0.15 < r["separated"] < 0.3
    r0 = ident.measure_steady(fmu_m, prm, 180)
    assert r0["period"] == 1 and r0["separated"] == 0.0
