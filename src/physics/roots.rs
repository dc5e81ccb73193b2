//! Bracketing root finder shared by the static analyses, the contact analysis and the event
//! location: regula falsi with the Illinois modification (superlinear, and the bracket is
//! kept, so a sign change is never lost), ending in bisection if it stalls; and the roots of
//! a quadratic in the cancellation-free form, for the interior extremes of a cubic.

/// A bracket of a sign change of f: f(a) = fa and f(b) = fb of opposite signs, neither zero
/// (a may lie on either side of b).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bracket {
    /// One end.
    pub a: f64,
    /// f(a).
    pub fa: f64,
    /// The other end.
    pub b: f64,
    /// f(b).
    pub fb: f64,
}

impl Bracket {
    /// Narrows the bracket until b − a ≤ width (or f is exactly zero at a point, returned as
    /// a zero-width bracket). Returns the final (a, b): f(a) has the sign of fa, f(b) that of
    /// fb. At most `max_evals` evaluations of f by regula falsi, then bisection.
    pub fn illinois(self, f: impl Fn(f64) -> f64, width: f64, max_evals: usize) -> (f64, f64) {
        self.regula_falsi(f, width, max_evals, false)
    }

    /// As `illinois`, for a root that is only needed from the side of b: it also ends when a
    /// new point x lands on b's side within `width` of the root by the bracket's secant slope
    /// (|f(x)| ≤ |f(b) − f(a)| / |b − a| · width), returning (a, x). The bracket may then be
    /// wider than `width`; b is within `width` after the root to first order.
    pub fn illinois_after(
        self,
        f: impl Fn(f64) -> f64,
        width: f64,
        max_evals: usize,
    ) -> (f64, f64) {
        self.regula_falsi(f, width, max_evals, true)
    }

    /// The Illinois step: x with value fx replaces the end on its side (a's when `on_a`);
    /// when the same end is replaced twice in a row, the other end's value is halved.
    /// `side` remembers the end replaced last (−1 a, 1 b, 0 none yet).
    #[inline]
    pub fn replace(&mut self, x: f64, fx: f64, on_a: bool, side: &mut i8) {
        if on_a {
            self.a = x;
            self.fa = fx;
            if *side == -1 {
                self.fb *= 0.5;
            }
            *side = -1;
        } else {
            self.b = x;
            self.fb = fx;
            if *side == 1 {
                self.fa *= 0.5;
            }
            *side = 1;
        }
    }

    fn regula_falsi(
        mut self,
        f: impl Fn(f64) -> f64,
        width: f64,
        max_evals: usize,
        after: bool,
    ) -> (f64, f64) {
        let sa = self.fa > 0.0;
        let mut side = 0i8;
        let mut evals = 0;
        while (self.b - self.a).abs() > width {
            let Bracket { a, fa, b, fb } = self;
            let secant = evals < max_evals;
            let x = if secant {
                let x = (a * fb - b * fa) / (fb - fa);
                if x > a.min(b) && x < a.max(b) {
                    x
                } else {
                    0.5 * (a + b)
                }
            } else {
                0.5 * (a + b)
            };
            if x == a || x == b {
                break;
            }
            let fx = f(x);
            evals += 1;
            if fx == 0.0 {
                return (x, x);
            }
            if after && (fx > 0.0) != sa && fx.abs() * (b - a).abs() <= (fb - fa).abs() * width {
                return (a, x);
            }
            self.replace(x, fx, (fx > 0.0) == sa, &mut side);
        }
        (self.a, self.b)
    }
}

/// The real roots of a t² + b t + c (NaN where there is none): with `linear` (the caller's
/// judgement that a is negligible) the root of b t + c; otherwise, without cancellation,
/// q/a and c/q with q = −(b + sign(b) √(b² − 4ac))/2.
#[inline]
pub fn quadratic_roots(a: f64, b: f64, c: f64, linear: bool) -> [f64; 2] {
    if linear {
        return [if b != 0.0 { -c / b } else { f64::NAN }, f64::NAN];
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return [f64::NAN; 2];
    }
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    [q / a, if q != 0.0 { c / q } else { f64::NAN }]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The one-sided variant ends on b's side within the width of the root, in fewer
    /// evaluations than the two-sided bracket needs.
    #[test]
    fn the_one_sided_root_lies_just_after_the_root() {
        use std::cell::Cell;
        let (n1, n2) = (Cell::new(0), Cell::new(0));
        let r = 2f64.cbrt();
        let f = |x: f64| 2.0 - x * x * x;
        let bracket = Bracket {
            a: 0.0,
            fa: 2.0,
            b: 2.0,
            fb: -6.0,
        };
        let (a, b) = bracket.illinois_after(
            |x| {
                n1.set(n1.get() + 1);
                f(x)
            },
            1e-12,
            100,
        );
        assert!(a < r && b >= r && b - r <= 1e-12, "{a} {b}");
        let _ = bracket.illinois(
            |x| {
                n2.set(n2.get() + 1);
                f(x)
            },
            1e-12,
            100,
        );
        assert!(n1.get() <= n2.get(), "{} vs {}", n1.get(), n2.get());
    }

    #[test]
    fn finds_roots_to_the_width_with_few_evaluations() {
        use std::cell::Cell;
        let n = Cell::new(0);
        let f = |x: f64| {
            n.set(n.get() + 1);
            x * x * x - 2.0
        };
        let bracket = |a, fa, b, fb| Bracket { a, fa, b, fb };
        let (a, b) = bracket(0.0, -2.0, 2.0, 6.0).illinois(f, 1e-15, 100);
        let r = 2f64.cbrt();
        assert!(
            a <= r + 1e-15 && b >= r - 1e-15 && (b - a).abs() <= 1e-15,
            "{a} {b}"
        );
        assert!(n.get() < 20, "{} evaluations", n.get());
        // Decreasing function, bracket given the other way round.
        let (a, b) = bracket(0.0, 1.0, 3.0, -2.0).illinois(|x| 1.0 - x, 1e-12, 100);
        assert!((a - 1.0).abs() <= 1e-12 && (b - 1.0).abs() <= 1e-12);
        // A step function: the secant stalls, bisection finishes.
        let (a, b) =
            bracket(0.0, -1.0, 1.0, 1.0).illinois(|x| if x < 0.3 { -1.0 } else { 1.0 }, 1e-9, 5);
        assert!(a < 0.3 && b >= 0.3 && b - a <= 1e-9);
    }
}
