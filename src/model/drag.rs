//! Linear (Stokes) drag of the gas in an open cell (`[medium]`,
//! docs/model.md, "Drag in air").
//!
//! A grain of radius `a` and mass `m` moving at `v` through a gas of
//! viscosity `eta` feels `-6 pi eta a v / C(Kn)`: the acceleration
//! `-gamma v` with the drag rate `gamma = 6 pi eta a / (m C)`, `C` the
//! Cunningham slip correction at Knudsen number `Kn = lambda / a`. With
//! gravity and the sinusoidal field the flight obeys the linear equation
//!
//! `z'' = -gamma z' - g + b sin(theta0 + w T)`, `x'' = -gamma x'`,
//!
//! whose solution is closed: with `E1(z) = (e^{zT} - 1) / z`,
//!
//! - `x(T) = x0 + vx0 E1(-gamma)` (a straight line in the stretched time
//!   `s = E1(-gamma) = (1 - e^{-gamma T}) / gamma`),
//! - `z(T) = z0 + vz0 E1(-gamma) - g D2(0, -gamma) + b Im(e^{i theta0}
//!   D2(i w, -gamma))`, `D2(p, q) = (E1(p) - E1(q)) / (p - q)` the second
//!   divided difference of `e^{zT}`,
//! - `z'(T) = vz0 e^{-gamma T} - g E1(-gamma) + b Im(e^{i theta0}
//!   e^{-gamma T} E1(gamma + i w))`.
//!
//! Every term is evaluated without cancellation: `D2` from its power series
//! when `(|p| + |q|) T < 1`, else from its definition (which then loses at
//! most a digit); `E1` from `expm1` and `1 - cos = 2 sin^2(x/2)`. At
//! `gamma = 0` the forms are those of the vacuum flight (the engine keeps
//! its own vacuum path, `model::trajectory`, so a drag-free scene pays
//! nothing).
//!
//! Owns the `[medium]` section (keys, defaults, validation), the drag
//! rate, the closed form above and the bounds on the derivatives of the
//! height that the certified searches take ([`DragBounds`]). It evaluates
//! trajectories; it never decides when events happen.

use crate::error::{Error, Result};
use nalgebra::Complex;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// `[medium]`: the gas between the plates (default: vacuum).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MediumConfig {
    /// Dynamic viscosity `eta`, Pa s (air at 20 C: `1.81e-5`); 0, the
    /// default, is the evacuated cell.
    #[serde(default)]
    pub viscosity: f64,
    /// Mean free path `lambda` of the gas molecules, m (air at 1 atm:
    /// `6.8e-8`), for the Cunningham slip correction; 0, the default, means
    /// no correction (for a 17.5 um grain in air it is 0.5%).
    #[serde(default)]
    pub mean_free_path: f64,
}

impl Default for MediumConfig {
    fn default() -> Self {
        MediumConfig {
            viscosity: 0.0,
            mean_free_path: 0.0,
        }
    }
}

impl MediumConfig {
    /// True for the evacuated cell: no drag at all.
    pub fn is_vacuum(&self) -> bool {
        self.viscosity == 0.0
    }

    /// Both keys finite and non-negative.
    pub fn validate(&self) -> Result<()> {
        for (key, value) in [
            ("medium.viscosity", self.viscosity),
            ("medium.mean_free_path", self.mean_free_path),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(Error::scene(
                    key,
                    format!(
                        "must be a finite number >= 0, got {}",
                        crate::scene::num(value)
                    ),
                ));
            }
        }
        Ok(())
    }

    /// What a picture's caption adds for this medium: nothing in vacuum,
    /// `", in a gas of viscosity ... Pa s"` otherwise.
    pub fn caption(&self) -> String {
        if self.is_vacuum() {
            String::new()
        } else {
            format!(
                ", in a gas of viscosity {} Pa s",
                crate::scene::num(self.viscosity)
            )
        }
    }

    /// The Cunningham slip correction `C = 1 + Kn (1.257 + 0.4 e^{-1.1 /
    /// Kn})`, `Kn = lambda / a` (Davies 1945): the Stokes drag divided by
    /// `C` (1 without a mean free path).
    pub fn slip_correction(&self, radius: f64) -> f64 {
        if self.mean_free_path == 0.0 {
            return 1.0;
        }
        let kn = self.mean_free_path / radius;
        1.0 + kn * (1.257 + 0.4 * (-1.1 / kn).exp())
    }

    /// The drag rate `gamma = 6 pi eta a / (m C)`, 1/s, of a grain of
    /// radius `radius` and mass `mass` (0 in vacuum); `1 / gamma` is its
    /// Stokes time.
    pub fn drag_rate(&self, radius: f64, mass: f64) -> f64 {
        if self.is_vacuum() {
            return 0.0;
        }
        6.0 * PI * self.viscosity * radius / (mass * self.slip_correction(radius))
    }
}

