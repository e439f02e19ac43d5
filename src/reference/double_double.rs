//! A high-precision reference for one grain between the plates: the
//! closed-form flight of docs/model.md ("Flight") evaluated in double-double
//! arithmetic ([`dd`](crate::numerics::dd)), with plate hits bracketed by a certified marching
//! scan and bisected to far below one `f64` ulp, and the charge,
//! restitution, settling and lift-off rules of docs/model.md applied at each
//! event.
//!
//! Owns nothing the engine uses: it shares no code with
//! [`crate::numerics::roots`], [`crate::model::trajectory`] or [`crate::engine`], so the
//! accuracy study ([`crate::analysis::accuracy`]) measures the engine
//! against an independent computation. It reads the scene's numbers and
//! the model constants of [`crate::model::constants`] (the inputs), nothing else.
//!
//! # The hit search
//!
//! While flying, `|z''| <= A = |b| + g` (`b = q E0 / m`), so in a time `s`
//! the gap `d` to a plate can close by at most `u s + A s^2 / 2` (`u` the
//! approach speed). The scan steps by 0.99 times the root of that bound,
//! which can never pass a contact, and converges quadratically onto one.
//! Steps shorter than [`PROBE_STEP`] are replaced by a probe of that length:
//! only a graze deeper than nothing but shallower than `A PROBE_STEP^2 / 8`
//! (below `1e-22` m here) could be missed that way. A sign change of the
//! gap is then bisected in double-double to [`BISECTION_WIDTH`] relative.
//! The first step off a plate uses the bound from that plate's side:
//! `d >= u T - A T^2 / 2` (rebound speed `u > 0`) or, after a lift-off
//! from rest, `d >= a0 T^2 / 2 - J T^3 / 6` with `a0 = z''(0) > 0` and
//! `J = |b| w` bounding `|z'''|`.

use crate::error::{Error, Result};
use crate::model::constants::{charge_coefficient, contact_force_coefficient, EPS0, ZETA3};
use crate::model::events::EventKind;
use crate::numerics::dd::Dd;
use crate::scene::{Scene, Walls};

/// Shortest scan step, s (see the module documentation).
pub const PROBE_STEP: f64 = 1e-13;

/// Bisection stops when the bracket is this fraction of `max(t, 1 s)`.
pub const BISECTION_WIDTH: f64 = 1e-30;

/// One event of the reference: its time in double-double and the normal
/// approach speed just before it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceEvent {
    /// Event time, s.
    pub time: Dd,
    /// `liftoff`, `bottom`, `settle` or `top`.
    pub kind: EventKind,
    /// Normal approach speed just before, m/s (0 for lift-off).
    pub normal_speed: f64,
}

/// What the grain is doing between events.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// Resting on the bottom plate since `since`.
    Resting { since: Dd },
    /// Flying from the anchor `t0` with height, velocity and charge.
    Flying { t0: Dd, z0: Dd, v0: Dd, charge: Dd },
}

/// Which plate a hit is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Plate {
    Bottom,
    Top,
}

/// The double-double single-grain simulation.
#[derive(Debug, Clone)]
pub struct SingleGrainReference {
    radius: Dd,
    top_contact: Dd,
    mass: Dd,
    gravity: Dd,
    restitution: Dd,
    settle_speed: Dd,
    amplitude: Dd,
    frequency: Dd,
    phase: Dd,
    omega: Dd,
    kq: Dd,
    kf: Dd,
    state: Phase,
}

/// `kq = (2 pi^3 / 3) eps0` in double-double.
fn charge_coefficient_dd() -> Dd {
    Dd::PI * Dd::PI * Dd::PI * 2.0 / 3.0 * EPS0
}

/// `kF = 4 pi eps0 (zeta3 + 1/6)` in double-double.
fn contact_force_coefficient_dd() -> Dd {
    Dd::PI * 4.0 * EPS0 * (Dd::from_f64(ZETA3) + Dd::ONE / 6.0)
}

/// The isolated lift-off field of docs/model.md,
/// `E1 = sqrt(rho g a / (3 eps0 (zeta3 + 1/6)))`, in double-double.
pub fn isolated_liftoff_field_dd(density: f64, gravity: f64, radius: f64) -> Dd {
    (Dd::from_f64(density) * gravity * radius
        / (Dd::from_f64(3.0) * EPS0 * (Dd::from_f64(ZETA3) + Dd::ONE / 6.0)))
        .sqrt()
}

