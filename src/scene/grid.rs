//! A cell list over the box for the overlap checks of random placement,
//! lattices and init files: O(1) expected work a query.
//!
//! Owns only geometry (cells, minimum images, distances); it knows nothing
//! of scenes, and it is not the engine's cell grid: it lives only while the
//! grains at `t = 0` are placed and checked.

use super::reserve;
use crate::error::Result;
use nalgebra::Vector3;

/// Overlap tolerance of grains read from a file or put on a lattice
/// (relative to the sum of the radii): round-off of a placement at contact,
/// the audit's tolerance. The engine treats such pairs as touching.
pub(super) const OVERLAP_SLACK: f64 = 1e-9;

/// No grain (end of a cell list).
const NONE: usize = usize::MAX;

/// A cell list over the box for O(1) expected overlap queries. Cells are at
/// least as wide as the largest contact distance, so only the 3^3 (or 3^2)
/// cells around a point need checking; periodic axes use minimum images.
#[derive(Debug)]
pub(super) struct Grid {
    len: [f64; 3],
    periodic: [bool; 3],
    n: [usize; 3],
    width: [f64; 3],
    head: Vec<usize>,
    next: Vec<usize>,
}

impl Grid {
    /// A grid over `[0, len)`; `planar` keeps one layer in `z`. Cells are at
    /// least `min_width` wide and no more numerous than `expected`.
    pub(super) fn new(
        len: [f64; 3],
        periodic: [bool; 3],
        planar: bool,
        min_width: f64,
        expected: usize,
    ) -> Result<Grid> {
        let dims = if planar { 2 } else { 3 };
        let volume: f64 = len[..dims].iter().product();
        let typical = (volume / expected.max(1) as f64).powf(1.0 / dims as f64);
        let side = min_width.max(typical) * (1.0 + 1e-9);
        let mut n = [1usize; 3];
        for k in 0..dims {
            let cells = (len[k] / side).floor();
            // `as` saturates; the product is bounded by `expected` anyway.
            n[k] = if cells >= 1.0 { cells as usize } else { 1 };
        }
        let cells = n[0].saturating_mul(n[1]).saturating_mul(n[2]);
        let mut head = reserve(cells)?;
        head.resize(cells, NONE);
        let next = reserve(expected)?;
        Ok(Grid {
            len,
            periodic,
            n,
            width: [
                len[0] / n[0] as f64,
                len[1] / n[1] as f64,
                len[2] / n[2] as f64,
            ],
            head,
            next,
        })
    }

    /// The cell of coordinate `x` along axis `k`.
    fn axis_cell(&self, k: usize, x: f64) -> usize {
        let x = if self.periodic[k] {
            x.rem_euclid(self.len[k])
        } else {
            x
        };
        let c = (x / self.width[k]).floor();
        if c >= 1.0 {
            (c as usize).min(self.n[k] - 1)
        } else {
            0
        }
    }

    /// The flat index of cell `c`.
    fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.n[1] + c[1]) * self.n[0] + c[0]
    }

    /// The number of grains added so far.
    pub(super) fn inserted(&self) -> usize {
        self.next.len()
    }

    /// Adds the next grain (its index is the number of grains added before).
    pub(super) fn insert(&mut self, p: &Vector3<f64>) {
        let c = [
            self.axis_cell(0, p.x),
            self.axis_cell(1, p.y),
            self.axis_cell(2, p.z),
        ];
        let cell = self.index(c);
        let id = self.next.len();
        self.next.push(self.head[cell]);
        self.head[cell] = id;
    }

    /// The distinct cells next to cell `c` along axis `k` (itself included).
    fn around(&self, k: usize, c: usize) -> ([usize; 3], usize) {
        let n = self.n[k];
        let mut out = [c; 3];
        let mut len = 1;
        let mut push = |v: usize| {
            if !out[..len].contains(&v) {
                out[len] = v;
                len += 1;
            }
        };
        if c > 0 {
            push(c - 1);
        } else if self.periodic[k] {
            push(n - 1);
        }
        if c + 1 < n {
            push(c + 1);
        } else if self.periodic[k] {
            push(0);
        }
        (out, len)
    }

    /// Distance between two points, with minimum images on periodic axes.
    fn distance(&self, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
        let mut d2 = 0.0;
        for k in 0..3 {
            let mut d = a[k] - b[k];
            if self.periodic[k] {
                d -= self.len[k] * (d / self.len[k]).round();
            }
            d2 += d * d;
        }
        d2.sqrt()
    }

    /// A grain of the grid closer to `p` than `(r + r_j) factor`, with the
    /// distance. `get(j)` gives grain `j`'s centre and radius.
    pub(super) fn overlap(
        &self,
        p: &Vector3<f64>,
        r: f64,
        factor: f64,
        get: impl Fn(usize) -> (Vector3<f64>, f64),
    ) -> Option<(usize, f64)> {
        let (xs, nx) = self.around(0, self.axis_cell(0, p.x));
        let (ys, ny) = self.around(1, self.axis_cell(1, p.y));
        let (zs, nz) = self.around(2, self.axis_cell(2, p.z));
        for &cz in &zs[..nz] {
            for &cy in &ys[..ny] {
                for &cx in &xs[..nx] {
                    let mut j = self.head[self.index([cx, cy, cz])];
                    while j != NONE {
                        let (q, rj) = get(j);
                        let d = self.distance(p, &q);
                        if d < (r + rj) * factor {
                            return Some((j, d));
                        }
                        j = self.next[j];
                    }
                }
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_neighbours_and_images() {
        let grid =
            Grid::new([1.0, 1.0, 1.0], [true, true, false], false, 0.0999, 10_000).expect("grid");
        assert_eq!(grid.n, [10, 10, 10]);
        assert_eq!(grid.around(0, 0), ([0, 9, 1], 3));
        assert_eq!(grid.around(2, 0), ([0, 1, 0], 2));
        assert_eq!(grid.around(2, 9), ([9, 8, 9], 2));
        let a = Vector3::new(0.01, 0.99, 0.5);
        let b = Vector3::new(0.99, 0.01, 0.5);
        assert!((grid.distance(&a, &b) - 0.02 * 2f64.sqrt()).abs() < 1e-12);
        let small = Grid::new([1.0, 1.0, 1.0], [true; 3], false, 0.6, 10).expect("grid");
        assert_eq!(small.n, [1, 1, 1]);
        assert_eq!(small.around(0, 0), ([0, 0, 0], 1));
        let two = Grid::new([1.0, 1.0, 1.0], [true; 3], false, 0.5, 10).expect("grid");
        assert_eq!(two.n, [1, 1, 1]);
        let two = Grid::new([1.0, 1.0, 1.0], [true; 3], false, 0.4, 10).expect("grid");
        assert_eq!(two.n, [2, 2, 2]);
        assert_eq!(two.around(0, 1), ([1, 0, 1], 2));
    }

    #[test]
    fn grid_finds_overlaps_across_the_boundary() {
        let mut grid = Grid::new([1.0, 1.0, 1.0], [true; 3], false, 0.1, 100).expect("grid");
        let points = [Vector3::new(0.02, 0.5, 0.5), Vector3::new(0.5, 0.5, 0.5)];
        for p in &points {
            grid.insert(p);
        }
        let get = |j: usize| (points[j], 0.05);
        let hit = grid.overlap(&Vector3::new(0.95, 0.5, 0.5), 0.05, 1.0, get);
        assert_eq!(hit.map(|h| h.0), Some(0));
        assert!(grid
            .overlap(&Vector3::new(0.8, 0.5, 0.5), 0.05, 1.0, get)
            .is_none());
    }
}
