//! The cell grid: which grains can meet which (global cells, in DynamO's
//! terms).
//!
//! Owns the partition of the box into cells of side at least the largest
//! contact distance, the intrusive lists of grains per cell, and the
//! periodic images of neighbouring cells. It stores no trajectories: the
//! engine tells it when a grain enters or leaves a cell.

use nalgebra::Vector3;

const NONE: u32 = u32::MAX;

/// A neighbouring cell and the periodic image that brings its grains next
/// to ours.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NeighborCell {
    /// Index of the cell.
    pub cell: usize,
    /// Box lengths to add, per axis, to a position in that cell to get the
    /// image adjacent to the centre cell (-1, 0 or +1).
    pub image: [i8; 3],
}

/// A regular grid of cells over `[0, Lx) x [0, Ly) x [0, H)`, periodic in
/// `x, y` and, when asked, in `z`.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct CellGrid {
    /// Cells per axis.
    pub dims: [usize; 3],
    /// Cell side per axis, m.
    pub side: Vector3<f64>,
    /// Box lengths, m.
    pub length: Vector3<f64>,
    /// Whether `z` is periodic.
    pub periodic_z: bool,
    lists: CellLists,
}

impl CellGrid {
    /// A grid for `n` grains with cells of side at least `min_side`, chosen
    /// near `target_side` where that is larger.
    pub fn new(
        length: Vector3<f64>,
        periodic_z: bool,
        min_side: f64,
        target_side: f64,
        n: usize,
    ) -> Self {
        let mut dims = cells_per_axis(length, min_side, target_side);
        // At most about two cells per grain: empty cells cost memory.
        // Between plates the emptiness is in z (grains gather on the
        // bottom plate), so z cells are merged first.
        let max_cells = (2 * n).max(27);
        while dims.iter().product::<usize>() > max_cells {
            let axis = if !periodic_z && dims[2] > 1 {
                2
            } else {
                (0..3).max_by_key(|&a| dims[a]).expect("three axes")
            };
            dims[axis] -= 1;
        }
        let side = Vector3::new(
            length.x / dims[0] as f64,
            length.y / dims[1] as f64,
            length.z / dims[2] as f64,
        );
        let cells = dims[0] * dims[1] * dims[2];
        CellGrid {
            dims,
            side,
            length,
            periodic_z,
            lists: CellLists::new(cells, n),
        }
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.lists.head.len()
    }

    /// True when there are no cells.
    pub fn is_empty(&self) -> bool {
        self.lists.head.is_empty()
    }

    /// Integer coordinates of a cell.
    #[inline]
    pub fn coords(&self, cell: usize) -> [usize; 3] {
        let nx = self.dims[0];
        let ny = self.dims[1];
        [cell % nx, (cell / nx) % ny, cell / (nx * ny)]
    }

