"""The coupled run as one FMU made of the two by fmpy's `fmucontainer`, run by fmpy as any
Co-Simulation FMU (docs/COUPLING-MASTERS.md)."""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from .case import GM_PORTS, LD_PORTS
from .errors import CouplingError
from .system import Member, Params, Result, gm_initial_motion, recorded, result_at_steps, step_count

__all__ = ["make_container", "run_container"]


def make_container(gm_fmu: Path | str, ld_fmu: Path | str, gm_params: Params, ld_params: Params,
                   path: Path | str, step: float, outputs: Iterable[str] | None = None) -> Path:
    """Writes one FMU made of the two by fmpy's fmucontainer: the six connections, an output
    "gm.<var>" / "ld.<var>" for each recorded variable, a parameter of that form for each
    parameter given (start value = the value given; an Enumeration as an Integer), and the
    parameters "start.ld.<port>": LocoDrive's port start values, GearMesh's initial motion."""
    from fmpy.fmucontainer import (
        Component,
        Configuration,
        Connection,
        DefaultExperiment,
        Variable,
        create_fmu_container,
    )

    gm, ld = Member(gm_fmu, "gm"), Member(ld_fmu, "ld")
    variables = []
    for model, name in recorded(gm, ld, outputs):
        v = model.vars[name]
        kind = "Integer" if v.type == "Enumeration" else v.type
        variables.append(Variable(type=kind, variability=v.variability, causality="output", initial="calculated",
                                  name=f"{model.prefix}.{name}", mapping=[(model.prefix, name)],
                                  description=v.description))
    for model, values in ((gm, gm.values(gm_params)), (ld, ld.values(ld_params))):
        for k, x in values.items():
            v = model.vars[k]
            kind = "Integer" if v.type == "Enumeration" else v.type
            start = ("true" if x else "false") if kind == "Boolean" else repr(x)
            variables.append(Variable(type=kind, variability=v.variability, causality="parameter",
                                      start=start, name=f"{model.prefix}.{k}", mapping=[(model.prefix, k)],
                                      description=v.description))
    for k, x in gm_initial_motion(gm.path, gm_params).items():
        # LocoDrive's ports start with GearMesh's initial motion (`gm_initial_motion`).
        variables.append(Variable(type="Real", variability="fixed", causality="parameter", start=repr(x),
                                  name=f"start.ld.{k}", mapping=[("ld", k)],
                                  description=f"start value of LocoDrive's input {k} (GearMesh's initial {k})"))
    cfg = Configuration(
        fmiVersion="2.0",
        description="GearMesh coupled to LocoDrive (fmpy fmucontainer)",
        parallelDoStep=False,
        defaultExperiment=DefaultExperiment(startTime="0", stepSize=repr(step)),
        components=[Component(filename=str(gm.path), name="gm"), Component(filename=str(ld.path), name="ld")],
        connections=[Connection("gm", n, "ld", n) for n in GM_PORTS] + [Connection("ld", n, "gm", n) for n in LD_PORTS],
        variables=variables,
    )
    path = Path(path)
    create_fmu_container(cfg, str(path))
    return path


def run_container(gm_fmu: Path | str, ld_fmu: Path | str, gm_params: Params, ld_params: Params,
                  t_end: float, step: float, outputs: Iterable[str] | None = None) -> Result:
    """The coupled run of the FMU container (`make_container`) by fmpy.simulate_fmu, as one
    Co-Simulation FMU with the communication step `step`."""
    from fmpy import simulate_fmu

    n = step_count(t_end, step)
    gm, ld = Member(gm_fmu, "gm"), Member(ld_fmu, "ld")
    record = [f"{m.prefix}.{name}" for m, name in recorded(gm, ld, outputs)]
    start = {f"gm.{k}": x for k, x in gm.values(gm_params).items()}
    start.update({f"ld.{k}": x for k, x in ld.values(ld_params).items()})
    tmp = Path(tempfile.mkdtemp(prefix="gearmesh-container-"))
    try:
        fmu = make_container(gm_fmu, ld_fmu, gm_params, ld_params, tmp / "GearMeshLocoDrive.fmu", step, outputs)
        try:
            rows = simulate_fmu(str(fmu), fmi_type="CoSimulation", start_time=0.0, stop_time=n * step,
                                step_size=step, output_interval=step, start_values=start, output=record)
        except Exception as e:
            raise CouplingError(f"fmpy on the FMU container: {e}") from e
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    times = np.asarray(rows["time"])
    k = np.searchsorted(times, step * np.arange(1, n + 1) - 0.25 * step)
    if len(times) < n + 1 or np.max(np.abs(times[k] - step * np.arange(1, n + 1))) > 1e-9 * step * n:
        raise CouplingError(f"fmpy returned {len(times)} rows for {n} steps")
    return result_at_steps(step, n, {key: np.asarray(rows[key], dtype=float)[k] for key in record})
