//! Image-force zones near the plates (`[image_force]`,
//! docs/model-extensions.md, section 5).
//!
//! A conducting grain near an electrode feels, besides `q E`, the pull of
//! its image charge and the interaction of its induced dipole with the
//! images: the force that is `kF a^2 E^2` at contact becomes `q E` only a
//! few radii away. This module models that as a force factor constant
//! within horizontal slabs near each plate: inside a slab a flier moves on
//! the closed form of docs/model.md with its electric term `q E0 / m` scaled by
//! the slab's factor, and leaving a slab is an event (not a row of the
//! event stream) found by the certified plate-hit search, the slab's two
//! faces taking the place of the two plates.
//!
//! Owns the `[image_force]` scene section (keys, defaults, validation), the
//! zone law (face heights and factors) and each grain's current zone. The
//! zone-exit query is `engine::predict::time_of_exit_grain_zone`, the
//! crossing's rule `engine/options/image_zones.rs`; nothing here predicts
//! or applies an event.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// `[image_force]`: force factors in slabs near the plates.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ImageForceConfig {
    /// Image-force zones on or off (default off: the flight force is `q E`
    /// everywhere, docs/model.md).
    #[serde(default)]
    pub enabled: bool,
    /// Tops of the slabs, as the gap between grain and plate in grain
    /// radii, increasing (default `[0.1, 0.25, 0.5, 1, 2, 4]`). The same slabs lie
    /// below the top plate.
    #[serde(default = "default_edges")]
    pub edges: Vec<f64>,
    /// Force factor of each slab, nearest the plate first (default: `kF /
    /// kq` in the first slab, the image series at the middle of the others).
    #[serde(default)]
    pub factors: Option<Vec<f64>>,
}

fn default_edges() -> Vec<f64> {
    vec![0.1, 0.25, 0.5, 1.0, 2.0, 4.0]
}

impl Default for ImageForceConfig {
    fn default() -> Self {
        ImageForceConfig {
            enabled: false,
            edges: default_edges(),
            factors: None,
        }
    }
}

/// The force factor of the image series at a gap of `s` radii between a
/// grain and a grounded plate, for a grain carrying the contact charge
/// `kq a^2 E` and the induced dipole `4 pi eps0 a^3 E` of the field pushing
/// it away from the plate (docs/model-extensions.md):
///
/// ```text
/// f = 1 - (pi^2 / 6) u^2 + 4 u^3 - (36 / pi^2) u^4,   u = a / d = 1 / (2 (1 + s))
/// ```
///
/// (charge-image attraction, the two charge-dipole cross terms, the
/// dipole-image attraction; `d` is the distance to the image centre).
pub fn image_series_factor(s: f64) -> f64 {
    let u = 0.5 / (1.0 + s);
    let u2 = u * u;
    1.0 - PI * PI / 6.0 * u2 + 4.0 * u2 * u - 36.0 / (PI * PI) * u2 * u2
}

impl ImageForceConfig {
    /// The factors in force: the given ones, or the defaults for `edges`.
    pub fn resolved_factors(&self) -> Vec<f64> {
        if let Some(f) = &self.factors {
            return f.clone();
        }
        let contact = crate::model::constants::contact_force_coefficient()
            / crate::model::constants::charge_coefficient();
        (0..self.edges.len())
            .map(|k| {
                if k == 0 {
                    contact
                } else {
                    image_series_factor(0.5 * (self.edges[k - 1] + self.edges[k]))
                }
            })
            .collect()
    }

    /// Checks the section; `largest_radius` and `gap` are the scene's, so
    /// that the slabs of both plates fit in the gap without overlapping.
    pub fn validate(&self, largest_radius: f64, gap: f64) -> Result<()> {
        if !self.enabled {
            return Ok(());
        }
        if self.edges.is_empty() {
            return Err(Error::scene(
                "image_force.edges",
                "must list at least one slab top (gap in grain radii)",
            ));
        }
        let mut below = 0.0;
        for (k, &s) in self.edges.iter().enumerate() {
            if !s.is_finite() || s <= below {
                return Err(Error::scene(
                    &format!("image_force.edges[{k}]"),
                    format!(
                        "must be finite and larger than the slab top below it ({below}), got {s}"
                    ),
                ));
            }
            below = s;
        }
        if let Some(f) = &self.factors {
            if f.len() != self.edges.len() {
                return Err(Error::scene(
                    "image_force.factors",
                    format!(
                        "must give one factor per slab: {} factors for {} edges",
                        f.len(),
                        self.edges.len()
                    ),
                ));
            }
            for (k, &x) in f.iter().enumerate() {
                if !x.is_finite() || x <= 0.0 {
                    return Err(Error::scene(
                        &format!("image_force.factors[{k}]"),
                        format!("must be a finite number > 0, got {x}"),
                    ));
                }
            }
        }
        // Both plates' slabs: 2 a (1 + s_max) < H.
        let reach = 2.0 * largest_radius * (1.0 + below);
        if reach >= gap {
            return Err(Error::scene(
                "image_force.edges",
                format!(
                    "the slabs of the two plates overlap: the largest grain (radius {largest_radius} m) needs a gap above {reach} m for slabs up to {below} radii, but cell.gap = {gap} m"
                ),
            ));
        }
        Ok(())
    }

    /// The zone law of an enabled section, `None` when off.
    pub fn law(&self) -> Option<ImageForceLaw> {
        self.enabled.then(|| ImageForceLaw {
            edges: self.edges.clone(),
            factors: self.resolved_factors(),
        })
    }
}

