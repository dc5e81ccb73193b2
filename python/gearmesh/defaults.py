"""The FMUs' default parameter values that the Python tools compute with, in one place.

Where a tool needs a default without an FMU at hand (the coupled case, the identification's
relief diameters on a worker, the energy ledger's inertias), it takes it from here; the test
tests/python/test_ties.py ties every value to the start value in the modelDescription.xml
of dist/GearMesh.fmu and dist/LocoDrive.fmu, so a changed default in Rust shows up there.
SI units, the FMUs' own parameter names.
"""

from __future__ import annotations

import math

from .config import DEG

__all__ = ["GEARMESH", "LOCODRIVE", "G_STD", "DAVIS_A_PER_WEIGHT", "pinion_base_radius"]

#: GearMesh's defaults: the locomotive pair (z 53/65, m_n 12 mm, α_n 20°, b 150 mm, J1, J2 in kg·m²).
GEARMESH: dict[str, float] = {"z1": 53, "z2": 65, "m_n": 12e-3, "alpha_n": 20 * DEG, "x1": 0.0, "x2": 0.0,
                              "b": 0.150, "J1": 12.10, "J2": 27.39}

#: LocoDrive's defaults: wheel rolling radius r_w (m), the motor's largest torque t_max (N·m),
#: the train mass m_train (kg) and the number of driven axles (docs/LOCODRIVE.md).
LOCODRIVE: dict[str, float] = {"r_w": 0.625, "t_max": 15_000.0, "m_train": 600e3, "n_axles": 6}

G_STD = 9.80665  #: standard gravity, m/s²
#: LocoDrive's Davis constant term per train weight: davis_a = 0.0015 m_train g (1.5 ‰).
DAVIS_A_PER_WEIGHT = 0.0015


def pinion_base_radius(z1: float = GEARMESH["z1"], m_n: float = GEARMESH["m_n"],
                       alpha_n: float = GEARMESH["alpha_n"]) -> float:
    """Base radius of a spur pinion r_b1 = z1 m_n cos α_n / 2 (m): 0.29882 m by default."""
    return 0.5 * z1 * m_n * math.cos(alpha_n)