    #[inline]
    fn index(&self, c: [usize; 3]) -> usize {
        c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2])
    }

    /// The cell holding a position (clamped into the grid).
    pub fn cell_at(&self, r: &Vector3<f64>) -> usize {
        let mut c = [0usize; 3];
        for axis in 0..3 {
            let k = (r[axis] / self.side[axis]).floor();
            c[axis] = (k.max(0.0) as usize).min(self.dims[axis] - 1);
        }
        self.index(c)
    }

    /// Lower and upper corners of a cell.
    pub fn bounds(&self, cell: usize) -> (Vector3<f64>, Vector3<f64>) {
        self.bounds_at(self.coords(cell))
    }

    /// [`CellGrid::bounds`] of the cell at integer coordinates `c` (one
    /// prediction asks several questions of one cell: its coordinates,
    /// three integer divisions, are found once).
    #[inline]
    pub fn bounds_at(&self, c: [usize; 3]) -> (Vector3<f64>, Vector3<f64>) {
        let lo = Vector3::new(
            c[0] as f64 * self.side.x,
            c[1] as f64 * self.side.y,
            c[2] as f64 * self.side.z,
        );
        let mut hi = lo + self.side;
        // The last cell ends exactly at the box edge.
        for axis in 0..3 {
            if c[axis] + 1 == self.dims[axis] {
                hi[axis] = self.length[axis];
            }
        }
        (lo, hi)
    }

    /// Whether the lower and upper `z` faces of a cell are closed (plates).
    pub fn closed_z(&self, cell: usize) -> [bool; 2] {
        self.closed_z_at(self.coords(cell))
    }

    /// [`CellGrid::closed_z`] of the cell at integer coordinates `c`.
    #[inline]
    pub fn closed_z_at(&self, c: [usize; 3]) -> [bool; 2] {
        if self.periodic_z {
            return [false, false];
        }
        [c[2] == 0, c[2] + 1 == self.dims[2]]
    }

    /// The cell a grain enters leaving `cell` through face `step` (+-1) of
    /// `axis`, and the shift to apply to its coordinates when it wraps.
    pub fn step(&self, cell: usize, axis: usize, step: i32) -> (usize, f64) {
        let mut c = self.coords(cell);
        let n = self.dims[axis];
        let mut shift = 0.0;
        if step > 0 {
            if c[axis] + 1 == n {
                c[axis] = 0;
                shift = -self.length[axis];
            } else {
                c[axis] += 1;
            }
        } else if c[axis] == 0 {
            c[axis] = n - 1;
            shift = self.length[axis];
        } else {
            c[axis] -= 1;
        }
        (self.index(c), shift)
    }

    /// Calls `visit` for the 3x3x3 block of cells around `cell` with the
    /// periodic image of each (cells beyond the plates are skipped).
    #[inline]
    pub fn for_each_neighbor_cell(&self, cell: usize, visit: impl FnMut(NeighborCell)) {
        self.for_each_block_cell(self.coords(cell), [(-1, 1); 3], visit);
    }

    /// [`CellGrid::for_each_neighbor_cell`] around the cell at integer
    /// coordinates `c`.
    #[inline]
    pub fn for_each_neighbor_cell_at(&self, c: [usize; 3], visit: impl FnMut(NeighborCell)) {
        self.for_each_block_cell(c, [(-1, 1); 3], visit);
    }

    /// Calls `visit` for the 3x3 layer of cells that became neighbours when a
    /// grain entered `cell` moving `step` (+-1) along `axis`.
    #[inline]
    pub fn for_each_entered_layer_cell(
        &self,
        cell: usize,
        axis: usize,
        step: i32,
        visit: impl FnMut(NeighborCell),
    ) {
        self.for_each_entered_layer_cell_at(self.coords(cell), axis, step, visit);
    }

    /// [`CellGrid::for_each_entered_layer_cell`] of the cell at integer
    /// coordinates `c`.
    #[inline]
    pub fn for_each_entered_layer_cell_at(
        &self,
        c: [usize; 3],
        axis: usize,
        step: i32,
        visit: impl FnMut(NeighborCell),
    ) {
        let mut ranges = [(-1, 1); 3];
        ranges[axis] = (step as i64, step as i64);
        self.for_each_block_cell(c, ranges, visit);
    }

    /// Cells at offsets in `ranges` (per axis, inclusive) from the cell
    /// at integer coordinates `c`.
    #[inline]
    fn for_each_block_cell(
        &self,
        c: [usize; 3],
        ranges: [(i64, i64); 3],
        mut visit: impl FnMut(NeighborCell),
    ) {
        // Per axis: the neighbour coordinates and their images, found once.
        let mut axes = [[(0usize, 0i64); 3]; 3];
        let mut counts = [0usize; 3];
        for axis in 0..3 {
            let periodic = axis < 2 || self.periodic_z;
            for d in ranges[axis].0..=ranges[axis].1 {
                if let Some(v) = wrap(c[axis], d, self.dims[axis], periodic) {
                    axes[axis][counts[axis]] = v;
                    counts[axis] += 1;
                }
            }
        }
        let (nx, nxy) = (self.dims[0], self.dims[0] * self.dims[1]);
        for &(cz, iz) in &axes[2][..counts[2]] {
            for &(cy, iy) in &axes[1][..counts[1]] {
                let base = cz * nxy + cy * nx;
                for &(cx, ix) in &axes[0][..counts[0]] {
                    visit(NeighborCell {
                        cell: base + cx,
                        image: [ix as i8, iy as i8, iz as i8],
                    });
                }
            }
        }
    }

    /// Calls `visit` for each grain in `cell`.
    #[inline]
    pub fn for_each_in_cell(&self, cell: usize, visit: impl FnMut(usize)) {
        self.lists.for_each_in_cell(cell, visit);
    }

    /// Calls `visit` for each grain in `cell` with its entry of
    /// `per_grain` (one entry per grain, in grain order).
    #[inline]
    pub fn for_each_in_cell_with<T>(
        &self,
        cell: usize,
        per_grain: &[T],
        visit: impl FnMut(usize, &T),
    ) {
        self.lists.for_each_in_cell_with(cell, per_grain, visit);
    }

    /// True when no grain is registered in `cell`.
    #[inline]
    pub fn is_empty_cell(&self, cell: usize) -> bool {
        self.lists.head[cell] == NONE
    }

    /// The cell `grain` is registered in.
    #[inline]
    pub fn cell_of(&self, grain: usize) -> usize {
        self.lists.cell_of[grain] as usize
    }

    /// Registers `grain` in `cell`.
    pub fn insert(&mut self, grain: usize, cell: usize) {
        self.lists.insert(grain, cell);
    }

    /// Unregisters `grain` from its cell.
    pub fn remove(&mut self, grain: usize) {
        self.lists.remove(grain);
    }
}

