//! Neighbour lists with a skin (Donev, Torquato and Stillinger, J. Comput.
//! Phys. 202, 737, 2005): which grains a grain can touch before it has
//! moved by half the skin.
//!
//! Owns, per grain, the centre `R_i` of its skin sphere (radius half the
//! skin `s`) and the list of the grains whose centres are within
//! `sigma_max + s` in some periodic image (`sigma_max` the largest contact
//! distance), kept symmetric, with that image. Two grains inside their
//! spheres and not listed are farther apart than
//! `|R_i - R_j| - s >= sigma_max`: they cannot touch. The centres are kept
//! in a cell grid (side at least `sigma_max + s`) that finds the new
//! neighbours when a sphere moves, skipping the cells of its 27 that lie
//! out of range.
//!
//! The lists are packed one after another in one array, each with a little
//! room to grow, so that their memory follows the mean
//! list length, not the longest list.
//!
//! It stores no trajectories and schedules nothing: the engine moves a
//! grain's sphere to where the grain is (`rebuild`) before the grain can
//! leave it, and tests pairs only within the lists.

use super::list_store::ListStore;
use crate::engine::spatial::cells::CellGrid;
use nalgebra::Vector3;

/// The skin that costs least per event, in units of the largest contact
/// distance, at packing fraction `eta`: a larger skin means fewer list
/// rebuilds but longer lists to test at every prediction. The denser the
/// gas, the shorter the flight between collisions, and the smaller the
/// best skin. Measured (callgrind, elastic hard spheres, N = 4000,
/// instructions per event): at eta = 0.45 a skin of 0.5 beats 0.4 and 0.6
/// by 1.4% and 1.1%; at eta = 0.26 a skin of 0.7 beats 0.5 by 5.6% and 0.8
/// by 0.5%. Between these, linear; outside, the end values.
pub fn skin_factor(eta: f64) -> f64 {
    (0.5 + (0.45 - eta)).clamp(0.5, 0.7)
}

/// Bits of a list entry that hold the grain index; the rest hold the image.
const INDEX_BITS: u32 = 27;
pub(super) const INDEX_MASK: u32 = (1 << INDEX_BITS) - 1;
/// Margin, in cell sides, by which the search for neighbours shrinks its
/// distances to cells: far above the round-off of positions and cell
/// bounds, far below a cell.
const ROUND_OFF: f64 = 1e-9;

/// One of the three cells along an axis that the search may visit.
#[derive(Debug, Clone, Copy, Default)]
struct Slab {
    /// The cell coordinate on the axis times the cell stride of the axis.
    offset: usize,
    /// The axis' part of the image code of the periodic image that brings
    /// the cell next to the centre's.
    code: i32,
    /// The centre's coordinate less the image's shift, m.
    origin: f64,
    /// Squared distance from the centre to the cell's slab, m^2.
    gap2: f64,
}

/// One neighbour: its index and the periodic image that brings it next to
/// the list's owner.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Neighbor {
    /// Grain index.
    pub grain: usize,
    /// Image code `(ix + 1) + 3 (iy + 1) + 9 (iz + 1)`, see [`IMAGES`].
    pub image_code: usize,
}

impl Neighbor {
    /// The neighbour of a list entry: its index in the low
    /// [`INDEX_BITS`], its image code above.
    #[inline(always)]
    fn unpack(entry: u32) -> Self {
        Neighbor {
            grain: (entry & INDEX_MASK) as usize,
            image_code: (entry >> INDEX_BITS) as usize,
        }
    }
}

/// The image (box lengths per axis, -1, 0 or +1) of each image code.
pub const IMAGES: [[i8; 3]; 27] = images();

const fn images() -> [[i8; 3]; 27] {
    let mut table = [[0i8; 3]; 27];
    let mut code = 0;
    while code < 27 {
        table[code] = [
            (code % 3) as i8 - 1,
            ((code / 3) % 3) as i8 - 1,
            (code / 9) as i8 - 1,
        ];
        code += 1;
    }
    table
}

