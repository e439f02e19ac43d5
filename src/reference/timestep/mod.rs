//! A time-stepped reference integrator for the same scenes, the way common
//! DEM codes do it: a **comparison tool** for the exact event-driven engine
//! ([`crate::engine::Simulation`]), not a second implementation of its
//! model. Select it with `edgran run SCENE --integrator timestep --dt DT`.
//!
//! Owns the fixed-step soft-sphere dynamics ([`TimeStepper`]), its contact
//! law ([`ContactLaw`]), its cell list, the rules by which it turns overlaps
//! into the event stream of [`crate::model::events`], and the [`Integrator`] trait
//! through which the command line drives either integrator.
//!
//! # Dynamics
//!
//! - Fixed step `dt`, velocity Verlet (kick-drift-kick): `v += a dt/2`,
//!   `r += v dt`, forces at the new positions, `v += a dt/2`.
//! - Forces: gravity `-m g z`; the field: `q E(t) z` in flight, and while a
//!   grain overlaps the bottom plate the contact force `kF a^2 E^2` up (at
//!   the top plate the same force down); soft normal contacts with the
//!   plates and between grains (a linear spring-dashpot, [`ContactLaw`]).
//!   Smooth spheres: no tangential forces, no rotation.
//! - Stiffness from the step: every contact lasts `t_c = contact_steps dt`
//!   (default [`DEFAULT_CONTACT_STEPS`] = 20), i.e. `k = m_eff (wd^2 +
//!   gamma^2)` with `wd = pi / t_c`; damping `gamma = -ln(e) / t_c` from the
//!   scene's restitution (`contact.plate_restitution` at the plates,
//!   `contact.grain_restitution` between grains; the TC model makes a
//!   contact elastic when either grain began another one less than
//!   `contact.tc` before). The overlap at an impact of speed `v` is about
//!   `v t_c / pi`; a run stops with an error when an overlap exceeds a
//!   radius (plates) or half the contact distance (grains).
//! - The dashpot is implicit in the closing kick (trapezoidal rule,
//!   Gauss-Seidel sweeps when grains share contacts), and the steps in
//!   which a contact begins or ends are corrected to integrate the force
//!   over the part of the step in contact only. Without both, the
//!   restitution would err by O(dt) depending on the phase of the onset
//!   within a step; with them an isolated impact rebounds with `e` to a few
//!   1e-4 at 20 steps per contact.
//! - Charges: while a grain overlaps the bottom plate its charge is the
//!   contact charge `kq a^2 E(t)`, at the top plate `-kq a^2 E(t)`, updated
//!   at every step; a grain leaves with the charge of its last step in
//!   contact. Between grains charges are kept (`charge_exchange = "none"`).
//! - Boxes: `x, y` periodic; `z` between the plates, or periodic for
//!   `cell.walls = "periodic"`. Contacts are found in O(N) per step from a
//!   Verlet list (pairs closer than their contact distance plus a skin of
//!   [`SKIN`] largest radii), rebuilt from an O(N) cell list (cells at
//!   least one largest diameter plus the skin wide) whenever some grain has
//!   drifted half the skin since the last rebuild.
//! - Rough plates (`contact.plate_roughness = r`): when a contact that was a
//!   `bottom` or `top` record ends, the tangential velocity gets
//!   `r |vz| (xi_x, xi_y)` from the run's seeded generator (other draws
//!   than the event engine's, so the same seed gives other kicks).
//!
//! Not supported (the constructor returns an error naming the key):
//! `contact.charge_exchange = "conductor"` and `screening.enabled` (the
//! screening factor is 1). The accuracy knobs of `[numerics]` do not apply.
//!
//! # Events
//!
//! The integrator feeds the same [`crate::model::events::EventRecord`] stream to an
//! [`crate::model::events::EventHandler`], so statistics and CSV outputs compare
//! directly. Every record has the time of the step at which it is detected
//! (a multiple of `dt`) and the grain's state at the end of that step. The
//! rules:
//!
//! - **`bottom` / `top`**: at the first step at which a flying grain
//!   overlaps a plate. `normal_speed` is the approach speed of the drift in
//!   that step (`|vz|` at the half step); `impulse` is the nominal
//!   `m (1 + e_w) v_n` of a hard impact with the same restitution (the
//!   soft contact delivers it over the next `t_c`); `charge_delivered` is
//!   the charge before the step minus the contact charge, plus what the
//!   grain exchanged with that plate during its previous contact as `E(t)`
//!   changed (so the sum over records is the charge transported). The
//!   `velocity` is that of the step, still approaching.
//! - **`settle`**: at a bottom-plate onset that satisfies the event engine's
//!   rule: rebound speed `e_w v_n < contact.settle_speed` and the lift-off
//!   condition false (the record replaces `bottom`, `impulse = m v_n`). The
//!   grain then counts as resting. It is still integrated: its remaining
//!   hops (slower than the settle speed) are not records. A flier that
//!   stays in contact with the bottom plate for
//!   [`BOUND_CONTACT_DURATIONS`] contact durations without bouncing off
//!   also settles (a second record after its `bottom`, with
//!   `normal_speed = impulse = 0`).
//! - **`liftoff`**: at the first step at which a resting grain does not
//!   overlap the bottom plate while either the lift-off condition holds
//!   (`kF a^2 E(t)^2 >= m g`) or it moves faster than [`KNOCK_FACTOR`]
//!   times the settle speed (knocked off by a collision; the event engine's
//!   resting grains are immobile and cannot be). Grains that start at rest
//!   start at their static compression, so a grain in a DC field above
//!   threshold lifts at `t = 0`, one in an AC field within a few steps of
//!   the analytic instant.
//! - **`collision`**: at the first step at which two grains overlap; two
//!   records as in the event engine, `normal_speed` the approach speed of
//!   the drift, `impulse` the nominal `m_eff (1 + e) v_n`, `contact_distance`
//!   the sum of the radii.
//!
//! Records of one step come in grain order (a grain's lift-off before its
//! plate record), then the collisions by pair.
//!
//! # What to expect
//!
//! Each soft impact lasts `t_c`, so every bounce delays the motion by about
//! `t_c` against the hard-sphere model: event times converge linearly in
//! `dt` at fixed `contact_steps`. Event times are quantized to `dt`.

