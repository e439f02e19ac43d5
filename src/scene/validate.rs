//! The checks of a deserialized [`Scene`]: every value in its range and
//! every combination the engine relies on, one function a section.
//!
//! Owns the rules of docs/scene.md and their messages, `key: reason`, which
//! tests pin word for word. It may not change a value or fill a default
//! (that is serde's, in `config.rs`), and it runs no physics.

use super::config::{init_name, Init, Walls};
use super::{num, Scene};
use crate::error::{Error, Result};

/// Largest accepted `numerics.root_tolerance`.
pub const MAX_ROOT_TOLERANCE: f64 = 1e-3;

/// `x > 0`.
fn positive(key: &str, x: f64) -> Result<()> {
    if x > 0.0 {
        Ok(())
    } else {
        Err(Error::scene(
            key,
            format!("must be positive, got {}", num(x)),
        ))
    }
}

/// `x >= 0`.
fn non_negative(key: &str, x: f64) -> Result<()> {
    if x >= 0.0 {
        Ok(())
    } else {
        Err(Error::scene(key, format!("must be >= 0, got {}", num(x))))
    }
}

/// `x` in `[0, 1]`.
fn unit_interval(key: &str, x: f64) -> Result<()> {
    if (0.0..=1.0).contains(&x) {
        Ok(())
    } else {
        Err(Error::scene(
            key,
            format!("must lie in [0, 1], got {}", num(x)),
        ))
    }
}

impl Scene {
    /// Checks every value and every combination the engine relies on; the
    /// error names the key and the reason. The rules are listed in
    /// docs/scene.md.
    ///
    /// The checks run in a fixed order (the first failure is the one
    /// reported): every number finite, the species, the run's times, the
    /// field schedule, the analysis, then section by section. A scene read
    /// from a file or text is also checked for the resolutions of the
    /// clock and the positions (`resolution.rs`).
    pub fn validate(&self) -> Result<()> {
        self.check_finite()?;
        self.validate_species()?;
        self.validate_run_times()?;
        self.validate_schedule()?;
        self.validate_analysis()?;
        self.validate_cell()?;
        self.validate_field_and_gravity()?;
        self.validate_grain_count_and_init()?;
        self.validate_grain_size()?;
        self.validate_contact()?;
        self.validate_screening()?;
        self.validate_image_force()?;
        self.validate_medium()?;
        self.validate_duration_and_numerics()
    }

    /// Every floating-point key of `float_keys` is finite.
    fn check_finite(&self) -> Result<()> {
        for (key, value) in self.float_keys() {
            if !value.is_finite() {
                return Err(Error::scene(
                    key,
                    format!("must be a finite number, got {value}"),
                ));
            }
        }
        Ok(())
    }

    /// `[[grains.species]]`: a finite positive radius and density, a
    /// count, grains that fit, and an init that places species.
    fn validate_species(&self) -> Result<()> {
        for (k, sp) in self.grains.species.iter().enumerate() {
            for (name, value) in [("radius", sp.radius), ("density", sp.density)] {
                let key = format!("grains.species[{k}].{name}");
                if !value.is_finite() {
                    return Err(Error::scene(
                        &key,
                        format!("must be a finite number, got {value}"),
                    ));
                }
                positive(&key, value)?;
            }
            if sp.count == 0 {
                return Err(Error::scene(
                    &format!("grains.species[{k}].count"),
                    "must be positive, got 0",
                ));
            }
            let d = 2.0 * sp.radius;
            if self.cell.walls == Walls::Plates && d >= self.cell.gap {
                return Err(Error::scene(
                    &format!("grains.species[{k}].radius"),
                    format!(
                        "a grain of diameter {} m does not fit in the gap {} m",
                        num(d),
                        num(self.cell.gap)
                    ),
                ));
            }
            if d > self.cell.size[0] || d > self.cell.size[1] {
                return Err(Error::scene(
                    &format!("grains.species[{k}].radius"),
                    format!("a grain of diameter {} m does not fit in the box", num(d)),
                ));
            }
        }
        if !self.grains.species.is_empty() && matches!(self.grains.init, Init::File | Init::Lattice)
        {
            return Err(Error::scene(
                "grains.species",
                format!(
                    "additional species are placed by init = \"rest\" or \"gas\", not \"{}\" (an init file gives each grain its radius)",
                    init_name(self.grains.init)
                ),
            ));
        }
        Ok(())
    }

