//! The fixed-step velocity-Verlet integrator (see the module docs of
//! [`crate::reference::timestep`] for the physics, the event rules and the limits).
//!
//! This file owns the stepper's state, its options and constants, and
//! the step (kick, drift, forces, kick, corrections, events); each stage
//! has its file: `setup` (the state at `t = 0`), `forces` (forces and the
//! implicit dashpot), `pairs` (grain contacts and the Verlet list),
//! `corrections` (onset and separation impulses, rough plates) and
//! `events` (the records), with the per-grain and per-contact records in
//! `body`. None of them touches the event-driven engine: they share with it
//! only the scene, the parameters and the event records.

mod body;
mod corrections;
mod events;
mod forces;
mod pairs;
mod setup;

use crate::engine::{Counters, RunEnd, RunMonitor};
use crate::error::Result;
use crate::model::charge::ChargingLaw;
use crate::model::events::EventHandler;
use crate::model::params::Parameters;
use crate::reference::timestep::cells::CellList;
use crate::reference::timestep::contact::ContactLaw;
use body::{Body, Pair, PlateNow};
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// Default contact duration in steps: `t_c = 20 dt`.
pub const DEFAULT_CONTACT_STEPS: f64 = 20.0;

/// Fewest steps per contact accepted (below this the explicit spring is
/// badly resolved; it is unstable near `t_c = pi dt / 2`).
pub const MIN_CONTACT_STEPS: f64 = 5.0;

/// A flier in continuous contact with the bottom plate for this many
/// contact durations no longer bounces: it settles.
pub const BOUND_CONTACT_DURATIONS: f64 = 3.0;

/// A resting grain off the plate moving faster than this multiple of
/// `contact.settle_speed` has been knocked off by a collision: it lifts.
pub const KNOCK_FACTOR: f64 = 2.0;

/// A grain overlap beyond this fraction of the contact distance is an
/// error (the centres nearly meet and the contact normal is lost).
pub const MAX_PAIR_OVERLAP: f64 = 0.9;

/// Skin of the Verlet list, in largest radii: pairs closer than their
/// contact distance plus the skin are listed, and the list is rebuilt from
/// the cell list when a grain has drifted half the skin.
pub const SKIN: f64 = 1.0;

/// Grain-steps between two calls of the run monitor.
const TICK_WORK: u64 = 1 << 16;

/// Most Gauss-Seidel sweeps of the implicit dashpot per step.
const MAX_SWEEPS: usize = 200;

/// How the time-stepped integrator is set up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeStepOptions {
    /// Time step, s.
    pub dt: f64,
    /// Contact duration in steps, `t_c / dt` (sets the stiffness).
    pub contact_steps: f64,
}

impl TimeStepOptions {
    /// Step `dt` with the default contact duration of
    /// [`DEFAULT_CONTACT_STEPS`] steps.
    pub fn new(dt: f64) -> Self {
        TimeStepOptions {
            dt,
            contact_steps: DEFAULT_CONTACT_STEPS,
        }
    }
}

/// The dynamics' random stream: the seed's generator jumped 2^128 steps
/// ahead, as in the event engine (the draws come in a different order).
fn dynamics_rng(seed: u64) -> Xoshiro256PlusPlus {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    rng.jump();
    rng
}

/// The number of steps that reach `end` (to round-off).
fn steps_to(end: f64, dt: f64) -> u64 {
    if end <= 0.0 {
        return 0;
    }
    let s = end / dt;
    let n = s.round();
    if (s - n).abs() <= 1e-9 * s.max(1.0) {
        n as u64
    } else {
        s.ceil() as u64
    }
}

