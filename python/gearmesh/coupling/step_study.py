"""The communication-step study (`gearmesh-tools couple --step-study`, docs/COUPLING.md,
"Communication step"): the coupling error of each scheme against the step, measured
against a reference run with a tiny step.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..config import ParamValue
from ..fmu import FMU, GearMeshFMU
from .case import LD_R_W, open_fmu, parameters_of, start_speed
from .energy import energy_balance
from .errors import CouplingError, CouplingStepWarning
from .fmpy_master import SCHEMES, run_fmpy
from .startup_study import startup_case
from .step_check import check_step

__all__ = ["STUDY_STEPS", "STEP_OUTPUTS", "V_WINDOW", "window_max_error", "step_case", "step_study", "step_table"]

#: Steps of the study, s: from a sixth of the motor-shaft period down to a fiftieth of the
#: mesh period.
STUDY_STEPS: tuple[float, ...] = (5e-3, 3e-3, 2e-3, 1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5)
#: Outputs the step study compares.
STEP_OUTPUTS: tuple[str, ...] = ("gm.phi1", "gm.w1", "gm.w2", "gm.V_Sigma_max", "gm.F_mean", "ld.T1", "ld.T2",
                                 "ld.E_motor", "ld.E_kin", "ld.E_strain", "ld.E_damp", "ld.E_creep", "ld.E_resist")


#: Window of the V_Σ,max comparison of the step study, s: the largest V_Σ,max of each window
#: is compared, not the samples, which see the mesh cycles end at slightly shifted times.
V_WINDOW = 0.01


def window_max_error(t: np.ndarray, v: np.ndarray, v_ref: np.ndarray, window: float) -> float:
    """The largest difference of the window maxima of v and v_ref over windows of `window` s."""
    k = np.floor(t / window + 1e-9).astype(int)
    err = 0.0
    for i in np.unique(k):
        sel = k == i
        err = max(err, abs(float(np.max(v[sel])) - float(np.max(v_ref[sel]))))
    return err


def step_case(v0: float) -> tuple[dict[str, ParamValue], dict[str, ParamValue]]:
    """The case of the step study: the study's light engine (`startup_case`) started at the
    train speed v0 (m/s) with untwisted shafts under the speed controller, whose set speed
    lies above: the full motor torque hits the shafts at once and rings both torsional modes
    while the mesh runs at speed."""
    gm, ld = startup_case()
    gm["w1_start"] = start_speed(v0, {"r_w": float(ld.get("r_w", LD_R_W))})
    return gm, ld


def step_study(gm_fmu: str | Path | FMU, ld_fmu: str | Path | FMU,
               steps: Sequence[float] = STUDY_STEPS, schemes: Sequence[str] = SCHEMES, t_end: float = 0.6,
               v0: float = 40.0, h_ref: float = 1e-5, gm_params: Mapping[str, ParamValue] | None = None,
               ld_params: Mapping[str, ParamValue] | None = None) -> dict[str, Any]:
    """The coupling error against the communication step: each scheme and step against a
    reference run (scheme `interpolate`, step h_ref) of `step_case(v0)` over t_end seconds.
    Rows: scheme, step, step over the shortest drivetrain period, the mesh period and the
    mesh natural period, and the errors at the common communication points --
    `phi1_um` max |r_b1 (φ1 − φ1_ref)| (µm on the line of action), `T1_rel` RMS(T1 − T1_ref) /
    RMS(T1_ref), `V_max` the largest error of the largest V_Σ,max of each V_WINDOW,
    `V_peak` the error of the largest V_Σ,max of the run,
    `energy_rel` the coupling's energy residual at the end over the motor work,
    `us_per_step` the wall time per step -- or `blew_up` with the error's message."""
    import time as wall

    gm0, ld0 = step_case(v0)
    ld_p = {**ld0, **dict(ld_params or {})}
    gm_f, gm_own = open_fmu(gm_fmu, GearMeshFMU)
    ld_f, ld_own = open_fmu(ld_fmu, FMU)
    try:
        lp = parameters_of(ld_f, ld_p)
        gm0["w1_start"] = start_speed(v0, lp)
        gm_p = {**gm0, **dict(gm_params or {})}
        gp = parameters_of(gm_f, gm_p)
        s, calc = gm_f.initialize(gm_p, (0.0, 0.0), None, "calc")
        s.freeInstance()
        w1 = float(gp["w1_start"])
        t_mesh = 2 * math.pi / (gp["z1"] * w1)
        t_nat = 2 * math.pi / calc["omega_s"]
        p_min = min(check_step(h_ref, gp, lp)["mode_periods_s"])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", CouplingStepWarning)
            ref = run_fmpy(gm_f, ld_f, gm_p, ld_p, t_end, h_ref, STEP_OUTPUTS, scheme="interpolate")
        rb1 = calc["r_b1"]
        rows: list[dict[str, Any]] = []
        for scheme in schemes:
            for h in steps:
                row: dict[str, Any] = {"scheme": scheme, "step_s": h, "step_per_shaft_period": h / p_min,
                                       "step_per_mesh_period": h / t_mesh, "step_per_mesh_natural_period": h / t_nat}
                t0 = wall.perf_counter()
                try:
                    with warnings.catch_warnings(record=True) as caught:
                        warnings.simplefilter("always", CouplingStepWarning)
                        r = run_fmpy(gm_f, ld_f, gm_p, ld_p, t_end, h, STEP_OUTPUTS, scheme=scheme)
                    row["warned"] = any(issubclass(w.category, CouplingStepWarning) for w in caught)
                except CouplingError as e:
                    row["blew_up"] = str(e)
                    rows.append(row)
                    continue
                n = len(r["time"]) - 1
                row["us_per_step"] = (wall.perf_counter() - t0) / n * 1e6
                idx = np.rint(r["time"] / h_ref).astype(int)
                row["phi1_um"] = float(np.max(np.abs(r["gm.phi1"] - ref["gm.phi1"][idx]))) * rb1 / 1e-6
                d_t = r["ld.T1"] - ref["ld.T1"][idx]
                row["T1_rel"] = float(np.sqrt(np.mean(d_t ** 2)) / np.sqrt(np.mean(ref["ld.T1"][idx] ** 2)))
                row["V_peak"] = float(np.max(r["gm.V_Sigma_max"]) - np.max(ref["gm.V_Sigma_max"][idx]))
                row["V_max"] = window_max_error(r["time"], r["gm.V_Sigma_max"], ref["gm.V_Sigma_max"][idx],
                                                 V_WINDOW)
                eb = energy_balance(r, gp)
                row["energy_rel"] = float(eb["residual"][-1] / eb["E_motor"][-1])
                rows.append(row)
        eb_ref = energy_balance(ref, gp)
        return {"v0_m_s": v0, "t_end_s": t_end, "h_ref_s": h_ref, "mesh_period_s": t_mesh,
                "mesh_natural_period_s": t_nat, "shortest_shaft_period_s": p_min,
                "mode_periods_s": check_step(h_ref, gp, lp)["mode_periods_s"],
                "ref_energy_rel": float(eb_ref["residual"][-1] / eb_ref["E_motor"][-1]), "rows": rows}
    finally:
        if gm_own:
            gm_f.close()
        if ld_own:
            ld_f.close()


def step_table(study: Mapping[str, Any]) -> str:
    """The step study as a Markdown table (docs/COUPLING.md)."""
    lines = ["| scheme | step (ms) | h / T_shaft | h / T_mesh | h / T_nat | r_b1 Δφ1 max (µm) | T1 RMS err | "
             "V_Σ,max err | V_Σ,max peak err | energy residual | µs/step | s per s |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in study["rows"]:
        head = (f"| {r['scheme']} | {r['step_s'] * 1e3:g} | {r['step_per_shaft_period']:.3f} | "
                f"{r['step_per_mesh_period']:.2f} | {r['step_per_mesh_natural_period']:.2f} |")
        if "blew_up" in r:
            lines.append(head + " blew up | | | | | | |")
        else:
            lines.append(head + f" {r['phi1_um']:.3g} | {r['T1_rel']:.2e} | {r['V_max']:.3g} | {r['V_peak']:+.3f} | "
                                f"{r['energy_rel']:.1e} | {r['us_per_step']:.0f} | "
                                f"{r['us_per_step'] * 1e-6 / r['step_s']:.2f} |")
    return "\n".join(lines)
