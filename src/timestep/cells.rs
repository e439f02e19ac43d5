//! The O(N) cell list of the time-stepped integrator, rebuilt at every step.
//!
//! Owns the binning of positions into cells of side at least the largest
//! contact distance and the enumeration of candidate pairs (each unordered
//! pair of grains in the same or adjacent cells once, periodic axes wrapped).
//! It computes no distances.

use nalgebra::Vector3;

/// A regular grid over `[0, Lx) x [0, Ly) x [0, Lz)`, periodic in `x, y`
/// and optionally in `z`, stored as a counting sort of grain indices.
#[derive(Debug, Clone)]
pub struct CellList {
    dims: [usize; 3],
    inv_side: [f64; 3],
    periodic: [bool; 3],
    /// `start[c]..start[c + 1]` indexes `items` for cell `c`.
    start: Vec<u32>,
    items: Vec<u32>,
    cell_of: Vec<u32>,
    fill: Vec<u32>,
}

impl CellList {
    /// A grid for `n` grains in a box of `length` with cells of side at
    /// least `min_side`, chosen near `target_side` where that is larger (so
    /// a dilute system does not pay for empty cells).
    pub fn new(
        length: Vector3<f64>,
        periodic_z: bool,
        min_side: f64,
        target_side: f64,
        n: usize,
    ) -> Self {
        let want = min_side.max(target_side);
        let mut dims = [1usize; 3];
        let mut inv_side = [0.0; 3];
        for axis in 0..3 {
            let mut k = ((length[axis] / want).floor()).max(1.0) as usize;
            while k > 1 && length[axis] / (k as f64) < min_side * (1.0 + 1e-9) {
                k -= 1;
            }
            dims[axis] = k;
            inv_side[axis] = k as f64 / length[axis];
        }
        let cells = dims[0] * dims[1] * dims[2];
        CellList {
            dims,
            inv_side,
            periodic: [true, true, periodic_z],
            start: vec![0; cells + 1],
            items: vec![0; n],
            cell_of: vec![0; n],
            fill: vec![0; cells],
        }
    }

    /// Cells per axis.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    fn index(&self, p: &Vector3<f64>) -> usize {
        let mut c = [0usize; 3];
        for (axis, slot) in c.iter_mut().enumerate() {
            let k = (p[axis] * self.inv_side[axis]).floor();
            // Positions a hair outside (round-off, plate overlaps) go to the
            // edge cell.
            *slot = if k <= 0.0 {
                0
            } else {
                (k as usize).min(self.dims[axis] - 1)
            };
        }
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    /// Bins the positions (wrapped into the box).
    pub fn rebuild<'a>(&mut self, positions: impl Iterator<Item = &'a Vector3<f64>>) {
        self.start.iter_mut().for_each(|s| *s = 0);
        let mut n = 0;
        for (i, p) in positions.enumerate() {
            let c = self.index(p);
            self.cell_of[i] = c as u32;
            self.start[c + 1] += 1;
            n += 1;
        }
        for c in 1..self.start.len() {
            self.start[c] += self.start[c - 1];
        }
        self.fill
            .copy_from_slice(&self.start[..self.start.len() - 1]);
        for i in 0..n {
            let c = self.cell_of[i] as usize;
            self.items[self.fill[c] as usize] = i as u32;
            self.fill[c] += 1;
        }
    }

    /// The distinct neighbouring indices of `c` along `axis` (itself
    /// included), at most three.
    fn neighbours(&self, axis: usize, c: usize) -> ([usize; 3], usize) {
        let n = self.dims[axis];
        if self.periodic[axis] {
            match n {
                1 => ([0, 0, 0], 1),
                2 => ([0, 1, 0], 2),
                _ => ([(c + n - 1) % n, c, (c + 1) % n], 3),
            }
        } else {
            let mut out = [0; 3];
            let mut k = 0;
            for d in [c.wrapping_sub(1), c, c + 1] {
                if d < n {
                    out[k] = d;
                    k += 1;
                }
            }
            (out, k)
        }
    }

    /// Calls `f(i, j)` with `i < j` once for every pair of grains in the
    /// same or adjacent cells.
    pub fn for_each_candidate_pair(&self, mut f: impl FnMut(usize, usize)) {
        let [nx, ny, nz] = self.dims;
        let mut near = [0usize; 27];
        for cz in 0..nz {
            let (zs, kz) = self.neighbours(2, cz);
            for cy in 0..ny {
                let (ys, ky) = self.neighbours(1, cy);
                for cx in 0..nx {
                    let c = (cz * ny + cy) * nx + cx;
                    let (lo, hi) = (self.start[c] as usize, self.start[c + 1] as usize);
                    if lo == hi {
                        continue;
                    }
                    let (xs, kx) = self.neighbours(0, cx);
                    let mut count = 0;
                    for &z in &zs[..kz] {
                        for &y in &ys[..ky] {
                            for &x in &xs[..kx] {
                                near[count] = (z * ny + y) * nx + x;
                                count += 1;
                            }
                        }
                    }
                    for &i in &self.items[lo..hi] {
                        let i = i as usize;
                        for &nc in &near[..count] {
                            let (a, b) = (self.start[nc] as usize, self.start[nc + 1] as usize);
                            for &j in &self.items[a..b] {
                                let j = j as usize;
                                if j > i {
                                    f(i, j);
                                }
                            }
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeSet;

    #[test]
    fn every_close_pair_is_a_candidate_once() {
        let length = Vector3::new(1.0, 0.7, 0.5);
        let mut pts = Vec::new();
        let mut s = 12345u64;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..400 {
            pts.push(Vector3::new(rnd() * 1.0, rnd() * 0.7, rnd() * 0.5));
        }
        for periodic_z in [false, true] {
            let sigma = 0.11;
            let mut cells = CellList::new(length, periodic_z, sigma, 0.0, pts.len());
            cells.rebuild(pts.iter());
            let mut seen = BTreeSet::new();
            cells.for_each_candidate_pair(|i, j| {
                assert!(i < j);
                assert!(seen.insert((i, j)), "pair ({i}, {j}) twice");
            });
            for i in 0..pts.len() {
                for j in i + 1..pts.len() {
                    let mut d = pts[i] - pts[j];
                    for axis in 0..3 {
                        if axis < 2 || periodic_z {
                            d[axis] -= length[axis] * (d[axis] / length[axis]).round();
                        }
                    }
                    if d.norm() < sigma {
                        assert!(seen.contains(&(i, j)), "missed ({i}, {j})");
                    }
                }
            }
        }
    }
}
