//! The grains at `t = 0` for `grains.init = "rest"`, `"gas"` and
//! `"lattice"`: random sequential addition on the plate or in the volume
//! (with the `[[grains.species]]`), an FCC lattice, random velocities.
//!
//! Owns the use of the random stream at placement: one
//! `Xoshiro256PlusPlus` seeded by `run.seed`, drawn in a fixed order
//! (positions, then velocities), so that a seed gives the same grains, and
//! the same event stream, on every machine. It may not touch the engine:
//! what it returns is a list of [`GrainInit`].

use super::config::{init_name, Walls};
use super::grid::{Grid, OVERLAP_SLACK};
use super::{num, reserve, GrainInit, Scene};
use crate::error::{Error, Result};
use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::PI;

/// Random sequential adsorption of equal disks jams near 54.7% coverage:
/// above this, `rest` placement is refused at once.
const RSA_DISK_LIMIT: f64 = 0.547;
/// Random sequential addition of equal spheres jams near 38.4%.
const RSA_SPHERE_LIMIT: f64 = 0.384;
/// Densest packing of equal spheres (FCC), `pi / (3 sqrt 2)`.
const FCC_FRACTION: f64 = 0.740_480_489_693_061;
/// Tries per grain before random placement gives up.
const MAX_ATTEMPTS: usize = 100_000;

/// A uniform number in `[0, l)`.
fn uniform_below(rng: &mut Xoshiro256PlusPlus, l: f64) -> f64 {
    let x = rng.random::<f64>() * l;
    if x < l {
        x
    } else {
        0.0
    }
}

/// Cells per side of an FCC lattice of at least `count` sites in a box of
/// sides `len`: `n_k = max(1, round(n len_k / len_max))` for the smallest
/// `n` with `4 n_x n_y n_z >= count`.
fn lattice_cells(len: [f64; 3], count: usize) -> [usize; 3] {
    let longest = len[0].max(len[1]).max(len[2]);
    let cells = |n: usize| {
        len.map(|l| {
            let c = (n as f64 * l / longest).round();
            if c >= 1.0 {
                c as usize
            } else {
                1
            }
        })
    };
    let sites = |c: &[usize; 3]| 4 * c[0] as u128 * c[1] as u128 * c[2] as u128;
    let mut n = 1;
    while sites(&cells(n)) < count as u128 {
        n += 1;
    }
    cells(n)
}

/// The first `n` sites of an FCC lattice of `cells` (per axis) cells of
/// sides `c`, layer by layer from the bottom (`z0` is the lowest centre
/// height the lattice may use).
fn fcc_sites(z0: f64, c: [f64; 3], cells: [usize; 3], n: usize) -> Result<Vec<Vector3<f64>>> {
    let mut positions: Vec<Vector3<f64>> = reserve(n)?;
    'fill: for layer in 0..2 * cells[2] {
        let half = layer % 2 == 1;
        let z = z0 + ((layer / 2) as f64 + if half { 0.5 } else { 0.0 } + 0.25) * c[2];
        let basis = if half {
            [(0.5, 0.0), (0.0, 0.5)]
        } else {
            [(0.0, 0.0), (0.5, 0.5)]
        };
        for iy in 0..cells[1] {
            for ix in 0..cells[0] {
                for (bx, by) in basis {
                    if positions.len() == n {
                        break 'fill;
                    }
                    positions.push(Vector3::new(
                        (ix as f64 + bx + 0.25) * c[0],
                        (iy as f64 + by + 0.25) * c[1],
                        z,
                    ));
                }
            }
        }
    }
    Ok(positions)
}

impl Scene {
    /// `grains.count` after validation (always given for random inits).
    fn count(&self) -> Result<usize> {
        self.grains.count.ok_or_else(|| {
            Error::scene(
                "grains.count",
                format!(
                    "required for grains.init = \"{}\"",
                    init_name(self.grains.init)
                ),
            )
        })
    }

    /// The generator of random placement: `run.seed`, the same on every
    /// machine.
    fn placement_rng(&self) -> Xoshiro256PlusPlus {
        Xoshiro256PlusPlus::seed_from_u64(self.run.seed)
    }

    /// A grain of the main species.
    fn grain(&self, position: Vector3<f64>, velocity: Vector3<f64>) -> GrainInit {
        GrainInit {
            position,
            velocity,
            radius: self.grains.radius,
            density: self.grains.density,
            charge: None,
        }
    }

    /// Radius and density of every grain, in order: the main species, then
    /// each `[[grains.species]]`.
    fn grain_kinds(&self) -> Result<Vec<(f64, f64)>> {
        let n = self.count()?;
        let total = n + self.grains.species.iter().map(|s| s.count).sum::<usize>();
        let mut kinds: Vec<(f64, f64)> = reserve(total)?;
        kinds.extend(std::iter::repeat_n(
            (self.grains.radius, self.grains.density),
            n,
        ));
        for sp in &self.grains.species {
            kinds.extend(std::iter::repeat_n((sp.radius, sp.density), sp.count));
        }
        Ok(kinds)
    }

