#!/usr/bin/env python3
"""Regenerates tests/reference/classic_cases.json: steady states of the classic mesh (contact
on A..E only, constant pair stiffness, long linear relief) by the independent solver of
classic_solver.py, which needs nothing of GearMesh but the parameter values.

    .venv/bin/python tests/reference/make_classic_reference.py [--only NAME]

Each case starts from the static equilibrium at φ1 = 0 with balanced torques (T1 = F r_b1,
T2 = F r_b2) at a fraction N of the main resonance speed n_E1 = ω_s / z1 (ω_s from the
solver's own c̃_γ at the nominal load), settles n_settle mesh periods and records n_rec mesh
periods at M samples each. Results: V_Σ,max = max F_N / F and the mean force over the record,
peak-to-peak Δσ, the response period in mesh periods, the separated fraction.
These are strongly separating states near the main resonance (V_Σ,max about 2), where a
pair enters abruptly at A or leaves at E while the flanks rattle: issue 19's state is the
first.
"""

import math
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1] / "python"))
sys.path.insert(0, str(HERE))
from classic_solver import ClassicMesh, simulate  # noqa: E402
from segments import main, steady_run  # noqa: E402

# The locomotive pair (docs/PRESETS.md) with c' given, so that ISO 6336's c' is not needed.
PAIR = {"z1": 53, "z2": 65, "m_n": 0.012, "alpha_n": math.radians(20.0), "b": 0.150,
        "j1": 12.10, "j2": 27.39}
C_PRIME = 14.4e9  # N/m² = 14.4 N/(mm·µm)

# name, C_a (m, both gears), ζ, specific load (N/mm), N = n1 / n_E1, settle and recorded
# mesh periods, samples per mesh period.
CASES = [
    ("classic-700-N0.97-z0.05", 40e-6, 0.05, 700.0, 0.97, 60, 30, 1000),
    ("classic-500-N0.93-z0.05", 40e-6, 0.05, 500.0, 0.93, 60, 30, 1000),
    ("classic-700-N0.95-z0.02", 40e-6, 0.02, 700.0, 0.95, 80, 30, 1000),
]


def fmu_params(c_a, zeta):
    """The same case in the FMU's parameter names."""
    return {"stiffness_model": "constant", "corner_contact": False, "c_prime": C_PRIME,
            "C_a1": c_a, "C_a2": c_a, "zeta": zeta}


def run_case(name, c_a, zeta, load, ratio, n_settle, n_rec, m):
    mesh = ClassicMesh(PAIR["z1"], PAIR["z2"], PAIR["m_n"], PAIR["alpha_n"], PAIR["b"], C_PRIME,
                       c_a, c_a, PAIR["j1"], PAIR["j2"], zeta)
    f = load * 1e3 * mesh.b
    _, c_gamma, omega_s = mesh.nominal(f)
    w1 = ratio * omega_s / mesh.z1
    print(f"{name}: ", end="")
    run = steady_run(mesh, simulate, w1, mesh.z1, f, omega_s, n_settle, n_rec, m)
    return {"name": name, "params": fmu_params(c_a, zeta), "load_N_per_mm": load, **run,
            "N": ratio, "c_gamma": c_gamma}


ABOUT = ("Steady states of the classic mesh by tests/reference/classic_solver.py (closed-form "
          "geometry and contact function, scipy DOP853 at rtol 1e-10 with switching events); "
          "made by tests/reference/make_classic_reference.py")


if __name__ == "__main__":
    main(__doc__, HERE / "classic_cases.json", CASES, run_case, ABOUT)
