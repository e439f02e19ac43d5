//! Flights under linear (Stokes) drag (`[medium]`) against an independent
//! high-precision integration of the equation of motion.
//!
//! A flier obeys `z'' = -gamma z' - g + b sin(theta0 + w T)` and `x'' =
//! -gamma x'`, `y'' = -gamma y'` (`b = q E0 / m`, `gamma = 6 pi eta a / m`
//! without slip correction). The engine evaluates the solution in closed
//! form and finds plate hits with a certified search; here the same
//! equation is integrated by Taylor steps of order [`ORDER`] in
//! double-double arithmetic ([`edgran::numerics::dd::Dd`], about 32
//! digits), with the derivatives taken from the equation itself, and the
//! first crossing of a level is isolated on each step's Taylor polynomial
//! by interval bounds (so it cannot be skipped) and polished by bisection
//! and Newton's method in double-double. Nothing here calls the engine's
//! closed form: the reference only shares the inputs (`z0, vz0, g, b, w,
//! sin theta0, cos theta0, gamma`, taken as exact).
//!
//! Every expected value comes from that reference, from the model's
//! formulas (lift-off threshold, charging law, restitution) evaluated here,
//! or from physics derived in the comments; none is engine output.

use edgran::engine::{Simulation, Unmonitored};
use edgran::model::events::{EventKind, EventRecord};
use edgran::model::trajectory::{Drive, Flight, VerticalMotion};
use edgran::numerics::dd::Dd;
use edgran::numerics::roots::{earliest_crossing, Direction, RootTolerance};
use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use std::f64::consts::PI;
use std::path::Path;

mod common;
use common::{Events, A, EPS0, G, RHO, ZETA3};

/// Plate spacing of the letter's cell, m.
const H: f64 = 1.5e-3;
/// Viscosity of air at 20 C, Pa s.
const AIR: f64 = 1.81e-5;

// ---------------------------------------------------------------------------
// The reference: Taylor steps in double-double
// ---------------------------------------------------------------------------

/// Order of the Taylor polynomial of one step.
///
/// Precision: a step `h` has `(gamma + w) h <= 1/2` ([`Ode::max_step`]).
/// The `n`-th derivative of the height is bounded by `(gamma + w)^(n-2)`
/// times the size of `z''` (the recursion `z^(n+2) = -gamma z^(n+1) +
/// b w^n sin(...)` multiplies by `gamma` or by `w` at each order), so the
/// `k`-th Taylor term is below `2^-k / k!` of the largest one: the first
/// neglected term, `k = 29`, is below `1e-39` of it. Every coefficient and
/// every evaluation is a few dozen double-double operations of relative
/// error `~1e-32`, so each step is exact to `~1e-31` of its largest term
/// (`|z| + |v h| + ...`, at most a few mm here), and the at most a few
/// thousand steps of a flight keep the height, velocity and crossing
/// times to about `1e-29` (m, m/s, s), more than a dozen orders below
/// what the engine is asked for. Every step checks its last two terms
/// against the largest (a guard on the bound above), and
/// [`reference_converges_and_agrees_with_closed_forms`] checks the
/// result: steps three times shorter, and the vacuum flight in closed
/// form, agree to `1e-29` (seen: `3.5e-31`).
const ORDER: usize = 28;

/// The equation of motion `x'' = -gamma x' - g + b sin(theta0 + w T)`,
/// its forcing written `b (sin0 cos wT + cos0 sin wT)` with the given
/// `sin0`, `cos0` (exactly what the engine is handed).
#[derive(Debug, Clone, Copy)]
struct Ode {
    gamma: f64,
    gravity: f64,
    electric: f64,
    omega: f64,
    sin0: f64,
    cos0: f64,
}

impl Ode {
    /// The equation of a vertical motion.
    fn of(m: &VerticalMotion) -> Ode {
        Ode {
            gamma: m.drag,
            gravity: m.gravity,
            electric: m.electric,
            omega: m.omega,
            sin0: m.sin0,
            cos0: m.cos0,
        }
    }

    /// A horizontal coordinate: drag alone.
    fn horizontal(gamma: f64) -> Ode {
        Ode {
            gamma,
            gravity: 0.0,
            electric: 0.0,
            omega: 0.0,
            sin0: 1.0,
            cos0: 0.0,
        }
    }

    /// A DC flight under a constant electric acceleration `electric`.
    fn dc(gamma: f64, electric: f64) -> Ode {
        Ode {
            gamma,
            gravity: G,
            electric,
            omega: 0.0,
            sin0: 1.0,
            cos0: 0.0,
        }
    }

    /// The longest step: `(gamma + w) h <= 1/2` (see [`ORDER`]), and at
    /// most 1 ms.
    fn max_step(&self) -> f64 {
        let rate = self.gamma + self.omega.abs();
        if rate > 0.0 {
            (0.5 / rate).min(1e-3)
        } else {
            1e-3
        }
    }
}

/// `x > 0` for a double-double.
fn positive(x: Dd) -> bool {
    x > Dd::ZERO
}

/// `sum c_k u^k`.
fn eval(c: &[Dd], u: Dd) -> Dd {
    c.iter().rev().fold(Dd::ZERO, |acc, &ck| acc * u + ck)
}

/// `sum k c_k u^(k-1)`.
fn eval_slope(c: &[Dd], u: Dd) -> Dd {
    let mut acc = Dd::ZERO;
    for k in (1..c.len()).rev() {
        acc = acc * u + c[k] * k as f64;
    }
    acc
}

/// One Taylor step: `x(t + u h) = sum c_k u^k` for `u` in `[0, 1]`.
struct Step {
    t: Dd,
    h: f64,
    c: Vec<Dd>,
}

impl Step {
    /// The Taylor coefficients `c_k = x^(k)(t) h^k / k!` at local time `t`
    /// from the state `x, v`, all derivatives from the equation:
    /// `x'' = -gamma x' - g + f`, `x^(n+2) = -gamma x^(n+1) + f^(n)` with
    /// `f^(n) = b w^n sin(theta + n pi / 2)`, so
    /// `c_(n+2) = -gamma h c_(n+1) / (n + 2) + F_n h^(n+2) / (n+2)!`.
    fn new(ode: &Ode, t: Dd, x: Dd, v: Dd, h: f64) -> Step {
        let hd = Dd::from_f64(h);
        let (sw, cw) = (t * ode.omega).sin_cos();
        let (s0, c0) = (Dd::from_f64(ode.sin0), Dd::from_f64(ode.cos0));
        // sin and cos of theta0 + w t, and the cycle of sin(theta + n pi/2).
        let s = s0 * cw + c0 * sw;
        let co = c0 * cw - s0 * sw;
        let cycle = [s, co, -s, -co];
        let gh = hd * ode.gamma;
        let wh = hd * ode.omega;
        let mut c = vec![Dd::ZERO; ORDER + 1];
        c[0] = x;
        c[1] = v * hd;
        // p_n = (w h)^n h^2 / (n + 2)!
        let mut p = hd * hd / 2.0;
        for n in 0..=ORDER - 2 {
            let mut forcing = cycle[n % 4] * p * ode.electric;
            if n == 0 {
                forcing = forcing - p * ode.gravity;
            }
            c[n + 2] = forcing - gh * c[n + 1] / (n + 2) as f64;
            p = p * wh / (n + 3) as f64;
        }
        // The truncation (see ORDER): the last terms are negligible.
        let largest = c.iter().map(|x| x.hi.abs()).fold(0.0, f64::max);
        let tail = c[ORDER].hi.abs() + c[ORDER - 1].hi.abs();
        assert!(
            tail <= 1e-30 * largest,
            "Taylor tail {tail:e} of {largest:e} ({ode:?}, h = {h})"
        );
        Step { t, h, c }
    }

