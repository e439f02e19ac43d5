//! The audit (`--audit`): after every event, the grains it involved and,
//! every `N` events, all grains are checked against the gap, their cells
//! or skin spheres, their image-force zones and their neighbours.
//!
//! Owns these checks; it reads the world and changes nothing.

use super::world::World;
use crate::error::{Error, Result};

/// The fraction of its radius a grain may move in one unit of round-off
/// of the clock: beyond it a grain has run away (1e13 m/s, seen with rough
/// plates that return all energy), and its contacts are no longer exact
/// even to the millionth of a radius. (A thousand-second run of grains at
/// 0.1 m/s moves them 1e-9 of a radius per round-off: an ordinary run.)
const RESOLVED_FRACTION: f64 = 1e-6;

/// [`RESOLVED_FRACTION`] over the machine epsilon: the largest `|v| t` of
/// a grain, in radii.
const RESOLVED_PER_EPSILON: f64 = RESOLVED_FRACTION / f64::EPSILON;

impl World {
    /// Grain `i`'s state after an event that changed it is finite: its
    /// anchor position and velocity, charge and electric term (always on,
    /// audit or not; one sum of eight numbers per changed grain), and slow
    /// enough that the clock's round-off still resolves its contacts. A
    /// NaN, an infinity or a runaway speed is an error naming the grain,
    /// the quantity and the scene keys it comes from.
    #[inline(always)]
    pub(super) fn check_finite(&self, i: usize) -> Result<()> {
        let g = &self.grains[i];
        let f = &g.flight;
        let sum = f.r0.x + f.r0.y + f.r0.z + f.v0.x + f.v0.y + f.v0.z + g.charge + f.electric;
        // In one unit of round-off of the clock, eps t, the grain moves
        // |v| eps t: beyond RESOLVED_FRACTION of its radius its contacts are
        // no longer exact (the audit's tolerance).
        let reach = f.v0.norm_squared() * (self.now * self.now);
        let allowed = RESOLVED_PER_EPSILON * g.radius;
        if sum.is_finite() && reach <= allowed * allowed {
            return Ok(());
        }
        self.non_finite(i)
    }

    /// The error of [`World::check_finite`]: which value of grain `i` is not
    /// finite and the keys that most likely made it.
    #[cold]
    #[inline(never)]
    fn non_finite(&self, i: usize) -> Result<()> {
        let g = &self.grains[i];
        let f = &g.flight;
        let finite = |v: &nalgebra::Vector3<f64>| v.iter().all(|c| c.is_finite());
        let (what, keys) = if !g.charge.is_finite() || !f.electric.is_finite() {
            (
                format!("charge {:?} C", g.charge),
                "field.amplitude, grains.radius, grains.density, screening.* (threshold_scatter)",
            )
        } else if !finite(&f.v0) {
            (
                format!("velocity {:?} m/s", f.v0.as_slice()),
                "contact.* (restitutions, plate_roughness, min_separation_speed), field.amplitude, \
                 grains.density",
            )
        } else if !finite(&f.r0) {
            (
                format!("position {:?} m", f.r0.as_slice()),
                "cell.*, grains.* (init file), numerics.root_tolerance",
            )
        } else if f.v0.norm() * self.now > RESOLVED_PER_EPSILON * g.radius {
            return Err(Error::Simulation {
                time: self.now,
                message: format!(
                    "grain {i} moves at {:?} m/s: in one round-off of the clock ({:?} s) it moves \
                     more than {RESOLVED_FRACTION:?} of its radius, so its contacts are no longer \
                     exact (the grains heated without bound? look at \
                     contact.plate_roughness, contact.plate_restitution = 1, \
                     contact.grain_restitution = 1, field.amplitude)",
                    f.v0.norm(),
                    f64::EPSILON * self.now
                ),
            });
        } else {
            // Finite values whose sum overflows: not an error.
            return Ok(());
        };
        Err(Error::Simulation {
            time: self.now,
            message: format!(
                "grain {i} has a non-finite {what} after this event (likely from {keys})"
            ),
        })
    }

    /// Checks grain `i` against the gap and its neighbours.
    pub(super) fn audit_grain(&self, i: usize) -> Result<()> {
        let t = self.now;
        let (ri, _) = self.raw_state(i, t);
        let g = &self.grains[i];
        let fail = |message: String| Error::Simulation { time: t, message };
        if !ri.iter().all(|c| c.is_finite()) {
            return Err(fail(format!("audit: grain {i} has a non-finite position")));
        }
        if self.params.has_plates() {
            let slack = 1e-9 * g.radius;
            if ri.z < g.radius - slack || ri.z > self.params.gap - g.radius + slack {
                return Err(fail(format!(
                    "audit: grain {i} outside the gap at z = {:?} m",
                    ri.z
                )));
            }
        }
        if let Some(lists) = &self.lists {
            let off = (ri - lists.centre(i)).norm();
            if off > lists.reach() + 1e-9 * g.radius {
                return Err(fail(format!(
                    "audit: grain {i} left its skin sphere ({off:?} m from its centre, reach {:?} m)",
                    lists.reach()
                )));
            }
            if let Some(wrong) = lists.check(i) {
                return Err(fail(format!("audit: neighbour lists: {wrong}")));
            }
        }
        if let (Some(zones), true) = (&self.image_zones, g.is_flying()) {
            let (lo, hi) = zones.faces(i, g.radius, self.params.gap);
            let slack = 1e-9 * g.radius;
            if ri.z < lo - slack || ri.z > hi + slack {
                return Err(fail(format!(
                    "audit: grain {i} outside its image-force zone at z = {:?} m ({lo:?} to {hi:?})",
                    ri.z
                )));
            }
        }
        if let Some(cells) = &self.cells {
            let (lo, hi) = cells.bounds(cells.cell_of(i));
            let slack = 1e-9 * g.radius;
            for axis in 0..3 {
                if ri[axis] < lo[axis] - slack || ri[axis] > hi[axis] + slack {
                    return Err(fail(format!(
                        "audit: grain {i} left its cell along axis {axis} ({:?} not in [{:?}, {:?}])",
                        ri[axis], lo[axis], hi[axis]
                    )));
                }
            }
        }
        if let Some(cells) = self.grid() {
            let mut bad = None;
            cells.for_each_neighbor_cell(cells.cell_of(i), |nc| {
                cells.for_each_in_cell(nc.cell, |k| {
                    if k == i || bad.is_some() {
                        return;
                    }
                    let (rk, _) = self.raw_state(k, t);
                    let sigma = g.radius + self.grains[k].radius;
                    let dist = (rk + self.image_shift(nc.image) - ri).norm();
                    if dist < sigma * (1.0 - 1e-9) {
                        bad = Some((k, dist / sigma));
                    }
                });
            });
            if let Some((k, ratio)) = bad {
                return Err(fail(format!(
                    "audit: grains {i} and {k} overlap (distance {ratio:?} of contact)"
                )));
            }
        }
        Ok(())
    }
}