    /// `run.sample_interval` positive, `run.snapshots` times >= 0.
    fn validate_run_times(&self) -> Result<()> {
        if let Some(dt) = self.run.sample_interval {
            if !dt.is_finite() || dt <= 0.0 {
                return Err(Error::scene(
                    "run.sample_interval",
                    format!("must be a positive number, got {}", num(dt)),
                ));
            }
        }
        for (k, &t) in self.run.snapshots.iter().enumerate() {
            // Times past the duration are allowed (a shortened run skips them).
            if !t.is_finite() || t < 0.0 {
                return Err(Error::scene(
                    &format!("run.snapshots[{k}]"),
                    format!("must be a time >= 0 s, got {}", num(t)),
                ));
            }
        }
        Ok(())
    }

    /// `[analysis]`: a cluster has at least one grain.
    fn validate_analysis(&self) -> Result<()> {
        if self.analysis.min_cluster == 0 {
            return Err(Error::scene(
                "analysis.min_cluster",
                "must be at least 1, got 0",
            ));
        }
        if let Some(r) = self.analysis.reach {
            if !(r.is_finite() && r >= 0.0) {
                return Err(Error::scene(
                    "analysis.reach",
                    format!("must be a number >= 0, got {}", num(r)),
                ));
            }
        }
        Ok(())
    }

    /// `[cell]`: a positive gap and box.
    fn validate_cell(&self) -> Result<()> {
        positive("cell.gap", self.cell.gap)?;
        positive("cell.size[0]", self.cell.size[0])?;
        positive("cell.size[1]", self.cell.size[1])?;
        Ok(())
    }

    /// `[field]` frequency >= 0 and `[physics]` gravity >= 0.
    fn validate_field_and_gravity(&self) -> Result<()> {
        non_negative("field.frequency", self.field.frequency)?;
        if self.physics.gravity < 0.0 {
            return Err(Error::scene(
                "physics.gravity",
                format!(
                    "must be >= 0 (gravity points to -z), got {}",
                    num(self.physics.gravity)
                ),
            ));
        }
        Ok(())
    }

    /// `[grains]`: radius, density and speed; `count` and `file` as `init`
    /// needs them; `rest` only with a bottom plate.
    fn validate_grain_count_and_init(&self) -> Result<()> {
        let g = &self.grains;
        positive("grains.radius", g.radius)?;
        positive("grains.density", g.density)?;
        non_negative("grains.speed", g.speed)?;
        match g.count {
            Some(0) => return Err(Error::scene("grains.count", "must be positive, got 0")),
            None if g.init != Init::File => {
                return Err(Error::scene(
                    "grains.count",
                    format!("required for grains.init = \"{}\"", init_name(g.init)),
                ));
            }
            _ => {}
        }
        match (g.init, &g.file) {
            (Init::File, None) => {
                return Err(Error::scene(
                    "grains.file",
                    "required when grains.init = \"file\"",
                ));
            }
            (Init::File, Some(f)) if f.trim().is_empty() => {
                return Err(Error::scene("grains.file", "must not be empty"));
            }
            (init, Some(_)) if init != Init::File => {
                return Err(Error::scene(
                    "grains.file",
                    format!(
                        "given but grains.init = \"{}\" (set grains.init = \"file\" or remove grains.file)",
                        init_name(init)
                    ),
                ));
            }
            _ => {}
        }
        if self.cell.walls == Walls::Periodic && g.init == Init::Rest {
            return Err(Error::scene(
                "grains.init",
                "\"rest\" needs a bottom plate, but cell.walls = \"periodic\" has none",
            ));
        }
        Ok(())
    }

    /// `[grains]`: a grain of the main species fits in the gap and the box.
    fn validate_grain_size(&self) -> Result<()> {
        let d = 2.0 * self.grains.radius;
        match self.cell.walls {
            Walls::Plates if d >= self.cell.gap => {
                return Err(Error::scene(
                    "grains.radius",
                    format!(
                        "grains of diameter {} m do not fit in the gap cell.gap = {} m (need 2 radius < gap)",
                        num(d),
                        num(self.cell.gap)
                    ),
                ));
            }
            Walls::Periodic if d > self.cell.gap => {
                return Err(Error::scene(
                    "grains.radius",
                    format!(
                        "grains of diameter {} m do not fit in the periodic height cell.gap = {} m",
                        num(d),
                        num(self.cell.gap)
                    ),
                ));
            }
            _ => {}
        }
        for (i, &l) in self.cell.size.iter().enumerate() {
            if d > l {
                return Err(Error::scene(
                    "grains.radius",
                    format!(
                        "grains of diameter {} m do not fit in the box: cell.size[{i}] = {} m",
                        num(d),
                        num(l)
                    ),
                ));
            }
        }
        Ok(())
    }

