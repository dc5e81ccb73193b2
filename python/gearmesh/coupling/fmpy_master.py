"""The fixed-step master of this package on fmpy: GearMesh and LocoDrive exchange the torques
and the motion once per communication step h (docs/COUPLING.md).

- ``interpolate`` (default): LocoDrive steps first with the motion at t_k (it moves its ports
  at constant speed over the step), then GearMesh steps with the torques ramping linearly
  from their values at t_k to LocoDrive's new values at t_k + h
  (fmi2SetRealInputDerivatives; GearMesh has canInterpolateInputs);
- ``hold-new``: the same order, GearMesh holds the new torques over the step;
- ``jacobi``: both step in parallel from the values at t_k, GearMesh holds the torques;
- ``extrapolate``: in parallel, GearMesh ramps the torques with the slope of the last step.

Result of `run_fmpy` (the common format of every master of this package): a dict of numpy
arrays with "time" (s) and "gm.<var>" / "ld.<var>" for the variables of each FMU, plus
"master.W_gm" (J): the work the torques did on GearMesh's ports as GearMesh received them,
∫(T1 w1 − T2 w2) dt, which closes the energy balance of the coupled system
(`energy.energy_balance`).
"""

from __future__ import annotations

import ctypes
import math
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, cast

import numpy as np

from ..config import ParameterError, ParamValue
from ..fmu import FMU, FMICallException, Reader
from .case import GM_PORTS, LD_PORTS, open_fmu, parameters_of
from .constants import MESH_STEP_FRACTION, MESH_WARN_FRACTION, blow_up_factor
from .errors import CouplingError, CouplingStepWarning
from .step_check import check_step, step_hint

__all__ = ["SCHEMES", "DEFAULT_SCHEME", "DEFAULT_OUTPUTS", "run_fmpy", "Unit", "split_outputs", "initialize_unit"]

#: Coupling schemes of `run_fmpy` (module docstring).
SCHEMES: tuple[str, ...] = ("interpolate", "hold-new", "jacobi", "extrapolate")
DEFAULT_SCHEME = "interpolate"

#: LocoDrive's `control` parameter: 1 = tractive effort, 2 = speed (PI on the train speed).
CONTROL_TRACTIVE_EFFORT, CONTROL_SPEED = 1, 2

#: Recorded when `outputs` is None.
DEFAULT_OUTPUTS: tuple[str, ...] = (
    "gm.phi1", "gm.w1", "gm.phi2", "gm.w2", "gm.dsigma", "gm.F_mesh", "gm.F_mean", "gm.V_Sigma_max",
    "ld.T1", "ld.T2", "ld.w_m", "ld.w_w", "ld.v", "ld.F_x", "ld.T_m", "ld.E_motor", "ld.E_kin",
    "ld.E_strain", "ld.E_damp", "ld.E_creep", "ld.E_resist")


class Unit:
    """One FMU of the coupled run: its driver, its prefix in the result ("gm", "ld") and its
    instance once initialized."""

    def __init__(self, fmu: FMU, prefix: str, name: str) -> None:
        self.fmu = fmu
        self.prefix = prefix
        self.name = name
        self.slave: Any = None

    def real_vrs(self, names: Sequence[str]) -> Any:
        """Value references of Real variables as a ctypes array (`FMU.real_refs`)."""
        return self.fmu.real_refs(names, self.prefix)

    def error(self, what: str, e: Exception) -> CouplingError:
        """The CouplingError for a refused call during `what` (`FMU.failure`)."""
        return cast(CouplingError, self.fmu.failure(e, f"{self.fmu.path.name}: {what}: ", kind=CouplingError))


def split_outputs(outputs: Sequence[str] | None, gm: FMU, ld: FMU) -> tuple[list[str], list[str]]:
    """The recorded names "gm.<var>" / "ld.<var>" (DEFAULT_OUTPUTS for None) as the variables
    of each FMU; ParameterError for a name neither FMU has or a type that is not recorded."""
    names = list(outputs) if outputs is not None else list(DEFAULT_OUTPUTS)
    g: list[str] = []
    lo: list[str] = []
    for n in names:
        pre, _, var = n.partition(".")
        fmu = {"gm": gm, "ld": ld}.get(pre)
        if fmu is None or not var:
            raise ParameterError(f"output {n!r}: write gm.<variable> or ld.<variable>")
        if var not in fmu.vars:
            raise ParameterError(f"output {n!r}: {var} is not a variable of {fmu.path.name}")
        if fmu.vars[var].type not in ("Real", "Integer", "Enumeration", "Boolean"):
            raise ParameterError(f"output {n!r}: type {fmu.vars[var].type} is not recorded")
        (g if pre == "gm" else lo).append(var)
    return g, lo


