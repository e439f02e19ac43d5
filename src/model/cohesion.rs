//! Cohesive bonds of a resting grain to its touching resting neighbours
//! (`contact.dislodge_cohesion`, docs/model-extensions.md section 6).
//!
//! Owns the law that decides whether a grain knocked into the bottom plate
//! by an impact breaks free of its cluster, and how fast it then leaves.
//! It holds no grain state and counts no neighbours: the engine counts the
//! bonds and applies the answer.

/// The cohesion law: every touching resting neighbour holds a grain by a
/// bond that costs the kinetic energy `m u_c^2 / 2` to break (van der
/// Waals or capillary bridges at the contact), so a grain with `B` bonds
/// must be given `B` times that energy on top of what it needs to leave
/// the plate at all.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Cohesion {
    /// `u_c`, m/s: the speed whose kinetic energy breaks one bond.
    pub bond_speed: f64,
    /// Two resting grains are bonded when their planar distance is below
    /// `(a_i + a_j)(1 + reach)` (`screening.reach`: the same tolerance
    /// that defines clusters).
    pub reach: f64,
}

/// What an impact does to a resting grain under the cohesion law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Breakaway {
    /// The rebound does not pay for the bonds and the least leaving speed:
    /// the grain stays in place.
    Held,
    /// The grain breaks its bonds and leaves the plate at this vertical
    /// speed, m/s.
    Leaves(f64),
}

impl Cohesion {
    /// A grain that the plate returns at vertical speed `rebound`, held by
    /// `bonds` bonds, keeps `rebound^2 - bonds u_c^2` of its squared
    /// speed once the bonds are broken (energy), and leaves when that
    /// speed is at least `least` (the settle speed, or
    /// `contact.dislodge_speed` if larger: slower grains would settle at
    /// once). So the rebound speed needed is
    /// `u*(B) = sqrt(least^2 + B u_c^2)`.
    pub fn breakaway(&self, rebound: f64, least: f64, bonds: u32) -> Breakaway {
        let kept2 = rebound * rebound - bonds as f64 * self.bond_speed * self.bond_speed;
        if rebound > 0.0 && kept2 >= least * least {
            Breakaway::Leaves(kept2.sqrt())
        } else {
            Breakaway::Held
        }
    }

    /// True when a resting grain at squared planar distance `d2` with
    /// contact distance `sigma` is bonded to the grain in question.
    pub fn bonded(&self, d2: f64, sigma: f64) -> bool {
        let reach = sigma * (1.0 + self.reach);
        d2 < reach * reach
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn threshold_grows_with_the_number_of_bonds() {
        let law = Cohesion {
            bond_speed: 0.03,
            reach: 0.1,
        };
        let least = 5e-3;
        for bonds in [0u32, 1, 3, 6] {
            let u_star = (least * least + bonds as f64 * 0.03 * 0.03).sqrt();
            assert_eq!(law.breakaway(0.99 * u_star, least, bonds), Breakaway::Held);
            let Breakaway::Leaves(v) = law.breakaway(1.01 * u_star, least, bonds) else {
                panic!("{bonds} bonds: 1.01 u* must break free");
            };
            // Energy: v^2 = (1.01 u*)^2 - B u_c^2.
            let want = ((1.01 * u_star).powi(2) - bonds as f64 * 9e-4).sqrt();
            assert!((v - want).abs() <= 1e-12 * want, "{v} vs {want}");
            assert!(v >= least);
        }
    }

    #[test]
    fn bonds_reach_the_cluster_tolerance() {
        let law = Cohesion {
            bond_speed: 0.03,
            reach: 0.1,
        };
        let sigma = 2.0;
        assert!(law.bonded(sigma * sigma, sigma));
        assert!(law.bonded((1.09 * sigma).powi(2), sigma));
        assert!(!law.bonded((1.11 * sigma).powi(2), sigma));
    }
}
