"""Measured accuracy of the FMU's integration at its defaults (docs/NUMERICS.md):
the difference between tol = 1e-8 (default) and a tol = 1e-11 reference run, for a smooth
case, one with flank separation and one with back-flank impacts."""

from __future__ import annotations

from typing import Any

import numpy as np

from .config import RPM
from .fmu import GearMeshFMU

CASES = [
    ("500 N/mm, 600 rpm, ideal + corner contact (smooth)", 500.0, 600.0,
     {"C_a1": 0.0, "C_a2": 0.0}),
    ("50 N/mm, 800 rpm, long relief, zeta 0.02 (separation)", 50.0, 800.0, {"zeta": 0.02}),
    ("50 N/mm, 0.9 n_E1, ideal, zeta 0.01, j_bn 2 um (impacts)", 50.0, None,
     {"C_a1": 0.0, "C_a2": 0.0, "zeta": 0.01, "j_bn": 2e-6}),
]


def measure(fmu: GearMeshFMU, t_end: float = 0.05, h: float = 1e-4) -> list[dict[str, Any]]:
    rows = []
    for name, load, rpm, params in CASES:
        if rpm is None:
            s, c = fmu.start(load, 0.0, params=params)
            s.freeInstance()
            rpm = 0.9 * c["n_E1"] / RPM
        runs = {}
        for tol in (1e-8, 1e-11):
            s, _ = fmu.start(load, rpm, params={**params, "tol": tol})
            runs[tol] = fmu.run(s, t_end, h, outputs=("dsigma", "F_mesh", "separated"))
            s.freeInstance()
        a, b = runs[1e-8], runs[1e-11]
        k10 = int(round(0.01 / h)) + 1
        rows.append({
            "case": name,
            "dsigma_ptp_um": float(np.ptp(b["dsigma"]) * 1e6),
            "max_dsigma_err_10ms_um": float(np.max(np.abs(a["dsigma"][:k10] - b["dsigma"][:k10])) * 1e6),
            "max_dsigma_err_um": float(np.max(np.abs(a["dsigma"] - b["dsigma"])) * 1e6),
            "max_force_err_rel": float(np.max(np.abs(a["F_mesh"] - b["F_mesh"])) / np.max(np.abs(b["F_mesh"]))),
            "separated_fraction": float(np.mean(b["separated"])),
            "impacts": bool(np.min(b["F_mesh"]) < 0),
        })
    return rows


def table(fmu: GearMeshFMU) -> str:
    rows = measure(fmu)
    out = ["| case | Δσ p-p µm | max Δσ error, first 10 ms, µm | max Δσ error, 50 ms, µm "
           "| max F error / F_max, 50 ms | separated | back-flank impacts |",
           "|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append("| %s | %.3f | %.2e | %.2e | %.2e | %.0f %% | %s |" % (
            r["case"], r["dsigma_ptp_um"], r["max_dsigma_err_10ms_um"], r["max_dsigma_err_um"],
            r["max_force_err_rel"],
            100 * r["separated_fraction"], "yes" if r["impacts"] else "no"))
    return "\n".join(out)
