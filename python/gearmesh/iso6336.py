"""ISO 6336-1 method B dynamic factor K_v of spur gears, from the standard's equations.

Units as in the standard: stiffnesses in N/(mm·µm), deviations in µm, F_t K_A / b in N/mm,
m_red in kg/mm, speeds in rpm. docs/MODEL.md (section "ISO 6336-1 K_v") writes the
equations out; docs/DECISIONS.md says which inputs the tools choose where the standard
leaves a choice.

- resonance speed n_E1 = 30000/(π z1) · √(c_γα / m_red), N = n1 / n_E1;
- lower limit of the main resonance range N_S = 0.85, or 0.5 + 0.35 √(F_t K_A /(100 b)) for
  F_t K_A / b < 100 N/mm;
- subcritical N ≤ N_S: K_v = N K + 1, K = C_v1 B_p + C_v2 B_f + C_v3 B_k;
- main resonance N_S < N ≤ 1.15: K_v = C_v1 B_p + C_v2 B_f + C_v4 B_k + 1;
- supercritical N ≥ 1.5: K_v = C_v5 B_p + C_v6 B_f + C_v7;
- intermediate 1.15 < N < 1.5: linear between K_v(1.15) and K_v(1.5);
- B_p = c' f_pb,eff / (F_t K_A / b), B_f = c' f_fα,eff / (F_t K_A / b),
  B_k = |1 − c' C_a / (F_t K_A / b)|, f_pb,eff = f_pb − y_p, f_fα,eff = f_fα − y_α, y_p = y_α.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

__all__ = ["KvInputs", "cv_coefficients", "lower_limit_main_range", "resonance_speed_rpm",
           "single_stiffness", "mesh_stiffness", "b_factors", "k_v", "iso1328_grade_tolerances",
           "running_in_allowance", "running_in_tip_relief"]


def cv_coefficients(eps_gamma: float) -> dict[str, float]:
    """C_v1 .. C_v7 of ISO 6336-1 method B for the total contact ratio ε_γ (> 1)."""
    if eps_gamma <= 1.0:
        raise ValueError(f"ε_γ = {eps_gamma:.4g}: method B needs a contact ratio above 1")
    if eps_gamma <= 2.0:
        c = {"C_v1": 0.32, "C_v2": 0.34, "C_v3": 0.23, "C_v4": 0.90, "C_v5": 0.47, "C_v6": 0.47}
    else:
        c = {"C_v1": 0.32, "C_v2": 0.57 / (eps_gamma - 0.3), "C_v3": 0.096 / (eps_gamma - 1.56),
             "C_v4": (0.57 - 0.05 * eps_gamma) / (eps_gamma - 1.44), "C_v5": 0.47,
             "C_v6": 0.12 / (eps_gamma - 1.74)}
    if eps_gamma <= 1.5:
        c["C_v7"] = 0.75
    elif eps_gamma <= 2.5:
        c["C_v7"] = 0.125 * math.sin(math.pi * (eps_gamma - 2.0)) + 0.875
    else:
        c["C_v7"] = 1.0
    return c


def lower_limit_main_range(ft_ka_b: float) -> float:
    """N_S, the lower end of the main resonance range, for F_t K_A / b in N/mm."""
    if ft_ka_b >= 100.0:
        return 0.85
    return 0.5 + 0.35 * math.sqrt(ft_ka_b / 100.0)


def resonance_speed_rpm(z1: int, c_gamma_alpha: float, m_red_kg_per_mm: float) -> float:
    """n_E1 = 30000/(π z1) √(c_γα / m_red): c_γα in N/(mm·µm), m_red in kg per mm of face width."""
    return 30000.0 / (math.pi * z1) * math.sqrt(c_gamma_alpha / m_red_kg_per_mm)


def single_stiffness(z1: int, z2: int, x1: float, x2: float, h_fp_over_mn: float, alpha_n_deg: float,
                     ft_ka_b: float, c_r: float = 1.0, c_m: float = 0.8) -> float:
    """c' = c_th' C_M C_R C_B (F_t K_A / b / 100)^0.25 (the last factor only below
    100 N/mm), N/(mm·µm); c_th' = 1/q' of ISO 6336-1 for spur gears (z_n = z). The FMU computes
    the same c' in Rust (src/physics/stiffness.rs, its `constant` model): repeated here on
    purpose, for the K_v calculation without an FMU; tests/python/test_ties.py and
    test_tools_kv.py hold the two together."""
    q = (0.04723 + 0.15551 / z1 + 0.25791 / z2 - 0.00635 * x1 - 0.11654 * x1 / z1 - 0.00193 * x2
         - 0.24188 * x2 / z2 + 0.00529 * x1 ** 2 + 0.00182 * x2 ** 2)
    c_b = (1.0 + 0.5 * (1.2 - h_fp_over_mn)) * (1.0 - 0.02 * (20.0 - alpha_n_deg))
    c = c_m * c_r * c_b / q
    if ft_ka_b < 100.0:
        c *= (ft_ka_b / 100.0) ** 0.25
    return c


def mesh_stiffness(c_prime: float, eps_alpha: float) -> float:
    """c_γα = c' (0.75 ε_α + 0.25), N/(mm·µm)."""
    return c_prime * (0.75 * eps_alpha + 0.25)