    /// `init = "rest"`: random sequential placement on the bottom plate.
    pub(super) fn place_rest(&self) -> Result<Vec<GrainInit>> {
        let kinds = self.grain_kinds()?;
        let [lx, ly] = self.cell.size;
        let coverage = kinds.iter().map(|&(a, _)| PI * a * a).sum::<f64>() / (lx * ly);
        let n = kinds.len();
        let fail = || {
            Error::scene(
                "grains.count",
                format!(
                    "cannot place {n} grains of radius {} m on the plate (coverage {:.1}%)",
                    num(self.grains.radius),
                    coverage * 100.0
                ),
            )
        };
        if coverage > RSA_DISK_LIMIT {
            return Err(fail());
        }
        let (positions, _) = self
            .place_sequential(&kinds, [true, true, false], true, |rng, a| {
                Vector3::new(uniform_below(rng, lx), uniform_below(rng, ly), a)
            })
            .ok_or_else(fail)?;
        Ok(positions
            .into_iter()
            .zip(&kinds)
            .map(|(p, &(a, rho))| GrainInit {
                position: p,
                velocity: Vector3::zeros(),
                radius: a,
                density: rho,
                charge: None,
            })
            .collect())
    }

    /// `init = "gas"`: random sequential placement in the volume.
    pub(super) fn place_gas(&self) -> Result<Vec<GrainInit>> {
        let kinds = self.grain_kinds()?;
        let [lx, ly] = self.cell.size;
        let h = self.cell.gap;
        let periodic_z = self.cell.walls == Walls::Periodic;
        let fraction = kinds
            .iter()
            .map(|&(a, _)| 4.0 / 3.0 * PI * a.powi(3))
            .sum::<f64>()
            / (lx * ly * h);
        let n = kinds.len();
        let fail = || {
            Error::scene(
                "grains.count",
                format!(
                    "cannot place {n} grains of radius {} m in the volume (volume fraction {:.1}%)",
                    num(self.grains.radius),
                    fraction * 100.0
                ),
            )
        };
        if fraction > RSA_SPHERE_LIMIT {
            return Err(fail());
        }
        let (positions, mut rng) = self
            .place_sequential(&kinds, [true, true, periodic_z], false, |rng, a| {
                let z = if periodic_z {
                    uniform_below(rng, h)
                } else {
                    (a + uniform_below(rng, h - 2.0 * a)).min(h - a)
                };
                Vector3::new(uniform_below(rng, lx), uniform_below(rng, ly), z)
            })
            .ok_or_else(fail)?;
        // Velocities continue the placement stream.
        let velocities = self.random_velocities(&mut rng, n)?;
        Ok(positions
            .into_iter()
            .zip(velocities)
            .zip(&kinds)
            .map(|((p, v), &(a, rho))| GrainInit {
                position: p,
                velocity: v,
                radius: a,
                density: rho,
                charge: None,
            })
            .collect())
    }

