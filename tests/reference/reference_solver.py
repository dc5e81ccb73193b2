"""An independent reference solver of the GearMesh dynamics (docs/MODEL.md, "Mesh" and "Dynamics") in numpy/scipy.

It shares nothing with the Rust integrator but the mesh tables that `gearmesh static --csv`
writes (mesh.json: the contact function and the pair law on their nodes, the kinematics of
both flanks). Its own parts: table interpolation (scipy's PCHIP for the contact function,
scipy's not-a-knot CubicSpline for the stiffness tables, the interpolants the model documents
for them in docs/NUMERICS.md), the force assembly over
drive and coast pairs with damping and clipping, the non-linear pair law solved by its own
vectorized Newton iteration, the static equilibrium, and the integration by scipy's DOP853
at rtol = 1e-10 with contact events located by solve_ivp (each segment in a fixed contact
mode; a terminal event on every compression w_j and every pushing pair's force P_j + D_j).
"""

import json
import math

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator
from segments import bisect_up, integrate


class Table:
    """PCHIP interpolation (scipy's coefficients) on the table's uniform grid, or with
    `spline` the not-a-knot cubic spline, clamped at the ends; evaluated with plain floats,
    which is what the integrator calls most."""

    def __init__(self, d, spline=False):
        self.lo, self.hi = d["g_lo"], d["g_hi"]
        n = len(d["values"])
        x = np.linspace(self.lo, self.hi, n)
        v = np.asarray(d["values"])
        if spline and n >= 4:
            self.p = CubicSpline(x, v, bc_type="not-a-knot", extrapolate=True)
        else:
            self.p = PchipInterpolator(x, v, extrapolate=True)
        self.h = (self.hi - self.lo) / (n - 1)
        self.n = n
        self.c = [list(map(float, col)) for col in self.p.c.T]  # per cell: c3, c2, c1, c0

    def eval(self, g):
        """Value and slope at g (clamped into the window)."""
        g = min(max(g, self.lo), self.hi)
        i = min(int((g - self.lo) / self.h), self.n - 2)
        dx = g - (self.lo + i * self.h)
        a, b, c, d = self.c[i]
        return ((a * dx + b) * dx + c) * dx + d, (3 * a * dx + 2 * b) * dx + c


