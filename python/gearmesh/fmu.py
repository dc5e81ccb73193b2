"""The one driver of an FMU through fmpy's FMU2Slave, for GearMesh and LocoDrive alike.

`FMU` unpacks an FMU, makes slaves that log into it, sets parameters by name, reads
variables (`Reader`: preallocated ctypes buffers, one call per type), steps and turns a refused
FMI call into a `ModelError` carrying the FMU's own message (`FMU.failure`, the only place
that does). `GearMeshFMU` adds GearMesh's initialization: torques from a specific load F/b
(N/mm), T2 = F r_b2 (load on the wheel) and T1 = F r_b1 (balanced drive), so the mean speed
stays at w1_start, and the calculated parameters read after it.
"""

from __future__ import annotations

import ctypes
import shutil
import tempfile
import zipfile
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

from .config import ROOT, RPM, ParameterError, ParamValue, VariableInfo, default_fmu_path, variables_of

__all__ = ["FMU", "GearMeshFMU", "ModelError", "Reader", "FMICallException", "default_fmu_path", "RPM", "ROOT",
           "CALCULATED"]

#: Calculated parameters of GearMesh read after initialization (`start` returns them with F_nom).
CALCULATED: tuple[str, ...] = ("eps_alpha", "p_b", "r_b1", "r_b2", "b", "c_single_max", "c_gamma",
                               "m_red", "omega_s", "n_E1", "g_alpha", "z1", "z2")

#: fmi2Status from which a log message counts as an error (fmi2Error = 3).
_ERROR_STATUS = 3

F = TypeVar("F", bound="FMU")


class ModelError(RuntimeError):
    """The FMU refused a call; the message is the FMU's own log message when it gave one."""


