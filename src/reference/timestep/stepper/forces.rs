//! The forces of one step at the current positions: gravity, the field
//! on a flier, the contact charge and force at a plate, the springs of
//! the plate and grain contacts, and the implicit dashpot (Gauss-Seidel
//! sweeps when grains share contacts), then the closing kick.
//!
//! Owns [`TimeStepper::evaluate`] and the dashpot solve; finds the grain
//! contacts through `pairs`, and never records an event.

use super::body::{Plate, PlateNow};
use super::{TimeStepper, MAX_SWEEPS};
use crate::error::{Error, Result};
use nalgebra::Vector3;

impl TimeStepper {
    /// Charges, contacts and forces at the current positions. Normally the
    /// velocities become `v_half + a dt / 2` with the dashpot implicit in
    /// them; `initial` keeps the velocities and evaluates the dashpot at
    /// them (the state at `t = 0`).
    pub(super) fn evaluate(&mut self, t: f64, initial: bool) -> Result<()> {
        let e = self.params.field.value(t);
        self.field_now = e;
        let h = 0.5 * self.dt;
        self.body_forces(t, e)?;
        self.find_pairs(t, initial)?;
        self.add_pair_springs();
        if initial {
            self.dashpots_at_initial_velocities(h);
        } else {
            self.kick_with_implicit_dashpots(h);
        }
        self.add_dashpot_forces(h);
        self.closing_kick(h, initial);
        Ok(())
    }

    /// Every grain's own forces in field `e`: gravity, and the field on its
    /// charge in flight, or at a plate the contact charge, the contact
    /// force `kF a^2 E^2` and the plate's spring (the contact listed in
    /// `plates_now`).
    fn body_forces(&mut self, t: f64, e: f64) -> Result<()> {
        let e2 = e * e;
        let g = self.params.gravity;
        let gap = self.params.gap;
        let plates = self.params.has_plates();
        let (kq, kf) = (self.charging.kq, self.charging.kf);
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
        Ok(())
    }

    /// The springs of the grain contacts, equal and opposite along the
    /// contact normal.
    fn add_pair_springs(&mut self) {
        for p in &self.pairs {
            let (i, j) = (p.i as usize, p.j as usize);
            self.force[i] += p.n * p.spring;
            self.force[j] -= p.n * p.spring;
        }
    }

    /// The dashpot impulses over half a step `h` at the velocities of the
    /// state at `t = 0` (kept as they are).
    fn dashpots_at_initial_velocities(&mut self, h: f64) {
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
    }

    /// The closing half kick by the forces without dashpots, then the
    /// dashpots solved implicitly in the velocities.
    fn kick_with_implicit_dashpots(&mut self, h: f64) {
        for k in 0..self.bodies.len() {
            self.bodies[k].v = self.v_half[k] + self.force[k] * (h / self.bodies[k].mass);
        }
        self.solve_dashpots();
    }

    /// The dashpot forces (impulse over the half step `h`) added to the
    /// contacts' normal forces and to the grains' forces.
    fn add_dashpot_forces(&mut self, h: f64) {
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
    }

    /// The accelerations from the total forces and, except at `t = 0`, the
    /// velocities at the end of the step.
    fn closing_kick(&mut self, h: f64, initial: bool) {
        for k in 0..self.bodies.len() {
            let b = &mut self.bodies[k];
            b.a = self.force[k] / b.mass;
            if !initial {
                b.v = self.v_half[k] + b.a * h;
            }
        }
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
}
