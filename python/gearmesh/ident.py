"""Identification of the paper's unstated inputs (docs/IDENTIFICATION.md).

The paper (locomotive pair, long tip relief, 50 N/mm) states response periods at 180 and
320 rpm, periodic responses at 900 and 1200 rpm, the realised stiffnesses of its Table 1 and
the optimum loads (WBlin about 700, WBHKp about 500 N/mm), but not the relief amount C_a,
where the relief starts, the backlash j_bn, the damping ratio ζ and its model, nor the rim
and web of the wheel. This module searches those inputs with the project's own tools:

* tasks are steady states at 50 N/mm at the paper's speeds (`gearmesh.runup.settle_and_record`,
  the `steady` command's measurement) and short run-ups over loads (the `sweep` command's
  measurement, `gearmesh.commands.runup_curve`), run on dask.distributed like `sweep`
  (a local cluster of 2 workers by default), each task cached under a hash of everything
  its result depends on (resumable);
* the search is staged: a factorial screening of the main inputs (C_a, relief start, ζ,
  rim for WBHKp), a one-at-a-time refinement around the best combinations of each model
  (finer C_a, ζ, j_bn, the damping model, the other discrete inputs), the optimum load of
  the finalists, and two alternative model explanations run on the finalists: a secant
  definition of the realised stiffness computed from the recorded force and deflection, and
  a mesh damper that also acts out of contact, emulated through the torque inputs;
* a cost function against the paper (Table 1 and the stated periods, `cost`).

One command reruns the whole study into docs/validation/ident/:

    .venv/bin/gearmesh-tools ident            # about 15 min of CPU on 2 workers

and `--quick` runs a seeded handful of cases (the test's form).
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from fmpy.fmi2 import FMICallException  # noqa: E402
from tqdm import tqdm  # noqa: E402

from .commands import runup_curve  # noqa: E402
from .config import RPM, ParamValue  # noqa: E402
from .fmu import GearMeshFMU, ModelError  # noqa: E402
from .runup import settle_and_record  # noqa: E402
from .sweep import _fmu_for, dask_client  # noqa: E402

__all__ = ["PAPER", "to_params", "measure_steady", "cost", "run_tasks", "study"]

LOAD = 50.0  #: N/mm, the paper's low load of Fig. 12 and Table 1
SAMPLES = 100  #: samples per mesh period
RECORD = 12  #: mesh periods recorded
SETTLE_MIN = 0.1  #: s
SETTLE_MAX = 0.4  #: s
NO_BACK_FLANKS = 10e-3  #: j_bn at or above 0.01 m switches the back flanks off

#: What the paper states (Table 1: realised stiffness c̃'_γ in N/(mm·µm) at n1 in rpm; the
#: periods of its Fig. 12 text in mesh cycles, -1 = "periodic", any period; the optimum loads
#: of its Fig. 11 text in N/mm). WBHKp: the paper says only "similar response vibrations are
#: found", so its period targets are the WBlin ones at the nearest speed and weigh half.
PAPER: dict[str, dict[str, Any]] = {
    "WBlin": {"table1": {180: 11.54, 320: 8.84, 600: 5.05, 900: 8.84, 1200: 11.7},
              "periods": {180: 3, 320: 2, 600: 1, 900: -1, 1200: -1}, "period_weight": 1.0,
              "optimum": 700.0, "speeds": [180, 320, 600, 900, 1200]},
    "WBHKp": {"table1": {180: 8.24, 310: 5.87, 900: 4.19, 1100: 7.17},
              "periods": {180: 3, 310: 2, 600: 1, 900: -1, 1100: -1, 1200: -1}, "period_weight": 0.5,
              "optimum": 500.0, "speeds": [180, 310, 600, 900, 1100, 1200]},
}
#: Table 1 within this relative error counts as reproduced (the issue's criterion).
TABLE1_TOL = 0.15
#: WBHKp optimum within this many N/mm of the paper's counts as reproduced.
OPTIMUM_TOL = 100.0
#: Loads of the optimum search (N/mm) and its run-ups.
OPT_LOADS = [300, 400, 500, 600, 700, 850, 1000]
RUNUP = {"n_from": 100.0, "n_to": 1600.0, "seconds": 3.0, "bins": 150}

#: Rim and web of the wheel (WBHKp's C_R): solid; the assumed built-up wheel of
#: docs/PRESETS.md (web 75 mm, rim 36 mm: C_R = 0.92); the thinnest ISO 6336-1 allows
#: (web 0.2 b = 30 mm, rim 1 m_n = 12 mm: C_R = 0.74).
RIMS: dict[str, dict[str, float]] = {"solid": {"b_s": 0.0, "s_R": 0.0},
                                     "web75-rim36": {"b_s": 0.075, "s_R": 0.036},
                                     "web30-rim12": {"b_s": 0.030, "s_R": 0.012}}


#: The assumed parameter sets of docs/VALIDATION.md (presets locomotive, locomotive-wbhkp).
ASSUMED: dict[str, dict[str, Any]] = {
    "WBlin": {"model": "WBlin", "C_a_um": 50, "start": "long", "zeta": 0.05},
    "WBHKp": {"model": "WBHKp", "C_a_um": 50, "start": "long", "zeta": 0.05, "rim": "web75-rim36"},
}


# --- inputs -> FMU parameters -------------------------------------------------------------------
def _relief_diameters(c_a_frac: float) -> tuple[float, float]:
    """Start diameters (m) of a relief over `c_a_frac` of the long relief's length (from the
    single contact point to the tip) for the locomotive pair (z 53/65, m_n 12 mm, 20°, x = 0,
    standard centre distance): roll lengths ρ = √(r² − r_b²) measured from the tip."""
    m, alpha, z1, z2 = 12e-3, math.radians(20.0), 53, 65
    rb1, rb2 = z1 * m / 2 * math.cos(alpha), z2 * m / 2 * math.cos(alpha)
    ra1, ra2 = z1 * m / 2 + m, z2 * m / 2 + m
    a = (z1 + z2) * m / 2
    rho1, rho2 = math.sqrt(ra1 ** 2 - rb1 ** 2), math.sqrt(ra2 ** 2 - rb2 ** 2)
    g_alpha = rho1 + rho2 - a * math.sin(alpha)
    p_b = math.pi * m * math.cos(alpha)
    length = c_a_frac * (g_alpha - p_b)
    return 2 * math.hypot(rb1, rho1 - length), 2 * math.hypot(rb2, rho2 - length)


#: The relief starts screened: the FMU's long (at the single contact point) and short (half
#: of the double contact zone) and, as "diameter", a start diameter giving 3/4 of the long
#: relief's length (d_Ca1 = 643.5 mm, d_Ca2 = 787.9 mm).
D_CA = _relief_diameters(0.75)


def to_params(inp: Mapping[str, Any]) -> dict[str, ParamValue]:
    """One combination of the study's inputs (model, C_a_um, start, zeta, damping, j_bn_mm,
    rim, C_M; frac: the relief length of start "diameter" as a fraction of the long one,
    default 0.75) as FMU parameters (SI). j_bn_mm None = no back flanks; damping "constant" uses
    the K_pair that gives the same damping as ζ at the largest single-pair stiffness
    (K_pair = 2 ζ c_single_max b / ω_s, filled in by `measure_steady` from the FMU)."""
    p: dict[str, ParamValue] = {"stiffness_model": "wb_linear" if inp["model"] == "WBlin" else "wb_nonlinear",
                                "C_a1": inp["C_a_um"] * 1e-6, "C_a2": inp["C_a_um"] * 1e-6,
                                "zeta": float(inp["zeta"])}
    start = inp.get("start", "long")
    p["relief_start1"] = p["relief_start2"] = start
    if start == "diameter":
        p["d_Ca1"], p["d_Ca2"] = _relief_diameters(float(inp.get("frac", 0.75)))
    j = inp.get("j_bn_mm", 0.4)
    p["j_bn"] = NO_BACK_FLANKS if j is None else j * 1e-3
    if inp["model"] == "WBHKp":
        p.update(RIMS[inp.get("rim", "web75-rim36")])
    if inp.get("damping", "proportional") == "constant":
        p["damping_model"] = "constant"
    if "C_M" in inp:
        p["C_M"] = float(inp["C_M"])
    return p


def label(inp: Mapping[str, Any]) -> str:
    """A readable one-line label of a combination."""
    j = inp.get("j_bn_mm", 0.4)
    start = inp.get("start", "long")
    if start == "diameter":
        start = f"diameter ({inp.get('frac', 0.75):g} of long)"
    s = (f"{inp['model']} C_a {inp['C_a_um']:g} µm {start}, ζ {inp['zeta']:g} "
         f"{inp.get('damping', 'proportional')}, j_bn {'none' if j is None else f'{j:g} mm'}")
    if inp["model"] == "WBHKp":
        s += f", rim {inp.get('rim', 'web75-rim36')}"
    if "C_M" in inp:
        s += f", C_M {inp['C_M']:g}"
    return s


# --- the measurements (run on the workers) ---------------------------------------------------
def _measures(d: Mapping[str, Any], c: Mapping[str, float], period: int, samples: int) -> dict[str, Any]:
    """Period, realised stiffnesses and contact figures of a recorded steady state."""
    n = (period if period > 0 else RECORD) * samples
    f = np.asarray(d["F_mesh"][:n])
    ds = np.asarray(d["dsigma"][:n])
    cm = np.asarray(d["c_mesh"][:n])
    drive = f > 0
    # Secant: the force a spring through Δσ = 0 would carry, F / (b Δσ), 0 out of contact.
    sec = np.where(drive & (ds > 0), f / (c["b"] * np.where(ds > 0, ds, 1.0)), 0.0)
    c_tan, c_sec = float(np.mean(cm)), float(np.mean(sec))

    def n1s(cc: float) -> float:
        return math.sqrt(max(cc, 0.0) * c["b"] / c["m_red"]) / c["z1"] / RPM

    return {"period": int(period), "c_tan": c_tan * 1e-9, "c_sec": c_sec * 1e-9, "n1s_tan": n1s(c_tan),
            "n1s_sec": n1s(c_sec), "V_max": float(np.max(d["V_Sigma"][:n])),
            "separated": float(np.mean(~drive & (f >= 0))), "F_min_kN": float(np.min(f) / 1e3),
            "dsigma_min_um": float(np.min(ds) * 1e6), "n_E1_rpm": c["n_E1"] / RPM}


def measure_steady(fmu: GearMeshFMU, params: Mapping[str, ParamValue], rpm: float, load: float = LOAD,
                   damping: str = "proportional") -> dict[str, Any]:
    """The steady state at `load` and `rpm` as the `steady` command measures it (settled
    until periodic or SETTLE_MAX, RECORD mesh periods at SAMPLES points) and its measures."""
    params = dict(params)
    if damping == "constant":
        s, c = fmu.start(load, rpm, params={**params, "damping_model": "stiffness_proportional"})
        s.freeInstance()
        params["K_pair"] = 2 * float(params["zeta"]) * c["c_single_max"] * c["b"] / c["omega_s"]
    d = settle_and_record(fmu, load, rpm, params, samples=SAMPLES, record_periods=RECORD,
                          settle_min=SETTLE_MIN, settle_max=SETTLE_MAX)
    out = _measures(d, d["calc"], d["period"], SAMPLES)
    out["t_settle"] = d["t_settle"]
    return out


def measure_steady_always_damped(fmu: GearMeshFMU, params: Mapping[str, ParamValue], rpm: float,
                                 zeta_ext: float, load: float = LOAD, per_mesh: int = 50) -> dict[str, Any]:
    """Alternative model: a viscous damper on the line of action that acts at all times, in
    contact and out of it (the paper's one-mass equation m Δσ'' + d Δσ' + ... with d
    constant), added to the FMU's contact damping. Emulated through the inputs: every
    1/`per_mesh` mesh period the damper force F_d = d·(r_b1 ω1 − r_b2 ω2), d = 2 ζ_ext m_red
    ω_s, is taken off both torques (T1 − F_d r_b1, T2 − F_d r_b2), zero-order hold. F_nom is
    fixed to the nominal force so that V_Σ keeps its reference. Settles SETTLE_MAX·0.75 s."""
    s, c = fmu.start(load, rpm, params=params, name="always-damped")
    try:
        f_n = load * 1e3 * c["b"]
        t1, t2 = f_n * c["r_b1"], f_n * c["r_b2"]
        d_ext = 2 * zeta_ext * c["m_red"] * c["omega_s"]
        t_m = 2 * math.pi / (c["z1"] * rpm * RPM)
        vr_in = [fmu.vr("T1"), fmu.vr("T2")]
        vr_w = [fmu.vr("w1"), fmu.vr("w2")]
        names = ("F_mesh", "V_Sigma", "dsigma", "c_mesh")
        vr_out = [fmu.vr(x) for x in names]
        h = t_m / per_mesh
        n_settle = int(math.ceil(0.75 * SETTLE_MAX / t_m)) * per_mesh
        rows: list[list[float]] = []
        t = 0.0
        for k in range(n_settle + RECORD * per_mesh):
            w1, w2 = s.getReal(vr_w)
            fd = d_ext * (c["r_b1"] * w1 - c["r_b2"] * w2)
            s.setReal(vr_in, [t1 - fd * c["r_b1"], t2 - fd * c["r_b2"]])
            try:
                s.doStep(t, h)
            except FMICallException as e:
                raise ModelError(f"at t = {t:.6g} s: " + fmu.last_error(str(e))) from None
            t = (k + 1) * h
            if k >= n_settle:
                rows.append(list(s.getReal(vr_out)))
    finally:
        s.freeInstance()
    arr = np.array(rows)
    d = {n: arr[:, i] for i, n in enumerate(names)}
    d["V_Sigma"] = d["F_mesh"] / f_n
    from .metrics import response_period

    p = response_period(d["dsigma"], per_mesh)
    out = _measures(d, c, p, per_mesh)
    out["zeta_ext"] = zeta_ext
    return out


def measure_steady_kicked(fmu: GearMeshFMU, params: Mapping[str, ParamValue], rpm: float, kick: float,
                          load: float = LOAD) -> dict[str, Any]:
    """Another start: both torques are raised by the factor 1 + `kick` for the first mesh
    period (kick = −1: unloaded), which disturbs Δσ but not the speed (T1/r_b1 − T2/r_b2 stays
    0, so the rigid-body momentum J1 ω1/r_b1 + J2 ω2/r_b2 is unchanged); then the response
    is settled and measured as in `measure_steady`. Finds responses that coexist with the one
    reached from the static equilibrium."""
    from .metrics import response_period

    s, c = fmu.start(load, rpm, params=params, name="kicked")
    try:
        f_n = load * 1e3 * c["b"]
        t1, t2 = f_n * c["r_b1"], f_n * c["r_b2"]
        vr_in = [fmu.vr("T1"), fmu.vr("T2")]
        t_m = 2 * math.pi / (c["z1"] * rpm * RPM)
        s.setReal(vr_in, [t1 * (1 + kick), t2 * (1 + kick)])
        s.doStep(0.0, t_m)
        s.setReal(vr_in, [t1, t2])
        vr = [fmu.vr("dsigma")]
        strobe: list[float] = []
        k, t = 1, t_m
        while True:
            try:
                s.doStep(t, t_m)
            except FMICallException as e:
                raise ModelError(f"at t = {t:.6g} s: " + fmu.last_error(str(e))) from None
            k += 1
            t = k * t_m
            strobe.append(s.getReal(vr)[0])
            if t >= SETTLE_MIN and len(strobe) >= 20 and k % 6 == 0:
                w = np.array(strobe[-20:])
                if response_period(w, 1, tol=1e-3, most=6, scale=abs(float(np.mean(w))) or 1e-12) > 0:
                    break
            if t >= SETTLE_MAX:
                break
        d = fmu.run(s, t + RECORD * t_m, t_m / SAMPLES, t0=t, outputs=("F_mesh", "V_Sigma", "dsigma", "c_mesh"))
    finally:
        s.freeInstance()
    p = response_period(d["dsigma"], SAMPLES)
    out = _measures(d, c, p, SAMPLES)
    out["kick"] = kick
    return out


def measure_optimum(fmu: GearMeshFMU, params: Mapping[str, ParamValue], load: float) -> dict[str, Any]:
    """A short run-up at `load` (RUNUP): the mean and the peak of the resonance curve."""
    step = 2 * math.pi / (53 * RUNUP["n_to"] * RPM) / 4
    r = runup_curve(fmu, params, load, RUNUP["n_from"], RUNUP["n_to"], RUNUP["seconds"], step,
                    int(RUNUP["bins"]), progress=False)
    v = np.asarray(r["V_Sigma_max"], float)
    return {"mean_V": float(np.nanmean(v)), "peak_V": float(np.nanmax(v)),
            "peak_rpm": float(np.asarray(r["n1_rpm"])[int(np.nanargmax(v))])}


def run_task(task: Mapping[str, Any], fmu_sha: str, fmu_data: bytes | None = None) -> dict[str, Any]:
    """One task on a worker: {"kind": "steady"|"always"|"runup", "inp": ..., "rpm"/"load"/"zeta_ext"}."""
    fmu = _fmu_for(fmu_sha, fmu_data, None)
    inp = task["inp"]
    prm = to_params(inp)
    t0 = time.process_time()
    try:
        if task["kind"] == "steady":
            res = measure_steady(fmu, prm, task["rpm"], damping=inp.get("damping", "proportional"))
        elif task["kind"] == "kicked":
            res = measure_steady_kicked(fmu, prm, task["rpm"], task["kick"])
        elif task["kind"] == "always":
            res = measure_steady_always_damped(fmu, prm, task["rpm"], task["zeta_ext"])
        else:
            res = measure_optimum(fmu, prm, task["load"])
        res["error"] = None
    except ModelError as e:
        res = {"error": str(e)}
    res["cpu_s"] = time.process_time() - t0
    res["pid"] = os.getpid()
    return res


def task_key(task: Mapping[str, Any], fmu_sha: str) -> str:
    """Cache key: a hash of the task, the FMU and the measurement settings."""
    spec = json.dumps({"task": task, "fmu": fmu_sha, "settings": [LOAD, SAMPLES, RECORD, SETTLE_MIN,
                                                                  SETTLE_MAX, RUNUP, 2]},
                      sort_keys=True, default=str)
    return hashlib.sha256(spec.encode()).hexdigest()[:16]


def run_tasks(tasks: Sequence[Mapping[str, Any]], fmu_path: Path, cache: Path, workers: int = 2,
              scheduler: str | None = None, serial: bool = False, progress: bool = True,
              desc: str = "ident") -> list[dict[str, Any]]:
    """Runs the tasks (cached ones skipped) on dask.distributed (or here with `serial`);
    returns their results in order."""
    cache.mkdir(parents=True, exist_ok=True)
    data = Path(fmu_path).read_bytes()
    sha = hashlib.sha256(data).hexdigest()
    keys = [task_key(t, sha) for t in tasks]
    todo = {k: t for k, t in zip(keys, tasks) if not (cache / f"{k}.json").exists()}
    bar = tqdm(total=len(todo), desc=desc, unit="case", disable=not progress or not todo, leave=False)

    def store(k: str, res: Mapping[str, Any]) -> None:
        tmp = cache / f"{k}.tmp"
        tmp.write_text(json.dumps({"task": todo[k], "result": res}, default=str))
        os.replace(tmp, cache / f"{k}.json")
        bar.update()

    if todo and serial:
        for k, t in todo.items():
            store(k, run_task(t, sha, data))
    elif todo:
        from dask.distributed import as_completed

        with dask_client(scheduler, workers) as client:
            blob = client.scatter(data, broadcast=True)
            futs = {client.submit(run_task, t, sha, blob, key=f"ident-{k}", pure=False): k for k, t in todo.items()}
            for fut in as_completed(futs):
                store(futs[fut], fut.result())
    bar.close()
    return [json.loads((cache / f"{k}.json").read_text())["result"] for k in keys]


# --- the cost function ---------------------------------------------------------------------
def cost(model: str, steady: Mapping[int, Mapping[str, Any]], stiffness: str = "tan",
         optimum: float | None = None) -> dict[str, Any]:
    """Cost of one combination against the paper.

    J = S + P + O with S = mean over Table 1 of (ln(c̃/c̃_paper) / ln 1.15)² (1 = a typical
    error of 15 %), P = the weighted number of stated periods missed (a "periodic" target is
    missed when no period up to 6 mesh cycles is found), O = ((optimum − paper)/100 N/mm)²
    when the optimum load is known. `stiffness` "tan" is the project's realised stiffness
    (mean tangent stiffness c_mesh), "sec" the secant alternative."""
    ref = PAPER[model]
    errs = {}
    for rpm, c_p in ref["table1"].items():
        r = steady.get(rpm)
        c = r.get(f"c_{stiffness}") if r and not r.get("error") else None
        errs[rpm] = (c / c_p - 1.0) if c and c > 0 else float("inf")
    s = float(np.mean([(math.log1p(e) / math.log1p(TABLE1_TOL)) ** 2 if math.isfinite(e) else 100.0
                       for e in errs.values()]))
    missed = []
    for rpm, want in ref["periods"].items():
        r = steady.get(rpm)
        got = r.get("period", 0) if r and not r.get("error") else 0
        if (want == -1 and got <= 0) or (want > 0 and got != want):
            missed.append(rpm)
    p = ref["period_weight"] * len(missed)
    o = 0.0 if optimum is None else ((optimum - ref["optimum"]) / 100.0) ** 2
    table_ok = all(math.isfinite(e) and abs(e) <= TABLE1_TOL for e in errs.values())
    periods_ok = not missed if model == "WBlin" else True
    opt_ok = None if optimum is None else abs(optimum - ref["optimum"]) <= (OPTIMUM_TOL if model == "WBHKp" else 150)
    return {"J": s + p + o, "S": s, "P": p, "O": o, "table1_rel_err": errs, "periods_missed": missed,
            "table1_ok": table_ok, "periods_ok": periods_ok, "optimum_ok": opt_ok,
            "reproduced": bool(table_ok and periods_ok and (opt_ok is not False))}


def _speed_score(model: str, rpm: int, r: Mapping[str, Any], stiffness: str) -> float:
    """One speed's share of `cost`: its period miss (weighted) plus its Table 1 term."""
    ref = PAPER[model]
    if r.get("error"):
        return 1e9
    want, got = ref["periods"].get(rpm), r.get("period", 0)
    miss = want is not None and ((want == -1 and got <= 0) or (want > 0 and got != want))
    s = ref["period_weight"] * miss
    c_p = ref["table1"].get(rpm)
    c = r.get(f"c_{stiffness}", 0.0)
    if c_p is not None:
        s += ((math.log(c / c_p) / math.log1p(TABLE1_TOL)) ** 2 if c > 0 else 100.0) / len(ref["table1"])
    return float(s)


