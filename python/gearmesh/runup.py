"""Run-ups (smooth acceleration through a speed range) and steady-state runs of the FMU:
the resonance curves and responses of the paper's Figs. 6, 11 and 12.

During a run-up the pinion accelerates at a constant rate α while the mesh carries the
nominal force F: T1 = F r_b1 + J1 α, T2 = F r_b2 − J2 α r_b1/r_b2, so the rigid motion
needs exactly F and V_Σ is taken against the fixed nominal force F_nom = F.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from fmpy.fmi2 import FMU2Slave

from .config import RPM, ParamValue
from .fmu import FMU, GearMeshFMU
from .metrics import response_period

__all__ = ["run_up", "resonance_curve", "steady_state", "settle_and_record", "settle_strobed", "RPM"]


def run_up(fmu: GearMeshFMU, load: float, n_from: float, n_to: float, duration: float,
           params: Mapping[str, ParamValue] | None = None, h: float = 1e-4,
           outputs: Sequence[str] = ("V_Sigma_max",), progress: Any = None) -> dict[str, Any]:
    """Accelerates from pinion speed n_from to n_to (rad/s) in `duration` s at the specific
    load `load` (N/mm), output every h s. Returns a dict of arrays: time, speed w1 and the
    outputs, and `calc`, the calculated parameters."""
    base = {**dict(params or {}), "w1_start": n_from}
    s, c = fmu.initialize(base, (0.0, 0.0), duration, "runup")
    j = fmu.get(s, ["J1", "J2", "b"])
    s.freeInstance()
    f = load * 1e3 * j["b"]
    alpha = (n_to - n_from) / duration
    # Parameters are fixed after initialization: start again with F_nom = F.
    s, c = fmu.initialize({**base, "F_nom": f},
                          (f * c["r_b1"] + j["J1"] * alpha,
                           f * c["r_b2"] - j["J2"] * alpha * c["r_b1"] / c["r_b2"]), duration, "runup")
    try:
        d: dict[str, Any] = fmu.run(s, duration, h, outputs=("w1",) + tuple(o for o in outputs if o != "w1"),
                                    progress=progress)
    finally:
        s.freeInstance()
    d["calc"] = c
    return d


def resonance_curve(d: Mapping[str, Any], n_ref: float, bins: int = 200, lo: float | None = None,
                    hi: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """V_Σ,max against speed: the maximum of V_Sigma_max in speed bins. Returns the bin
    centres divided by n_ref (the frequency ratio N when n_ref = n_E1) and the maxima."""
    w = d["w1"]
    v = d["V_Sigma_max"]
    lo = float(w.min()) if lo is None else lo
    hi = float(w.max()) if hi is None else hi
    edges = np.linspace(lo, hi, bins + 1)
    k = np.clip(np.digitize(w, edges) - 1, 0, bins - 1)
    vmax = np.full(bins, np.nan)
    for i in range(bins):
        sel = v[k == i]
        if sel.size:
            vmax[i] = sel.max()
    centres = 0.5 * (edges[1:] + edges[:-1])
    return centres / n_ref, vmax


def steady_state(fmu: GearMeshFMU, load: float, rpm: float, t_settle: float, t_record: float,
                 params: Mapping[str, ParamValue] | None = None, h: float = 1e-5,
                 outputs: Sequence[str] = ("F_mesh", "V_Sigma", "dsigma", "F_pair_1", "F_pair_2", "F_pair_3",
                                           "tooth_1", "separated", "phi1", "w1")) -> dict[str, Any]:
    """Runs at constant speed and load until the transient has decayed, then records."""
    s, c = fmu.start(load, rpm, params=params, stop_time=t_settle + t_record, name="steady")
    try:
        fmu.run(s, t_settle, 1e-4, outputs=("phi1",))
        d: dict[str, Any] = fmu.run(s, t_settle + t_record, h, outputs=outputs, t0=t_settle)
        s.terminate()
    finally:
        s.freeInstance()
    d["calc"] = c
    d["mesh_period_rad"] = 2 * math.pi / c["z1"]
    d["rpm"] = rpm
    d["load"] = load
    return d


def settle_and_record(fmu: GearMeshFMU, load: float, rpm: float,
                      params: Mapping[str, ParamValue] | None = None, samples: int = 100,
                      record_periods: int = 12, settle_min: float = 0.05, settle_max: float = 0.5,
                      tol: float = 1e-3, most: int = 6, progress: Any = None) -> dict[str, Any]:
    """Runs at constant load (N/mm) and pinion speed (rpm) until the transient has decayed,
    then records `record_periods` mesh periods at `samples` points each.

    The transient counts as decayed when, after at least `settle_min` s, the stroboscopic
    Δσ (once per mesh period, `settle_strobed`) of the last 3·`most` + 2 periods repeats with some period of at
    most `most` mesh periods to `tol` of its peak-to-peak; at `settle_max` s it stops
    waiting (the response may be aperiodic). Returns the recorded arrays, `calc`, the
    settling time `t_settle` (s), the mesh period `t_mesh` (s), `period` (mesh periods,
    0 = not periodic) and `samples`."""
    s, c = fmu.start(load, rpm, params=params, name="steady")
    try:
        t_m = 2 * math.pi / (c["z1"] * rpm * RPM)
        t = settle_strobed(fmu, s, t_m, 0, settle_min, settle_max, tol, most, progress)
        d: dict[str, Any] = fmu.run(s, t + record_periods * t_m, t_m / samples, t0=t,
                                    outputs=("F_mesh", "V_Sigma", "dsigma", "F_pair_1", "F_pair_2", "F_pair_3",
                                             "tooth_1", "c_mesh", "phi1", "w1"))
    finally:
        s.freeInstance()
    d["calc"] = c
    d["t_settle"] = t
    d["t_mesh"] = t_m
    d["samples"] = samples
    d["period"] = response_period(d["dsigma"], samples, tol=tol, most=most)
    return d


def settle_strobed(fmu: FMU, s: FMU2Slave, t_m: float, k: int, settle_min: float, settle_max: float,
                   tol: float = 1e-3, most: int = 6, progress: Any = None) -> float:
    """Steps the slave one mesh period t_m (s) at a time from t = k t_m until the
    stroboscopic Δσ (after each step) of the last 3·`most` + 2 periods repeats with some
    period of at most `most` mesh periods to `tol` of its peak-to-peak (checked every `most`
    periods after `settle_min` s), or until `settle_max` s; returns the time reached (s).
    ModelError if the FMU refuses a step. `progress`: a tqdm bar advanced by the time."""
    vr = [fmu.vr("dsigma")]
    strobe: list[float] = []
    t = k * t_m
    window = 3 * most + 2
    while True:
        fmu.do_step(s, t, t_m)
        k += 1
        t = k * t_m
        strobe.append(s.getReal(vr)[0])
        if progress is not None:
            progress.update(t_m)
        if t >= settle_min and len(strobe) >= window and k % most == 0:
            if response_period(np.array(strobe[-window:]), 1, tol=tol, most=most,
                               scale=abs(float(np.mean(strobe[-window:]))) or 1e-12) > 0:
                break
        if t >= settle_max:
            break
    return t
