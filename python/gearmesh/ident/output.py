"""What the identification writes into docs/validation/ident/: the CSV rows, the
sensitivity and Table 1 figures and the short forms of the results in ident.json."""

from __future__ import annotations

import csv
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .definitions import PAPER, TABLE1_TOL, label  # noqa: E402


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


def write_rows(path: Path, rows: Sequence[Mapping[str, Any]]) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(CSV_HEAD)
        for r in rows:
            w.writerow(_row_csv(r))


def sensitivity_plot(path: Path, model: str, best: Mapping[str, Any],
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


def table1_plot(path: Path, model: str, best: Sequence[Mapping[str, Any]],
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


def str_keys(d: Mapping[Any, Any]) -> dict[str, Any]:
    return {str(k): v for k, v in d.items()}


def _brief_cost(c: Mapping[str, Any]) -> dict[str, Any]:
    return {**c, "table1_rel_err": str_keys(c["table1_rel_err"])}


def brief(r: Mapping[str, Any]) -> dict[str, Any]:
    return {"label": r["label"], "inp": r["inp"], "optimum_N_per_mm": r.get("optimum"),
            "optimum_curve": str_keys(r.get("optimum_curve", {})), "steady": str_keys(r["steady"]),
            "cost_tan": _brief_cost(r["cost_tan"]), "cost_sec": _brief_cost(r["cost_sec"])}


def brief_start(s: Mapping[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {"label": s["label"], "inp": s["inp"]}
    for k in ("tan", "sec"):
        out[f"any_{k}"] = {**_brief_cost(s["any"][k]["cost"]), "steady": str_keys(s["any"][k]["steady"])}
        out[f"per_start_J_{k}"] = {str(q): v[k]["J"] for q, v in s["per_start"].items()}
    return out


def _cell(r: Mapping[str, Any], kick: bool = False) -> str:
    s = f"{r.get('period', '')}/{r.get('c_tan', 0):.2f}/{r.get('c_sec', 0):.2f}"
    return s + (f" (kick {r.get('kick', 0):g})" if kick else "")


def start_table_rows(model: str, s: Mapping[str, Any]) -> list[list[Any]]:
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
