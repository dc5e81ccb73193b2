"""The bounds of what the tools run and accept (docs/DECISIONS.md, "Issue 21: the tools").

A run is refused before it starts, in one line naming the argument, when it would take more
than MAX_MESH_CYCLES mesh cycles (CPU: 0.08 to 0.45 ms per mesh cycle, README's run-up
figures, so 1.5 to 8 minutes) or record more than MAX_SAMPLES output samples (memory: 8 bytes per sample and
recorded output). A coupled run (`couple`) is bounded by MAX_COUPLED_STEPS communication
steps (about 35 µs each, so about 6 minutes of CPU per run). Loads, accuracy grades, σ_Hlim
and deviations have the ranges below. Numbers in messages are written by `num` (6
significant digits: 1e+300, not 301 digits).
"""

from __future__ import annotations

import math

from .config import ParameterError

__all__ = ["MAX_MESH_CYCLES", "MAX_SAMPLES", "MAX_COUPLED_STEPS", "MAX_LOAD", "GRADES", "SIGMA_HLIM",
           "MAX_DEVIATION_UM", "num", "check_positive", "check_load", "check_grade", "check_sigma_hlim",
           "check_run_size", "check_coupled_steps"]

#: Mesh cycles one run may simulate (the default run-up: 22 500).
MAX_MESH_CYCLES: float = 1e6
#: Output samples one run may record (the default run-up: 42 400).
MAX_SAMPLES: float = 1e7
#: Communication steps of one coupled run (the default start-up study: 2.4e6 per variant).
MAX_COUPLED_STEPS: float = 1e7
#: Largest specific load F/b, N/mm (as `gearmesh static`: (0, 1e5]).
MAX_LOAD: float = 1e5
#: ISO 1328-1 accuracy grades the tools support (whole numbers).
GRADES: tuple[int, int] = (1, 12)
#: σ_Hlim range, N/mm² (ISO 6336-5's materials lie between about 300 and 1650).
SIGMA_HLIM: tuple[float, float] = (200.0, 2000.0)
#: Largest deviation, allowance or relief of the K_v inputs, µm.
MAX_DEVIATION_UM: float = 1000.0


def num(x: float) -> str:
    """A number in the short form of the tools' messages: 6 significant digits ('1e+300')."""
    return f"{x:.6g}"


def check_positive(value: float, what: str) -> None:
    """ParameterError unless value is a finite positive number."""
    if not (math.isfinite(value) and value > 0):
        raise ParameterError(f"{what} = {num(value)} must be a positive number")


def check_load(load: float, what: str = "--load") -> None:
    """ParameterError unless the specific load (N/mm) lies in (0, MAX_LOAD]."""
    if not (math.isfinite(load) and load > 0):
        raise ParameterError(f"{what} = {num(load)} N/mm must be a positive number")
    if load > MAX_LOAD:
        raise ParameterError(f"{what} = {num(load)} N/mm is beyond the tools' range (0, {num(MAX_LOAD)}] N/mm")


def _check_in(value: float, bounds: tuple[float, float], refusal: str) -> None:
    """ParameterError(refusal) unless value is finite and within bounds (inclusive)."""
    lo, hi = bounds
    if not (math.isfinite(value) and lo <= value <= hi):
        raise ParameterError(refusal)


def check_grade(grade: float) -> None:
    """ParameterError unless grade is a whole ISO 1328-1 accuracy grade of GRADES."""
    lo, hi = GRADES
    _check_in(grade, GRADES, f"--grade {num(grade)}: the tools support the ISO 1328-1 accuracy grades {lo} to {hi}")
    if grade != int(grade):
        raise ParameterError(f"--grade {num(grade)}: ISO 1328-1 accuracy grades are whole numbers ({lo} to {hi})")


def check_sigma_hlim(sigma_hlim: float) -> None:
    """ParameterError unless σ_Hlim (N/mm²) lies in SIGMA_HLIM."""
    lo, hi = SIGMA_HLIM
    _check_in(sigma_hlim, SIGMA_HLIM, f"--sigma-hlim {num(sigma_hlim)} N/mm²: the tools support {num(lo)} to "
              f"{num(hi)} N/mm² (the materials of ISO 6336-5)")


def check_run_size(cycles: float, samples: float, cycles_by: str, samples_by: str, what: str = "run") -> None:
    """ParameterError naming `cycles_by` (the argument that sets the length, e.g.
    "--seconds 1e+12") when the run would simulate more than MAX_MESH_CYCLES mesh cycles,
    or `samples_by` when it would record more than MAX_SAMPLES output samples."""
    if not math.isfinite(cycles) or cycles > MAX_MESH_CYCLES:
        raise ParameterError(f"{cycles_by}: this {what} is {num(cycles)} mesh cycles; the tools run at most "
                             f"{num(MAX_MESH_CYCLES)} (a few minutes of CPU)")
    if not math.isfinite(samples) or samples > MAX_SAMPLES:
        raise ParameterError(f"{samples_by}: this {what} records {num(samples)} output samples; the tools "
                             f"record at most {num(MAX_SAMPLES)} (memory)")


def check_coupled_steps(seconds: float, step: float, what: str = "--seconds") -> None:
    """ParameterError when a coupled run of `seconds` at `step` would take more than
    MAX_COUPLED_STEPS communication steps."""
    n = seconds / step
    if not math.isfinite(n) or n > MAX_COUPLED_STEPS:
        raise ParameterError(f"{what} {num(seconds)} at a step of {num(step)} s is {num(n)} communication steps "
                             f"per run; the tools run at most {num(MAX_COUPLED_STEPS)} (about 6 minutes of CPU)")
