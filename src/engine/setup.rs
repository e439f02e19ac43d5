//! Building the world of a run from its parameters and initial grains:
//! the grain records, the choice between cells and neighbour lists, the
//! resting grid, the image-force zones, the threshold scatter and the
//! random stream.
//!
//! Owns these choices, made once; nothing is predicted here.

use super::world::{lookahead, World};
use crate::engine::grain::{Grain, Phase};
use crate::engine::options::RunningWeights;
use crate::engine::spatial::cells::CellGrid;
use crate::engine::spatial::neighbor_list::{skin_factor, NeighborLists};
use crate::engine::spatial::resting_grid::RestingGrid;
use crate::model::charge::ScreeningKernel;
use crate::model::image_zones::ImageZones;
use crate::model::params::Parameters;
use crate::model::scatter::ThresholdScatter;
use crate::model::trajectory::Flight;
use crate::scene::GrainInit;
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::PI;

/// The largest radius ratio for which neighbour lists are used: a small
/// grain among large ones would list too many.
const LISTED_RADIUS_RATIO: f64 = 1.25;

/// Whether pairs are found by neighbour lists rather than by cells: in a
/// box periodic on all sides (between plates grains rest and gather on
/// the bottom plate; there the cells are kept) of grains of nearly one
/// size.
fn use_neighbor_lists(params: &Parameters, grains: &[Grain]) -> bool {
    let (small, large) = grains.iter().fold((f64::INFINITY, 0.0f64), |(s, l), g| {
        (s.min(g.radius), l.max(g.radius))
    });
    grains.len() > 1 && !params.has_plates() && large <= LISTED_RADIUS_RATIO * small
}

/// The dynamics' random stream: the seed's generator jumped 2^128 steps
/// ahead, so it never overlaps the placement stream of the same seed.
fn dynamics_rng(seed: u64) -> Xoshiro256PlusPlus {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    rng.jump();
    rng
}

impl World {
    /// The world at `t = 0`: grains from `init`, their spatial structures
    /// and the options' state, each resting grain's neighbour count and
    /// threshold offset.
    pub(super) fn new(params: Parameters, init: &[GrainInit]) -> World {
        let n = init.len();
        let drive = params.drive();
        let field = params.field;
        let mut grains = grain_records(&params, init);
        let box_length = Vector3::new(params.size[0], params.size[1], params.gap);
        let lists = use_neighbor_lists(&params, &grains)
            .then(|| neighbor_lists(&params, &grains, box_length));
        let cells = (n > 1 && lists.is_none()).then(|| cell_grid(&params, &grains, box_length));
        let lookahead = lookahead(&field);
        let next_change = params
            .schedule
            .changes
            .first()
            .map_or(f64::INFINITY, |c| c.start);
        let resting = resting_grid(&params, &grains);
        let image_zones = params.image_force.clone().map(|law| {
            let at = grains.iter().map(|g| (g.radius, g.flight.r0.z));
            ImageZones::new(law, at, params.gap)
        });
        if let Some(zones) = &image_zones {
            for (i, g) in grains.iter_mut().enumerate() {
                g.flight.electric *= zones.factor(i);
            }
        }
        let scatter = (params.threshold_scatter > 0.0 && resting.is_some())
            .then(|| ThresholdScatter::new(params.threshold_scatter, n, &field));
        let running_weights = match (&resting, params.charging.screening) {
            (Some(_), Some(s))
                if params.screening_bound && matches!(s.kernel, ScreeningKernel::Dipole { .. }) =>
            {
                Some(RunningWeights::new(n))
            }
            _ => None,
        };
        let mut world = World {
            resting,
            running_weights,
            image_zones,
            scatter,
            rng: dynamics_rng(params.seed),
            params,
            drive,
            grains,
            cells,
            lists,
            now: 0.0,
            lookahead,
            next_change,
            change_index: 0,
            box_length,
        };
        for i in 0..n {
            if !world.grains[i].is_flying() {
                world.grains[i].resting_neighbors = world.count_resting_neighbors(i);
            }
        }
        world.start_running_weights();
        world.draw_threshold_offsets();
        world
    }
}

