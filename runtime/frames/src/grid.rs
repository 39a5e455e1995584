//! The direction grid Θ: N directions relative to the robot's front, clockwise-positive.
//!
//! θ_i = -π + 2πi/N for i = 0..N-1, so index 0 is straight behind (-π), index N/2 is straight
//! ahead (0), and negative angles are to the left. This is the paper's convention: its worked
//! example turns left at θ ≈ -0.615.

use std::f64::consts::PI;
use std::fmt;

/// The largest grid any frame can carry. Frames are fixed-size: they hold this many slots and a
/// count of how many are in use.
pub const MAX_DIRECTIONS: usize = 64;

/// The paper's robot: 8 PSDs, 45° apart.
pub const DEFAULT_DIRECTIONS: usize = 8;

/// A validated direction grid of `len()` directions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct DirectionGrid {
    count: u8,
}

/// Why a direction count was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GridError {
    /// The count that was asked for.
    pub requested: usize,
}

impl fmt::Display for GridError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} directions is not supported: the grid needs an even count from 4 to {MAX_DIRECTIONS} \
             (so that straight ahead, 0 rad, is a grid direction)",
            self.requested
        )
    }
}

impl std::error::Error for GridError {}

impl DirectionGrid {
    /// A grid of `count` directions. The count must be even (so 0 rad is on the grid) and lie in
    /// 4..=[`MAX_DIRECTIONS`].
    pub const fn new(count: usize) -> Result<Self, GridError> {
        if count < 4 || count > MAX_DIRECTIONS || !count.is_multiple_of(2) {
            return Err(GridError { requested: count });
        }
        Ok(Self { count: count as u8 })
    }

    /// The paper's 8-direction grid.
    pub const fn paper() -> Self {
        Self {
            count: DEFAULT_DIRECTIONS as u8,
        }
    }

    /// Number of directions N.
    #[allow(clippy::len_without_is_empty)] // A grid is never empty.
    pub const fn len(self) -> usize {
        self.count as usize
    }

    /// Angular spacing 2π/N in radians.
    pub fn spacing_rad(self) -> f64 {
        2.0 * PI / self.len() as f64
    }

    /// θ_i in radians, in [-π, π).
    pub fn angle(self, index: usize) -> f64 {
        debug_assert!(index < self.len());
        -PI + self.spacing_rad() * index as f64
    }

    /// All θ_i in grid order.
    pub fn angles(self) -> impl ExactSizeIterator<Item = f64> {
        (0..self.len()).map(move |i| self.angle(i))
    }

    /// Index of straight ahead (θ = 0).
    pub const fn front(self) -> usize {
        self.len() / 2
    }

    /// The grid index nearest to `angle_rad` (any real angle; it is wrapped first).
    pub fn nearest(self, angle_rad: f64) -> usize {
        let wrapped = wrap_angle(angle_rad);
        let position = (wrapped + PI) / self.spacing_rad();
        (position.round() as usize) % self.len()
    }
}

impl Default for DirectionGrid {
    fn default() -> Self {
        Self::paper()
    }
}

/// Wraps an angle into [-π, π). Non-finite input is returned unchanged.
pub fn wrap_angle(angle_rad: f64) -> f64 {
    if !angle_rad.is_finite() || (-PI..PI).contains(&angle_rad) {
        // In-range angles come back bit for bit: wrapping must not perturb them.
        return angle_rad;
    }
    let wrapped = (angle_rad + PI).rem_euclid(2.0 * PI) - PI;
    // rem_euclid can round up to exactly 2π for tiny negative inputs.
    if wrapped >= PI {
        wrapped - 2.0 * PI
    } else {
        wrapped
    }
}

/// Smallest signed difference `to - from`, in [-π, π).
pub fn angle_difference(from_rad: f64, to_rad: f64) -> f64 {
    wrap_angle(to_rad - from_rad)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_grid_matches_the_papers_eight_directions() {
        let grid = DirectionGrid::paper();
        let expected = [
            -PI,
            -3.0 * PI / 4.0,
            -PI / 2.0,
            -PI / 4.0,
            0.0,
            PI / 4.0,
            PI / 2.0,
            3.0 * PI / 4.0,
        ];
        for (got, want) in grid.angles().zip(expected) {
            assert!((got - want).abs() < 1e-12, "{got} != {want}");
        }
        assert_eq!(grid.front(), 4);
    }

    #[test]
    fn grid_refuses_odd_tiny_and_oversized_counts() {
        for bad in [0, 2, 3, 7, 65, 128] {
            assert_eq!(DirectionGrid::new(bad), Err(GridError { requested: bad }));
        }
        for good in [4, 8, 16, 32, 64] {
            assert_eq!(DirectionGrid::new(good).unwrap().len(), good);
        }
    }

    #[test]
    fn nearest_wraps_around_behind_the_robot() {
        let grid = DirectionGrid::paper();
        assert_eq!(grid.nearest(PI), 0);
        assert_eq!(grid.nearest(-PI), 0);
        assert_eq!(grid.nearest(3.0), 0);
        assert_eq!(grid.nearest(0.1), 4);
        assert_eq!(grid.nearest(-0.8), 3);
        assert_eq!(grid.nearest(2.0 * PI + 0.78), 5);
    }

    #[test]
    fn wrap_angle_lands_in_half_open_range() {
        for a in [-10.0, -PI, -0.0, 0.5, PI, 7.0, 1e-17, -1e-17] {
            let w = wrap_angle(a);
            assert!((-PI..PI).contains(&w), "{a} -> {w}");
        }
        assert!((angle_difference(3.0, -3.0) - (2.0 * PI - 6.0)).abs() < 1e-12);
        assert_eq!(wrap_angle(0.2).to_bits(), 0.2f64.to_bits());
    }
}
