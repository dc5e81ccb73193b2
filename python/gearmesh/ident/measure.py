"""The measurements of the identification, run on the workers: steady states at the paper's
speeds (as the `steady` command measures them, and two alternative starts and dampers), short
run-ups for the optimum load; `run_tasks` runs them cached on dask (`gearmesh.runner`)."""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..commands import runup_curve
from ..config import RPM, ParamValue
from ..fmu import GearMeshFMU, ModelError
from ..metrics import response_period
from ..runner import NO_RECORD, FmuBytes, atomic_write, run_cached, worker_fmu
from ..runup import settle_and_record, settle_strobed
from .definitions import LOAD, RECORD, RUNUP, SAMPLES, SETTLE_MAX, SETTLE_MIN, to_params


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
            fmu.do_step(s, t, h)
            t = (k + 1) * h
            if k >= n_settle:
                rows.append(list(s.getReal(vr_out)))
    finally:
        s.freeInstance()
    arr = np.array(rows)
    d = {n: arr[:, i] for i, n in enumerate(names)}
    d["V_Sigma"] = d["F_mesh"] / f_n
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
    s, c = fmu.start(load, rpm, params=params, name="kicked")
    try:
        f_n = load * 1e3 * c["b"]
        t1, t2 = f_n * c["r_b1"], f_n * c["r_b2"]
        vr_in = [fmu.vr("T1"), fmu.vr("T2")]
        t_m = 2 * math.pi / (c["z1"] * rpm * RPM)
        s.setReal(vr_in, [t1 * (1 + kick), t2 * (1 + kick)])
        fmu.do_step(s, 0.0, t_m)
        s.setReal(vr_in, [t1, t2])
        t = settle_strobed(fmu, s, t_m, 1, SETTLE_MIN, SETTLE_MAX, tol=1e-3, most=6)
        d = fmu.run(s, t + RECORD * t_m, t_m / SAMPLES, t0=t, outputs=("F_mesh", "V_Sigma", "dsigma", "c_mesh"))
    finally:
        s.freeInstance()
    p = response_period(d["dsigma"], SAMPLES)
    out = _measures(d, c, p, SAMPLES)
    out["kick"] = kick
    return out


def measure_optimum(fmu: GearMeshFMU, params: Mapping[str, ParamValue], load: float) -> dict[str, Any]:
    """A short run-up at `load` (RUNUP): the mean and the peak of the resonance curve."""
    step = 2 * math.pi / (fmu.parameter_value(params, "z1") * RUNUP["n_to"] * RPM) / 4
    r = runup_curve(fmu, params, load, RUNUP["n_from"], RUNUP["n_to"], RUNUP["seconds"], step,
                    int(RUNUP["bins"]), progress=False)
    v = np.asarray(r["V_Sigma_max"], float)
    return {"mean_V": float(np.nanmean(v)), "peak_V": float(np.nanmax(v)),
            "peak_rpm": float(np.asarray(r["n1_rpm"])[int(np.nanargmax(v))])}


def run_task(task: Mapping[str, Any], fmu_sha: str, fmu_data: bytes | None = None) -> dict[str, Any]:
    """One task on a worker: {"kind": "steady"|"always"|"runup", "inp": ..., "rpm"/"load"/"zeta_ext"}."""
    fmu = worker_fmu(fmu_sha, fmu_data)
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


def _sealed(task: Mapping[str, Any], res: Mapping[str, Any]) -> bytes:
    """A cache file: the task, its result and a completion record, the SHA-256 of the
    canonical JSON of the two."""
    body = json.loads(json.dumps({"task": task, "result": res}, default=str))
    sha = hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()
    return json.dumps({**body, "complete": {"sha256": sha}}).encode()


def verify_cached(path: Path, task: Mapping[str, Any]) -> tuple[dict[str, Any] | None, str]:
    """The result of a cache file that verifies (valid JSON, the completion record's hash of
    task and result, the task asked for), or (None, why it does not count as finished)."""
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        return None, "missing"
    if not raw:
        return None, "empty file"
    try:
        d = json.loads(raw)
    except (ValueError, UnicodeDecodeError):
        return None, "not JSON (damaged or cut short)"
    if not isinstance(d, dict) or not isinstance(d.get("result"), dict):
        return None, "not a cache file"
    if not isinstance(d.get("complete"), dict):
        return None, NO_RECORD
    body = {"task": d.get("task"), "result": d["result"]}
    if hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest() != d["complete"].get("sha256"):
        return None, "its content does not match its completion record (changed after it was written)"
    if json.dumps(d["task"], sort_keys=True) != json.dumps(json.loads(json.dumps(task, default=str)), sort_keys=True):
        return None, "the file holds another task"
    return d["result"], ""


def run_tasks(tasks: Sequence[Mapping[str, Any]], fmu_path: Path, cache: Path, workers: int = 2,
              scheduler: str | None = None, serial: bool = False, progress: bool = True,
              desc: str = "ident", log: Callable[[str], None] | None = None) -> list[dict[str, Any]]:
    """Runs the tasks (those whose cache file verifies skipped, `verify_cached`) on
    dask.distributed (or here with `serial`); returns their results in order. A cache file
    that does not verify is computed again and said so through `log` (default: a warning
    on stderr), one line per file."""
    cache.mkdir(parents=True, exist_ok=True)
    blob = FmuBytes.read(fmu_path)
    keys = [task_key(t, blob.sha) for t in tasks]
    todo: dict[str, Mapping[str, Any]] = {}
    results: dict[str, dict[str, Any]] = {}
    say = log or (lambda text: sys.stderr.write(f"gearmesh-tools: warning: {text}\n"))
    for k, t in zip(keys, tasks):
        if k in todo or k in results:
            continue
        res, why = verify_cached(cache / f"{k}.json", t)
        if res is not None:
            results[k] = res
            continue
        todo[k] = t
        if why != "missing":
            say(f"{cache / (k + '.json')} did not verify: {why}; computed again")

    def store(k: str, res: Mapping[str, Any]) -> None:
        atomic_write(cache / f"{k}.json", _sealed(todo[k], res))
        results[k] = json.loads(json.dumps(res, default=str))

    run_cached(run_task, todo, blob, store, scheduler=scheduler, workers=workers, serial=serial,
               progress=progress, desc=desc, key_prefix="ident")
    return [results[k] for k in keys]