    /// `[contact]`: restitutions in [0, 1], speeds and times >= 0, the
    /// options that need others, no Zeno stall.
    fn validate_contact(&self) -> Result<()> {
        let c = &self.contact;
        unit_interval("contact.plate_restitution", c.plate_restitution)?;
        unit_interval("contact.grain_restitution", c.grain_restitution)?;
        non_negative("contact.plate_roughness", c.plate_roughness)?;
        non_negative("contact.settle_speed", c.settle_speed)?;
        non_negative("contact.tc", c.tc)?;
        unit_interval(
            "contact.plate_tangential_restitution",
            c.plate_tangential_restitution,
        )?;
        non_negative("contact.dislodge_speed", c.dislodge_speed)?;
        non_negative("contact.dislodge_cohesion", c.dislodge_cohesion)?;
        if c.dislodge_cohesion > 0.0 && !c.dislodge {
            return Err(Error::scene(
                "contact.dislodge_cohesion",
                "acts on impacts that dislodge resting grains: it needs contact.dislodge = true",
            ));
        }
        if c.dislodge_cohesion > 0.0 && !self.screening.enabled {
            return Err(Error::scene(
                "contact.dislodge_cohesion",
                "counts the touching resting neighbours that screening keeps: it needs screening.enabled = true",
            ));
        }
        non_negative("contact.min_separation_speed", c.min_separation_speed)?;
        if self.cell.walls == Walls::Plates && c.plate_restitution < 1.0 && c.settle_speed == 0.0 {
            return Err(Error::scene(
                "contact.settle_speed",
                format!(
                    "must be positive when contact.plate_restitution = {} < 1: with settle_speed = 0 a grain bouncing on the bottom plate makes infinitely many hits in finite time (Zeno stall)",
                    num(c.plate_restitution)
                ),
            ));
        }
        Ok(())
    }

    /// `[screening]`: the factor, the neighbour count, the reach, the kernel
    /// and the threshold scatter.
    fn validate_screening(&self) -> Result<()> {
        let s = &self.screening;
        if s.min_factor <= 0.0 || s.min_factor > 1.0 {
            return Err(Error::scene(
                "screening.min_factor",
                format!("must lie in (0, 1], got {}", num(s.min_factor)),
            ));
        }
        if s.full_neighbors == 0 {
            return Err(Error::scene(
                "screening.full_neighbors",
                "must be at least 1, got 0",
            ));
        }
        non_negative("screening.reach", s.reach)?;
        if s.kernel_range <= 1.0 {
            return Err(Error::scene(
                "screening.kernel_range",
                format!(
                    "must exceed 1 (it is in contact distances a_i + a_j), got {}",
                    num(s.kernel_range)
                ),
            ));
        }
        non_negative("screening.threshold_scatter", s.threshold_scatter)?;
        if s.threshold_scatter > 0.0 && !s.enabled {
            return Err(Error::scene(
                "screening.threshold_scatter",
                "scatters the thresholds of the resting grains that screening keeps: it needs screening.enabled = true",
            ));
        }
        Ok(())
    }

    /// `[medium]`: finite non-negative keys; in a gas, species of the
    /// main grains' size and density only (one drag rate for all).
    fn validate_medium(&self) -> Result<()> {
        self.medium.validate()?;
        if self.medium.is_vacuum() {
            return Ok(());
        }
        for (k, sp) in self.grains.species.iter().enumerate() {
            if sp.radius != self.grains.radius || sp.density != self.grains.density {
                return Err(Error::scene(
                    &format!("grains.species[{k}]"),
                    "drag (medium.viscosity > 0) needs grains of one size and density: this species differs from grains.radius or grains.density",
                ));
            }
        }
        Ok(())
    }