    fn value(&self, u: Dd) -> Dd {
        eval(&self.c, u)
    }

    fn rate(&self, u: Dd) -> Dd {
        eval_slope(&self.c, u) / self.h
    }

    /// The local time `t + u h`.
    fn time(&self, u: Dd) -> Dd {
        self.t + u * self.h
    }
}

/// A root of a step's polynomial, `u` in `[0, 1]`; `graze` when the
/// interval bounds could not separate two roots (a touch within
/// round-off of `u`).
#[derive(Debug, Clone, Copy)]
struct Root {
    u: Dd,
    graze: bool,
}

/// The first `u` in `[lo, hi]` at which `q` falls from `> 0` to `<= 0`,
/// `q(lo) > 0` (or `lo` the start of a level-stripped polynomial).
///
/// Certified by two bounds around the midpoint `m` of half-width `r`, with
/// `M2 = sum k (k-1) |q_k| >= |q''|` on `[0, 1]`:
/// `|q(u) - q(m)| <= |q'(m)| r + M2 r^2 / 2` (no root when `|q(m)|`
/// exceeds it), and `|q'(u) - q'(m)| <= M2 r` (monotone when `|q'(m)|`
/// exceeds it: a root then is the one sign change between the ends).
/// Otherwise the halves are searched in order.
fn isolate(q: &[Dd], m2: f64, noise: f64, lo: f64, hi: f64) -> Option<Root> {
    let (m, r) = (0.5 * (lo + hi), 0.5 * (hi - lo));
    let md = Dd::from_f64(m);
    let (p, d) = (eval(q, md).to_f64(), eval_slope(q, md).to_f64());
    let widen = 1.0 + 1e-12;
    if p.abs() > widen * (d.abs() * r + 0.5 * m2 * r * r) + noise {
        return None;
    }
    if d.abs() > widen * m2 * r + noise {
        let (ql, qh) = (eval(q, Dd::from_f64(lo)), eval(q, Dd::from_f64(hi)));
        if !positive(ql) {
            return Some(Root {
                u: Dd::from_f64(lo),
                graze: false,
            });
        }
        if positive(qh) {
            return None;
        }
        return Some(Root {
            u: polish(q, lo, hi),
            graze: false,
        });
    }
    if m <= lo || m >= hi {
        return Some(Root { u: md, graze: true });
    }
    isolate(q, m2, noise, lo, m).or_else(|| isolate(q, m2, noise, m, hi))
}

/// The root of a monotone `q` with `q(lo) > 0 >= q(hi)`: bisection to
/// adjacent `f64`, then Newton's method in double-double (each step
/// doubles the digits: from `1e-16` of `u` to round-off, `~1e-32`).
fn polish(q: &[Dd], mut lo: f64, mut hi: f64) -> Dd {
    loop {
        let m = 0.5 * (lo + hi);
        if m <= lo || m >= hi {
            break;
        }
        if positive(eval(q, Dd::from_f64(m))) {
            lo = m;
        } else {
            hi = m;
        }
    }
    let mut u = Dd::from_f64(hi);
    for _ in 0..3 {
        let slope = eval_slope(q, u);
        if slope.hi == 0.0 {
            break;
        }
        u = u - eval(q, u) / slope;
    }
    // Newton stays in the bracket (widened by round-off of u).
    assert!(
        u.hi >= lo - 1e-15 && u.hi <= hi + 1e-15,
        "Newton left [{lo}, {hi}]: {u:?}"
    );
    u
}

/// The first root in `(0, 1]` (at `0` only when `q` starts on the far
/// side) of `q`, the signed distance on one step. Exact zeros at `u = 0`
/// (a flight starting on the level, at rest or not) are divided out
/// first, so that a grain leaving the level does not cross it at once.
fn first_root(q: &[Dd]) -> Option<Root> {
    let mut q = q.to_vec();
    while q.len() > 1 && q[0] == Dd::ZERO {
        q.remove(0);
    }
    if q.iter().all(|&x| x == Dd::ZERO) {
        return None;
    }
    if q[0].is_negative() {
        return Some(Root {
            u: Dd::ZERO,
            graze: false,
        });
    }
    let m2: f64 = q
        .iter()
        .enumerate()
        .map(|(k, x)| (k * k.saturating_sub(1)) as f64 * x.hi.abs())
        .sum();
    let scale: f64 = q.iter().map(|x| x.hi.abs()).sum();
    isolate(&q, m2 * (1.0 + 1e-12), 1e-29 * scale, 0.0, 1.0)
}

/// A crossing found by the reference.
#[derive(Debug, Clone, Copy)]
struct Hit {
    /// Time after the anchor, s.
    time: Dd,
    /// `z'` there, m/s.
    velocity: Dd,
    /// A touch the bounds could not split (a double root within
    /// round-off).
    graze: bool,
}

/// The reference integrator of one equation with a given longest step.
#[derive(Debug, Clone, Copy)]
struct Reference {
    ode: Ode,
    max_step: f64,
}

impl Reference {
    fn new(ode: Ode) -> Self {
        Reference {
            ode,
            max_step: ode.max_step(),
        }
    }

    /// Marches from `(x0, v0)` at `T = 0` to `horizon` and returns the first
    /// root of `signed(step)`, the signed distance polynomial of a step (a
    /// function of the step's coefficients).
    fn first(
        &self,
        x0: Dd,
        v0: Dd,
        horizon: f64,
        signed: impl Fn(&Step) -> Vec<Dd>,
    ) -> Option<Hit> {
        let (mut t, mut x, mut v) = (Dd::ZERO, x0, v0);
        while (t.hi) < horizon {
            let h = self.max_step.min((Dd::from_f64(horizon) - t).to_f64());
            let step = Step::new(&self.ode, t, x, v, h);
            if let Some(root) = first_root(&signed(&step)) {
                let time = step.time(root.u);
                if time.hi > horizon {
                    return None;
                }
                return Some(Hit {
                    time,
                    velocity: step.rate(root.u),
                    graze: root.graze,
                });
            }
            t = t + h;
            x = step.value(Dd::ONE);
            v = step.rate(Dd::ONE);
        }
        None
    }

    /// The first crossing of `level` in `direction` within `horizon`.
    fn crossing(
        &self,
        z0: f64,
        v0: f64,
        level: f64,
        direction: Direction,
        horizon: f64,
    ) -> Option<Hit> {
        let sign = match direction {
            Direction::Down => 1.0,
            Direction::Up => -1.0,
        };
        self.crossing_dd(
            Dd::from_f64(z0),
            Dd::from_f64(v0),
            Dd::from_f64(level),
            sign,
            horizon,
        )
    }

    /// [`Reference::crossing`] from a double-double state and level;
    /// `sign` +1 for a fall through the level, -1 for a rise.
    fn crossing_dd(&self, z0: Dd, v0: Dd, level: Dd, sign: f64, horizon: f64) -> Option<Hit> {
        self.first(z0, v0, horizon, |step| {
            let mut q: Vec<Dd> = step.c.iter().map(|&c| c * sign).collect();
            q[0] = (step.c[0] - level) * sign;
            q
        })
    }

    /// The first turning point of a rising flight (`z'` falls to 0).
    fn apex(&self, z0: f64, v0: f64, horizon: f64) -> Option<Hit> {
        self.first(Dd::from_f64(z0), Dd::from_f64(v0), horizon, |step| {
            (1..step.c.len()).map(|k| step.c[k] * k as f64).collect()
        })
    }

