//! Clusters of resting grains (docs/model.md, "Clusters").
//!
//! Owns the neighbour relation of resting grains in the plane and the
//! clusters it makes: two resting grains are neighbours when their centres
//! lie within `(a_i + a_j)(1 + reach)` in `(x, y)`, with periodic minimum
//! images in both directions; a cluster is a connected set of neighbours.
//! The search uses a cell grid, so it takes O(N) time for N grains of
//! similar size.

use crate::output::State;

/// A resting grain as the cluster analysis sees it: a disk in the plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneDisk {
    /// Centre `x`, m (any value: it is wrapped into `[0, Lx)`).
    pub x: f64,
    /// Centre `y`, m (wrapped into `[0, Ly)`).
    pub y: f64,
    /// Radius `a`, m (positive).
    pub radius: f64,
}

/// One cluster.
#[derive(Debug, Clone, PartialEq)]
pub struct Cluster {
    /// Indices of its grains, ascending (into the slice given to
    /// [`find_clusters`], or into `State::grains` for [`state_clusters`]).
    pub members: Vec<usize>,
    /// `R = sqrt(A / pi)`, m, with `A` the summed cross-section `pi a^2`
    /// of the grains divided by the hexagonal packing fraction
    /// `pi / (2 sqrt 3)`.
    pub radius: f64,
    /// Centre `[x, y]`, m, in the box: the area-weighted mean of the grain
    /// centres, taken with the cluster unwrapped across the periodic edges
    /// (exact for a cluster that does not wrap around the whole box).
    pub centre: [f64; 2],
}

impl Cluster {
    /// Number of grains `s`.
    pub fn size(&self) -> usize {
        self.members.len()
    }
}

/// The numbers a time series reports about the clusters of one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClusterSummary {
    /// Resting grains (in clusters of any size).
    pub resting: usize,
    /// Clusters of at least `min_cluster` grains, `N`.
    pub clusters: usize,
    /// Mean radius `<R>` of those clusters, m (0 when there is none).
    pub mean_radius: f64,
    /// Grains in the largest of them (0 when there is none).
    pub largest: usize,
    /// Grains in those clusters.
    pub in_clusters: usize,
}

/// Hexagonal packing fraction of disks, `pi / (2 sqrt 3)`.
pub const HEXAGONAL_FRACTION: f64 = 0.906_899_682_117_108_9;

/// Cluster radius `R = sqrt(A / pi)` of grains with the given radii (see
/// [`Cluster::radius`]).
pub fn cluster_radius(radii: impl IntoIterator<Item = f64>) -> f64 {
    let area: f64 = radii
        .into_iter()
        .map(|a| std::f64::consts::PI * a * a)
        .sum();
    (area / HEXAGONAL_FRACTION / std::f64::consts::PI).sqrt()
}

/// `x` wrapped into `[0, l)`.
fn wrap(x: f64, l: f64) -> f64 {
    let w = x.rem_euclid(l);
    if w < l {
        w
    } else {
        0.0
    }
}

