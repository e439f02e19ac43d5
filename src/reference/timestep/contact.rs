//! The soft normal contact of the time-stepped integrator: a linear spring
//! and dashpot whose stiffness follows from a chosen contact duration and
//! whose damping follows from the scene's restitution.
//!
//! Owns the derivation of `k` and `gamma` and the force law; it knows
//! nothing about grains, plates or steps.
//!
//! # Derivation
//!
//! Along the line of contact let `x > 0` be the overlap and `m` the reduced
//! mass (`m` itself at a plate, `m_i m_j / (m_i + m_j)` between grains).
//! The contact pushes the bodies apart with
//!
//! ```text
//! f = k x + 2 m gamma x'            (m x'' = -f while x > 0)
//! ```
//!
//! so `x'' + 2 gamma x' + w0^2 x = 0` with `w0^2 = k / m`. An impact that
//! starts at `x = 0` with approach speed `v` follows
//! `x = (v / wd) exp(-gamma t) sin(wd t)`, `wd = sqrt(w0^2 - gamma^2)`,
//! and ends at `x = 0` after the contact duration `t_c = pi / wd`, with
//! separation speed `v exp(-gamma t_c)`. Hence
//!
//! ```text
//! e = exp(-gamma t_c) = exp(-pi gamma / wd),
//! gamma = -ln(e) / t_c,   wd = pi / t_c,   k = m (wd^2 + gamma^2).
//! ```
//!
//! The force is not clipped at zero: near the end of a damped contact it is
//! briefly attractive, which is what makes `e = exp(-gamma t_c)` exact (a
//! clipped force would end the contact early and raise the restitution).
//! `e = 0` is taken as critical damping (`gamma = w0 = pi / t_c`): the
//! bodies then never separate by themselves, the soft counterpart of a
//! perfectly plastic impact.

/// One linear spring-dashpot law, per unit reduced mass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactLaw {
    /// The restitution it reproduces, `e`.
    pub restitution: f64,
    /// Contact duration `t_c = pi / wd` of a free impact, s.
    pub duration: f64,
    /// `w0^2 = k / m`, 1/s^2.
    pub omega0_sq: f64,
    /// Damping rate `gamma`, 1/s (the force is `2 m gamma x'`).
    pub gamma: f64,
}

impl ContactLaw {
    /// The law with restitution `e` (in `[0, 1]`) and contact duration
    /// `duration` (> 0).
    pub fn new(e: f64, duration: f64) -> Self {
        let wd = std::f64::consts::PI / duration;
        let (omega0_sq, gamma) = if e > 0.0 {
            let gamma = -e.ln() / duration;
            (wd * wd + gamma * gamma, gamma)
        } else {
            (wd * wd, wd)
        };
        ContactLaw {
            restitution: e,
            duration,
            omega0_sq,
            gamma,
        }
    }

    /// Stiffness `k = m w0^2` for reduced mass `m`, N/m.
    pub fn stiffness(&self, reduced_mass: f64) -> f64 {
        reduced_mass * self.omega0_sq
    }

    /// Damped angular frequency `wd = sqrt(w0^2 - gamma^2)`, rad/s (0 at
    /// critical damping).
    pub fn damped_frequency(&self) -> f64 {
        (self.omega0_sq - self.gamma * self.gamma).max(0.0).sqrt()
    }

    /// The restitution implied by `k` and `gamma`: `exp(-pi gamma / wd)`
    /// (0 at critical damping).
    pub fn implied_restitution(&self) -> f64 {
        let wd = self.damped_frequency();
        if wd > 0.0 {
            (-std::f64::consts::PI * self.gamma / wd).exp()
        } else {
            0.0
        }
    }

    /// Elastic part of the repulsive force, `k x`, N.
    #[inline]
    pub fn spring_force(&self, reduced_mass: f64, overlap: f64) -> f64 {
        reduced_mass * self.omega0_sq * overlap
    }

    /// Dashpot part of the repulsive force, `2 m gamma x'`, N (`x'` the rate
    /// at which the overlap grows).
    #[inline]
    pub fn damping_force(&self, reduced_mass: f64, overlap_rate: f64) -> f64 {
        2.0 * reduced_mass * self.gamma * overlap_rate
    }

    /// Free response of the exact law, for checks: the overlap and its rate
    /// at time `t` after an impact at approach speed `v` (valid while the
    /// overlap is positive, `t < t_c`).
    pub fn free_impact(&self, v: f64, t: f64) -> (f64, f64) {
        let wd = self.damped_frequency();
        let decay = (-self.gamma * t).exp();
        if wd > 0.0 {
            let (s, c) = (wd * t).sin_cos();
            (v / wd * decay * s, v * decay * (c - self.gamma / wd * s))
        } else {
            (v * t * decay, v * decay * (1.0 - self.gamma * t))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn damping_reproduces_the_restitution() {
        for e in [1.0, 0.99, 0.9, 0.8, 0.5, 0.1, 1e-3] {
            let law = ContactLaw::new(e, 2e-5);
            assert!((law.implied_restitution() - e).abs() < 1e-14 * e.max(1e-3));
            assert!((law.damped_frequency() * law.duration - std::f64::consts::PI).abs() < 1e-12);
            // The exact free impact ends at t_c with speed e v.
            let (x, rate) = law.free_impact(0.3, law.duration);
            assert!(x.abs() < 1e-15);
            assert!((rate / -0.3 - e).abs() < 1e-12);
        }
        let plastic = ContactLaw::new(0.0, 2e-5);
        assert_eq!(plastic.implied_restitution(), 0.0);
        assert_eq!(plastic.gamma * plastic.gamma, plastic.omega0_sq);
    }
}
