//! What Avoid perceives at one tick: the PSD ranges (sanitised), the echoes and shadow points
//! they leave, and the echo memory's remembered points; and what is measured on them: the room
//! on either side of the heading, and each direction's path and travel distances (see the
//! module's doc for what those are).
//!
//! Kept apart because it only measures and decides nothing: the states, the passing of an
//! obstacle and the PF/TF all read these measures (the state only chooses the lookahead, a pass
//! the axis the room is measured across). [`Readings::path_and_travel`] is the module's hot loop.

use super::{ANGLE_EPSILON, Avoid, AvoidConfig};
use crate::ModuleInput;
use crate::perception::{EchoMemory, Point, finite_or_zero};
use frames::{DirectionGrid, MAX_DIRECTIONS, angle_difference};

/// Echoes and shadow points: at most one echo and two shadow points per direction.
pub(super) const MAX_POINTS: usize = 3 * MAX_DIRECTIONS;

/// What Avoid derives from one tick's PSD ranges.
pub(super) struct Readings {
    /// The turn the motors made since the last tick, rad, and the time since it, s.
    pub(super) turned_rad: f64,
    pub(super) dt_s: f64,
    /// The motor velocities of the last step.
    pub(super) motor_v_cm_s: f64,
    pub(super) motor_omega_rad_s: f64,
    pub(super) grid: DirectionGrid,
    /// Sanitised ranges in cm: NaN and negatives read 0, large values the PSD maximum.
    ranges: [f64; MAX_DIRECTIONS],
    /// This tick's echoes, then its shadow points.
    points: [Point; MAX_POINTS],
    point_count: usize,
    /// How many of `points` are echoes.
    echo_count: usize,
}

/// The room on either side of the robot's heading, beside it and a little ahead.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Room {
    /// The smallest distance to a point on the left, cm.
    pub(super) left_cm: f64,
    /// The smallest distance to a point on the right, cm.
    pub(super) right_cm: f64,
}

impl Room {
    /// Whether walls stand nearer than `side_cm` on both sides.
    pub(super) fn between_walls(&self, side_cm: f64) -> bool {
        self.left_cm < side_cm && self.right_cm < side_cm
    }
}

impl Readings {
    pub(super) fn new(
        config: &AvoidConfig,
        input: &ModuleInput<'_>,
        memory: &mut EchoMemory,
    ) -> Self {
        let grid = input.sensors.grid();
        let n = grid.len();
        let max_range = config.max_range();
        let mut ranges = [0.0; MAX_DIRECTIONS];
        for (slot, &x) in ranges.iter_mut().zip(input.sensors.ranges()) {
            *slot = if x.is_nan() {
                0.0
            } else {
                x.clamp(0.0, max_range)
            };
        }
        let dt_s = memory.last_tick().map_or(0.0, |last| {
            (input.sensors.tick_period())
                .ticks_seconds(input.sensors.header.tick.saturating_sub(last))
        });
        let turned_rad = memory.update(&config.echo_params(), input.sensors, &mut ranges[..n]);
        let mut readings = Self {
            turned_rad,
            dt_s,
            motor_v_cm_s: finite_or_zero(input.sensors.motor_v_cm_s),
            motor_omega_rad_s: finite_or_zero(input.sensors.motor_omega_rad_s),
            grid,
            ranges,
            points: [Point::default(); MAX_POINTS],
            point_count: 0,
            echo_count: 0,
        };
        let is_echo = |x: f64| x < max_range;
        let spacing = grid.spacing_rad();
        for (i, &x) in ranges[..n].iter().enumerate() {
            if is_echo(x) {
                readings.push(Point::at(x, grid.angle(i)));
            }
        }
        readings.echo_count = readings.point_count;
        for i in 0..n {
            let x = ranges[i];
            if !is_echo(x) {
                continue;
            }
            let angle = grid.angle(i);
            for (neighbour, sign) in [((i + n - 1) % n, -1.0), ((i + 1) % n, 1.0)] {
                let other = ranges[neighbour];
                if !is_echo(other) || other > x + config.shadow_jump_cm {
                    let shadow = angle + sign * spacing * config.shadow_fraction;
                    readings.push(Point::at(x, shadow));
                }
            }
        }
        readings
    }

