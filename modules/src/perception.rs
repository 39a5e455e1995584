//! Perception: what a module makes of the PSD echoes before any decision, as a stage of its own
//! that Avoid uses and any module (MapNavi, a plug-in) can.
//!
//! [`EchoMemory`] keeps the echoes of the last ticks in the robot's frame, moved each tick by
//! the arc the motors report (`SensorFrame::motor_v_cm_s`, `motor_omega_rad_s`), so that an
//! obstacle the rays saw is still there once it lies between them or beside the robot, and fuses
//! the echoes of one spot into their running mean: a PSD's noise is in its range, so echoes that
//! line up along a ray within [`EchoParams::fuse_depth_cm`] are one spot read again. The mean of
//! n echoes is n^½ times steadier than one, and the nearest of many remembered points no longer
//! reads the noise's worst tail.
//!
//! [`HeadingFilter`] does the same for the compass: it fuses each reading with the turn the
//! motors report, weighed by the two noise models ([`HeadingParams`]), so that a module steers
//! by a heading a few times steadier than one tick's compass. Compass and MapNavi use it when a
//! scenario gives the compass's σ (off by default: see [`HeadingParams::DEFAULT`] for why).
//!
//! Pure: no clock (the tick is the frame's), no I/O.

mod heading;

pub use heading::{HeadingFilter, HeadingParams};

use frames::{SensorFrame, Tick};

/// What an [`EchoMemory`] keeps and fuses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EchoParams {
    /// Echoes are remembered this many ticks (0: no memory, the motion is still followed).
    pub memory_ticks: u64,
    /// Only echoes nearer than this are remembered.
    pub memory_range_cm: f64,
    /// The PSD's maximum range: a range at it is no echo.
    pub max_range_cm: f64,
    /// An echo fuses into a remembered point at most this much nearer or farther along its ray.
    pub fuse_depth_cm: f64,
    /// ... and at most this much to either side of the ray (0: no fusion).
    pub fuse_across_cm: f64,
    /// A fused point is the mean of at most this many echoes (the newest weighs at least 1/this).
    pub fuse_max_echoes: usize,
}

/// A motor velocity as the memory reads it: a value that is no number moves nothing.
pub(crate) fn finite_or_zero(value: f64) -> f64 {
    if value.is_finite() { value } else { 0.0 }
}

impl Default for EchoMemory {
    fn default() -> Self {
        Self::new()
    }
}

/// A point in the robot's frame: x ahead, y to the right, cm.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Point {
    /// Ahead, cm.
    pub x: f64,
    /// To the right, cm.
    pub y: f64,
}

impl Point {
    /// The point `range_cm` away along the bearing `angle_rad` (clockwise-positive).
    pub fn at(range_cm: f64, angle_rad: f64) -> Self {
        Self {
            x: range_cm * angle_rad.cos(),
            y: range_cm * angle_rad.sin(),
        }
    }

    /// (along, across): the distance ahead along the unit direction `(cos, sin)` and the
    /// distance to either side of it.
    pub fn relative_to(self, (cos, sin): (f64, f64)) -> (f64, f64) {
        (
            self.x * cos + self.y * sin,
            (self.y * cos - self.x * sin).abs(),
        )
    }
}

/// Remembered echoes at most.
pub const MEMORY_POINTS: usize = 2048;

/// The echoes of the last ticks, in the current robot frame: each tick they are moved by the
/// motion the motors report, so an obstacle that has slipped between two rays is still there.
/// Remembering is not localising: a point is forgotten after [`EchoParams::memory_ticks`].
///
/// Echoes of one spot are fused: a new echo that lies along its ray within
/// [`EchoParams::fuse_depth_cm`] of a remembered point (and within
/// [`EchoParams::fuse_across_cm`] of the ray) moves that point toward it, the point being the
/// running mean of its echoes. A PSD's noise is in its range, so the mean of n echoes of a face
/// the robot approaches or stands before is n^½ times steadier than one echo, and the nearest of
/// many remembered points no longer reads the noise's worst tail: a gap of 40 cm beside a block
/// read with σ = 4 cm echoes reads 40 cm, not 30.
#[derive(Clone, Debug)]
pub struct EchoMemory {
    points: [Point; MEMORY_POINTS],
    seen: [Tick; MEMORY_POINTS],
    /// How many echoes each point is the mean of (at most [`EchoParams::fuse_max_echoes`]).
    echoes: [u16; MEMORY_POINTS],
    count: usize,
    last_tick: Option<Tick>,
}

impl EchoMemory {
    /// An empty memory.
    pub fn new() -> Self {
        Self {
            points: [Point::default(); MEMORY_POINTS],
            seen: [0; MEMORY_POINTS],
            echoes: [0; MEMORY_POINTS],
            count: 0,
            last_tick: None,
        }
    }

    /// Forgets everything (a reset, or time that went backwards).
    pub fn clear(&mut self) {
        self.count = 0;
        self.last_tick = None;
    }

    /// The remembered points, in the robot frame of the last update.
    pub fn points(&self) -> &[Point] {
        &self.points[..self.count]
    }

    /// The remembered points with how many echoes each is the mean of.
    pub fn weighted_points(&self) -> impl Iterator<Item = (&Point, usize)> {
        self.points()
            .iter()
            .zip(self.echoes[..self.count].iter().map(|&n| usize::from(n)))
    }

