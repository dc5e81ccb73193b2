"""A thin, explicit driver of the GearMesh FMU through fmpy's FMU2Slave.

Torques follow from a specific load F/b (N/mm): T2 = F r_b2 (load on the wheel) and
T1 = F r_b1 (balanced drive), so the mean speed stays at w1_start.
"""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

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

from .config import ROOT, RPM, ParamValue, VariableInfo, default_fmu_path, variables_of

__all__ = ["GearMeshFMU", "ModelError", "default_fmu_path", "RPM", "ROOT", "CALCULATED"]

#: Calculated parameters read after initialization (`start` returns them with F_nom).
CALCULATED: tuple[str, ...] = ("eps_alpha", "p_b", "r_b1", "r_b2", "b", "c_single_max", "c_gamma",
                               "m_red", "omega_s", "n_E1", "g_alpha", "z1", "z2")


class ModelError(RuntimeError):
    """The FMU refused a call; the message is the FMU's own log message when it gave one."""


class GearMeshFMU:
    """The unpacked FMU; `slave()` makes instantiated slaves, `start()` initialized ones."""

    def __init__(self, fmu_path: str | Path | None = None) -> None:
        self.path = Path(fmu_path or default_fmu_path())
        if not self.path.is_file():
            raise FileNotFoundError(f"{self.path} is missing: build it with python3 package.py --no-run")
        self.md = read_model_description(str(self.path))
        self.dir: str = extract(str(self.path), unzipdir=tempfile.mkdtemp(prefix="gearmesh-"))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.variables: dict[str, VariableInfo] = variables_of(self.md)
        self.messages: list[tuple[int, str, str]] = []

    def close(self) -> None:
        """Removes the unpacked FMU."""
        shutil.rmtree(self.dir, ignore_errors=True)

    def __enter__(self) -> GearMeshFMU:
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

    def last_error(self, fallback: str) -> str:
        """The FMU's last error message, else `fallback`."""
        errors = [m for status, _, m in self.messages if status >= 3]
        return errors[-1] if errors else fallback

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
            raise ModelError(self.last_error(str(e))) from None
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

    def run(self, s: FMU2Slave, t_end: float, h: float,
            outputs: Sequence[str] = ("phi1", "phi2", "w1", "w2", "dsigma", "F_mesh",
                                      "V_Sigma", "V_Sigma_max", "n_contact"),
            t0: float = 0.0, progress: Any = None) -> dict[str, np.ndarray]:
        """Steps from t0 to t_end with step h; returns time and the outputs as arrays.
        `progress`, if given, is a tqdm bar advanced by the simulated time."""
        n = int(round((t_end - t0) / h))
        reals = [o for o in outputs if self.vars[o].type == "Real"]
        bools = [o for o in outputs if self.vars[o].type == "Boolean"]
        ints = [o for o in outputs if o not in reals and o not in bools]
        rv = [self.vr(o) for o in reals]
        iv = [self.vr(o) for o in ints]
        bv = [self.vr(o) for o in bools]
        t = np.empty(n + 1)
        data = {o: np.empty(n + 1) for o in outputs}

        def record(k: int, time: float) -> None:
            t[k] = time
            for o, x in zip(reals, s.getReal(rv) if rv else []):
                data[o][k] = x
            for o, x in zip(ints, s.getInteger(iv) if iv else []):
                data[o][k] = x
            for o, x in zip(bools, s.getBoolean(bv) if bv else []):
                data[o][k] = float(x)

        record(0, t0)
        chunk = max(1, n // 200)
        for k in range(n):
            time = t0 + k * h
            try:
                s.doStep(currentCommunicationPoint=time, communicationStepSize=h)
            except FMICallException as e:
                raise ModelError(f"at t = {time:.6g} s: " + self.last_error(str(e))) from None
            record(k + 1, t0 + (k + 1) * h)
            if progress is not None and (k + 1) % chunk == 0:
                progress.update(chunk * h)
        data["time"] = t
        return data