/// The slabs and their factors, in grain radii (the same for every grain
/// measured in its own radius).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ImageForceLaw {
    /// Slab tops, gap in radii, increasing.
    pub edges: Vec<f64>,
    /// Factor of each slab, nearest the plate first.
    pub factors: Vec<f64>,
}

impl ImageForceLaw {
    /// Number of slabs at each plate.
    fn slabs(&self) -> usize {
        self.edges.len()
    }

    /// Index of the top zone (the slab touching the top plate). Zones count
    /// from the bottom: `0..K` the bottom slabs, `K` the free middle, `K +
    /// 1..=2K` the top slabs.
    pub fn top_zone(&self) -> usize {
        2 * self.slabs()
    }

    /// The force factor of zone `zone`.
    pub fn factor(&self, zone: usize) -> f64 {
        let k = self.slabs();
        match zone.cmp(&k) {
            std::cmp::Ordering::Less => self.factors[zone],
            std::cmp::Ordering::Equal => 1.0,
            std::cmp::Ordering::Greater => self.factors[2 * k - zone],
        }
    }

    /// Centre height of face `face` (`0` the bottom contact `a`, `2K + 1`
    /// the top contact `H - a`) for a grain of radius `a` in gap `gap`.
    pub fn face(&self, face: usize, radius: f64, gap: f64) -> f64 {
        let k = self.slabs();
        if face == 0 {
            radius
        } else if face <= k {
            radius + self.edges[face - 1] * radius
        } else if face <= 2 * k {
            gap - radius - self.edges[2 * k - face] * radius
        } else {
            gap - radius
        }
    }

    /// The zone holding centre height `z` (a grain on a face belongs to the
    /// zone above it, a grain on the top contact to the top zone).
    pub fn zone_at(&self, z: f64, radius: f64, gap: f64) -> usize {
        (1..=self.top_zone())
            .take_while(|&face| z >= self.face(face, radius, gap))
            .count()
    }
}

/// The zone law and each grain's current zone.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct ImageZones {
    law: ImageForceLaw,
    zone: Vec<u8>,
}

impl ImageZones {
    /// Zones of grains of the given radii at the given centre heights.
    pub fn new(law: ImageForceLaw, grains: impl Iterator<Item = (f64, f64)>, gap: f64) -> Self {
        let zone = grains
            .map(|(radius, z)| law.zone_at(z, radius, gap) as u8)
            .collect();
        ImageZones { law, zone }
    }

    /// The zone of grain `i`.
    pub fn zone(&self, i: usize) -> usize {
        self.zone[i] as usize
    }

    /// The force factor grain `i` flies with.
    pub fn factor(&self, i: usize) -> f64 {
        self.law.factor(self.zone(i))
    }

    /// Moves grain `i` one zone up or down; returns the centre height of
    /// the face it crossed.
    pub fn cross(&mut self, i: usize, up: bool, radius: f64, gap: f64) -> f64 {
        let from = self.zone(i);
        let (face, to) = if up {
            (from + 1, from + 1)
        } else {
            (from, from - 1)
        };
        self.zone[i] = to as u8;
        self.law.face(face, radius, gap)
    }

    /// The faces `(lo, hi)` of grain `i`'s zone, as centre heights.
    pub fn faces(&self, i: usize, radius: f64, gap: f64) -> (f64, f64) {
        let z = self.zone(i);
        (
            self.law.face(z, radius, gap),
            self.law.face(z + 1, radius, gap),
        )
    }

    /// The uppermost zone.
    pub fn top_zone(&self) -> usize {
        self.law.top_zone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// docs/model.md: "force factor about 0.83 at contact, 0.94 at one radius,
    /// 0.99 at five"; the truncated series gives 0.86 at contact (the exact
    /// value is kF / kq = 0.832, which the first slab uses).
    #[test]
    fn image_series_matches_the_model_values() {
        assert!((image_series_factor(0.0) - 0.861).abs() < 0.002);
        assert!((image_series_factor(1.0) - 0.94).abs() < 0.01);
        assert!((image_series_factor(5.0) - 0.99).abs() < 0.005);
        let f = ImageForceConfig::default().resolved_factors();
        assert!((f[0] - 1.52291 / 1.83022).abs() < 1e-5);
        assert!(f.windows(2).all(|w| w[0] < w[1]) && f[5] < 1.0);
    }

    fn default_law() -> ImageForceLaw {
        ImageForceConfig {
            enabled: true,
            ..Default::default()
        }
        .law()
        .unwrap()
    }

    /// Faces climb from the bottom contact to the top contact, and every
    /// height lies in the zone between the faces around it.
    #[test]
    fn zones_tile_the_gap() {
        let law = default_law();
        let (a, h) = (17.5e-6, 1.5e-3);
        let faces: Vec<f64> = (0..=law.top_zone() + 1)
            .map(|f| law.face(f, a, h))
            .collect();
        assert_eq!(faces[0], a);
        assert_eq!(*faces.last().unwrap(), h - a);
        assert!(faces.windows(2).all(|w| w[0] < w[1]));
        for zone in 0..=law.top_zone() {
            let mid = 0.5 * (faces[zone] + faces[zone + 1]);
            assert_eq!(law.zone_at(mid, a, h), zone);
            assert_eq!(law.zone_at(faces[zone], a, h), zone);
        }
        assert_eq!(law.zone_at(h - a, a, h), law.top_zone());
        assert_eq!(law.factor(6), 1.0);
        assert_eq!(law.factor(0), law.factor(12));
        assert_eq!(law.factor(2), law.factor(10));
    }
}
