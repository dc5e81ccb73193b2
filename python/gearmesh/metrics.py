"""Measures of a steady-state response shared by the tests, the reference runs and the study."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["response_period"]


def response_period(ds: ArrayLike, samples_per_period: int, tol: float = 1e-3, most: int = 6,
                    scale: float | None = None) -> int:
    """Smallest P (in mesh periods) such that the stroboscopic samples of Δσ, taken once per
    mesh period, repeat every P periods to tol × scale (default: its peak-to-peak); 0 if
    none up to `most`."""
    strobe = np.asarray(ds)[::samples_per_period]
    scale = float(np.ptp(ds)) if scale is None else scale
    for p in range(1, most + 1):
        if len(strobe) <= p + 2:
            break
        if np.max(np.abs(strobe[p:] - strobe[:-p])) < tol * scale:
            return p
    return 0
