"""Where the Python tools repeat a number or a formula of the FMUs, these tests tie the two:
the defaults of gearmesh.defaults against the modelDescription.xml of both FMUs, the Davis
running resistance of gearmesh.coupling against LocoDrive's own E_resist, and the ISO 6336-1
q' of gearmesh.iso6336 (profile shift included) against the FMU's constant stiffness model."""

import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from gearmesh import coupling, defaults, iso6336
from gearmesh.fmu import GearMeshFMU

ROOT = Path(__file__).resolve().parents[2]
GM = ROOT / "dist" / "GearMesh.fmu"
LD = ROOT / "dist" / "LocoDrive.fmu"


def _starts(path):
    out = {}
    for v in read_model_description(str(path)).modelVariables:
        if v.causality == "parameter" and v.start is not None:
            out[v.name] = v.start
    return out


@pytest.mark.parametrize("path,values", [(GM, defaults.GEARMESH), (LD, defaults.LOCODRIVE)])
def test_python_defaults_are_the_fmus_start_values(path, values):
    starts = _starts(path)
    for name, value in values.items():
        assert float(starts[name]) == value, name


def test_davis_constant_term_is_locodrives_default():
    starts = _starts(LD)
    a = defaults.DAVIS_A_PER_WEIGHT * float(starts["m_train"]) * defaults.G_STD
    assert a == pytest.approx(float(starts["davis_a"]), rel=1e-12)


def test_pinion_base_radius_is_gearmeshs_calculated_r_b1(fmu):
    s, c = fmu.start(500.0, 0.0)
    s.freeInstance()
    assert defaults.pinion_base_radius() == pytest.approx(c["r_b1"], rel=1e-12)


def test_davis_force_is_locodrives_running_resistance():
    # LocoDrive's E_resist is the work against this axle's share of the running resistance:
    # its increments over a step are F(v)/n_axles · v dt at the step's mean speed.
    gm, ld = coupling.startup_case()
    with GearMeshFMU(GM) as gm_f, GearMeshFMU(LD) as ld_f:
        lp = coupling.parameters_of(ld_f, ld)
        gm["w1_start"] = coupling.start_speed(20.0, lp)
        h = 1e-4
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", coupling.CouplingStepWarning)
            r = coupling.run_fmpy(gm_f, ld_f, gm, ld, 0.5, h, ["ld.v", "ld.E_resist"])
    v = 0.5 * (r["ld.v"][1:] + r["ld.v"][:-1])
    de = np.diff(r["ld.E_resist"])
    pred = np.array([coupling.davis_force(x, lp) for x in v]) / lp["n_axles"] * v * h
    assert v.min() > 19.0 and np.ptp(v) > 0  # the train rolls, and its speed changes
    assert np.max(np.abs(de - pred)) <= 1e-6 * np.max(np.abs(pred))


@pytest.mark.parametrize("x1,x2,h_fp", [(0.3, 0.1, 1.25), (-0.2, 0.5, 1.4)])
def test_iso_q_prime_with_profile_shift_agrees_with_the_fmu(fmu, x1, x2, h_fp):
    # The FMU's constant model with c_prime = 0 computes ISO's c' in Rust (src/physics/stiffness.rs).
    s, c = fmu.start(500.0, 0.0, params={"stiffness_model": "constant", "x1": x1, "x2": x2, "h_fP": h_fp})
    s.freeInstance()
    mine = iso6336.single_stiffness(53, 65, x1, x2, h_fp, math.degrees(defaults.GEARMESH["alpha_n"]), 469.8)
    assert mine == pytest.approx(c["c_single_max"] * 1e-9, rel=1e-9)
