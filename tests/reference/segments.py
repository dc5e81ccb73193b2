"""What the two reference solvers share: the driver that integrates a piecewise-smooth system
segment by segment with scipy's DOP853, each segment in a fixed contact mode that ends at the
first terminal event, and the statistics of a recorded steady state. The physics — the
contact function, the forces and the events — is each solver's own."""

import json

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
