"""Run-ups over loads × variants on dask.distributed, resumable.

Every case (one variant at one load) is one task: a run-up whose resonance curve goes to
cases/<key>.csv in the output folder, written under a temporary name of its own and renamed
when it is complete, with a completion record (row count, SHA-256) as its last line. The key
holds a hash of everything the result depends on (the FMU's bytes, the parameters, the load,
the speed range, the duration, the output interval and the bins), so a finished case is
skipped when the sweep runs again and a changed case is computed anew. A case file counts as
finished only if it verifies (`verify_case`: the record, the hash, the header, the row count,
finite values in range); anything else is computed again and reported in `recomputed`. One
sweep at a time writes into an output folder (`runner.out_lock`; a second is refused).
The FMU travels to the workers as bytes, so a remote cluster (`--scheduler ADDRESS`) needs
no shared file system, only the gearmesh package installed on its workers.
"""

from __future__ import annotations

import csv
import hashlib
import io
import itertools
import json
import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .commands import runup_curve, write_csv  # noqa: E402
from .config import ParameterError, ParamValue, VariableInfo, parse_value, show  # noqa: E402
from .runner import FmuBytes, atomic_write, out_lock, run_cached, seal, unseal, worker_fmu  # noqa: E402

__all__ = ["Case", "parse_vary", "plan", "run_case", "sweep", "verify_case", "case_text", "V_MAX"]

CASE_HEADER = ["n1 (rpm)", "N (1)", "V_Sigma_max (1)"]
#: Largest V_Σ,max a case may hold: GearMesh fails a step whose mesh force exceeds 100 × the
#: nominal force, so anything above 1000 is damage, not a result.
V_MAX = 1e3


@dataclass(frozen=True)
class Case:
    """One run-up of a sweep."""

    variant: str  #: label, e.g. "C_a1=20 µm" ("base" without --vary)
    params: Mapping[str, ParamValue]  #: the full parameter set (SI)
    load: float  #: N/mm
    n_from: float  #: rpm
    n_to: float  #: rpm
    seconds: float
    step: float  #: output interval, s
    bins: int
    fmu_sha: str

    def key(self) -> str:
        """File name stem: readable prefix and a hash of everything the result depends on."""
        spec = json.dumps({"params": dict(sorted(self.params.items())), "load": self.load, "from": self.n_from,
                           "to": self.n_to, "seconds": self.seconds, "step": self.step, "bins": self.bins,
                           "fmu": self.fmu_sha}, sort_keys=True)
        digest = hashlib.sha256(spec.encode()).hexdigest()[:12]
        return f"{slug(self.variant)}__{self.load:g}Npmm__{digest}"


def parse_vary(texts: Sequence[str], variables: Mapping[str, VariableInfo]) -> list[tuple[str, dict[str, ParamValue]]]:
    """--vary NAME=V1,V2,... (several: all combinations) -> [(label, {name: SI value})]."""
    axes: list[list[tuple[str, str, ParamValue]]] = []
    for text in texts:
        if "=" not in text:
            raise ParameterError(f"--vary {text!r}: write NAME=V1,V2,..., e.g. C_a1=20um,40um")
        name, values = (s.strip() for s in text.split("=", 1))
        var = variables.get(name)
        if var is None or var.causality != "parameter":
            raise ParameterError(f"--vary {name}: not a parameter of the FMU")
        vals = [v.strip() for v in values.split(",") if v.strip()]
        if not vals:
            raise ParameterError(f"--vary {name}: give at least one value")
        axis = []
        for v in vals:
            si = parse_value(var, v)
            axis.append((name, show(var, float(si)) if isinstance(si, (int, float)) and not isinstance(si, bool)
                         else str(si), si))
        axes.append(axis)
    if not axes:
        return [("base", {})]
    out = []
    for combo in itertools.product(*axes):
        label = ", ".join(f"{n}={s}" for n, s, _ in combo)
        out.append((label, {n: v for n, _, v in combo}))
    return out


def slug(label: str) -> str:
    """A variant label as part of a file name: 'C_a1=20 µm, zeta=0.05' -> 'C_a1=20um_zeta=0.05'."""
    text = label.replace("µ", "u").replace("·", "").replace(", ", "_").replace(" ", "")
    return re.sub(r"[^A-Za-z0-9_.=-]+", "", text)


