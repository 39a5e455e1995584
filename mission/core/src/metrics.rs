//! Ground-truth metrics of a run, computed from the simulator's true poses: the trajectory hash
//! and wrong-corridor entries. The robot never sees these; they are for judging it.

use frames::LandmarkId;
use map::drawing::Corridor;
use nalgebra::Point2;

pub use frames::TrajectoryHash;

/// Counts entries into corridors that are not the current leg of the path.
///
/// A corridor counts as entered once the robot is inside its rectangle farther than one
/// corridor width from either end, i.e. past the junction square, so standing at a junction or
/// turning in it does not count. Each change into a corridor off the current leg is one entry.
#[derive(Clone, Debug)]
pub struct CorridorTracker {
    corridors: Vec<Corridor>,
    inset_cm: f64,
    current: Option<usize>,
    wrong_entries: u32,
}

impl CorridorTracker {
    /// A tracker over `corridors` of the given width (cm).
    pub fn new(corridors: Vec<Corridor>, corridor_width_cm: f64) -> Self {
        Self {
            corridors,
            inset_cm: corridor_width_cm,
            current: None,
            wrong_entries: 0,
        }
    }

    /// Updates with the robot's true position while it travels the leg `from → to`.
    pub fn update(&mut self, position: Point2<f64>, leg: (LandmarkId, LandmarkId)) {
        let inside = self
            .corridors
            .iter()
            .position(|c| inside_past_ends(c, position, self.inset_cm));
        if inside != self.current {
            self.current = inside;
            if let Some(index) = inside {
                let c = &self.corridors[index];
                let on_leg = (c.from, c.to) == leg || (c.to, c.from) == leg;
                if !on_leg {
                    self.wrong_entries += 1;
                }
            }
        }
    }

    /// Entries into corridors off the current leg so far.
    pub fn wrong_entries(&self) -> u32 {
        self.wrong_entries
    }
}

fn inside_past_ends(corridor: &Corridor, p: Point2<f64>, inset: f64) -> bool {
    let (min, max) = (corridor.min, corridor.max);
    let horizontal = max.x - min.x >= max.y - min.y;
    let (inset_x, inset_y) = if horizontal {
        (inset, 0.0)
    } else {
        (0.0, inset)
    };
    p.x > min.x + inset_x && p.x < max.x - inset_x && p.y > min.y + inset_y && p.y < max.y - inset_y
}