class Mesh:
    def __init__(self, tables, zeta, omega_s):
        t = tables
        self.t = t
        self.rb1, self.rb2, self.pb, self.gc = t["r_b1"], t["r_b2"], t["p_b"], t["g_c"]
        self.coast0 = t["coast_offset"]
        self.b, self.j1, self.j2 = t["b"], t["J1"], t["J2"]
        self.jbn = t["j_bn"] if t["j_bn"] is not None else 0.0
        self.coast = t["j_bn"] is not None
        self.delta = Table(t["contact_function"])
        self.lo, self.hi = self.delta.lo, self.delta.hi
        law = t["law"]
        self.kind = law["kind"]
        if self.kind == "linear":
            self.c = Table(law["c"], spline=True)
        else:
            self.qt, self.ha = Table(law["qt"], spline=True), Table(law["hertz_a"], spline=True)
            self.k, self.factor = law["k"], law["factor"]
        self.damp = 2.0 * zeta / omega_s
        self.constant_damping = t["damping_constant"]
        self.kpair = t["K_pair"]

    # --- pair law -------------------------------------------------------------------
    def law(self, g, w):
        """Elastic force (N) and tangent stiffness (N/m) of one pair, compression w > 0."""
        if self.kind == "linear":
            k = self.c.eval(g)[0] * self.b
            return k * w, k
        q, a, kk = self.qt.eval(g)[0], self.ha.eval(g)[0], self.k
        target = w * self.factor
        # w f = p q + (p/π)(A − k ln p): increasing, concave; Newton from below converges.
        p = target / max(q + (a - kk * math.log(1e8)) / math.pi, q)
        for _ in range(80):
            lp = math.log(p)
            fval = p * q + p / math.pi * (a - kk * lp) - target
            dval = q + (a - kk - kk * lp) / math.pi
            new = p - fval / dval
            if new <= 0:
                new = 0.5 * p
            if abs(new - p) <= 1e-15 * p:
                p = new
                break
            p = new
        dval = q + (a - kk - kk * math.log(p)) / math.pi
        return p * self.b, self.b * self.factor / dval

    # --- pairs ----------------------------------------------------------------------
    def candidates(self, phi1_lo, phi1_hi):
        """(flank, j) of all pairs that may be inside the window for φ1 in the range."""
        out = []
        u_lo, u_hi = self.gc + self.rb1 * phi1_lo, self.gc + self.rb1 * phi1_hi
        for j in range(math.floor((u_lo - self.hi) / self.pb), math.ceil((u_hi - self.lo) / self.pb) + 1):
            out.append((0, j))
        if self.coast:
            v_lo, v_hi = self.coast0 - self.rb1 * phi1_hi, self.coast0 - self.rb1 * phi1_lo
            for j in range(math.floor((self.lo - v_hi) / self.pb), math.ceil((self.hi - v_lo) / self.pb) + 1):
                out.append((1, j))
        return out

    def g_of(self, flank, j, phi1):
        if flank == 0:
            return self.gc + self.rb1 * phi1 - j * self.pb
        return self.coast0 + j * self.pb - self.rb1 * phi1

    def pair(self, flank, j, y):
        """Compression (m), elastic and damping force (N) and in-window flag of one pair."""
        phi1, w1, ds, v = y
        if flank == 0:
            g = self.gc + self.rb1 * phi1 - j * self.pb
        else:
            g = self.coast0 + j * self.pb - self.rb1 * phi1
        inside = self.lo <= g <= self.hi
        d, dd = self.delta.eval(g)
        if flank == 0:
            w, wdot = ds - d, v - dd * self.rb1 * w1
        else:
            w, wdot = -ds - self.jbn - d, -v + dd * self.rb1 * w1
        if w > 0:
            pel, k = self.law(g, w)
        else:
            # Smooth continuation below w = 0 (a frozen contact branch), stiffness at 0+.
            _, k = self.law(g, 1e-15)
            pel = k * w
        damp = (self.kpair if self.constant_damping else self.damp * k) * wdot
        return w, pel, damp, inside

    def mode(self, y, pairs):
        """Whether each pair pushes (touches inside the window with P + D > 0)."""
        out = []
        for fl, j in pairs:
            w, pel, damp, inside = self.pair(fl, j, y)
            out.append(inside and w > 0 and pel + damp > 0)
        return out

    def force(self, y, pairs, pushing):
        """F_N with a frozen mode (coast negative)."""
        f = 0.0
        for (fl, j), on in zip(pairs, pushing):
            if on:
                _, pel, damp, _ = self.pair(fl, j, y)
                f += pel + damp if fl == 0 else -(pel + damp)
        return f

    def actual_force(self, y):
        pairs = self.candidates(y[0], y[0])
        return self.force(y, pairs, self.mode(y, pairs))

    # --- static equilibrium -----------------------------------------------------------
    def static_dsigma(self, phi1, force):
        pairs = [p for p in self.candidates(phi1, phi1) if p[0] == 0]

        def total(ds):
            f = 0.0
            for fl, j in pairs:
                w, pel, _, inside = self.pair(fl, j, (phi1, 0.0, ds, 0.0))
                if inside and w > 0:
                    f += pel
            return f

        return bisect_up(total, force)


def rhs_factory(m, pairs, pushing, t1, t2):
    def rhs(t, y):
        f = m.force(y, pairs, pushing)
        a1 = (t1 - m.rb1 * f) / m.j1
        a2 = (m.rb2 * f - t2) / m.j2
        return [y[1], a1, y[3], m.rb1 * a1 - m.rb2 * a2]
    return rhs


def simulate(m, y0, t1, t2, t_grid, omega_s, rtol=1e-10, seg=2e-4):
    """Integrates from t = 0 with constant torques and returns the states at the times of
    t_grid (ascending) and the number of contact events (segments.integrate; a terminal
    event on every pair's compression and every pushing pair's force)."""
    cf = m.t["contact_function"]["values"]
    assert min(cf[0], cf[-1]) > 1e-4, "the reference assumes corner contact (δ large at the window ends)"
    d = 1e-14  # m: absolute tolerance on Δσ
    atol = np.array([d / m.rb1, d * omega_s / m.rb1, d, d * omega_s])

    def segment(y):
        margin = abs(y[1]) * seg * 2 + 1e-6
        pairs = m.candidates(y[0] - margin, y[0] + margin)
        pushing = m.mode(y, pairs)
        events = [lambda tt, yy, p=p: m.pair(p[0], p[1], yy)[0] for p in pairs]
        events += [lambda tt, yy, p=p: sum(m.pair(p[0], p[1], yy)[1:3])
                   for p, on in zip(pairs, pushing) if on]
        return rhs_factory(m, pairs, pushing, t1, t2), events

    return integrate(segment, y0, t_grid, atol, rtol, seg)


def load_tables(path):
    with open(path) as f:
        return json.load(f)
