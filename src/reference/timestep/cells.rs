//! The O(N) cell list of the time-stepped integrator, from which its Verlet
//! list is rebuilt.
//!
//! Owns the binning of positions into cells of side at least the largest
//! contact distance (plus the skin) and the enumeration of near pairs: each
//! unordered pair of grains in the same or adjacent cells is tested once
//! (periodic axes by minimum image). It knows nothing about forces.

use nalgebra::Vector3;

/// A regular grid over `[0, Lx) x [0, Ly) x [0, Lz)`, periodic in `x, y`
/// and optionally in `z`, stored as a counting sort of grain indices with
/// the grains' positions and radii packed in cell order.
#[derive(Debug, Clone)]
pub struct CellList {
    dims: [usize; 3],
    inv_side: [f64; 3],
    length: [f64; 3],
    periodic: [bool; 3],
    /// `start[c]..start[c + 1]` are the slots of cell `c`.
    start: Vec<u32>,
    /// Grain index per slot.
    items: Vec<u32>,
    /// Position and radius per slot.
    packed: Vec<[f64; 4]>,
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
        let dims = crate::engine::spatial::cells::cells_per_axis(length, min_side, target_side);
        let inv_side = [0, 1, 2].map(|axis| dims[axis] as f64 / length[axis]);
        let cells = dims[0] * dims[1] * dims[2];
        CellList {
            dims,
            inv_side,
            length: [length.x, length.y, length.z],
            periodic: [true, true, periodic_z],
            start: vec![0; cells + 1],
            items: vec![0; n],
            packed: vec![[0.0; 4]; n],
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

    /// Bins the grains: positions (wrapped into the box) and radii.
    pub fn rebuild<'a>(&mut self, grains: impl Iterator<Item = (&'a Vector3<f64>, f64)>) {
        self.start.iter_mut().for_each(|s| *s = 0);
        let mut n = 0;
        for (i, (p, radius)) in grains.enumerate() {
            let c = self.index(p);
            self.cell_of[i] = c as u32;
            self.packed[i] = [p.x, p.y, p.z, radius];
            self.start[c + 1] += 1;
            n += 1;
        }
        for c in 1..self.start.len() {
            self.start[c] += self.start[c - 1];
        }
        self.fill
            .copy_from_slice(&self.start[..self.start.len() - 1]);
        // `packed` holds grain order now; scatter it into slot order.
        let by_grain: Vec<[f64; 4]> = self.packed[..n].to_vec();
        for (i, data) in by_grain.into_iter().enumerate() {
            let c = self.cell_of[i] as usize;
            let slot = self.fill[c] as usize;
            self.items[slot] = i as u32;
            self.packed[slot] = data;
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

    /// The grains in slots `a` and `b` as `(i, j, r_i - r_j)` with `i < j`
    /// (minimum image) when their centres are closer than the sum of their
    /// radii plus `extra`.
    #[inline(always)]
    fn near(&self, a: usize, b: usize, extra: f64) -> Option<(usize, usize, Vector3<f64>)> {
        let (p, q) = (&self.packed[a], &self.packed[b]);
        let mut d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
        for (axis, x) in d.iter_mut().enumerate() {
            if self.periodic[axis] {
                let l = self.length[axis];
                if *x > 0.5 * l {
                    *x -= l;
                } else if *x < -0.5 * l {
                    *x += l;
                }
            }
        }
        let reach = p[3] + q[3] + extra;
        if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] >= reach * reach {
            return None;
        }
        let (i, j) = (self.items[a] as usize, self.items[b] as usize);
        let d = Vector3::new(d[0], d[1], d[2]);
        Some(if i < j { (i, j, d) } else { (j, i, -d) })
    }

    /// Calls `f(i, j, d)` with `i < j` once for every pair of grains whose
    /// centres are closer than the sum of their radii plus `extra`, `d` the
    /// minimum-image displacement `r_i - r_j`. Returns the number of pairs
    /// whose distance was computed.
    pub fn for_each_near_pair(
        &self,
        extra: f64,
        mut f: impl FnMut(usize, usize, Vector3<f64>),
    ) -> u64 {
        let [nx, ny, nz] = self.dims;
        let mut tests = 0u64;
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
                    for a in lo..hi {
                        for b in a + 1..hi {
                            tests += 1;
                            if let Some((i, j, d)) = self.near(a, b, extra) {
                                f(i, j, d);
                            }
                        }
                    }
                    // Each pair of distinct adjacent cells once (the
                    // neighbour lists are distinct and symmetric).
                    let (xs, kx) = self.neighbours(0, cx);
                    for &z in &zs[..kz] {
                        for &y in &ys[..ky] {
                            for &x in &xs[..kx] {
                                let nc = (z * ny + y) * nx + x;
                                if nc <= c {
                                    continue;
                                }
                                let (lo2, hi2) =
                                    (self.start[nc] as usize, self.start[nc + 1] as usize);
                                for a in lo..hi {
                                    for b in lo2..hi2 {
                                        tests += 1;
                                        if let Some((i, j, d)) = self.near(a, b, extra) {
                                            f(i, j, d);
                                        }
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
        tests
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeSet;

    #[test]
    fn every_close_pair_is_found_once() {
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
        let radius = 0.03;
        for periodic_z in [false, true] {
            for (min_side, target) in [(0.11, 0.0), (0.11, 0.3), (0.4, 0.0)] {
                let extra = 0.05;
                let mut cells = CellList::new(length, periodic_z, min_side, target, pts.len());
                cells.rebuild(pts.iter().map(|p| (p, radius)));
                let mut seen = BTreeSet::new();
                cells.for_each_near_pair(extra, |i, j, d| {
                    assert!(i < j);
                    assert!(seen.insert((i, j)), "pair ({i}, {j}) twice");
                    let mut e = pts[i] - pts[j];
                    for axis in 0..3 {
                        if axis < 2 || periodic_z {
                            e[axis] -= length[axis] * (e[axis] / length[axis]).round();
                        }
                    }
                    assert!((d - e).norm() < 1e-12);
                });
                for i in 0..pts.len() {
                    for j in i + 1..pts.len() {
                        let mut d = pts[i] - pts[j];
                        for axis in 0..3 {
                            if axis < 2 || periodic_z {
                                d[axis] -= length[axis] * (d[axis] / length[axis]).round();
                            }
                        }
                        assert_eq!(
                            d.norm() < 2.0 * radius + extra,
                            seen.contains(&(i, j)),
                            "pair ({i}, {j}) at {}",
                            d.norm()
                        );
                    }
                }
            }
        }
    }
}
