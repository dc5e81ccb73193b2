"""The engineer's commands as functions: each writes CSV (units in the header), a PNG and a
JSON summary into an output folder and returns the summary. The command line (cli.py) and
the report (report.py) call these.

    runup   V_Σ,max against n1 and N through a speed range at one load
    steady  the steady response at one load and speed over its period (the paper's Fig. 12)
    static  contact function, s and ŝ, ε_t and c̃_γ against load, Fourier components
    kv      ISO 6336-1 method B K_v beside the simulated V_Σ,max
"""

from __future__ import annotations

import csv
import json
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any, TextIO

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

from . import iso6336, limits  # noqa: E402
from .config import DEG, MM, RPM, UM, ParameterError, ParamValue  # noqa: E402
from .fmu import GearMeshFMU  # noqa: E402
from .limits import check_load, check_positive, num  # noqa: E402
from .runup import resonance_curve, run_up, settle_and_record  # noqa: E402
from .static import run_static  # noqa: E402

__all__ = ["write_csv", "read_csv", "runup", "steady", "static", "kv", "default_step", "N_MARKS", "runup_size",
           "check_speed_range", "check_positive", "check_out"]

#: Resonance ratios marked on the run-up plots: the main resonance and its sub-harmonics.
N_MARKS: tuple[tuple[float, str], ...] = ((1.0, "N = 1"), (0.5, "1/2"), (1 / 3, "1/3"), (0.25, "1/4"))


def write_csv(path: Path | TextIO, header: Sequence[str], rows: Iterable[Sequence[Any]]) -> None:
    """Writes a CSV file (or into an open text stream) with a header line (names with units,
    e.g. 'n1 (rpm)')."""
    if not isinstance(path, (str, Path)):
        _write_rows(path, header, rows)
        return
    with open(path, "w", newline="") as f:
        _write_rows(f, header, rows)


def _write_rows(f: TextIO, header: Sequence[str], rows: Iterable[Sequence[Any]]) -> None:
    w = csv.writer(f)
    w.writerow(header)
    for r in rows:
        w.writerow([f"{x:.12g}" if isinstance(x, float) else x for x in r])


def read_csv(path: Path) -> dict[str, np.ndarray]:
    """A CSV of numbers written by write_csv: column name -> array."""
    with open(path, newline="") as f:
        r = csv.reader(f)
        head = next(r)
        rows = [[float(x) for x in row] for row in r]
    data = np.array(rows) if rows else np.empty((0, len(head)))
    return {h: data[:, i] for i, h in enumerate(head)}


def check_out(out: Path | str, what: str = "--out") -> Path:
    """The output folder, created if need be; ParameterError in one line (naming `what` and
    the path) when it names a file, cannot be created or is not writable."""
    p = Path(out)
    if p.exists() and not p.is_dir():
        raise ParameterError(f"{what} {p}: exists and is not a folder")
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ParameterError(f"{what} {p}: cannot create the folder: {e.strerror or e}") from None
    if not os.access(p, os.W_OK | os.X_OK):
        raise ParameterError(f"{what} {p}: the folder is not writable")
    return p


def _out(out: Path | str) -> Path:
    return check_out(out)


def _start_value(fmu: GearMeshFMU, params: Mapping[str, ParamValue], name: str) -> float:
    if name in params:
        return float(params[name])
    return float(fmu.vars[name].start)


def default_step(fmu: GearMeshFMU, params: Mapping[str, ParamValue], n_to_rpm: float) -> float:
    """Output interval of a run-up: one mesh period at the top speed, at most 1 ms, so that
    V_Sigma_max (the maximum over the last completed mesh cycle) sees every cycle."""
    z1 = _start_value(fmu, params, "z1")
    return min(1e-3, 2 * math.pi / (z1 * n_to_rpm * RPM))


def _progress(total: float, desc: str, enabled: bool) -> Any:
    return tqdm(total=total, desc=desc, unit="s sim", disable=not enabled, leave=False, mininterval=0.5,
                bar_format="{l_bar}{bar}| {n:.2f}/{total:.2f} s simulated [{elapsed}<{remaining}]")


def check_speed_range(n_from: float, n_to: float) -> None:
    """ParameterError unless 0 ≤ from < to (rpm)."""
    if not (math.isfinite(n_from) and math.isfinite(n_to)) or n_from < 0:
        raise ParameterError(f"--from {num(n_from)} rpm: speeds must be finite and not negative")
    if n_from >= n_to:
        raise ParameterError(f"--from {num(n_from)} rpm must be below --to {num(n_to)} rpm")