/// A fixed-step soft-contact simulation of a scene (a comparison tool for
/// the event-driven [`crate::engine::Simulation`]).
pub struct TimeStepper {
    params: Parameters,
    charging: ChargingLaw,
    dt: f64,
    contact_steps: f64,
    plate_law: ContactLaw,
    grain_law: ContactLaw,
    elastic_law: ContactLaw,
    bodies: Vec<Body>,
    /// Grain contacts at the current step, sorted by `(i, j)`.
    pairs: Vec<Pair>,
    scratch_pairs: Vec<Pair>,
    exits: Vec<Pair>,
    plates_now: Vec<PlateNow>,
    /// Index into `plates_now` per grain, or `u32::MAX`.
    touch_now: Vec<u32>,
    force: Vec<Vector3<f64>>,
    v_half: Vec<Vector3<f64>>,
    r_old: Vec<Vector3<f64>>,
    q_old: Vec<f64>,
    cells: Option<CellList>,
    box_length: Vector3<f64>,
    rng: Xoshiro256PlusPlus,
    step: u64,
    end_step: u64,
    started: bool,
    counters: Counters,
    field_now: f64,
    max_overlap: f64,
    periodic_z: bool,
    /// Verlet list: pairs `(i, j)`, `i < j`, within contact distance plus
    /// `skin` at the last rebuild, sorted.
    neighbors: Vec<(u32, u32)>,
    skin: f64,
    /// Displacement of each grain since the last rebuild, m.
    drift: Vec<Vector3<f64>>,
    /// Largest squared drift, m^2.
    max_drift: f64,
    rebuilds: u64,
}

impl TimeStepper {
    /// Changes the simulated time at which the run stops (rounded up to a
    /// whole step).
    pub fn set_end(&mut self, end: f64) {
        self.end_step = steps_to(end, self.dt);
    }

    /// Current simulated time, s (a whole number of steps).
    pub fn time(&self) -> f64 {
        self.step as f64 * self.dt
    }

    /// The time step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// Contact duration `t_c`, s.
    pub fn contact_duration(&self) -> f64 {
        self.contact_steps * self.dt
    }

    /// The grain-plate contact law.
    pub fn plate_law(&self) -> &ContactLaw {
        &self.plate_law
    }

    /// The grain-grain contact law.
    pub fn grain_law(&self) -> &ContactLaw {
        &self.grain_law
    }

    /// The largest overlap seen so far as a fraction of the grain radius
    /// (for a pair, of the mean radius). The contact is about `v t_c / pi`
    /// deep at impact speed `v`; values near 1 mean the step is too coarse
    /// for the scene's speeds.
    pub fn max_relative_overlap(&self) -> f64 {
        self.max_overlap
    }

    /// Rebuilds of the Verlet list so far.
    pub fn neighbor_rebuilds(&self) -> u64 {
        self.rebuilds
    }

    /// Number of grains.
    pub fn grain_count(&self) -> usize {
        self.bodies.len()
    }

    /// Position (wrapped into the box) and velocity of grain `i` now.
    pub fn state_of(&self, i: usize) -> (Vector3<f64>, Vector3<f64>) {
        (self.bodies[i].r, self.bodies[i].v)
    }

    /// Charge of grain `i` now, C.
    pub fn charge_of(&self, i: usize) -> f64 {
        self.bodies[i].charge
    }

    /// Mass of grain `i`, kg.
    pub fn mass_of(&self, i: usize) -> f64 {
        self.bodies[i].mass
    }

    /// True while grain `i` counts as resting on the bottom plate.
    pub fn is_resting(&self, i: usize) -> bool {
        self.bodies[i].resting
    }

    /// Total kinetic energy now, J.
    pub fn kinetic_energy(&self) -> f64 {
        self.bodies
            .iter()
            .map(|b| 0.5 * b.mass * b.v.norm_squared())
            .sum()
    }

    /// Elastic energy stored in the contact springs now, `k x^2 / 2`
    /// summed over the contacts, J (the total mechanical energy of an
    /// elastic system is this plus the kinetic energy).
    pub fn contact_energy(&self) -> f64 {
        let plates: f64 = self
            .plates_now
            .iter()
            .map(|pc| 0.5 * pc.spring * pc.overlap)
            .sum();
        let pairs: f64 = self.pairs.iter().map(|p| 0.5 * p.spring * p.overlap).sum();
        plates + pairs
    }