mod cells;
mod contact;
mod stepper;

pub use cells::CellList;
pub use contact::ContactLaw;
pub use stepper::{
    TimeStepOptions, TimeStepper, BOUND_CONTACT_DURATIONS, DEFAULT_CONTACT_STEPS, KNOCK_FACTOR,
    MAX_PAIR_OVERLAP, MIN_CONTACT_STEPS, SKIN,
};

use crate::engine::{Counters, RunEnd, RunMonitor, Simulation};
use crate::error::{Error, Result};
use crate::model::events::EventHandler;
use crate::scene::Scene;

/// Which integrator runs a scene (`edgran run --integrator`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum IntegratorKind {
    /// The exact event-driven engine.
    #[default]
    Event,
    /// The fixed-step soft-contact reference (needs `--dt`).
    Timestep,
}

/// What the command line needs of a running integrator.
pub trait Integrator {
    /// Runs to the end time, feeding every event to `handler`.
    fn run(
        &mut self,
        handler: &mut dyn EventHandler,
        monitor: &mut dyn RunMonitor,
    ) -> Result<RunEnd>;
    /// Current simulated time, s.
    fn time(&self) -> f64;
    /// Total kinetic energy at the current time, J.
    fn kinetic_energy_now(&self) -> f64;
    /// Number of grains.
    fn grain_count(&self) -> usize;
    /// Counters so far.
    fn counters(&self) -> &Counters;
    /// The event engine, when this is it (series and snapshots need it).
    fn as_event_engine(&mut self) -> Option<&mut Simulation> {
        None
    }
}

