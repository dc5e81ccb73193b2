"""GearMesh coupled to the LocoDrive drivetrain FMU (docs/COUPLING.md, docs/COUPLING-MASTERS.md).

One module per concept:

- `case`: the coupled locomotive case -- the ports, the parameter sets, the pinion speed for a
  train speed, LocoDrive's running resistance;
- `constants`: the numbers that judge a run (step warnings, blow-up factor);
- `errors`: CouplingError and CouplingStepWarning;
- `step_check`: the communication step against the drivetrain's torsional periods;
- `fmpy_master`: the fixed-step master on fmpy with its four schemes (`run_fmpy`);
- `energy`: the energy ledger of a coupled run;
- `system`, `libcosim`, `ssp`, `container`: the other masters (OSP libcosim, fmpy's SSP
  support, an fmpy FMU container) and what they share;
- `startup_study`: the start-up study of `gearmesh-tools couple`;
- `step_study`: the communication-step study of `gearmesh-tools couple --step-study`.

Every master returns the same result: a dict of numpy arrays "time" (s) and
"gm.<var>" / "ld.<var>"; the names below are the package's public face.
"""

from .case import (
    CONTROL_SPEED,
    CONTROL_TRACTIVE_EFFORT,
    GM_FMU,
    GM_PORTS,
    LD_FMU,
    LD_PORTS,
    LD_R_W,
    coupled_defaults,
    davis_force,
    default_ld_fmu_path,
    open_fmu,
    parameters_of,
    start_speed,
)
from .constants import MESH_STEP_FRACTION, MESH_WARN_FRACTION, blow_up_factor, step_warn_fraction
from .container import make_container, run_container
from .energy import energy_balance, mean_over, pinion_rpm
from .errors import CouplingError, CouplingStepWarning
from .fmpy_master import DEFAULT_OUTPUTS, DEFAULT_SCHEME, SCHEMES, run_fmpy
from .libcosim import osp_structure, run_libcosim
from .ssp import make_ssp, run_ssp
from .startup_study import (
    RECORD_STEP,
    STUDY_M_TRAIN,
    STUDY_ORDERS,
    STUDY_OUTPUTS,
    STUDY_SECONDS,
    STUDY_STEP,
    STUDY_V_SET,
    n_e1_at,
    resonance_marks,
    startup_case,
    startup_study,
)
from .step_check import check_step, drivetrain_modes
from .step_study import STEP_OUTPUTS, STUDY_STEPS, V_WINDOW, step_case, step_study, step_table
from .system import COUPLING, OSP_STRUCTURE, SSD_SOURCE, gm_initial_motion

__all__ = [
    "CONTROL_SPEED", "CONTROL_TRACTIVE_EFFORT", "GM_FMU", "GM_PORTS", "LD_FMU", "LD_PORTS", "LD_R_W",
    "coupled_defaults", "davis_force", "default_ld_fmu_path", "open_fmu", "parameters_of", "start_speed",
    "MESH_STEP_FRACTION", "MESH_WARN_FRACTION", "blow_up_factor", "step_warn_fraction",
    "make_container", "run_container", "energy_balance", "mean_over", "pinion_rpm",
    "CouplingError", "CouplingStepWarning", "DEFAULT_OUTPUTS", "DEFAULT_SCHEME", "SCHEMES", "run_fmpy",
    "osp_structure", "run_libcosim", "make_ssp", "run_ssp",
    "RECORD_STEP", "STUDY_M_TRAIN", "STUDY_ORDERS", "STUDY_OUTPUTS", "STUDY_SECONDS", "STUDY_STEP", "STUDY_V_SET",
    "n_e1_at", "resonance_marks", "startup_case", "startup_study", "check_step", "drivetrain_modes",
    "STEP_OUTPUTS", "STUDY_STEPS", "V_WINDOW", "step_case", "step_study", "step_table", "gm_initial_motion",
    "COUPLING", "OSP_STRUCTURE", "SSD_SOURCE",
]
