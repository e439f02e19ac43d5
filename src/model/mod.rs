//! The physics: what a scene means, independent of how events are found.
//!
//! Owns the applied field and its schedule, the physical constants, the
//! contact-charging and lift-off law with its screening, the closed-form
//! flight, the options that change a rule (cohesion, threshold scatter,
//! image-force zones), the one parameters struct of a run, and the kinds of
//! event a run reports. Nothing here knows of the calendar, the cells or
//! the event loop (`crate::engine`).

pub mod charge;
pub mod cohesion;
pub mod constants;
pub mod drag;
pub mod events;
pub mod field;
pub mod image_zones;
pub mod params;
pub mod scatter;
pub mod schedule;
pub mod trajectory;
