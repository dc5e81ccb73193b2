"""An independent solver of the classic mesh: the locomotive pair's two masses coupled by tooth
pairs that touch only on the path of contact A..E (no corner contact), each with the same
constant single-pair stiffness c' b, linear tip relief on both gears, stiffness-proportional
damping and no pulling (docs/MODEL.md, "Mesh" and "Dynamics").

It shares nothing with GearMesh but the parameter values: the geometry comes from the closed
forms of ISO 21771 for standard spur gears (x = 0), the contact function is the exact
piecewise-linear sum of the two reliefs, the engagement stiffness c̃_γ, the nominal travel
error and the static start are integrals and bisections of that function, and the
integration is scipy's DOP853 at rtol = 1e-10 with every switch a terminal event of
solve_ivp: a pair's compression, its entry at A and its exit at E, and each pushing pair's
force P + D.
"""

import math

import numpy as np
from segments import bisect_up, integrate


class ClassicMesh:
    """The classic mesh of a standard spur pair (SI units)."""

    def __init__(self, z1, z2, m_n, alpha_n, b, c_prime, c_a1, c_a2, j1, j2, zeta):
        self.z1, self.z2, self.b = z1, z2, b
        r1, r2 = z1 * m_n / 2, z2 * m_n / 2
        self.rb1, self.rb2 = r1 * math.cos(alpha_n), r2 * math.cos(alpha_n)
        ra1, ra2 = r1 + m_n, r2 + m_n
        t1t2 = (r1 + r2) * math.sin(alpha_n)
        t1a = t1t2 - math.sqrt(ra2 ** 2 - self.rb2 ** 2)
        t1e = math.sqrt(ra1 ** 2 - self.rb1 ** 2)
        self.g_alpha = t1e - t1a
        self.g_c = r1 * math.sin(alpha_n) - t1a  # the pitch point, from A
        self.p_b = math.pi * m_n * math.cos(alpha_n)
        # Long relief: the pinion's from its single contact point D (g = p_b) to E, the
        # wheel's from B (g = g_α − p_b) to A; linear.
        self.c_a1, self.c_a2 = c_a1, c_a2
        self.len1 = self.g_alpha - self.p_b
        self.k = c_prime * b
        self.j1, self.j2 = j1, j2
        self.m_red = j1 * j2 / (j1 * self.rb2 ** 2 + j2 * self.rb1 ** 2)
        self.zeta = zeta
        self.damp = None  # 2 ζ / ω_s, set by `nominal`

    # --- the contact function and its integrals ------------------------------------------
    def delta(self, g):
        """δ(g) (m) and dδ/dg on A..E."""
        d, dd = 0.0, 0.0
        if g > self.p_b:
            d += self.c_a1 * (g - self.p_b) / self.len1
            dd += self.c_a1 / self.len1
        if g < self.g_alpha - self.p_b:
            d += self.c_a2 * (self.g_alpha - self.p_b - g) / self.len1
            dd -= self.c_a2 / self.len1
        return d, dd

    def _segments(self):
        """The linear pieces of δ on A..E as (g0, g1)."""
        pts = sorted({0.0, self.g_alpha, self.p_b, self.g_alpha - self.p_b})
        return [(a, c) for a, c in zip(pts, pts[1:]) if 0.0 <= a < c <= self.g_alpha]

    def _integrals(self, ds):
        """∫ max(0, Δσ − δ) dg and the length where δ < Δσ over A..E (exact: δ is linear on
        each piece)."""
        area, length = 0.0, 0.0
        for a, c in self._segments():
            da, dc = ds - self.delta(a)[0], ds - self.delta(c)[0]
            if da <= 0 and dc <= 0:
                continue
            if da >= 0 and dc >= 0:
                area += 0.5 * (da + dc) * (c - a)
                length += c - a
            else:
                x = a + (c - a) * da / (da - dc)  # the crossing
                lo, hi, w = (a, x, da) if da > 0 else (x, c, dc)
                area += 0.5 * w * (hi - lo)
                length += hi - lo
        return area, length

    def nominal(self, force):
        """Δσ whose mean force over a mesh period is `force` (N); sets ω_s (rad/s) from
        c̃_γ there and the damping 2ζ/ω_s; returns (Δσ, c̃_γ in N/m², ω_s)."""
        lo, hi = 0.0, 1e-6
        while self.k * self._integrals(hi)[0] / self.p_b < force:
            lo, hi = hi, 2 * hi
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if mid <= lo or mid >= hi:
                break
            lo, hi = (mid, hi) if self.k * self._integrals(mid)[0] / self.p_b < force else (lo, mid)
        ds = 0.5 * (lo + hi)
        c_gamma = self.k * self._integrals(ds)[1] / (self.p_b * self.b)
        omega_s = math.sqrt(c_gamma * self.b / self.m_red)
        self.damp = 2 * self.zeta / omega_s
        return ds, c_gamma, omega_s

    # --- pairs ---------------------------------------------------------------------------
    def g_of(self, j, phi1):
        return self.g_c + self.rb1 * phi1 - j * self.p_b

    def candidates(self, phi_lo, phi_hi):
        u_lo, u_hi = self.g_of(0, phi_lo), self.g_of(0, phi_hi)
        return list(range(math.floor((u_lo - self.g_alpha) / self.p_b), math.ceil(u_hi / self.p_b) + 1))

    def pair(self, j, y):
        """Compression w (m), elastic and damping force (N), and whether g is on A..E."""
        phi1, w1, ds, v = y
        g = self.g_of(j, phi1)
        d, dd = self.delta(min(max(g, 0.0), self.g_alpha))
        w = ds - d
        w_dot = v - dd * self.rb1 * w1
        return w, self.k * w, self.damp * self.k * w_dot, 0.0 <= g <= self.g_alpha

    def pushing(self, y, pairs):
        out = []
        for j in pairs:
            w, p, d, inside = self.pair(j, y)
            out.append(inside and w > 0 and p + d > 0)
        return out

    def force(self, y, pairs, on):
        return sum(p + d for j, o in zip(pairs, on) if o for _, p, d, _ in [self.pair(j, y)])

    def actual_force(self, y):
        pairs = self.candidates(y[0], y[0])
        return self.force(y, pairs, self.pushing(y, pairs))

    def static_dsigma(self, phi1, force):
        pairs = self.candidates(phi1, phi1)

        def total(ds):
            return sum(self.k * w for j in pairs for w, _, _, inside in [self.pair(j, (phi1, 0.0, ds, 0.0))]
                       if inside and w > 0)

        return bisect_up(total, force)


