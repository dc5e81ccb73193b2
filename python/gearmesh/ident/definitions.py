"""What the identification searches and against what: the paper's statements (`PAPER`),
the measurement settings, the inputs it varies and how one combination of them becomes FMU
parameters (`to_params`), the screening grid and the refinement axes (docs/IDENTIFICATION.md)."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from typing import Any

from ..config import ParamValue
from ..defaults import GEARMESH

LOAD = 50.0  #: N/mm, the paper's low load of Fig. 12 and Table 1
SAMPLES = 100  #: samples per mesh period
RECORD = 12  #: mesh periods recorded
SETTLE_MIN = 0.1  #: s
SETTLE_MAX = 0.4  #: s
NO_BACK_FLANKS = 10e-3  #: j_bn at or above 0.01 m switches the back flanks off

#: What the paper states (Table 1: realised stiffness c̃'_γ in N/(mm·µm) at n1 in rpm; the
#: periods of its Fig. 12 text in mesh cycles, -1 = "periodic", any period; the optimum loads
#: of its Fig. 11 text in N/mm). WBHKp: the paper says only "similar response vibrations are
#: found", so its period targets are the WBlin ones at the nearest speed and weigh half.
PAPER: dict[str, dict[str, Any]] = {
    "WBlin": {"table1": {180: 11.54, 320: 8.84, 600: 5.05, 900: 8.84, 1200: 11.7},
              "periods": {180: 3, 320: 2, 600: 1, 900: -1, 1200: -1}, "period_weight": 1.0,
              "optimum": 700.0, "speeds": [180, 320, 600, 900, 1200]},
    "WBHKp": {"table1": {180: 8.24, 310: 5.87, 900: 4.19, 1100: 7.17},
              "periods": {180: 3, 310: 2, 600: 1, 900: -1, 1100: -1, 1200: -1}, "period_weight": 0.5,
              "optimum": 500.0, "speeds": [180, 310, 600, 900, 1100, 1200]},
}
#: Table 1 within this relative error counts as reproduced (the issue's criterion).
TABLE1_TOL = 0.15
#: WBHKp optimum within this many N/mm of the paper's counts as reproduced.
OPTIMUM_TOL = 100.0
#: Loads of the optimum search (N/mm) and its run-ups.
OPT_LOADS = [300, 400, 500, 600, 700, 850, 1000]
RUNUP = {"n_from": 100.0, "n_to": 1600.0, "seconds": 3.0, "bins": 150}

#: Rim and web of the wheel (WBHKp's C_R): solid; the assumed built-up wheel of
#: docs/PRESETS.md (web 75 mm, rim 36 mm: C_R = 0.92); the thinnest ISO 6336-1 allows
#: (web 0.2 b = 30 mm, rim 1 m_n = 12 mm: C_R = 0.74).
RIMS: dict[str, dict[str, float]] = {"solid": {"b_s": 0.0, "s_R": 0.0},
                                     "web75-rim36": {"b_s": 0.075, "s_R": 0.036},
                                     "web30-rim12": {"b_s": 0.030, "s_R": 0.012}}


#: The assumed parameter sets of docs/VALIDATION.md (presets locomotive, locomotive-wbhkp).
ASSUMED: dict[str, dict[str, Any]] = {
    "WBlin": {"model": "WBlin", "C_a_um": 50, "start": "long", "zeta": 0.05},
    "WBHKp": {"model": "WBHKp", "C_a_um": 50, "start": "long", "zeta": 0.05, "rim": "web75-rim36"},
}


def relief_diameters(c_a_frac: float) -> tuple[float, float]:
    """Start diameters (m) of a relief over `c_a_frac` of the long relief's length (from the
    single contact point to the tip) for the locomotive pair (z 53/65, m_n 12 mm, 20°, x = 0,
    standard centre distance; GearMesh's defaults, `gearmesh.defaults`): roll lengths
    ρ = √(r² − r_b²) measured from the tip."""
    m, alpha, z1, z2 = GEARMESH["m_n"], GEARMESH["alpha_n"], GEARMESH["z1"], GEARMESH["z2"]
    rb1, rb2 = z1 * m / 2 * math.cos(alpha), z2 * m / 2 * math.cos(alpha)
    ra1, ra2 = z1 * m / 2 + m, z2 * m / 2 + m
    a = (z1 + z2) * m / 2
    rho1, rho2 = math.sqrt(ra1 ** 2 - rb1 ** 2), math.sqrt(ra2 ** 2 - rb2 ** 2)
    g_alpha = rho1 + rho2 - a * math.sin(alpha)
    p_b = math.pi * m * math.cos(alpha)
    length = c_a_frac * (g_alpha - p_b)
    return 2 * math.hypot(rb1, rho1 - length), 2 * math.hypot(rb2, rho2 - length)


#: The relief starts screened: the FMU's long (at the single contact point) and short (half
#: of the double contact zone) and, as "diameter", a start diameter giving 3/4 of the long
#: relief's length (d_Ca1 = 643.5 mm, d_Ca2 = 787.9 mm).
D_CA = relief_diameters(0.75)


def to_params(inp: Mapping[str, Any]) -> dict[str, ParamValue]:
    """One combination of the study's inputs (model, C_a_um, start, zeta, damping, j_bn_mm,
    rim, C_M; frac: the relief length of start "diameter" as a fraction of the long one,
    default 0.75) as FMU parameters (SI). j_bn_mm None = no back flanks; damping "constant" uses
    the K_pair that gives the same damping as ζ at the largest single-pair stiffness
    (K_pair = 2 ζ c_single_max b / ω_s, filled in by `measure_steady` from the FMU)."""
    p: dict[str, ParamValue] = {"stiffness_model": "wb_linear" if inp["model"] == "WBlin" else "wb_nonlinear",
                                "C_a1": inp["C_a_um"] * 1e-6, "C_a2": inp["C_a_um"] * 1e-6,
                                "zeta": float(inp["zeta"])}
    start = inp.get("start", "long")
    p["relief_start1"] = p["relief_start2"] = start
    if start == "diameter":
        p["d_Ca1"], p["d_Ca2"] = relief_diameters(float(inp.get("frac", 0.75)))
    j = inp.get("j_bn_mm", 0.4)
    p["j_bn"] = NO_BACK_FLANKS if j is None else j * 1e-3
    if inp["model"] == "WBHKp":
        p.update(RIMS[inp.get("rim", "web75-rim36")])
    if inp.get("damping", "proportional") == "constant":
        p["damping_model"] = "constant"
    if "C_M" in inp:
        p["C_M"] = float(inp["C_M"])
    return p


def label(inp: Mapping[str, Any]) -> str:
    """A readable one-line label of a combination."""
    j = inp.get("j_bn_mm", 0.4)
    start = inp.get("start", "long")
    if start == "diameter":
        start = f"diameter ({inp.get('frac', 0.75):g} of long)"
    s = (f"{inp['model']} C_a {inp['C_a_um']:g} µm {start}, ζ {inp['zeta']:g} "
         f"{inp.get('damping', 'proportional')}, j_bn {'none' if j is None else f'{j:g} mm'}")
    if inp["model"] == "WBHKp":
        s += f", rim {inp.get('rim', 'web75-rim36')}"
    if "C_M" in inp:
        s += f", C_M {inp['C_M']:g}"
    return s


def screening_grid(quick: bool) -> list[dict[str, Any]]:
    """Stage 1: factorial over the main inputs (C_a, relief start, ζ; rim for WBHKp)."""
    if quick:
        return [{"model": "WBlin", "C_a_um": c, "start": "long", "zeta": 0.05} for c in (10, 30, 50)]
    out = []
    for c in (20, 30, 40, 50, 60, 70, 85, 100):
        for start in ("long", "short", "diameter"):
            for z in (0.01, 0.02, 0.05, 0.1):
                out.append({"model": "WBlin", "C_a_um": c, "start": start, "zeta": z})
                if z == 0.02:  # WBHKp costs 1.5 times more per case: three damping levels
                    continue
                for rim in RIMS:
                    out.append({"model": "WBHKp", "C_a_um": c, "start": start, "zeta": z, "rim": rim})
    return out


def refinement_around(best: Mapping[str, Any]) -> dict[str, list[dict[str, Any]]]:
    """Stage 2: one input at a time around a combination: {input: [combinations]}."""
    c0 = best["C_a_um"]
    axes: dict[str, list[Any]] = {
        "C_a_um": sorted({max(5, c0 + d) for d in (-10, -6, -4, -2, 0, 2, 4, 6, 10)} | {20, 50, 100}),
        "start": ["long", "short", "diameter"],
        "zeta": [0.01, 0.015, 0.02, 0.03, 0.05, 0.07, 0.1],
        "damping": ["proportional", "constant"],
        "j_bn_mm": [0.1, 0.2, 0.4, 1.0, None],
        "C_M": [0.6, 0.7, 0.8, 0.9, 1.0],
    }
    if best["model"] == "WBHKp":
        axes["rim"] = list(RIMS)
    if best.get("start", "long") == "diameter":
        axes["frac"] = [0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9]
    return {k: [{**best, k: v} for v in vals] for k, vals in axes.items()}


def steady_tasks(combos: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    return [{"kind": "steady", "inp": dict(c), "rpm": rpm} for c in combos for rpm in PAPER[c["model"]]["speeds"]]


def canonical(inp: Mapping[str, Any]) -> str:
    d = dict(inp)
    d.setdefault("start", "long")
    d.setdefault("damping", "proportional")
    d.setdefault("j_bn_mm", 0.4)
    if d.get("C_M") == 0.8:
        del d["C_M"]
    if d.get("frac") == 0.75:
        del d["frac"]
    if d["model"] == "WBHKp":
        d.setdefault("rim", "web75-rim36")
    return json.dumps(d, sort_keys=True)
