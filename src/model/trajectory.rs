//! Analytic flight between events (docs/model.md, "Flight").
//!
//! Owns the closed-form motion of a flying grain under gravity and the field:
//! `x, y` linear, `z(T) = z0 + vz0 T - g T^2 / 2 + b Phi(T)` with
//! `b = q E0 / m` and `Phi'' = sin(theta0 + w T)` (AC) or `Phi'' = 1` (DC).
//! It evaluates trajectories; it never decides when events happen.

use crate::model::drag::DraggedMotion;
use nalgebra::Vector3;

/// What drives every flier alike: gravity and the field's time dependence.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Drive {
    /// Gravitational acceleration `g`, m/s^2 (pointing down).
    pub gravity: f64,
    /// Angular frequency `w`, rad/s; 0 for DC or no field.
    pub omega: f64,
    /// Drag rate `gamma` of the gas, 1/s (`model::drag`); 0 in vacuum.
    #[serde(default)]
    pub drag: f64,
}

impl Drive {
    /// The time in which a force-free grain covers the stretched time `s`
    /// ([`crate::model::drag::time_of_stretch`]; `s` in vacuum, infinite
    /// when out of reach).
    #[inline(always)]
    pub fn unstretched(&self, s: f64) -> f64 {
        crate::model::drag::time_of_stretch(self.drag, s)
    }
}

/// The vertical motion of one flier measured from its anchor time:
/// height, velocity and acceleration as functions of `T = t - t0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VerticalMotion {
    /// Height at the anchor, m.
    pub z0: f64,
    /// Vertical velocity at the anchor, m/s.
    pub vz0: f64,
    /// Gravity `g`, m/s^2.
    pub gravity: f64,
    /// Electric acceleration amplitude `b = q E0 / m`, m/s^2.
    pub electric: f64,
    /// Angular frequency `w`; 0 means the electric acceleration is constant.
    pub omega: f64,
    /// `sin` of the field phase at the anchor (1 for DC).
    pub sin0: f64,
    /// `cos` of the field phase at the anchor (0 for DC).
    pub cos0: f64,
    /// Drag rate `gamma`, 1/s; 0 in vacuum (`model::drag`).
    pub drag: f64,
}

impl VerticalMotion {
    /// True when the vertical motion is a parabola (DC or no field, no
    /// drag).
    #[inline]
    pub fn is_parabolic(&self) -> bool {
        (self.omega == 0.0 || self.electric == 0.0) && self.drag == 0.0
    }

    /// The closed form of this motion under drag (`drag > 0`).
    #[inline]
    pub fn dragged(&self) -> DraggedMotion {
        DraggedMotion {
            z0: self.z0,
            vz0: self.vz0,
            gravity: self.gravity,
            electric: self.electric,
            omega: self.omega,
            drag: self.drag,
            phase0: nalgebra::Complex::new(self.cos0, self.sin0),
        }
    }

    /// The constant acceleration of a parabolic flight.
    #[inline]
    pub fn constant_acceleration(&self) -> f64 {
        if self.electric == 0.0 {
            -self.gravity
        } else {
            self.electric * self.sin0 - self.gravity
        }
    }

    /// Height, velocity, acceleration and jerk at `T`, from one evaluation
    /// of the field phase.
    #[inline]
    pub fn kinematics(&self, dt: f64) -> VerticalKinematics {
        if self.drag != 0.0 {
            let k = self.dragged().kinematics(dt);
            return VerticalKinematics {
                height: k.height,
                velocity: k.velocity,
                acceleration: k.acceleration,
                jerk: k.jerk,
            };
        }
        if dt == 0.0 {
            // The anchor itself (what the general form gives exactly at 0).
            return VerticalKinematics {
                height: self.z0,
                velocity: self.vz0,
                acceleration: self.electric * self.sin0 - self.gravity,
                jerk: self.electric * (self.omega * self.cos0),
            };
        }
        if self.electric == 0.0 {
            return VerticalKinematics {
                height: self.z0 + self.vz0 * dt - 0.5 * self.gravity * dt * dt,
                velocity: self.vz0 - self.gravity * dt,
                acceleration: -self.gravity,
                jerk: 0.0,
            };
        }
        if self.omega == 0.0 {
            // DC: E = E0 constant, sin0 = 1.
            let b = self.electric;
            return VerticalKinematics {
                height: self.z0 + self.vz0 * dt - 0.5 * self.gravity * dt * dt
                    + b * (0.5 * dt * dt * self.sin0),
                velocity: (self.vz0 - self.gravity * dt) + b * (dt * self.sin0),
                acceleration: b * self.sin0 - self.gravity,
                jerk: 0.0,
            };
        }
        AcMotion::new(self).kinematics(dt)
    }

