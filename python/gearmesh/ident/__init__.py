"""Identification of the paper's unstated inputs (docs/IDENTIFICATION.md).

The paper (locomotive pair, long tip relief, 50 N/mm) states response periods at 180 and
320 rpm, periodic responses at 900 and 1200 rpm, the realised stiffnesses of its Table 1 and
the optimum loads (WBlin about 700, WBHKp about 500 N/mm), but not the relief amount C_a,
where the relief starts, the backlash j_bn, the damping ratio ζ and its model, nor the rim
and web of the wheel. This module searches those inputs with the project's own tools:

* tasks are steady states at 50 N/mm at the paper's speeds (`gearmesh.runup.settle_and_record`,
  the `steady` command's measurement) and short run-ups over loads (the `sweep` command's
  measurement, `gearmesh.commands.runup_curve`), run on dask.distributed like `sweep`
  (a local cluster of 2 workers by default), each task cached under a hash of everything
  its result depends on (resumable);
* the search is staged: a factorial screening of the main inputs (C_a, relief start, ζ,
  rim for WBHKp), a one-at-a-time refinement around the best combinations of each model
  (finer C_a, ζ, j_bn, the damping model, the other discrete inputs), the optimum load of
  the finalists, and two alternative model explanations run on the finalists: a secant
  definition of the realised stiffness computed from the recorded force and deflection, and
  a mesh damper that also acts out of contact, emulated through the torque inputs;
* a cost function against the paper (Table 1 and the stated periods, `cost`).

One command reruns the whole study into docs/validation/ident/:

    .venv/bin/gearmesh-tools ident            # about 15 min of CPU on 2 workers

and `--quick` runs a seeded handful of cases (the test's form).

The package by concern: `definitions` (what the paper states, the inputs and their FMU
parameters, the grids), `measure` (the measurements on the workers and the cached task run),
`claims` (the cost against the paper, the optimum load, the ranking), `output` (CSV rows,
figures, the short forms in ident.json) and `stages` (the staged search, `study`).
"""

from .claims import cost, optimum_load
from .definitions import ASSUMED, D_CA, PAPER, RIMS, label, to_params
from .measure import (
    measure_optimum,
    measure_steady,
    measure_steady_always_damped,
    measure_steady_kicked,
    run_task,
    run_tasks,
    task_key,
)
from .stages import study

__all__ = ["PAPER", "ASSUMED", "RIMS", "D_CA", "to_params", "label", "measure_steady", "measure_steady_always_damped",
           "measure_steady_kicked", "measure_optimum", "run_task", "task_key", "run_tasks", "cost", "optimum_load",
           "study"]
