"""The paper's study for the locomotive case, written to docs/validation/ (PNG + CSV).

    PYTHONPATH=python .venv/bin/python -m gearmesh study [--fmu PATH] [--out DIR] [--quick]

Figures (numbers as in the paper): 3 contact functions, 5/8 stiffness and reduced stiffness,
6 resonance curves of ideal profiles, 9 Fourier components, 10 ε_t and c̃_γ against load,
11 resonance curves with long relief, 12 steady-state V_Σ and V_F at 50 N/mm, 13 / Table 1
the realised stiffness over one response period and its N = 1 speed. Every figure's data
goes to a CSV next to its PNG; summary.json collects the numbers VALIDATION.md quotes.
"""

import csv
import json
import math
import tempfile
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .config import MM, ROOT, RPM, ParamValue  # noqa: E402
from .defaults import GEARMESH, pinion_base_radius  # noqa: E402
from .fmu import GearMeshFMU  # noqa: E402
from .metrics import response_period  # noqa: E402
from .runup import resonance_curve, run_up  # noqa: E402
from .static import run_static  # noqa: E402

IDEAL: dict[str, ParamValue] = {"C_a1": 0.0, "C_a2": 0.0}
LONG: dict[str, ParamValue] = {"C_a1": 50e-6, "C_a2": 50e-6}
WBLIN: dict[str, ParamValue] = {"stiffness_model": "wb_linear"}
# The paper's WBHKp: non-linear single pair stiffness and rim influence of built-up gears
# (here web thickness half the face width, rim thickness three modules: C_R = 0.92).
WBHKP: dict[str, ParamValue] = {"stiffness_model": "wb_nonlinear", "b_s": 0.075, "s_R": 0.036}
LOADS_STUDY = [50, 100, 200, 350, 500, 700]


def write_csv(path: Path, header: list[str], rows: list) -> None:
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)


def save_figure(fig: Any, png: Path, csv_path: Path, header: list[str], rows: list, dpi: int = 110) -> None:
    """Writes the figure to `png` and its data (header, rows) to `csv_path`; closes the figure."""
    fig.tight_layout()
    fig.savefig(png, dpi=dpi)
    plt.close(fig)
    write_csv(csv_path, header, rows)


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    with open(path) as f:
        r = csv.reader(f)
        head = next(r)
        data = np.array([[float(x) for x in row] for row in r])
    return head, data


def fig3_contact_functions(out: Path, summary: dict) -> None:
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    rows = []
    for ax, (label, prm) in zip(axes, [("ideal profiles", IDEAL), ("long relief 50 µm", LONG)]):
        with tempfile.TemporaryDirectory() as tmp:
            rep = run_static({**prm, **WBLIN}, [300], csv_dir=tmp)
            _, d = read_csv(Path(tmp) / "contact_function.csv")
        g, delta = d[:, 0], d[:, 1]
        p_b = rep["p_b_mm"]
        r_b1 = pinion_base_radius() / MM  # mm: g = g_C + r_b1 φ1
        for j in range(-1, 3):
            phi = np.degrees((g + j * p_b) / r_b1)
            sel = delta < 60
            ax.plot(phi[sel], delta[sel], lw=1)
        ax.set_title(f"Fig. 3: contact functions δ_j(φ1), {label}")
        ax.set_xlabel("pinion angle φ1 (deg, from the start of contact of pair 0)")
        ax.set_ylim(-2, 60)
        ax.grid(alpha=0.3)
        rows += [[label, a, b] for a, b in zip(g, delta)]
    axes[0].set_ylabel("δ (µm)")
    save_figure(fig, out / "fig03_contact_functions.png", out / "fig03_contact_functions.csv",
                ["profile", "g_mm", "delta_um"], rows)


