#!/usr/bin/env python3
"""Regenerates tests/reference/cases.json: steady-state reference runs of the independent
solver in reference_solver.py on the mesh tables of `gearmesh static --csv`.

    .venv/bin/python tests/reference/make_reference.py [--only NAME]

Each case runs from the static equilibrium at φ1 = 0 with balanced torques (T1 = F r_b1,
T2 = F r_b2, so the mean pinion speed stays w1_start) for n_settle mesh periods, then
records M samples per mesh period over n_rec periods. Results: V_Σ,max and mean F over the
record (on its sample grid), peak-to-peak Δσ, and the response period in mesh periods from
the stroboscopic samples once per mesh period.
"""

import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT / "python"))
sys.path.insert(0, str(HERE))
from reference_solver import Mesh, load_tables, simulate  # noqa: E402
from segments import main, steady_run  # noqa: E402

M = 100  # samples per mesh period
N_REC = 12  # recorded mesh periods
T_SETTLE = 0.15  # s, rounded up to whole mesh periods

IDEAL = {"C_a1": 0.0, "C_a2": 0.0}
LONG = {"C_a1": 50e-6, "C_a2": 50e-6}
LIN = {"stiffness_model": "wb_linear"}
NON = {"stiffness_model": "wb_nonlinear"}
CONST40 = {"stiffness_model": "constant", "c_prime": 14.4e9, "C_a1": 40e-6, "C_a2": 40e-6}

# The grid {ideal, long relief 50 µm} × {wb_linear, wb_nonlinear} × {50, 200, 700 N/mm}, one
# speed each: profile, pair law, load (N/mm), speed ("N": ratio to n_E1, "rpm"), name suffix.
GRID = """
ideal lin  50 N   0.3 sub
ideal lin 200 N   0.5 half
ideal lin 700 N   1.0 main
ideal non  50 N   1.5 super
ideal non 200 N   0.3 sub
ideal non 700 N   0.5 half
long  lin  50 rpm 180 180rpm
long  lin 200 N   1.0 main
long  lin 700 N   1.5 super
long  non  50 rpm 320 320rpm
long  non 200 N   0.5 half
long  non 700 N   1.0 main
"""
PROFILES = {"ideal": IDEAL, "long": LONG}
LAWS = {"lin": LIN, "non": NON}


def grid_cases():
    """The cases of GRID as (name, parameters, load, speed)."""
    out = []
    for line in GRID.strip().splitlines():
        prof, law, load, kind, value, suffix = line.split()
        out.append((f"{prof}-{law}-{load}-{suffix}", {**PROFILES[prof], **LAWS[law]}, float(load),
                    (kind, float(value))))
    return out


# name, parameters, specific load (N/mm), speed: ("N", ratio to n_E1) or ("rpm", value)
CASES = grid_cases() + [
    ("ideal-lin-50-impacts", {**IDEAL, **LIN, "j_bn": 1e-6}, 50.0, ("N", 0.95)),
    ("long-lin-50-650rpm-period2", {**LONG, **LIN}, 50.0, ("rpm", 650.0)),
    # Issue 19's separating states near the main resonance with corner contact (the classic
    # mesh without it is classic_cases.json): constant c', long linear relief 40 µm.
    ("long40-const-700-N0.97-corner", {**CONST40}, 700.0, ("N", 0.97)),
    ("long40-const-700-N0.95-z0.02-corner", {**CONST40, "zeta": 0.02}, 700.0, ("N", 0.95)),
    # The default drive at its main resonance peak (the run-up's V_Σ,max ≈ 3): the mesh
    # separates over part of every cycle.
    ("long-lin-500-N0.92-separating", {**LONG, **LIN}, 500.0, ("N", 0.92)),
]

RPM = 2 * math.pi / 60


def gearmesh_static(params, load, csv_dir):
    binary = ROOT / "target" / "release" / "gearmesh"
    if not binary.exists():
        subprocess.run(["cargo", "build", "--release", "--bin", "gearmesh"], cwd=ROOT, check=True)
    cmd = [str(binary), "static", "--load", str(load), "--csv", str(csv_dir)]
    for k, v in params.items():
        cmd += ["--set", f"{k}={v}"]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def run_case(name, params, load, speed):
    with tempfile.TemporaryDirectory() as tmp:
        gearmesh_static(params, load, tmp)
        tables = load_tables(Path(tmp) / "mesh.json")
    rb1, rb2, b = tables["r_b1"], tables["r_b2"], tables["b"]
    j1, j2, z1 = tables["J1"], tables["J2"], tables["z1"]
    m_red = j1 * j2 / (j1 * rb2 ** 2 + j2 * rb1 ** 2)
    c_gamma = tables["c_gamma_by_load"][0][1]
    omega_s = math.sqrt(c_gamma * b / m_red)
    n_e1 = omega_s / z1
    w1 = speed[1] * n_e1 if speed[0] == "N" else speed[1] * RPM
    mesh = Mesh(tables, tables["zeta"], omega_s)
    print(f"{name}: ", end="")
    n_settle = math.ceil(T_SETTLE / (2 * math.pi / (z1 * w1)))
    run = steady_run(mesh, simulate, w1, z1, load * 1e3 * b, omega_s, n_settle, N_REC, M)
    return {"name": name, "params": params, "load_N_per_mm": load, **run}


ABOUT = ("Steady-state reference runs of tests/reference/reference_solver.py "
          "(scipy DOP853, rtol 1e-10, contact events) on the mesh tables of "
          "`gearmesh static --csv`; made by tests/reference/make_reference.py")


if __name__ == "__main__":
    main(__doc__, HERE / "cases.json", CASES, run_case, ABOUT)
