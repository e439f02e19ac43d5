//! The rules: what each kind of event does to the grains (DynamO's
//! interactions, locals and globals). One file per event kind:
//!
//! - `liftoff.rs`: a resting grain leaves the bottom plate;
//! - `plate_contact.rs`: a flier touches the bottom or the top plate
//!   (charge exchange, rebound or settling);
//! - `collision.rs`: two grains collide (restitution, the `tc` model,
//!   charge exchange, dislodging a resting partner);
//! - `field_change.rs`: the field schedule's changes and the zeros of the
//!   field (system events);
//! - `bookkeeping.rs`: cell exits and skin exits, which change no motion.
//!
//! Each rule is a method of [`World`](super::world::World): it changes
//! the world and returns what the loop needs to report and re-predict
//! (the record's numbers, the grains whose futures changed). A rule never
//! schedules, never predicts and never writes output.

mod bookkeeping;
mod collision;
mod field_change;
mod liftoff;
mod plate_contact;

pub(in crate::engine) use collision::Collision;
pub(in crate::engine) use liftoff::LiftOff;
pub(in crate::engine) use plate_contact::PlateContact;
