"""The numbers that judge a coupled run: when the communication step is too long (a
CouplingStepWarning) and when the run has blown up (a CouplingError). One place for them on
the Python side; LocoDrive's crate has its own blow-up check (docs/DECISIONS.md, issue 20).
"""

#: A step longer than this fraction of the shortest drivetrain period draws a
#: CouplingStepWarning (docs/COUPLING.md, "Communication step": the measured limits).
STEP_WARN_FRACTION = 1.0 / 20.0
#: A step longer than this fraction of GearMesh's mesh natural period 2π/omega_s draws a
#: CouplingStepWarning: V_Σ,max then carries a coupling error above about 0.2 (measured).
MESH_WARN_FRACTION = 1.0 / 10.0
#: The step recommended for the mesh's dynamic factor, as a fraction of 2π/omega_s.
MESH_STEP_FRACTION = 1.0 / 20.0
#: |T1| above this multiple of the motor's largest torque t_max (|T2| above it times
#: z2/z1) counts as a blow-up of the coupling.
TORQUE_BLOWUP_FACTOR = 20.0