def fig5_8_stiffness(out: Path, summary: dict) -> None:
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    rows = []
    for col, (label, prm) in enumerate([("ideal profiles (Fig. 5)", IDEAL), ("long relief, WBHKp (Fig. 8)", LONG)]):
        for load in (50, 200, 700):
            with tempfile.TemporaryDirectory() as tmp:
                run_static({**prm, **WBHKP}, [load], csv_dir=tmp)
                _, d = read_csv(Path(tmp) / f"stiffness_{load}.csv")
            axes[0, col].plot(d[:, 0], d[:, 1], label=f"{load} N/mm")
            axes[1, col].plot(d[:, 0], d[:, 2], label=f"{load} N/mm")
            rows += [[label, load, a, b, c] for a, b, c in d]
        axes[0, col].set_title(f"s(φ1; Δσ), {label}")
        axes[1, col].set_title(f"ŝ(φ1; Δσ), {label}")
        axes[1, col].set_xlabel("φ1 over one mesh period (deg)")
        for ax in axes[:, col]:
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
    axes[0, 0].set_ylabel("N/(mm·µm)")
    axes[1, 0].set_ylabel("N/(mm·µm)")
    save_figure(fig, out / "fig05_08_stiffness.png", out / "fig05_08_stiffness.csv",
                ["case", "load_N_per_mm", "phi1_deg", "s", "s_hat"], rows)


def fig9_10_static(out: Path, summary: dict) -> None:
    loads = [25, 50, 75, 100, 150, 200, 250, 300, 350, 400, 500, 600, 700, 800, 900, 1000]
    res = {}
    for name, prm in [("WBlin", {**LONG, **WBLIN}), ("WBHKp", {**LONG, **WBHKP}),
                      ("WBlin ideal", {**IDEAL, **WBLIN})]:
        res[name] = run_static(prm, loads)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    rows = []
    f = np.array([l["fourier"] for l in res["WBHKp"]["loads"]])
    for k in range(4):
        ax.plot(loads, f[:, k], "o-", label=f"C_{k + 1}/C_0")
    for l in res["WBHKp"]["loads"]:
        rows.append([l["load_N_per_mm"]] + l["fourier"])
    ax.set_title("Fig. 9: Fourier components of ŝ, long relief, WBHKp")
    ax.set_xlabel("F_N/b (N/mm)")
    ax.grid(alpha=0.3)
    ax.legend()
    save_figure(fig, out / "fig09_fourier.png", out / "fig09_fourier.csv",
                ["load_N_per_mm"] + [f"C{k}_over_C0" for k in range(1, 7)], rows)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    rows = []
    for name, r in res.items():
        a1.plot(loads, [l["eps_t"] for l in r["loads"]], "o-", label=name)
        a2.plot(loads, [l["c_gamma"] for l in r["loads"]], "o-", label=name)
        rows += [[name, l["load_N_per_mm"], l["eps_t"], l["c_gamma"], l["ste_pp_um"]] for l in r["loads"]]
    a1.set_title("Fig. 10: load-dependent contact ratio ε_t")
    a2.set_title("gear engagement stiffness c̃_γ (N/(mm·µm))")
    for a in (a1, a2):
        a.set_xlabel("F_N/b (N/mm)")
        a.grid(alpha=0.3)
        a.legend()
    save_figure(fig, out / "fig10_eps_t_c_gamma.png", out / "fig10_eps_t_c_gamma.csv",
                ["model", "load_N_per_mm", "eps_t", "c_gamma", "ste_pp_um"], rows)
    summary["static"] = {n: {"eps_t_zero_load": r["eps_t_zero_load"], "c_single_max": r["c_single_max"],
                             "loads": r["loads"]} for n, r in res.items()}


def _resonance_set(fmu: GearMeshFMU, out: Path, fname: str, title: str, cases: list, n_lo: float, n_hi: float,
                   duration: float, summary_key: str, summary: dict) -> None:
    fig, ax = plt.subplots(figsize=(9, 5))
    rows = []
    peaks = {}
    for label, load, prm in cases:
        d = run_up(fmu, load, n_lo * RPM, n_hi * RPM, duration, params=prm,
                   outputs=("V_Sigma_max", "separated"))
        c = d["calc"]
        n, v = resonance_curve(d, RPM, bins=300)  # n in rpm
        ax.plot(n, v, lw=1, label=label)
        i = int(np.nanargmax(v))
        sep = d["separated"] > 0
        peaks[label] = {"n_E1_rpm": c["n_E1"] / RPM, "peak_rpm": float(n[i]), "peak_V": float(v[i]),
                        "peak_N": float(n[i] * RPM * c["z1"] / c["omega_s"]),
                        "separated_speed_fraction": float(np.mean(sep)),
                        "curve": [[float(a), float(b)] for a, b in zip(n, v) if np.isfinite(b)]}
        rows += [[label, load, a, b] for a, b in zip(n, v) if np.isfinite(b)]
        ax.axvline(c["n_E1"] / RPM, color=ax.lines[-1].get_color(), ls=":", lw=0.8)
    ax.set_title(title)
    ax.set_xlabel("pinion speed n1 (rpm); dotted: n_E1 (N = 1) of each load")
    ax.set_ylabel("V_Σ,max")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    save_figure(fig, out / f"{fname}.png", out / f"{fname}.csv",
                ["case", "load_N_per_mm", "n1_rpm", "V_Sigma_max"], rows)
    summary[summary_key] = {k: {kk: vv for kk, vv in p.items() if kk != "curve"} for k, p in peaks.items()}
    summary[summary_key + "_curves"] = {k: p["curve"] for k, p in peaks.items()}