def running_in_allowance(f_pb: float, sigma_hlim: float, case_hardened: bool, v_m_s: float) -> float:
    """y_α = y_p (µm) of ISO 6336-1 for both gears of the same material: case hardened or
    nitrided 0.075 f_pb (at most 3 µm), otherwise 160 f_pb / σ_Hlim with the speed-dependent
    upper limits (12800/σ_Hlim above 5 m/s, 6400/σ_Hlim above 10 m/s)."""
    if case_hardened:
        return min(0.075 * f_pb, 3.0)
    y = 160.0 / sigma_hlim * f_pb
    if v_m_s > 10.0:
        return min(y, 6400.0 / sigma_hlim)
    if v_m_s > 5.0:
        return min(y, 12800.0 / sigma_hlim)
    return y


def running_in_tip_relief(sigma_hlim: float) -> float:
    """C_ay = (1/18)(σ_Hlim/97 − 18.45)² + 1.5 µm, used for B_k when the gears have no tip relief."""
    return (sigma_hlim / 97.0 - 18.45) ** 2 / 18.0 + 1.5


def iso1328_grade_tolerances(grade: float, m_n_mm: float, d_mm: float) -> tuple[float, float]:
    """Single pitch and profile form tolerances (f_pt, f_fα), µm, of accuracy grade Q after
    ISO 1328-1:1995: grade 5 values f_pt = 0.3 (m_n + 0.4 √d) + 4 and f_fα = 2.5 √m_n +
    0.17 √d + 0.5, times √2 per grade; evaluated at the gear's own d and m_n (not at the
    range means of the standard's tables) and not rounded."""
    step = 2.0 ** (0.5 * (grade - 5.0))
    f_pt = (0.3 * (m_n_mm + 0.4 * math.sqrt(d_mm)) + 4.0) * step
    f_fa = (2.5 * math.sqrt(m_n_mm) + 0.17 * math.sqrt(d_mm) + 0.5) * step
    return f_pt, f_fa


def b_factors(c_prime: float, ft_ka_b: float, f_pb: float, f_falpha: float, y_alpha: float,
              c_a: float) -> tuple[float, float, float]:
    """(B_p, B_f, B_k) with f_pb,eff = f_pb − y_p, f_fα,eff = f_fα − y_α (y_p = y_α, not below 0)."""
    f_pb_eff = max(f_pb - y_alpha, 0.0)
    f_fa_eff = max(f_falpha - y_alpha, 0.0)
    return (c_prime * f_pb_eff / ft_ka_b, c_prime * f_fa_eff / ft_ka_b,
            abs(1.0 - c_prime * c_a / ft_ka_b))


@dataclass(frozen=True)
class KvInputs:
    """Everything method B needs for one gear pair at one load."""

    z1: int
    eps_gamma: float  #: total contact ratio (ε_α for spur gears)
    c_prime: float  #: single stiffness c', N/(mm·µm)
    c_gamma_alpha: float  #: mesh stiffness c_γα, N/(mm·µm)
    m_red: float  #: reduced mass per face width, kg/mm
    ft_ka_b: float  #: F_t K_A / b, N/mm
    f_pb: float  #: transverse base pitch deviation, µm
    f_falpha: float  #: profile form deviation, µm
    y_alpha: float  #: running-in allowance y_α = y_p, µm
    c_a: float  #: tip relief C_a (or C_ay), µm

    @property
    def n_e1(self) -> float:
        """Resonance speed of the pinion, rpm."""
        return resonance_speed_rpm(self.z1, self.c_gamma_alpha, self.m_red)

    def as_dict(self) -> dict[str, float]:
        """The inputs and the derived quantities (n_E1, N_S, B_p, B_f, B_k, C_v1..7)."""
        b_p, b_f, b_k = b_factors(self.c_prime, self.ft_ka_b, self.f_pb, self.f_falpha, self.y_alpha, self.c_a)
        return {**asdict(self), "n_E1_rpm": self.n_e1, "N_S": lower_limit_main_range(self.ft_ka_b),
                "B_p": b_p, "B_f": b_f, "B_k": b_k, **cv_coefficients(self.eps_gamma)}


def k_v(n_ratio: float, inp: KvInputs) -> float:
    """K_v at the resonance ratio N = n1 / n_E1 (method B)."""
    if n_ratio < 0:
        raise ValueError("N must not be negative")
    c = cv_coefficients(inp.eps_gamma)
    b_p, b_f, b_k = b_factors(inp.c_prime, inp.ft_ka_b, inp.f_pb, inp.f_falpha, inp.y_alpha, inp.c_a)
    n_s = lower_limit_main_range(inp.ft_ka_b)

    def main() -> float:
        return c["C_v1"] * b_p + c["C_v2"] * b_f + c["C_v4"] * b_k + 1.0

    def super_() -> float:
        return c["C_v5"] * b_p + c["C_v6"] * b_f + c["C_v7"]

    if n_ratio <= n_s:
        return n_ratio * (c["C_v1"] * b_p + c["C_v2"] * b_f + c["C_v3"] * b_k) + 1.0
    if n_ratio <= 1.15:
        return main()
    if n_ratio < 1.5:
        k115, k15 = main(), super_()
        return k15 + (k115 - k15) * (1.5 - n_ratio) / 0.35
    return super_()
