"""The coupled locomotive case: GearMesh's pinion and wheel between LocoDrive's motor shaft and
quill shaft (docs/COUPLING.md). The ports each FMU gives the other, the parameter sets of the
case, the pinion speed for a train speed, LocoDrive's running resistance, and how the
coupling code opens an FMU and reads its parameters.

Causality: GearMesh takes the shaft torques T1 (drives the pinion) and T2 (loads the wheel)
and returns the motion phi1, w1, phi2, w2; LocoDrive takes that motion and returns the
torques.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import TypeVar

from ..config import ROOT, ParamValue
from ..defaults import GEARMESH, LOCODRIVE, pinion_base_radius
from ..fmu import FMU
from .constants import LOCODRIVE_CONSTANTS

__all__ = ["GM_PORTS", "LD_PORTS", "CONTROL_TRACTIVE_EFFORT", "CONTROL_SPEED", "GM_FMU", "LD_FMU", "LD_R_W",
           "default_ld_fmu_path", "coupled_defaults", "start_speed", "davis_force", "open_fmu", "parameters_of"]

F = TypeVar("F", bound=FMU)

#: GearMesh's outputs that LocoDrive takes, in this order.
GM_PORTS: tuple[str, ...] = ("phi1", "w1", "phi2", "w2")
#: LocoDrive's outputs that GearMesh takes, in this order.
LD_PORTS: tuple[str, ...] = ("T1", "T2")

#: LocoDrive's `control` parameter: 1 = tractive effort, 2 = speed (PI on the train speed).
CONTROL_TRACTIVE_EFFORT, CONTROL_SPEED = 1, 2

#: The two FMUs of this checkout (python3 package.py builds them).
GM_FMU = ROOT / "dist" / "GearMesh.fmu"
LD_FMU = ROOT / "dist" / "LocoDrive.fmu"


def default_ld_fmu_path() -> Path:
    """dist/LocoDrive.fmu of this checkout."""
    return LD_FMU


#: LocoDrive's default rolling radius, m (docs/LOCODRIVE.md).
LD_R_W = LOCODRIVE["r_w"]


def coupled_defaults() -> tuple[dict[str, ParamValue], dict[str, ParamValue]]:
    """The coupled locomotive case: (GearMesh parameters, LocoDrive parameters), SI values;
    what is not named keeps the FMU's default (docs/LOCODRIVE.md, docs/PRESETS.md).

    GearMesh, the locomotive pair of the paper (z 53/65, m_n 12 mm, b 150 mm, long tip
    relief 50 µm, wb_linear). Coupled, its J1 and J2 are the pinion and the wheel alone: the
    motor and wheelset inertias sit in LocoDrive. GearMesh's defaults J1 = 12.10 kg·m² and
    J2 = 27.39 kg·m² are kept as these: they scale with the fourth power of the pitch radii
    (27.39/12.10 = 2.26 = (390/318)^4) and are 64 % of solid steel discs of the face width
    (18.9 and 42.8 kg·m²), i.e. gear bodies with a web or bore -- an assumption, the paper
    gives only the reduced mass (docs/VALIDATION.md). F_nom, the force V_Σ is referred to,
    is fixed at the rated mesh force T_max/r_b1 = 15 000 N·m / 0.29882 m = 50.2 kN
    (335 N/mm): the torques start from zero and vary, so the default T2/r_b2 would not do.
    The pinion starts at rest (w1_start = 0; `start_speed` gives the value for a train speed).

    LocoDrive: its defaults (a six-axle locomotive of 120 t with a 480 t train, 1 MW and
    15 kN·m per axle; docs/LOCODRIVE.md says where each number comes from) under speed
    control with the set speed v_set = 30 m/s (108 km/h): an assumption, a usual line speed
    for a freight train.
    """
    gm: dict[str, ParamValue] = {"J1": GEARMESH["J1"], "J2": GEARMESH["J2"],
                                 "F_nom": LOCODRIVE["t_max"] / pinion_base_radius(), "w1_start": 0.0}
    ld: dict[str, ParamValue] = {"control": CONTROL_SPEED, "v_set": 30.0}
    return gm, ld


def start_speed(v: float, ld_params: Mapping[str, float], z1: int = int(GEARMESH["z1"]),
                z2: int = int(GEARMESH["z2"])) -> float:
    """Pinion speed (rad/s) for the train speed v (m/s) without creep: w1 = v/r_w · z2/z1."""
    return v / float(ld_params["r_w"]) * z2 / z1


def davis_force(v: float, p: Mapping[str, float]) -> float:
    """Running resistance of the whole train at speed v (m/s), N: LocoDrive's Davis form
    A v/sqrt(v² + v_eps²) + B v + C v|v| (docs/LOCODRIVE.md; crates/locodrive computes the
    same, and tests/python/test_ties.py holds this one to LocoDrive's E_resist)."""
    return (p["davis_a"] * v / math.sqrt(v * v + p["v_eps"] ** 2) + p["davis_b"] * v + p["davis_c"] * v * abs(v))


def open_fmu(x: str | Path | FMU, kind: type[F]) -> tuple[F, bool]:
    """The FMU `x` as a driver of class `kind` (FMU or GearMeshFMU) and whether the caller
    owns it (and closes it): a driver of that class is used as it is, a path is opened."""
    if isinstance(x, kind):
        return x, False
    return kind(x.path if isinstance(x, FMU) else Path(x)), True


def parameters_of(fmu: FMU, params: Mapping[str, ParamValue]) -> dict[str, float]:
    """All parameters of the FMU as numbers: params over the start values
    (`FMU.parameter_values`), and for LocoDrive its published constants (`constants.py`)."""
    out = fmu.parameter_values(params)
    for name in LOCODRIVE_CONSTANTS:
        if name in fmu.vars:
            out[name] = float(fmu.vars[name].start)
    return out
