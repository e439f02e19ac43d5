//! Polishing a bracketed root to round-off of the absolute time.
//!
//! Owns the jet of a function at one instant ([`Jet`]), its cubic Taylor
//! model and the steps to the model's root, the bracket and the
//! safeguarded iteration [`polish_root`] (on the engine's hot path). Knows
//! functions of time only: nothing of heights, levels or the field.

use super::RootTolerance;

/// A function `g` and its first four derivatives at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Jet {
    pub(super) g: f64,
    pub(super) dg: f64,
    pub(super) ddg: f64,
    pub(super) dddg: f64,
    pub(super) ddddg: f64,
}

impl Jet {
    /// `g` and `g'` `d` later from their cubic Taylor models about this
    /// instant (errors of fourth order in `d`).
    #[inline]
    pub(super) fn model(&self, d: f64) -> (f64, f64) {
        let sixth = 1.0 / 6.0;
        let g = self.g + d * (self.dg + d * (0.5 * self.ddg + d * (self.dddg * sixth)));
        let dg = self.dg + d * (self.ddg + d * (0.5 * self.dddg + d * (self.ddddg * sixth)));
        (g, dg)
    }

    /// The step to the root of the cubic Taylor model nearest this instant
    /// by its series in Newton's step `n = -g / g'`:
    /// `n - c2 n^2 + (2 c2^2 - c3) n^3` with `c2 = g'' / 2g'` and
    /// `c3 = g''' / 6g'` (an error of fourth order in `n`), from one
    /// quotient: for the last steps of a polish, where `n` is tiny.
    #[inline]
    pub(super) fn series_step(&self) -> f64 {
        let inverse = 1.0 / self.dg;
        let n = -self.g * inverse;
        let c2 = 0.5 * self.ddg * inverse;
        let c3 = (self.dddg * (1.0 / 6.0)) * inverse;
        n + (n * n) * (n * (2.0 * c2 * c2 - c3) - c2)
    }

    /// The step to the root of the cubic Taylor model nearest this instant:
    /// Halley's step on `g`, refined by one Newton step on the model (an
    /// error of fourth order in the distance to the root).
    #[inline]
    pub(super) fn model_step(&self) -> f64 {
        let d = -halley_step(self.g, self.dg, self.ddg);
        let (g, dg) = self.model(d);
        let refined = d - g / dg;
        // A refinement is a small correction, or the model is not to be trusted.
        if (refined - d).abs() <= 0.5 * d.abs() {
            refined
        } else {
            d
        }
    }
}

/// One end of a root bracket: its time and, when it was sampled, `g` and
/// its derivatives there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct RootEnd {
    pub(super) t: f64,
    pub(super) jet: Option<Jet>,
}

/// How far from a sample the cubic Taylor model of `g` is as good as a
/// sample: while its remainder `|g''''| d^4 / 24` is negligible (that of
/// `g'` is smaller by the factor `w d`, for the motions here).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct TaylorReach {
    /// A bound on `|g''''|`.
    pub(super) fourth: f64,
    /// A negligible error in `g`.
    pub(super) negligible: f64,
}

impl TaylorReach {
    /// The model never stands in for a sample.
    pub(super) const NEVER: TaylorReach = TaylorReach {
        fourth: f64::INFINITY,
        negligible: 0.0,
    };

    /// True when the model's remainder `d` away is negligible.
    #[inline]
    pub(super) fn reaches(&self, d: f64) -> bool {
        let d2 = d * d;
        self.fourth * (d2 * d2) <= 24.0 * self.negligible
    }
}

/// The root found by [`polish_root`]: its time and `g'` there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct RootPoint {
    pub(super) t: f64,
    pub(super) dg: f64,
}

/// Halley's correction `x - x_next` at a point with `g`, `g'`, `g''`:
/// cubically convergent; Newton's where Halley's denominator is not safely
/// positive.
#[inline]
pub(super) fn halley_step(g: f64, dg: f64, ddg: f64) -> f64 {
    let denominator = 2.0 * dg * dg - g * ddg;
    if denominator > dg * dg {
        2.0 * g * dg / denominator
    } else {
        g / dg
    }
}

/// Safeguarded iteration on `g` with `g(low) < 0 <= g(high)` and a single
/// sign change between; `eval` gives `g` and its first four derivatives.
/// Each step goes to the root of the cubic Taylor model about the last
/// sample (fourth-order convergence); once that root is so close that the
/// model's remainder is negligible (`taylor`), the model's values on
/// either side of it close the bracket without further samples. Returns a
/// point where `g >= 0` within the tolerance of the crossing (the first
/// representable instant at or past it), and `g'` there. `guess` is the
/// first point to sample, if it lies inside the bracket.
///
/// On the engine's hot path: it and the steps split from it are inlined
/// always, so that the code is that of one function.
#[inline(always)]
pub(super) fn polish_root(
    eval: impl Fn(f64) -> Jet,
    low: RootEnd,
    high: RootEnd,
    guess: Option<f64>,
    taylor: TaylorReach,
    t0: f64,
    tol: RootTolerance,
) -> RootPoint {
    let mut b = Bracket {
        lo: low.t,
        hi: high.t,
        hi_dg: high.jet.map(|j| j.dg),
    };
    let mut x = b.first_point(&low, &high, guess);
    for _ in 0..200 {
        let width = tol.width(t0 + b.hi);
        if b.hi - b.lo <= width {
            break;
        }
        let s = eval(x);
        b.narrow(x, s.g, s.dg);
        if b.hi - b.lo <= width {
            break;
        }
        x = b.next_point(&eval, &s, x, taylor, width);
    }
    let dg = b.hi_dg.unwrap_or_else(|| eval(b.hi).dg);
    RootPoint { t: b.hi, dg }
}

