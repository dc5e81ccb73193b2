"""Helpers of the tests of the engineer's tools (tests/python/test_tools_*.py)."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
FMU = ROOT / "dist" / "GearMesh.fmu"


def read_csv(path: Path) -> dict[str, np.ndarray]:
    """A CSV of the tools: column name (with its unit) -> array (numbers, else strings)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head, body = rows[0], rows[1:]
    out = {}
    for i, h in enumerate(head):
        col = [r[i] for r in body]
        try:
            out[h] = np.array([float(x) for x in col])
        except ValueError:
            out[h] = np.array(col)
    return out


def tools(argv: list[str]) -> int:
    """Runs gearmesh-tools in this process on the packaged FMU, without progress bars."""
    from gearmesh.cli import main

    return main([*argv, "--fmu", str(FMU), "--quiet"])