/// The grain records of `init` at `t = 0`: a grain between plates at rest
/// on the bottom plate rests, every other one flies with its charge in
/// the field of `t = 0`.
fn grain_records(params: &Parameters, init: &[GrainInit]) -> Vec<Grain> {
    let field = params.field;
    let (sin0, cos0) = field.sin_cos_at(0.0);
    let mut grains = Vec::with_capacity(init.len());
    for g in init {
        let mass = 4.0 / 3.0 * PI * g.radius.powi(3) * g.density;
        let resting =
            params.has_plates() && g.velocity == Vector3::zeros() && g.position.z == g.radius;
        let charge = g.charge.unwrap_or(0.0);
        let flight = if resting {
            Flight::at_rest(0.0, g.position)
        } else {
            Flight {
                t0: 0.0,
                r0: g.position,
                v0: g.velocity,
                electric: charge * field.amplitude / mass,
                sin0,
                cos0,
            }
        };
        grains.push(Grain {
            radius: g.radius,
            mass,
            charge,
            phase: if resting {
                Phase::Resting
            } else {
                Phase::Flying
            },
            flight,
            last_collision: f64::NEG_INFINITY,
            version: 0,
            resting_neighbors: 0,
        });
    }
    grains
}

/// The largest radius among `grains`, m.
fn max_radius(grains: &[Grain]) -> f64 {
    grains.iter().map(|g| g.radius).fold(0.0, f64::max)
}

/// The neighbour lists of `grains` in a box of `box_length`, with the
/// skin measured for their packing fraction.
fn neighbor_lists(
    params: &Parameters,
    grains: &[Grain],
    box_length: Vector3<f64>,
) -> NeighborLists {
    let max_radius = max_radius(grains);
    let centres: Vec<_> = grains.iter().map(|g| g.flight.r0).collect();
    let volume = box_length.x * box_length.y * box_length.z;
    let filled: f64 = grains
        .iter()
        .map(|g| 4.0 / 3.0 * PI * g.radius.powi(3))
        .sum();
    let skin = skin_factor(filled / volume) * 2.0 * max_radius;
    NeighborLists::new(
        box_length,
        !params.has_plates(),
        skin,
        2.0 * max_radius,
        &centres,
    )
}

/// The cell grid of `grains` in a box of `box_length`: about one grain
/// per cell. Between plates grains gather on the bottom plate, so the
/// planar spacing counts there.
fn cell_grid(params: &Parameters, grains: &[Grain], box_length: Vector3<f64>) -> CellGrid {
    let n = grains.len();
    let volume = box_length.x * box_length.y * box_length.z;
    let mut spacing = (volume / n as f64).cbrt();
    if params.has_plates() {
        spacing = spacing.min((box_length.x * box_length.y / n as f64).sqrt());
    }
    let mut grid = CellGrid::new(
        box_length,
        !params.has_plates(),
        2.0 * max_radius(grains),
        spacing,
        n,
    );
    for (i, g) in grains.iter().enumerate() {
        let cell = grid.cell_at(&g.flight.r0);
        grid.insert(i, cell);
    }
    grid
}

/// The grid of the resting grains, when screening is on between plates.
fn resting_grid(params: &Parameters, grains: &[Grain]) -> Option<RestingGrid> {
    match params.charging.screening {
        Some(s) if params.has_plates() => {
            let reach = s.search_reach();
            let mut grid = RestingGrid::new(params.size, max_radius(grains), reach, grains.len());
            for (i, g) in grains.iter().enumerate() {
                if !g.is_flying() {
                    grid.insert(i, &g.flight.r0);
                }
            }
            Some(grid)
        }
        _ => None,
    }
}