/// The bracket of [`polish_root`]: `g < 0` at `lo`, `g >= 0` at `hi`, and
/// `g'` at `hi` once it has been sampled there.
struct Bracket {
    lo: f64,
    hi: f64,
    hi_dg: Option<f64>,
}

impl Bracket {
    /// True strictly inside.
    #[inline]
    fn inside(&self, x: f64) -> bool {
        x > self.lo && x < self.hi
    }

    #[inline]
    fn middle(&self) -> f64 {
        0.5 * (self.lo + self.hi)
    }

    /// The bracket after learning `g` and `g'` at `x` inside it.
    #[inline]
    fn narrow(&mut self, x: f64, g: f64, dg: f64) {
        // Selects, not a branch: which side a probe lands on is a coin toss
        // the branch predictor loses.
        let above = g >= 0.0;
        self.hi = if above { x } else { self.hi };
        self.lo = if above { self.lo } else { x };
        self.hi_dg = if above { Some(dg) } else { self.hi_dg };
    }

    /// The first point to sample: the guess, else a model step off the end
    /// nearer the root (by Newton's distance), else the false-position
    /// point, else the middle.
    #[inline(always)]
    fn first_point(&self, low: &RootEnd, high: &RootEnd, guess: Option<f64>) -> f64 {
        let off = |end: &RootEnd| {
            end.jet
                .map(|j| (end.t + j.model_step(), (j.g / j.dg).abs()))
        };
        let mut x = match guess {
            Some(x) if self.inside(x) => x,
            _ => match (off(low), off(high)) {
                (Some(l), Some(h)) => {
                    if l.1 <= h.1 {
                        l.0
                    } else {
                        h.0
                    }
                }
                (Some(l), None) => l.0,
                (None, Some(h)) => h.0,
                (None, None) => f64::NAN,
            },
        };
        if !self.inside(x) {
            x = match (low.jet, high.jet) {
                (Some(l), Some(h)) if h.g > l.g => {
                    self.lo + (self.hi - self.lo) * (-l.g / (h.g - l.g))
                }
                _ => self.middle(),
            };
        }
        if !self.inside(x) {
            x = self.middle();
        }
        x
    }

    /// The next point to sample after the sample `s` at `x` (the bracket
    /// already narrowed by it, and still wider than `width`): the model's
    /// root, by its series about Newton's step (one quotient, no branch;
    /// the bracket is closed by the checks below, however good the step).
    #[inline(always)]
    fn next_point(
        &mut self,
        eval: &impl Fn(f64) -> Jet,
        s: &Jet,
        x: f64,
        taylor: TaylorReach,
        width: f64,
    ) -> f64 {
        let d = s.series_step();
        let next = x + d;
        // (A step that lands on an end, d = 0 included, has converged: it
        // goes to the probes, not to bisection.)
        if !next.is_finite() {
            self.middle()
        } else if taylor.reaches(d.abs() + width) {
            self.close_by_model(s, x, next, width)
        } else if d.abs() <= width {
            self.close_by_probe(eval, s, next, width)
        } else if self.inside(next) {
            next
        } else {
            self.middle()
        }
    }

    /// The model is as good as a sample this close to its root `next`: its
    /// values a quarter of the tolerance either side of the root close the
    /// bracket. Returns the next point to sample.
    #[inline(always)]
    fn close_by_model(&mut self, s: &Jet, x: f64, next: f64, width: f64) -> f64 {
        for p in [next - 0.25 * width, next + 0.25 * width] {
            if self.inside(p) {
                let (gp, dgp) = s.model(p - x);
                self.narrow(p, gp, dgp);
            }
        }
        if self.inside(next) {
            next
        } else {
            self.middle()
        }
    }

    /// Converged from one side onto `next`: one probe on the other side of
    /// the root estimate, as close as still closes the bracket. Returns the
    /// next point to sample.
    #[inline(always)]
    fn close_by_probe(
        &mut self,
        eval: &impl Fn(f64) -> Jet,
        s: &Jet,
        next: f64,
        width: f64,
    ) -> f64 {
        let probe = if s.g >= 0.0 {
            (next - 0.5 * width).max(self.hi - width)
        } else {
            (next + 0.5 * width).min(self.lo + width)
        };
        let probe = probe.clamp(self.lo, self.hi);
        let p = eval(probe);
        self.narrow(probe, p.g, p.dg);
        self.middle()
    }
}
