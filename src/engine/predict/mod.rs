//! Event prediction: when will each kind of event next happen?
//!
//! Each function answers one question about one grain or one pair from
//! their trajectories, as a small struct with a status. Prediction never
//! changes state; the engine decides what to do with the answers. Names
//! follow `time_of_impact_[shape]_[shape]`.

mod cell;
mod pair;
mod pair_lanes;
mod plate;
mod zone;

pub use cell::{
    time_of_exit_grain_cell, time_of_exit_grain_sphere, time_of_exit_grain_sphere_straight,
    CellExit,
};
pub use pair::{
    contact_status_grain_grain, parting_acceleration, time_of_impact_grain_grain,
    time_of_impact_grain_grain_drifting, time_of_impact_grain_grain_linear, touch_gap,
    ContactStatus, PairImpact, PairStatus, RelativeMotion,
};
pub use pair_lanes::{time_of_impact_grain_grain_linear_x2, PairImpactsX2};
pub use plate::{time_of_impact_grain_plates, PlateHit, PlateStatus};
pub use zone::{time_of_exit_grain_zone, ZoneExit, ZoneExitStatus};