/// `(1 - e^{-gamma T}) / gamma`: how far a grain launched at unit speed
/// gets in `T` under drag alone (`T` at `gamma = 0`).
#[inline]
pub fn stretched_time(gamma: f64, dt: f64) -> f64 {
    if gamma == 0.0 {
        dt
    } else {
        -(-gamma * dt).exp_m1() / gamma
    }
}

/// The plane motion's two factors after `dt` under drag rate `gamma`:
/// the stretched time ([`stretched_time`]) and the speed's decay
/// `e^{-gamma dt}` (`x = x0 + vx0 s`, `vx = vx0 decay`).
#[inline]
pub fn stretch_and_decay(gamma: f64, dt: f64) -> (f64, f64) {
    (stretched_time(gamma, dt), (-gamma * dt).exp())
}

/// The time `T` at which [`stretched_time`] reaches `s`; infinite when it
/// never does (`s >= 1 / gamma`: the grain stops short).
#[inline]
pub fn time_of_stretch(gamma: f64, s: f64) -> f64 {
    if gamma == 0.0 {
        return s;
    }
    let x = gamma * s;
    if x >= 1.0 {
        f64::INFINITY
    } else {
        -(-x).ln_1p() / gamma
    }
}

/// The terms of one instant `T` that every part of the closed form shares:
/// one exponential and one sine-cosine.
#[derive(Debug, Clone, Copy)]
struct Turn {
    /// `e^{-gamma T} - 1`.
    em: f64,
    /// `sin wT`.
    sin: f64,
    /// `cos wT`.
    cos: f64,
    /// `1 - cos wT`, cancellation-free.
    one_minus_cos: f64,
}

impl Turn {
    #[inline]
    fn at(gamma: f64, w: f64, t: f64) -> Self {
        let terms = crate::numerics::fastmath::sin_cos_terms(w * t);
        Turn {
            em: (-gamma * t).exp_m1(),
            sin: terms.sin,
            cos: terms.cos,
            one_minus_cos: terms.one_minus_cos,
        }
    }
}

/// `D2(i w, -gamma) = (E1(i w) - E1(-gamma)) / (i w + gamma)`, the second
/// divided difference of `e^{zT}` at `0, i w, -gamma`, with `E1(z) =
/// (e^{zT} - 1) / z`: from its definition when `(w + gamma) T >= 1`
/// (which then loses at most a digit), else from its series `T^2 sum_n
/// h_n(i wT, -gamma T) / (n + 2)!`, `h_n` the complete homogeneous
/// polynomial.
#[inline]
fn d2(gamma: f64, w: f64, t: f64, turn: &Turn) -> Complex<f64> {
    let x = (w + gamma) * t;
    if x >= 1.0 {
        let e1_w = if w == 0.0 {
            Complex::new(t, 0.0)
        } else {
            Complex::new(turn.sin / w, turn.one_minus_cos / w)
        };
        let e1_gamma = Complex::new(-turn.em / gamma, 0.0);
        return (e1_w - e1_gamma) / Complex::new(gamma, w);
    }
    // h_n = pT h_{n-1} + (qT)^n with |h_n| <= (n + 1) x^n: summed until
    // that bound on the next term is below round-off of the sum (a term
    // itself can vanish early, when (pT)^(n+1) = (qT)^(n+1)).
    let (pt, qt) = (Complex::new(0.0, w * t), -gamma * t);
    let mut h = Complex::new(1.0, 0.0);
    let mut q_n = 1.0;
    let mut factorial = 2.0;
    let mut x_n = 1.0;
    let mut sum = h / factorial;
    for n in 1..40 {
        q_n *= qt;
        h = pt * h + q_n;
        factorial *= (n + 2) as f64;
        x_n *= x;
        sum += h / factorial;
        let next = (n + 2) as f64 * x_n * x / (factorial * (n + 3) as f64);
        if next * next <= 1e-34 * sum.norm_sqr() {
            break;
        }
    }
    sum * (t * t)
}