def runup_size(fmu: GearMeshFMU, params: Mapping[str, ParamValue], n_from: float, n_to: float,
               seconds: float, step: float | None) -> tuple[float, int]:
    """The output interval (s) and the number of output samples of a run-up, after checking
    --seconds and --step (positive) and the run's size (`limits.check_run_size`: mesh cycles
    at the mean speed, output samples); ParameterError naming the argument otherwise."""
    check_speed_range(n_from, n_to)
    check_positive(seconds, "--seconds")
    h = default_step(fmu, params, n_to) if step is None else step
    check_positive(h, "--step")
    cycles = _start_value(fmu, params, "z1") * 0.5 * (n_from + n_to) / 60.0 * seconds
    limits.check_run_size(cycles, seconds / h,
                          f"--seconds {num(seconds)} at --from {num(n_from)} … --to {num(n_to)} rpm",
                          f"--seconds {num(seconds)} with --step {num(h)} s", "run-up")
    n_steps = int(math.ceil(seconds / h - 1e-9))
    return seconds / max(n_steps, 1), n_steps


# --- runup -----------------------------------------------------------------------------------
def runup_curve(fmu: GearMeshFMU, params: Mapping[str, ParamValue], load: float, n_from: float,
                n_to: float, seconds: float, step: float | None = None, bins: int | None = None,
                progress: bool = True) -> dict[str, Any]:
    """The resonance curve of one run-up: speeds n1 (rpm) and N of the bin centres, the bin
    maxima of V_Sigma_max, the calculated parameters `calc` and the output interval."""
    check_load(load)
    h, n_steps = runup_size(fmu, params, n_from, n_to, seconds, step)  # whole intervals end at `seconds`
    if n_steps < 10:
        raise ParameterError(f"--seconds {seconds:g} with an output interval of {h:g} s gives "
                             f"{n_steps} samples; run longer")
    if bins is not None and bins < 2:
        raise ParameterError(f"--bins {bins} must be at least 2")
    nbins = bins or max(10, min(300, n_steps // 10))
    with _progress(seconds, f"run-up {load:g} N/mm", progress) as bar:
        d = run_up(fmu, load, n_from * RPM, n_to * RPM, seconds, params=params, h=h,
                   outputs=("V_Sigma_max", "separated"), progress=bar)
    c = d["calc"]
    n_rpm, v = resonance_curve(d, RPM, bins=nbins, lo=n_from * RPM, hi=n_to * RPM)
    n_e1 = c["n_E1"] / RPM
    return {"n1_rpm": n_rpm, "N": n_rpm / n_e1, "V_Sigma_max": v, "calc": c, "step": h,
            "separated_fraction": float(np.mean(d["separated"]))}


def plot_resonance(ax: Any, curves: Sequence[tuple[str, np.ndarray, np.ndarray]], n_e1_rpm: float,
                   n_lo: float, n_hi: float) -> None:
    """V_Σ,max against n1 with an N axis on top and marks at N = 1, 1/2, 1/3, 1/4."""
    for label, n, v in curves:
        ax.plot(n, v, lw=1.2, label=label)
    for ratio, text in N_MARKS:
        n_mark = ratio * n_e1_rpm
        if n_lo <= n_mark <= n_hi:
            ax.axvline(n_mark, color="0.4", ls=":", lw=0.9)
            ax.annotate(text, (n_mark, 1.0), xycoords=("data", "axes fraction"), xytext=(2, -12),
                        textcoords="offset points", fontsize=8, color="0.3")
    ax.set_xlim(n_lo, n_hi)
    ax.set_xlabel("pinion speed n1 (rpm)")
    ax.set_ylabel("V_Σ,max")
    ax.grid(alpha=0.3)
    top = ax.secondary_xaxis("top", functions=(lambda n: n / n_e1_rpm, lambda r: r * n_e1_rpm))
    top.set_xlabel(f"N = n1 / n_E1 (n_E1 = {n_e1_rpm:.0f} rpm)")


def runup(fmu: GearMeshFMU, params: Mapping[str, ParamValue], load: float, n_from: float, n_to: float,
          seconds: float, out: Path | str, step: float | None = None, bins: int | None = None,
          progress: bool = True, title: str = "", curve: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """`runup`: runup.csv (n1, N, V_Σ,max), runup.png and runup.json (n_E1, the peak).
    `curve`, a result of runup_curve for the same arguments, saves running it again."""
    out = _out(out)
    r = curve or runup_curve(fmu, params, load, n_from, n_to, seconds, step, bins, progress)
    c = r["calc"]
    n_e1 = c["n_E1"] / RPM
    ok = np.isfinite(r["V_Sigma_max"])
    write_csv(out / "runup.csv", ["n1 (rpm)", "N (1)", "V_Sigma_max (1)"],
              zip(r["n1_rpm"][ok], r["N"][ok], r["V_Sigma_max"][ok]))
    i = int(np.nanargmax(r["V_Sigma_max"]))
    summary = {"load_N_per_mm": load, "from_rpm": n_from, "to_rpm": n_to, "seconds": seconds,
               "output_interval_s": r["step"], "n_E1_rpm": n_e1, "peak_rpm": float(r["n1_rpm"][i]),
               "peak_N": float(r["N"][i]), "peak_V_Sigma_max": float(r["V_Sigma_max"][i]),
               "separated_fraction": r["separated_fraction"], "params": dict(params),
               "calculated": {k: float(v) for k, v in c.items()}}
    (out / "runup.json").write_text(json.dumps(summary, indent=1))
    fig, ax = plt.subplots(figsize=(8, 4.8))
    plot_resonance(ax, [(f"{load:g} N/mm", r["n1_rpm"], r["V_Sigma_max"])], n_e1, n_from, n_to)
    ax.set_title(title or f"run-up {n_from:g} → {n_to:g} rpm in {seconds:g} s at {load:g} N/mm", fontsize=10)
    ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    fig.savefig(out / "runup.png", dpi=110)
    plt.close(fig)
    return summary


# --- steady ----------------------------------------------------------------------------------
def steady(fmu: GearMeshFMU, params: Mapping[str, ParamValue], load: float, rpm: float,
           out: Path | str, samples: int = 100, record: int = 12, settle_max: float = 0.5,
           progress: bool = True) -> dict[str, Any]:
    """`steady`: waits for the transient, detects the response period (mesh periods),
    writes steady.csv over one response period (all recorded periods if not periodic),
    steady.png (V_Σ and the pair factors V_F = F_pair / F_nom, the paper's Fig. 12) and
    steady.json (period_mesh_cycles, c_realised_N_per_mm_um, n_1s_rpm, ...)."""
    check_load(load)
    check_positive(rpm, "--rpm")
    check_positive(settle_max, "--settle")
    if samples < 8 or record < 2:
        raise ParameterError("--samples must be at least 8 and --periods at least 2")
    t_mesh = 2 * math.pi / (_start_value(fmu, params, "z1") * rpm * RPM)
    # The settling steps one mesh period each, then `record` periods at `samples` points.
    limits.check_run_size(record, 0, f"--periods {record}", "", "steady run")
    limits.check_run_size(settle_max / t_mesh + record, settle_max / t_mesh + samples * record,
                          f"--settle {num(settle_max)} s at {num(rpm)} rpm",
                          f"--samples {samples} × --periods {record}", "steady run")
    out = _out(out)
    with _progress(settle_max + record * t_mesh, f"steady {rpm:g} rpm", progress) as bar:
        d = settle_and_record(fmu, load, rpm, params, samples=samples, record_periods=record,
                              settle_max=settle_max, progress=bar)
    c = d["calc"]
    p = d["period"]
    n = (p if p else record) * samples + 1
    f_nom = c["F_nom"]
    phi = (d["phi1"][:n] - d["phi1"][0]) / DEG
    c_real = float(np.mean(d["c_mesh"][:n - 1]))
    n_1s = math.sqrt(c_real * c["b"] / c["m_red"]) / c["z1"] / RPM
    cols = {"t (s)": d["time"][:n], "phi1 (deg)": phi, "V_Sigma (1)": d["V_Sigma"][:n],
            "V_F_1 (1)": d["F_pair_1"][:n] / f_nom, "V_F_2 (1)": d["F_pair_2"][:n] / f_nom,
            "V_F_3 (1)": d["F_pair_3"][:n] / f_nom, "dsigma (µm)": d["dsigma"][:n] / UM,
            "c_mesh (N/(mm·µm))": d["c_mesh"][:n] * 1e-9}
    write_csv(out / "steady.csv", list(cols), zip(*cols.values()))
    summary = {"load_N_per_mm": load, "rpm": rpm, "N": rpm * RPM * c["z1"] / c["omega_s"],
               "period_mesh_cycles": p, "periodic": p > 0, "settled_after_s": d["t_settle"],
               "mesh_period_s": d["t_mesh"], "V_Sigma_max": float(np.max(d["V_Sigma"][:n])),
               "V_Sigma_min": float(np.min(d["V_Sigma"][:n])),
               "separated_fraction": float(np.mean(d["F_mesh"][:n] == 0)),
               "c_realised_N_per_mm_um": c_real * 1e-9, "n_1s_rpm": n_1s, "n_E1_rpm": c["n_E1"] / RPM,
               "params": dict(params)}
    (out / "steady.json").write_text(json.dumps(summary, indent=1))
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.plot(phi, d["V_Sigma"][:n], "k", lw=1.4, label="V_Σ")
    for k in (1, 2, 3):
        ax.plot(phi, d[f"F_pair_{k}"][:n] / f_nom, lw=0.9, label=f"V_F, pair slot {k}")
    ax.set_xlabel("pinion angle φ1 (deg, from the start of the recorded period)")
    ax.set_ylabel("V_Σ, V_F")
    what = f"period {p} mesh cycle{'s' if p > 1 else ''}" if p else f"not periodic ({record} mesh cycles shown)"
    ax.set_title(f"steady state at {load:g} N/mm, {rpm:g} rpm (N = {summary['N']:.3f}): {what}", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "steady.png", dpi=110)
    plt.close(fig)
    return summary


# --- static ----------------------------------------------------------------------------------
def static(params: Mapping[str, ParamValue], loads: Sequence[float], out: Path | str) -> dict[str, Any]:
    """`static`: the static analyses of `gearmesh static` at the loads (N/mm): static.csv
    (ε_t, c̃_γ, STE, Fourier components by load), static.json, the tables of the static
    command in static_tables/, and static.png (contact function, s and ŝ, ε_t and c̃_γ
    against load, Fourier components)."""
    for x in loads:
        check_load(x)
    out = _out(out)
    tables = out / "static_tables"
    tables.mkdir(exist_ok=True)
    rep = run_static(dict(params), list(loads), csv_dir=tables)
    (out / "static.json").write_text(json.dumps(rep, indent=1))
    rows = [[x["load_N_per_mm"], x["eps_t"], x["c_gamma"], x["ste_pp_um"], x["ste_mean_um"]] + list(x["fourier"])
            for x in rep["loads"]]
    write_csv(out / "static.csv", ["load (N/mm)", "eps_t (1)", "c_gamma (N/(mm·µm))", "ste_pp (µm)",
                                   "ste_mean (µm)"] + [f"C{k}/C0 (1)" for k in range(1, 7)], rows)
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5))
    cf = read_csv(tables / "contact_function.csv")
    ax = axes[0, 0]
    sel = cf["delta_um"] < 60.0  # the gap near the path of contact, not the far flanks
    ax.plot(cf["g_mm"][sel], cf["delta_um"][sel], lw=1.2)
    ax.set_title("contact function δ(g): gap of one pair along the path of contact", fontsize=9)
    ax.set_xlabel("roll length g (mm)")
    ax.set_ylabel("δ (µm)")
    ax = axes[0, 1]
    for x in loads:
        s = read_csv(tables / f"stiffness_{x:g}.csv")
        line, = ax.plot(s["phi1_deg"], s["s_N_per_mm_um"], lw=1.1, label=f"s, {x:g} N/mm")
        ax.plot(s["phi1_deg"], s["s_hat_N_per_mm_um"], lw=1.1, ls="--", color=line.get_color(),
                label=f"ŝ, {x:g} N/mm")
    ax.set_title("stiffness s and reduced stiffness ŝ over one mesh period", fontsize=9)
    ax.set_xlabel("φ1 (deg)")
    ax.set_ylabel("N/(mm·µm)")
    ax.legend(fontsize=7)
    ax = axes[1, 0]
    ld = [x["load_N_per_mm"] for x in rep["loads"]]
    ax.plot(ld, [x["eps_t"] for x in rep["loads"]], "o-", label="ε_t")
    ax.axhline(rep["eps_alpha"], color="0.5", ls=":", lw=0.9, label=f"ε_α = {rep['eps_alpha']:.3f}")
    ax.set_xlabel("F/b (N/mm)")
    ax.set_ylabel("ε_t")
    ax2 = ax.twinx()
    ax2.plot(ld, [x["c_gamma"] for x in rep["loads"]], "s--", color="C3", label="c̃_γ")
    ax2.set_ylabel("c̃_γ (N/(mm·µm))")
    ax.set_title("load-dependent contact ratio ε_t and engagement stiffness c̃_γ", fontsize=9)
    ax.legend(loc="upper left", fontsize=8)
    ax2.legend(loc="lower right", fontsize=8)
    ax = axes[1, 1]
    f = np.array([x["fourier"] for x in rep["loads"]])
    width = 0.8 / len(ld)
    for i, x in enumerate(ld):
        ax.bar(np.arange(1, 7) + (i - (len(ld) - 1) / 2) * width, f[i], width, label=f"{x:g} N/mm")
    ax.set_xlabel("harmonic k of the mesh frequency")
    ax.set_ylabel("C_k / C_0 of ŝ")
    ax.set_title("Fourier components of the reduced stiffness", fontsize=9)
    ax.legend(fontsize=7)
    for a in axes.flat:
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "static.png", dpi=100)
    plt.close(fig)
    return rep


