"""The identification's judgement against the paper: the cost of a combination (`cost`), the
optimum load of a run-up series, and the ranking of the combinations measured."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from .definitions import OPTIMUM_TOL, PAPER, TABLE1_TOL, canonical, label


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


def speed_score(model: str, rpm: int, r: Mapping[str, Any], stiffness: str) -> float:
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


def evaluate(combos: Sequence[Mapping[str, Any]], results: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Groups the steady results per combination and costs them under both stiffness definitions."""
    it = iter(results)
    rows = []
    for c in combos:
        steady = {rpm: next(it) for rpm in PAPER[c["model"]]["speeds"]}
        rows.append({"inp": dict(c), "label": label(c), "steady": steady,
                     "cost_tan": cost(c["model"], steady, "tan"), "cost_sec": cost(c["model"], steady, "sec")})
    return rows


def best_rows(rows: Sequence[dict[str, Any]], model: str, k: int, key: str = "cost_tan") -> list[dict[str, Any]]:
    out: list[dict[str, Any]] = []
    seen: set[str] = set()
    if k <= 0:
        return out
    for r in sorted((r for r in rows if r["inp"]["model"] == model), key=lambda r: r[key]["J"]):
        c = canonical(r["inp"])
        if c not in seen:
            seen.add(c)
            out.append(r)
        if len(out) == k:
            break
    return out


def fit_key(key: str) -> Callable[[Mapping[str, Any]], float]:
    """Sort key: Table 1 and periods only (S + P of `key`), without the optimum."""
    def f(r: Mapping[str, Any]) -> float:
        return float(r[key]["S"] + r[key]["P"])
    return f