def run_case(case: Case, fmu_sha: str, fmu_data: bytes | None = None, fmu_path: str | None = None) -> dict[str, Any]:
    """Runs one case (on a worker or here; the FMU of hash fmu_sha from its bytes or its
    path, `runner.worker_fmu`): the resonance curve as lists."""
    fmu = worker_fmu(fmu_sha, fmu_data, fmu_path)
    r = runup_curve(fmu, case.params, case.load, case.n_from, case.n_to, case.seconds, case.step,
                    case.bins, progress=False)
    return {"n1_rpm": r["n1_rpm"].tolist(), "N": r["N"].tolist(), "V_Sigma_max": r["V_Sigma_max"].tolist(),
            "pid": os.getpid()}


def case_text(res: Mapping[str, Any]) -> tuple[str, int]:
    """The CSV text of a case's result (the bins with a finite V_Σ,max, as runup.csv) and
    its number of rows."""
    rows = [r for r in zip(res["n1_rpm"], res["N"], res["V_Sigma_max"]) if all(math.isfinite(x) for x in r)]
    buf = io.StringIO()
    write_csv(buf, CASE_HEADER, rows)
    return buf.getvalue(), len(rows)


def _write_case(path: Path, res: Mapping[str, Any]) -> None:
    text, rows = case_text(res)
    atomic_write(path, seal(text, rows))


def verify_case(path: Path, case: Case) -> tuple[dict[str, np.ndarray] | None, str]:
    """The columns of a finished case file, or (None, why it does not count as finished):
    missing, no completion record or a hash that does not match (`runner.unseal`), another
    header, a row count other than its record's or above the bins, values that are not
    finite, speeds outside the case's range or V_Σ,max outside 0 … V_MAX."""
    text, rows, why = unseal(path)
    if text is None:
        return None, why
    lines = list(csv.reader(io.StringIO(text)))
    if not lines or lines[0] != CASE_HEADER:
        return None, "not a case file (another header)"
    body = lines[1:]
    if len(body) != rows or rows > case.bins or rows == 0:
        return None, f"{len(body)} rows where its record says {rows} (of at most {case.bins})"
    try:
        data = np.array([[float(x) for x in r] for r in body])
    except ValueError:
        return None, "a row that is not three numbers"
    if data.shape[1] != 3 or not np.all(np.isfinite(data)):
        return None, "a row that is not three finite numbers"
    n1, ratio, v = data.T
    if np.any(n1 < case.n_from) or np.any(n1 > case.n_to) or np.any(ratio <= 0):
        return None, "a speed outside the case's range"
    if np.any(v < 0) or np.any(v > V_MAX):
        return None, f"a V_Σ,max outside 0 … {V_MAX:g}"
    return {h: data[:, i] for i, h in enumerate(CASE_HEADER)}, ""


def plan(base: Mapping[str, ParamValue], variants: Sequence[tuple[str, Mapping[str, ParamValue]]],
         loads: Sequence[float], n_from: float, n_to: float, seconds: float, step: float, bins: int,
         fmu_sha: str) -> list[Case]:
    """All cases of a sweep: every variant at every load."""
    return [Case(label, {**base, **vp}, float(load), n_from, n_to, seconds, step, bins, fmu_sha)
            for label, vp in variants for load in loads]


def sweep(fmu_path: Path, base: Mapping[str, ParamValue], variants: Sequence[tuple[str, Mapping[str, ParamValue]]],
          loads: Sequence[float], n_from: float, n_to: float, seconds: float, out: Path | str,
          step: float, bins: int = 120, scheduler: str | None = None, workers: int = 2,
          serial: bool = False, fmt: str = "csv", progress: bool = True) -> dict[str, Any]:
    """Runs the sweep (finished cases skipped: those whose file verifies), then writes
    sweep.csv or sweep.parquet (variant, load, n1, N, V_Σ,max), sweep_<variant>.png maps of
    V_Σ,max(n1, load) and sweep.json (the cases, which were computed in this run, which of
    them again because their file did not verify, with why, and which skipped). ParameterError
    if another sweep writes into `out`."""
    if fmt not in ("csv", "parquet"):
        raise ParameterError(f"--format {fmt!r}: csv or parquet")
    out = Path(out)
    with out_lock(out, "sweep"):
        return _sweep(fmu_path, base, variants, loads, n_from, n_to, seconds, out, step, bins, scheduler, workers,
                      serial, fmt, progress)