class FMU:
    """One unpacked FMU (in a new folder under `workdir`, default the system's temporary
    folder, removed by `close`); `slave()` makes instantiated slaves whose log messages
    collect in `messages` as (status, category, message). ModelError for a file that is not
    an FMU."""

    def __init__(self, fmu_path: str | Path | None = None, workdir: str | Path | None = None) -> None:
        self.path = Path(fmu_path or default_fmu_path())
        if not self.path.is_file():
            raise FileNotFoundError(f"{self.path} is missing: build it with python3 package.py --no-run")
        if not zipfile.is_zipfile(self.path):
            raise ModelError(f"{self.path} is not an FMU: not a zip archive")
        try:
            self.md = read_model_description(str(self.path))
        except Exception as e:  # fmpy: KeyError, XML and validation errors of many kinds
            text = str(e.args[0]) if isinstance(e, KeyError) and e.args else str(e)
            why = text.strip().splitlines()[0] if text.strip() else type(e).__name__
            raise ModelError(f"{self.path} is not an FMU: {why}") from None
        self.dir: str = extract(str(self.path), unzipdir=tempfile.mkdtemp(prefix="gearmesh-", dir=workdir))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.variables: dict[str, VariableInfo] = variables_of(self.md)
        self.messages: list[tuple[int, str, str]] = []

    def close(self) -> None:
        """Removes the unpacked FMU."""
        shutil.rmtree(self.dir, ignore_errors=True)

    def __enter__(self: F) -> F:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def vr(self, name: str) -> int:
        """Value reference of the named variable."""
        return int(self.vars[name].valueReference)

    def _logger(self, env: Any, name: bytes, status: int, category: bytes, message: bytes) -> None:
        self.messages.append((status, category.decode(), message.decode()))

    def slave(self, name: str = "gearmesh") -> FMU2Slave:
        """A new, instantiated FMU2Slave; log messages collect in self.messages."""
        s = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                      modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(self._logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        s.instantiate(loggingOn=False, callbacks=cb)  # the slave keeps cb alive
        return s

    # --- refused calls ------------------------------------------------------------------
    def last_error(self, fallback: str) -> str:
        """The FMU's last error message, else `fallback`."""
        errors = [m for status, _, m in self.messages if status >= _ERROR_STATUS]
        return errors[-1] if errors else fallback

    def failure(self, e: Exception, before: str = "", after: str = "",
                kind: type[ModelError] = ModelError) -> ModelError:
        """The error for a refused FMI call `e`: `kind` (ModelError or a subclass) with the
        FMU's own last error message (else fmpy's text of `e`) between `before` and `after`.
        Raise it `from None`: the fmpy traceback adds nothing to the FMU's message."""
        return kind(before + self.last_error(str(e)) + after)

    def do_step(self, s: FMU2Slave, t: float, h: float) -> None:
        """One step of h s from t; ModelError "at t = ... s: <the FMU's message>" if refused."""
        try:
            s.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        except FMICallException as e:
            raise self.failure(e, f"at t = {t:.6g} s: ") from None

    # --- parameters and values ----------------------------------------------------------
    def set_parameters(self, s: FMU2Slave, params: Mapping[str, ParamValue]) -> None:
        """Sets parameters by name: enumerations by item name or number, SI values."""
        for name, value in params.items():
            if name not in self.vars:
                raise ModelError(f"{name} is not a variable of {self.path.name}")
            v = self.vars[name]
            if v.type == "Real":
                s.setReal([v.valueReference], [float(value)])
            elif v.type in ("Integer", "Enumeration"):
                if isinstance(value, str):
                    value = self.variables[name].items[value]
                s.setInteger([v.valueReference], [int(value)])
            elif v.type == "Boolean":
                s.setBoolean([v.valueReference], [bool(value)])

    def parameter_value(self, params: Mapping[str, ParamValue], name: str) -> float:
        """A parameter's value as a number: from params, else the FMU's start value
        (enumerations by number, Booleans as 0/1)."""
        if name in params:
            v = params[name]
            if isinstance(v, str):
                return float(self.variables[name].items[v])
            return float(v)
        start = self.vars[name].start
        if start in ("true", "false"):
            return 1.0 if start == "true" else 0.0
        return float(start)

    def parameter_values(self, params: Mapping[str, ParamValue]) -> dict[str, float]:
        """All parameters of the FMU as numbers: params over the start values."""
        out: dict[str, float] = {}
        for name, v in self.vars.items():
            if v.causality == "parameter":
                try:
                    out[name] = self.parameter_value(params, name)
                except (TypeError, ValueError, KeyError):
                    continue
        return out

    def real_refs(self, names: Sequence[str], prefix: str = "") -> Any:
        """The value references of Real variables as a ctypes array for fmi2GetReal/SetReal;
        ParameterError naming `prefix.name` for a name the FMU does not have."""
        for n in names:
            if n not in self.vars:
                raise ParameterError(f"{prefix + '.' if prefix else ''}{n} is not a variable of {self.path.name}")
        return (ctypes.c_uint * len(names))(*[self.vr(n) for n in names])

    def get(self, s: FMU2Slave, names: Iterable[str]) -> dict[str, float]:
        """Current values of the named variables (Booleans as 0/1)."""
        out: dict[str, float] = {}
        for n in names:
            v = self.vars[n]
            if v.type == "Real":
                out[n] = s.getReal([v.valueReference])[0]
            elif v.type == "Boolean":
                out[n] = float(s.getBoolean([v.valueReference])[0])
            else:
                out[n] = s.getInteger([v.valueReference])[0]
        return out

    # --- stepping -----------------------------------------------------------------------
    #: What `run` records when no outputs are named.
    RUN_OUTPUTS: tuple[str, ...] = ()

    def run(self, s: FMU2Slave, t_end: float, h: float, outputs: Sequence[str] | None = None,
            t0: float = 0.0, progress: Any = None) -> dict[str, np.ndarray]:
        """Steps from t0 to t_end with step h (s); returns "time" and the outputs (default
        RUN_OUTPUTS) as arrays. `progress`, if given, is a tqdm bar advanced by the simulated
        time."""
        if outputs is None:
            outputs = self.RUN_OUTPUTS
        n = int(round((t_end - t0) / h))
        reader = Reader(self, outputs)
        reader.slave = s
        t = np.empty(n + 1)
        data = {o: np.empty(n + 1) for o in outputs}
        slots = [(data[name], buf, i) for name, buf, i in reader.slots()]

        def record(k: int, time: float) -> None:
            t[k] = time
            reader.read()
            for arr, buf, i in slots:
                arr[k] = buf[i]

        record(0, t0)
        chunk = max(1, n // 200)
        for k in range(n):
            self.do_step(s, t0 + k * h, h)
            record(k + 1, t0 + (k + 1) * h)
            if progress is not None and (k + 1) % chunk == 0:
                progress.update(chunk * h)
        data["time"] = t
        return data


class Reader:
    """Reads the named variables of one FMU's slave into ctypes buffers, one call per type
    (Real; Integer and Enumeration; Boolean as 0/1). Set `slave` before `read`. `prefix`
    ("gm", "ld") names the FMU in messages and in a coupled run's result."""

    def __init__(self, fmu: FMU, names: Sequence[str], prefix: str = "") -> None:
        v = fmu.vars
        self.fmu = fmu
        self.prefix = prefix
        self.slave: Any = None
        self.reals = [n for n in names if v[n].type == "Real"]
        self.bools = [n for n in names if v[n].type == "Boolean"]
        self.ints = [n for n in names if n not in self.reals and n not in self.bools]
        self.rv = fmu.real_refs(self.reals, prefix)
        self.iv = (ctypes.c_uint * len(self.ints))(*[fmu.vr(n) for n in self.ints])
        self.bv = (ctypes.c_uint * len(self.bools))(*[fmu.vr(n) for n in self.bools])
        self.rbuf = (ctypes.c_double * len(self.reals))()
        self.ibuf = (ctypes.c_int * len(self.ints))()
        self.bbuf = (ctypes.c_int * len(self.bools))()

    def slots(self) -> list[tuple[str, Any, int]]:
        """(variable, buffer, index) of every variable read."""
        return ([(n, self.rbuf, i) for i, n in enumerate(self.reals)]
                + [(n, self.ibuf, i) for i, n in enumerate(self.ints)]
                + [(n, self.bbuf, i) for i, n in enumerate(self.bools)])

    def read(self) -> None:
        """Fills the buffers from the slave."""
        s = self.slave
        if self.reals:
            s.fmi2GetReal(s.component, self.rv, len(self.reals), self.rbuf)
        if self.ints:
            s.fmi2GetInteger(s.component, self.iv, len(self.ints), self.ibuf)
        if self.bools:
            s.fmi2GetBoolean(s.component, self.bv, len(self.bools), self.bbuf)


class GearMeshFMU(FMU):
    """The GearMesh FMU: `initialize()` with torques or a specific load, `start()` at the
    static equilibrium for a load and a speed. (An `FMU` of any other model works the same
    through the methods of `FMU`.)"""

    RUN_OUTPUTS = ("phi1", "phi2", "w1", "w2", "dsigma", "F_mesh", "V_Sigma", "V_Sigma_max", "n_contact")

    def initialize(self, params: Mapping[str, ParamValue], torques: tuple[float, float] | None,
                   stop_time: float | None = None, name: str = "gearmesh",
                   load_n_per_mm: float | None = None) -> tuple[FMU2Slave, dict[str, float]]:
        """Instantiates, sets the parameters and initializes with the torques (T1, T2) in
        N·m, or those of a balanced specific load (N/mm) when `torques` is None. Returns the
        slave and its calculated parameters (CALCULATED and F_nom). ModelError, with the FMU's
        message, if it refuses."""
        s = self.slave(name)
        try:
            s.setupExperiment(startTime=0.0, stopTime=stop_time)
            self.set_parameters(s, params)
            s.enterInitializationMode()
            if torques is None:
                g = self.get(s, ["r_b1", "r_b2", "b"])
                f = (load_n_per_mm or 0.0) * 1e3 * g["b"]
                torques = (f * g["r_b1"], f * g["r_b2"])
            s.setReal([self.vr("T1"), self.vr("T2")], list(torques))
            s.exitInitializationMode()
        except FMICallException as e:
            s.freeInstance()
            raise self.failure(e) from None
        calc = self.get(s, CALCULATED)
        f_nom = self.get(s, ["F_nom"])["F_nom"]
        calc["F_nom"] = f_nom if f_nom > 0 else torques[1] / calc["r_b2"]
        return s, calc

    def start(self, load_n_per_mm: float = 500.0, rpm: float = 0.0,
              params: Mapping[str, ParamValue] | None = None, stop_time: float | None = None,
              name: str = "gearmesh") -> tuple[FMU2Slave, dict[str, float]]:
        """Instantiates and initializes at the static equilibrium for the load (N/mm) and the
        pinion speed (rpm, unless params sets w1_start); returns the slave and its calculated
        parameters."""
        params = dict(params or {})
        params.setdefault("w1_start", rpm * RPM)
        return self.initialize(params, None, stop_time, name, load_n_per_mm)