/// The skin spheres and neighbour lists of all grains.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct NeighborLists {
    /// The skin `s`, m.
    skin: f64,
    /// Centres closer than this are neighbours: `sigma_max + s`, m.
    range: f64,
    centres: Vec<Vector3<f64>>,
    /// Every grain's list.
    store: ListStore,
    /// The cell grid of the centres.
    grid: CellGrid,
    /// The displacement of each image code, m.
    /// 32 slots, the last five unused: an entry's code (its top five
    /// bits) indexes them with no bounds check in the pair tests.
    shifts: [Vector3<f64>; 32],
    /// Scratch space of `rebuild`.
    found: Vec<u32>,
    /// Per grain, during a rebuild: [`OLD`] in the old list, [`KEPT`] in
    /// both lists; else 0 (each rebuild clears the marks it set).
    mark: Vec<u8>,
}

/// [`NeighborLists::mark`] of a grain in the rebuilt grain's old list.
const OLD: u8 = 1;
/// [`NeighborLists::mark`] of a grain in its old and its new list.
const KEPT: u8 = 2;

impl NeighborLists {
    /// Lists for grains of largest contact distance `sigma_max` whose
    /// spheres sit at `centres` (inside the box), with skin `skin`, in a
    /// box of `length` periodic in `x, y` and, when asked, in `z`.
    pub fn new(
        length: Vector3<f64>,
        periodic_z: bool,
        skin: f64,
        sigma_max: f64,
        centres: &[Vector3<f64>],
    ) -> Self {
        let n = centres.len();
        let range = sigma_max + skin;
        let mut grid = CellGrid::new(length, periodic_z, range, range, n);
        for (i, r) in centres.iter().enumerate() {
            let cell = grid.cell_at(r);
            grid.insert(i, cell);
        }
        let mut shifts = [Vector3::zeros(); 32];
        for (code, s) in shifts.iter_mut().take(27).enumerate() {
            let image = IMAGES[code];
            *s = Vector3::new(
                image[0] as f64 * length.x,
                image[1] as f64 * length.y,
                image[2] as f64 * length.z,
            );
        }
        let mut lists = NeighborLists {
            skin,
            range,
            centres: centres.to_vec(),
            store: ListStore::default(),
            grid,
            shifts,
            found: Vec::new(),
            mark: vec![0; n],
        };
        // The criterion is symmetric and so is the cell walk: listing only
        // each grain's own neighbours gives symmetric lists. A first pass
        // sizes them.
        let mut found = Vec::new();
        let mut lengths = Vec::with_capacity(n);
        for i in 0..n {
            found.clear();
            lists.find(i, &mut found);
            lengths.push(found.len());
        }
        lists.store = ListStore::with_lengths(&lengths);
        for i in 0..n {
            found.clear();
            lists.find(i, &mut found);
            lists.store.set(i, &found);
        }
        lists
    }

    /// The skin, m.
    pub fn skin(&self) -> f64 {
        self.skin
    }

    /// How far a grain may move from its sphere's centre before its list
    /// must be rebuilt, m: half the skin, less a margin for round-off.
    pub fn reach(&self) -> f64 {
        0.5 * self.skin * (1.0 - 1e-9)
    }

    /// The centre of grain `i`'s sphere.
    #[inline]
    pub fn centre(&self, i: usize) -> Vector3<f64> {
        self.centres[i]
    }

    /// The grid of the centres: its 27 cells around a grain's centre hold
    /// every grain it could touch before either leaves its sphere.
    pub fn grid(&self) -> &CellGrid {
        &self.grid
    }

    /// Displacement of an image code, m.
    #[inline]
    pub fn shift(&self, code: usize) -> Vector3<f64> {
        self.shifts[code]
    }