def _sweep(fmu_path: Path, base: Mapping[str, ParamValue], variants: Sequence[tuple[str, Mapping[str, ParamValue]]],
           loads: Sequence[float], n_from: float, n_to: float, seconds: float, out: Path, step: float, bins: int,
           scheduler: str | None, workers: int, serial: bool, fmt: str, progress: bool) -> dict[str, Any]:
    cases_dir = out / "cases"
    cases_dir.mkdir(parents=True, exist_ok=True)
    blob = FmuBytes.read(fmu_path)
    cases = plan(base, variants, loads, n_from, n_to, seconds, step, bins, blob.sha)
    todo: dict[str, Case] = {}
    recomputed: list[dict[str, str]] = []
    for c in cases:
        _, why = verify_case(cases_dir / f"{c.key()}.csv", c)
        if why:
            todo[c.key()] = c
            if why != "missing":
                recomputed.append({"key": c.key(), "file": f"cases/{c.key()}.csv", "why": why})
    skipped = [c.key() for c in cases if c.key() not in todo]
    computed: list[str] = []
    workers_seen: set[int] = set()

    def store(key: str, res: Mapping[str, Any]) -> None:
        _write_case(cases_dir / f"{key}.csv", res)
        computed.append(key)
        workers_seen.add(res["pid"])

    run_cached(run_case, todo, blob, store, scheduler=scheduler, workers=workers, serial=serial,
               progress=progress, desc="sweep", key_prefix="gearmesh")
    rows: list[tuple[str, float, float, float, float]] = []
    curves: dict[str, dict[str, np.ndarray]] = {}
    for c in cases:
        d, why = verify_case(cases_dir / f"{c.key()}.csv", c)
        if d is None:
            raise ParameterError(f"{cases_dir / (c.key() + '.csv')}: changed while the sweep ran ({why})")
        curves[c.key()] = d
        rows += [(c.variant, c.load, n, r, v) for n, r, v in zip(d["n1 (rpm)"], d["N (1)"], d["V_Sigma_max (1)"])]
    header = ["variant", "load (N/mm)", "n1 (rpm)", "N (1)", "V_Sigma_max (1)"]
    (out / "sweep.csv").unlink(missing_ok=True)
    (out / "sweep.parquet").unlink(missing_ok=True)
    if fmt == "parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq

        columns = {h: [r[i] for r in rows] for i, h in enumerate(header)}
        pq.write_table(pa.table(columns), out / "sweep.parquet")
    else:
        write_csv(out / "sweep.csv", header, rows)
    maps = _plot_maps(out, cases, curves, loads)
    summary = {"cases": [{"key": c.key(), "variant": c.variant, "load_N_per_mm": c.load} for c in cases],
               "computed": computed, "skipped": skipped, "recomputed": recomputed,
               "worker_pids": sorted(workers_seen),
               "scheduler": scheduler or ("serial" if serial else f"local cluster, {workers} workers"),
               "maps": maps, "from_rpm": n_from, "to_rpm": n_to, "seconds": seconds, "output_interval_s": step,
               "bins": bins, "format": fmt}
    (out / "sweep.json").write_text(json.dumps(summary, indent=1))
    return summary


def _plot_maps(out: Path, cases: Sequence[Case], curves: Mapping[str, Mapping[str, np.ndarray]],
               loads: Sequence[float]) -> list[str]:
    names = []
    variants = list(dict.fromkeys(c.variant for c in cases))
    for variant in variants:
        grid = []
        n1 = np.empty(0)
        for load in loads:
            c = next(c for c in cases if c.variant == variant and c.load == float(load))
            d = curves[c.key()]
            full = np.full(c.bins, np.nan)
            centres = np.linspace(c.n_from, c.n_to, c.bins + 1)
            centres = 0.5 * (centres[1:] + centres[:-1])
            idx = np.searchsorted(centres, d["n1 (rpm)"] - 1e-9 * c.n_to)
            full[np.clip(idx, 0, c.bins - 1)] = d["V_Sigma_max (1)"]
            grid.append(full)
            n1 = centres
        fig, ax = plt.subplots(figsize=(8, 4.5))
        ys = np.array([float(x) for x in loads])
        mesh = ax.pcolormesh(n1, ys, np.array(grid), shading="nearest", cmap="viridis")
        fig.colorbar(mesh, ax=ax, label="V_Σ,max")
        ax.set_xlabel("pinion speed n1 (rpm)")
        ax.set_ylabel("F/b (N/mm)")
        ax.set_title(f"V_Σ,max(n1, load): {variant}", fontsize=10)
        fig.tight_layout()
        name = f"sweep_{slug(variant)}.png"
        fig.savefig(out / name, dpi=100)
        plt.close(fig)
        names.append(name)
    return names