impl Integrator for Simulation {
    fn run(
        &mut self,
        handler: &mut dyn EventHandler,
        monitor: &mut dyn RunMonitor,
    ) -> Result<RunEnd> {
        Simulation::run(self, handler, monitor)
    }
    fn time(&self) -> f64 {
        Simulation::time(self)
    }
    fn kinetic_energy_now(&self) -> f64 {
        self.kinetic_energy(Simulation::time(self))
    }
    fn grain_count(&self) -> usize {
        self.grains().len()
    }
    fn counters(&self) -> &Counters {
        Simulation::counters(self)
    }
    fn as_event_engine(&mut self) -> Option<&mut Simulation> {
        Some(self)
    }
}

impl Integrator for TimeStepper {
    fn run(
        &mut self,
        handler: &mut dyn EventHandler,
        monitor: &mut dyn RunMonitor,
    ) -> Result<RunEnd> {
        TimeStepper::run(self, handler, monitor)
    }
    fn time(&self) -> f64 {
        TimeStepper::time(self)
    }
    fn kinetic_energy_now(&self) -> f64 {
        self.kinetic_energy()
    }
    fn grain_count(&self) -> usize {
        TimeStepper::grain_count(self)
    }
    fn counters(&self) -> &Counters {
        TimeStepper::counters(self)
    }
}

/// The integrator the command line asked for. `dt` and `contact_steps`
/// belong to the time-stepped one (required and optional); `audit` to the
/// event-driven one.
pub fn build_integrator(
    scene: &Scene,
    kind: IntegratorKind,
    dt: Option<f64>,
    contact_steps: Option<f64>,
    audit: bool,
) -> Result<Box<dyn Integrator>> {
    match kind {
        IntegratorKind::Event => {
            if dt.is_some() {
                return Err(Error::scene(
                    "--dt",
                    "applies only to --integrator timestep (the event integrator has no time step)",
                ));
            }
            if contact_steps.is_some() {
                return Err(Error::scene(
                    "--contact-steps",
                    "applies only to --integrator timestep",
                ));
            }
            let mut sim = Simulation::new(scene)?;
            sim.set_audit(audit);
            Ok(Box::new(sim))
        }
        IntegratorKind::Timestep => {
            let Some(dt) = dt else {
                return Err(Error::scene(
                    "--dt",
                    "required with --integrator timestep (the time step in seconds, e.g. --dt 1e-6)",
                ));
            };
            if !scene.field.schedule.is_empty() {
                return Err(Error::scene(
                    "field.schedule",
                    "is run by the event integrator only (--integrator event)",
                ));
            }
            if audit {
                return Err(Error::scene(
                    "--audit",
                    "checks the event integrator only (overlaps are how the time-stepped contacts work)",
                ));
            }
            // The model extensions (docs/model-extensions.md) exist in the
            // event engine only.
            let c = &scene.contact;
            let extension = [
                ("contact.dislodge", c.dislodge),
                (
                    "contact.plate_tangential_restitution",
                    c.plate_tangential_restitution != 1.0,
                ),
                (
                    "screening.kernel",
                    scene.screening.kernel != crate::scene::ScreeningKernelKind::Step,
                ),
                ("image_force.enabled", scene.image_force.enabled),
                (
                    "screening.threshold_scatter",
                    scene.screening.threshold_scatter > 0.0,
                ),
            ]
            .into_iter()
            .find(|&(_, on)| on);
            if let Some((key, _)) = extension {
                return Err(Error::scene(
                    key,
                    "is a model extension of the event integrator; --integrator timestep does not implement it",
                ));
            }
            let options = TimeStepOptions {
                dt,
                contact_steps: contact_steps.unwrap_or(DEFAULT_CONTACT_STEPS),
            };
            Ok(Box::new(TimeStepper::with_options(scene, options)?))
        }
    }
}