/// Calls `visit(i, j, dx, dy)` once for every neighbour pair `i < j`, with
/// `(dx, dy)` the minimum-image displacement from `i` to `j`.
fn for_each_neighbor_pair(
    disks: &[PlaneDisk],
    size: [f64; 2],
    reach: f64,
    mut visit: impl FnMut(usize, usize, f64, f64),
) {
    let n = disks.len();
    if n < 2 {
        return;
    }
    let [lx, ly] = size;
    let a_max = disks.iter().map(|d| d.radius).fold(0.0, f64::max);
    let cutoff = 2.0 * a_max * (1.0 + reach);
    // Cells at least `cutoff` wide, and not many more than grains.
    let cells_along = |l: f64| ((l / cutoff).floor() as usize).clamp(1, 1 << 16);
    let (mut nx, mut ny) = (cells_along(lx), cells_along(ly));
    while nx * ny > 4 * n + 64 {
        nx = nx.div_ceil(2);
        ny = ny.div_ceil(2);
    }
    let cell_of = |d: &PlaneDisk| {
        let cx = ((wrap(d.x, lx) / lx * nx as f64) as usize).min(nx - 1);
        let cy = ((wrap(d.y, ly) / ly * ny as f64) as usize).min(ny - 1);
        cy * nx + cx
    };
    // Counting sort of the disks by cell.
    let cell: Vec<usize> = disks.iter().map(cell_of).collect();
    let mut start = vec![0usize; nx * ny + 1];
    for &c in &cell {
        start[c + 1] += 1;
    }
    for c in 0..nx * ny {
        start[c + 1] += start[c];
    }
    let mut fill = start.clone();
    let mut order = vec![0usize; n];
    for (i, &c) in cell.iter().enumerate() {
        order[fill[c]] = i;
        fill[c] += 1;
    }
    // The distinct cells at offsets -1, 0, 1 along an axis of `m` cells.
    let around = |c: usize, m: usize| -> ([usize; 3], usize) {
        match m {
            1 => ([c, 0, 0], 1),
            2 => ([c, 1 - c, 0], 2),
            _ => ([(c + m - 1) % m, c, (c + 1) % m], 3),
        }
    };
    for i in 0..n {
        let di = &disks[i];
        let (cx, cy) = (cell[i] % nx, cell[i] / nx);
        let (xs, kx) = around(cx, nx);
        let (ys, ky) = around(cy, ny);
        for &y in &ys[..ky] {
            for &x in &xs[..kx] {
                let c = y * nx + x;
                for &j in &order[start[c]..start[c + 1]] {
                    if j <= i {
                        continue;
                    }
                    let dj = &disks[j];
                    let mut dx = dj.x - di.x;
                    let mut dy = dj.y - di.y;
                    dx -= lx * (dx / lx).round();
                    dy -= ly * (dy / ly).round();
                    let reach_ij = (di.radius + dj.radius) * (1.0 + reach);
                    if dx * dx + dy * dy <= reach_ij * reach_ij {
                        visit(i, j, dx, dy);
                    }
                }
            }
        }
    }
}

/// Number of neighbours of each disk (docs/model.md, "Screening in clusters"):
/// the other disks whose centres lie within `(a_i + a_j)(1 + reach)` in
/// the periodic box `size = [Lx, Ly]`.
pub fn resting_neighbor_counts(disks: &[PlaneDisk], size: [f64; 2], reach: f64) -> Vec<u32> {
    let mut count = vec![0u32; disks.len()];
    for_each_neighbor_pair(disks, size, reach, |i, j, _, _| {
        count[i] += 1;
        count[j] += 1;
    });
    count
}