impl SingleGrainReference {
    /// The reference of a scene with one grain between plates, an AC field
    /// and gravity (the cases the accuracy study needs); other scenes are
    /// errors naming the key.
    pub fn new(scene: &Scene) -> Result<Self> {
        let init = scene.initial_grains()?;
        if init.len() != 1 {
            return Err(Error::scene(
                "grains.count",
                format!(
                    "the double-double reference follows exactly one grain, the scene has {}",
                    init.len()
                ),
            ));
        }
        if scene.cell.walls != Walls::Plates {
            return Err(Error::scene(
                "cell.walls",
                "the double-double reference needs plates",
            ));
        }
        if !scene.medium.is_vacuum() {
            return Err(Error::scene(
                "medium.viscosity",
                "the double-double reference follows the vacuum flight: drag is not in it",
            ));
        }
        if scene.field.frequency <= 0.0 || scene.field.amplitude == 0.0 {
            return Err(Error::scene(
                "field.frequency",
                "the double-double reference needs an AC field (frequency > 0, amplitude != 0)",
            ));
        }
        if scene.physics.gravity <= 0.0 {
            return Err(Error::scene(
                "physics.gravity",
                "the double-double reference needs gravity > 0",
            ));
        }
        if scene.screening.enabled {
            return Err(Error::scene(
                "screening.enabled",
                "one grain has no neighbours: turn screening off for the reference",
            ));
        }
        let g0 = &init[0];
        let radius = Dd::from_f64(g0.radius);
        let mass = Dd::PI * 4.0 / 3.0 * g0.radius * g0.radius * g0.radius * g0.density;
        let frequency = Dd::from_f64(scene.field.frequency);
        let mut reference = SingleGrainReference {
            radius,
            top_contact: Dd::from_f64(scene.cell.gap) - radius,
            mass,
            gravity: Dd::from_f64(scene.physics.gravity),
            restitution: Dd::from_f64(scene.contact.plate_restitution),
            settle_speed: Dd::from_f64(scene.contact.settle_speed),
            amplitude: Dd::from_f64(scene.field.amplitude),
            frequency,
            phase: Dd::from_f64(scene.field.phase),
            omega: Dd::TAU * frequency,
            kq: charge_coefficient_dd(),
            kf: contact_force_coefficient_dd(),
            state: Phase::Resting { since: Dd::ZERO },
        };
        // Same rule as the engine's initial placement: z = a and v = 0 rests.
        let rests = g0.position.z == g0.radius && g0.velocity.z == 0.0;
        if !rests {
            reference.state = Phase::Flying {
                t0: Dd::ZERO,
                z0: Dd::from_f64(g0.position.z),
                v0: Dd::from_f64(g0.velocity.z),
                charge: Dd::from_f64(g0.charge.unwrap_or(0.0)),
            };
        }
        // The f64 constants of the engine are inputs only to check that the
        // double-double ones are the same numbers.
        debug_assert!((reference.kq.to_f64() / charge_coefficient() - 1.0).abs() < 1e-15);
        debug_assert!((reference.kf.to_f64() / contact_force_coefficient() - 1.0).abs() < 1e-15);
        Ok(reference)
    }

    /// Field phase `2 pi frac(f t) + phi` at `t`.
    fn phase_at(&self, t: Dd) -> Dd {
        let cycles = self.frequency * t;
        Dd::TAU * (cycles - cycles.floor()) + self.phase
    }

    /// `E(t)`, V/m.
    pub fn field_at(&self, t: Dd) -> Dd {
        self.amplitude * self.phase_at(t).sin_cos().0
    }

    /// The lift-off field of the isolated grain, `sqrt(m g / (kF a^2))`.
    pub fn liftoff_field(&self) -> Dd {
        (self.mass * self.gravity / (self.kf * self.radius.square())).sqrt()
    }

    /// True when the contact force beats gravity at field `e`.
    fn lifts(&self, e: Dd) -> bool {
        self.kf * self.radius.square() * e.square() >= self.mass * self.gravity
    }