# --- kv --------------------------------------------------------------------------------------
def iso_inputs(fmu: GearMeshFMU, params: Mapping[str, ParamValue], load: float, grade: float | None = 6.0,
               f_pb: float | None = None, f_falpha: float | None = None, y_alpha: float | None = None,
               c_a: float | None = None, k_a: float = 1.0, sigma_hlim: float = 1500.0,
               case_hardened: bool = True) -> tuple[iso6336.KvInputs, dict[str, Any]]:
    """The ISO 6336-1 method B inputs of the parameter set at the load F/b (N/mm, normal
    force on the line of action), deviations and allowances in µm. f_pb and f_fα default to
    the tolerances of accuracy grade `grade` (ISO 1328-1), y_α to the running-in allowance,
    C_a to the mean tip relief of the parameter set (C_ay if it has none). Returns the
    inputs and a dict saying where each one came from."""
    check_load(load)
    check_positive(k_a, "--K-A")
    if grade is not None:
        limits.check_grade(grade)
    limits.check_sigma_hlim(sigma_hlim)
    s, c = fmu.start(load, 0.0, params=params, name="iso")
    g = fmu.get(s, ["z1", "z2", "x1", "x2", "m_n", "alpha_n", "h_fP", "b", "b_s", "s_R", "C_M", "C_a1", "C_a2"])
    s.freeInstance()
    z1, z2 = int(g["z1"]), int(g["z2"])
    m_mm = g["m_n"] / MM
    d1 = z1 * m_mm
    alpha_deg = g["alpha_n"] / DEG
    ft_ka_b = load * math.cos(g["alpha_n"]) * k_a  # F_t = F_bt cos α at the reference circle
    c_r = 1.0
    if g["b_s"] > 0 and g["s_R"] > 0:
        c_r = 1.0 + math.log(min(max(g["b_s"] / g["b"], 0.2), 1.2)) / (5 * math.exp(max(g["s_R"] / g["m_n"], 1.0) / 5))
    c_prime = iso6336.single_stiffness(z1, z2, g["x1"], g["x2"], g["h_fP"], alpha_deg, ft_ka_b, c_r, g["C_M"])
    eps = c["eps_alpha"]
    c_ga = iso6336.mesh_stiffness(c_prime, eps)
    m_red = c["m_red"] / (c["b"] / MM)
    source: dict[str, Any] = {}
    if f_pb is None or f_falpha is None:
        if grade is None:
            raise ParameterError("give --grade or both --f-pb and --f-falpha")
        f_pt, f_fa = iso6336.iso1328_grade_tolerances(grade, m_mm, d1)
        if f_pb is None:
            f_pb = f_pt * math.cos(g["alpha_n"])
            source["f_pb"] = f"grade {grade:g}: f_pt cos α_n (ISO 1328-1)"
        if f_falpha is None:
            f_falpha = f_fa
            source["f_falpha"] = f"grade {grade:g} (ISO 1328-1)"
    n_e1 = iso6336.resonance_speed_rpm(z1, c_ga, m_red)
    if y_alpha is None:
        v = math.pi * d1 * MM * n_e1 / 60.0
        y_alpha = iso6336.running_in_allowance(f_pb, sigma_hlim, case_hardened, v)
        source["y_alpha"] = ("case hardened: 0.075 f_pb, at most 3 µm" if case_hardened
                             else f"160 f_pb / σ_Hlim (σ_Hlim = {sigma_hlim:g} N/mm²)")
    if c_a is None:
        c_a = 0.5 * (g["C_a1"] + g["C_a2"]) / UM
        source["c_a"] = "mean of C_a1 and C_a2"
        if c_a <= 0:
            c_a = iso6336.running_in_tip_relief(sigma_hlim)
            source["c_a"] = f"no tip relief: C_ay of σ_Hlim = {sigma_hlim:g} N/mm²"
    for name, val in (("--f-pb", f_pb), ("--f-falpha", f_falpha), ("--y-alpha", y_alpha), ("--C-a", c_a)):
        if not math.isfinite(val) or val < 0:
            raise ParameterError(f"{name} = {num(val)} µm must not be negative")
    inp = iso6336.KvInputs(z1=z1, eps_gamma=eps, c_prime=c_prime, c_gamma_alpha=c_ga, m_red=m_red,
                           ft_ka_b=ft_ka_b, f_pb=f_pb, f_falpha=f_falpha, y_alpha=y_alpha, c_a=c_a)
    source.update({"c_prime": "ISO 6336-1: c_th' C_M C_R C_B (low-load factor below 100 N/mm)",
                   "c_gamma_alpha": "c' (0.75 ε_α + 0.25)", "m_red": "the FMU's m_red per mm of face width",
                   "ft_ka_b": f"F/b cos α_n · K_A (K_A = {k_a:g})", "C_R": c_r, "K_A": k_a})
    return inp, source


