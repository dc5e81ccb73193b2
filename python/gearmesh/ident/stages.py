"""The staged search of the identification (`study`): screening, refinement, optimum load,
the damper acting out of contact, other starts and the period-3 search, each a set of
cached tasks (`measure.run_tasks`), costed (`claims`) and written (`output`)."""

from __future__ import annotations

import csv
import json
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..runner import out_lock
from .claims import best_rows, cost, evaluate, fit_key, optimum_load, speed_score
from .definitions import ASSUMED, OPT_LOADS, PAPER, canonical, label, refinement_around, screening_grid, steady_tasks
from .measure import run_tasks
from .output import brief, brief_start, sensitivity_plot, start_table_rows, str_keys, table1_plot, write_rows


def _starts_stage(model: str, cands: Sequence[dict[str, Any]], kicks: Sequence[float],
                  run: Callable[[Sequence[Mapping[str, Any]], str], list[dict[str, Any]]]) -> list[dict[str, Any]]:
    """Every candidate at every speed of the model from the equilibrium and from every kick:
    the cost per start (the same start at all speeds) and with the best start per speed."""
    speeds = PAPER[model]["speeds"]
    base = run(steady_tasks(cands), f"starts {model} (equilibrium)")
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
                scores = [speed_score(model, rpm, r, key) for r in rs]
                chosen[rpm] = rs[int(np.argmin(scores))]
            anyc[key] = {"cost": cost(model, chosen, key), "steady": chosen}
        out.append({"inp": c, "label": label(c), "per_start": per_start, "any": anyc})

    def best_j(s: Mapping[str, Any]) -> float:
        return float(min(s["any"]["tan"]["cost"]["J"], s["any"]["sec"]["cost"]["J"]))

    out.sort(key=best_j)
    return out


def study(out: Path | str, fmu_path: Path, workers: int = 2, scheduler: str | None = None,
          serial: bool = False, quick: bool = False, progress: bool = True,
          log: Callable[[str], None] = print) -> dict[str, Any]:
    """The staged identification; writes screening.csv, refinement.csv, optimum.csv,
    alternatives.csv, ident.json and sensitivity_<model>.png into `out`; returns ident.json.
    One run at a time per `out` (`runner.out_lock`: a second is refused, ParameterError)."""
    out = Path(out)
    with out_lock(out, "ident"):
        return _study(out, fmu_path, workers, scheduler, serial, quick, progress, log)


