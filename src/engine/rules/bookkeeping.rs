//! Bookkeeping events, which change no motion: a grain leaving its cell
//! (cells) or perhaps its skin sphere (neighbour lists).
//!
//! Owns the moves in the spatial structures and the re-wrapping of a
//! grain's anchor into the periodic box; the loop then predicts the grain
//! again.

use crate::engine::world::World;

impl World {
    /// Grain `i` leaves its cell through the face `step` (+1 or -1) of
    /// `axis`: it moves to the next cell. Returns true when it wrapped
    /// around the periodic box (its anchor moved by a box length, so
    /// predictions made with the old coordinates are stale).
    pub(in crate::engine) fn cross_cell(&mut self, i: usize, axis: usize, step: i32) -> bool {
        let Some(cells) = self.cells.as_mut() else {
            return false;
        };
        let cell = cells.cell_of(i);
        let (next, shift) = cells.step(cell, axis, step);
        cells.remove(i);
        cells.insert(i, next);
        if shift == 0.0 {
            return false;
        }
        let g = &mut self.grains[i];
        g.flight.r0[axis] += shift;
        g.version = g.version.wrapping_add(1);
        true
    }

    /// Grain `i` may leave its skin sphere: the sphere moves to where it
    /// is, wrapped into the box (which moves its anchor by a box length,
    /// making predictions against it stale), and its list is rebuilt. Its
    /// new neighbours are tested in its new prediction, which tells the
    /// partner it finds.
    pub(in crate::engine) fn leave_skin(&mut self, i: usize) {
        let (mut r, _) = self.raw_state(i, self.now);
        let periodic_z = !self.params.has_plates();
        let mut wrapped = false;
        for axis in 0..3 {
            if axis == 2 && !periodic_z {
                continue;
            }
            let length = self.box_length[axis];
            let shift = if r[axis] < 0.0 {
                length
            } else if r[axis] >= length {
                -length
            } else {
                continue;
            };
            self.grains[i].flight.r0[axis] += shift;
            wrapped = true;
        }
        if wrapped {
            let g = &mut self.grains[i];
            g.version = g.version.wrapping_add(1);
            r = self.raw_state(i, self.now).0;
        }
        let lists = self.lists.as_mut().expect("skin exits come with lists");
        lists.rebuild(i, r, wrapped);
    }
}