/// `D2(0, -gamma) = (T - E1(-gamma)) / gamma = T^2 (x - 1 + e^{-x}) / x^2`
/// at `x = gamma T` (`em = e^{-x} - 1`), from its series below `x = 1`.
#[inline]
fn d2_real(gamma: f64, t: f64, em: f64) -> f64 {
    let x = gamma * t;
    if x >= 1.0 {
        return (t + em / gamma) / gamma;
    }
    // sum_n (-x)^n / (n + 2)!, each term below the last by x / (n + 3).
    let mut term = 0.5;
    let mut sum = term;
    for n in 1..40 {
        term *= -x / (n + 2) as f64;
        sum += term;
        if term.abs() <= 1e-17 * sum {
            break;
        }
    }
    sum * (t * t)
}

/// The vertical motion of a flier under drag, from its anchor: the
/// constants of the closed form worked out once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DraggedMotion {
    /// Height at the anchor, m.
    pub z0: f64,
    /// Vertical velocity at the anchor, m/s.
    pub vz0: f64,
    /// Gravity `g`, m/s^2.
    pub gravity: f64,
    /// Electric acceleration amplitude `b`, m/s^2.
    pub electric: f64,
    /// Angular frequency `w` (0: DC, `sin0 = 1`).
    pub omega: f64,
    /// Drag rate `gamma > 0`, 1/s.
    pub drag: f64,
    /// `e^{i theta0}` of the field phase at the anchor.
    pub phase0: Complex<f64>,
}

/// Height and its first three derivatives at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DraggedKinematics {
    /// `z`, m.
    pub height: f64,
    /// `z'`, m/s.
    pub velocity: f64,
    /// `z''`, m/s^2.
    pub acceleration: f64,
    /// `z'''`, m/s^3.
    pub jerk: f64,
    /// `e^{i theta}`, the field phase at that instant.
    pub phase: Complex<f64>,
}

/// Bounds on the derivatives of the height over all later times, from one
/// instant: `|z''| <= second`, `|z'''| <= third`, `|z''''| <= fourth`.
///
/// Derivation: `z' = v_inf(T) + u e^{-gamma T}` with the steady state
/// `v_inf = -g / gamma + Im(b e^{i theta} / (gamma + i w))` and `u` the
/// transient at the anchor; so `z^(n) = (-gamma)^(n-1) u e^{-gamma T} +
/// v_inf^(n-1)`, and `|v_inf^(n-1)| = w^(n-1) |b| / sqrt(w^2 + gamma^2)`.
/// The transient only decays, so the bound at an instant holds for all
/// later ones.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DragBounds {
    /// Bound on `|z''|`, m/s^2.
    pub second: f64,
    /// Bound on `|z'''|`, m/s^3.
    pub third: f64,
    /// Bound on `|z''''|`, m/s^4.
    pub fourth: f64,
}

impl DraggedMotion {
    /// Height, velocity, acceleration and jerk at `T` after the anchor.
    pub fn kinematics(&self, dt: f64) -> DraggedKinematics {
        let (gamma, w, b, g) = (self.drag, self.omega, self.electric, self.gravity);
        let turn = Turn::at(gamma, w, dt);
        let phase = self.phase0 * Complex::new(turn.cos, turn.sin);
        let (height, velocity) = if dt == 0.0 {
            (self.z0, self.vz0)
        } else {
            let decay = 1.0 + turn.em;
            let stretch = -turn.em / gamma;
            let lift = self.phase0 * d2(gamma, w, dt, &turn);
            let height =
                self.z0 + self.vz0 * stretch - g * d2_real(gamma, dt, turn.em) + b * lift.im;
            // e^{-gamma T} E1(gamma + i w) = (e^{i wT} - e^{-gamma T}) / (gamma + i w).
            let gap = Complex::new(-turn.em - turn.one_minus_cos, turn.sin);
            let push = self.phase0 * gap / Complex::new(gamma, w);
            let velocity = self.vz0 * decay - g * stretch + b * push.im;
            (height, velocity)
        };
        let acceleration = b * phase.im - g - gamma * velocity;
        let jerk = b * w * phase.re - gamma * acceleration;
        DraggedKinematics {
            height,
            velocity,
            acceleration,
            jerk,
            phase,
        }
    }

