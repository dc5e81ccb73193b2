"""The mechanism of the 50 N/mm responses above about 750 rpm (docs/VALIDATION.md, Figs. 11
and 12): the drive flanks alone make them; with the default backlash of 0.4 mm the back flanks
are never reached, and the relief amount, not the backlash, decides whether they are periodic.
The same measures as docs/validation/back_flanks.py, on the packaged FMU."""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "docs" / "validation"))
import back_flanks as bf  # noqa: E402


def test_default_case_at_900_rpm_never_touches_the_back_flanks(fmu):
    d = bf.run(fmu, 900)
    off = bf.run(fmu, 900, j_bn=bf.NO_BACK_FLANKS)
    m = bf.measures(d, 0.4e-3)
    assert m["separated_fraction"] > 0.5          # long free flights ...
    assert m["drive_flank_impacts"] >= 3          # ... ended by drive-flank impacts
    assert m["F_min_kN"] >= 0.0 and m["back_flank_samples"] == 0
    # The flight stays well clear of the back flanks (reached only below -j_bn).
    assert -400.0 + 100.0 < m["dsigma_min_um"] < 0.0
    # Switching the back flanks off changes nothing at all.
    assert np.array_equal(d["dsigma"], off["dsigma"])
    assert np.array_equal(d["F_mesh"], off["F_mesh"])


def test_small_backlash_does_reach_the_back_flanks(fmu):
    # The control: the measures above do see back-flank contact when there is one.
    d = bf.run(fmu, 900, j_bn=0.1e-3)
    off = bf.run(fmu, 900, j_bn=bf.NO_BACK_FLANKS)
    m = bf.measures(d, 0.1e-3)
    assert m["F_min_kN"] < -1.0 and m["back_flank_contacts"] >= 1
    assert m["dsigma_min_um"] < -100.0
    assert np.max(np.abs(d["dsigma"] - off["dsigma"])) > 1e-6


def test_relief_amount_decides_periodicity(fmu):
    # 50 µm (default): no period up to 6 mesh cycles; 10 µm: period 1, with the same backlash.
    assert bf.measures(bf.run(fmu, 900), 0.4e-3)["period_mesh_cycles"] == 0
    small = bf.measures(bf.run(fmu, 900, C_a1=10e-6, C_a2=10e-6), 0.4e-3)
    assert small["period_mesh_cycles"] == 1
    assert small["F_min_kN"] >= 0.0