def initialize_unit(unit: Unit, params: Mapping[str, ParamValue], t_end: float,
                    inputs: Mapping[str, float]) -> None:
    """Instantiates the unit's FMU, sets its parameters and initializes it with the inputs;
    CouplingError with the FMU's message if it refuses."""
    fmu = unit.fmu
    s = fmu.slave(unit.name)
    unit.slave = s
    try:
        s.setupExperiment(startTime=0.0, stopTime=t_end)
        fmu.set_parameters(s, params)
        s.enterInitializationMode()
        if inputs:
            s.setReal([fmu.vr(n) for n in inputs], [float(x) for x in inputs.values()])
        s.exitInitializationMode()
    except FMICallException as e:
        raise unit.error("initialization", e) from None


def run_fmpy(gm_fmu: str | Path | FMU, ld_fmu: str | Path | FMU,
             gm_params: Mapping[str, ParamValue], ld_params: Mapping[str, ParamValue],
             t_end: float, step: float, outputs: Sequence[str] | None = None, *,
             scheme: str = DEFAULT_SCHEME, every: int = 1, progress: Any = None,
             check: bool = True) -> dict[str, np.ndarray]:
    """Runs GearMesh and LocoDrive coupled from t = 0 to t_end with the fixed communication
    step `step` (s) and returns the common result dict (module docstring), sampled every
    `every` steps.

    Initialization: GearMesh first (its start angle and speed, w1_start, from gm_params;
    torques zero), then LocoDrive with GearMesh's motion as its inputs (it starts with its
    motor and wheelset moving with the gear and the train rolling at the wheel's speed);
    if LocoDrive's initial torques are not zero, GearMesh is initialized again with them
    (static mesh equilibrium under the initial load) and LocoDrive gets the new motion.

    Before running, the step is compared with the drivetrain's torsional periods
    (`check_step`): a CouplingStepWarning, and the same text on stderr, if it is too long.
    During the run a blow-up (a non-finite value, a shaft torque beyond
    LocoDrive's blow_up_factor × t_max, an FMU refusing a step) stops it with a CouplingError
    that says when and what. `outputs`: names "gm.<var>" / "ld.<var>" (default
    DEFAULT_OUTPUTS). `scheme`: one of SCHEMES. `progress`: a tqdm bar, advanced by the
    simulated time."""
    if scheme not in SCHEMES:
        raise ParameterError(f"scheme {scheme!r}: one of {', '.join(SCHEMES)}")
    if not (math.isfinite(step) and step > 0 and math.isfinite(t_end) and t_end > 0):
        raise ParameterError(f"step = {step:g} s and t_end = {t_end:g} s must be positive numbers")
    n_steps = int(round(t_end / step))
    if n_steps < 1 or abs(n_steps * step - t_end) > 1e-9 * max(t_end, 1.0):
        raise ParameterError(f"t_end = {t_end:g} s is not a whole number of steps of {step:g} s")
    if every < 1:
        raise ParameterError(f"every = {every} must be at least 1")
    gm_f, gm_own = open_fmu(gm_fmu, FMU)
    ld_f, ld_own = open_fmu(ld_fmu, FMU)
    gm = Unit(gm_f, "gm", "gearmesh")
    ld = Unit(ld_f, "ld", "locodrive")
    try:
        return _run(gm, ld, gm_params, ld_params, step, n_steps, outputs, scheme, every, progress, check)
    finally:
        for u in (gm, ld):
            if u.slave is not None:
                try:
                    u.slave.terminate()
                except FMICallException:
                    pass
                u.slave.freeInstance()
        if gm_own:
            gm_f.close()
        if ld_own:
            ld_f.close()


