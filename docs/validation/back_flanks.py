"""Evidence for the mechanism of the 50 N/mm responses above about 750 rpm (docs/VALIDATION.md,
Figs. 11 and 12): do the back flanks take part, or do the drive flanks alone make them?

    PYTHONPATH=python .venv/bin/python docs/validation/back_flanks.py   # about 20 s

For each case: a steady state at 50 N/mm (default parameters: long linear relief 50 µm,
WBlin, ζ = 0.05, j_bn = 0.4 mm unless varied), settled 0.4 s, then 12 mesh periods recorded
at 200 samples per mesh period. Reported per case: V_Σ,max, the time the flanks are apart,
the response period, the smallest mesh force (negative only when a back flank carries
force), the samples and contacts with back-flank force, the drive-flank impacts (returns
from free flight into contact), the smallest Δσ (the back flanks are reached only below
−j_bn), and, against the same case with the back flanks switched off (j_bn = 10 mm), the
largest difference in Δσ. Writes docs/validation/back_flanks.json.
"""

import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))

from gearmesh import GearMeshFMU  # noqa: E402
from gearmesh.metrics import response_period  # noqa: E402
from gearmesh.runup import steady_state  # noqa: E402

LOAD = 50.0
SETTLE = 0.4
PERIODS = 12
SAMPLES = 200
NO_BACK_FLANKS = 10e-3  # j_bn ≥ 0.01 m switches the back flanks off


def run(fmu, rpm, **params):
    """Steady state at LOAD and rpm; returns the recorded arrays."""
    mesh_period_s = 60.0 / (rpm * 53)
    h = mesh_period_s / SAMPLES
    d = steady_state(fmu, LOAD, rpm, SETTLE, PERIODS * SAMPLES * h, params=params, h=h,
                     outputs=("F_mesh", "V_Sigma", "dsigma", "separated", "n_contact"))
    return d


def measures(d, j_bn):
    f = d["F_mesh"]
    back = f < 0.0
    sep = d["separated"] > 0.5
    return {
        "V_Sigma_max": float(d["V_Sigma"].max()),
        "separated_fraction": float(sep.mean()),
        "period_mesh_cycles": int(response_period(d["dsigma"], SAMPLES)),
        "F_min_kN": float(f.min() / 1e3),
        "back_flank_samples": int(back.sum()),
        "back_flank_contacts": int(np.count_nonzero(back[1:] & ~back[:-1]) + int(back[0])),
        "drive_flank_impacts": int(np.count_nonzero(sep[:-1] & ~sep[1:] & (f[1:] > 0))),
        "dsigma_min_um": float(d["dsigma"].min() * 1e6),
        "back_flank_reached_below_um": -j_bn * 1e6,
    }


CASES = [
    # (label, rpm, parameters)
    ("default", 900, {}),
    ("default", 1200, {}),
    ("zeta=0.10", 900, {"zeta": 0.10}),
    ("j_bn=0.1mm", 900, {"j_bn": 0.1e-3}),
    ("C_a=10um", 900, {"C_a1": 10e-6, "C_a2": 10e-6}),
    ("C_a=30um", 900, {"C_a1": 30e-6, "C_a2": 30e-6}),
]


def main():
    rows = []
    with GearMeshFMU() as fmu:
        for label, rpm, params in CASES:
            j_bn = params.get("j_bn", 0.4e-3)
            d = run(fmu, rpm, **params)
            off = run(fmu, rpm, **{**params, "j_bn": NO_BACK_FLANKS})
            row = {"case": label, "rpm": rpm, **measures(d, j_bn)}
            row["dsigma_diff_to_no_back_flanks_um"] = float(np.max(np.abs(d["dsigma"] - off["dsigma"])) * 1e6)
            row["V_Sigma_max_no_back_flanks"] = float(off["V_Sigma"].max())
            rows.append(row)
            print(json.dumps(row))
    out = ROOT / "docs" / "validation" / "back_flanks.json"
    out.write_text(json.dumps({"command": "PYTHONPATH=python .venv/bin/python docs/validation/back_flanks.py",
                               "load_N_per_mm": LOAD, "settle_s": SETTLE, "periods": PERIODS,
                               "samples_per_period": SAMPLES, "cases": rows}, indent=1) + "\n")
    print(f"wrote {out.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
