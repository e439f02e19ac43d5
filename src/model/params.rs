//! The one parameters struct of a run, derived from a checked scene.
//!
//! Owns the numbers the engine reads at every event, in SI, with the
//! scene's choices resolved (which physics is on, which calendar). It is
//! built once; only `field` changes during a run, at the changes of its
//! `schedule`.

use crate::engine::calendar::CalendarKind;
use crate::error::{Error, Result};
use crate::model::charge::ChargingLaw;
use crate::model::cohesion::Cohesion;
use crate::model::drag::MediumConfig;
use crate::model::field::Field;
use crate::model::schedule::FieldSchedule;
use crate::model::trajectory::Drive;
use crate::numerics::roots::RootTolerance;
use crate::scene::{num, ChargeExchange, GrainInit, Scene, Walls};
use std::f64::consts::PI;

/// Everything the engine needs to know about a scene except the grains.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Parameters {
    /// Plate spacing `H` (or periodic `z` length), m.
    pub gap: f64,
    /// Lateral box, m.
    pub size: [f64; 2],
    /// Plates or periodic `z`.
    pub walls: Walls,
    /// The field in force (the engine replaces it at each change of
    /// `schedule`).
    pub field: Field,
    /// The field over the whole run.
    pub schedule: FieldSchedule,
    /// Gravity, m/s^2.
    pub gravity: f64,
    /// Contact charging and lift-off law.
    pub charging: ChargingLaw,
    /// Plate restitution `e_w`.
    pub plate_restitution: f64,
    /// Plate roughness `r`.
    pub plate_roughness: f64,
    /// Tangential restitution at the plates `e_t` (1: off).
    pub plate_tangential_restitution: f64,
    /// Resting grains can be dislodged by impacts.
    pub dislodge: bool,
    /// Least rebound speed of a dislodged grain, m/s.
    pub dislodge_speed: f64,
    /// Cohesive bonds of a resting grain to its touching resting
    /// neighbours (`contact.dislodge_cohesion`; `None`: off).
    pub cohesion: Option<Cohesion>,
    /// Least separation speed after a grain-grain collision, m/s (0: off).
    pub min_separation_speed: f64,
    /// Grain restitution `e_g`.
    pub grain_restitution: f64,
    /// Settle speed, m/s.
    pub settle_speed: f64,
    /// TC-model time, s.
    pub tc: f64,
    /// Charge exchange in collisions.
    pub charge_exchange: ChargeExchange,
    /// Simulated duration, s.
    pub duration: f64,
    /// Seed of the dynamics' random stream.
    pub seed: u64,
    /// Root-polishing tolerance.
    pub tolerance: RootTolerance,
    /// Which event calendar.
    pub calendar: CalendarKind,
    /// Whether resting grains keep a running bound on their screening
    /// weight (`numerics.screening_bound`).
    pub screening_bound: bool,
    /// Whether curved pair searches look past the next cell exit to the
    /// grain's own next event (`numerics.scan_ahead`).
    pub scan_ahead: bool,
    /// Width of the scatter of the resting grains' lift-off thresholds, in
    /// units of each grain's isolated threshold `E1`
    /// (`screening.threshold_scatter`; 0: off).
    pub threshold_scatter: f64,
    /// Image-force zones near the plates (`None`: off).
    pub image_force: Option<crate::model::image_zones::ImageForceLaw>,
    /// The gas between the plates (`[medium]`; vacuum by default).
    #[serde(default)]
    pub medium: MediumConfig,
    /// The drag rate `gamma` of every grain, 1/s (0 in vacuum): one value,
    /// checked against every grain by [`Parameters::check_drag`].
    #[serde(default)]
    pub drag: f64,
}

impl Parameters {
    /// The parameters of a (validated) scene.
    pub fn from_scene(scene: &Scene) -> Self {
        let schedule = scene.field_schedule();
        Parameters {
            gap: scene.cell.gap,
            size: scene.cell.size,
            walls: scene.cell.walls,
            field: schedule.initial,
            schedule,
            gravity: scene.physics.gravity,
            charging: ChargingLaw::new(&scene.screening),
            plate_restitution: scene.contact.plate_restitution,
            plate_roughness: scene.contact.plate_roughness,
            plate_tangential_restitution: scene.contact.plate_tangential_restitution,
            dislodge: scene.contact.dislodge,
            dislodge_speed: scene.contact.dislodge_speed,
            cohesion: (scene.contact.dislodge_cohesion > 0.0).then_some(Cohesion {
                bond_speed: scene.contact.dislodge_cohesion,
                reach: scene.screening.reach,
            }),
            min_separation_speed: scene.contact.min_separation_speed,
            grain_restitution: scene.contact.grain_restitution,
            settle_speed: scene.contact.settle_speed,
            tc: scene.contact.tc,
            charge_exchange: scene.contact.charge_exchange,
            duration: scene.run.duration,
            seed: scene.run.seed,
            tolerance: RootTolerance {
                relative: scene.numerics.root_tolerance,
            },
            calendar: scene.numerics.calendar,
            screening_bound: scene.numerics.screening_bound,
            scan_ahead: scene.numerics.scan_ahead,
            threshold_scatter: scene.screening.threshold_scatter,
            image_force: scene.image_force.law(),
            medium: scene.medium,
            drag: {
                let (a, rho) = (scene.grains.radius, scene.grains.density);
                scene.medium.drag_rate(a, 4.0 / 3.0 * PI * a.powi(3) * rho)
            },
        }
    }

    /// Every grain of `init` has the drag rate [`Parameters::drag`]: the
    /// engine moves all fliers with one rate (so that the motion of one
    /// relative to another obeys the same linear law), and refuses grains
    /// of other sizes or densities in a gas.
    pub fn check_drag(&self, init: &[GrainInit]) -> Result<()> {
        if self.medium.is_vacuum() {
            return Ok(());
        }
        for (k, g) in init.iter().enumerate() {
            let mass = 4.0 / 3.0 * PI * g.radius.powi(3) * g.density;
            let rate = self.medium.drag_rate(g.radius, mass);
            if (rate - self.drag).abs() > 1e-12 * self.drag {
                return Err(Error::scene(
                    "medium.viscosity",
                    format!(
                        "drag needs grains of one size and density: grain {k} (radius {} m, density {} kg/m^3) has the Stokes time {} s, the scene's grains {} s",
                        num(g.radius),
                        num(g.density),
                        num(1.0 / rate),
                        num(1.0 / self.drag)
                    ),
                ));
            }
        }
        Ok(())
    }

    /// What drives every flier.
    pub fn drive(&self) -> Drive {
        Drive {
            gravity: self.gravity,
            drag: self.drag,
            omega: if self.field.is_off() {
                0.0
            } else {
                self.field.omega()
            },
        }
    }

    /// True when `z` is bounded by electrodes.
    pub fn has_plates(&self) -> bool {
        self.walls == Walls::Plates
    }
}