def kv(fmu: GearMeshFMU, params: Mapping[str, ParamValue], load: float, n_from: float, n_to: float,
       seconds: float, out: Path | str, step: float | None = None, bins: int | None = None,
       progress: bool = True, curve: Mapping[str, Any] | None = None, **iso: Any) -> dict[str, Any]:
    """`kv`: kv.csv (n1, N of ISO, K_v of ISO 6336-1 method B, N of the model, simulated
    V_Σ,max), kv.json (the ISO inputs, where each came from, B_p, B_f, B_k, C_v1..7) and
    kv.png (both curves against n1). `curve` as for runup()."""
    out = _out(out)
    inp, source = iso_inputs(fmu, params, load, **iso)
    r = curve or runup_curve(fmu, params, load, n_from, n_to, seconds, step, bins, progress)
    n_e1_iso = inp.n_e1
    kvs = [iso6336.k_v(n / n_e1_iso, inp) for n in r["n1_rpm"]]
    ok = np.isfinite(r["V_Sigma_max"])
    write_csv(out / "kv.csv", ["n1 (rpm)", "N_ISO (1)", "K_v_ISO (1)", "N_model (1)", "V_Sigma_max (1)"],
              [(n, n / n_e1_iso, k, nm, v) for n, k, nm, v, o in
               zip(r["n1_rpm"], kvs, r["N"], r["V_Sigma_max"], ok) if o])
    summary = {"load_N_per_mm": load, "iso": inp.as_dict(), "sources": source,
               "n_E1_model_rpm": r["calc"]["n_E1"] / RPM, "max_K_v_ISO": float(max(kvs)),
               "max_V_Sigma_max": float(np.nanmax(r["V_Sigma_max"])), "params": dict(params)}
    (out / "kv.json").write_text(json.dumps(summary, indent=1))
    fig, ax = plt.subplots(figsize=(8, 4.8))
    plot_resonance(ax, [("simulated V_Σ,max", r["n1_rpm"], r["V_Sigma_max"]),
                        ("ISO 6336-1 method B K_v", r["n1_rpm"], np.array(kvs))],
                   r["calc"]["n_E1"] / RPM, n_from, n_to)
    ax.axvline(n_e1_iso, color="C1", ls="--", lw=0.8)
    ax.set_title(f"K_v (ISO, n_E1 = {n_e1_iso:.0f} rpm, dashed) beside V_Σ,max at {load:g} N/mm", fontsize=10)
    ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    fig.savefig(out / "kv.png", dpi=110)
    plt.close(fig)
    return summary