def _start(gm: Unit, ld: Unit, gm_params: Mapping[str, ParamValue], ld_params: Mapping[str, ParamValue],
           h: float, t_end: float, gp: Mapping[str, float], lp: Mapping[str, float],
           check: bool) -> tuple[list[float], list[float]]:
    """Initializes both units (`run_fmpy`'s docstring says in which order) and, with `check`,
    warns of a step too long for the mesh or the drivetrain. Returns LocoDrive's torques
    (T1, T2) and GearMesh's motion (phi1, w1, phi2, w2) at t = 0."""
    initialize_unit(gm, gm_params, t_end, {"T1": 0.0, "T2": 0.0})
    if check:
        omega_s = gm.slave.getReal([gm.fmu.vr("omega_s")])[0]
        t_nat = 2 * math.pi / omega_s
        if h > MESH_WARN_FRACTION * t_nat:
            warnings.warn(f"communication step {h:.3g} s is long against GearMesh's mesh natural period "
                          f"2π/omega_s = {t_nat:.3g} s: the shaft dampers act on the mesh vibration through "
                          f"the ports, and V_Sigma_max carries a coupling error of more than about 0.2 "
                          f"(docs/COUPLING.md); for the mesh's dynamic factor use step <= "
                          f"{MESH_STEP_FRACTION * t_nat:.2g} s (1/{round(1 / MESH_STEP_FRACTION)} of that period)",
                          CouplingStepWarning, stacklevel=4)
    ports = gm.slave.getReal([gm.fmu.vr(n) for n in GM_PORTS])
    initialize_unit(ld, ld_params, t_end, dict(zip(GM_PORTS, ports)))
    if check:  # after both FMUs accepted their parameters
        info = check_step(h, gp, lp)
        if info["message"]:
            warnings.warn(info["message"], CouplingStepWarning, stacklevel=4)
    u0 = ld.slave.getReal([ld.fmu.vr(n) for n in LD_PORTS])
    if any(abs(x) > 0.0 for x in u0):
        gm.slave.freeInstance()
        gm.slave = None
        initialize_unit(gm, gm_params, t_end, dict(zip(LD_PORTS, u0)))
        ports = gm.slave.getReal([gm.fmu.vr(n) for n in GM_PORTS])
        ld.slave.setReal([ld.fmu.vr(n) for n in GM_PORTS], ports)
        u0 = ld.slave.getReal([ld.fmu.vr(n) for n in LD_PORTS])
    return list(u0), list(ports)


