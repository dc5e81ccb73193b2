"""The coupled run by OSP libcosim (libcosimpy), its fixed-step master on
coupling/OspSystemStructure.xml (docs/COUPLING-MASTERS.md)."""

from __future__ import annotations

import tempfile
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from .errors import CouplingError
from .system import OSP_STRUCTURE, Member, Params, Result, recorded, result_at_steps, step_count

__all__ = ["run_libcosim", "osp_structure"]

OSP_NS = "http://opensimulationplatform.com/MSMI/OSPSystemStructure"


def _enumerations_as_integers(model: Member, names: Sequence[str], tmp: Path) -> Path:
    """A copy of the FMU whose model description declares the Enumeration variables `names`
    as Integer, so that libcosim (which ignores Enumeration variables) can set them: the
    binary reads an Enumeration through fmi2SetInteger anyway, and the GUID is unchanged."""
    if not names:
        return model.path
    out = tmp / f"{model.prefix}-{model.path.name}"
    with zipfile.ZipFile(model.path) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for info in src.infolist():
            data = src.read(info.filename)
            if info.filename == "modelDescription.xml":
                root = ET.fromstring(data)
                for sv in root.iter("ScalarVariable"):
                    if sv.get("name") in names:
                        elem = sv[0]
                        start = elem.get("start")
                        elem.tag = "Integer"
                        elem.attrib.clear()
                        if start is not None:
                            elem.set("start", start)
                data = ET.tostring(root, encoding="utf-8", xml_declaration=True)
            dst.writestr(info, data)
    return out


def _osp_value(kind: str, value: float | int | bool) -> ET.Element:
    tag = {"Real": "Real", "Boolean": "Boolean"}.get(kind, "Integer")
    e = ET.Element(f"{{{OSP_NS}}}{tag}")
    if tag == "Boolean":
        e.set("value", "true" if value else "false")
    elif tag == "Real":
        e.set("value", repr(float(value)))
    else:
        e.set("value", str(int(value)))
    return e


def osp_structure(gm_source: Path, ld_source: Path, gm: Member, ld: Member, gm_values: Params,
                  ld_values: Params, step: float) -> str:
    """coupling/OspSystemStructure.xml with the FMU sources, the base step and the
    parameters given (merged over the initial values it holds)."""
    ET.register_namespace("", OSP_NS)
    tree = ET.parse(OSP_STRUCTURE)
    root = tree.getroot()
    q = f"{{{OSP_NS}}}"
    root.find(q + "BaseStepSize").text = repr(step)  # type: ignore[union-attr]
    sims = {s.get("name"): s for s in root.iter(q + "Simulator")}
    for name, source, model, values in (("gm", gm_source, gm, gm_values), ("ld", ld_source, ld, ld_values)):
        sim = sims[name]
        sim.set("source", str(Path(source).resolve()))
        sim.set("stepSize", repr(step))
        init = sim.find(q + "InitialValues")
        if init is None:
            init = ET.SubElement(sim, q + "InitialValues")
        existing = {iv.get("variable"): iv for iv in init.findall(q + "InitialValue")}
        for var, value in values.items():
            iv = existing.get(var)
            if iv is None:
                iv = ET.SubElement(init, q + "InitialValue", {"variable": var})
            for child in list(iv):
                iv.remove(child)
            iv.append(_osp_value(model.vars[var].type, value))
    return ET.tostring(root, encoding="unicode", xml_declaration=True)


def run_libcosim(gm_fmu: Path | str, ld_fmu: Path | str, gm_params: Params, ld_params: Params,
                 t_end: float, step: float, outputs: Iterable[str] | None = None) -> Result:
    """The coupled run by OSP libcosim (libcosimpy), its fixed-step master on
    coupling/OspSystemStructure.xml with these FMUs, parameters and step. libcosim ignores
    Enumeration variables; an Enumeration parameter given in gm_params/ld_params is set
    through a copy of the FMU that declares it as Integer (`_enumerations_as_integers`)."""
    from libcosimpy._internal import get_last_error_message
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    # libcosim logs every FMI call at its default level: warnings and errors only (the FMUs'
    # own warnings, e.g. LocoDrive's on a step too large, stay visible).
    log_output_level(CosimLogLevel.WARNING)
    n = step_count(t_end, step)
    gm, ld = Member(gm_fmu, "gm"), Member(ld_fmu, "ld")
    gm_values, ld_values = gm.values(gm_params), ld.values(ld_params)
    record = recorded(gm, ld, outputs)
    with tempfile.TemporaryDirectory(prefix="gearmesh-osp-") as tmp_s:
        tmp = Path(tmp_s)
        sources = {}
        for model, values in ((gm, gm_values), (ld, ld_values)):
            enums = [k for k in values if model.vars[k].type == "Enumeration"]
            sources[model.prefix] = _enumerations_as_integers(model, enums, tmp)
        path = tmp / "OspSystemStructure.xml"
        path.write_text(osp_structure(sources["gm"], sources["ld"], gm, ld, gm_values, ld_values, step),
                        encoding="utf-8")
        try:
            ex = CosimExecution.from_osp_config_file(str(path))
        except AssertionError as e:
            raise CouplingError(f"libcosim could not load the system: {e}") from None
        obs = CosimObserver.create_last_value()
        ex.add_observer(obs)
        index = {info.name.decode(): info.index for info in ex.slave_infos()}
        groups: dict[tuple[int, str], list[tuple[str, int]]] = {}
        for model, name in record:
            v = model.vars[name]
            kind = {"Real": "Real", "Boolean": "Boolean"}.get(v.type, "Integer")
            groups.setdefault((index[model.prefix], kind), []).append((f"{model.prefix}.{name}", v.valueReference))
        columns = {key: np.empty(n) for g in groups.values() for key, _ in g}
        getters = {"Real": obs.last_real_values, "Integer": obs.last_integer_values,
                   "Boolean": obs.last_boolean_values}
        for k in range(n):
            if not ex.step():
                raise CouplingError(
                    f"libcosim: the step from t = {k * step:g} s to {(k + 1) * step:g} s failed: "
                    f"{get_last_error_message()}")
            for (slave, kind), items in groups.items():
                vals = getters[kind](slave, [vr for _, vr in items])
                for (key, _), x in zip(items, vals):
                    columns[key][k] = x
        del obs, ex  # frees the FMU instances before their files go
    return result_at_steps(step, n, columns)