def optimum_load(loads: Sequence[float], mean_v: Sequence[float]) -> float:
    """The load of the smallest mean V_Σ,max; a parabola through it and its neighbours
    refines it between the grid loads (clipped to them)."""
    i = int(np.argmin(mean_v))
    if 0 < i < len(loads) - 1:
        x, y = np.asarray(loads[i - 1:i + 2], float), np.asarray(mean_v[i - 1:i + 2], float)
        a, b, _ = np.polyfit(x, y, 2)
        if a > 0:
            return float(np.clip(-b / (2 * a), x[0], x[2]))
    return float(loads[i])


# --- the staged search ------------------------------------------------------------------------
def screening_grid(quick: bool) -> list[dict[str, Any]]:
    """Stage 1: factorial over the main inputs (C_a, relief start, ζ; rim for WBHKp)."""
    if quick:
        return [{"model": "WBlin", "C_a_um": c, "start": "long", "zeta": 0.05} for c in (10, 30, 50)]
    out = []
    for c in (20, 30, 40, 50, 60, 70, 85, 100):
        for start in ("long", "short", "diameter"):
            for z in (0.01, 0.02, 0.05, 0.1):
                out.append({"model": "WBlin", "C_a_um": c, "start": start, "zeta": z})
                if z == 0.02:  # WBHKp costs 1.5 times more per case: three damping levels
                    continue
                for rim in RIMS:
                    out.append({"model": "WBHKp", "C_a_um": c, "start": start, "zeta": z, "rim": rim})
    return out