    /// Moves the remembered points by the motion since the last tick, forgets the old and the
    /// far ones, and fuses this tick's echoes into them (or remembers them as new points). Each
    /// range of an echo fused is replaced by the fused point's distance along its ray, so the
    /// caller reads the filtered range.
    ///
    /// Returns the turn (rad, clockwise-positive) the robot made since the last tick, which
    /// moves anything else held in the robot's frame the same way.
    pub fn update(
        &mut self,
        config: &EchoParams,
        sensors: &SensorFrame,
        ranges: &mut [f64],
    ) -> f64 {
        let tick = sensors.header.tick;
        if self.last_tick.is_some_and(|last| tick <= last) {
            // Time went backwards (a restarted driver): start afresh.
            self.clear();
        }
        let mut turned = 0.0;
        if let Some(last) = self.last_tick {
            let dt = sensors.tick_period().ticks_seconds(tick - last);
            let v = finite_or_zero(sensors.motor_v_cm_s);
            let omega = finite_or_zero(sensors.motor_omega_rad_s);
            let turn = omega * dt;
            turned = turn;
            let half = turn / 2.0;
            let chord = if half.abs() < 1e-6 {
                v * dt
            } else {
                v * dt * half.sin() / half
            };
            let (shift_x, shift_y) = (chord * half.cos(), chord * half.sin());
            let (cos, sin) = (turn.cos(), turn.sin());
            let mut kept = 0;
            for k in 0..self.count {
                let old = self.points[k];
                let (qx, qy) = (old.x - shift_x, old.y - shift_y);
                let moved = Point {
                    x: qx * cos + qy * sin,
                    y: -qx * sin + qy * cos,
                };
                let fresh = tick.saturating_sub(self.seen[k]) < config.memory_ticks;
                if fresh && within(moved, config.memory_range_cm) {
                    self.points[kept] = moved;
                    self.seen[kept] = self.seen[k];
                    self.echoes[kept] = self.echoes[k];
                    kept += 1;
                }
            }
            self.count = kept;
        }
        self.last_tick = Some(tick);
        if config.memory_ticks == 0 {
            // No memory: the motion is still followed (a pass's way turns with the motors),
            // but no echo is kept.
            self.count = 0;
            return turned;
        }
        let grid = sensors.grid();
        let max_range = config.max_range_cm;
        // Only points remembered before this tick take echoes: two rays never fuse into one.
        let remembered = self.count;
        for (i, x) in ranges.iter_mut().enumerate() {
            if *x >= max_range || *x >= config.memory_range_cm {
                continue;
            }
            let angle = grid.angle(i);
            let direction = (angle.cos(), angle.sin());
            if let Some(k) = self.nearest_along(config, remembered, *x, direction) {
                let weight = f64::from(self.echoes[k]);
                let echo = Point::at(*x, angle);
                let point = &mut self.points[k];
                point.x = (point.x * weight + echo.x) / (weight + 1.0);
                point.y = (point.y * weight + echo.y) / (weight + 1.0);
                let (along, _) = point.relative_to(direction);
                *x = along.clamp(0.0, max_range);
                self.seen[k] = tick;
                let cap = config.fuse_max_echoes.clamp(1, usize::from(u16::MAX)) as u16;
                self.echoes[k] = (self.echoes[k] + 1).min(cap);
                continue;
            }
            if self.count == MEMORY_POINTS {
                // Full: the oldest go first.
                self.points.copy_within(1.., 0);
                self.seen.copy_within(1.., 0);
                self.echoes.copy_within(1.., 0);
                self.count -= 1;
            }
            self.points[self.count] = Point::at(*x, angle);
            self.seen[self.count] = tick;
            self.echoes[self.count] = 1;
            self.count += 1;
        }
        turned
    }

    /// The remembered point (among the first `remembered`) that an echo at `range_cm` along the
    /// unit `direction` fuses into: within the fusion gates, the nearest along the ray.
    fn nearest_along(
        &self,
        config: &EchoParams,
        remembered: usize,
        range_cm: f64,
        direction: (f64, f64),
    ) -> Option<usize> {
        if config.fuse_across_cm <= 0.0 {
            return None;
        }
        let mut best = None;
        let mut best_depth = config.fuse_depth_cm;
        for (k, point) in self.points[..remembered].iter().enumerate() {
            let (along, across) = point.relative_to(direction);
            let depth = (along - range_cm).abs();
            if across <= config.fuse_across_cm && depth <= best_depth {
                best = Some(k);
                best_depth = depth;
            }
        }
        best
    }
}

/// Whether `point` lies nearer than `range_cm` to the origin: `point.x.hypot(point.y) <
/// range_cm`, with `hypot` (a library call: 10 % of an in-process `corridor` run's time under
/// `perf` when it was made for every remembered point each tick) only for a point within a
/// relative 1e-12 of the range, where the squared distance could round the other way; the
/// answer is hypot's everywhere.
pub(crate) fn within(point: Point, range_cm: f64) -> bool {
    let squared = point.x * point.x + point.y * point.y;
    let range_sq = range_cm * range_cm;
    if squared < range_sq * (1.0 - 1e-12) {
        true
    } else if squared > range_sq * (1.0 + 1e-12) {
        false
    } else {
        point.x.hypot(point.y) < range_cm
    }
}

impl EchoMemory {
    /// A memory holding `points` (at most [`MEMORY_POINTS`]), each one echo seen at tick 0, for
    /// tests of what reads it.
    #[cfg(test)]
    pub(crate) fn holding(points: &[Point]) -> Self {
        let mut memory = Self::new();
        let count = points.len().min(MEMORY_POINTS);
        memory.points[..count].copy_from_slice(&points[..count]);
        memory.echoes[..count].fill(1);
        memory.count = count;
        memory
    }

    /// The tick of the last update, if there was one since the last [`EchoMemory::clear`].
    pub fn last_tick(&self) -> Option<Tick> {
        self.last_tick
    }
}

#[cfg(test)]
mod tests;