    /// Height (or position) and velocity at the sorted times `times`.
    fn states(&self, x0: f64, v0: f64, times: &[f64]) -> Vec<(Dd, Dd)> {
        let (mut t, mut x, mut v) = (Dd::ZERO, Dd::from_f64(x0), Dd::from_f64(v0));
        let mut out = Vec::with_capacity(times.len());
        let mut next = 0;
        while next < times.len() {
            let step = Step::new(&self.ode, t, x, v, self.max_step);
            let end = t + self.max_step;
            while next < times.len() && Dd::from_f64(times[next]) <= end {
                let u = (Dd::from_f64(times[next]) - t) / self.max_step;
                out.push((step.value(u), step.rate(u)));
                next += 1;
            }
            t = end;
            x = step.value(Dd::ONE);
            v = step.rate(Dd::ONE);
        }
        out
    }
}

/// `|a - b|` of two double-doubles, to f64.
fn gap(a: Dd, b: Dd) -> f64 {
    (a - b).to_f64().abs()
}

// ---------------------------------------------------------------------------
// The reference checked against itself and against closed forms
// ---------------------------------------------------------------------------

/// The closed form of a flight under the constant acceleration `acc` and
/// drag `gamma`, in f64: `v = v0 e^{-gamma T} + acc s` and `z = z0 + v0 s +
/// acc (T - s) / gamma` with `s = (1 - e^{-gamma T}) / gamma`, the
/// excess `T - s = sum_{k >= 2} (-1)^k (gamma T)^k / (k! gamma)` summed as
/// a series below `gamma T = 1` (where the difference would cancel).
fn constant_force(gamma: f64, acc: f64, z0: f64, v0: f64, t: f64) -> (f64, f64) {
    let x = gamma * t;
    let stretch = -(-x).exp_m1() / gamma;
    let excess = if x < 1.0 {
        let (mut term, mut sum) = (x * x / 2.0, 0.0);
        for k in 3..40 {
            sum += term;
            term *= -x / k as f64;
        }
        sum / gamma
    } else {
        t - stretch
    };
    (
        z0 + v0 * stretch + acc * excess / gamma,
        v0 * (-x).exp() + acc * stretch,
    )
}

/// The reference's precision claim (see [`ORDER`]): steps three times
/// shorter give the same heights, velocities and crossings to `1e-29`
/// (m, m/s, s), and two flights that are closed without the engine agree
/// with it: the vacuum flight `z0 + v0 T - g T^2 / 2 + (b / w^2)(sin th0 -
/// sin th + w T cos th0)` in double-double to `1e-29`, and the constant
/// force under drag, `v = A / gamma + (v0 - A / gamma) e^{-gamma T}`, in
/// f64 to round-off (`1e-15` relative: `exp` is not available in
/// double-double).
#[test]
fn reference_converges_and_agrees_with_closed_forms() {
    let times: Vec<f64> = (1..=40).map(|k| k as f64 * 1.25e-3).collect();
    let mut largest: f64 = 0.0;
    for (gamma, w, b) in [
        (30.0, 251.0, 40.0),
        (3000.0, 1500.0, -180.0),
        (0.3, 0.0, 150.0),
        (0.0, 1500.0, 120.0),
    ] {
        let th0 = 0.7f64;
        let ode = Ode {
            gamma,
            gravity: G,
            electric: b,
            omega: w,
            sin0: if w == 0.0 { 1.0 } else { th0.sin() },
            cos0: if w == 0.0 { 0.0 } else { th0.cos() },
        };
        let coarse = Reference::new(ode);
        let fine = Reference {
            max_step: coarse.max_step / 3.0,
            ..coarse
        };
        let (z0, v0) = (7e-4, 0.03);
        let a = coarse.states(z0, v0, &times);
        let b2 = fine.states(z0, v0, &times);
        for ((za, va), (zb, vb)) in a.iter().zip(&b2) {
            assert!(gap(*za, *zb) < 1e-29, "{gamma} {w}: z {:e}", gap(*za, *zb));
            assert!(gap(*va, *vb) < 1e-29, "{gamma} {w}: v {:e}", gap(*va, *vb));
            largest = largest.max(gap(*za, *zb)).max(gap(*va, *vb));
        }
        for level in [2e-5, 1.4e-3] {
            let dir = if level < z0 {
                Direction::Down
            } else {
                Direction::Up
            };
            let hc = coarse.crossing(z0, v0, level, dir, 0.05);
            let hf = fine.crossing(z0, v0, level, dir, 0.05);
            match (hc, hf) {
                (Some(x), Some(y)) => {
                    assert!(gap(x.time, y.time) < 1e-29, "{x:?} {y:?}");
                    assert!(gap(x.velocity, y.velocity) < 1e-29, "{x:?} {y:?}");
                    largest = largest
                        .max(gap(x.time, y.time))
                        .max(gap(x.velocity, y.velocity));
                }
                (None, None) => {}
                other => panic!("{gamma} {w} {level}: {other:?}"),
            }
        }
        if gamma == 0.0 {
            // The vacuum flight in double-double.
            let (s0, c0) = (Dd::from_f64(ode.sin0), Dd::from_f64(ode.cos0));
            for (t, (z, v)) in times.iter().zip(&a) {
                let td = Dd::from_f64(*t);
                let (sw, cw) = (td * w).sin_cos();
                let s = s0 * cw + c0 * sw;
                let c = c0 * cw - s0 * sw;
                let z_want = Dd::from_f64(z0) + td * v0 - td * td * (0.5 * G)
                    + (s0 - s + td * w * c0) * b / (Dd::from_f64(w) * w);
                let v_want = Dd::from_f64(v0) - td * G + (c0 - c) * b / w;
                assert!(
                    gap(*z, z_want) < 1e-29,
                    "vacuum z at {t}: {:e}",
                    gap(*z, z_want)
                );
                assert!(
                    gap(*v, v_want) < 1e-29,
                    "vacuum v at {t}: {:e}",
                    gap(*v, v_want)
                );
                largest = largest.max(gap(*z, z_want)).max(gap(*v, v_want));
            }
        }
        if w == 0.0 {
            // Constant force A = b - g under drag: v = A / gamma + (v0 - A /
            // gamma) e^{-gamma T}, evaluated as v0 e^{-gamma T} + A s with
            // s = (1 - e^{-gamma T}) / gamma, and z = z0 + v0 s + A (T - s)
            // / gamma ([`constant_force`], no cancellation): to a few ulps.
            for (t, (z, v)) in times.iter().zip(&a) {
                let (z_want, v_want) = constant_force(gamma, b - G, z0, v0, *t);
                let (dv, dz) = ((v.to_f64() - v_want).abs(), (z.to_f64() - z_want).abs());
                assert!(dv < 1e-15 * v_want.abs(), "constant force v at {t}: {dv:e}");
                assert!(dz < 1e-15 * z_want.abs(), "constant force z at {t}: {dz:e}");
            }
        }
    }
    eprintln!("reference: largest discrepancy in double-double {largest:e}");
}

// ---------------------------------------------------------------------------
// a. Random AC and DC flights: crossings and kinematics
// ---------------------------------------------------------------------------

/// A flight of the engine's vertical motion.
fn motion(z0: f64, vz0: f64, b: f64, w: f64, th0: f64, gamma: f64) -> VerticalMotion {
    let (sin0, cos0) = if w == 0.0 {
        (1.0, 0.0) // DC: the electric acceleration is b
    } else {
        th0.sin_cos()
    };
    VerticalMotion {
        z0,
        vz0,
        gravity: G,
        electric: b,
        omega: w,
        sin0,
        cos0,
        drag: gamma,
    }
}

