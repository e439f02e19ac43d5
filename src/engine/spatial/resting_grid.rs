//! Resting neighbours on the bottom plate (docs/model.md, "Screening in
//! clusters").
//!
//! Owns a planar grid of the grains resting on the bottom plate, so that
//! the resting neighbours of a position are found in `O(1)`: a neighbour is
//! a resting grain whose centre lies within `(a_i + a_j)(1 + reach)` in the
//! plane (periodic in `x` and `y`). It knows positions and radii, not
//! charges or events.

use crate::engine::spatial::cells::CellLists;
use nalgebra::Vector3;

/// The grains resting on the bottom plate, bucketed by planar cell.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct RestingGrid {
    dims: [usize; 2],
    side: [f64; 2],
    length: [f64; 2],
    reach: f64,
    lists: CellLists,
}

impl RestingGrid {
    /// An empty grid for `n` grains of radius at most `max_radius`.
    pub fn new(length: [f64; 2], max_radius: f64, reach: f64, n: usize) -> Self {
        let min_side = 2.0 * max_radius * (1.0 + reach) * (1.0 + 1e-9);
        let mut dims = [1usize; 2];
        let mut side = length;
        for axis in 0..2 {
            let k = ((length[axis] / min_side).floor() as usize).clamp(1, 1 << 16);
            dims[axis] = k;
            side[axis] = length[axis] / k as f64;
        }
        RestingGrid {
            dims,
            side,
            length,
            reach,
            lists: CellLists::new(dims[0] * dims[1], n),
        }
    }

    fn cell_at(&self, r: &Vector3<f64>) -> usize {
        let c = |axis: usize| {
            let k = (r[axis].rem_euclid(self.length[axis]) / self.side[axis]).floor();
            (k.max(0.0) as usize).min(self.dims[axis] - 1)
        };
        c(0) + self.dims[0] * c(1)
    }

    /// True when `grain` is in the grid.
    pub fn contains(&self, grain: usize) -> bool {
        self.lists.contains(grain)
    }

    /// Adds a resting grain at `r`.
    pub fn insert(&mut self, grain: usize, r: &Vector3<f64>) {
        let cell = self.cell_at(r);
        self.lists.insert(grain, cell);
    }

    /// Removes `grain` (if present).
    pub fn remove(&mut self, grain: usize) {
        self.lists.remove(grain);
    }

    /// Calls `visit(j, d2, sigma)` for every resting neighbour `j != grain`
    /// of a grain of radius `radius` at `r`, with `d2` their squared planar
    /// distance (periodic minimum image) and `sigma` their contact
    /// distance; `place(j)` gives the position and radius of `j`.
    pub fn for_each_neighbor(
        &self,
        grain: usize,
        r: &Vector3<f64>,
        radius: f64,
        place: impl Fn(usize) -> (Vector3<f64>, f64),
        mut visit: impl FnMut(usize, f64, f64),
    ) {
        let cell = self.cell_at(r);
        let (cx, cy) = (cell % self.dims[0], cell / self.dims[0]);
        // Fewer than three cells on an axis: visit each cell once.
        let offsets = |n: usize| -> &'static [i64] {
            match n {
                1 => &[0],
                2 => &[0, 1],
                _ => &[-1, 0, 1],
            }
        };
        for &dy in offsets(self.dims[1]) {
            let y = (cy as i64 + dy).rem_euclid(self.dims[1] as i64) as usize;
            for &dx in offsets(self.dims[0]) {
                let x = (cx as i64 + dx).rem_euclid(self.dims[0] as i64) as usize;
                self.lists.for_each_in_cell(x + self.dims[0] * y, |k| {
                    if k == grain {
                        return;
                    }
                    let (rk, ak) = place(k);
                    let mut d = [rk.x - r.x, rk.y - r.y];
                    for (axis, di) in d.iter_mut().enumerate() {
                        let l = self.length[axis];
                        *di -= l * (*di / l).round();
                    }
                    let reach = (radius + ak) * (1.0 + self.reach);
                    let d2 = d[0] * d[0] + d[1] * d[1];
                    if d2 < reach * reach {
                        visit(k, d2, radius + ak);
                    }
                });
            }
        }
    }
}