    /// The first instant `t >= now` with `|E(t)| >= E_th`, if the field
    /// ever gets there (docs/model.md, "Lift-off").
    pub fn liftoff_time(&self, now: Dd) -> Option<Dd> {
        let threshold = self.liftoff_field();
        let e0 = self.amplitude.abs();
        if threshold > e0 {
            return None;
        }
        if self.field_at(now).abs() >= threshold {
            return Some(now);
        }
        let rise = (threshold / e0).asin();
        let theta = self.phase_at(now);
        let theta = theta - Dd::PI * (theta / Dd::PI).floor();
        let target = if theta < rise { rise } else { Dd::PI + rise };
        Some(now + (target - theta) / self.omega)
    }

    /// Height and vertical velocity at `t` of the flight anchored at `t0`.
    fn flight_state(&self, t0: Dd, z0: Dd, v0: Dd, charge: Dd, t: Dd) -> (Dd, Dd) {
        let dt = t - t0;
        let (s0, c0) = self.phase_at(t0).sin_cos();
        let (s, c) = self.phase_at(t).sin_cos();
        let b = charge * self.amplitude / self.mass;
        let w = self.omega;
        let z = z0 + v0 * dt - self.gravity * dt.square() / 2.0
            + b / w.square() * (s0 - s + w * dt * c0);
        let v = v0 - self.gravity * dt + b / w * (c0 - c);
        (z, v)
    }

    /// Advances to the next event no later than `horizon` (s) and returns
    /// it; `None` when nothing happens before `horizon`.
    pub fn next_event(&mut self, horizon: f64) -> Option<ReferenceEvent> {
        match self.state {
            Phase::Resting { since } => {
                let t = self.liftoff_time(since)?;
                if t.to_f64() > horizon {
                    return None;
                }
                self.state = Phase::Flying {
                    t0: t,
                    z0: self.radius,
                    v0: Dd::ZERO,
                    charge: self.kq * self.radius.square() * self.field_at(t),
                };
                Some(ReferenceEvent {
                    time: t,
                    kind: EventKind::Liftoff,
                    normal_speed: 0.0,
                })
            }
            Phase::Flying { t0, z0, v0, charge } => {
                let (t, plate) = self.next_plate_hit(t0, z0, v0, charge, horizon)?;
                let (_, v) = self.flight_state(t0, z0, v0, charge, t);
                let e = self.field_at(t);
                let speed = v.abs();
                let rebound = self.restitution * speed;
                let a2 = self.radius.square();
                let kind = match plate {
                    Plate::Top => {
                        self.state = Phase::Flying {
                            t0: t,
                            z0: self.top_contact,
                            v0: -rebound,
                            charge: -(self.kq * a2 * e),
                        };
                        EventKind::Top
                    }
                    Plate::Bottom if rebound < self.settle_speed && !self.lifts(e) => {
                        self.state = Phase::Resting { since: t };
                        EventKind::Settle
                    }
                    Plate::Bottom => {
                        self.state = Phase::Flying {
                            t0: t,
                            z0: self.radius,
                            v0: rebound,
                            charge: self.kq * a2 * e,
                        };
                        EventKind::Bottom
                    }
                };
                Some(ReferenceEvent {
                    time: t,
                    kind,
                    normal_speed: speed.to_f64(),
                })
            }
        }
    }

