//! The double-double reference ([`edgran::reference`]) against an
//! independent computation at 320 bits (the `astro-float` crate, correctly
//! rounded arithmetic and functions): the lift-off field, the field, and a
//! chain of lift-offs and plate hits of one grain in the letter's cell,
//! each to the precision the reference claims: 1e-30 relative for the
//! fields, and for event times twice its bisection width
//! (`BISECTION_WIDTH = 1e-30` of `max(t, 1 s)`).
//!
//! The expected values come from the model's closed forms evaluated here:
//! the flight `z(t) = z0 + v0 T - g T^2 / 2 + (b / w^2) (sin th0 - sin th +
//! w T cos th0)` (`T = t - t0`, `th = w t + phi`, `b = q E0 / m`), the
//! lift-off threshold `E_th = sqrt(m g / (kF a^2))` with `kF = 4 pi eps0
//! (zeta3 + 1/6)`, the charge `q = kq a^2 E` with `kq = (2 pi^3 / 3) eps0`,
//! restitution and settling. The f64 inputs (the scene's numbers, `EPS0`,
//! `ZETA3`) are taken as exact; the reference takes them so too. Only the
//! choice of which root is the next hit (the reference's certified scan)
//! is taken from the reference: Newton's method at 320 bits starts at its
//! time and must land within the tolerance.

use astro_float::{BigFloat, Consts, RoundingMode};
use edgran::model::constants::{EPS0, ZETA3};
use edgran::model::events::EventKind;
use edgran::numerics::dd::Dd;
use edgran::reference::{isolated_liftoff_field_dd, SingleGrainReference};
use edgran::scene::{self, Scene};
use std::cell::RefCell;
use std::ops::{Add, Div, Mul, Neg, Sub};
use std::path::Path;

/// Bits of the independent computation.
const BITS: usize = 320;
const RM: RoundingMode = RoundingMode::ToEven;

thread_local! {
    static CONSTS: RefCell<Consts> = RefCell::new(Consts::new().expect("astro-float constants"));
}

/// A 320-bit number with the operators of arithmetic.
#[derive(Debug, Clone)]
struct X(BigFloat);

impl X {
    fn f(x: f64) -> X {
        X(BigFloat::from_f64(x, BITS))
    }
    /// The exact value `hi + lo` of a double-double.
    fn dd(x: Dd) -> X {
        X::f(x.hi) + X::f(x.lo)
    }
    fn pi() -> X {
        CONSTS.with(|c| X(c.borrow_mut().pi(BITS, RM)))
    }
    fn sin(&self) -> X {
        CONSTS.with(|c| X(self.0.sin(BITS, RM, &mut c.borrow_mut())))
    }
    fn cos(&self) -> X {
        CONSTS.with(|c| X(self.0.cos(BITS, RM, &mut c.borrow_mut())))
    }
    fn asin(&self) -> X {
        CONSTS.with(|c| X(self.0.asin(BITS, RM, &mut c.borrow_mut())))
    }
    fn sqrt(&self) -> X {
        X(self.0.sqrt(BITS, RM))
    }
    fn abs(&self) -> X {
        X(self.0.abs())
    }
    fn floor(&self) -> X {
        X(self.0.floor())
    }
    fn square(&self) -> X {
        self.clone() * self.clone()
    }
    /// The value to f64 precision (for messages and for tolerances).
    fn to_f64(&self) -> f64 {
        if self.0.is_zero() {
            return 0.0;
        }
        let s = self.0.to_string();
        s.parse().expect("a decimal number")
    }
}

macro_rules! binary {
    ($trait:ident, $method:ident) => {
        impl $trait for X {
            type Output = X;
            fn $method(self, rhs: X) -> X {
                X(self.0.$method(&rhs.0, BITS, RM))
            }
        }
        impl $trait<f64> for X {
            type Output = X;
            fn $method(self, rhs: f64) -> X {
                self.$method(X::f(rhs))
            }
        }
    };
}
binary!(Add, add);
binary!(Sub, sub);
binary!(Mul, mul);
binary!(Div, div);

impl Neg for X {
    type Output = X;
    fn neg(self) -> X {
        X(-self.0)
    }
}

/// `|got - want|`, s or V/m, to f64 precision.
fn distance(got: Dd, want: &X) -> f64 {
    (X::dd(got) - want.clone()).abs().to_f64()
}

fn letter(overrides: &[&str]) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/letter-single-grain.toml");
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    scene::load(&path, &o).expect("scene")
}