def _study(out: Path, fmu_path: Path, workers: int, scheduler: str | None, serial: bool, quick: bool,
           progress: bool, log: Callable[[str], None]) -> dict[str, Any]:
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
    rows1 = evaluate(combos, run(steady_tasks(combos), "screening"))
    write_rows(out / "screening.csv", rows1)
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
        centres = best_rows(rows1, m, n_ref, "cost_tan") + best_rows(rows1, m, 1, "cost_sec")
        for ci, cen in enumerate(centres[: (1 if quick else 3)]):
            ax = refinement_around(cen["inp"])
            if quick:
                ax = {"zeta": ax["zeta"][3:6:2], "j_bn_mm": ax["j_bn_mm"][2::2]}
            flat = [c for v in ax.values() for c in v]
            rows = evaluate(flat, run(steady_tasks(flat), f"refine {m} {ci + 1}"))
            all_rows += rows
            it = iter(rows)
            grouped = {k: [next(it) for _ in v] for k, v in ax.items()}
            if ci == 0:
                sens[m] = (cen["inp"], grouped)
    write_rows(out / "refinement.csv", all_rows[len(rows1):])
    for m in models:
        if m in sens:
            sensitivity_plot(out / f"sensitivity_{m}.png", m, *sens[m])
    # Stage 3: the optimum load of the finalists.
    finalists = {m: best_rows(all_rows, m, 1 if quick else 3, "cost_tan")
                 + best_rows(all_rows, m, 0 if quick else 1, "cost_sec") for m in models}
    opt_rows = []
    loads = OPT_LOADS[2:5] if quick else OPT_LOADS
    assumed_rows: dict[str, dict[str, Any]] = {}
    for m in models:
        fins = list({canonical(r["inp"]): r for r in finalists[m]}.values())
        # The assumed set of docs/VALIDATION.md beside the finalists (not in the quick form).
        found = [r for r in rows1 if canonical(r["inp"]) == canonical(ASSUMED[m])]
        if found and not quick:
            assumed_rows[m] = found[0]
            if canonical(ASSUMED[m]) not in {canonical(r["inp"]) for r in fins}:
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
        closest = [min(mine, key=fit_key(k)) for k in ("cost_tan", "cost_sec")]
        table1_plot(out / f"table1_{m}.png", m, list({canonical(r["inp"]): r for r in closest}.values()),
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
        pool = (finalists[m] + best_rows(all_rows, m, 0 if quick else 6, "cost_tan")
                + best_rows(all_rows, m, 0 if quick else 2, "cost_sec"))
        for r in pool:
            cands.setdefault(canonical(r["inp"]), dict(r["inp"]))
        if m == "WBlin" and not quick:
            scr = [c for c in combos if c["model"] == m]
            two = [rpm for rpm, want in PAPER[m]["periods"].items() if want > 1]
            tasks = [{"kind": "kicked", "inp": c, "rpm": rpm, "kick": k} for c in scr for rpm in two for k in kicks]
            hit: dict[str, set[int]] = {}
            for tk, r in zip(tasks, run(tasks, "starts screen")):
                if r.get("period") == PAPER[m]["periods"][tk["rpm"]]:
                    hit.setdefault(canonical(tk["inp"]), set()).add(tk["rpm"])
            screen_cost = {canonical(r["inp"]): r["cost_tan"]["J"] for r in rows1}
            for k in sorted(hit, key=lambda k: (-len(hit[k]), screen_cost.get(k, 1e9)))[:8]:
                cands.setdefault(k, json.loads(k))
        starts[m] = _starts_stage(m, list(cands.values()), kicks, run)
        for s in starts[m]:
            start_rows += start_table_rows(m, s)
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
                    hits3.setdefault(canonical(hi), dict(hi))
        # Every set with a period 3 at 180 rpm, at all speeds from all starts.
        full = _starts_stage("WBlin", list(hits3.values()), kicks, run)
        with open(out / "starts.csv", "a", newline="") as fh:
            csv.writer(fh).writerows([row for s in full for row in start_table_rows("WBlin", s)])
        summary["period3_search_180rpm"] = {"cases": len(tasks), "periods_found": counts,
                                            "period3_sets_all_speeds": [brief_start(s) for s in full]}
    for m in models:
        summary["models"][m] = {
            "best_tan": [brief(r) for r in finalists[m]],
            "best_sec": [brief(r) for r in sorted(finalists[m], key=lambda r: r["cost_sec"]["J"])][:3],
            "screening_best": [brief(r) for r in best_rows(rows1, m, 5, "cost_tan")],
            "always_damped": [{"zeta_ext": a["zeta_ext"], "steady": str_keys(a["steady"]),
                               "J_tan": a["cost_tan"]["J"], "J_sec": a["cost_sec"]["J"],
                               "periods_missed": a["cost_tan"]["periods_missed"]} for a in alternatives[m]],
            "reproduced": any(r["cost_tan"]["reproduced"] or r["cost_sec"]["reproduced"] for r in finalists[m]),
            "starts_best": [brief_start(s) for s in starts[m][:5]],
            "assumed": brief(assumed_rows[m]) if m in assumed_rows else None,
        }
    summary["cpu_s"] = round(cpu, 1)
    summary["wall_s"] = round(time.time() - t_wall, 1)
    summary["tasks"] = len(list(cache.glob("*.json")))
    (out / "ident.json").write_text(json.dumps(summary, indent=1, default=str))
    log(f"ident: {summary['tasks']} cases, {summary['cpu_s']} s CPU in the tasks, {summary['wall_s']} s wall")
    return summary
