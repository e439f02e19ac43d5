//! Spatial structures of the event loop: which grains can touch which.
//!
//! Owns the cell grid of the grains' positions ([`cells`]), the neighbour
//! lists with their skin spheres ([`neighbor_list`]) and the grid of the
//! resting grains that screening sums over ([`resting_grid`]). They hold
//! grain indices and positions only; what an event does is not theirs.

pub mod cells;
mod list_store;
pub mod neighbor_list;
pub mod resting_grid;