    /// Bounds on the derivatives of the height from the instant of `k` on
    /// (see [`DragBounds`]), widened by a relative `1e-12` against
    /// round-off.
    pub fn bounds(&self, k: &DraggedKinematics) -> DragBounds {
        let (gamma, w) = (self.drag, self.omega);
        let steady_velocity =
            (k.phase * self.electric / Complex::new(gamma, w)).im - self.gravity / gamma;
        let transient = (k.velocity - steady_velocity).abs();
        let steady = self.electric.abs() / w.hypot(gamma);
        let widen = 1.0 + 1e-12;
        DragBounds {
            second: widen * (gamma * transient + w * steady),
            third: widen * (gamma * gamma * transient + w * w * steady),
            fourth: widen * (gamma.powi(3) * transient + w.powi(3) * steady),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn motion(gamma: f64, w: f64, theta0: f64) -> DraggedMotion {
        DraggedMotion {
            z0: 1e-4,
            vz0: 0.07,
            gravity: 9.81,
            electric: 40.0,
            omega: w,
            drag: gamma,
            phase0: Complex::new(theta0.cos(), theta0.sin()),
        }
    }

    /// The closed form solves `z'' = -gamma z' - g + b sin(theta)`: its
    /// velocity is the central difference of its height, and the
    /// acceleration the difference of the velocity, on both sides of the
    /// series' switch-over.
    #[test]
    fn closed_form_solves_the_equation_of_motion() {
        for &(gamma, w) in &[(30.0, 251.0), (30.0, 0.0), (2000.0, 60.0), (0.3, 25.0)] {
            let m = motion(gamma, w, 0.4);
            for &t in &[1e-6f64, 1e-4, 2e-3, 0.011, 0.05] {
                let h = 1e-7 * t.max(1e-4);
                let (lo, mid, hi) = (m.kinematics(t - h), m.kinematics(t), m.kinematics(t + h));
                let dz = (hi.height - lo.height) / (2.0 * h);
                let dv = (hi.velocity - lo.velocity) / (2.0 * h);
                assert!(
                    (dz - mid.velocity).abs() < 1e-7,
                    "{gamma} {w} {t}: {dz} {mid:?}"
                );
                let ode = m.electric * (0.4 + w * t).sin() - m.gravity - gamma * mid.velocity;
                assert!((mid.acceleration - ode).abs() < 1e-9);
                assert!((dv - ode).abs() < 1e-4 * (1.0 + ode.abs()), "{dv} {ode}");
            }
        }
    }

    /// At small drag the flight tends to the vacuum one,
    /// `z0 + vz0 T - g T^2 / 2 + (b / w^2)(sin th0 - sin th + w T cos th0)`.
    #[test]
    fn small_drag_tends_to_the_vacuum_flight() {
        let (w, th0) = (251.0, 0.4f64);
        let m = motion(1e-9, w, th0);
        for &t in &[1e-5, 3e-3, 0.04] {
            let b = m.electric;
            let want = m.z0 + m.vz0 * t - 0.5 * m.gravity * t * t
                + b / (w * w) * (th0.sin() - (th0 + w * t).sin() + w * t * th0.cos());
            assert!((m.kinematics(t).height - want).abs() < 1e-13, "{t}");
        }
    }

    /// The stretched time and its inverse (at `gamma T` of a few: beyond,
    /// a grain has all but stopped and the inverse is ill-conditioned).
    #[test]
    fn stretch_inverts() {
        for &g in &[0.0, 1e-3, 30.0] {
            for &t in &[0.0, 1e-9, 0.01, 0.1] {
                let s = stretched_time(g, t);
                assert!((time_of_stretch(g, s) - t).abs() <= 1e-14 * t.max(1e-300) + 1e-300);
            }
        }
        assert_eq!(time_of_stretch(30.0, 1.0 / 30.0), f64::INFINITY);
    }

    /// Stokes time of a 17.5 um copper grain in air: about 34 ms.
    #[test]
    fn stokes_time_of_a_copper_grain_in_air() {
        let medium = MediumConfig {
            viscosity: 1.81e-5,
            mean_free_path: 0.0,
        };
        let a: f64 = 17.5e-6;
        let m = 4.0 / 3.0 * PI * a.powi(3) * 8960.0;
        let tau = 1.0 / medium.drag_rate(a, m);
        // m / (6 pi eta a) = 2 a^2 rho / (9 eta).
        assert!((tau - 2.0 * a * a * 8960.0 / (9.0 * 1.81e-5)).abs() < 1e-15);
        assert!((0.03..0.04).contains(&tau));
        let slip = MediumConfig {
            mean_free_path: 6.8e-8,
            ..medium
        };
        assert!((slip.slip_correction(a) - (1.0 + 6.8e-8 / a * 1.257)).abs() < 1e-12);
    }
}