    /// The first plate hit of a flight, bracketed and bisected (see the
    /// module documentation).
    fn next_plate_hit(
        &self,
        t0: Dd,
        z0: Dd,
        v0: Dd,
        charge: Dd,
        horizon: f64,
    ) -> Option<(Dd, Plate)> {
        let b = (charge * self.amplitude / self.mass).to_f64();
        let g = self.gravity.to_f64();
        let w = self.omega.to_f64();
        let acc_bound = (b.abs() + g) * (1.0 + 1e-9);
        let jerk_bound = b.abs() * w * (1.0 + 1e-9);
        let gaps = |t: Dd| {
            let (z, v) = self.flight_state(t0, z0, v0, charge, t);
            (
                (z - self.radius).to_f64(),
                (self.top_contact - z).to_f64(),
                v,
            )
        };
        // The first step off the plate the flight starts on (if any).
        let mut step = self.first_step(t0, z0, v0, b, g, [acc_bound, jerk_bound])?;
        let mut before = Dd::ZERO;
        let mut elapsed = Dd::from_f64(step);
        loop {
            let t = t0 + elapsed;
            if t.to_f64() > horizon {
                return None;
            }
            let (bottom_gap, top_gap, v) = gaps(t);
            let crossed = if bottom_gap <= 0.0 {
                Some(Plate::Bottom)
            } else if top_gap <= 0.0 {
                Some(Plate::Top)
            } else {
                None
            };
            if let Some(plate) = crossed {
                return Some((bisect_hit(&gaps, plate, t0, [before, elapsed]), plate));
            }
            let v = v.to_f64();
            step =
                0.99 * safe_step(bottom_gap, -v, acc_bound).min(safe_step(top_gap, v, acc_bound));
            before = elapsed;
            elapsed = elapsed + step.max(PROBE_STEP);
        }
    }

    /// The first step of a flight that starts on a plate (0 off the
    /// plates): while the speed away from the plate, or else the
    /// acceleration away from it, keeps it off, by the bounds `[acc, jerk]`
    /// on the acceleration and the jerk. `None` when the flight is pressed
    /// onto the plate it starts on and cannot leave.
    fn first_step(
        &self,
        t0: Dd,
        z0: Dd,
        v0: Dd,
        b: f64,
        g: f64,
        [acc_bound, jerk_bound]: [f64; 2],
    ) -> Option<f64> {
        let on_bottom = z0 == self.radius;
        let on_top = z0 == self.top_contact;
        if !(on_bottom || on_top) {
            return Some(0.0);
        }
        let sign = if on_bottom { 1.0 } else { -1.0 };
        let away_speed = sign * v0.to_f64();
        let (s0, _) = self.phase_at(t0).sin_cos();
        let away_acc = sign * (b * s0.to_f64() - g);
        if away_speed > 0.0 {
            Some(away_speed / acc_bound)
        } else if away_acc > 0.0 && jerk_bound > 0.0 {
            Some(away_acc / jerk_bound)
        } else {
            // Pressed onto the plate it starts on: it cannot leave.
            None
        }
    }

    /// Events until `plate_hits` plate hits (`bottom`, `settle`, `top`)
    /// have happened or the time passes `end`, lift-offs included.
    pub fn events(&mut self, plate_hits: usize, end: f64) -> Vec<ReferenceEvent> {
        let mut out = Vec::new();
        let mut hits = 0;
        while hits < plate_hits {
            let Some(e) = self.next_event(end) else { break };
            if e.kind != EventKind::Liftoff {
                hits += 1;
            }
            out.push(e);
        }
        out
    }
}

/// The hit of `plate` bisected on its gap (from `gaps(t)`: bottom gap, top
/// gap, velocity), which is `> 0` at `t0 + before` and `<= 0` at `t0 +
/// elapsed`, to [`BISECTION_WIDTH`] of the time.
fn bisect_hit(
    gaps: &impl Fn(Dd) -> (f64, f64, Dd),
    plate: Plate,
    t0: Dd,
    [before, elapsed]: [Dd; 2],
) -> Dd {
    let t = t0 + elapsed;
    let (mut lo, mut hi) = (before, elapsed);
    let width = BISECTION_WIDTH * t.to_f64().abs().max(1.0);
    while (hi - lo).to_f64() > width {
        let mid = (lo + hi) / 2.0;
        let (bg, tg, _) = gaps(t0 + mid);
        let gap = if plate == Plate::Bottom { bg } else { tg };
        if gap > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    t0 + (lo + hi) / 2.0
}

/// The time a flight surely stays off a plate `gap` away that it
/// approaches at `approach`, under accelerations bounded by `acc_bound`:
/// the root of `A s^2 / 2 + approach s = gap`, without cancellation.
fn safe_step(gap: f64, approach: f64, acc_bound: f64) -> f64 {
    let root = (approach * approach + 2.0 * acc_bound * gap).sqrt();
    if approach > 0.0 {
        2.0 * gap / (approach + root)
    } else {
        (root - approach) / acc_bound
    }
}
