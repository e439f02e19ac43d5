//! The resolutions a scene must leave the engine: the clock (an `f64`
//! time) must resolve the field's phase and the fastest plate-to-plate
//! flights until the end of the run, the positions (`f64` in the cell)
//! must resolve a grain's radius, and a loosened root tolerance must not
//! move grains out of their cells or the gap. Scenes that break one are
//! refused before the run with the key and the reason (docs/scene.md,
//! "Resolution").
//!
//! Owns these bounds and their messages; it runs no physics beyond the
//! largest accelerations of docs/model.md.

use super::config::Walls;
use super::{num, Scene};
use crate::error::{Error, Result};
use crate::model::constants::charge_coefficient;
use std::f64::consts::PI;

/// Largest round-off of the field's phase `2 pi f t` at the end of a run,
/// rad.
const PHASE_ROUND_OFF: f64 = 1e-6;

/// Fraction of a radius a position may be off: the audit's tolerance.
const RESOLVED_FRACTION: f64 = 1e-9;

/// Smallest plate-to-plate flight time, as a fraction of the run: below
/// it a single grain makes more than ten million plate events.
const LEAST_FLIGHT_FRACTION: f64 = 1e-7;

/// Standard deviations of the initial velocity counted in the fastest
/// grain's speed.
const SPEED_SIGMAS: f64 = 5.0;

impl Scene {
    /// Every resolution of the module doc, in order: the field's phase,
    /// the radii against the cell, the clearance of the gap, the root
    /// tolerance.
    ///
    /// Run on every scene read from a file or text, after
    /// [`Scene::validate`]; not on a scene a study changes on purpose
    /// (`edgran accuracy` loosens the root tolerance to measure it).
    pub(super) fn validate_resolution(&self) -> Result<()> {
        self.phase_resolved()?;
        self.radii_resolved()?;
        if self.cell.walls == Walls::Plates {
            self.clearance_resolved()?;
        }
        self.tolerance_resolved()
    }

    /// The phase `2 pi f t` of every frequency keeps a round-off below
    /// [`PHASE_ROUND_OFF`] until `run.duration`.
    fn phase_resolved(&self) -> Result<()> {
        let t = self.run.duration;
        let keys = std::iter::once(("field.frequency".to_string(), self.field.frequency)).chain(
            self.field.schedule.iter().enumerate().filter_map(|(k, s)| {
                s.frequency
                    .map(|f| (format!("field.schedule[{k}].frequency"), f))
            }),
        );
        for (key, f) in keys {
            let round_off = 2.0 * PI * f * t * f64::EPSILON;
            if round_off > PHASE_ROUND_OFF {
                return Err(Error::scene(
                    &key,
                    format!(
                        "{} Hz is too fast for the clock: at t = run.duration = {} s the phase \
                         2 pi f t carries a round-off of {} rad (at most {} allowed; need f <= {} Hz)",
                        num(f),
                        num(t),
                        num(round_off),
                        num(PHASE_ROUND_OFF),
                        num(PHASE_ROUND_OFF / (2.0 * PI * t * f64::EPSILON))
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The smallest and the largest radius of the scene's species.
    fn radii(&self) -> (f64, f64) {
        let g = &self.grains;
        let radii = std::iter::once(g.radius).chain(g.species.iter().map(|s| s.radius));
        radii.fold((f64::INFINITY, 0.0), |(lo, hi), a| (lo.min(a), hi.max(a)))
    }

    /// A position in the cell, `f64` of size up to the cell's, resolves
    /// [`RESOLVED_FRACTION`] of the smallest radius.
    fn radii_resolved(&self) -> Result<()> {
        let (smallest, _) = self.radii();
        let extent = self.cell.size[0].max(self.cell.size[1]).max(self.cell.gap);
        let round_off = f64::EPSILON * extent;
        if round_off > RESOLVED_FRACTION * smallest {
            return Err(Error::scene(
                "grains.radius",
                format!(
                    "{} m is too small for the cell: positions up to {} m carry a round-off of \
                     {} m, more than {} of the radius (need radius >= {} m)",
                    num(smallest),
                    num(extent),
                    num(round_off),
                    num(RESOLVED_FRACTION),
                    num(round_off / RESOLVED_FRACTION)
                ),
            ));
        }
        Ok(())
    }

    /// The largest acceleration of a flier, m/s^2: gravity and the force
    /// of the largest contact charge `kq a^2 E0` in the largest field
    /// `E0`, `kq E0^2 / (4/3 pi a rho)` for the lightest species per
    /// radius.
    fn largest_acceleration(&self) -> f64 {
        let g = &self.grains;
        let e0 = self
            .field
            .schedule
            .iter()
            .map(|s| s.amplitude.abs())
            .fold(self.field.amplitude.abs(), f64::max);
        let least_a_rho = std::iter::once(g.radius * g.density)
            .chain(g.species.iter().map(|s| s.radius * s.density))
            .fold(f64::INFINITY, f64::min);
        self.physics.gravity + charge_coefficient() * e0 * e0 / (4.0 / 3.0 * PI * least_a_rho)
    }

    /// The fastest speed a grain can have, m/s: its initial spread and
    /// what the largest acceleration gives over the gap.
    fn largest_speed(&self) -> f64 {
        SPEED_SIGMAS * self.grains.speed
            + (2.0 * self.largest_acceleration() * self.cell.gap).sqrt()
    }

    /// The flight across the clearance `gap - 2 a` of the largest grain
    /// lasts at least [`LEAST_FLIGHT_FRACTION`] of the run.
    fn clearance_resolved(&self) -> Result<()> {
        let (_, largest) = self.radii();
        let clearance = self.cell.gap - 2.0 * largest;
        let speed = SPEED_SIGMAS * self.grains.speed
            + (2.0 * self.largest_acceleration() * clearance).sqrt();
        let flight = clearance / speed;
        let least = LEAST_FLIGHT_FRACTION * self.run.duration;
        if flight < least {
            return Err(Error::scene(
                "cell.gap",
                format!(
                    "{} m leaves a clearance of {} m above the largest grain: plate events could \
                     come {} s apart, more than {} per grain over run.duration = {} s (widen the \
                     gap or shorten the run)",
                    num(self.cell.gap),
                    num(clearance),
                    num(flight),
                    num(1.0 / LEAST_FLIGHT_FRACTION),
                    num(self.run.duration)
                ),
            ));
        }
        Ok(())
    }

    /// With `numerics.root_tolerance = tol > 0` an event time may be off by
    /// `tol t`: at the largest speed the grain is then off by `v tol t`,
    /// which must stay below [`RESOLVED_FRACTION`] of the smallest radius
    /// until the end of the run.
    fn tolerance_resolved(&self) -> Result<()> {
        let tol = self.numerics.root_tolerance;
        if tol == 0.0 {
            return Ok(());
        }
        let (smallest, _) = self.radii();
        let speed = self.largest_speed();
        let off = speed * tol * self.run.duration;
        if off > RESOLVED_FRACTION * smallest {
            return Err(Error::scene(
                "numerics.root_tolerance",
                format!(
                    "{} lets an event time be late by up to {} s at t = run.duration = {} s, in \
                     which a grain at up to {} m/s moves {} m, more than {} of its radius: grains \
                     could overlap or leave their cells and the gap (need root_tolerance <= {}, or 0)",
                    num(tol),
                    num(tol * self.run.duration),
                    num(self.run.duration),
                    num(speed),
                    num(off),
                    num(RESOLVED_FRACTION),
                    num(RESOLVED_FRACTION * smallest / (speed * self.run.duration))
                ),
            ));
        }
        Ok(())
    }
}