def refinement_around(best: Mapping[str, Any]) -> dict[str, list[dict[str, Any]]]:
    """Stage 2: one input at a time around a combination: {input: [combinations]}."""
    c0 = best["C_a_um"]
    axes: dict[str, list[Any]] = {
        "C_a_um": sorted({max(5, c0 + d) for d in (-10, -6, -4, -2, 0, 2, 4, 6, 10)} | {20, 50, 100}),
        "start": ["long", "short", "diameter"],
        "zeta": [0.01, 0.015, 0.02, 0.03, 0.05, 0.07, 0.1],
        "damping": ["proportional", "constant"],
        "j_bn_mm": [0.1, 0.2, 0.4, 1.0, None],
        "C_M": [0.6, 0.7, 0.8, 0.9, 1.0],
    }
    if best["model"] == "WBHKp":
        axes["rim"] = list(RIMS)
    if best.get("start", "long") == "diameter":
        axes["frac"] = [0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9]
    return {k: [{**best, k: v} for v in vals] for k, vals in axes.items()}


def _steady_tasks(combos: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    return [{"kind": "steady", "inp": dict(c), "rpm": rpm} for c in combos for rpm in PAPER[c["model"]]["speeds"]]


def _canon(inp: Mapping[str, Any]) -> str:
    d = dict(inp)
    d.setdefault("start", "long")
    d.setdefault("damping", "proportional")
    d.setdefault("j_bn_mm", 0.4)
    if d.get("C_M") == 0.8:
        del d["C_M"]
    if d.get("frac") == 0.75:
        del d["frac"]
    if d["model"] == "WBHKp":
        d.setdefault("rim", "web75-rim36")
    return json.dumps(d, sort_keys=True)


def _evaluate(combos: Sequence[Mapping[str, Any]], results: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Groups the steady results per combination and costs them under both stiffness definitions."""
    it = iter(results)
    rows = []
    for c in combos:
        steady = {rpm: next(it) for rpm in PAPER[c["model"]]["speeds"]}
        rows.append({"inp": dict(c), "label": label(c), "steady": steady,
                     "cost_tan": cost(c["model"], steady, "tan"), "cost_sec": cost(c["model"], steady, "sec")})
    return rows


def _row_csv(r: Mapping[str, Any]) -> list[Any]:
    i = r["inp"]
    j = i.get("j_bn_mm", 0.4)
    start = i.get("start", "long") + (f" {i.get('frac', 0.75):g}" if i.get("start") == "diameter" else "")
    cells = [i["model"], i["C_a_um"], start, i["zeta"], i.get("damping", "proportional"),
             "none" if j is None else j, i.get("rim", "") if i["model"] == "WBHKp" else "", i.get("C_M", 0.8)]
    for rpm in (180, 310, 320, 600, 900, 1100, 1200):
        s = r["steady"].get(rpm)
        cells += ["", "", ""] if s is None else [s.get("period", ""), round(s.get("c_tan", float("nan")), 3),
                                                 round(s.get("c_sec", float("nan")), 3)]
    for k in ("cost_tan", "cost_sec"):
        cells += [round(r[k]["J"], 3), round(r[k]["S"], 3), r[k]["P"]]
    cells.append(r.get("optimum", ""))
    return cells


CSV_HEAD = (["model", "C_a_um", "relief_start", "zeta", "damping", "j_bn_mm", "rim", "C_M"]
            + [f"{q}_{rpm}" for rpm in (180, 310, 320, 600, 900, 1100, 1200) for q in ("period", "c_tan", "c_sec")]
            + ["J_tan", "S_tan", "P_tan", "J_sec", "S_sec", "P_sec", "optimum_N_per_mm"])


def _write_rows(path: Path, rows: Sequence[Mapping[str, Any]]) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(CSV_HEAD)
        for r in rows:
            w.writerow(_row_csv(r))


def _best(rows: Sequence[dict[str, Any]], model: str, k: int, key: str = "cost_tan") -> list[dict[str, Any]]:
    out: list[dict[str, Any]] = []
    seen: set[str] = set()
    if k <= 0:
        return out
    for r in sorted((r for r in rows if r["inp"]["model"] == model), key=lambda r: r[key]["J"]):
        c = _canon(r["inp"])
        if c not in seen:
            seen.add(c)
            out.append(r)
        if len(out) == k:
            break
    return out


def _sensitivity_plot(path: Path, model: str, best: Mapping[str, Any],
                      axes: Mapping[str, Sequence[Mapping[str, Any]]]) -> None:
    names = list(axes)
    fig, axs = plt.subplots(1, len(names), figsize=(3.1 * len(names), 3.6), sharey=True)
    for ax, name in zip(np.atleast_1d(axs), names):
        rows = axes[name]
        xs = [("none" if r["inp"].get(name, 0.4 if name == "j_bn_mm" else None) is None else
               str(r["inp"].get(name))) for r in rows]
        for key, style, lab in (("cost_tan", "o-", "c̃ tangent (project)"), ("cost_sec", "s--", "c̃ secant")):
            ax.plot(range(len(rows)), [min(r[key]["J"], 30) for r in rows], style, ms=4, label=lab)
        ax.plot(range(len(rows)), [r["cost_tan"]["P"] for r in rows], "k:", lw=0.8, label="periods missed (P)")
        ax.set_xticks(range(len(rows)))
        ax.set_xticklabels(xs, rotation=60, fontsize=7)
        ax.set_title(name, fontsize=9)
        ax.grid(alpha=0.3)
    np.atleast_1d(axs)[0].set_ylabel("cost J (clipped at 30)")
    np.atleast_1d(axs)[0].legend(fontsize=7)
    fig.suptitle(f"Sensitivity around the best {model}: {label(best)}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _fit_key(key: str) -> Callable[[Mapping[str, Any]], float]:
    """Sort key: Table 1 and periods only (S + P of `key`), without the optimum."""
    def f(r: Mapping[str, Any]) -> float:
        return float(r[key]["S"] + r[key]["P"])
    return f


def _table1_plot(path: Path, model: str, best: Sequence[Mapping[str, Any]],
                 assumed: Mapping[str, Any] | None) -> None:
    """Table 1 of the paper against the realised stiffness (both definitions) of the closest
    combinations (smallest S + P with each definition) and of the assumed set, with the 15 %
    band; the periods are written at the points."""
    ref = PAPER[model]
    speeds = ref["speeds"]
    fig, ax = plt.subplots(figsize=(8, 4.6))
    tx = sorted(ref["table1"])
    ty = [ref["table1"][r] for r in tx]
    ax.fill_between(tx, [y / (1 + TABLE1_TOL) for y in ty], [y * (1 + TABLE1_TOL) for y in ty],
                    color="0.85", label="paper ±15 %")
    ax.plot(tx, ty, "ks-", lw=2, label="paper, Table 1")
    rows = ([("assumed set", assumed)] if assumed else []) + [(f"closest {i + 1}", b) for i, b in enumerate(best)]
    for name, r in rows:
        for key, style in (("tan", "o-"), ("sec", "^--")):
            ys = [r["steady"][s].get(f"c_{key}", np.nan) for s in speeds]
            line = ax.plot(speeds, ys, style, ms=5, lw=1, label=f"{name}, {key}: {r['label'][len(model) + 1:]}")[0]
            if key == "tan":
                for s, y in zip(speeds, ys):
                    ax.annotate(str(r["steady"][s].get("period", "")), (s, y), textcoords="offset points",
                                xytext=(3, 4), fontsize=7, color=line.get_color())
    ax.set_xlabel("n1 (rpm)")
    ax.set_ylabel("realised stiffness c̃'_γ (N/(mm·µm))")
    ax.set_title(f"{model}, 50 N/mm: Table 1 and the identified sets (numbers: period, mesh cycles; 0 = none)",
                 fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _str_keys(d: Mapping[Any, Any]) -> dict[str, Any]:
    return {str(k): v for k, v in d.items()}


def _brief_cost(c: Mapping[str, Any]) -> dict[str, Any]:
    return {**c, "table1_rel_err": _str_keys(c["table1_rel_err"])}


def _brief(r: Mapping[str, Any]) -> dict[str, Any]:
    return {"label": r["label"], "inp": r["inp"], "optimum_N_per_mm": r.get("optimum"),
            "optimum_curve": _str_keys(r.get("optimum_curve", {})), "steady": _str_keys(r["steady"]),
            "cost_tan": _brief_cost(r["cost_tan"]), "cost_sec": _brief_cost(r["cost_sec"])}


def _brief_start(s: Mapping[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {"label": s["label"], "inp": s["inp"]}
    for k in ("tan", "sec"):
        out[f"any_{k}"] = {**_brief_cost(s["any"][k]["cost"]), "steady": _str_keys(s["any"][k]["steady"])}
        out[f"per_start_J_{k}"] = {str(q): v[k]["J"] for q, v in s["per_start"].items()}
    return out


def _starts_stage(model: str, cands: Sequence[dict[str, Any]], kicks: Sequence[float],
                  run: Callable[[Sequence[Mapping[str, Any]], str], list[dict[str, Any]]]) -> list[dict[str, Any]]:
    """Every candidate at every speed of the model from the equilibrium and from every kick:
    the cost per start (the same start at all speeds) and with the best start per speed."""
    speeds = PAPER[model]["speeds"]
    base = run(_steady_tasks(cands), f"starts {model} (equilibrium)")
    tasks = [{"kind": "kicked", "inp": c, "rpm": rpm, "kick": k} for c in cands for rpm in speeds for k in kicks]
    res = run(tasks, f"starts {model}")
    out: list[dict[str, Any]] = []
    for i, c in enumerate(cands):
        resp: dict[int, list[dict[str, Any]]] = {}
        for j, rpm in enumerate(speeds):
            n = i * len(speeds) + j
            resp[rpm] = [{**base[n], "kick": 0.0}] + res[n * len(kicks):(n + 1) * len(kicks)]
        per_start: dict[float, dict[str, Any]] = {}
        for q, k in enumerate([0.0, *kicks]):
            st = {rpm: rs[q] for rpm, rs in resp.items()}
            per_start[k] = {"tan": cost(model, st, "tan"), "sec": cost(model, st, "sec"), "steady": st}
        anyc: dict[str, dict[str, Any]] = {}
        for key in ("tan", "sec"):
            chosen = {}
            for rpm, rs in resp.items():
                scores = [_speed_score(model, rpm, r, key) for r in rs]
                chosen[rpm] = rs[int(np.argmin(scores))]
            anyc[key] = {"cost": cost(model, chosen, key), "steady": chosen}
        out.append({"inp": c, "label": label(c), "per_start": per_start, "any": anyc})

    def best_j(s: Mapping[str, Any]) -> float:
        return float(min(s["any"]["tan"]["cost"]["J"], s["any"]["sec"]["cost"]["J"]))

    out.sort(key=best_j)
    return out


def _cell(r: Mapping[str, Any], kick: bool = False) -> str:
    s = f"{r.get('period', '')}/{r.get('c_tan', 0):.2f}/{r.get('c_sec', 0):.2f}"
    return s + (f" (kick {r.get('kick', 0):g})" if kick else "")


def _start_rows(model: str, s: Mapping[str, Any]) -> list[list[Any]]:
    speeds = PAPER[model]["speeds"]
    sp = "/".join(map(str, speeds))
    rows: list[list[Any]] = []
    for k, v in s["per_start"].items():
        rows.append([model, s["label"], f"kick {k:g}", sp] + [_cell(v["steady"][r]) for r in speeds]
                    + [""] * (6 - len(speeds)) + [round(v["tan"]["J"], 3), round(v["sec"]["J"], 3)])
    for key in ("tan", "sec"):
        a = s["any"][key]
        j = round(a["cost"]["J"], 3)
        rows.append([model, s["label"], f"best start per speed ({key})", sp]
                    + [_cell(a["steady"][r], True) for r in speeds] + [""] * (6 - len(speeds))
                    + ([j, ""] if key == "tan" else ["", j]))
    return rows


def study(out: Path | str, fmu_path: Path, workers: int = 2, scheduler: str | None = None,
          serial: bool = False, quick: bool = False, progress: bool = True,
          log: Callable[[str], None] = print) -> dict[str, Any]:
    """The staged identification; writes screening.csv, refinement.csv, optimum.csv,
    alternatives.csv, ident.json and sensitivity_<model>.png into `out`; returns ident.json."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cache = out / "cases"
    t_wall = time.time()
    cpu = 0.0

    def run(tasks: Sequence[Mapping[str, Any]], desc: str) -> list[dict[str, Any]]:
        nonlocal cpu
        res = run_tasks(tasks, fmu_path, cache, workers, scheduler, serial, progress, desc)
        cpu += sum(r.get("cpu_s", 0.0) for r in res)
        return res

    # Stage 1: screening.
    combos = screening_grid(quick)
    rows1 = _evaluate(combos, run(_steady_tasks(combos), "screening"))
    _write_rows(out / "screening.csv", rows1)
    models = ["WBlin"] if quick else ["WBlin", "WBHKp"]
    summary: dict[str, Any] = {"command": "gearmesh-tools ident" + (" --quick" if quick else ""),
                               "paper": {m: {k: (v if not isinstance(v, dict) else {str(a): b for a, b in v.items()})
                                             for k, v in PAPER[m].items()} for m in models},
                               "screening_cases": len(combos), "models": {}}
    all_rows = list(rows1)
    # Stage 2: refinement around the best (by either stiffness definition).
    n_ref = 1 if quick else 2
    sens: dict[str, Any] = {}
    for m in models:
        centres = _best(rows1, m, n_ref, "cost_tan") + _best(rows1, m, 1, "cost_sec")
        for ci, cen in enumerate(centres[: (1 if quick else 3)]):
            ax = refinement_around(cen["inp"])
            if quick:
                ax = {"zeta": ax["zeta"][3:6:2], "j_bn_mm": ax["j_bn_mm"][2::2]}
            flat = [c for v in ax.values() for c in v]
            rows = _evaluate(flat, run(_steady_tasks(flat), f"refine {m} {ci + 1}"))
            all_rows += rows
            it = iter(rows)
            grouped = {k: [next(it) for _ in v] for k, v in ax.items()}
            if ci == 0:
                sens[m] = (cen["inp"], grouped)
    _write_rows(out / "refinement.csv", all_rows[len(rows1):])
    for m in models:
        if m in sens:
            _sensitivity_plot(out / f"sensitivity_{m}.png", m, *sens[m])
    # Stage 3: the optimum load of the finalists.
    finalists = {m: _best(all_rows, m, 1 if quick else 3, "cost_tan")
                 + _best(all_rows, m, 0 if quick else 1, "cost_sec") for m in models}
    opt_rows = []
    loads = OPT_LOADS[2:5] if quick else OPT_LOADS
    assumed_rows: dict[str, dict[str, Any]] = {}
    for m in models:
        fins = list({_canon(r["inp"]): r for r in finalists[m]}.values())
        # The assumed set of docs/VALIDATION.md beside the finalists (not in the quick form).
        found = [r for r in rows1 if _canon(r["inp"]) == _canon(ASSUMED[m])]
        if found and not quick:
            assumed_rows[m] = found[0]
            if _canon(ASSUMED[m]) not in {_canon(r["inp"]) for r in fins}:
                fins.append(found[0])
        tasks = [{"kind": "runup", "inp": r["inp"], "load": float(ld)} for r in fins for ld in loads]
        res = run(tasks, f"optimum {m}")
        for i, r in enumerate(fins):
            mv = [x["mean_V"] for x in res[i * len(loads):(i + 1) * len(loads)]]
            r["optimum"] = round(optimum_load(loads, mv), 1)
            r["optimum_curve"] = dict(zip(loads, mv))
            for key in ("cost_tan", "cost_sec"):
                r[key] = cost(m, r["steady"], key[-3:], r["optimum"])
            opt_rows.append([m, r["label"], r["optimum"]] + [round(v, 4) for v in mv])
        finalists[m] = sorted(fins, key=lambda r: r["cost_tan"]["J"])
    for m in models:
        mine = [r for r in all_rows if r["inp"]["model"] == m]
        closest = [min(mine, key=_fit_key(k)) for k in ("cost_tan", "cost_sec")]
        _table1_plot(out / f"table1_{m}.png", m, list({_canon(r["inp"]): r for r in closest}.values()),
                     assumed_rows.get(m))
    with open(out / "optimum.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["model", "combination", "optimum_N_per_mm"] + [f"mean_V_Sigma_max_{ld}" for ld in loads])
        w.writerows(opt_rows)
    # Stage 4: a damper that acts also out of contact, on the best of each model.
    alt_rows = []
    alternatives: dict[str, Any] = {}
    zetas = [0.05] if quick else [0.02, 0.05, 0.1]
    for m in models:
        base = finalists[m][0]
        combos_a = [(dict(base["inp"]), z) for z in zetas]
        tasks = [{"kind": "always", "inp": c, "rpm": rpm, "zeta_ext": z}
                 for c, z in combos_a for rpm in PAPER[m]["speeds"]]
        res = run(tasks, f"always-damped {m}")
        it = iter(res)
        alternatives[m] = []
        for c, z in combos_a:
            steady = {rpm: next(it) for rpm in PAPER[m]["speeds"]}
            ct, cs = cost(m, steady, "tan"), cost(m, steady, "sec")
            alternatives[m].append({"zeta_ext": z, "inp": c, "steady": steady, "cost_tan": ct, "cost_sec": cs})
            alt_rows.append([m, label(c), z] + [f"{steady[r].get('period', '')}/{steady[r].get('c_tan', 0):.2f}"
                                                for r in PAPER[m]["speeds"]] + [round(ct["J"], 3), round(cs["J"], 3)])
    with open(out / "alternatives.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["model", "combination", "zeta_out_of_contact", "period/c_tan at the model's speeds",
                    "", "", "", "", "", "J_tan", "J_sec"])
        w.writerows(alt_rows)

    # Stage 5: other starts. The steady states above start from the static equilibrium; a
    # load pulse in the first mesh period (measure_steady_kicked) can end on another response
    # that coexists at the same speed. First a multi-start screen of WBlin at the two speeds
    # with stated periods, then every candidate at all speeds from every start.
    kicks = [-1.0, 1.0] if quick else [-1.0, 1.0, 3.0]
    starts: dict[str, list[dict[str, Any]]] = {}
    start_rows: list[list[Any]] = []
    for m in models:
        cands: dict[str, dict[str, Any]] = {}
        pool = (finalists[m] + _best(all_rows, m, 0 if quick else 6, "cost_tan")
                + _best(all_rows, m, 0 if quick else 2, "cost_sec"))
        for r in pool:
            cands.setdefault(_canon(r["inp"]), dict(r["inp"]))
        if m == "WBlin" and not quick:
            scr = [c for c in combos if c["model"] == m]
            two = [rpm for rpm, want in PAPER[m]["periods"].items() if want > 1]
            tasks = [{"kind": "kicked", "inp": c, "rpm": rpm, "kick": k} for c in scr for rpm in two for k in kicks]
            hit: dict[str, set[int]] = {}
            for tk, r in zip(tasks, run(tasks, "starts screen")):
                if r.get("period") == PAPER[m]["periods"][tk["rpm"]]:
                    hit.setdefault(_canon(tk["inp"]), set()).add(tk["rpm"])
            screen_cost = {_canon(r["inp"]): r["cost_tan"]["J"] for r in rows1}
            for k in sorted(hit, key=lambda k: (-len(hit[k]), screen_cost.get(k, 1e9)))[:8]:
                cands.setdefault(k, json.loads(k))
        starts[m] = _starts_stage(m, list(cands.values()), kicks, run)
        for s in starts[m]:
            start_rows += _start_rows(m, s)
    with open(out / "starts.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["model", "combination", "start", "speeds_rpm"]
                   + [f"period/c_tan/c_sec at speed {i + 1}" for i in range(6)] + ["J_tan", "J_sec"])
        w.writerows(start_rows)
    # Stage 6: a targeted search for the period 3 at 180 rpm (WBlin), where the refinement
    # found separated, aperiodic states: shorter diameter reliefs, small damping, four starts.
    if not quick:
        hunt = [{"model": "WBlin", "C_a_um": c, "start": "diameter", "frac": f, "zeta": z}
                for c in (30, 40, 50, 60) for f in (0.55, 0.6, 0.65, 0.7) for z in (0.005, 0.01, 0.02, 0.03)]
        tasks = ([{"kind": "steady", "inp": c, "rpm": 180} for c in hunt]
                 + [{"kind": "kicked", "inp": c, "rpm": 180, "kick": k} for c in hunt for k in kicks])
        res = run(tasks, "period-3 search")
        counts: dict[str, int] = {}
        hits3: dict[str, dict[str, Any]] = {}
        with open(out / "period3_search.csv", "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["C_a_um", "frac", "zeta", "start_kick", "period_180", "c_tan_180", "c_sec_180", "separated"])
            for tk, r in zip(tasks, res):
                hi: dict[str, Any] = dict(tk["inp"])  # type: ignore[call-overload]
                w.writerow([hi["C_a_um"], hi["frac"], hi["zeta"], tk.get("kick", 0.0), r.get("period"),
                            round(r.get("c_tan", float("nan")), 3), round(r.get("c_sec", float("nan")), 3),
                            round(r.get("separated", float("nan")), 3)])
                counts[str(r.get("period"))] = counts.get(str(r.get("period")), 0) + 1
                if r.get("period") == 3:
                    hits3.setdefault(_canon(hi), dict(hi))
        # Every set with a period 3 at 180 rpm, at all speeds from all starts.
        full = _starts_stage("WBlin", list(hits3.values()), kicks, run)
        with open(out / "starts.csv", "a", newline="") as fh:
            csv.writer(fh).writerows([row for s in full for row in _start_rows("WBlin", s)])
        summary["period3_search_180rpm"] = {"cases": len(tasks), "periods_found": counts,
                                            "period3_sets_all_speeds": [_brief_start(s) for s in full]}
    for m in models:
        summary["models"][m] = {
            "best_tan": [_brief(r) for r in finalists[m]],
            "best_sec": [_brief(r) for r in sorted(finalists[m], key=lambda r: r["cost_sec"]["J"])][:3],
            "screening_best": [_brief(r) for r in _best(rows1, m, 5, "cost_tan")],
            "always_damped": [{"zeta_ext": a["zeta_ext"], "steady": _str_keys(a["steady"]),
                               "J_tan": a["cost_tan"]["J"], "J_sec": a["cost_sec"]["J"],
                               "periods_missed": a["cost_tan"]["periods_missed"]} for a in alternatives[m]],
            "reproduced": any(r["cost_tan"]["reproduced"] or r["cost_sec"]["reproduced"] for r in finalists[m]),
            "starts_best": [_brief_start(s) for s in starts[m][:5]],
            "assumed": _brief(assumed_rows[m]) if m in assumed_rows else None,
        }
    summary["cpu_s"] = round(cpu, 1)
    summary["wall_s"] = round(time.time() - t_wall, 1)
    summary["tasks"] = len(list(cache.glob("*.json")))
    (out / "ident.json").write_text(json.dumps(summary, indent=1, default=str))
    log(f"ident: {summary['tasks']} cases, {summary['cpu_s']} s CPU in the tasks, {summary['wall_s']} s wall")
    return summary