    /// Height `z(T)`, m.
    #[inline]
    pub fn height(&self, dt: f64) -> f64 {
        self.height_velocity(dt).0
    }

    /// Vertical velocity `z'(T)`, m/s.
    #[inline]
    pub fn velocity(&self, dt: f64) -> f64 {
        self.velocity_acceleration(dt).0
    }

    /// Height and vertical velocity at `T`.
    #[inline]
    pub fn height_velocity(&self, dt: f64) -> (f64, f64) {
        let k = self.kinematics(dt);
        (k.height, k.velocity)
    }

    /// Vertical velocity and acceleration at `T`.
    #[inline]
    pub fn velocity_acceleration(&self, dt: f64) -> (f64, f64) {
        let k = self.kinematics(dt);
        (k.velocity, k.acceleration)
    }

    /// Vertical acceleration at `T`, m/s^2.
    #[inline]
    pub fn acceleration(&self, dt: f64) -> f64 {
        self.velocity_acceleration(dt).1
    }

    /// The same motion re-anchored `dt` later (the field phase rotated by
    /// `w dt`).
    pub fn advanced(&self, dt: f64) -> VerticalMotion {
        if dt == 0.0 {
            return *self;
        }
        let (z0, vz0) = self.height_velocity(dt);
        let (sin0, cos0) = if self.omega == 0.0 {
            (self.sin0, self.cos0)
        } else {
            let (s, c) = (self.omega * dt).sin_cos();
            (self.sin0 * c + self.cos0 * s, self.cos0 * c - self.sin0 * s)
        };
        VerticalMotion {
            z0,
            vz0,
            sin0,
            cos0,
            ..*self
        }
    }

    /// The largest magnitude the vertical acceleration can reach from the
    /// anchor on, m/s^2 (under drag: [`crate::model::drag::DragBounds`]).
    #[inline]
    pub fn max_acceleration(&self) -> f64 {
        if self.drag != 0.0 {
            let motion = self.dragged();
            return motion.bounds(&motion.kinematics(0.0)).second;
        }
        self.electric.abs() + self.gravity.abs()
    }
}

/// An AC vertical motion (`w > 0`, `b != 0`) with its constants worked
/// out once, for the searches that sample one flight many times:
/// `z(T) = z0 + vz0 T - g T^2 / 2 + s (1 - cos wT) + c (wT - sin wT)`
/// with `s = b sin(theta0) / w^2` and `c = b cos(theta0) / w^2`, the
/// complements cancellation-free at small `wT`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AcMotion {
    z0: f64,
    vz0: f64,
    gravity: f64,
    omega: f64,
    /// `b sin(theta0) / w^2`, m.
    s: f64,
    /// `b cos(theta0) / w^2`, m.
    c: f64,
    /// `b / w^2`, m: the amplitude of the electric term of the height.
    b_w2: f64,
}

/// The drift parabola `C(T) = z0 + s + (vz0 + w c) T - g T^2 / 2` of an AC
/// motion (the height without its oscillation `-(b / w^2) sin(theta)`), and
/// the oscillation's amplitudes in height and velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drift {
    /// `C(0)`, m.
    pub offset: f64,
    /// `C'(0)`, m/s.
    pub slope: f64,
    /// `|b| / w^2`, m.
    pub height_amplitude: f64,
    /// `|b| / w`, m/s.
    pub velocity_amplitude: f64,
}

impl AcMotion {
    /// The constants of an AC `motion`.
    #[inline]
    pub fn new(motion: &VerticalMotion) -> Self {
        let w = motion.omega;
        // A product, not a quotient: the reciprocal does not wait for the
        // charge, which arrives last.
        let b_w2 = motion.electric * (1.0 / (w * w));
        AcMotion {
            z0: motion.z0,
            vz0: motion.vz0,
            gravity: motion.gravity,
            omega: w,
            s: b_w2 * motion.sin0,
            c: b_w2 * motion.cos0,
            b_w2,
        }
    }

