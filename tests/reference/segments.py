"""What the two reference solvers share: the driver that integrates a piecewise-smooth system
segment by segment with scipy's DOP853, each segment in a fixed contact mode that ends at the
first terminal event, and the statistics of a recorded steady state. The physics — the
contact function, the forces and the events — is each solver's own."""

import argparse
import json
import math
import time

import numpy as np
from scipy.integrate import solve_ivp

from gearmesh.metrics import response_period


def integrate(segment, y0, t_grid, atol, rtol=1e-10, seg=2e-4):
    """Integrates from t = 0 to t_grid[-1] and returns the states on t_grid (ascending) and
    the number of switching events. `segment(y)` gives, for the state at a segment's start,
    the right-hand side rhs(t, y) of its frozen mode and its terminal event functions."""
    t, y = 0.0, np.asarray(y0, float)
    out = np.full((len(t_grid), 4), np.nan)
    k = 0
    while k < len(t_grid) and t_grid[k] <= t:
        out[k] = y
        k += 1
    n_events = 0
    while t < t_grid[-1]:
        rhs, events = segment(y)
        for ev in events:
            ev.terminal = True
        sol = solve_ivp(rhs, (t, min(t + seg, t_grid[-1])), y, method="DOP853", rtol=rtol,
                        atol=atol, events=events, dense_output=True)
        t_stop = sol.t[-1]
        while k < len(t_grid) and t_grid[k] <= t_stop:
            out[k] = sol.sol(t_grid[k])
            k += 1
        t, y = t_stop, sol.y[:, -1]
        if sol.status == 1:
            # Past the switching point by 1e-10 s (an Euler step, error ~1e-20), so the new
            # mode is read off a state on the far side and no event sits at the start.
            n_events += 1
            y = y + 1e-10 * np.asarray(rhs(t, y))
            t += 1e-10
    return out, n_events


def steady_metrics(forces, states, f_nom, samples_per_period):
    """V_Σ,max and mean F over the recorded grid (all but the last sample make whole mesh
    periods), peak-to-peak Δσ, the response period in mesh periods, the separated fraction
    and the smallest force (negative: back-flank impacts)."""
    forces = np.asarray(forces)
    ds = states[:, 2]
    return {
        "v_sigma_max": float(np.max(forces / f_nom)),
        "mean_force": float(np.mean(forces[:-1])),
        "dsigma_pp": float(np.ptp(ds)),
        "period": response_period(ds, samples_per_period),
        "separated_fraction": float(np.mean(forces == 0.0)),
        "min_force": float(np.min(forces)),
    }


def update_cases(path, cases, run, only, about):
    """Runs `run(*case)` for every case (or only the one named `only`) and writes the results
    to the JSON file at `path` with the `about` line, keeping the stored results of the cases
    not run, in the order of `cases` (each a tuple whose first element is its name)."""
    old = {c["name"]: c for c in json.loads(path.read_text())["cases"]} if path.exists() else {}
    for case in cases:
        if only and case[0] != only:
            continue
        old[case[0]] = run(*case)
    path.write_text(json.dumps({"about": about, "cases": [old[c[0]] for c in cases if c[0] in old]},
                               indent=1))


def bisect_up(total, target):
    """The x ≥ 0 at which the non-decreasing function total(x) reaches target, by doubling
    from 1e-6 and bisection to round-off (the static Δσ under a force, in m)."""
    lo, hi = 0.0, 1e-6
    while total(hi) < target:
        lo, hi = hi, 2 * hi
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        lo, hi = (mid, hi) if total(mid) < target else (lo, mid)
    return 0.5 * (lo + hi)


def steady_run(mesh, simulate, w1, z1, force, omega_s, n_settle, n_rec, m):
    """A steady state of `mesh` with balanced torques for `force` (N) at pinion speed w1
    (rad/s) from the static equilibrium at φ1 = 0: settled n_settle mesh periods, recorded
    n_rec at m samples each. Returns the fields of a stored case (without name and
    parameters) and prints a line."""
    ds0 = mesh.static_dsigma(0.0, force)
    t_m = 2 * math.pi / (z1 * w1)
    t_grid = (n_settle * m + np.arange(n_rec * m + 1)) * (t_m / m)
    t0 = time.time()
    states, n_events = simulate(mesh, [0.0, w1, ds0, 0.0], force * mesh.rb1, force * mesh.rb2,
                                t_grid, omega_s)
    res = steady_metrics([mesh.actual_force(s) for s in states], states, force, m)
    print(f"{w1 * 30 / math.pi:.2f} rpm (N = {z1 * w1 / omega_s:.3f}), {n_events} events, "
          f"{time.time() - t0:.0f} s: {res}", flush=True)
    return {"rpm": w1 * 30 / math.pi, "N": z1 * w1 / omega_s, "omega_s": omega_s,
            "dsigma_start": ds0, "mesh_period_s": t_m, "n_settle": n_settle,
            "samples_per_period": m, "n_rec": n_rec, "events": n_events, "results": res}


def main(doc, path, cases, run, about):
    """The command line of a make script: `--only NAME` runs one case and merges it into the
    JSON at `path` (`update_cases`), no argument runs them all."""
    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", default=None, help=f"run one case (and merge it into {path.name})")
    update_cases(path, cases, run, ap.parse_args().only, about)
