//! The stepper at `t = 0`: the options and the scene checked, the grains
//! placed (a grain resting on the bottom plate at the static compression
//! of its spring), the cell list sized, and the forces of the first step.
//!
//! Owns [`TimeStepper::new`] and [`TimeStepper::with_options`]; the step
//! itself is not its business.

use super::body::{Body, Plate, PlateTouch};
use super::{dynamics_rng, steps_to, TimeStepOptions, TimeStepper, MIN_CONTACT_STEPS, SKIN};
use crate::engine::Counters;
use crate::error::{Error, Result};
use crate::model::charge::ChargingLaw;
use crate::model::params::Parameters;
use crate::reference::timestep::cells::CellList;
use crate::reference::timestep::contact::ContactLaw;
use crate::scene::{ChargeExchange, GrainInit, Scene};
use nalgebra::Vector3;
use std::f64::consts::PI;

impl TimeStepper {
    /// The time-stepped simulation of a validated scene at `t = 0` with step
    /// `dt` and the default contact duration
    /// ([`DEFAULT_CONTACT_STEPS`](super::DEFAULT_CONTACT_STEPS)).
    pub fn new(scene: &Scene, dt: f64) -> Result<Self> {
        Self::with_options(scene, TimeStepOptions::new(dt))
    }

    /// The time-stepped simulation of a scene with explicit options.
    ///
    /// Fails for scenes this integrator does not model:
    /// `contact.charge_exchange = "conductor"` and `screening.enabled`.
    pub fn with_options(scene: &Scene, options: TimeStepOptions) -> Result<Self> {
        let TimeStepOptions { dt, contact_steps } = options;
        check_supported(scene, dt, contact_steps)?;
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
            bodies.push(initial_body(g, &params, &charging, &plate_law, e0));
        }
        let box_length = Vector3::new(params.size[0], params.size[1], params.gap);
        let params_plates = params.has_plates();
        let max_radius = bodies.iter().map(|b| b.radius).fold(0.0, f64::max);
        let skin = SKIN * max_radius;
        let cells = (n > 1).then(|| verlet_cells(box_length, params_plates, max_radius, skin, n));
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
        sim.first_forces()?;
        Ok(sim)
    }

    /// The state at `t = 0` made consistent: positions wrapped into the
    /// box, the half-step velocities and the old positions and charges
    /// set, the forces evaluated, and each grain's plate touch taken from
    /// the contacts found.
    fn first_forces(&mut self) -> Result<()> {
        for k in 0..self.bodies.len() {
            let mut r = self.bodies[k].r;
            self.wrap(&mut r);
            self.bodies[k].r = r;
            self.v_half[k] = self.bodies[k].v;
            self.r_old[k] = r;
            self.q_old[k] = self.bodies[k].charge;
        }
        self.evaluate(0.0, true)?;
        for k in 0..self.bodies.len() {
            let idx = self.touch_now[k];
            self.bodies[k].touch = (idx != u32::MAX).then(|| {
                let pc = self.plates_now[idx as usize];
                PlateTouch {
                    plate: pc.plate,
                    since: 0.0,
                    overlap: pc.overlap,
                    force: pc.force,
                    rebound: false,
                }
            });
        }
        Ok(())
    }
}

/// The errors of options or scenes this integrator does not model: a step
/// that is not a positive number of seconds, fewer than
/// [`MIN_CONTACT_STEPS`] steps per contact, conducting grain contacts and
/// screening.
fn check_supported(scene: &Scene, dt: f64, contact_steps: f64) -> Result<()> {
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
    if !scene.medium.is_vacuum() {
        return Err(Error::scene(
            "medium.viscosity",
            "drag is not supported by the time-stepped integrator \
             (--integrator timestep); use the event integrator",
        ));
    }
    if scene.screening.enabled {
        return Err(Error::scene(
            "screening.enabled",
            "screening is not supported by the time-stepped integrator \
             (--integrator timestep); disable it or use the event integrator",
        ));
    }
    Ok(())
}

/// The body of grain `g` at `t = 0`. A grain resting on the bottom plate
/// carries the contact charge in field `e0`, and its spring sits at the
/// static compression when the field does not lift it.
fn initial_body(
    g: &GrainInit,
    params: &Parameters,
    charging: &ChargingLaw,
    plate_law: &ContactLaw,
    e0: f64,
) -> Body {
    let mass = 4.0 / 3.0 * PI * g.radius.powi(3) * g.density;
    let resting = params.has_plates() && g.velocity == Vector3::zeros() && g.position.z == g.radius;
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
    body
}

/// The cell list of `n > 1` grains in the box: cells at least one largest
/// diameter plus the skin wide, periodic in `z` without plates.
fn verlet_cells(
    box_length: Vector3<f64>,
    plates: bool,
    max_radius: f64,
    skin: f64,
    n: usize,
) -> CellList {
    let volume = box_length.x * box_length.y * box_length.z;
    let spacing = (volume / n as f64).cbrt();
    CellList::new(box_length, !plates, 2.0 * max_radius + skin, spacing, n)
}
