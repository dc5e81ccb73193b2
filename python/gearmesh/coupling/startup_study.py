"""The start-up study (`gearmesh-tools couple`, docs/COUPLING.md, "Start-up study"): the light
engine from standstill to the set speed under the speed controller, once with GearMesh's tip
relief and once with ideal profiles, V_Σ,max against time and pinion speed with the
resonance marks n_E1/k at the run's mean mesh force.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..config import RPM, ParameterError, ParamValue
from ..defaults import DAVIS_A_PER_WEIGHT, G_STD
from ..fmu import FMU, GearMeshFMU
from .case import coupled_defaults, parameters_of, start_speed
from .fmpy_master import DEFAULT_SCHEME, run_fmpy
from .step_check import check_step

__all__ = ["STUDY_M_TRAIN", "STUDY_V_SET", "STUDY_SECONDS", "STUDY_STEP", "RECORD_STEP", "STUDY_ORDERS",
           "STUDY_OUTPUTS", "startup_case", "n_e1_at", "resonance_marks", "bin_values", "startup_study",
           "plot_startup"]

#: Train mass of the study: the locomotive alone (120 t, six axles), kg.
STUDY_M_TRAIN = 120e3
#: Set speed of the study, m/s (259 km/h): the pinion then turns at 1349 rpm, above the main
#: resonance of both variants (docs/COUPLING.md, "Start-up study").
STUDY_V_SET = 72.0
#: Simulated time of the study, s: the light engine reaches the set speed in about 100 s.
STUDY_SECONDS = 120.0
#: Communication step of the study, s (docs/COUPLING.md, "Communication step"): 1/20 of
#: the mesh natural period 2π/omega_s (1.1 ms), 1/240 of the motor-shaft period.
STUDY_STEP = 5e-5
#: Recording interval of the study, s: below the mesh period at the top speed (0.84 ms).
RECORD_STEP = 1e-4
#: Resonance orders marked on the study's plot: n_E1/k.
STUDY_ORDERS: tuple[int, ...] = (1, 2, 3, 4)
#: Outputs the study records.
STUDY_OUTPUTS: tuple[str, ...] = ("gm.w1", "gm.w2", "gm.V_Sigma_max", "gm.F_mean", "ld.v", "ld.T1", "ld.T2",
                                  "ld.T_m", "ld.w_m")


def startup_case() -> tuple[dict[str, ParamValue], dict[str, ParamValue]]:
    """The case of the start-up study: `coupled_defaults` with the locomotive running light
    (m_train = 120 t instead of 600 t, the Davis constant term scaled with the mass as
    LocoDrive's default, DAVIS_A_PER_WEIGHT m g) and v_set = STUDY_V_SET, so that the run passes the
    main mesh resonance in a couple of minutes of computing (docs/COUPLING.md)."""
    gm, ld = coupled_defaults()
    ld.update({"m_train": STUDY_M_TRAIN, "davis_a": DAVIS_A_PER_WEIGHT * STUDY_M_TRAIN * G_STD, "v_set": STUDY_V_SET})
    return gm, ld


def n_e1_at(fmu: GearMeshFMU, params: Mapping[str, ParamValue], force: float) -> float:
    """GearMesh's calculated n_E1 (rad/s) with the nominal force F_nom = force (N): the
    main resonance at that mean mesh force (c̃_γ depends on the load with tip relief)."""
    s, c = fmu.initialize({**params, "F_nom": force, "w1_start": 0.0}, (0.0, 0.0), None, "n_E1")
    s.freeInstance()
    return float(c["n_E1"])


def resonance_marks(fmu: GearMeshFMU, params: Mapping[str, ParamValue], n1: np.ndarray, force: np.ndarray,
                    orders: Sequence[int] = STUDY_ORDERS) -> list[dict[str, float]]:
    """Pinion speeds (rad/s) n_k = n_E1(F(n_k))/k where the run's mean mesh force F(n1)
    (arrays n1, force over speed) makes the mesh frequency z1 n1 cross the k-th fraction of
    the mesh natural frequency; a fixed point, found by iteration. Orders whose n_k lies
    outside the run are left out."""
    ok = np.isfinite(n1) & np.isfinite(force) & (force > 0)
    n1, force = n1[ok], force[ok]
    out: list[dict[str, float]] = []
    if n1.size < 2:
        return out
    for k in orders:
        f = float(force[-1])
        n = n_e1_at(fmu, params, f) / k
        for _ in range(8):
            f = float(np.interp(n, n1, force))
            n_new = n_e1_at(fmu, params, f) / k
            done = abs(n_new - n) < 0.05 * RPM
            n = n_new
            if done:
                break
        if n1[0] <= n <= n1[-1]:
            out.append({"k": k, "n1_rad_s": n, "n1_rpm": n / RPM, "F_mean_N": f, "n_E1_rpm": k * n / RPM})
    return out


def bin_values(x: np.ndarray, y: np.ndarray, edges: np.ndarray, how: str) -> np.ndarray:
    k = np.clip(np.digitize(x, edges) - 1, 0, len(edges) - 2)
    out = np.full(len(edges) - 1, np.nan)
    for i in range(len(edges) - 1):
        sel = y[k == i]
        sel = sel[np.isfinite(sel)]
        if sel.size:
            out[i] = sel.max() if how == "max" else sel.mean()
    return out


def startup_study(gm_fmu: str | Path, ld_fmu: str | Path, out: str | Path,
                  gm_params: Mapping[str, ParamValue] | None = None,
                  ld_params: Mapping[str, ParamValue] | None = None, seconds: float = STUDY_SECONDS,
                  step: float = STUDY_STEP, scheme: str = DEFAULT_SCHEME, rpm_bin: float = 10.0,
                  interval: float = 0.1, progress: bool = True) -> dict[str, Any]:
    """`gearmesh-tools couple`: the train from standstill to the set speed under the speed
    controller, once with GearMesh's tip relief (gm_params) and once with ideal profiles
    (C_a1 = C_a2 = 0). Writes into `out`:

    - couple_time.csv: every `interval` s, train speed, pinion speed, mean mesh force and the
      largest V_Σ,max of the interval of each variant;
    - couple_speed.csv: in pinion speed bins of `rpm_bin` rpm, the largest V_Σ,max and the
      largest max/mean mesh force ratio (V_Σ,max F_nom / F_mean) of each variant, and the mean
      mesh force;
    - couple.json: the case, the step check, the resonance marks n_E1/k, the peaks, costs;
    - couple.png: V_Σ,max against time and against the pinion speed, marks at n_E1/k.
    Returns the summary (couple.json)."""
    import json
    import time as wall

    from tqdm import tqdm

    from ..commands import write_csv

    base_gm, base_ld = startup_case()
    gm_p = {**base_gm, **dict(gm_params or {})}
    ld_p = {**base_ld, **dict(ld_params or {})}
    if not (math.isfinite(seconds) and seconds > 0):
        raise ParameterError(f"--seconds {seconds:g} must be a positive number")
    if not (math.isfinite(step) and step > 0):
        raise ParameterError(f"--step {step:g} must be a positive number")
    n = max(1, int(round(seconds / step)))
    seconds = n * step
    # Recorded every RECORD_STEP: V_Σ,max (the largest V_Σ of the last completed mesh cycle)
    # is then seen for every mesh cycle, and the record of a 120 s run stays below 100 MB.
    every = max(1, int(round(RECORD_STEP / step)))
    while n % every:
        every -= 1
    outp = Path(out)
    outp.mkdir(parents=True, exist_ok=True)
    variants = [("relief", gm_p), ("ideal", {**gm_p, "C_a1": 0.0, "C_a2": 0.0})]
    gm_f = GearMeshFMU(Path(gm_fmu))
    ld_f = FMU(Path(ld_fmu))
    try:
        gp = parameters_of(gm_f, gm_p)
        lp = parameters_of(ld_f, ld_p)
        s, calc = gm_f.initialize(gm_p, (0.0, 0.0), None, "calc")
        s.freeInstance()
        n1_top = start_speed(float(lp["v_set"]), lp, int(gp["z1"]), int(gp["z2"]))
        step_info = check_step(step, gp, lp, calc, n1_top)
        runs: dict[str, dict[str, np.ndarray]] = {}
        cost: dict[str, float] = {}
        for name, params in variants:
            bar = tqdm(total=seconds, desc=f"couple {name}", unit="s sim", disable=not progress, leave=False,
                       mininterval=0.5,
                       bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s simulated [{elapsed}<{remaining}]")
            t0 = wall.process_time()
            with bar:
                runs[name] = run_fmpy(gm_f, ld_f, params, ld_p, seconds, step, STUDY_OUTPUTS, scheme=scheme,
                                      every=every, progress=bar)
            cost[name] = wall.process_time() - t0
        f_nom = float(gp["F_nom"])
        top = max(float(np.max(r["gm.w1"])) for r in runs.values()) / RPM
        edges = np.arange(0.0, top + rpm_bin, rpm_bin)
        centres = 0.5 * (edges[1:] + edges[:-1])
        t_edges = np.arange(0.0, seconds + 0.5 * interval, interval)
        if t_edges[-1] < seconds:
            t_edges = np.append(t_edges, seconds)
        speed_cols: dict[str, np.ndarray] = {"n1 (rpm)": centres}
        time_cols: dict[str, np.ndarray] = {"t (s)": 0.5 * (t_edges[1:] + t_edges[:-1])}
        marks: dict[str, list[dict[str, float]]] = {}
        peaks: dict[str, dict[str, float]] = {}
        for name, params in variants:
            r = runs[name]
            rpm = r["gm.w1"] / RPM
            vmax = r["gm.V_Sigma_max"]
            fmean = r["gm.F_mean"]
            with np.errstate(invalid="ignore", divide="ignore"):
                ratio = np.where(fmean > 0.02 * f_nom, vmax * f_nom / fmean, np.nan)
            speed_cols[f"V_Sigma_max {name} (1)"] = bin_values(rpm, vmax, edges, "max")
            speed_cols[f"max/mean F_N {name} (1)"] = bin_values(rpm, ratio, edges, "max")
            speed_cols[f"F_mean {name} (kN)"] = bin_values(rpm, fmean, edges, "mean") * 1e-3
            if name == variants[0][0]:
                time_cols["v (km/h)"] = bin_values(r["time"], r["ld.v"], t_edges, "mean") * 3.6
                time_cols["n1 (rpm)"] = bin_values(r["time"], rpm, t_edges, "mean")
                time_cols["T_m (N.m)"] = bin_values(r["time"], r["ld.T_m"], t_edges, "mean")
            time_cols[f"F_mean {name} (kN)"] = bin_values(r["time"], fmean, t_edges, "mean") * 1e-3
            time_cols[f"V_Sigma_max {name} (1)"] = bin_values(r["time"], vmax, t_edges, "max")
            fb = speed_cols[f"F_mean {name} (kN)"] * 1e3
            marks[name] = resonance_marks(gm_f, params, centres * RPM, fb)
            sel = rpm > 50.0  # the start (no load, V_Σ of a mesh taking up its load) is not a resonance
            i = int(np.argmax(np.where(sel, vmax, -np.inf)))
            peaks[name] = {"V_Sigma_max": float(vmax[i]), "at_rpm": float(rpm[i]), "at_s": float(r["time"][i]),
                           "max_over_mean": float(np.nanmax(np.where(sel, ratio, np.nan)))}
            # The passages: the largest V_Σ,max while accelerating through 0.8 … 1.05 n_E1/k
            # (the resonances of a mesh with contact loss lie below n_E1/k).
            v_set = float(lp["v_set"])
            accel = r["ld.v"] < 0.99 * v_set
            for m in marks[name]:
                win = accel & (rpm >= 0.8 * m["n1_rpm"]) & (rpm <= 1.05 * m["n1_rpm"])
                if np.any(win):
                    j_pk = int(np.argmax(np.where(win, vmax, -np.inf)))
                    m["passage_V_Sigma_max"] = float(vmax[j_pk])
                    m["passage_at_rpm"] = float(rpm[j_pk])
                    m["passage_N"] = float(rpm[j_pk] / m["n_E1_rpm"])
        v_end = float(runs["relief"]["ld.v"][-1])
        t_reach = float(runs["relief"]["time"][np.argmax(runs["relief"]["ld.v"] >= 0.99 * float(lp["v_set"]))])
        write_csv(outp / "couple_speed.csv", list(speed_cols), zip(*speed_cols.values()))
        write_csv(outp / "couple_time.csv", list(time_cols), zip(*time_cols.values()))
        summary: dict[str, Any] = {
            "seconds": seconds, "step_s": step, "scheme": scheme, "gm_params": dict(gm_p), "ld_params": dict(ld_p),
            "step_check": step_info, "F_nom_N": f_nom, "n_E1_at_F_nom_rpm": calc["n_E1"] / RPM,
            "marks": marks, "peaks": peaks, "v_end_m_s": v_end, "t_99pc_v_set_s": t_reach,
            "cpu_s": cost}
        (outp / "couple.json").write_text(json.dumps(summary, indent=1))

        plot_startup(outp / "couple.png", time_cols, speed_cols, marks, [name for name, _ in variants], gp, lp,
                     step, scheme, f_nom, top)
        return summary
    finally:
        gm_f.close()
        ld_f.close()


def plot_startup(path: Path, time_cols: Mapping[str, np.ndarray], speed_cols: Mapping[str, np.ndarray],
                 marks: Mapping[str, list[dict[str, float]]], names: Sequence[str], gp: Mapping[str, float],
                 lp: Mapping[str, float], step: float, scheme: str, f_nom: float, top: float) -> None:
    """couple.png of the start-up study: speeds and mean mesh forces against time, V_Σ,max
    against time and against the pinion speed (bins), the max/mean mesh force ratio, with
    the marks n_E1/k of each variant (`names`)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    centres = speed_cols["n1 (rpm)"]
    fig, axes = plt.subplots(4, 1, figsize=(9, 14))
    ax = axes[0]
    tc = time_cols["t (s)"]
    ax.plot(tc, time_cols["v (km/h)"], "k", lw=1.2, label="train speed (km/h)")
    ax.plot(tc, time_cols["n1 (rpm)"] / 10, "C2", lw=1.0, label="pinion speed / 10 (rpm)")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("km/h, rpm/10")
    ax2 = ax.twinx()
    for j, name in enumerate(names):
        ax2.plot(tc, time_cols[f"F_mean {name} (kN)"], f"C{j}", lw=0.8, ls="--", label=f"mean mesh force, {name}")
    ax2.set_ylabel("F_mean (kN)")
    ax.legend(loc="center left", fontsize=8)
    ax2.legend(loc="center right", fontsize=8)
    ax.set_title(f"start-up under speed control to {float(lp['v_set']) * 3.6:.0f} km/h: "
                 f"m_train {float(lp['m_train']) / 1e3:g} t, step {step:g} s ({scheme})", fontsize=10)
    ax = axes[1]
    for j, name in enumerate(names):
        ax.plot(tc, time_cols[f"V_Sigma_max {name} (1)"], f"C{j}", lw=0.9, label=_label(name, gp))
    ax.set_xlabel("t (s)")
    ax.set_ylabel(f"V_Σ,max (F_nom = {f_nom / 1e3:.1f} kN)")
    ax.legend(fontsize=8)
    for ax, col, ylab in ((axes[2], "V_Sigma_max", f"V_Σ,max (F_nom = {f_nom / 1e3:.1f} kN)"),
                          (axes[3], "max/mean F_N", "max / mean F_N of the mesh cycle")):
        for j, name in enumerate(names):
            lab = _label(name, gp) if col == "V_Sigma_max" else f"max/mean F_N, {name}"
            ax.plot(centres, speed_cols[f"{col} {name} (1)"], f"C{j}", lw=1.0, label=lab)
            for m in marks[name]:
                ax.axvline(m["n1_rpm"], color=f"C{j}", ls=":", lw=0.9)
                ax.annotate(f"n_E1/{m['k']}" if m["k"] > 1 else "n_E1", (m["n1_rpm"], 1.0),
                            xycoords=("data", "axes fraction"), xytext=(2, -12 - 10 * j),
                            textcoords="offset points", fontsize=7, color=f"C{j}")
        ax.set_xlabel("pinion speed n1 (rpm); dotted: n_E1/k at the run's mean mesh force")
        ax.set_ylabel(ylab)
        ax.set_xlim(0, top)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, 0.88))
    finite = [x for name in names for x in speed_cols[f"max/mean F_N {name} (1)"] if np.isfinite(x)]
    if finite:
        axes[3].set_ylim(0, min(max(finite) * 1.05, 12.0))
    for a in axes:
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _label(name: str, gp: Mapping[str, float]) -> str:
    """The legend of a variant's V_Σ,max curve."""
    if name == "ideal":
        return "V_Σ,max, ideal profiles (C_a = 0)"
    return f"V_Σ,max, tip relief C_a1 = {gp['C_a1'] * 1e6:g} µm, C_a2 = {gp['C_a2'] * 1e6:g} µm"