    /// The room on either side of the heading: the nearest point to the left and to the right
    /// among those beside the robot (within its radius behind the centre) and up to
    /// `window_cm` ahead.
    pub(super) fn room(
        &self,
        memory: &EchoMemory,
        axis_rad: f64,
        radius_cm: f64,
        window_cm: f64,
        max_range: f64,
    ) -> Room {
        let mut room = Room {
            left_cm: max_range,
            right_cm: max_range,
        };
        let (cos, sin) = (axis_rad.cos(), axis_rad.sin());
        for point in self.all_points(memory) {
            let along = point.x * cos + point.y * sin;
            let across = point.y * cos - point.x * sin;
            if along < -radius_cm || along > window_cm {
                continue;
            }
            if across < 0.0 {
                room.left_cm = room.left_cm.min(-across);
            } else {
                room.right_cm = room.right_cm.min(across);
            }
        }
        room
    }

    /// Whether this tick's ray nearest `point`'s bearing (within half a spacing) reached past it.
    pub(super) fn sees_through(&self, point: Point) -> bool {
        let distance = point.x.hypot(point.y);
        let bearing = point.y.atan2(point.x);
        let i = self.grid.nearest(bearing);
        angle_difference(self.grid.angle(i), bearing).abs()
            <= self.grid.spacing_rad() / 2.0 + ANGLE_EPSILON
            && self.ranges[i] > distance
    }

    /// The echoes only: this tick's and the remembered ones (no guessed shadow points).
    pub(super) fn echoes<'a>(&'a self, memory: &'a EchoMemory) -> impl Iterator<Item = &'a Point> {
        self.points[..self.echo_count].iter().chain(memory.points())
    }