/// The model of one grain between the plates, at 320 bits.
struct Model {
    a: X,
    m: X,
    g: X,
    gap: X,
    e0: X,
    phi: X,
    w: X,
    kq: X,
    kf: X,
    restitution: X,
    settle_speed: X,
}

/// What the grain does after an event.
#[derive(Clone)]
enum State {
    Resting { since: X },
    Flying { t0: X, z0: X, v0: X, q: X },
}

impl Model {
    fn new(s: &Scene) -> Model {
        let pi = X::pi();
        let a = X::f(s.grains.radius);
        let m = pi.clone() * 4.0 / 3.0 * a.clone() * a.clone() * a.clone() * s.grains.density;
        let f = X::f(s.field.frequency);
        Model {
            m,
            g: X::f(s.physics.gravity),
            gap: X::f(s.cell.gap),
            e0: X::f(s.field.amplitude),
            phi: X::f(s.field.phase),
            w: pi.clone() * 2.0 * f,
            kq: pi.clone() * pi.clone() * pi.clone() * 2.0 / 3.0 * EPS0,
            kf: pi * 4.0 * EPS0 * (X::f(ZETA3) + X::f(1.0) / 6.0),
            restitution: X::f(s.contact.plate_restitution),
            settle_speed: X::f(s.contact.settle_speed),
            a,
        }
    }

    /// `E(t) = E0 sin(w t + phi)`.
    fn field(&self, t: &X) -> X {
        self.e0.clone() * (self.w.clone() * t.clone() + self.phi.clone()).sin()
    }

    /// `E_th = sqrt(m g / (kF a^2))`.
    fn threshold(&self) -> X {
        (self.m.clone() * self.g.clone() / (self.kf.clone() * self.a.square())).sqrt()
    }

    /// The first `t >= since` with `|E(t)| >= E_th`.
    fn liftoff(&self, since: &X) -> X {
        let th = self.threshold();
        let e = self.field(since).abs();
        if e.0 >= th.0 {
            return since.clone();
        }
        let rise = (th / self.e0.abs()).asin();
        // The phase modulo pi: |sin| has period pi.
        let pi = X::pi();
        let theta = self.w.clone() * since.clone() + self.phi.clone();
        let theta = theta.clone() - pi.clone() * (theta / pi.clone()).floor();
        let target = if theta.0 < rise.0 { rise } else { pi + rise };
        since.clone() + (target - theta) / self.w.clone()
    }

    /// Height and velocity at `t` of the flight from `(t0, z0, v0)` with charge `q`.
    fn flight(&self, t0: &X, z0: &X, v0: &X, q: &X, t: &X) -> (X, X) {
        let dt = t.clone() - t0.clone();
        let th0 = self.w.clone() * t0.clone() + self.phi.clone();
        let th = self.w.clone() * t.clone() + self.phi.clone();
        let b = q.clone() * self.e0.clone() / self.m.clone();
        let w = self.w.clone();
        let z = z0.clone() + v0.clone() * dt.clone() - self.g.clone() * dt.square() / 2.0
            + b.clone() / w.square() * (th0.sin() - th.sin() + w.clone() * dt.clone() * th0.cos());
        let v = v0.clone() - self.g.clone() * dt + b / w * (th0.cos() - th.cos());
        (z, v)
    }

    /// The root of `z(t) = contact` by Newton's method from `guess`.
    fn hit(&self, t0: &X, z0: &X, v0: &X, q: &X, contact: &X, guess: X) -> X {
        let mut t = guess;
        for _ in 0..12 {
            let (z, v) = self.flight(t0, z0, v0, q, &t);
            t = t - (z - contact.clone()) / v;
        }
        t
    }
}

#[test]
fn liftoff_field_and_field_agree_to_30_digits() {
    let s = letter(&[]);
    let model = Model::new(&s);
    let reference = SingleGrainReference::new(&s).expect("reference");
    let th = model.threshold();
    let rel = distance(reference.liftoff_field(), &th) / th.to_f64();
    assert!(rel < 1e-30, "E_th: relative difference {rel:e}");
    // docs: E1 = sqrt(rho g a / (3 eps0 (zeta3 + 1/6))), the same number.
    let e1 = isolated_liftoff_field_dd(s.grains.density, s.physics.gravity, s.grains.radius);
    let rel = distance(e1, &th) / th.to_f64();
    assert!(rel < 1e-30, "E1: relative difference {rel:e}");
    // The field over many periods (the reference reduces f t modulo 1).
    for &t in &[1e-4, 0.0123, 0.37, 2.5, 9.99, 123.456] {
        let want = model.field(&X::f(t));
        let got = reference.field_at(Dd::from_f64(t));
        let err = distance(got, &want) / s.field.amplitude;
        assert!(err < 1e-30, "E({t}): difference {err:e} E0");
    }
}

