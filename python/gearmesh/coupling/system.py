"""What the other masters (libcosim, SSP, the FMU container; docs/COUPLING-MASTERS.md) share:
the system's files in coupling/, each FMU's variables and parameter values (`Member`),
GearMesh's initial motion, the names to record and the common result.

Every master has the signature of `run_fmpy`:
`run_x(gm_fmu, ld_fmu, gm_params, ld_params, t_end, step, outputs=None) -> dict` and returns a
dict of numpy arrays: "time" (the communication points step, 2 step, ..., t_end, s) and
"gm.<var>" / "ld.<var>" for the variables recorded (`outputs`: such names; None: every
output of both FMUs). Parameters are the FMUs' own names and SI values (an Enumeration also by
its item's name). All three run the fixed-step scheme their tool has, with the torques and
the motion held over a step; how each orders the exchange is in docs/COUPLING-MASTERS.md.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..config import ROOT
from ..fmu import FMU
from .case import GM_PORTS

__all__ = ["COUPLING", "OSP_STRUCTURE", "SSD_SOURCE", "Params", "Result", "Member", "gm_initial_motion",
           "step_count", "recorded", "result_at_steps"]

#: The system descriptions of the coupled system (the source tree's coupling/ folder).
COUPLING = ROOT / "coupling"
OSP_STRUCTURE = COUPLING / "OspSystemStructure.xml"
SSD_SOURCE = COUPLING / "SystemStructure.ssd"

Params = Mapping[str, Any]
Result = dict[str, np.ndarray]


class Member:
    """One FMU of the coupled system as the other masters see it: its file, its prefix
    ("gm", "ld") and its variables as fmpy reads them from the model description."""

    def __init__(self, path: Path | str, prefix: str) -> None:
        from fmpy import read_model_description

        self.path = Path(path)
        if not self.path.is_file():
            raise FileNotFoundError(f"{self.path}: no such FMU (python3 package.py builds it)")
        self.prefix = prefix
        self.md = read_model_description(str(self.path))
        self.vars = {v.name: v for v in self.md.modelVariables}

    def outputs(self) -> list[str]:
        """The names of the FMU's outputs."""
        return [v.name for v in self.md.modelVariables if v.causality == "output"]

    def value(self, name: str, value: Any) -> float | int | bool:
        """A parameter value in the type of its variable (an Enumeration item's name or
        number as its number); unknown names and non-parameters are refused."""
        v = self.vars.get(name)
        label = f"{self.prefix}_params"
        if v is None:
            raise ValueError(f"{label}: {self.md.modelName} has no variable {name!r}")
        if v.causality != "parameter":
            raise ValueError(f"{label}: {name} is a {v.causality}, not a parameter")
        if v.type == "Real":
            return float(value)
        if v.type == "Boolean":
            if isinstance(value, str):
                return value.strip().lower() in ("true", "1")
            return bool(value)
        if v.type == "Enumeration" and isinstance(value, str):
            items = {it.name: int(it.value) for it in v.declaredType.items}
            if value not in items:
                raise ValueError(f"{label}: {name} = {value!r} is not one of {sorted(items)}")
            return items[value]
        return int(value)

    def values(self, params: Params) -> dict[str, float | int | bool]:
        """`value` of every parameter given."""
        return {k: self.value(k, x) for k, x in params.items()}


def gm_initial_motion(gm_fmu: Path | str, gm_params: Params) -> dict[str, float]:
    """GearMesh's motion (phi1, w1, phi2, w2) after its initialization with these parameters
    and zero torques: LocoDrive's port values for a consistent start (its shafts untwisted,
    so its torques are zero too). The SSP run and the container set them as LocoDrive's
    input start values, since neither fmpy's SSP support nor the container passes values
    between the FMUs before they leave initialization (libcosim does)."""
    values = Member(gm_fmu, "gm").values(gm_params)
    with FMU(gm_fmu) as gm:
        s = gm.slave("gm-start")
        try:
            s.setupExperiment(startTime=0.0)
            gm.set_parameters(s, values)
            s.enterInitializationMode()
            s.exitInitializationMode()
            out = s.getReal([gm.vr(k) for k in GM_PORTS])
            s.terminate()
        finally:
            s.freeInstance()
    return dict(zip(GM_PORTS, (float(x) for x in out)))


def step_count(t_end: float, step: float) -> int:
    """The number of communication steps of `step` s in t_end s; ValueError unless whole."""
    if not (step > 0 and math.isfinite(step) and t_end > 0 and math.isfinite(t_end)):
        raise ValueError(f"t_end = {t_end} s and step = {step} s must be finite and > 0")
    n = round(t_end / step)
    if n < 1 or abs(n * step - t_end) > 1e-9 * t_end:
        raise ValueError(f"t_end = {t_end} s is not a whole number of steps of {step} s")
    return n


def recorded(gm: Member, ld: Member, outputs: Iterable[str] | None) -> list[tuple[Member, str]]:
    """(model, variable) of each name to record, "gm.x" or "ld.y"."""
    if outputs is None:
        return [(gm, n) for n in gm.outputs()] + [(ld, n) for n in ld.outputs()]
    out = []
    for key in outputs:
        prefix, _, name = key.partition(".")
        model = {"gm": gm, "ld": ld}.get(prefix)
        if model is None or name not in model.vars:
            raise ValueError(f"outputs: {key!r} is not gm.<variable of GearMesh> or ld.<variable of LocoDrive>")
        out.append((model, name))
    return out


def result_at_steps(step: float, n: int, columns: Mapping[str, np.ndarray]) -> Result:
    """The common result: "time" at step, 2 step, ..., n step (s) and the recorded columns."""
    res: Result = {"time": step * np.arange(1, n + 1)}
    res.update(columns)
    return res