def _run(gm: Unit, ld: Unit, gm_params: Mapping[str, ParamValue], ld_params: Mapping[str, ParamValue],
         h: float, n_steps: int, outputs: Sequence[str] | None, scheme: str, every: int, progress: Any,
         check: bool) -> dict[str, np.ndarray]:
    """The run of `run_fmpy` on the two units: start, then the step loop of the scheme with
    the recording and, with `check`, the blow-up check."""
    t_end = n_steps * h
    rec_gm, rec_ld = split_outputs(outputs, gm.fmu, ld.fmu)
    gp = parameters_of(gm.fmu, gm_params)
    lp = parameters_of(ld.fmu, ld_params)
    u0, ports = _start(gm, ld, gm_params, ld_params, h, t_end, gp, lp, check)

    gs, ls = gm.slave, ld.slave
    gcomp, lcomp = gs.component, ls.component
    vr_t_gm = gm.real_vrs(["T1", "T2"])
    vr_ports_gm = gm.real_vrs(list(GM_PORTS))
    vr_ports_ld = ld.real_vrs(list(GM_PORTS))
    vr_t_ld = ld.real_vrs(list(LD_PORTS))
    order = (ctypes.c_int * 2)(1, 1)
    u = (ctypes.c_double * 2)(*u0)          # torques at t_k (LocoDrive's outputs)
    u_new = (ctypes.c_double * 2)()         # torques at t_k + h
    du = (ctypes.c_double * 2)()            # slopes given to GearMesh
    y = (ctypes.c_double * 4)(*ports)       # motion at t_k (GearMesh's outputs)
    y_new = (ctypes.c_double * 4)()
    gs.fmi2SetReal(gcomp, vr_t_gm, 2, u)

    t_max = lp.get("t_max", float("inf"))
    ratio = gp["z2"] / gp["z1"]
    factor = blow_up_factor(lp)
    lim1, lim2 = factor * t_max, factor * t_max * ratio

    readers = [Reader(gm.fmu, rec_gm, gm.prefix), Reader(ld.fmu, rec_ld, ld.prefix)]
    readers[0].slave, readers[1].slave = gs, ls
    n_rec = n_steps // every + 1
    time = np.empty(n_rec)
    w_gm = np.empty(n_rec)
    data: dict[str, np.ndarray] = {}
    cols: list[tuple[np.ndarray, Any, int]] = []
    for rd in readers:
        for name, buf, i in rd.slots():
            data[f"{rd.prefix}.{name}"] = arr = np.empty(n_rec)
            cols.append((arr, buf, i))

    def record(j: int, t: float, work: float) -> None:
        time[j] = t
        w_gm[j] = work
        for rd in readers:
            rd.read()
        for arr, buf, i in cols:
            arr[j] = buf[i]

    work = 0.0  # ∫(T1 w1 − T2 w2) dt on GearMesh's ports, J
    record(0, 0.0, work)
    chunk = max(1, n_steps // 200)
    parallel = scheme in ("jacobi", "extrapolate")
    u_prev = (u[0], u[1])
    unit_now = gm
    for k in range(n_steps):
        t = k * h
        try:
            if parallel:
                # GearMesh from the torques at t_k (held, or ramped with the last slope).
                if scheme == "extrapolate" and k > 0:
                    du[0], du[1] = (u[0] - u_prev[0]) / h, (u[1] - u_prev[1]) / h
                else:
                    du[0] = du[1] = 0.0
                a0, a1 = u[0], u[1]
                gs.fmi2SetReal(gcomp, vr_t_gm, 2, u)
                gs.fmi2SetRealInputDerivatives(gcomp, vr_t_gm, 2, order, du)
                unit_now = gm
                gs.fmi2DoStep(gcomp, t, h, 1)
                unit_now = ld
                ls.fmi2DoStep(lcomp, t, h, 1)
                ls.fmi2GetReal(lcomp, vr_t_ld, 2, u_new)
                b0, b1 = a0 + du[0] * h, a1 + du[1] * h
            else:
                unit_now = ld
                ls.fmi2DoStep(lcomp, t, h, 1)
                ls.fmi2GetReal(lcomp, vr_t_ld, 2, u_new)
                if scheme == "interpolate":
                    du[0], du[1] = (u_new[0] - u[0]) / h, (u_new[1] - u[1]) / h
                    a0, a1 = u[0], u[1]
                    gs.fmi2SetReal(gcomp, vr_t_gm, 2, u)
                else:  # hold-new
                    du[0] = du[1] = 0.0
                    a0, a1 = u_new[0], u_new[1]
                    gs.fmi2SetReal(gcomp, vr_t_gm, 2, u_new)
                gs.fmi2SetRealInputDerivatives(gcomp, vr_t_gm, 2, order, du)
                b0, b1 = a0 + du[0] * h, a1 + du[1] * h
                unit_now = gm
                gs.fmi2DoStep(gcomp, t, h, 1)
            gs.fmi2GetReal(gcomp, vr_ports_gm, 4, y_new)
            ls.fmi2SetReal(lcomp, vr_ports_ld, 4, y_new)
        except FMICallException as e:
            f = unit_now.fmu
            # After a good start a refused step is the coupled state leaving what the models
            # represent (LocoDrive refuses at the same blow-up factor as the check below).
            raise f.failure(e, f"the coupled run blew up at t = {t:.6g} s: {f.path.name} refused the step (",
                            f"); with the communication step {h:.3g} s: {step_hint(h, gp, lp)}",
                            kind=CouplingError) from None
        # Port work on GearMesh over the step: torques linear in time as GearMesh received
        # them, speeds linear between the communication points (exact for linear × linear).
        work += h / 6.0 * ((2 * a0 * y[1] + a0 * y_new[1] + b0 * y[1] + 2 * b0 * y_new[1])
                           - (2 * a1 * y[3] + a1 * y_new[3] + b1 * y[3] + 2 * b1 * y_new[3]))
        u_prev = (u[0], u[1])
        u[0], u[1] = u_new[0], u_new[1]
        y[0], y[1], y[2], y[3] = y_new[0], y_new[1], y_new[2], y_new[3]
        if check:
            bad = not all(math.isfinite(x) for x in (u[0], u[1], y[0], y[1], y[2], y[3]))
            if bad or abs(u[0]) > lim1 or abs(u[1]) > lim2:
                what = ("a non-finite value" if bad else
                        f"T1 = {u[0]:.4g} N·m, T2 = {u[1]:.4g} N·m (beyond {factor:g} × t_max = "
                        f"{lim1:.4g} N·m on the pinion)")
                raise CouplingError(f"the coupled run blew up at t = {t + h:.6g} s: {what}; "
                                    f"communication step {h:.3g} s: {step_hint(h, gp, lp)}")
        if (k + 1) % every == 0:
            record((k + 1) // every, (k + 1) * h, work)
        if progress is not None and (k + 1) % chunk == 0:
            progress.update(chunk * h)
    out = {"time": time, **data, "master.W_gm": w_gm}
    return out
