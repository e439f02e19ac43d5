//! The model options that change what an event does, each in one module
//! that owns its state's use and its rule: screening by resting
//! neighbours, the scattered lift-off threshold, dislodging (with
//! cohesion), the rough plate's tangential rebound, the separation floor,
//! image-force zones. An option that is off is `None` in the world (or a
//! zero parameter) and costs one test.
//!
//! Each is a set of methods of [`World`](super::world::World); none
//! schedules or predicts.

mod dislodge;
mod image_zones;
mod plate_rebound;
mod screening;
mod screening_bound;
mod separation_floor;
mod threshold_scatter;

pub(super) use screening_bound::RunningWeights;