/// Largest relative discrepancies seen, for the messages.
#[derive(Debug, Default)]
struct Worst {
    time: f64,
    velocity: f64,
    height: f64,
    speed: f64,
    horizontal: f64,
}

/// A random flight inside the gap: the frequency and the drag rate cycle
/// through three values each (DC, the letter's 40 Hz, 1500 rad/s; weak,
/// air-like and strong drag), the launch state and the field amplitude
/// and phase drawn.
fn random_flight(rng: &mut rand_xoshiro::Xoshiro256PlusPlus, case: usize) -> VerticalMotion {
    let w = [0.0, 2.0 * PI * 40.0, 1500.0][case % 3];
    let gamma = [0.3, 30.0, 3000.0][(case / 3) % 3];
    motion(
        rng.random_range(A..H - A),
        rng.random_range(-0.5..0.5),
        rng.random_range(-200.0..200.0),
        w,
        rng.random_range(0.0..2.0 * PI),
        gamma,
    )
}

/// The engine's `earliest_crossing` against the reference for 600 random
/// flights (each `gamma` of `0.3, 30, 3000 1/s` with each `w` of `0, 2 pi
/// 40, 1500 rad/s`; `b` in `+-200 m/s^2`, `z0` inside the gap, `vz0` in
/// `+-0.5 m/s`, a random phase), at both plate contact levels, over 50 ms.
///
/// Tolerances. The engine polishes a crossing to 4 ulps of its time, and
/// its height carries the round-off of its closed form, a few ulps of the
/// mm-sized terms (`~1e-18` m), which moves the root by that over the
/// speed; its drag search also stops as soon as the height is within 16
/// ulps of `|level| + |z|` of the level (`~1e-17` m at the top plate), so
/// that its top-plate crossings are up to `1e-17 m / |v|` early (seen:
/// `1e-17` m, `7e-14` relative). Hence `|dT| <= 1e-12 T + 1e-16 m / |v|`,
/// the second term ten times that stop (it matters only at slow arrivals).
/// The velocity there is off by the acceleration times that time error
/// plus its own round-off: `|dv| <= 1e-12 |v| + |z''| |dT|_max + 1e-16
/// m/s`. A crossing the engine reports and the reference does not (or
/// only as a touch) must be a graze: the reference's height at the
/// engine's time within `1e-15` m of the level (round-off of the engine's
/// height, which decided it); the reverse, a crossing missed, fails.
#[test]
fn random_flights_cross_where_the_reference_does() {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(2026);
    let (lo_level, hi_level) = (A, H - A);
    let horizon = 0.05;
    let mut worst = Worst::default();
    let (mut hits, mut misses_both) = (0, 0);
    for case in 0..600 {
        let m = random_flight(&mut rng, case);
        let gamma = m.drag;
        let reference = Reference::new(Ode::of(&m));
        for (level, dir) in [(lo_level, Direction::Down), (hi_level, Direction::Up)] {
            let found = earliest_crossing(&m, level, dir, horizon, 0.0, RootTolerance::default());
            let want = reference.crossing(m.z0, m.vz0, level, dir, horizon);
            let what = format!("case {case} ({m:?}), level {level}, {dir:?}");
            match (found, want) {
                (Some(c), Some(r)) if !r.graze => {
                    hits += 1;
                    let t = r.time.to_f64();
                    let v = r.velocity.to_f64();
                    let dt = (c.time - t).abs();
                    let dt_tol = 1e-12 * t + 1e-16 / v.abs();
                    assert!(
                        dt <= dt_tol,
                        "{what}: engine {c:?}, reference T = {t:e}, v = {v:e}: dT = {dt:e}"
                    );
                    let acc = m.electric.abs() + G + gamma * v.abs();
                    let dv = (c.velocity - v).abs();
                    assert!(
                        dv <= 1e-12 * v.abs() + acc * dt_tol + 1e-16,
                        "{what}: velocity {} vs {v:e}",
                        c.velocity
                    );
                    worst.time = worst.time.max(dt / t);
                    worst.velocity = worst.velocity.max(dv / v.abs());
                }
                (Some(c), _) => {
                    // The engine crossed and the reference did not (or only
                    // grazed): a graze, decided on round-off.
                    let states = reference.states(m.z0, m.vz0, &[c.time]);
                    let z = states[0].0.to_f64();
                    assert!(
                        (z - level).abs() <= 1e-15,
                        "{what}: engine crosses at {c:?}, reference height {z:e} there"
                    );
                }
                (None, Some(r)) => {
                    // Only a touch within round-off may be missed.
                    assert!(r.graze, "{what}: the engine missed the crossing {r:?}");
                }
                (None, None) => misses_both += 1,
            }
        }
    }
    // Both outcomes occur often enough for the check to mean something.
    assert!(
        hits > 300 && misses_both > 100,
        "{hits} hits, {misses_both} none"
    );
    eprintln!("crossings: {hits} compared, worst {worst:?}");
}

/// The engine's `VerticalMotion::kinematics` under drag and
/// `Flight::state_at` (all three coordinates) against the reference at 17
/// times of each random flight while it is inside the gap (to its first
/// contact, or 50 ms).
///
/// Tolerances: heights to `1e-14` of the gap (`1.5e-17` m, some 70 ulps of
/// a mm-sized height: the closed form's terms are evaluated without
/// cancellation, "at most a digit" lost); velocities to `1e-14` of the
/// flight's velocity scale `|vz0| + (|b| + g) min(T, 1 / gamma)` (the
/// largest size its terms can have); horizontal positions and velocities
/// the same way, on the cell size and `|v0|`.
#[test]
fn kinematics_follow_the_reference_inside_the_gap() {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(40);
    let (lo_level, hi_level) = (A, H - A);
    let mut worst = Worst::default();
    for case in 0..180 {
        let m = random_flight(&mut rng, case);
        let (w, gamma) = (m.omega, m.drag);
        let reference = Reference::new(Ode::of(&m));
        let end = [(lo_level, Direction::Down), (hi_level, Direction::Up)]
            .iter()
            .filter_map(|&(level, dir)| reference.crossing(m.z0, m.vz0, level, dir, 0.05))
            .map(|hit| hit.time.to_f64())
            .fold(0.05, f64::min);
        // An anchor at t0 = 0.25 s: the engine's dt = (t0 + T) - t0 is
        // exact for T <= t0 (Sterbenz), and the reference is run at it.
        let t0 = 0.25;
        let times: Vec<f64> = (0..=16)
            .map(|k| (t0 + end * k as f64 / 16.0) - t0)
            .collect();
        let heights = reference.states(m.z0, m.vz0, &times);
        let (x0, vx0) = (rng.random_range(0.0..7e-3), rng.random_range(-0.5..0.5));
        let (y0, vy0) = (rng.random_range(0.0..7e-3), rng.random_range(-0.5..0.5));
        let across = Reference::new(Ode::horizontal(gamma));
        let xs = across.states(x0, vx0, &times);
        let ys = across.states(y0, vy0, &times);
        let flight = Flight {
            t0,
            r0: Vector3::new(x0, y0, m.z0),
            v0: Vector3::new(vx0, vy0, m.vz0),
            electric: m.electric,
            sin0: m.sin0,
            cos0: m.cos0,
        };
        let drive = Drive {
            gravity: G,
            omega: w,
            drag: gamma,
        };
        for (k, &t) in times.iter().enumerate() {
            let what = format!("case {case} ({m:?}) at T = {t:e}");
            let (z, v) = (heights[k].0.to_f64(), heights[k].1.to_f64());
            let kin = m.kinematics(t);
            let dz = (kin.height - z).abs();
            assert!(dz <= 1e-14 * H, "{what}: height {:e} vs {z:e}", kin.height);
            let v_scale = m.vz0.abs() + (m.electric.abs() + G) * t.min(1.0 / gamma);
            let dv = (kin.velocity - v).abs();
            assert!(
                dv <= 1e-14 * v_scale,
                "{what}: velocity {:e} vs {v:e}",
                kin.velocity
            );
            // z'' from the equation at the reference state.
            let th = m.sin0 * (w * t).cos() + m.cos0 * (w * t).sin();
            let acc = m.electric * th - G - gamma * v;
            assert!(
                (kin.acceleration - acc).abs() <= 1e-13 * (m.electric.abs() + G + gamma * v.abs()),
                "{what}: acceleration {:e} vs {acc:e}",
                kin.acceleration
            );
            worst.height = worst.height.max(dz / H);
            worst.speed = worst.speed.max(dv / v_scale);

            let (r, vel) = flight.state_at(&drive, t0 + t);
            assert_eq!(r.z, kin.height, "{what}: state_at z");
            assert_eq!(vel.z, kin.velocity, "{what}: state_at vz");
            for (axis, got, got_v, want, v0) in
                [("x", r.x, vel.x, xs[k], vx0), ("y", r.y, vel.y, ys[k], vy0)]
            {
                let (p, pv) = (want.0.to_f64(), want.1.to_f64());
                let dp = (got - p).abs();
                let dpv = (got_v - pv).abs();
                assert!(dp <= 1e-14 * 7e-3, "{what}: {axis} {got:e} vs {p:e}");
                assert!(
                    dpv <= 1e-14 * v0.abs(),
                    "{what}: v{axis} {got_v:e} vs {pv:e}"
                );
                worst.horizontal = worst.horizontal.max(dp / 7e-3).max(dpv / v0.abs());
            }
        }
    }
    eprintln!("kinematics: worst {worst:?}");
}

