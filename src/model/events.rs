//! The event stream: what happened, to whom, and the trait output sinks
//! implement (rapier's event handler).
//!
//! Owns the record of one event as the user sees it. Internal bookkeeping
//! (cell exits, rechecks, stale predictions) never appears here.

use nalgebra::Vector3;

/// The kinds of event in the stream (docs/model.md, "Events").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum EventKind {
    /// A resting grain leaves the bottom plate.
    Liftoff,
    /// A flier hits the bottom plate and rebounds.
    Bottom,
    /// A flier hits the bottom plate and comes to rest.
    Settle,
    /// A flier hits the top plate.
    Top,
    /// Two grains collide (one record per grain).
    Collision,
}

impl EventKind {
    /// Every kind, in the order summaries list them.
    pub const ALL: [EventKind; 5] = [
        EventKind::Liftoff,
        EventKind::Bottom,
        EventKind::Settle,
        EventKind::Top,
        EventKind::Collision,
    ];

    /// The name used in the CSV `kind` column.
    pub fn name(self) -> &'static str {
        match self {
            EventKind::Liftoff => "liftoff",
            EventKind::Bottom => "bottom",
            EventKind::Settle => "settle",
            EventKind::Top => "top",
            EventKind::Collision => "collision",
        }
    }

    /// Index into per-kind tables.
    pub fn index(self) -> usize {
        self as usize
    }
}

/// One row of the event stream: grain `grain` just after the event.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EventRecord {
    /// Simulated time, s.
    pub time: f64,
    /// What happened.
    pub kind: EventKind,
    /// The grain.
    pub grain: usize,
    /// The partner of a collision.
    pub partner: Option<usize>,
    /// Position just after, m (x, y wrapped into the box).
    pub position: Vector3<f64>,
    /// Velocity just after, m/s.
    pub velocity: Vector3<f64>,
    /// Charge just after, C.
    pub charge: f64,
    /// Normal approach speed just before, m/s (0 for lift-off).
    pub normal_speed: f64,
    /// Normal momentum the grain received, N s (along +z at the bottom
    /// plate, -z at the top one, along the line of centres in a collision).
    pub impulse: f64,
    /// Charge the grain delivered to the electrode it touched, C
    /// (`q_before - q_after`; 0 for collisions).
    pub charge_delivered: f64,
    /// Mass of the grain, kg.
    pub mass: f64,
    /// Contact distance of a collision, m (0 otherwise).
    pub contact_distance: f64,
}

/// Anything that consumes the event stream: CSV writers, statistics,
/// analysis.
pub trait EventHandler {
    /// Called once per record, in time order.
    fn on_event(&mut self, event: &EventRecord) -> crate::error::Result<()>;

    /// False when the handler ignores every record, so that the engine
    /// need not build them (the event itself happens all the same). The
    /// answer may not change during a run: the engine may ask once for
    /// many events.
    #[inline]
    fn wants_records(&self) -> bool {
        true
    }
}

/// A handler that ignores everything (benchmarks).
#[derive(Debug, Default, Clone, Copy)]
pub struct NoOutput;

impl EventHandler for NoOutput {
    fn on_event(&mut self, _event: &EventRecord) -> crate::error::Result<()> {
        Ok(())
    }

    #[inline]
    fn wants_records(&self) -> bool {
        false
    }
}

/// Several handlers fed in turn.
impl<A: EventHandler, B: EventHandler> EventHandler for (A, B) {
    fn on_event(&mut self, event: &EventRecord) -> crate::error::Result<()> {
        self.0.on_event(event)?;
        self.1.on_event(event)
    }

    fn wants_records(&self) -> bool {
        self.0.wants_records() || self.1.wants_records()
    }
}

impl<H: EventHandler + ?Sized> EventHandler for &mut H {
    fn on_event(&mut self, event: &EventRecord) -> crate::error::Result<()> {
        (**self).on_event(event)
    }

    fn wants_records(&self) -> bool {
        (**self).wants_records()
    }
}
