//! The reference calendar: the `priority-queue` crate.

use super::{EventCalendar, EventTime};
use priority_queue::PriorityQueue;
use std::cmp::Reverse;

/// A calendar on `priority_queue::PriorityQueue`, kept as the reference
/// against which faster calendars are tested.
#[derive(Debug, Clone)]
pub struct ReferenceCalendar {
    queue: PriorityQueue<usize, Reverse<(EventTime, usize)>>,
}

impl EventCalendar for ReferenceCalendar {
    fn with_grains(n: usize) -> Self {
        ReferenceCalendar {
            queue: PriorityQueue::with_capacity(n),
        }
    }

    fn schedule(&mut self, grain: usize, time: EventTime) {
        self.queue.push(grain, Reverse((time, grain)));
    }

    fn cancel(&mut self, grain: usize) {
        self.queue.remove(&grain);
    }

    fn peek(&self) -> Option<(usize, EventTime)> {
        self.queue.peek().map(|(&g, &Reverse((t, _)))| (g, t))
    }

    fn time_of(&self, grain: usize) -> Option<EventTime> {
        self.queue.get_priority(&grain).map(|&Reverse((t, _))| t)
    }
}