/// Long flights under strong drag, `gamma = 3000 1/s` (a copper grain of
/// radius 1.7 um in air), for up to `gamma T = 2500`: far past the point
/// (`gamma T = 709`) where a form with `e^{gamma T}` in it would overflow.
/// A grain falls at the terminal speed `g / gamma = 3.3 mm/s` for 0.3 s
/// from 1 mm to the bottom contact (DC, AC at 40 Hz and 1500 rad/s), and
/// one rises at `(b - g) / gamma = 1e-4 m/s` for 0.8 s to the top. The
/// crossing and the kinematics along the way must be the reference's, to
/// the tolerances of the random flights above.
#[test]
fn long_flights_under_strong_drag() {
    let gamma = 3000.0;
    for (w, b, z0, v0, level, dir) in [
        (0.0, 0.0, 1e-3, 0.0, A, Direction::Down),
        (1500.0, 150.0, 1e-3, 0.2, A, Direction::Down),
        (2.0 * PI * 40.0, 40.0, 1e-3, -0.1, A, Direction::Down),
        (
            0.0,
            10.11,
            1.4e-3,
            (10.11 - G) / gamma,
            H - A,
            Direction::Up,
        ),
    ] {
        let m = motion(z0, v0, b, w, 0.4, gamma);
        let what = format!("{m:?}, {dir:?} through {level}");
        let reference = Reference::new(Ode::of(&m));
        let r = reference
            .crossing(z0, v0, level, dir, 2.0)
            .unwrap_or_else(|| panic!("{what}: the reference never arrives"));
        let c = earliest_crossing(&m, level, dir, 2.0, 0.0, RootTolerance::default())
            .unwrap_or_else(|| panic!("{what}: the engine never arrives (reference {r:?})"));
        let (t, v) = (r.time.to_f64(), r.velocity.to_f64());
        assert!(gamma * t > 709.0, "{what}: a long flight ({t} s)");
        let dt_tol = 1e-12 * t + 1e-16 / v.abs();
        assert!(
            (c.time - t).abs() <= dt_tol,
            "{what}: engine {c:?}, reference {r:?}"
        );
        let acc = b.abs() + G + gamma * v.abs();
        assert!(
            (c.velocity - v).abs() <= 1e-12 * v.abs() + acc * dt_tol + 1e-16,
            "{what}: engine {c:?}, reference {r:?}"
        );
        eprintln!(
            "long flight {what}: T = {t} s, dT = {:e} s, dv = {:e} m/s",
            c.time - t,
            c.velocity - v
        );
        let times: Vec<f64> = (0..=16).map(|k| t * k as f64 / 16.0).collect();
        for (&t, (z, v)) in times.iter().zip(reference.states(z0, v0, &times)) {
            let kin = m.kinematics(t);
            let v_scale = v0.abs() + (b.abs() + G) / gamma;
            assert!(
                (kin.height - z.to_f64()).abs() <= 1e-14 * H,
                "{what} at {t}: height {kin:?} vs {z:?}"
            );
            assert!(
                (kin.velocity - v.to_f64()).abs() <= 1e-14 * v_scale,
                "{what} at {t}: velocity {kin:?} vs {v:?}"
            );
        }
    }
}

/// Near-grazing rises under drag: the top level placed a distance `delta`
/// below the reference apex must be hit (the reference's time, to the
/// conditioning of a graze), and placed `delta` above it must not be, for
/// `delta` from 1 um down to 1 pm (some 5 000 ulps of the height: the
/// engine's search decides grazes only within round-off).
///
/// The hit time of a graze is ill-conditioned: a height error `e` moves it
/// by `e / |v|`, `|v| = sqrt(2 |z''| delta)` at the level; the time
/// tolerance is that of the random crossings, `1e-12 T + 1e-16 m / |v|`.
#[test]
fn near_grazing_rises_are_decided_by_the_apex() {
    let mut none_above = 0;
    let mut worst: f64 = 0.0;
    for (gamma, w, b, th0) in [
        (30.0, 2.0 * PI * 40.0, 60.0, 0.3),
        (3000.0, 1500.0, 150.0, 2.0),
        (0.3, 0.0, 5.0, 0.0),
        (30.0, 0.0, -4.0, 0.0),
        (3000.0, 0.0, -100.0, 0.0),
    ] {
        let m = motion(3e-4, 0.08, b, w, th0, gamma);
        let reference = Reference::new(Ode::of(&m));
        let apex = reference
            .apex(m.z0, m.vz0, 0.05)
            .expect("a rising flight turns");
        // The apex height in double-double: at the apex time rounded to
        // f64, off the apex by at most ulp^2 z'' (1e-37 m).
        let top = reference.states(m.z0, m.vz0, &[apex.time.to_f64()])[0].0;
        for delta in [1e-6, 1e-9, 1e-12] {
            let what = format!("{m:?}, apex {top:?}, delta {delta:e}");
            let below = top - delta;
            let hit = reference
                .crossing_dd(Dd::from_f64(m.z0), Dd::from_f64(m.vz0), below, -1.0, 0.05)
                .expect("the level below the apex is crossed");
            let c = earliest_crossing(
                &m,
                below.to_f64(),
                Direction::Up,
                0.05,
                0.0,
                RootTolerance::default(),
            )
            .unwrap_or_else(|| panic!("{what}: missed the level below the apex"));
            let (t, v) = (hit.time.to_f64(), hit.velocity.to_f64());
            let dt_tol = 1e-12 * t + 1e-16 / v.abs();
            assert!(
                (c.time - t).abs() <= dt_tol,
                "{what}: engine {c:?}, reference {hit:?}"
            );
            worst = worst.max((c.time - t).abs() * v.abs());
            // Above the first apex: no crossing, unless the flight rises
            // higher later (then where the reference says).
            let above = (top + delta).to_f64();
            let found = earliest_crossing(
                &m,
                above,
                Direction::Up,
                0.05,
                0.0,
                RootTolerance::default(),
            );
            match (
                found,
                reference.crossing(m.z0, m.vz0, above, Direction::Up, 0.05),
            ) {
                (None, None) => none_above += 1,
                (Some(c), Some(r)) => {
                    let (t, v) = (r.time.to_f64(), r.velocity.to_f64());
                    assert!(
                        (c.time - t).abs() <= 1e-12 * t + 1e-16 / v.abs(),
                        "{what}: engine {c:?}, reference {r:?} above the apex"
                    );
                }
                other => panic!("{what}: above the apex, engine and reference {other:?}"),
            }
        }
    }
    assert!(none_above >= 9, "{none_above}");
    eprintln!(
        "near grazes: {none_above} levels above the apex not crossed, worst |dT v| {worst:e} m"
    );
}

