"""The energy ledger of a coupled run and small readings of its result (docs/COUPLING.md)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..config import RPM
from ..defaults import GEARMESH

__all__ = ["energy_balance", "mean_over", "pinion_rpm"]


def energy_balance(r: Mapping[str, np.ndarray], gm_params: Mapping[str, float]) -> dict[str, np.ndarray]:
    """The energy ledger of a coupled run (J, arrays over the recorded times): the motor's
    work E_motor against where it went --

    - kinetic energy: LocoDrive's E_kin (motor, wheelset, train share) and the gears'
      ½J1 w1² + ½J2 w2²;
    - strain energy of the shafts (LocoDrive's E_strain);
    - dissipation in the shaft dampers (E_damp) and by creep (E_creep); work against the
      running resistance (E_resist);
    - the mesh: strain and damping energy, E_mesh = W_gm − Δ(½J1 w1² + ½J2 w2²) from the
      port work on GearMesh as it received it (`master.W_gm`).

    `residual` = E_motor − all of these: the energy the coupling created or lost, i.e. the
    difference between the port work LocoDrive did and the port work GearMesh received.
    Needs ld.E_* , gm.w1, gm.w2 among the outputs; J1, J2 from gm_params, else GearMesh's
    defaults (`gearmesh.defaults`, 12.10 and 27.39 kg·m²)."""
    j1, j2 = float(gm_params.get("J1", GEARMESH["J1"])), float(gm_params.get("J2", GEARMESH["J2"]))
    ke_g = 0.5 * j1 * r["gm.w1"] ** 2 + 0.5 * j2 * r["gm.w2"] ** 2
    e_mesh = r["master.W_gm"] - (ke_g - ke_g[0])
    parts = {"E_kin_ld": r["ld.E_kin"] - r["ld.E_kin"][0], "E_kin_gears": ke_g - ke_g[0],
             "E_strain": r["ld.E_strain"] - r["ld.E_strain"][0], "E_damp": r["ld.E_damp"] - r["ld.E_damp"][0],
             "E_creep": r["ld.E_creep"] - r["ld.E_creep"][0], "E_resist": r["ld.E_resist"] - r["ld.E_resist"][0],
             "E_mesh": e_mesh}
    e_motor = r["ld.E_motor"] - r["ld.E_motor"][0]
    total = sum(parts.values())
    assert isinstance(total, np.ndarray)
    return {"E_motor": e_motor, **parts, "residual": e_motor - total}


def mean_over(r: Mapping[str, np.ndarray], key: str, t0: float, t1: float | None = None) -> float:
    """Mean of a recorded quantity over t0 ≤ t ≤ t1 (end of the run by default)."""
    t = r["time"]
    sel = (t >= t0) & (t <= (t[-1] if t1 is None else t1))
    return float(np.mean(r[key][sel]))


def pinion_rpm(r: Mapping[str, np.ndarray]) -> np.ndarray:
    """Pinion speed of a run, rpm."""
    return r["gm.w1"] / RPM