def simulate(m, y0, t1, t2, t_grid, omega_s, rtol=1e-10, seg=2e-4):
    """Integrates from t = 0 with constant torques; returns the states on t_grid and the
    number of switching events (segments.integrate, events on every candidate pair's
    compression, its entry at A and exit at E, and the force of each touching pair)."""
    d = 1e-14
    atol = np.array([d / m.rb1, d * omega_s / m.rb1, d, d * omega_s])

    def segment(y):
        margin = abs(y[1]) * seg * 2 + 1e-6
        pairs = m.candidates(y[0] - margin, y[0] + margin)
        on = m.pushing(y, pairs)

        def rhs(_t, yy):
            f = m.force(yy, pairs, on)
            a1 = (t1 - m.rb1 * f) / m.j1
            a2 = (m.rb2 * f - t2) / m.j2
            return [yy[1], a1, yy[3], m.rb1 * a1 - m.rb2 * a2]

        events = []
        for j in pairs:
            events.append(lambda _t, yy, j=j: m.pair(j, yy)[0])
            events.append(lambda _t, yy, j=j: m.g_of(j, yy[0]))
            events.append(lambda _t, yy, j=j: m.g_alpha - m.g_of(j, yy[0]))
            w, _, _, inside = m.pair(j, y)
            if inside and w > 0:  # pushing or clipped: P + D changes sign at a switch
                events.append(lambda _t, yy, j=j: sum(m.pair(j, yy)[1:3]))
        return rhs, events

    return integrate(segment, y0, t_grid, atol, rtol, seg)
