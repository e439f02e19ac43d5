//! The fixed-step velocity-Verlet integrator (see the module docs of
//! [`crate::reference::timestep`] for the physics, the event rules and the limits).

use super::cells::CellList;
use super::contact::ContactLaw;
use crate::engine::{Counters, RunEnd, RunMonitor};
use crate::error::{Error, Result};
use crate::model::charge::ChargingLaw;
use crate::model::events::{EventHandler, EventKind, EventRecord};
use crate::model::params::Parameters;
use crate::scene::{ChargeExchange, Scene};
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::PI;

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

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Plate {
    Bottom,
    Top,
}

impl Plate {
    /// `+1` for the bottom plate (its contact pushes up), `-1` for the top.
    fn sign(self) -> f64 {
        match self {
            Plate::Bottom => 1.0,
            Plate::Top => -1.0,
        }
    }
    fn index(self) -> usize {
        match self {
            Plate::Bottom => 0,
            Plate::Top => 1,
        }
    }
}

/// A grain's contact with a plate, as of the last step.
#[derive(Debug, Clone, Copy)]
struct PlateTouch {
    plate: Plate,
    /// Onset time, s.
    since: f64,
    /// Overlap, m.
    overlap: f64,
    /// Repulsive normal force, N.
    force: f64,
    /// The onset was a `bottom` or `top` record: the exit is a rebound
    /// (rough plates kick it).
    rebound: bool,
}

/// One grain.
#[derive(Debug, Clone, Copy)]
struct Body {
    r: Vector3<f64>,
    v: Vector3<f64>,
    /// Acceleration at the current step (the next half kick).
    a: Vector3<f64>,
    radius: f64,
    mass: f64,
    charge: f64,
    resting: bool,
    touch: Option<PlateTouch>,
    last_collision: f64,
    /// Charge given to the [bottom, top] plate since the grain's last record
    /// there, C (the contact charge follows `E(t)` during a contact).
    undelivered: [f64; 2],
}

/// A plate contact at the current step.
#[derive(Debug, Clone, Copy)]
struct PlateNow {
    grain: u32,
    plate: Plate,
    overlap: f64,
    spring: f64,
    /// Dashpot impulse over half a step, N s.
    lambda: f64,
    force: f64,
}

/// A grain-grain contact at the current step.
#[derive(Debug, Clone, Copy)]
struct Pair {
    i: u32,
    j: u32,
    /// Unit vector from `j` to `i` (minimum image).
    n: Vector3<f64>,
    overlap: f64,
    sigma: f64,
    reduced_mass: f64,
    law: ContactLaw,
    spring: f64,
    lambda: f64,
    force: f64,
    /// Began at this step.
    new: bool,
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
    /// The time-stepped simulation of a validated scene at `t = 0` with step
    /// `dt` and the default contact duration ([`DEFAULT_CONTACT_STEPS`]).
    pub fn new(scene: &Scene, dt: f64) -> Result<Self> {
        Self::with_options(scene, TimeStepOptions::new(dt))
    }