/// The reference's events against the model's, each computed at 320 bits
/// from the model's previous event.
fn check_chain(s: &Scene, events: usize, tolerance: f64) -> Vec<EventKind> {
    let model = Model::new(s);
    let mut reference = SingleGrainReference::new(s).expect("reference");
    let mut state = State::Resting { since: X::f(0.0) };
    let mut kinds = Vec::new();
    let top = model.gap.clone() - model.a.clone();
    for k in 0..events {
        let event = reference.next_event(1e3).expect("an event");
        let (want, speed) = match state.clone() {
            State::Resting { since } => {
                assert_eq!(event.kind, EventKind::Liftoff, "event {k}");
                let t = model.liftoff(&since);
                let q = model.kq.clone() * model.a.square() * model.field(&t);
                state = State::Flying {
                    t0: t.clone(),
                    z0: model.a.clone(),
                    v0: X::f(0.0),
                    q,
                };
                (t, X::f(0.0))
            }
            State::Flying { t0, z0, v0, q } => {
                let contact = if event.kind == EventKind::Top {
                    top.clone()
                } else {
                    model.a.clone()
                };
                let t = model.hit(&t0, &z0, &v0, &q, &contact, X::dd(event.time));
                let (_, v) = model.flight(&t0, &z0, &v0, &q, &t);
                let speed = v.abs();
                let rebound = model.restitution.clone() * speed.clone();
                let e = model.field(&t);
                let charge = model.kq.clone() * model.a.square() * e.clone();
                let lifts = (model.kf.clone() * model.a.square() * e.square()).0
                    >= (model.m.clone() * model.g.clone()).0;
                let want_kind = if event.kind == EventKind::Top {
                    state = State::Flying {
                        t0: t.clone(),
                        z0: top.clone(),
                        v0: -rebound,
                        q: -charge,
                    };
                    EventKind::Top
                } else if rebound.0 < model.settle_speed.0 && !lifts {
                    state = State::Resting { since: t.clone() };
                    EventKind::Settle
                } else {
                    state = State::Flying {
                        t0: t.clone(),
                        z0: model.a.clone(),
                        v0: rebound,
                        q: charge,
                    };
                    EventKind::Bottom
                };
                assert_eq!(event.kind, want_kind, "event {k}");
                (t, speed)
            }
        };
        let err = distance(event.time, &want);
        assert!(
            err < tolerance * want.to_f64().max(1.0),
            "event {k} ({:?}) at {:e} s: the reference is off by {err:e} s",
            event.kind,
            want.to_f64()
        );
        let speed = speed.to_f64();
        assert!(
            (event.normal_speed - speed).abs() <= 4.0 * f64::EPSILON * speed,
            "event {k}: speed {} vs {speed}",
            event.normal_speed
        );
        kinds.push(event.kind);
    }
    kinds
}

/// The tolerance on event times, relative to `max(t, 1 s)`: twice the
/// reference's bisection width (the differences seen are up to 0.9e-30).
const TIME_TOLERANCE: f64 = 2.0 * edgran::reference::double_double::BISECTION_WIDTH;

#[test]
fn plate_hits_of_the_letter_grain_agree_to_30_digits() {
    // 40 Hz, 1.5 E1: the first flight lands on the bottom plate; the
    // rebounds then reach the top.
    let kinds = check_chain(&letter(&[]), 12, TIME_TOLERANCE);
    assert_eq!(kinds[1], EventKind::Bottom, "{kinds:?}");
    assert!(kinds.contains(&EventKind::Top), "{kinds:?}");
}

#[test]
fn plate_hits_of_a_grain_crossing_the_gap_agree_to_30_digits() {
    // 10 Hz, 2.5 E1: the first flight crosses the gap to the top plate.
    let kinds = check_chain(
        &letter(&["field.frequency=10", "field.amplitude=5.14e5"]),
        12,
        TIME_TOLERANCE,
    );
    assert_eq!(kinds[1], EventKind::Top, "{kinds:?}");
}
