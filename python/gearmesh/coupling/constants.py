"""The numbers that judge a coupled run: when the communication step is too long (a
CouplingStepWarning) and when the run has blown up (a CouplingError).

The two that LocoDrive also applies inside its own doStep — the blow-up factor and the
step-warning fraction — have one source, the constants of crates/locodrive (`BLOW_UP_FACTOR`,
`H_WARN_FRACTION`), which LocoDrive's modelDescription.xml publishes as the constant variables
`blow_up_factor` and `step_warn_fraction`; `parameters_of` puts them into LocoDrive's
parameter map and these functions read them there.
"""

from collections.abc import Mapping

#: A step longer than this fraction of GearMesh's mesh natural period 2π/omega_s draws a
#: CouplingStepWarning: V_Σ,max then carries a coupling error above about 0.2 (measured).
MESH_WARN_FRACTION = 1.0 / 10.0
#: The step recommended for the mesh's dynamic factor, as a fraction of 2π/omega_s.
MESH_STEP_FRACTION = 1.0 / 20.0
#: LocoDrive's constants that the coupling reads (see the module's docstring).
LOCODRIVE_CONSTANTS = ("blow_up_factor", "step_warn_fraction")


def blow_up_factor(ld: Mapping[str, float]) -> float:
    """|T1| above this multiple of the motor's largest torque t_max (|T2| above it times
    z2/z1) counts as a blow-up of the coupling; from LocoDrive's parameter map `ld`."""
    return float(ld["blow_up_factor"])


def step_warn_fraction(ld: Mapping[str, float]) -> float:
    """A step longer than this fraction of the shortest drivetrain period draws a
    CouplingStepWarning (docs/COUPLING.md, "Communication step"); from LocoDrive's map `ld`."""
    return float(ld["step_warn_fraction"])