    /// The constants of `h = sign (z - level)` for an AC `motion` and
    /// `sign = +1` or `-1`: the level and the sign folded in (exact but
    /// for the rounding of `z0 - level`), the sign into the reciprocal
    /// `sign / w^2` so that the electric term, which arrives last, is one
    /// product from `b / w^2`.
    #[inline]
    pub fn about_level(motion: &VerticalMotion, level: f64, sign: f64) -> Self {
        let w = motion.omega;
        let b_w2 = motion.electric * (sign * (1.0 / (w * w)));
        AcMotion {
            z0: sign * (motion.z0 - level),
            vz0: sign * motion.vz0,
            gravity: sign * motion.gravity,
            omega: w,
            s: b_w2 * motion.sin0,
            c: b_w2 * motion.cos0,
            b_w2,
        }
    }

    /// The drift parabola and the oscillation's amplitudes, from the
    /// constants above (no further division).
    #[inline]
    pub fn drift(&self) -> Drift {
        let w = self.omega;
        Drift {
            offset: self.z0 + self.s,
            slope: self.vz0 + w * self.c,
            height_amplitude: self.b_w2.abs(),
            velocity_amplitude: self.b_w2.abs() * w,
        }
    }

    /// Height, velocity, acceleration and jerk at `T`, from one evaluation
    /// of sine and cosine.
    #[inline]
    pub fn kinematics(&self, dt: f64) -> VerticalKinematics {
        self.kinematics_and_turn(dt).0
    }

    /// [`AcMotion::kinematics`] and the field's turn `(sin wT, cos wT)`
    /// since the anchor. Always inline: its results feed the next steps of
    /// a search at once, which a call would route through memory.
    #[inline(always)]
    pub fn kinematics_and_turn(&self, dt: f64) -> (VerticalKinematics, (f64, f64)) {
        let w = self.omega;
        let t = crate::numerics::fastmath::sin_cos_terms(w * dt);
        let (s, c) = (self.s, self.c);
        let kinematics = VerticalKinematics {
            height: (self.z0 + self.vz0 * dt - 0.5 * self.gravity * dt * dt)
                + (s * t.one_minus_cos + c * t.x_minus_sin),
            velocity: (self.vz0 - self.gravity * dt) + w * (s * t.sin + c * t.one_minus_cos),
            acceleration: (w * w) * (s * t.cos + c * t.sin) - self.gravity,
            jerk: (w * w * w) * (c * t.cos - s * t.sin),
        };
        (kinematics, (t.sin, t.cos))
    }
}

impl AcMotion {
    /// [`AcMotion::kinematics`] to about `1e-8` of the electric terms, from
    /// [`crate::numerics::fastmath::rough_sin_cos`]: for first guesses only.
    #[inline]
    pub fn rough_kinematics(&self, dt: f64) -> VerticalKinematics {
        let w = self.omega;
        let x = w * dt;
        let (sin, cos) = crate::numerics::fastmath::rough_sin_cos(x);
        let (s, c) = (self.s, self.c);
        VerticalKinematics {
            height: (self.z0 + self.vz0 * dt - 0.5 * self.gravity * dt * dt)
                + (s * (1.0 - cos) + c * (x - sin)),
            velocity: (self.vz0 - self.gravity * dt) + w * (s * sin + c * (1.0 - cos)),
            acceleration: (w * w) * (s * cos + c * sin) - self.gravity,
            jerk: (w * w * w) * (c * cos - s * sin),
        }
    }
}

/// The vertical state of a flier at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VerticalKinematics {
    /// Height `z`, m.
    pub height: f64,
    /// Velocity `z'`, m/s.
    pub velocity: f64,
    /// Acceleration `z''`, m/s^2.
    pub acceleration: f64,
    /// Jerk `z'''`, m/s^3.
    pub jerk: f64,
}

/// A flier's anchor: its state at the instant `t0` of its last event. The
/// trajectory is a pure function of the anchor, the charge and the drive.
/// Laid out in this order (`repr(C)`): time, position and velocity first,
/// what a straight-line pair test reads (see [`crate::engine::grain::Grain`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[repr(C)]
pub struct Flight {
    /// Anchor time, s.
    pub t0: f64,
    /// Position at `t0`, m (x, y inside the periodic box).
    pub r0: Vector3<f64>,
    /// Velocity at `t0`, m/s.
    pub v0: Vector3<f64>,
    /// Electric acceleration amplitude `b = q E0 / m`, m/s^2.
    pub electric: f64,
    /// `sin` of the field phase at `t0` (1 for DC).
    pub sin0: f64,
    /// `cos` of the field phase at `t0` (0 for DC).
    pub cos0: f64,
}