// ---------------------------------------------------------------------------
// b. The letter's single grain in air
// ---------------------------------------------------------------------------

/// data/scenes/letter-single-grain.toml.
const LETTER: &str = r#"
# The letter's cell (Aranson et al., PRL 84, 3306, 2000) with one copper
# grain: 35 um diameter, 1.5 mm gap, 40 Hz, E0 = 1.5 E1.
# E1 = sqrt(rho g a / (3 eps0 (zeta3 + 1/6))) = 2.0569e5 V/m for these grains.

[cell]
gap = 1.5e-3            # m
size = [7e-3, 7e-3]     # m, periodic

[field]
amplitude = 3.0854e5    # V/m, 1.5 E1
frequency = 40.0        # Hz

[grains]
count = 1
radius = 17.5e-6        # m
density = 8960.0        # kg/m^3, copper
init = "rest"

[contact]
plate_restitution = 0.9
settle_speed = 1e-3     # m/s

[run]
duration = 10.0         # s
seed = 1
"#;

/// The scene `text` with air: `[medium] viscosity = 1.81e-5`.
fn in_air(text: &str) -> String {
    format!("{text}\n[medium]\nviscosity = {AIR:?}\n")
}

/// The first `n` events of the scene `text`.
fn first_events(text: &str, n: usize) -> Vec<EventRecord> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = edgran::scene::from_toml_str(text, "drag test", dir, &[]).expect("scene");
    let mut sim = Simulation::new(&scene).expect("simulation");
    let mut out = Events::default();
    while out.0.len() < n && sim.step(&mut out).expect("step") {}
    out.0.truncate(n);
    out.0
}

/// The model's constants in double-double (docs/model.md): `kq = (2 pi^3 /
/// 3) eps0`, `kF = 4 pi eps0 (zeta3 + 1/6)`, the mass `4/3 pi a^3 rho` and
/// the lift-off field `E1 = sqrt(m g / (kF a^2))` of the copper grain.
struct Grain {
    kq: Dd,
    mass: Dd,
    e1: Dd,
}

impl Grain {
    fn copper() -> Grain {
        let pi = Dd::PI;
        let a = Dd::from_f64(A);
        let kq = pi * pi * pi * 2.0 / 3.0 * EPS0;
        let kf = pi * 4.0 * EPS0 * (Dd::from_f64(ZETA3) + Dd::ONE / 6.0);
        let mass = pi * 4.0 / 3.0 * a * a * a * RHO;
        let e1 = (mass * G / (kf * a * a)).sqrt();
        Grain { kq, mass, e1 }
    }

    /// The Stokes drag rate `6 pi eta a / m`, 1/s.
    fn drag(&self, eta: f64) -> Dd {
        Dd::PI * 6.0 * eta * A / self.mass
    }
}

/// The first flight of the letter's grain, from the model: lift-off at
/// `t_L = asin(E1 / E0) / w` with the charge `q = kq a^2 E(t_L) = kq a^2
/// E1`, from `z = a` at rest, `b = q E0 / m`; the first contact is the
/// earlier of the top (`H - a`, rising) and the bottom (`a`, falling).
/// Returns `t_L`, the reference hit with its kind, and the apex height.
fn letter_first_flight(gamma: f64) -> (Dd, EventKind, Hit, Dd) {
    let grain = Grain::copper();
    let (e0, f) = (3.0854e5, 40.0);
    let s = grain.e1 / e0;
    let theta = s.asin();
    let w = Dd::TAU * f;
    let t_lift = theta / w;
    let q = grain.kq * A * A * grain.e1;
    let b = q * e0 / grain.mass;
    // The f64 inputs of the reference: rounding b, w, gamma and the phase
    // to f64 moves the flight by 1e-16 relative, far below the 1e-12
    // checked.
    let ode = Ode {
        gamma,
        gravity: G,
        electric: b.to_f64(),
        omega: w.to_f64(),
        sin0: s.to_f64(),
        cos0: (Dd::ONE - s * s).sqrt().to_f64(),
    };
    let reference = Reference::new(ode);
    let top = reference.crossing(A, 0.0, H - A, Direction::Up, 1.0);
    let bottom = reference.crossing(A, 0.0, A, Direction::Down, 1.0);
    let (kind, hit) = match (top, bottom) {
        (Some(t), Some(b)) if t.time < b.time => (EventKind::Top, t),
        (Some(t), None) => (EventKind::Top, t),
        (_, Some(b)) => (EventKind::Bottom, b),
        (None, None) => panic!("the first flight never ends"),
    };
    assert!(!hit.graze, "{hit:?}");
    let turn = reference.apex(A, 0.0, 1.0).expect("the grain turns");
    let apex = reference.states(A, 0.0, &[turn.time.to_f64()])[0].0;
    (t_lift, kind, hit, apex)
}

