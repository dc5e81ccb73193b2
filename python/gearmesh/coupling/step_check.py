"""The communication step against the drivetrain's torsional periods (docs/COUPLING.md,
"Communication step"): the modes of the chain motor — gear — wheelset and the warning text
for a step too long.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from .constants import step_warn_fraction

__all__ = ["drivetrain_modes", "check_step", "step_hint"]


def drivetrain_modes(gm: Mapping[str, float], ld: Mapping[str, float]) -> list[float]:
    """Circular frequencies (rad/s, ascending) of the torsional modes of the chain motor —
    motor shaft — gear — quill shaft — wheelset with the gear taken rigid (its mesh mode,
    omega_s, is GearMesh's own and far above) and the wheelset free (the creep force acts as
    a damper, not a spring). `gm` and `ld` hold the parameters (J1, J2, z1, z2; j_m, k_ms,
    k_q, j_w). Referred to the pinion: inertias j_m, J1 + J2 (z1/z2)², j_w (z1/z2)²; springs
    k_ms and k_q (z1/z2)². The rigid-body mode (0) is left out."""
    r = float(gm["z1"]) / float(gm["z2"])
    j = np.array([ld["j_m"], gm["J1"] + gm["J2"] * r * r, ld["j_w"] * r * r], dtype=float)
    k1, k2 = float(ld["k_ms"]), float(ld["k_q"]) * r * r
    k = np.array([[k1, -k1, 0.0], [-k1, k1 + k2, -k2], [0.0, -k2, k2]])
    m_half = 1.0 / np.sqrt(j)
    w2 = np.linalg.eigvalsh(m_half[:, None] * k * m_half[None, :])
    return sorted(float(math.sqrt(x)) for x in w2 if x > 1e-9 * w2.max())


def check_step(step: float, gm: Mapping[str, float], ld: Mapping[str, float],
               gm_calc: Mapping[str, float] | None = None, n1_max: float | None = None) -> dict[str, Any]:
    """Compares the communication step (s) with the drivetrain's periods and, if given,
    GearMesh's calculated parameters (omega_s) and the highest pinion speed n1_max (rad/s).
    Returns the periods and `message`, the warning text ("" when the step is fine); the
    step is too long above LocoDrive's step_warn_fraction of the shortest drivetrain period."""
    modes = drivetrain_modes(gm, ld)
    periods = [2 * math.pi / w for w in modes]
    out: dict[str, Any] = {"step": step, "mode_rad_s": modes, "mode_periods_s": periods,
                           "step_per_shortest_period": step / min(periods)}
    if gm_calc is not None:
        out["mesh_natural_period_s"] = 2 * math.pi / gm_calc["omega_s"]
    if n1_max is not None and n1_max > 0:
        out["mesh_period_at_top_speed_s"] = 2 * math.pi / (float(gm["z1"]) * n1_max)
    msg = ""
    frac = step_warn_fraction(ld)
    if step > frac * min(periods):
        h_ok = frac * min(periods)
        msg = (f"communication step {step:.3g} s is too long for the drivetrain: its shortest torsional "
               f"period is {min(periods):.4g} s (the motor shaft, {modes[-1] / (2 * math.pi):.1f} Hz); "
               f"the explicit coupling loses accuracy and stability above {h_ok:.3g} s "
               f"(1/{round(1 / frac)} of that period, docs/COUPLING.md): use step <= {h_ok:.3g} s")
    out["message"] = msg
    return out


def step_hint(h: float, gp: Mapping[str, float], lp: Mapping[str, float]) -> str:
    """The advice appended to a blow-up's message: the step (s) the drivetrain's shortest
    period allows (LocoDrive's step_warn_fraction of it), else "try a shorter step"."""
    try:
        info = check_step(h, gp, lp)
    except (KeyError, ValueError):
        return "try a shorter step"
    p, frac = min(info["mode_periods_s"]), step_warn_fraction(lp)
    return (f"the shortest drivetrain period is {p:.4g} s; use a step of at most {frac * p:.3g} s "
            f"(1/{round(1 / frac)} of it)")