    /// `[image_force]`: plates, and zones that suit the largest grain and
    /// the gap.
    fn validate_image_force(&self) -> Result<()> {
        if self.image_force.enabled && self.cell.walls == Walls::Periodic {
            return Err(Error::scene(
                "image_force.enabled",
                "needs plates, but cell.walls = \"periodic\" has none",
            ));
        }
        let largest = self
            .grains
            .species
            .iter()
            .map(|sp| sp.radius)
            .fold(self.grains.radius, f64::max);
        self.image_force.validate(largest, self.cell.gap)?;
        Ok(())
    }

    /// `run.duration` >= 0 and `numerics.root_tolerance` in
    /// [0, `MAX_ROOT_TOLERANCE`].
    fn validate_duration_and_numerics(&self) -> Result<()> {
        non_negative("run.duration", self.run.duration)?;
        let tol = self.numerics.root_tolerance;
        if !(0.0..=MAX_ROOT_TOLERANCE).contains(&tol) {
            return Err(Error::scene(
                "numerics.root_tolerance",
                format!("must lie in [0, 1e-3], got {}", num(tol)),
            ));
        }
        Ok(())
    }

    /// `[[field.schedule]]`: finite numbers, starts >= 0 and strictly
    /// increasing, frequencies >= 0.
    fn validate_schedule(&self) -> Result<()> {
        let mut previous: Option<f64> = None;
        for (k, seg) in self.field.schedule.iter().enumerate() {
            let key = |name: &str| format!("field.schedule[{k}].{name}");
            let values = [
                ("start", Some(seg.start)),
                ("amplitude", Some(seg.amplitude)),
                ("frequency", seg.frequency),
            ];
            for (name, value) in values {
                if let Some(x) = value.filter(|x| !x.is_finite()) {
                    return Err(Error::scene(
                        &key(name),
                        format!("must be a finite number, got {x}"),
                    ));
                }
            }
            if let Some(f) = seg.frequency {
                non_negative(&key("frequency"), f)?;
            }
            match previous {
                None => non_negative(&key("start"), seg.start)?,
                Some(p) if seg.start <= p => {
                    return Err(Error::scene(
                        &key("start"),
                        format!(
                            "must be later than the previous segment's start {} s, got {} s",
                            num(p),
                            num(seg.start)
                        ),
                    ))
                }
                Some(_) => {}
            }
            previous = Some(seg.start);
        }
        Ok(())
    }

    /// Every floating-point key with its value, in file order.
    fn float_keys(&self) -> [(&'static str, f64); 25] {
        [
            ("cell.gap", self.cell.gap),
            ("cell.size[0]", self.cell.size[0]),
            ("cell.size[1]", self.cell.size[1]),
            ("field.amplitude", self.field.amplitude),
            ("field.frequency", self.field.frequency),
            ("field.phase", self.field.phase),
            ("physics.gravity", self.physics.gravity),
            ("grains.radius", self.grains.radius),
            ("grains.density", self.grains.density),
            ("grains.speed", self.grains.speed),
            ("contact.plate_restitution", self.contact.plate_restitution),
            ("contact.plate_roughness", self.contact.plate_roughness),
            ("contact.grain_restitution", self.contact.grain_restitution),
            ("contact.settle_speed", self.contact.settle_speed),
            ("contact.tc", self.contact.tc),
            (
                "contact.plate_tangential_restitution",
                self.contact.plate_tangential_restitution,
            ),
            ("contact.dislodge_speed", self.contact.dislodge_speed),
            ("contact.dislodge_cohesion", self.contact.dislodge_cohesion),
            (
                "contact.min_separation_speed",
                self.contact.min_separation_speed,
            ),
            ("screening.min_factor", self.screening.min_factor),
            ("screening.reach", self.screening.reach),
            ("screening.kernel_range", self.screening.kernel_range),
            (
                "screening.threshold_scatter",
                self.screening.threshold_scatter,
            ),
            ("run.duration", self.run.duration),
            ("numerics.root_tolerance", self.numerics.root_tolerance),
        ]
    }
}

#[cfg(test)]
mod tests {
    use crate::scene::tests::minimal;

    #[test]
    fn validation_of_a_built_scene() {
        let mut s = minimal(&[]).expect("valid");
        s.contact.tc = f64::NAN;
        let e = s.validate().unwrap_err().to_string();
        assert_eq!(e, "contact.tc: must be a finite number, got NaN");
        // initial_grains validates too.
        assert!(s.initial_grains().is_err());
    }
}
