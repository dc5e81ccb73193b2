"""`kv`: ISO 6336-1 method B K_v against a hand calculation, beside the simulated V_Σ,max."""

import json
import math

import pytest

from gearmesh import iso6336
from tools_helpers import read_csv, tools

# Hand calculation, locomotive pair (z 53/65, m_n 12 mm, α_n 20°, b 150 mm, J1 12.10 and
# J2 27.39 kg·m²) at F/b = 500 N/mm, K_A = 1, f_pb = 10 µm, f_fα = 8 µm, y_α = y_p = 1 µm,
# C_a = 50 µm:
#   F_t K_A / b = 500 cos 20° = 469.846 N/mm (≥ 100: N_S = 0.85, no low-load factor on c')
#   q' = 0.04723 + 0.15551/53 + 0.25791/65 = 0.054132 → c_th' = 18.4734
#   C_B = 1 + 0.5 (1.2 − 1.25) = 0.975, C_M = 0.8, C_R = 1 → c' = 14.4092 N/(mm·µm)
#   ε_α = 1.78076 (g_α 63.085 mm / p_b 35.4256 mm) → c_γα = c' (0.75 ε_α + 0.25) = 22.8468
#   r_b1 = 298.822 mm, r_b2 = 366.480 mm → m_red = 1/(r_b1²/J1 + r_b2²/J2) = 81.412 kg
#     = 0.542744 kg/mm → n_E1 = 30000/(π 53) √(22.8468/0.542744) = 1168.99 rpm
#   B_p = 14.4092 · (10 − 1)/469.846 = 0.276011; B_f = 14.4092 · (8 − 1)/469.846 = 0.214676
#   B_k = |1 − 14.4092 · 50/469.846| = 0.533397
#   subcritical: K = 0.32 B_p + 0.34 B_f + 0.23 B_k = 0.283995, K_v = 1 + N K
#   main (0.85 < N ≤ 1.15): K_v = 1 + 0.32 B_p + 0.34 B_f + 0.90 B_k = 1.641371
#   C_v7 = 0.125 sin(π (ε_γ − 2)) + 0.875 = 0.795553 (1.5 < ε_γ ≤ 2.5)
#   supercritical (N ≥ 1.5): K_v = 0.47 B_p + 0.47 B_f + C_v7 = 1.026176
N_E1 = 1168.99
K_SUB = 0.283995
KV_MAIN = 1.641371
KV_SUPER = 1.026176


def test_kv_of_method_b_against_the_hand_calculation(tmp_path):
    out = tmp_path / "kv"
    assert tools(["kv", "--load", "500", "--f-pb", "10um", "--f-falpha", "8", "--y-alpha", "1",
                  "--C-a", "50um", "--from", "200", "--to", "1900", "--seconds", "0.6", "--out", str(out)]) == 0
    s = json.loads((out / "kv.json").read_text())["iso"]
    assert s["c_prime"] == pytest.approx(14.4092, rel=2e-5)
    assert s["eps_gamma"] == pytest.approx(1.78076, rel=2e-5)
    assert s["m_red"] == pytest.approx(0.542744, rel=2e-5)
    assert s["n_E1_rpm"] == pytest.approx(N_E1, rel=2e-5)
    assert (s["B_p"], s["B_f"], s["B_k"]) == pytest.approx((0.276011, 0.214676, 0.533397), rel=2e-5)
    d = read_csv(out / "kv.csv")
    n_iso, kv = d["N_ISO (1)"], d["K_v_ISO (1)"]
    assert n_iso.min() < 0.5 and n_iso.max() > 1.55
    seen = set()
    for n, k in zip(n_iso, kv):
        if n <= 0.85:
            assert k == pytest.approx(1 + n * K_SUB, rel=2e-5), n
            seen.add("sub")
        elif n <= 1.15:
            assert k == pytest.approx(KV_MAIN, rel=2e-5), n
            seen.add("main")
        elif n >= 1.5:
            assert k == pytest.approx(KV_SUPER, rel=2e-5), n
            seen.add("super")
        else:  # linear between N = 1.15 and 1.5
            assert k == pytest.approx(KV_SUPER + (KV_MAIN - KV_SUPER) * (1.5 - n) / 0.35, rel=2e-5), n
            seen.add("between")
    assert seen == {"sub", "main", "between", "super"}
    # The simulated V_Σ,max sits beside it, on the model's own N scale.
    assert d["V_Sigma_max (1)"].min() >= 1.0
    assert d["N_model (1)"][0] / d["n1 (rpm)"][0] == pytest.approx(1 / json.loads(
        (out / "kv.json").read_text())["n_E1_model_rpm"], rel=1e-9)


def test_iso_single_stiffness_agrees_with_the_fmu_constant_model(fmu):
    # The FMU's `constant` stiffness model computes ISO's c' in Rust (src/physics/stiffness.rs).
    for params, c_r in [({}, 1.0), ({"b_s": 0.075, "s_R": 0.036}, 1 + math.log(0.5) / (5 * math.exp(3 / 5)))]:
        s, c = fmu.start(500.0, 0.0, params={"stiffness_model": "constant", **params})
        s.freeInstance()
        mine = iso6336.single_stiffness(53, 65, 0.0, 0.0, 1.25, 20.0, 469.8, c_r=c_r)
        assert mine == pytest.approx(c["c_single_max"] * 1e-9, rel=1e-9)


def test_low_load_range_limit_and_grade_tolerances():
    # N_S = 0.5 + 0.35 √(F_t K_A / (100 b)) below 100 N/mm: 0.5 + 0.35 · 0.5 at 25 N/mm.
    assert iso6336.lower_limit_main_range(25.0) == pytest.approx(0.675)
    # ISO 1328-1 grade 5 at m_n = 12 mm, d = 636 mm: f_pt = 0.3 (12 + 0.4 · 25.219) + 4 = 10.626,
    # f_fα = 2.5 · 3.4641 + 0.17 · 25.219 + 0.5 = 13.447; one grade coarser: × √2.
    f_pt, f_fa = iso6336.iso1328_grade_tolerances(5, 12.0, 636.0)
    assert (f_pt, f_fa) == pytest.approx((10.626, 13.447), abs=2e-3)
    assert iso6336.iso1328_grade_tolerances(6, 12.0, 636.0)[0] == pytest.approx(10.626 * math.sqrt(2), abs=3e-3)
    # C_ay = (1/18)(σ_Hlim/97 − 18.45)² + 1.5 = (15.4639 − 18.45)²/18 + 1.5 = 1.99538 µm at 1500 N/mm².
    assert iso6336.running_in_tip_relief(1500.0) == pytest.approx(1.99538, abs=1e-5)