/// The whole engine, one copper grain in the letter's cell in air. The
/// lift-off instant is that of vacuum (E1 is a static threshold: drag acts
/// only on a moving grain), and the first flight ends where and when the
/// reference integration of the same flight says, at the speed it says,
/// to 1e-12 relative (the engine's round-off, ~1e-15, and the f64 inputs,
/// ~1e-16, are far below). Drag makes that flight slower: a lower apex
/// and a softer landing than in vacuum, which with the lower apex comes
/// sooner; the vacuum flight is checked against the same reference with
/// `gamma = 0`.
#[test]
fn letter_grain_first_flight_in_air() {
    let grain = Grain::copper();
    let gamma = grain.drag(AIR).to_f64();
    // 2 a^2 rho / (9 eta) = 34 ms Stokes time.
    assert!((gamma - 9.0 * AIR / (2.0 * A * A * RHO)).abs() < 1e-13 * gamma);

    // LETTER is the shipped scene, word for word.
    let shipped =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/letter-single-grain.toml");
    let shipped = std::fs::read_to_string(shipped).expect("letter-single-grain.toml");
    assert_eq!(
        LETTER.trim(),
        shipped.trim(),
        "LETTER is a copy of the scene file"
    );

    let air = first_events(&in_air(LETTER), 2);
    let vacuum = first_events(LETTER, 2);
    let (t_lift, kind, hit, apex) = letter_first_flight(gamma);
    let (_, kind_vac, hit_vac, apex_vac) = letter_first_flight(0.0);

    // Lift-off: t_L = asin(E1 / E0) / (2 pi f), the same with and without
    // drag.
    let t_l = (common::e1() / 3.0854e5).asin() / (2.0 * PI * 40.0);
    assert!((t_lift.to_f64() - t_l).abs() <= 1e-14 * t_l);
    for events in [&air, &vacuum] {
        assert_eq!(events[0].kind, EventKind::Liftoff);
        common::assert_time(events[0].time, t_l);
    }
    assert_eq!(
        air[0].time, vacuum[0].time,
        "drag does not move the lift-off"
    );

    for (events, kind, hit, what) in [
        (&air, kind, hit, "air"),
        (&vacuum, kind_vac, hit_vac, "vacuum"),
    ] {
        let arrival = (t_lift + hit.time).to_f64();
        let speed = hit.velocity.to_f64().abs();
        assert_eq!(events[1].kind, kind, "{what}: {:?}", events[1]);
        let dt = (events[1].time - arrival).abs() / arrival;
        let dv = (events[1].normal_speed - speed).abs() / speed;
        assert!(
            dt <= 1e-12,
            "{what}: arrival {} vs {arrival} ({dt:e})",
            events[1].time
        );
        assert!(
            dv <= 1e-12,
            "{what}: speed {} vs {speed} ({dv:e})",
            events[1].normal_speed
        );
        eprintln!("letter, {what}: {kind:?} at {arrival} s, {speed} m/s; errors {dt:e}, {dv:e}");
    }
    // At 40 Hz the grain falls back (above the grazing frequency 17 Hz).
    assert_eq!(kind, EventKind::Bottom);
    assert_eq!(kind_vac, EventKind::Bottom);
    // Slower in air: drag takes energy all the way, so the grain rises
    // less high and lands softer than in vacuum; and because its apex is
    // lower it comes back sooner (the reference: 18.85 ms against 19.34
    // ms after t = 0). The engine must order the two flights as the
    // reference does.
    assert!(
        apex < apex_vac,
        "apex {apex:?} in air, {apex_vac:?} in vacuum"
    );
    assert!(hit.velocity.abs() < hit_vac.velocity.abs());
    assert!(air[1].normal_speed < vacuum[1].normal_speed);
    assert!(hit.time < hit_vac.time, "{hit:?} {hit_vac:?}");
    assert!(air[1].time < vacuum[1].time);
}

/// Every flight of a three-second run of the letter's grain in air, each
/// from the engine's own record of its start (time, height, vertical
/// velocity, charge and mass: `b = q E0 / m`, the field phase `2 pi f t`
/// of that time in double-double), against the reference flight from
/// that anchor: the next contact is the plate, the time (to `1e-12` of the
/// flight time, plus round-off of the absolute time) and the speed (to
/// `1e-12`) the reference says. In between, docs/model.md's rules: a
/// bottom rebound at `e` times the impact speed, a settle only below the
/// settle speed with `|E| < E1`, and the lift-off after it at the next
/// `|E| = E1`.
#[test]
fn letter_grain_every_flight_in_air() {
    let text = in_air(&LETTER.replace("duration = 10.0", "duration = 3.0"));
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = edgran::scene::from_toml_str(&text, "letter in air", dir, &[]).expect("scene");
    let mut sim = Simulation::new(&scene).expect("simulation");
    let mut out = Events::default();
    sim.run(&mut out, &mut Unmonitored).expect("run");
    let events = out.0;

    let grain = Grain::copper();
    let gamma = grain.drag(AIR).to_f64();
    let (e0, e, settle) = (3.0854e5, 0.9, 1e-3);
    let w = Dd::TAU * 40.0;
    let s = (grain.e1 / e0).to_f64();
    let (mut flights, mut settles) = (0, 0);
    let (mut worst_time, mut worst_speed): (f64, f64) = (0.0, 0.0);
    for k in 0..events.len() - 1 {
        let (ev, next) = (&events[k], &events[k + 1]);
        let what = format!("event {k} {ev:?}, then {next:?}");
        let field = e0 * (w * ev.time).sin_cos().0.to_f64();
        match ev.kind {
            EventKind::Settle => {
                assert!(
                    e * ev.normal_speed < settle && field.abs() < s * e0,
                    "{what}"
                );
                assert_eq!(next.kind, EventKind::Liftoff, "{what}");
                let liftoff = common::next_liftoff(ev.time, e0, 40.0, 0.0, grain.e1.to_f64());
                common::assert_time(next.time, liftoff);
                settles += 1;
                continue;
            }
            EventKind::Bottom => {
                let rebound = e * ev.normal_speed;
                assert!(rebound >= settle || field.abs() >= s * e0, "{what}");
                assert!((ev.velocity.z - rebound).abs() <= 1e-12 * rebound, "{what}");
            }
            EventKind::Top | EventKind::Liftoff => {}
            other => panic!("{what}: {other:?} in a lone-grain run"),
        }
        let (sin0, cos0) = (w * ev.time).sin_cos();
        let ode = Ode {
            gamma,
            gravity: G,
            electric: (Dd::from_f64(ev.charge) * e0 / ev.mass).to_f64(),
            omega: w.to_f64(),
            sin0: sin0.to_f64(),
            cos0: cos0.to_f64(),
        };
        let reference = Reference::new(ode);
        let (z0, v0) = (ev.position.z, ev.velocity.z);
        let top = reference.crossing(z0, v0, H - A, Direction::Up, 1.0);
        let bottom = reference.crossing(z0, v0, A, Direction::Down, 1.0);
        let (kind, hit) = match (top, bottom) {
            (Some(t), Some(b)) if t.time < b.time => (EventKind::Top, t),
            (Some(t), None) => (EventKind::Top, t),
            (_, Some(b)) => (EventKind::Bottom, b),
            (None, None) => panic!("{what}: the flight never ends"),
        };
        assert!(
            next.kind == kind || (kind == EventKind::Bottom && next.kind == EventKind::Settle),
            "{what}: the reference lands at {kind:?}"
        );
        let t = hit.time.to_f64();
        let speed = hit.velocity.to_f64().abs();
        // Round-off of the absolute event time (the engine polishes to 4
        // ulps of it) moves the arrival by up to 8 ulps of that time, and
        // the speed by the acceleration times that.
        let ulps = 8.0 * f64::EPSILON * next.time;
        let dt = (next.time - ev.time - t).abs();
        assert!(
            dt <= 1e-12 * t + ulps,
            "{what}: flight time {} vs {t} s",
            next.time - ev.time
        );
        let acc = ode.electric.abs() + G + gamma * speed;
        let dv = (next.normal_speed - speed).abs();
        assert!(
            dv <= 1e-12 * speed + acc * ulps,
            "{what}: speed {} vs {speed}",
            next.normal_speed
        );
        worst_time = worst_time.max(dt / (f64::EPSILON * next.time));
        worst_speed = worst_speed.max(dv / speed);
        flights += 1;
    }
    // The grain bounces for the whole run (it does not settle in 3 s) and
    // reaches the top plate now and then: both kinds of flight are checked.
    let tops = events.iter().filter(|e| e.kind == EventKind::Top).count();
    assert!(
        flights > 100 && tops > 10,
        "{flights} flights, {tops} top hits"
    );
    eprintln!(
        "letter in air: {flights} flights, {settles} settles, worst flight time \
         {worst_time:.1} ulps of the event time, speed {worst_speed:e}"
    );
}

// ---------------------------------------------------------------------------
// c. The DC shuttle in air
// ---------------------------------------------------------------------------

/// One leg of the shuttle: a flight from a plate contact at speed `u`
/// towards the other one under the constant acceleration `a_el - g` (up,
/// charge `+q`) or `a_el + g` (down, charge `-q`), with drag; returns the
/// flight time and the arrival speed from the reference.
struct Shuttle {
    up: Reference,
    down: Reference,
    e: f64,
    a: f64,
    h: f64,
}