    /// The neighbours of grain `i`.
    #[inline]
    pub fn of(&self, i: usize) -> impl ExactSizeIterator<Item = Neighbor> + '_ {
        self.store.list(i).iter().map(|&e| Neighbor::unpack(e))
    }

    /// The neighbours of grain `i` two at a time, in the order of
    /// [`NeighborLists::of`], and the last one when their number is odd.
    #[inline]
    pub fn of_in_pairs(
        &self,
        i: usize,
    ) -> (
        impl ExactSizeIterator<Item = [Neighbor; 2]> + '_,
        Option<Neighbor>,
    ) {
        let pairs = self.store.list(i).chunks_exact(2);
        let last = pairs.remainder().first().map(|&e| Neighbor::unpack(e));
        (
            pairs.map(|p| [Neighbor::unpack(p[0]), Neighbor::unpack(p[1])]),
            last,
        )
    }

    /// Moves grain `i`'s sphere to `centre` (inside the box) and lists its
    /// neighbours anew, in their lists too. `wrapped` says that the sphere moved by a box length
    /// (the images of all its pairs change).
    ///
    /// Only the neighbours gained or lost have their own lists changed:
    /// with at least three cells per axis a grain is listed once, and
    /// without a wrap a pair kept keeps its image.
    pub fn rebuild(&mut self, i: usize, centre: Vector3<f64>, wrapped: bool) {
        if wrapped || self.grid.dims.iter().any(|&d| d < 3) {
            return self.rebuild_all(i, centre);
        }
        // Mark the old neighbours.
        for &e in self.store.list(i) {
            self.mark[(e & INDEX_MASK) as usize] = OLD;
        }
        self.move_centre(i, centre);
        let mut found = std::mem::take(&mut self.found);
        found.clear();
        self.find(i, &mut found);
        // The new neighbours not listed before gain grain i...
        for &e in &found {
            let k = (e & INDEX_MASK) as usize;
            if self.mark[k] == OLD {
                self.mark[k] = KEPT;
            } else {
                let back = (26 - (e >> INDEX_BITS)) << INDEX_BITS;
                self.store.push(k, i as u32 | back);
            }
        }
        // ...and the old ones no longer found lose it. (The pushes may
        // have moved grain i's list, the removals do not.)
        let old = self.store.spans[i];
        for slot in old.start as usize..old.start as usize + old.len as usize {
            let k = (self.store.entries[slot] & INDEX_MASK) as usize;
            if self.mark[k] == OLD {
                self.store.remove(k, i);
            }
            self.mark[k] = 0;
        }
        self.store.set(i, &found);
        self.found = found;
    }

    /// Moves grain `i`'s sphere's centre, and its cell.
    fn move_centre(&mut self, i: usize, centre: Vector3<f64>) {
        self.centres[i] = centre;
        let cell = self.grid.cell_at(&centre);
        if cell != self.grid.cell_of(i) {
            self.grid.remove(i);
            self.grid.insert(i, cell);
        }
    }

    /// [`NeighborLists::rebuild`] taking grain `i` out of all its old
    /// neighbours' lists and putting it into all its new ones.
    fn rebuild_all(&mut self, i: usize, centre: Vector3<f64>) {
        for slot in 0..self.store.list(i).len() {
            let k = (self.store.list(i)[slot] & INDEX_MASK) as usize;
            self.store.remove(k, i);
        }
        self.store.set(i, &[]);
        self.move_centre(i, centre);
        let mut found = std::mem::take(&mut self.found);
        found.clear();
        self.find(i, &mut found);
        for &e in &found {
            self.store.push(i, e);
            let k = (e & INDEX_MASK) as usize;
            let back = (26 - (e >> INDEX_BITS)) << INDEX_BITS;
            self.store.push(k, i as u32 | back);
        }
        self.found = found;
    }

    /// Entries for every grain whose centre is within range of grain `i`'s.
    ///
    /// Of the 27 cells around grain `i`'s, only those whose nearest point
    /// is within range of its centre are walked (about 21 of them). Per
    /// axis, the distance from the centre to the slab of each of the three
    /// cells is found once, with the cell's coordinate and periodic image;
    /// a cell is skipped when the sum of its three squares is out of
    /// range. The distances are shrunk by a round-off margin, so that no
    /// cell is skipped wrongly; the test of each centre is the exact one.
    fn find(&self, i: usize, found: &mut Vec<u32>) {
        let centre = self.centres[i];
        let range2 = self.range * self.range;
        let centres = &self.centres[..];
        let grid = &self.grid;
        let c = grid.coords(grid.cell_of(i));
        let strides = [1, grid.dims[0], grid.dims[0] * grid.dims[1]];
        // Per axis: the cells below, at and above the centre's.
        let mut axes = [[Slab::default(); 3]; 3];
        for (axis, slabs) in axes.iter_mut().enumerate() {
            let (side, dims, length) = (grid.side[axis], grid.dims[axis], grid.length[axis]);
            let closed = axis == 2 && !grid.periodic_z;
            let (x, ca, stride) = (centre[axis], c[axis], strides[axis]);
            let weight = [1, 3, 9][axis];
            let slack = ROUND_OFF * side;
            let u = x - ca as f64 * side;
            // Distances to the slabs below and above, shrunk.
            let below = (u - slack).max(0.0);
            let above = (side - u - slack).max(0.0);
            // Coordinates below and above with their images. With one or
            // two cells the three reach a cell twice, through other images.
            let (down, image_down) = if ca == 0 { (dims - 1, -1) } else { (ca - 1, 0) };
            let (up, image_up) = if ca + 1 == dims { (0, 1) } else { (ca + 1, 0) };
            for (slab, (coord, image, gap)) in slabs.iter_mut().zip([
                (down, image_down, below),
                (ca, 0, 0.0),
                (up, image_up, above),
            ]) {
                *slab = Slab {
                    offset: coord * stride,
                    code: (image + 1) * weight,
                    origin: x - image as f64 * length,
                    gap2: if closed && image != 0 {
                        f64::INFINITY
                    } else {
                        gap * gap
                    },
                };
            }
        }
        for z in &axes[2] {
            if z.gap2 >= range2 {
                continue;
            }
            for y in &axes[1] {
                let yz = z.gap2 + y.gap2;
                if yz >= range2 {
                    continue;
                }
                let base = z.offset + y.offset;
                for x in &axes[0] {
                    let cell = base + x.offset;
                    if yz + x.gap2 >= range2 || grid.is_empty_cell(cell) {
                        continue;
                    }
                    // Grain k in this cell, seen from i, sits at
                    // R_k + shift - R_i = R_k - origin.
                    let origin = Vector3::new(x.origin, y.origin, z.origin);
                    let code = ((x.code + y.code + z.code) as u32) << INDEX_BITS;
                    grid.for_each_in_cell_with(cell, centres, |k, r| {
                        // Every grain is written and kept by the length:
                        // no branch on the distance, which the processor
                        // would mispredict for about one grain in three.
                        let kept = found.len() + ((r - origin).norm_squared() < range2) as usize;
                        found.push(k as u32 | code);
                        found.truncate(kept);
                    });
                }
            }
        }
        // Grain i found itself (once, in its own cell, unless the box is
        // smaller than the range): taken out here rather than tested for
        // at every centre.
        found.retain(|&e| (e & INDEX_MASK) as usize != i);
    }

    /// Checks grain `i`'s list against a fresh search (for the audit):
    /// exactly the grains found, each once with its image, each listing
    /// `i` back. Returns what is wrong.
    pub fn check(&self, i: usize) -> Option<String> {
        let mut found = Vec::new();
        self.find(i, &mut found);
        let mut listed = self.store.list(i).to_vec();
        found.sort_unstable();
        listed.sort_unstable();
        if found != listed {
            return Some(format!(
                "grain {i} lists {} neighbours, a fresh search finds {}",
                listed.len(),
                found.len()
            ));
        }
        for nb in self.of(i) {
            let back = i as u32 | ((26 - nb.image_code) as u32) << INDEX_BITS;
            let k = nb.grain;
            if !self.store.list(k).contains(&back) {
                return Some(format!("grain {i} lists {k}, which does not list it back"));
            }
        }
        None
    }

    /// Bytes held per grain: centre, mark, the lists (their places and
    /// every slot of their array, used or not) and the grid's lists (its
    /// cell heads shared out over the grains).
    pub fn bytes_per_grain(&self) -> f64 {
        use std::mem::size_of;
        let n = self.centres.len().max(1) as f64;
        let per_grain = size_of::<Vector3<f64>>() + size_of::<u8>() + 3 * size_of::<u32>();
        per_grain as f64
            + self.store.bytes_per_grain()
            + (self.grid.len() * size_of::<u32>()) as f64 / n
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// Every pair of centres within `range` in the nearest image, found
    /// by brute force, as (grain, image code) per grain.
    fn brute_force(centres: &[Vector3<f64>], length: Vector3<f64>, range: f64) -> Vec<Vec<u32>> {
        let n = centres.len();
        let mut lists = vec![Vec::new(); n];
        for i in 0..n {
            for k in 0..n {
                if k == i {
                    continue;
                }
                for (code, image) in IMAGES.iter().enumerate() {
                    let shift = Vector3::new(
                        image[0] as f64 * length.x,
                        image[1] as f64 * length.y,
                        image[2] as f64 * length.z,
                    );
                    if (centres[k] + shift - centres[i]).norm() < range {
                        lists[i].push(k as u32 | (code as u32) << INDEX_BITS);
                    }
                }
            }
            lists[i].sort_unstable();
        }
        lists
    }

    fn sorted(lists: &NeighborLists, i: usize) -> Vec<u32> {
        let mut v = lists.store.list(i).to_vec();
        v.sort_unstable();
        v
    }

    #[test]
    fn rebuilt_lists_are_the_brute_force_neighbours() {
        // A box of 6-8 cells per axis (the rebuild that touches only the
        // neighbours gained or lost), one of 5-6 cells crowded enough
        // that most cells are walked, and one too small for three cells
        // along x and z, where a grain is listed once per image in reach.
        check_lists(Vector3::new(1.0, 1.2, 0.9), 300);
        check_lists(Vector3::new(0.8, 0.9, 0.75), 1500);
        check_lists(Vector3::new(0.25, 0.5, 0.29), 40);
    }

    fn check_lists(length: Vector3<f64>, n: usize) {
        let (sigma, skin) = (0.1, 0.05);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let mut centres: Vec<Vector3<f64>> = (0..n)
            .map(|_| {
                Vector3::new(
                    rng.random::<f64>() * length.x,
                    rng.random::<f64>() * length.y,
                    rng.random::<f64>() * length.z,
                )
            })
            .collect();
        let mut lists = NeighborLists::new(length, true, skin, sigma, &centres);
        let want = brute_force(&centres, length, sigma + skin);
        for (i, w) in want.iter().enumerate() {
            assert_eq!(&sorted(&lists, i), w, "grain {i} at build");
        }
        // Move spheres by up to a skin, some across the box faces, and
        // rebuild them one at a time: every list stays exact.
        for step in 0..600 {
            let i = rng.random_range(0..centres.len());
            let mut r = centres[i];
            for axis in 0..3 {
                r[axis] += (rng.random::<f64>() - 0.5) * skin;
            }
            let mut wrapped = false;
            for axis in 0..3 {
                if r[axis] < 0.0 || r[axis] >= length[axis] {
                    r[axis] = r[axis].rem_euclid(length[axis]);
                    wrapped = true;
                }
            }
            centres[i] = r;
            lists.rebuild(i, r, wrapped);
            if step % 100 == 99 {
                let want = brute_force(&centres, length, sigma + skin);
                for (k, w) in want.iter().enumerate() {
                    assert_eq!(&sorted(&lists, k), w, "grain {k} after {step} moves");
                    assert_eq!(lists.check(k), None);
                }
            }
        }
    }
}