    /// Random sequential addition: the largest grains first, each at the
    /// first trial position (`sample(rng, radius)`) that overlaps no grain
    /// placed before. Returns positions in the order of `kinds` and the
    /// generator after placement, or `None` when some grain found no place.
    fn place_sequential(
        &self,
        kinds: &[(f64, f64)],
        periodic: [bool; 3],
        planar: bool,
        mut sample: impl FnMut(&mut Xoshiro256PlusPlus, f64) -> Vector3<f64>,
    ) -> Option<(Vec<Vector3<f64>>, Xoshiro256PlusPlus)> {
        let [lx, ly] = self.cell.size;
        let n = kinds.len();
        let a_max = kinds.iter().map(|k| k.0).fold(0.0, f64::max);
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&i, &j| kinds[j].0.total_cmp(&kinds[i].0));
        let mut rng = self.placement_rng();
        let mut grid = Grid::new([lx, ly, self.cell.gap], periodic, planar, 2.0 * a_max, n).ok()?;
        let mut placed: Vec<(Vector3<f64>, f64)> = Vec::with_capacity(n);
        let mut positions = vec![Vector3::zeros(); n];
        for &i in &order {
            let a = kinds[i].0;
            let mut ok = false;
            for _ in 0..MAX_ATTEMPTS {
                let p = sample(&mut rng, a);
                if grid.overlap(&p, a, 1.0, |j| placed[j]).is_none() {
                    grid.insert(&p);
                    placed.push((p, a));
                    positions[i] = p;
                    ok = true;
                    break;
                }
            }
            if !ok {
                return None;
            }
        }
        Some((positions, rng))
    }

    /// `init = "lattice"`: the first `count` sites of an FCC lattice, layer
    /// by layer from the bottom.
    pub(super) fn place_lattice(&self) -> Result<Vec<GrainInit>> {
        let n = self.count()?;
        let a = self.grains.radius;
        let [lx, ly] = self.cell.size;
        let h = self.cell.gap;
        let periodic_z = self.cell.walls == Walls::Periodic;
        let fraction = n as f64 * 4.0 / 3.0 * PI * a.powi(3) / (lx * ly * h);
        // (At contact to round-off, as the overlap check below allows.)
        if fraction > FCC_FRACTION * (1.0 + 3.0 * OVERLAP_SLACK) {
            return Err(Error::scene(
                "grains.count",
                format!(
                    "an FCC lattice of {n} grains of radius {} m does not fit in the cell (volume fraction {:.1}% > 74.0%)",
                    num(a),
                    fraction * 100.0
                ),
            ));
        }
        // Between plates the lattice fills the range of centres [a, H - a].
        let (z0, lz) = if periodic_z {
            (0.0, h)
        } else {
            (a, h - 2.0 * a)
        };
        let len = [lx, ly, lz];
        let cells = lattice_cells(len, n);
        let c = [
            len[0] / cells[0] as f64,
            len[1] / cells[1] as f64,
            len[2] / cells[2] as f64,
        ];
        let positions = fcc_sites(z0, c, cells, n)?;
        self.check_lattice_spacing(&positions, n, cells, c)?;
        let mut rng = self.placement_rng();
        let velocities = self.random_velocities(&mut rng, n)?;
        Ok(positions
            .into_iter()
            .zip(velocities)
            .map(|(p, v)| self.grain(p, v))
            .collect())
    }

    /// Refuses a lattice whose neighbours overlap (a cell too flat for its
    /// grains): `positions` are the `n` sites of `cells` FCC cells of sides
    /// `c`, all of the main species.
    fn check_lattice_spacing(
        &self,
        positions: &[Vector3<f64>],
        n: usize,
        cells: [usize; 3],
        c: [f64; 3],
    ) -> Result<()> {
        let a = self.grains.radius;
        let [lx, ly] = self.cell.size;
        let h = self.cell.gap;
        let periodic_z = self.cell.walls == Walls::Periodic;
        let mut grid = Grid::new([lx, ly, h], [true, true, periodic_z], false, 2.0 * a, n)?;
        for (i, p) in positions.iter().enumerate() {
            // Neighbours at the diameter to round-off touch (as in init
            // files, OVERLAP_SLACK).
            if let Some((j, d)) = grid.overlap(p, a, 1.0 - OVERLAP_SLACK, |j| (positions[j], a)) {
                return Err(Error::scene(
                    "grains.count",
                    format!(
                        "an FCC lattice of {n} grains ({} x {} x {} cells of {} x {} x {} m) puts neighbours (grains {j} and {i}) {} m apart, less than the diameter {} m",
                        cells[0],
                        cells[1],
                        cells[2],
                        num(c[0]),
                        num(c[1]),
                        num(c[2]),
                        num(d),
                        num(2.0 * a)
                    ),
                ));
            }
            debug_assert_eq!(grid.inserted(), i);
            grid.insert(p);
        }
        Ok(())
    }

    /// Normal velocity components of standard deviation `grains.speed`; for
    /// periodic walls the mean is removed (zero total momentum).
    fn random_velocities(
        &self,
        rng: &mut Xoshiro256PlusPlus,
        n: usize,
    ) -> Result<Vec<Vector3<f64>>> {
        let s = self.grains.speed;
        let mut v: Vec<Vector3<f64>> = reserve(n)?;
        for _ in 0..n {
            if s > 0.0 {
                let vx: f64 = rng.sample(StandardNormal);
                let vy: f64 = rng.sample(StandardNormal);
                let vz: f64 = rng.sample(StandardNormal);
                v.push(Vector3::new(vx, vy, vz) * s);
            } else {
                v.push(Vector3::zeros());
            }
        }
        if self.cell.walls == Walls::Periodic && s > 0.0 && n > 0 {
            let mean = v.iter().sum::<Vector3<f64>>() / n as f64;
            for vi in &mut v {
                *vi -= mean;
            }
        }
        Ok(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::tests::minimal;

    #[test]
    fn lattice_sizes() {
        assert_eq!(lattice_cells([1.0, 1.0, 1.0], 256), [4, 4, 4]);
        assert_eq!(lattice_cells([1.0, 1.0, 1.0], 255), [4, 4, 4]);
        assert_eq!(lattice_cells([1.0, 1.0, 1.0], 257), [5, 5, 5]);
        assert_eq!(lattice_cells([1.0, 1.0, 1.0], 1), [1, 1, 1]);
        assert_eq!(lattice_cells([2.0, 1.0, 1.0], 64), [4, 2, 2]);
        assert_eq!(lattice_cells([1.0, 2.0, 1.0], 63), [2, 4, 2]);
        // 16 x 5 x 3 holds only 960 sites.
        assert_eq!(lattice_cells([3.0, 1.0, 0.5], 1000), [17, 6, 3]);
        assert_eq!(lattice_cells([1.0, 1.0, 1e-3], 400), [10, 10, 1]);
    }

    #[test]
    fn rest_grains_sit_on_the_plate() {
        let s = minimal(&["grains.count=200"]).expect("valid");
        let g = s.initial_grains().expect("places");
        assert_eq!(g.len(), 200);
        assert!(g
            .iter()
            .all(|g| g.position.z == 1e-5 && g.velocity == Vector3::zeros() && g.charge.is_none()));
    }
}