impl Shuttle {
    fn leg(&self, going_up: bool, u: Dd) -> (Dd, Dd) {
        let (lo, hi) = (Dd::from_f64(self.a), Dd::from_f64(self.h - self.a));
        let hit = if going_up {
            self.up.crossing_dd(lo, u, hi, -1.0, 1.0)
        } else {
            self.down.crossing_dd(hi, -u, lo, 1.0, 1.0)
        }
        .expect("the shuttle reaches the other plate");
        assert!(!hit.graze);
        (hit.time, hit.velocity.abs())
    }
}

/// The DC shuttle (data/scenes/dc-shuttle.toml) in air. With restitution
/// `e` at both plates, the rebound speeds obey the map `u -> e v_top(u)`
/// (up) and `w -> e v_bottom(w)` (down), each arrival from the reference
/// flight under drag. Its period-2 fixed point is found here by iterating
/// the map to convergence (`1e-28`: the map contracts by at least `e^2 =
/// 0.64` per cycle); the engine's last full cycle must have its flight
/// times and arrival speeds, and every event of the run, transient
/// included, must be the map's from rest (lift-off at once at `t = 0`,
/// `E0 = 2 E1`), to 1e-10 relative: the engine's times accumulate
/// round-off over ~300 events (`~1e-14`), far below.
#[test]
fn dc_shuttle_in_air() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/dc-shuttle.toml");
    let text = in_air(&std::fs::read_to_string(&path).expect("dc-shuttle.toml"));
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = edgran::scene::from_toml_str(&text, "dc shuttle in air", dir, &[]).expect("scene");
    assert_eq!(scene.grains.radius, A);
    assert_eq!(scene.grains.density, RHO);
    assert_eq!(scene.field.frequency, 0.0, "a DC scene");
    let (e0, e, h) = (
        scene.field.amplitude,
        scene.contact.plate_restitution,
        scene.cell.gap,
    );
    let duration = scene.run.duration;

    // q = kq a^2 E0 after the bottom plate, -q after the top; the electric
    // acceleration q E0 / m pushes up after the bottom and down after the
    // top.
    let grain = Grain::copper();
    let q = grain.kq * A * A * e0;
    let a_el = (q * e0 / grain.mass).to_f64();
    let gamma = grain.drag(AIR).to_f64();
    assert!(a_el > G, "E0 = 2 E1 lifts");
    let shuttle = Shuttle {
        up: Reference::new(Ode::dc(gamma, a_el)),
        down: Reference::new(Ode::dc(gamma, -a_el)),
        e,
        a: A,
        h,
    };

    // The constant-force flight has a closed form, v(T) = A / gamma + (u -
    // A / gamma) e^{-gamma T} along the motion: a second check of the
    // reference (f64, round-off).
    for (going_up, acc) in [(true, a_el - G), (false, a_el + G)] {
        for u in [0.0, 0.05, 0.2] {
            let (t, v) = shuttle.leg(going_up, Dd::from_f64(u));
            let (t, v) = (t.to_f64(), v.to_f64());
            // ([`constant_force`], free of cancellation), and the distance
            // it gives is the travel L = H - 2a; both to a few ulps.
            let (l, closed) = constant_force(gamma, acc, 0.0, u, t);
            assert!(
                (v - closed).abs() <= 1e-14 * v,
                "{going_up} {u}: {v} vs {closed}"
            );
            assert!(
                (l - (h - 2.0 * A)).abs() <= 1e-14 * h,
                "{going_up} {u}: {l}"
            );
        }
    }

    // The fixed point, by iteration from rest.
    let (mut u, mut last) = (Dd::ZERO, Dd::from_f64(-1.0));
    let mut cycles = 0;
    let (mut t_up, mut t_down, mut v_top, mut v_bottom) = (Dd::ZERO, Dd::ZERO, Dd::ZERO, Dd::ZERO);
    while gap(u, last) > 1e-28 * u.hi.abs().max(1e-300) {
        last = u;
        let (t1, v1) = shuttle.leg(true, u);
        let (t2, v2) = shuttle.leg(false, v1 * shuttle.e);
        (t_up, v_top, t_down, v_bottom) = (t1, v1, t2, v2);
        u = v2 * shuttle.e;
        cycles += 1;
        assert!(cycles < 1000, "the map does not converge");
    }
    let u_star = u;
    let w_star = v_top * e;
    // Vacuum for comparison (docs/model.md's closed form): drag slows the
    // shuttle.
    let (up, down, l) = (a_el - G, a_el + G, h - 2.0 * A);
    let e2 = e * e;
    let u_vac = (2.0 * e2 * l * (down + e2 * up) / (1.0 - e2 * e2)).sqrt();
    assert!(u_star.to_f64() < u_vac, "{u_star:?} vs vacuum {u_vac}");

    let scene_events = {
        let mut sim = Simulation::new(&scene).expect("simulation");
        let mut out = Events::default();
        sim.run(&mut out, &mut Unmonitored).expect("run");
        out.0
    };
    let events = &scene_events;
    assert!(events.len() > 200, "{} events", events.len());
    assert_eq!(events[0].kind, EventKind::Liftoff);
    assert_eq!(events[0].time, 0.0, "DC above E1 lifts at once");

    // The whole run against the map from rest.
    let rel = |got: f64, want: Dd| ((got - want.to_f64()) / want.to_f64()).abs();
    let (mut t, mut speed) = (Dd::ZERO, Dd::ZERO);
    let mut worst: f64 = 0.0;
    for (k, ev) in events.iter().enumerate().skip(1) {
        let going_up = k % 2 == 1;
        let (dt, arrival) = shuttle.leg(going_up, speed);
        t = t + dt;
        speed = arrival * e;
        let kind = if going_up {
            EventKind::Top
        } else {
            EventKind::Bottom
        };
        assert_eq!(ev.kind, kind, "event {k} at {}", ev.time);
        for (what, got, want) in [
            ("time", ev.time, t),
            ("impact speed", ev.normal_speed, arrival),
            ("rebound", ev.velocity.z.abs(), speed),
        ] {
            let err = rel(got, want);
            assert!(
                err <= 1e-10,
                "event {k}: {what} {got} vs {want:?} ({err:e})"
            );
            worst = worst.max(err);
        }
    }
    // The run ends before the map's next hit.
    let (dt, _) = shuttle.leg(events.len() % 2 == 1, speed);
    assert!((t + dt).to_f64() > duration);

    // Steady state: the last full cycle against the fixed point.
    let last_top = (1..events.len() - 1)
        .rev()
        .find(|&k| events[k].kind == EventKind::Top)
        .expect("top hits");
    let (before, top, after) = (events[last_top - 1], events[last_top], events[last_top + 1]);
    for (what, got, want) in [
        ("steady up flight", top.time - before.time, t_up),
        ("steady down flight", after.time - top.time, t_down),
        ("steady top impact speed", top.normal_speed, v_top),
        ("steady bottom impact speed", after.normal_speed, v_bottom),
        ("steady bottom rebound", after.velocity.z, u_star),
        ("steady top rebound", -top.velocity.z, w_star),
    ] {
        let err = rel(got, want);
        assert!(err <= 1e-10, "{what}: {got} vs {want:?} ({err:e})");
        worst = worst.max(err);
    }
    eprintln!(
        "dc shuttle in air: {} events, fixed point after {cycles} cycles: \
         up {:e} s, down {:e} s, worst {worst:e}",
        events.len(),
        t_up.to_f64(),
        t_down.to_f64()
    );
}