def fig6_ideal(fmu: GearMeshFMU, out: Path, summary: dict, quick: bool) -> None:
    loads = [50, 200, 700] if quick else [50, 200, 500, 700]
    dur = 1.5 if quick else 3.0
    cases = [(f"ζ = 0.01, {l} N/mm, WBlin", l, {**IDEAL, **WBLIN, "zeta": 0.01}) for l in loads]
    _resonance_set(fmu, out, "fig06a_resonance_ideal_small_damping",
                   "Fig. 6a: ideal profiles, small damping (ζ = 0.01), WBlin", cases, 100, 1600, dur,
                   "fig6_small_damping", summary)
    cases = [(f"ζ = 0.05, {l} N/mm, WBlin", l, {**IDEAL, **WBLIN}) for l in loads]
    cases += [(f"ζ = 0.05, {l} N/mm, WBHKp", l, {**IDEAL, **WBHKP}) for l in (50, 700)]
    _resonance_set(fmu, out, "fig06b_resonance_ideal_normal_damping",
                   "Fig. 6b–f: ideal profiles, normal damping (ζ = 0.05)", cases, 100, 1600, dur,
                   "fig6_normal_damping", summary)


def fig11_relief(fmu: GearMeshFMU, out: Path, summary: dict, quick: bool) -> None:
    loads = [50, 200, 350, 700] if quick else LOADS_STUDY
    dur = 1.5 if quick else 3.0
    for name, prm in [("WBlin", WBLIN), ("WBHKp", WBHKP)]:
        cases = [(f"{l} N/mm", l, {**LONG, **prm}) for l in loads]
        _resonance_set(fmu, out, f"fig11_resonance_long_relief_{name}",
                       f"Fig. 11: long relief 50 µm, {name}, ζ = 0.05", cases, 100, 1600, dur,
                       f"fig11_{name}", summary)


def _steady(fmu: GearMeshFMU, rpm: float, prm: dict, m: int = 100, n_rec: int = 12) -> tuple[dict, int, int]:
    t_m = 2 * math.pi / (GEARMESH["z1"] * rpm * RPM)
    n_settle = math.ceil(0.25 / t_m)
    s, c = fmu.start(50.0, rpm, params=prm, name="steady")
    for k in range(n_settle):
        fmu.do_step(s, k * t_m, t_m)
    t0 = n_settle * t_m
    d: dict[str, Any] = fmu.run(s, t0 + n_rec * t_m, t_m / m, t0=t0,
                outputs=("F_mesh", "V_Sigma", "dsigma", "F_pair_1", "F_pair_2", "F_pair_3",
                         "tooth_1", "c_mesh", "phi1"))
    s.freeInstance()
    d["calc"] = c
    return d, response_period(d["dsigma"], m), m


def _realised_stiffness(d: dict, p: int, m: int) -> tuple[float, float]:
    """Mean of c_mesh over one response period (p mesh periods of m samples; one period if
    not periodic), N/m², and the pinion speed of N = 1 for it, rpm (paper's Table 1)."""
    c = d["calc"]
    c_real = float(np.mean(d["c_mesh"][:(p if p else 1) * m]))
    return c_real, math.sqrt(c_real * c["b"] / c["m_red"]) / c["z1"] / RPM