    /// Counters so far: events by kind (collisions once per pair) and
    /// `pair_tests`, the candidate pairs whose distance was computed.
    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    /// Runs until the end time, feeding every event to `handler`.
    pub fn run(
        &mut self,
        handler: &mut dyn EventHandler,
        monitor: &mut dyn RunMonitor,
    ) -> Result<RunEnd> {
        self.start(handler)?;
        let per_step = self.bodies.len().max(1) as u64;
        let mut work = 0u64;
        while self.step < self.end_step {
            self.advance(handler)?;
            work += per_step;
            if work >= TICK_WORK {
                work = 0;
                if !monitor.tick(self.time(), &self.counters) {
                    return Ok(RunEnd::Interrupted);
                }
            }
        }
        Ok(RunEnd::Completed)
    }

    /// Takes one step (the first call also reports lift-offs at `t = 0`);
    /// false, without stepping, once the end time is reached.
    pub fn step(&mut self, handler: &mut dyn EventHandler) -> Result<bool> {
        self.start(handler)?;
        if self.step >= self.end_step {
            return Ok(false);
        }
        self.advance(handler)?;
        Ok(true)
    }

    /// Lift-offs at `t = 0` (a DC field above threshold).
    fn start(&mut self, handler: &mut dyn EventHandler) -> Result<()> {
        if self.started {
            return Ok(());
        }
        self.started = true;
        for k in 0..self.bodies.len() {
            if let Some(rec) = self.check_liftoff(k, 0.0) {
                handler.on_event(&rec)?;
            }
        }
        Ok(())
    }

    fn wrap(&self, r: &mut Vector3<f64>) {
        for axis in 0..2 {
            r[axis] = wrap_into(r[axis], self.box_length[axis]);
        }
        if !self.params.has_plates() {
            r.z = wrap_into(r.z, self.box_length.z);
        }
    }

    /// Minimum-image displacement `a - b` of two positions wrapped into
    /// the box.
    #[inline]
    fn separation(&self, a: &Vector3<f64>, b: &Vector3<f64>) -> Vector3<f64> {
        let mut d = a - b;
        let axes = if self.periodic_z { 3 } else { 2 };
        for axis in 0..axes {
            let l = self.box_length[axis];
            if d[axis] > 0.5 * l {
                d[axis] -= l;
            } else if d[axis] < -0.5 * l {
                d[axis] += l;
            }
        }
        d
    }

    /// One step: kick, drift, forces at the new positions (implicit dashpot),
    /// kick, onset and separation corrections, events.
    fn advance(&mut self, handler: &mut dyn EventHandler) -> Result<()> {
        let dt = self.dt;
        let h = 0.5 * dt;
        let mut max_drift: f64 = self.max_drift;
        for k in 0..self.bodies.len() {
            let b = &self.bodies[k];
            let vh = b.v + b.a * h;
            self.v_half[k] = vh;
            self.r_old[k] = b.r;
            self.q_old[k] = b.charge;
            let mut r = b.r + vh * dt;
            self.wrap(&mut r);
            self.bodies[k].r = r;
            self.drift[k] += vh * dt;
            max_drift = max_drift.max(self.drift[k].norm_squared());
        }
        self.max_drift = max_drift;
        self.step += 1;
        let t = self.time();
        self.evaluate(t, false)?;
        self.correct();
        self.emit(t, handler)
    }
}

/// `x` wrapped into `[0, l)`.
#[inline]
fn wrap_into(x: f64, l: f64) -> f64 {
    if (0.0..l).contains(&x) {
        return x;
    }
    let w = x.rem_euclid(l);
    if w < l {
        w
    } else {
        0.0
    }
}
