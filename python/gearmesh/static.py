"""Static mesh analyses through the `gearmesh static` command (built by cargo)."""

from __future__ import annotations

import json
import subprocess
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .config import ROOT, ParamValue, static_binary

BIN = static_binary()


def ensure_binary() -> Path:
    """Builds the release `gearmesh` binary when it is missing (unless $GEARMESH_BIN names one)."""
    if not BIN.exists():
        subprocess.run(["cargo", "build", "--release", "--bin", "gearmesh"], cwd=ROOT, check=True)
    return BIN


def run_static(params: Mapping[str, ParamValue] | None = None,
               loads: Sequence[float] = (50, 100, 200, 350, 500, 700),
               csv_dir: str | Path | None = None) -> dict[str, Any]:
    """Runs `gearmesh static` with FMU parameter names (SI values or enumeration item names)
    and specific loads in N/mm; returns the parsed JSON."""
    cmd = [str(ensure_binary()), "static", "--load", ",".join(str(l) for l in loads)]
    for k, v in (params or {}).items():
        if isinstance(v, bool):
            v = "true" if v else "false"
        cmd += ["--set", f"{k}={v}"]
    if csv_dir is not None:
        cmd += ["--csv", str(csv_dir)]
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        raise RuntimeError(out.stderr.strip())
    return json.loads(out.stdout)


def model_table(loads: Sequence[float] = (50, 100, 200, 350, 500, 700)) -> str:
    """Markdown table of c̃_γ and ε_t of the locomotive pair: both WB models, with and
    without relief (the table in docs/MODEL.md)."""
    rows = ["| model | relief | load N/mm | ε_t | c̃_γ N/(mm·µm) | STE p-p µm |",
            "|---|---|---|---|---|---|"]
    heads = []
    for model in ("wb_linear", "wb_nonlinear"):
        for relief in (0.0, 50e-6):
            r = run_static({"stiffness_model": model, "C_a1": relief, "C_a2": relief}, loads)
            heads.append((model, relief, r))
            for l in r["loads"]:
                rows.append("| %s | %s | %g | %.3f | %.2f | %.2f |" % (
                    model, "long 50 µm" if relief else "none", l["load_N_per_mm"], l["eps_t"],
                    l["c_gamma"], l["ste_pp_um"]))
    _, _, r0 = heads[0]
    head = ("ε_α = %.4f, p_b = %.3f mm, g_α = %.3f mm; c_single_max = %.3f N/(mm·µm) (wb_linear), "
            "%.3f (wb_nonlinear, secant at p_ref); ε_t(0+) with long relief = %.4f" % (
                r0["eps_alpha"], r0["p_b_mm"], r0["g_alpha_mm"], r0["c_single_max"],
                heads[2][2]["c_single_max"], heads[1][2]["eps_t_zero_load"]))
    return head + "\n\n" + "\n".join(rows)