def fig12_13_low_load(fmu: GearMeshFMU, out: Path, summary: dict, quick: bool) -> None:
    speeds = [180, 320, 600, 900, 1200]
    f_nom = 50e3 * GEARMESH["b"]
    table: dict = {}
    rows = []
    fig, axes = plt.subplots(2, len(speeds), figsize=(16, 6), sharey=True)
    for row, (name, prm) in enumerate([("WBlin", {**LONG, **WBLIN}), ("WBHKp", {**LONG, **WBHKP})]):
        for col, rpm in enumerate(speeds):
            d, p, m = _steady(fmu, rpm, prm)
            n = (p if p else 1) * m + 1
            phi = np.degrees(d["phi1"][:n] - d["phi1"][0])
            ax = axes[row, col]
            ax.plot(phi, d["V_Sigma"][:n], "k", lw=1.2, label="V_Σ")
            for k in (1, 2, 3):
                ax.plot(phi, d[f"F_pair_{k}"][:n] / f_nom, lw=0.8, label=f"V_F slot {k}")
            ax.set_title(f"{name}, {rpm} rpm: period {p if p else 'not periodic'}", fontsize=9)
            ax.set_xlabel("φ1 (deg)")
            ax.grid(alpha=0.3)
            c_real, n_s = _realised_stiffness(d, p, m)
            table.setdefault(name, {})[rpm] = {
                "period": p, "V_Sigma_max": float(d["V_Sigma"][:n].max()),
                "separated_fraction": float(np.mean(d["F_mesh"][:n] == 0)),
                "c_realised": c_real * 1e-9, "n_1s_rpm": n_s}
            rows += [[name, rpm, a, b, e / f_nom, g / f_nom, h / f_nom, cm * 1e-9]
                     for a, b, e, g, h, cm in zip(phi, d["V_Sigma"][:n], d["F_pair_1"][:n],
                                                  d["F_pair_2"][:n], d["F_pair_3"][:n], d["c_mesh"][:n])]
    axes[0, 0].set_ylabel("V_Σ, V_F (WBlin)")
    axes[1, 0].set_ylabel("V_Σ, V_F (WBHKp)")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("Fig. 12: long relief, 50 N/mm: V_Σ and single tooth factors over one response period")
    save_figure(fig, out / "fig12_steady_50Nmm.png", out / "fig12_steady_50Nmm.csv",
                ["model", "n1_rpm", "phi1_deg", "V_Sigma", "V_F_1", "V_F_2", "V_F_3", "c_mesh_N_per_mm_um"], rows,
                dpi=100)
    # Fig. 13: the N = 1 speed of the realised stiffness against the speed.
    sweep = [150, 250, 350, 450, 550, 650, 800, 1000, 1200, 1400] if not quick else [200, 400, 600, 900, 1200]
    fig, ax = plt.subplots(figsize=(7, 5))
    rows13 = []
    for name, prm in [("WBlin", {**LONG, **WBLIN}), ("WBHKp", {**LONG, **WBHKP})]:
        ns = []
        for rpm in sweep:
            d, p, m = _steady(fmu, rpm, prm)
            c_real, n_s = _realised_stiffness(d, p, m)
            ns.append(n_s)
            rows13.append([name, rpm, p, c_real * 1e-9, n_s])
        ax.plot(sweep, ns, "o-", label=name)
    ax.plot(sweep, sweep, "k", lw=0.8, label="ñ'_1s = n1")
    ax.set_xlabel("n1 (rpm)")
    ax.set_ylabel("ñ'_1s (rpm): N = 1 speed of the realised stiffness")
    ax.set_title("Fig. 13: realised stiffness, long relief, 50 N/mm")
    ax.grid(alpha=0.3)
    ax.legend()
    save_figure(fig, out / "fig13_realised_stiffness.png", out / "table1_fig13_realised_stiffness.csv",
                ["model", "n1_rpm", "period", "c_realised_N_per_mm_um", "n_1s_rpm"], rows13)
    summary["table1"] = table
    summary["fig13"] = rows13


def main(fmu_path: str | Path | None = None, out: str | Path | None = None, quick: bool = False) -> dict:
    """Runs the whole study into `out` (default docs/validation) and returns summary.json's content."""
    out = Path(out or ROOT / "docs" / "validation")
    out.mkdir(parents=True, exist_ok=True)
    summary: dict = {}
    fig3_contact_functions(out, summary)
    fig5_8_stiffness(out, summary)
    fig9_10_static(out, summary)
    with GearMeshFMU(fmu_path) as fmu:
        fig6_ideal(fmu, out, summary, quick)
        fig11_relief(fmu, out, summary, quick)
        fig12_13_low_load(fmu, out, summary, quick)
    summary = {k: v for k, v in summary.items() if not k.endswith("_curves")}
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    return summary
