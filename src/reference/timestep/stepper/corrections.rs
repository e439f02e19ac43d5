//! The corrections of the steps in which a contact begins or ends (the
//! force integrated only over the part of the step in contact), and the
//! tangential kick of rough plates at a rebound.
//!
//! Owns [`TimeStepper::correct`]; changes velocities only, never
//! positions, contacts or records.

use super::body::Plate;
use super::TimeStepper;
use nalgebra::Vector3;
use rand_distr::{Distribution, StandardNormal};

impl TimeStepper {
    /// Impulses that make the step in which a contact begins or ends
    /// integrate the force only over the part of the step in contact
    /// (trapezoid on the sub-interval instead of over the whole step; the
    /// dashpot force jumps at onset and at separation, and without this the
    /// restitution would depend on where in a step the contact begins, an
    /// O(dt) error). Then the tangential kick of rough plates at rebounds.
    pub(super) fn correct(&mut self) {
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
}