/// Intrusive doubly linked lists of grains, one per cell: insertion and
/// removal in `O(1)` without allocation. Shared by the cell grid and the
/// grid of resting grains.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct CellLists {
    head: Vec<u32>,
    next: Vec<u32>,
    prev: Vec<u32>,
    cell_of: Vec<u32>,
}

impl CellLists {
    /// Empty lists for `cells` cells and grains `0..n`.
    pub fn new(cells: usize, n: usize) -> Self {
        CellLists {
            head: vec![NONE; cells],
            next: vec![NONE; n],
            prev: vec![NONE; n],
            cell_of: vec![NONE; n],
        }
    }

    /// True when `grain` is in some list.
    pub fn contains(&self, grain: usize) -> bool {
        self.cell_of[grain] != NONE
    }

    /// Calls `visit` for each grain in `cell`.
    #[inline]
    pub fn for_each_in_cell(&self, cell: usize, mut visit: impl FnMut(usize)) {
        let mut g = self.head[cell];
        while g != NONE {
            // Read the successor first: `visit` may not remove, but this
            // keeps the walk valid if a caller ever does.
            let next = self.next[g as usize];
            visit(g as usize);
            g = next;
        }
    }

    /// Calls `visit` for each grain in `cell` with its entry of
    /// `per_grain` (one entry per grain, in grain order). The walk's bounds
    /// check on a grain's link also covers its entry (the two tables have
    /// the same length), so a grain costs one check, not two.
    #[inline]
    pub fn for_each_in_cell_with<T>(
        &self,
        cell: usize,
        per_grain: &[T],
        mut visit: impl FnMut(usize, &T),
    ) {
        let per_grain = &per_grain[..self.next.len()];
        let mut g = self.head[cell];
        while g != NONE {
            let k = g as usize;
            let next = self.next[k];
            visit(k, &per_grain[k]);
            g = next;
        }
    }

    /// Puts `grain` at the head of the list of `cell`.
    pub fn insert(&mut self, grain: usize, cell: usize) {
        let h = self.head[cell];
        self.next[grain] = h;
        self.prev[grain] = NONE;
        if h != NONE {
            self.prev[h as usize] = grain as u32;
        }
        self.head[cell] = grain as u32;
        self.cell_of[grain] = cell as u32;
    }

    /// Takes `grain` out of its list (nothing if it is in none).
    pub fn remove(&mut self, grain: usize) {
        let cell = self.cell_of[grain];
        if cell == NONE {
            return;
        }
        let (p, n) = (self.prev[grain], self.next[grain]);
        if p == NONE {
            self.head[cell as usize] = n;
        } else {
            self.next[p as usize] = n;
        }
        if n != NONE {
            self.prev[n as usize] = p;
        }
        self.cell_of[grain] = NONE;
    }
}

/// Cells per axis for a box of `length`: sides near `target_side` where that
/// exceeds `min_side`, and never below `min_side` (with a margin for
/// round-off), at least one cell per axis.
pub fn cells_per_axis(length: Vector3<f64>, min_side: f64, target_side: f64) -> [usize; 3] {
    let want = min_side.max(target_side);
    let mut dims = [1usize; 3];
    for axis in 0..3 {
        let mut k = (length[axis] / want).floor().max(1.0) as usize;
        while k > 1 && length[axis] / (k as f64) < min_side * (1.0 + 1e-9) {
            k -= 1;
        }
        dims[axis] = k;
    }
    dims
}

/// Neighbour coordinate `c + d` with its image count (`-1, 0, +1`), or
/// `None` past a closed face. With fewer than three cells, different
/// offsets reach the same cell through different images, as they should.
#[inline]
fn wrap(c: usize, d: i64, n: usize, periodic: bool) -> Option<(usize, i64)> {
    let k = c as i64 + d;
    if k < 0 {
        periodic.then_some(((k + n as i64) as usize, -1))
    } else if k >= n as i64 {
        periodic.then_some(((k - n as i64) as usize, 1))
    } else {
        Some((k as usize, 0))
    }
}