/// The clusters of `disks` in the periodic box `size = [Lx, Ly]`: every
/// disk belongs to exactly one cluster (an isolated one to a cluster of
/// size 1). Sorted by size, largest first, ties by their first member.
pub fn find_clusters(disks: &[PlaneDisk], size: [f64; 2], reach: f64) -> Vec<Cluster> {
    let n = disks.len();
    let mut edges: Vec<(u32, u32, f64, f64)> = Vec::new();
    for_each_neighbor_pair(disks, size, reach, |i, j, dx, dy| {
        edges.push((i as u32, j as u32, dx, dy));
    });
    // Adjacency in compressed rows: (neighbour, displacement to it).
    let mut start = vec![0usize; n + 1];
    for &(i, j, _, _) in &edges {
        start[i as usize + 1] += 1;
        start[j as usize + 1] += 1;
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut adjacent = vec![(0usize, 0.0, 0.0); 2 * edges.len()];
    for &(i, j, dx, dy) in &edges {
        let (i, j) = (i as usize, j as usize);
        adjacent[fill[i]] = (j, dx, dy);
        fill[i] += 1;
        adjacent[fill[j]] = (i, -dx, -dy);
        fill[j] += 1;
    }
    drop(edges);

    // Breadth-first search, unwrapping positions along the search tree.
    let [lx, ly] = size;
    let mut seen = vec![false; n];
    let mut unwrapped = vec![(0.0, 0.0); n];
    let mut queue: Vec<usize> = Vec::new();
    let mut clusters = Vec::new();
    for root in 0..n {
        if seen[root] {
            continue;
        }
        seen[root] = true;
        unwrapped[root] = (wrap(disks[root].x, lx), wrap(disks[root].y, ly));
        queue.clear();
        queue.push(root);
        let mut head = 0;
        while head < queue.len() {
            let i = queue[head];
            head += 1;
            for &(j, dx, dy) in &adjacent[start[i]..start[i + 1]] {
                if !seen[j] {
                    seen[j] = true;
                    unwrapped[j] = (unwrapped[i].0 + dx, unwrapped[i].1 + dy);
                    queue.push(j);
                }
            }
        }
        let mut members = queue.clone();
        members.sort_unstable();
        let (mut w, mut sx, mut sy) = (0.0, 0.0, 0.0);
        for &i in &members {
            let a2 = disks[i].radius * disks[i].radius;
            w += a2;
            sx += a2 * unwrapped[i].0;
            sy += a2 * unwrapped[i].1;
        }
        clusters.push(Cluster {
            radius: cluster_radius(members.iter().map(|&i| disks[i].radius)),
            centre: [wrap(sx / w, lx), wrap(sy / w, ly)],
            members,
        });
    }
    clusters.sort_by(|a, b| {
        b.size()
            .cmp(&a.size())
            .then(a.members[0].cmp(&b.members[0]))
    });
    clusters
}

/// The clusters of the resting grains of `state`, with members indexing
/// `state.grains` (fliers belong to none). Sorted as by [`find_clusters`].
pub fn state_clusters(state: &State, reach: f64) -> Vec<Cluster> {
    let index: Vec<usize> = (0..state.grains.len())
        .filter(|&i| state.grains[i].resting)
        .collect();
    let disks: Vec<PlaneDisk> = index
        .iter()
        .map(|&i| {
            let g = &state.grains[i];
            PlaneDisk {
                x: g.position.x,
                y: g.position.y,
                radius: g.radius,
            }
        })
        .collect();
    let mut clusters = find_clusters(&disks, [state.cell[0], state.cell[1]], reach);
    for c in &mut clusters {
        for m in &mut c.members {
            *m = index[*m];
        }
    }
    clusters
}

/// The summary of `clusters` counting only those of at least `min_cluster`
/// grains.
pub fn summarize(clusters: &[Cluster], min_cluster: usize) -> ClusterSummary {
    let big = || clusters.iter().filter(|c| c.size() >= min_cluster);
    let count = big().count();
    ClusterSummary {
        resting: clusters.iter().map(Cluster::size).sum(),
        clusters: count,
        mean_radius: if count > 0 {
            big().map(|c| c.radius).sum::<f64>() / count as f64
        } else {
            0.0
        },
        largest: big().map(Cluster::size).max().unwrap_or(0),
        in_clusters: big().map(Cluster::size).sum(),
    }
}

/// Grains exchanged between clusters and gas from one state of a run to a
/// later one (the letter's coarsening moves grains from cluster to cluster
/// through the gas); counts over clusters of at least `min_cluster` grains.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ClusterTurnover {
    /// Grains in clusters in the early state.
    pub early_in_clusters: usize,
    /// Of those, in clusters in the late state.
    pub stayed: usize,
    /// Of those, resting outside clusters in the late state.
    pub resting_alone: usize,
    /// Of those, flying in the late state.
    pub left: usize,
    /// Grains in clusters in the late state.
    pub late_in_clusters: usize,
    /// Of those, flying in the early state.
    pub arrived_from_gas: usize,
}

/// The [`ClusterTurnover`] from `early` to `late`, two states of the same
/// grains (grain `k` of one is grain `k` of the other).
pub fn cluster_turnover(
    early: &State,
    late: &State,
    reach: f64,
    min_cluster: usize,
) -> ClusterTurnover {
    let in_clusters = |state: &State| {
        let mut member = vec![false; state.grains.len()];
        for c in state_clusters(state, reach) {
            if c.size() >= min_cluster {
                for &m in &c.members {
                    member[m] = true;
                }
            }
        }
        member
    };
    let (was, is) = (in_clusters(early), in_clusters(late));
    let count = |f: &dyn Fn(usize) -> bool| (0..was.len().min(is.len())).filter(|&k| f(k)).count();
    let rests = |state: &State, k: usize| state.grains[k].resting;
    ClusterTurnover {
        early_in_clusters: count(&|k| was[k]),
        stayed: count(&|k| was[k] && is[k]),
        resting_alone: count(&|k| was[k] && !is[k] && rests(late, k)),
        left: count(&|k| was[k] && !rests(late, k)),
        late_in_clusters: count(&|k| is[k]),
        arrived_from_gas: count(&|k| is[k] && !rests(early, k)),
    }
}
