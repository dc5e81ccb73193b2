"""The coupled run as an SSP archive (coupling/SystemStructure.ssd, the two FMUs and a
parameter set) by fmpy's SSP support (docs/COUPLING-MASTERS.md)."""

from __future__ import annotations

import tempfile
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from .errors import CouplingError
from .system import SSD_SOURCE, Member, Params, Result, gm_initial_motion, recorded, result_at_steps, step_count

__all__ = ["make_ssp", "run_ssp"]

SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC_NS = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"


def _ssv(parameters: Sequence[tuple[str, str, float | int | bool]]) -> str:
    """An SSP parameter set (.ssv) of (name, type, value)."""
    ET.register_namespace("ssv", SSV_NS)
    q = f"{{{SSV_NS}}}"
    root = ET.Element(q + "ParameterSet", {"version": "1.0", "name": "coupled"})
    ps = ET.SubElement(root, q + "Parameters")
    for name, kind, value in parameters:
        p = ET.SubElement(ps, q + "Parameter", {"name": name})
        text = ("true" if value else "false") if kind == "Boolean" else repr(value)
        ET.SubElement(p, q + kind, {"value": text})
    return ET.tostring(root, encoding="unicode", xml_declaration=True)


def make_ssp(gm_fmu: Path | str, ld_fmu: Path | str, gm_params: Params, ld_params: Params,
             path: Path | str, outputs: Iterable[str] | None = None) -> Path:
    """Writes the .ssp archive of the coupled system: coupling/SystemStructure.ssd with
    output connectors for `outputs` added, the two FMUs under resources/, and the parameters
    as resources/parameters.ssv (bound to the system, names "gm.<var>", "ld.<var>").
    Enumeration parameters are written as ssv:Integer with the item's number: fmpy sets an
    ssv:Enumeration value with int(), which fails on the item name that SSP prescribes."""
    gm, ld = Member(gm_fmu, "gm"), Member(ld_fmu, "ld")
    params: list[tuple[str, str, float | int | bool]] = []
    for model, values in ((gm, gm.values(gm_params)), (ld, ld.values(ld_params))):
        for k, x in values.items():
            t = model.vars[k].type
            kind = "Integer" if t == "Enumeration" else t
            params.append((f"{model.prefix}.{k}", kind, x))

    ET.register_namespace("ssd", SSD_NS)
    ET.register_namespace("ssc", SSC_NS)
    tree = ET.parse(SSD_SOURCE)
    comps = {c.get("name"): c for c in tree.getroot().iter(f"{{{SSD_NS}}}Component")}
    for model, name in recorded(gm, ld, outputs):
        connectors = comps[model.prefix].find(f"{{{SSD_NS}}}Connectors")
        assert connectors is not None
        if any(c.get("name") == name for c in connectors):
            continue
        kind = model.vars[name].type
        c = ET.SubElement(connectors, f"{{{SSD_NS}}}Connector", {"name": name, "kind": "output"})
        ET.SubElement(c, f"{{{SSC_NS}}}{'Integer' if kind == 'Enumeration' else kind}")
    path = Path(path)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", ET.tostring(tree.getroot(), encoding="unicode", xml_declaration=True))
        z.write(gm.path, "resources/GearMesh.fmu")
        z.write(ld.path, "resources/LocoDrive.fmu")
        z.writestr("resources/parameters.ssv", _ssv(params))
    return path


def run_ssp(gm_fmu: Path | str, ld_fmu: Path | str, gm_params: Params, ld_params: Params,
            t_end: float, step: float, outputs: Iterable[str] | None = None) -> Result:
    """The coupled run of the .ssp archive (`make_ssp`) by fmpy's SSP support
    (fmpy.ssp.simulation.simulate_ssp). fmpy does not apply the archive's parameter binding
    itself: the bound parameter set is read back from the archive and handed to it. fmpy
    labels each row with the time at the start of the step whose end values it holds; the
    result here is labelled with the end of the step like the other masters. A start with
    GearMesh moving is refused (CouplingError): fmpy feeds 0 into every input at its first
    step, which LocoDrive cannot be initialized for."""
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import read_ssv

    n = step_count(t_end, step)
    gm, ld = Member(gm_fmu, "gm"), Member(ld_fmu, "ld")
    record = recorded(gm, ld, outputs)
    motion = gm_initial_motion(gm.path, gm_params)
    if any(x != 0.0 for x in motion.values()):
        raise CouplingError(
            "fmpy's SSP support feeds 0 into every input at its first step (simulate_ssp starts all "
            "connectors at 0.0), so LocoDrive cannot start with GearMesh's initial motion "
            + ", ".join(f"{k} = {x:g}" for k, x in motion.items())
            + ": start from rest (w1_start = 0, phi1_start = 0) or use run_libcosim / run_container")
    with tempfile.TemporaryDirectory(prefix="gearmesh-ssp-") as tmp:
        ssp = make_ssp(gm_fmu, ld_fmu, gm_params, ld_params, Path(tmp) / "GearMeshLocoDrive.ssp", outputs)
        parameter_set = read_ssv(str(ssp), resource="resources/parameters.ssv")
        try:
            # fmpy steps while t < stop_time with t accumulated: (n - 1/2) steps gives n.
            rows = simulate_ssp(str(ssp), start_time=0.0, stop_time=(n - 0.5) * step, step_size=step,
                                parameter_set=parameter_set)
        except Exception as e:  # fmpy raises FMICallException or Exception
            raise CouplingError(f"fmpy SSP: {e}") from e
    if len(rows) != n:
        raise CouplingError(f"fmpy SSP returned {len(rows)} rows for {n} steps")
    columns = {f"{m.prefix}.{name}": np.asarray(rows[f"drive.{m.prefix}.{name}"], dtype=float)
               if f"drive.{m.prefix}.{name}" in rows.dtype.names
               else np.asarray(rows[f"{m.prefix}.{name}"], dtype=float) for m, name in record}
    return result_at_steps(step, n, columns)