impl Flight {
    /// A flight that stands still: no velocity, no force (a resting grain).
    pub fn at_rest(t0: f64, r0: Vector3<f64>) -> Self {
        Flight {
            t0,
            r0,
            v0: Vector3::zeros(),
            electric: 0.0,
            sin0: 1.0,
            cos0: 0.0,
        }
    }

    /// The vertical part of this flight.
    #[inline]
    pub fn vertical(&self, drive: &Drive) -> VerticalMotion {
        VerticalMotion {
            z0: self.r0.z,
            vz0: self.v0.z,
            gravity: drive.gravity,
            electric: self.electric,
            omega: drive.omega,
            sin0: self.sin0,
            cos0: self.cos0,
            drag: drive.drag,
        }
    }

    /// The largest magnitude of the acceleration (all three components)
    /// from the anchor on, m/s^2: the vertical bound, and under drag the
    /// horizontal `gamma |v_xy|`, which only decays.
    #[inline]
    pub fn max_acceleration(&self, drive: &Drive) -> f64 {
        let vertical = self.vertical(drive).max_acceleration();
        if drive.drag == 0.0 {
            return vertical;
        }
        vertical + drive.drag * self.v0.x.hypot(self.v0.y)
    }

    /// Position and velocity at absolute time `t` of a flight with no
    /// vertical force and no drag (no gravity, no electric term): the straight line
    /// that [`Flight::state_at`] reduces to then (`z0 + vz0 T - 0 =
    /// z0 + vz0 T` exactly, for `t >= t0`), without evaluating the terms
    /// that vanish.
    #[inline(always)]
    pub fn straight_state_at(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        let dt = t - self.t0;
        (self.r0 + self.v0 * dt, self.v0)
    }

    /// Position and velocity in the plane at absolute time `t`, `[x, y,
    /// vx, vy]` (x, y not wrapped): a straight line, under drag in the
    /// stretched time with the speed decaying as `e^{-gamma T}`.
    #[inline(always)]
    pub fn planar_state_at(&self, drive: &Drive, t: f64) -> [f64; 4] {
        let dt = t - self.t0;
        let (r, v) = (self.r0, self.v0);
        if drive.drag == 0.0 {
            return [r.x + v.x * dt, r.y + v.y * dt, v.x, v.y];
        }
        let (s, decay) = crate::model::drag::stretch_and_decay(drive.drag, dt);
        [r.x + v.x * s, r.y + v.y * s, v.x * decay, v.y * decay]
    }

    /// Position and velocity at absolute time `t` (x, y not wrapped).
    #[inline(always)]
    pub fn state_at(&self, drive: &Drive, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        let (z, vz) = self.vertical(drive).height_velocity(t - self.t0);
        let [x, y, vx, vy] = self.planar_state_at(drive, t);
        (Vector3::new(x, y, z), Vector3::new(vx, vy, vz))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ac_height_matches_model_formula() {
        // docs/model.md: z = z0 + v0 T - g T^2/2 + (b/w^2)[-sin(wt+phi) + sin(wt0+phi) + w T cos(wt0+phi)]
        let (w, b, g, th0) = (250.0f64, 17.0, 9.81, 0.7f64);
        let m = VerticalMotion {
            drag: 0.0,
            z0: 1e-3,
            vz0: 0.05,
            gravity: g,
            electric: b,
            omega: w,
            sin0: th0.sin(),
            cos0: th0.cos(),
        };
        for &dt in &[0.0, 1e-4, 3e-3, 0.02] {
            let want = 1e-3 + 0.05 * dt - 0.5 * g * dt * dt
                + b / (w * w) * (-(th0 + w * dt).sin() + th0.sin() + w * dt * th0.cos());
            assert!((m.height(dt) - want).abs() < 1e-16);
            // velocity is the derivative
            let h = 1e-7;
            let num = (m.height(dt + h) - m.height(dt - h)) / (2.0 * h);
            assert!((m.velocity(dt) - num).abs() < 1e-7);
            // Acceleration and jerk: docs/model.md's b sin(theta) - g and its derivative.
            let k = m.kinematics(dt);
            let theta = th0 + w * dt;
            assert!((k.acceleration - (b * theta.sin() - g)).abs() < 1e-12);
            assert!((k.jerk - b * w * theta.cos()).abs() < 1e-9);
        }
    }
}