    /// The time-stepped simulation of a scene with explicit options.
    ///
    /// Fails for scenes this integrator does not model:
    /// `contact.charge_exchange = "conductor"` and `screening.enabled`.
    pub fn with_options(scene: &Scene, options: TimeStepOptions) -> Result<Self> {
        let TimeStepOptions { dt, contact_steps } = options;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::scene(
                "--dt",
                format!("the time step must be a positive number of seconds, got {dt}"),
            ));
        }
        if !(contact_steps.is_finite() && contact_steps >= MIN_CONTACT_STEPS) {
            return Err(Error::scene(
                "--contact-steps",
                format!("must be at least {MIN_CONTACT_STEPS}, got {contact_steps}"),
            ));
        }
        if scene.contact.charge_exchange == ChargeExchange::Conductor {
            return Err(Error::scene(
                "contact.charge_exchange",
                "\"conductor\" is not supported by the time-stepped integrator \
                 (--integrator timestep); use \"none\" or the event integrator",
            ));
        }
        if scene.screening.enabled {
            return Err(Error::scene(
                "screening.enabled",
                "screening is not supported by the time-stepped integrator \
                 (--integrator timestep); disable it or use the event integrator",
            ));
        }
        let init = scene.initial_grains()?;
        let params = Parameters::from_scene(scene);
        let charging = params.charging;
        let t_c = contact_steps * dt;
        let plate_law = ContactLaw::new(params.plate_restitution, t_c);
        let grain_law = ContactLaw::new(params.grain_restitution, t_c);
        let elastic_law = ContactLaw::new(1.0, t_c);
        let n = init.len();
        let e0 = params.field.value(0.0);
        let mut bodies = Vec::with_capacity(n);
        for g in &init {
            let mass = 4.0 / 3.0 * PI * g.radius.powi(3) * g.density;
            let resting =
                params.has_plates() && g.velocity == Vector3::zeros() && g.position.z == g.radius;
            let mut body = Body {
                r: g.position,
                v: g.velocity,
                a: Vector3::zeros(),
                radius: g.radius,
                mass,
                charge: g.charge.unwrap_or(0.0),
                resting,
                touch: None,
                last_collision: f64::NEG_INFINITY,
                undelivered: [0.0; 2],
            };
            if resting {
                // Touching the plate: the contact charge, and the spring at
                // its static compression when the field does not lift it.
                let q = charging.bottom_charge(g.radius, e0, 1.0);
                body.undelivered[0] = body.charge - q;
                body.charge = q;
                let load = mass * params.gravity - charging.kf * g.radius * g.radius * e0 * e0;
                let x_eq = load / plate_law.stiffness(mass);
                if x_eq > 0.0 {
                    body.r.z = g.radius - x_eq;
                    body.touch = Some(PlateTouch {
                        plate: Plate::Bottom,
                        since: 0.0,
                        overlap: x_eq,
                        force: load,
                        rebound: false,
                    });
                }
            }
            bodies.push(body);
        }
        let box_length = Vector3::new(params.size[0], params.size[1], params.gap);
        let params_plates = params.has_plates();
        let max_radius = bodies.iter().map(|b| b.radius).fold(0.0, f64::max);
        let skin = SKIN * max_radius;
        let cells = (n > 1).then(|| {
            let volume = box_length.x * box_length.y * box_length.z;
            let spacing = (volume / n as f64).cbrt();
            CellList::new(
                box_length,
                !params.has_plates(),
                2.0 * max_radius + skin,
                spacing,
                n,
            )
        });
        let mut sim = TimeStepper {
            rng: dynamics_rng(params.seed),
            end_step: steps_to(params.duration, dt),
            params,
            charging,
            dt,
            contact_steps,
            plate_law,
            grain_law,
            elastic_law,
            bodies,
            pairs: Vec::new(),
            scratch_pairs: Vec::new(),
            exits: Vec::new(),
            plates_now: Vec::new(),
            touch_now: vec![u32::MAX; n],
            force: vec![Vector3::zeros(); n],
            v_half: vec![Vector3::zeros(); n],
            r_old: vec![Vector3::zeros(); n],
            q_old: vec![0.0; n],
            cells,
            box_length,
            step: 0,
            started: false,
            counters: Counters::default(),
            field_now: e0,
            max_overlap: 0.0,
            periodic_z: !params_plates,
            neighbors: Vec::new(),
            skin,
            drift: vec![Vector3::zeros(); n],
            max_drift: 0.0,
            rebuilds: 0,
        };
        for k in 0..n {
            let mut r = sim.bodies[k].r;
            sim.wrap(&mut r);
            sim.bodies[k].r = r;
            sim.v_half[k] = sim.bodies[k].v;
            sim.r_old[k] = r;
            sim.q_old[k] = sim.bodies[k].charge;
        }
        sim.evaluate(0.0, true)?;
        for k in 0..n {
            let idx = sim.touch_now[k];
            sim.bodies[k].touch = (idx != u32::MAX).then(|| {
                let pc = sim.plates_now[idx as usize];
                PlateTouch {
                    plate: pc.plate,
                    since: 0.0,
                    overlap: pc.overlap,
                    force: pc.force,
                    rebound: false,
                }
            });
        }
        Ok(sim)
    }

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

    /// Charges, contacts and forces at the current positions. Normally the
    /// velocities become `v_half + a dt / 2` with the dashpot implicit in
    /// them; `initial` keeps the velocities and evaluates the dashpot at
    /// them (the state at `t = 0`).
    fn evaluate(&mut self, t: f64, initial: bool) -> Result<()> {
        let e = self.params.field.value(t);
        self.field_now = e;
        let e2 = e * e;
        let g = self.params.gravity;
        let gap = self.params.gap;
        let plates = self.params.has_plates();
        let (kq, kf) = (self.charging.kq, self.charging.kf);
        let h = 0.5 * self.dt;
        self.plates_now.clear();
        for k in 0..self.bodies.len() {
            let b = &mut self.bodies[k];
            if !(b.r.iter().all(|c| c.is_finite()) && b.v.iter().all(|c| c.is_finite())) {
                return Err(Error::Simulation {
                    time: t,
                    message: format!("grain {k} has a non-finite position or velocity"),
                });
            }
            let a2 = b.radius * b.radius;
            let mut f = Vector3::new(0.0, 0.0, -b.mass * g);
            self.touch_now[k] = u32::MAX;
            let touch = if plates {
                let bottom = b.radius - b.r.z;
                let top = b.r.z - (gap - b.radius);
                if bottom > 0.0 {
                    Some((Plate::Bottom, bottom))
                } else if top > 0.0 {
                    Some((Plate::Top, top))
                } else {
                    None
                }
            } else {
                None
            };
            match touch {
                Some((plate, overlap)) => {
                    self.max_overlap = self.max_overlap.max(overlap / b.radius);
                    b.charge = match plate {
                        Plate::Bottom => kq * a2 * e,
                        Plate::Top => -kq * a2 * e,
                    };
                    let spring = self.plate_law.spring_force(b.mass, overlap);
                    f.z += plate.sign() * (kf * a2 * e2 + spring);
                    self.touch_now[k] = self.plates_now.len() as u32;
                    self.plates_now.push(PlateNow {
                        grain: k as u32,
                        plate,
                        overlap,
                        spring,
                        lambda: 0.0,
                        force: 0.0,
                    });
                }
                None => f.z += b.charge * e,
            }
            self.force[k] = f;
        }
        self.find_pairs(t, initial)?;
        for p in &self.pairs {
            let (i, j) = (p.i as usize, p.j as usize);
            self.force[i] += p.n * p.spring;
            self.force[j] -= p.n * p.spring;
        }
        if initial {
            for pc in &mut self.plates_now {
                let k = pc.grain as usize;
                let rate = -pc.plate.sign() * self.bodies[k].v.z;
                pc.lambda = h * self.plate_law.damping_force(self.bodies[k].mass, rate);
            }
            for p in &mut self.pairs {
                let (i, j) = (p.i as usize, p.j as usize);
                let rate = -(self.bodies[i].v - self.bodies[j].v).dot(&p.n);
                p.lambda = h * p.law.damping_force(p.reduced_mass, rate);
            }
        } else {
            for k in 0..self.bodies.len() {
                self.bodies[k].v = self.v_half[k] + self.force[k] * (h / self.bodies[k].mass);
            }
            self.solve_dashpots();
        }
        for pc in &mut self.plates_now {
            let k = pc.grain as usize;
            pc.force = pc.spring + pc.lambda / h;
            self.force[k].z += pc.plate.sign() * pc.lambda / h;
        }
        for p in &mut self.pairs {
            let (i, j) = (p.i as usize, p.j as usize);
            p.force = p.spring + p.lambda / h;
            self.force[i] += p.n * (p.lambda / h);
            self.force[j] -= p.n * (p.lambda / h);
        }
        for k in 0..self.bodies.len() {
            let b = &mut self.bodies[k];
            b.a = self.force[k] / b.mass;
            if !initial {
                b.v = self.v_half[k] + b.a * h;
            }
        }
        Ok(())
    }

    /// The grain contacts at the current positions, sorted, with their laws
    /// carried over from the previous step or chosen at onset (TC model);
    /// the contacts that ended go to `exits`.
    fn find_pairs(&mut self, t: f64, initial: bool) -> Result<()> {
        let mut next = std::mem::take(&mut self.scratch_pairs);
        next.clear();
        if self.cells.is_some() && (initial || 2.0 * self.max_drift.sqrt() >= self.skin) {
            self.rebuild_neighbors();
        }
        let mut tests = 0u64;
        for &(i, j) in &self.neighbors {
            tests += 1;
            let (bi, bj) = (&self.bodies[i as usize], &self.bodies[j as usize]);
            let d = self.separation(&bi.r, &bj.r);
            let sigma = bi.radius + bj.radius;
            let dist2 = d.norm_squared();
            if dist2 < sigma * sigma {
                let dist = dist2.sqrt();
                next.push(Pair {
                    i,
                    j,
                    n: d / dist,
                    overlap: sigma - dist,
                    sigma,
                    reduced_mass: bi.mass * bj.mass / (bi.mass + bj.mass),
                    law: self.grain_law,
                    spring: 0.0,
                    lambda: 0.0,
                    force: 0.0,
                    new: !initial,
                });
            }
        }
        self.counters.pair_tests += tests;
        // Merge with the previous contacts.
        self.exits.clear();
        let tc = self.params.tc;
        let mut old = 0;
        for p in next.iter_mut() {
            while old < self.pairs.len() && (self.pairs[old].i, self.pairs[old].j) < (p.i, p.j) {
                self.exits.push(self.pairs[old]);
                old += 1;
            }
            if old < self.pairs.len() && (self.pairs[old].i, self.pairs[old].j) == (p.i, p.j) {
                p.law = self.pairs[old].law;
                p.new = false;
                old += 1;
            } else if p.new {
                let (bi, bj) = (&self.bodies[p.i as usize], &self.bodies[p.j as usize]);
                if tc > 0.0 && (t - bi.last_collision < tc || t - bj.last_collision < tc) {
                    p.law = self.elastic_law;
                }
            }
            // Overlaps as fractions of the radius (equal radii: sigma / 2).
            self.max_overlap = self.max_overlap.max(2.0 * p.overlap / p.sigma);
            if p.overlap > MAX_PAIR_OVERLAP * p.sigma {
                return Err(Error::Simulation {
                    time: t,
                    message: format!(
                        "grains {} and {} overlap by {:e} m, {:.0}% of their contact distance: \
                         the contacts are far too soft for these impacts; reduce --dt or --contact-steps",
                        p.i,
                        p.j,
                        p.overlap,
                        100.0 * p.overlap / p.sigma
                    ),
                });
            }
            p.spring = p.law.spring_force(p.reduced_mass, p.overlap);
        }
        self.exits.extend_from_slice(&self.pairs[old..]);
        self.scratch_pairs = std::mem::replace(&mut self.pairs, next);
        Ok(())
    }

    /// The Verlet list: every pair closer than the contact distance plus
    /// the skin, from the cell list at the current positions (sorted, so
    /// the contacts found from it come sorted too).
    fn rebuild_neighbors(&mut self) {
        let Some(cells) = self.cells.as_mut() else {
            return;
        };
        cells.rebuild(self.bodies.iter().map(|b| (&b.r, b.radius)));
        let mut list = std::mem::take(&mut self.neighbors);
        list.clear();
        let tests = cells.for_each_near_pair(self.skin, |i, j, _| {
            list.push((i as u32, j as u32));
        });
        list.sort_unstable();
        self.neighbors = list;
        self.counters.pair_tests += tests;
        self.drift.iter_mut().for_each(|d| *d = Vector3::zeros());
        self.max_drift = 0.0;
        self.rebuilds += 1;
    }

    /// Solves `v = v0 + sum of dashpot impulses (dt / 2) f_d(v)` by
    /// Gauss-Seidel sweeps over the contacts. Each contact's own term is
    /// taken implicitly, so an isolated contact is exact in one sweep; the
    /// sweeps repeat only while grains share contacts.
    fn solve_dashpots(&mut self) {
        let dt = self.dt;
        for sweep in 0..MAX_SWEEPS {
            let mut change: f64 = 0.0;
            let mut scale: f64 = 0.0;
            for pc in &mut self.plates_now {
                let k = pc.grain as usize;
                let b = &mut self.bodies[k];
                let s = pc.plate.sign();
                let gamma = self.plate_law.gamma;
                let others = -s * b.v.z + pc.lambda / b.mass;
                let lambda = b.mass * gamma * dt * others / (1.0 + gamma * dt);
                let dl = lambda - pc.lambda;
                b.v.z += s * dl / b.mass;
                pc.lambda = lambda;
                change = change.max((dl / b.mass).abs());
                scale = scale.max(others.abs());
            }
            if self.pairs.is_empty() {
                return;
            }
            for p in &mut self.pairs {
                let (i, j) = (p.i as usize, p.j as usize);
                let (mi, mj) = (self.bodies[i].mass, self.bodies[j].mass);
                let gamma = p.law.gamma;
                let others = -(self.bodies[i].v - self.bodies[j].v).dot(&p.n)
                    + p.lambda * (1.0 / mi + 1.0 / mj);
                let lambda = p.reduced_mass * gamma * dt * others / (1.0 + gamma * dt);
                let dl = lambda - p.lambda;
                self.bodies[i].v += p.n * (dl / mi);
                self.bodies[j].v -= p.n * (dl / mj);
                p.lambda = lambda;
                change = change.max((dl / p.reduced_mass).abs());
                scale = scale.max(others.abs());
            }
            if sweep > 0 && change <= 1e-14 * scale {
                return;
            }
        }
    }

    /// Impulses that make the step in which a contact begins or ends
    /// integrate the force only over the part of the step in contact
    /// (trapezoid on the sub-interval instead of over the whole step; the
    /// dashpot force jumps at onset and at separation, and without this the
    /// restitution would depend on where in a step the contact begins, an
    /// O(dt) error). Then the tangential kick of rough plates at rebounds.
    fn correct(&mut self) {
        let h = 0.5 * self.dt;
        let gap = self.params.gap;
        let overlap_at = |plate: Plate, radius: f64, z: f64| match plate {
            Plate::Bottom => radius - z,
            Plate::Top => z - (gap - radius),
        };
        for k in 0..self.bodies.len() {
            let idx = self.touch_now[k];
            let now = (idx != u32::MAX).then(|| self.plates_now[idx as usize]);
            let prev = self.bodies[k].touch;
            let vh = self.v_half[k];
            let b = &mut self.bodies[k];
            let law = &self.plate_law;
            if let Some(pc) = now {
                if prev.map(|p| p.plate) != Some(pc.plate) {
                    let x_old = overlap_at(pc.plate, b.radius, self.r_old[k].z).min(0.0);
                    let p = (-x_old / (pc.overlap - x_old)).clamp(0.0, 1.0);
                    let s = pc.plate.sign();
                    let f_star = law.damping_force(b.mass, -s * vh.z);
                    let j = ((1.0 - p) * f_star - p * pc.force) * h;
                    b.v.z += s * j / b.mass;
                }
            }
            if let Some(pt) = prev {
                if now.map(|pc| pc.plate) != Some(pt.plate) {
                    let x_new = overlap_at(pt.plate, b.radius, b.r.z).min(0.0);
                    let p = (pt.overlap / (pt.overlap - x_new)).clamp(0.0, 1.0);
                    let s = pt.plate.sign();
                    let f_star = law.damping_force(b.mass, -s * vh.z);
                    let j = (p * f_star - (1.0 - p) * pt.force) * h;
                    b.v.z += s * j / b.mass;
                    let r = self.params.plate_roughness;
                    if pt.rebound && r > 0.0 {
                        let rebound = b.v.z.abs();
                        let xi_x: f64 = StandardNormal.sample(&mut self.rng);
                        let xi_y: f64 = StandardNormal.sample(&mut self.rng);
                        b.v.x += r * rebound * xi_x;
                        b.v.y += r * rebound * xi_y;
                    }
                }
            }
        }
        for c in 0..self.pairs.len() {
            let p = self.pairs[c];
            if !p.new {
                continue;
            }
            let (i, j) = (p.i as usize, p.j as usize);
            let d_old = self.separation(&self.r_old[i], &self.r_old[j]);
            let x_old = (p.sigma - d_old.norm()).min(0.0);
            let frac = (-x_old / (p.overlap - x_old)).clamp(0.0, 1.0);
            let rate = -(self.v_half[i] - self.v_half[j]).dot(&p.n);
            let f_star = p.law.damping_force(p.reduced_mass, rate);
            let imp = ((1.0 - frac) * f_star - frac * p.force) * h;
            self.apply_pair_impulse(i, j, p.n, imp);
        }
        for c in 0..self.exits.len() {
            let p = self.exits[c];
            let (i, j) = (p.i as usize, p.j as usize);
            let d = self.separation(&self.bodies[i].r, &self.bodies[j].r);
            let x_new = (p.sigma - d.norm()).min(0.0);
            let frac = (p.overlap / (p.overlap - x_new)).clamp(0.0, 1.0);
            let rate = -(self.v_half[i] - self.v_half[j]).dot(&p.n);
            let f_star = p.law.damping_force(p.reduced_mass, rate);
            let imp = (frac * f_star - (1.0 - frac) * p.force) * h;
            self.apply_pair_impulse(i, j, p.n, imp);
        }
    }

    fn apply_pair_impulse(&mut self, i: usize, j: usize, n: Vector3<f64>, impulse: f64) {
        let (mi, mj) = (self.bodies[i].mass, self.bodies[j].mass);
        self.bodies[i].v += n * (impulse / mi);
        self.bodies[j].v -= n * (impulse / mj);
    }

    fn record(
        &self,
        k: usize,
        t: f64,
        kind: EventKind,
        partner: Option<usize>,
        normal_speed: f64,
        impulse: f64,
    ) -> EventRecord {
        let b = &self.bodies[k];
        EventRecord {
            time: t,
            kind,
            grain: k,
            partner,
            position: b.r,
            velocity: b.v,
            charge: b.charge,
            normal_speed,
            impulse,
            charge_delivered: 0.0,
            mass: b.mass,
            contact_distance: 0.0,
        }
    }

    /// The lift-off record of grain `k` if it rests, is off the bottom
    /// plate, and either the field lifts it or it was knocked off.
    fn check_liftoff(&mut self, k: usize, t: f64) -> Option<EventRecord> {
        let b = &self.bodies[k];
        let on_bottom = self.touch_now[k] != u32::MAX
            && self.plates_now[self.touch_now[k] as usize].plate == Plate::Bottom;
        if !b.resting || on_bottom {
            return None;
        }
        let lifts = self
            .charging
            .lifts(b.radius, b.mass, self.params.gravity, 1.0, self.field_now);
        let knocked = b.v.norm() > KNOCK_FACTOR * self.params.settle_speed;
        let off_top = self.touch_now[k] != u32::MAX;
        if !(lifts || knocked || off_top) {
            return None;
        }
        let mut rec = self.record(k, t, EventKind::Liftoff, None, 0.0, 0.0);
        let b = &mut self.bodies[k];
        b.resting = false;
        rec.charge_delivered = std::mem::take(&mut b.undelivered[0]);
        self.counters.events[EventKind::Liftoff.index()] += 1;
        Some(rec)
    }

    /// Plate and collision records of the step just taken, in grain order
    /// (a grain's lift-off before its plate record), then collisions by
    /// pair.
    fn emit(&mut self, t: f64, handler: &mut dyn EventHandler) -> Result<()> {
        let e_w = self.params.plate_restitution;
        let settle_speed = self.params.settle_speed;
        let bound_after = BOUND_CONTACT_DURATIONS * self.contact_duration() - 0.5 * self.dt;
        for k in 0..self.bodies.len() {
            if let Some(rec) = self.check_liftoff(k, t) {
                handler.on_event(&rec)?;
            }
            let idx = self.touch_now[k];
            let prev = self.bodies[k].touch;
            let Some(pc) = (idx != u32::MAX).then(|| self.plates_now[idx as usize]) else {
                self.bodies[k].touch = None;
                continue;
            };
            let delta = self.q_old[k] - self.bodies[k].charge;
            let plate = pc.plate;
            let continuing = prev.filter(|p| p.plate == plate);
            let mut touch = PlateTouch {
                plate,
                since: continuing.map_or(t, |p| p.since),
                overlap: pc.overlap,
                force: pc.force,
                rebound: continuing.is_some_and(|p| p.rebound),
            };
            let b = self.bodies[k];
            let mut out = None;
            if continuing.is_some() || (plate == Plate::Bottom && b.resting) {
                // A contact going on, or a resting grain landing from a hop:
                // no record; the charge it exchanges waits for the next one.
                self.bodies[k].undelivered[plate.index()] += delta;
                if plate == Plate::Bottom && !b.resting && t - touch.since >= bound_after {
                    // Bound to the plate without having bounced off.
                    touch.rebound = false;
                    self.bodies[k].resting = true;
                    let mut rec = self.record(k, t, EventKind::Settle, None, 0.0, 0.0);
                    rec.charge_delivered = std::mem::take(&mut self.bodies[k].undelivered[0]);
                    out = Some(rec);
                }
            } else {
                let vn = -plate.sign() * self.v_half[k].z;
                let lifts =
                    self.charging
                        .lifts(b.radius, b.mass, self.params.gravity, 1.0, self.field_now);
                let settles = plate == Plate::Bottom && e_w * vn < settle_speed && !lifts;
                let (kind, impulse) = match plate {
                    Plate::Bottom if settles => (EventKind::Settle, b.mass * vn),
                    Plate::Bottom => (EventKind::Bottom, b.mass * (1.0 + e_w) * vn),
                    Plate::Top => (EventKind::Top, b.mass * (1.0 + e_w) * vn),
                };
                if settles {
                    self.bodies[k].resting = true;
                }
                touch.rebound = !settles;
                let mut rec = self.record(k, t, kind, None, vn, impulse);
                rec.charge_delivered =
                    delta + std::mem::take(&mut self.bodies[k].undelivered[plate.index()]);
                out = Some(rec);
            }
            self.bodies[k].touch = Some(touch);
            if let Some(rec) = out {
                self.counters.events[rec.kind.index()] += 1;
                handler.on_event(&rec)?;
            }
        }
        for c in 0..self.pairs.len() {
            let p = self.pairs[c];
            if !p.new {
                continue;
            }
            let (i, j) = (p.i as usize, p.j as usize);
            let vn = -(self.v_half[i] - self.v_half[j]).dot(&p.n);
            let impulse = p.reduced_mass * (1.0 + p.law.restitution) * vn;
            self.bodies[i].last_collision = t;
            self.bodies[j].last_collision = t;
            self.counters.events[EventKind::Collision.index()] += 1;
            for (k, partner) in [(i, j), (j, i)] {
                let mut rec = self.record(k, t, EventKind::Collision, Some(partner), vn, impulse);
                rec.contact_distance = p.sigma;
                handler.on_event(&rec)?;
            }
        }
        Ok(())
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