    /// [`Readings::echoes`], each with how many echoes it stands for: 1 for this tick's, the
    /// fused count for a remembered one. A blockage is recognised by its echoes, and a face the
    /// robot has seen for many ticks is one fused point of many echoes.
    pub(super) fn weighted_echoes<'a>(
        &'a self,
        memory: &'a EchoMemory,
    ) -> impl Iterator<Item = (&'a Point, usize)> {
        self.points[..self.echo_count]
            .iter()
            .map(|point| (point, 1))
            .chain(memory.weighted_points())
    }

    /// The points to keep clear of: this tick's echoes and shadow points, and the remembered
    /// echoes.
    fn all_points<'a>(&'a self, memory: &'a EchoMemory) -> impl Iterator<Item = &'a Point> {
        self.points().iter().chain(memory.points())
    }

    fn push(&mut self, point: Point) {
        if self.point_count < MAX_POINTS {
            self.points[self.point_count] = point;
            self.point_count += 1;
        }
    }

    fn points(&self) -> &[Point] {
        &self.points[..self.point_count]
    }

    fn direction(&self, i: usize) -> (f64, f64) {
        let angle = self.grid.angle(i);
        (angle.cos(), angle.sin())
    }

    /// The smallest distance from a point to the path from the centre to `lookahead_cm` along
    /// θ_i (points behind the start do not count); `max_range` when none is near.
    #[cfg(test)]
    pub(super) fn path_distance(
        &self,
        memory: &EchoMemory,
        i: usize,
        lookahead_cm: f64,
        max_range: f64,
    ) -> f64 {
        let direction = self.direction(i);
        let mut nearest = max_range;
        for point in self.all_points(memory) {
            let (along, across) = point.relative_to(direction);
            if along < -ANGLE_EPSILON {
                continue;
            }
            if along <= lookahead_cm {
                nearest = nearest.min(across);
            }
        }
        nearest
    }

    /// [`Readings::path_distance`] and [`Readings::travel_distance`] (kept as the reference, for
    /// the tests) of every direction of the grid at once, into `path` and `travel` (which hold `max_range` on entry): the same
    /// arithmetic for each point and direction, but each point is loaded once for every direction
    /// instead of once per direction and measure, and the inner loop over directions has no
    /// branch, so the compiler vectorises it. The minima do not depend on the order of the points.
    /// This is the module's hot loop (up to 2,048 remembered points by 16-32 directions a tick).
    pub(super) fn path_and_travel(
        &self,
        memory: &EchoMemory,
        lookahead_cm: f64,
        radius_cm: f64,
        path: &mut [f64; MAX_DIRECTIONS],
        travel: &mut [f64; MAX_DIRECTIONS],
    ) {
        let n = self.grid.len();
        let (mut cos, mut sin) = ([0.0; MAX_DIRECTIONS], [0.0; MAX_DIRECTIONS]);
        for i in 0..n {
            (cos[i], sin[i]) = self.direction(i);
        }
        let radius_sq = radius_cm * radius_cm;
        let (cos, sin) = (&cos[..n], &sin[..n]);
        let (path, travel) = (&mut path[..n], &mut travel[..n]);
        for points in [self.points(), memory.points()] {
            for point in points {
                for i in 0..n {
                    let (along, across) = point.relative_to((cos[i], sin[i]));
                    // As in `path_distance`: not behind the start, within the lookahead (a NaN
                    // `along` fails the second test there, both here).
                    let on_path = along >= -ANGLE_EPSILON && along <= lookahead_cm;
                    path[i] = if on_path {
                        path[i].min(across)
                    } else {
                        path[i]
                    };
                    // As in `travel_toward`. The square root is taken for every direction: a
                    // branch to skip it for the few that have the point in the way measured
                    // slower than the vectorised loop.
                    let in_way = !(along <= 0.0 || across >= radius_cm);
                    let contact = (along - (radius_sq - across * across).sqrt()).max(0.0);
                    travel[i] = if in_way {
                        travel[i].min(contact)
                    } else {
                        travel[i]
                    };
                }
            }
        }
    }

    /// How far the centre can travel along θ_i before a disc of `radius_cm` touches a point;
    /// `max_range` when nothing is in the way.
    #[cfg(test)]
    pub(super) fn travel_distance(
        &self,
        memory: &EchoMemory,
        i: usize,
        radius_cm: f64,
        max_range: f64,
    ) -> f64 {
        self.travel_toward(memory, self.direction(i), radius_cm, max_range)
    }

    /// [`Readings::travel_distance`] toward any unit direction `(cos, sin)`.
    #[cfg(test)]
    fn travel_toward(
        &self,
        memory: &EchoMemory,
        direction: (f64, f64),
        radius_cm: f64,
        max_range: f64,
    ) -> f64 {
        let mut travel = max_range;
        for point in self.all_points(memory) {
            let (along, across) = point.relative_to(direction);
            if along <= 0.0 || across >= radius_cm {
                continue;
            }
            let contact = along - (radius_cm * radius_cm - across * across).sqrt();
            travel = travel.min(contact.max(0.0));
        }
        travel
    }
}

/// Per-direction distances of one tick.
pub(super) struct Distances {
    /// The PSD range toward each direction (sanitised).
    pub(super) range: [f64; MAX_DIRECTIONS],
    /// The room on either side of the heading.
    pub(super) room: Room,
    /// Path distance over the lookahead of the current state.
    pub(super) path: [f64; MAX_DIRECTIONS],
    /// Travel distance of the body.
    pub(super) travel: [f64; MAX_DIRECTIONS],
}

impl Avoid {
    pub(super) fn distances(&self, readings: &Readings, lookahead_cm: f64) -> Distances {
        let c = &self.config;
        let max_range = c.max_range();
        let radius = c.robot_radius_cm + c.travel_margin_cm;
        let mut distances = Distances {
            room: readings.room(
                &self.memory,
                self.axis_rad(),
                c.robot_radius_cm,
                c.narrow_window_cm,
                max_range,
            ),
            range: readings.ranges,
            path: [max_range; MAX_DIRECTIONS],
            travel: [max_range; MAX_DIRECTIONS],
        };
        readings.path_and_travel(
            &self.memory,
            lookahead_cm,
            radius,
            &mut distances.path,
            &mut distances.travel,
        );
        distances
    }
}
