//! A uniform-grid spatial index over the walls, so that ray casts, collision checks and clearance
//! queries touch only the walls near the robot.
//!
//! The world's bounding box is cut into square cells (100 cm by default); each cell lists, in
//! ascending wall order, every wall whose segment passes through it (the cell slightly enlarged,
//! so that a point on a cell border is in both cells). A ray walks the cells it crosses in order
//! (Amanatides–Woo) and stops as soon as the nearest hit so far lies within the cells already
//! visited. Outside the bounding box there are no walls, so queries there are cheap and exact.
//!
//! The index is built once and never changes; queries are deterministic (no hashing, fixed
//! visiting order).

use crate::geometry::{
    point_segment_distance, ray_segment_distance, segment_meets_box, segment_segment_distance,
};
use crate::world::Wall;
use nalgebra::{Point2, Vector2};

/// The default cell side, in cm: about a corridor's width.
pub const DEFAULT_CELL_CM: f64 = 100.0;

/// More cells than this and the cell side grows, so a huge sparse world cannot exhaust memory.
const MAX_CELLS: usize = 1 << 20;

/// Each cell is enlarged by this fraction of its side when walls are assigned to it.
const CELL_PADDING: f64 = 1e-6;

/// Walls bucketed by grid cell.
#[derive(Clone, Debug)]
pub struct WallIndex {
    walls: Vec<Wall>,
    origin: Point2<f64>,
    cell_cm: f64,
    columns: usize,
    rows: usize,
    /// `cell_starts[c]..cell_starts[c + 1]` is cell c's range in `entries`; cell c = row · columns
    /// + column.
    cell_starts: Vec<u32>,
    /// Wall indices, grouped by cell.
    entries: Vec<u32>,
}

impl WallIndex {
    /// Indexes `walls` with square cells of `cell_cm` (made larger if the world would need more
    /// than about a million cells). Every coordinate must be finite.
    pub fn new(walls: &[Wall], cell_cm: f64) -> Self {
        let mut index = Self {
            walls: walls.to_vec(),
            origin: Point2::origin(),
            cell_cm: if cell_cm > 0.0 && cell_cm.is_finite() {
                cell_cm
            } else {
                DEFAULT_CELL_CM
            },
            columns: 0,
            rows: 0,
            cell_starts: vec![0],
            entries: Vec::new(),
        };
        if walls.is_empty() {
            return index;
        }
        let mut low = Point2::new(f64::INFINITY, f64::INFINITY);
        let mut high = Point2::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
        for wall in walls {
            for end in [wall.a, wall.b] {
                low = low.inf(&end);
                high = high.sup(&end);
            }
        }
        let extent = high - low;
        // Saturating: a world of huge (finite) extent must grow the cell, not overflow the count.
        let cells_for = |cell: f64| {
            let columns = ((extent.x / cell).floor() as usize).saturating_add(1);
            let rows = ((extent.y / cell).floor() as usize).saturating_add(1);
            (columns, rows)
        };
        while {
            let (columns, rows) = cells_for(index.cell_cm);
            columns.saturating_mul(rows) > MAX_CELLS
        } {
            index.cell_cm *= 2.0;
        }
        (index.columns, index.rows) = cells_for(index.cell_cm);
        index.origin = low;

        // Count, then fill (compressed rows): cell lists in ascending wall order.
        let cell_count = index.columns * index.rows;
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); cell_count];
        let pad = index.cell_cm * CELL_PADDING;
        for (number, wall) in walls.iter().enumerate() {
            let (c0, c1) =
                index.column_span(wall.a.x.min(wall.b.x) - pad, wall.a.x.max(wall.b.x) + pad);
            let (r0, r1) =
                index.row_span(wall.a.y.min(wall.b.y) - pad, wall.a.y.max(wall.b.y) + pad);
            for row in r0..=r1 {
                for column in c0..=c1 {
                    let low = index.cell_low(column, row) - Vector2::new(pad, pad);
                    let high = low + Vector2::repeat(index.cell_cm + 2.0 * pad);
                    if segment_meets_box(wall.a, wall.b, low, high) {
                        lists[row * index.columns + column].push(number as u32);
                    }
                }
            }
        }
        index.cell_starts = Vec::with_capacity(cell_count + 1);
        index.cell_starts.push(0);
        for list in &lists {
            index.entries.extend_from_slice(list);
            index.cell_starts.push(index.entries.len() as u32);
        }
        index
    }

    /// The walls indexed, in their original order.
    pub fn walls(&self) -> &[Wall] {
        &self.walls
    }

    /// The cell side in cm actually used.
    pub fn cell_cm(&self) -> f64 {
        self.cell_cm
    }

    /// Distance from `origin` along the unit vector `direction` to the nearest wall, if one lies
    /// within `max_distance` cm.
    pub fn cast_ray(
        &self,
        origin: Point2<f64>,
        direction: Vector2<f64>,
        max_distance: f64,
    ) -> Option<f64> {
        if self.walls.is_empty() || max_distance.is_nan() || max_distance < 0.0 {
            return None;
        }
        // Clip [0, max_distance] to the grid's box.
        let (mut enter, mut leave) = (0.0_f64, max_distance);
        let low = self.origin;
        let high = self.cell_low(self.columns, self.rows);
        for axis in 0..2 {
            let (p, d) = (origin[axis], direction[axis]);
            if d == 0.0 {
                if p < low[axis] || p > high[axis] {
                    return None;
                }
            } else {
                let t1 = (low[axis] - p) / d;
                let t2 = (high[axis] - p) / d;
                enter = enter.max(t1.min(t2));
                leave = leave.min(t1.max(t2));
            }
        }
        if enter > leave {
            return None;
        }
        let start = origin + direction * enter;
        let mut column = self.column_of(start.x);
        let mut row = self.row_of(start.y);
        let (column_step, mut next_column_t, column_delta) =
            self.axis_walk(origin.x, direction.x, column, self.origin.x);
        let (row_step, mut next_row_t, row_delta) =
            self.axis_walk(origin.y, direction.y, row, self.origin.y);

        let mut best = f64::INFINITY;
        loop {
            for &number in self.cell(column, row) {
                let wall = &self.walls[number as usize];
                if let Some(t) =
                    ray_segment_distance(origin, direction, max_distance, wall.a, wall.b)
                {
                    best = best.min(t);
                }
            }
            let exit = next_column_t.min(next_row_t).min(leave);
            if best <= exit || exit >= leave {
                break;
            }
            if next_column_t < next_row_t {
                match column.checked_add_signed(column_step) {
                    Some(c) if c < self.columns => column = c,
                    _ => break,
                }
                next_column_t += column_delta;
            } else {
                match row.checked_add_signed(row_step) {
                    Some(r) if r < self.rows => row = r,
                    _ => break,
                }
                next_row_t += row_delta;
            }
        }
        best.is_finite().then_some(best)
    }

    /// Whether no wall meets the segment `from`–`to` (a line of sight).
    pub fn is_segment_clear(&self, from: Point2<f64>, to: Point2<f64>) -> bool {
        let delta = to - from;
        let length = delta.norm();
        if length == 0.0 {
            return true;
        }
        self.cast_ray(from, delta / length, length).is_none()
    }

    /// Whether a disc of `radius_cm` swept from `from` to `to` overlaps a wall, i.e. some wall
    /// passes closer than `radius_cm` to the segment (touching at exactly `radius_cm` is free).
    pub fn capsule_overlaps(&self, from: Point2<f64>, to: Point2<f64>, radius_cm: f64) -> bool {
        let reach = Vector2::repeat(radius_cm);
        let low = from.inf(&to) - reach;
        let high = from.sup(&to) + reach;
        let mut overlaps = false;
        self.visit_box(low, high, |wall| {
            if !overlaps && segment_segment_distance(from, to, wall.a, wall.b) < radius_cm {
                overlaps = true;
            }
        });
        overlaps
    }

    /// Distance from `point` to the nearest wall; infinite when there are no walls. Exact: the
    /// search widens ring by ring until the nearest wall found is provably the nearest.
    pub fn nearest_distance(&self, point: Point2<f64>) -> f64 {
        if self.walls.is_empty() {
            return f64::INFINITY;
        }
        let mut reach = self.cell_cm;
        loop {
            let mut best = f64::INFINITY;
            let half = Vector2::repeat(reach);
            let (low, high) = (point - half, point + half);
            self.visit_box(low, high, |wall| {
                best = best.min(point_segment_distance(point, wall.a, wall.b));
            });
            // Any wall nearer than `reach` meets the box, so it was visited.
            let covers_everything = low.x <= self.origin.x
                && low.y <= self.origin.y
                && high >= self.cell_low(self.columns, self.rows);
            if best <= reach || covers_everything {
                return best;
            }
            reach *= 2.0;
        }
    }

    /// Calls `visit` for every wall listed in a cell meeting the box `[low, high]` (a wall may be
    /// visited more than once).
    fn visit_box(&self, low: Point2<f64>, high: Point2<f64>, mut visit: impl FnMut(&Wall)) {
        if self.walls.is_empty() {
            return;
        }
        let grid_high = self.cell_low(self.columns, self.rows);
        if high.x < self.origin.x
            || high.y < self.origin.y
            || low.x > grid_high.x
            || low.y > grid_high.y
        {
            return;
        }
        let (c0, c1) = self.column_span(low.x, high.x);
        let (r0, r1) = self.row_span(low.y, high.y);
        for row in r0..=r1 {
            for column in c0..=c1 {
                for &number in self.cell(column, row) {
                    visit(&self.walls[number as usize]);
                }
            }
        }
    }

    /// Step direction, ray parameter of the first cell border crossed, and parameter spacing
    /// between borders, along one axis.
    fn axis_walk(
        &self,
        position: f64,
        direction: f64,
        cell: usize,
        origin: f64,
    ) -> (isize, f64, f64) {
        if direction > 0.0 {
            let border = origin + (cell + 1) as f64 * self.cell_cm;
            (1, (border - position) / direction, self.cell_cm / direction)
        } else if direction < 0.0 {
            let border = origin + cell as f64 * self.cell_cm;
            (
                -1,
                (border - position) / direction,
                -self.cell_cm / direction,
            )
        } else {
            (0, f64::INFINITY, f64::INFINITY)
        }
    }

    fn cell(&self, column: usize, row: usize) -> &[u32] {
        let c = row * self.columns + column;
        &self.entries[self.cell_starts[c] as usize..self.cell_starts[c + 1] as usize]
    }

    fn cell_low(&self, column: usize, row: usize) -> Point2<f64> {
        self.origin + Vector2::new(column as f64, row as f64) * self.cell_cm
    }

    fn column_of(&self, x: f64) -> usize {
        clamp_cell((x - self.origin.x) / self.cell_cm, self.columns)
    }

    fn row_of(&self, y: f64) -> usize {
        clamp_cell((y - self.origin.y) / self.cell_cm, self.rows)
    }

    fn column_span(&self, low: f64, high: f64) -> (usize, usize) {
        (self.column_of(low), self.column_of(high))
    }

    fn row_span(&self, low: f64, high: f64) -> (usize, usize) {
        (self.row_of(low), self.row_of(high))
    }
}

/// The cell number of a position measured in cells, clamped to `0..count`.
fn clamp_cell(position: f64, count: usize) -> usize {
    if position.is_nan() || position <= 0.0 {
        0
    } else {
        (position.floor() as usize).min(count.saturating_sub(1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::bearing_vector;
    use proptest::prelude::*;

    fn wall(ax: f64, ay: f64, bx: f64, by: f64) -> Wall {
        Wall {
            a: Point2::new(ax, ay),
            b: Point2::new(bx, by),
        }
    }

    fn brute_force_ray(
        walls: &[Wall],
        origin: Point2<f64>,
        direction: Vector2<f64>,
        reach: f64,
    ) -> Option<f64> {
        walls
            .iter()
            .filter_map(|w| ray_segment_distance(origin, direction, reach, w.a, w.b))
            .reduce(f64::min)
    }

    /// Walls 1e300 cm apart (a corridor 1e300 cm wide) would overflow the cell count and panic;
    /// the cell grows instead. (Scenarios cannot ask for such a world any more, see
    /// `map::bounds`; the index must still not panic on one.)
    #[test]
    fn a_world_of_huge_extent_is_indexed_with_larger_cells() {
        let walls = [
            wall(-5e299, -5e299, 5e299, -5e299),
            wall(-5e299, 5e299, 5e299, 5e299),
        ];
        let index = WallIndex::new(&walls, DEFAULT_CELL_CM);
        assert!(index.cell_cm() > 1e290 && index.cell_cm().is_finite());
        assert_eq!(
            index.cast_ray(Point2::origin(), bearing_vector(0.0), 100.0),
            None
        );
    }

    #[test]
    fn an_empty_index_sees_nothing() {
        let index = WallIndex::new(&[], DEFAULT_CELL_CM);
        assert_eq!(
            index.cast_ray(Point2::origin(), bearing_vector(0.0), 100.0),
            None
        );
        assert!(!index.capsule_overlaps(Point2::origin(), Point2::new(5.0, 0.0), 10.0));
        assert_eq!(index.nearest_distance(Point2::origin()), f64::INFINITY);
    }

    #[test]
    fn a_ray_crossing_many_cells_finds_a_far_wall_and_stops_at_the_near_one() {
        let walls = [
            wall(-10.0, 950.0, 10.0, 950.0),
            wall(-10.0, 450.0, 10.0, 450.0),
        ];
        let index = WallIndex::new(&walls, 100.0);
        let from_below = index.cast_ray(Point2::new(0.0, 500.0), bearing_vector(0.0), 1000.0);
        assert!((from_below.unwrap() - 450.0).abs() < 1e-9);
        let from_origin = index.cast_ray(Point2::new(0.0, -100.0), bearing_vector(0.0), 1000.0);
        assert!((from_origin.unwrap() - 550.0).abs() < 1e-9);
    }

    #[test]
    fn nearest_distance_widens_until_it_finds_a_far_wall() {
        let walls = [wall(0.0, 0.0, 0.0, 10.0), wall(2000.0, 0.0, 2000.0, 10.0)];
        let index = WallIndex::new(&walls, 100.0);
        assert!((index.nearest_distance(Point2::new(1000.0, 5.0)) - 1000.0).abs() < 1e-9);
        assert!((index.nearest_distance(Point2::new(-500.0, 5.0)) - 500.0).abs() < 1e-9);
    }

    #[test]
    fn a_huge_sparse_world_gets_larger_cells() {
        let walls = [wall(0.0, 0.0, 1.0, 0.0), wall(1e7, 1e7, 1e7 + 1.0, 1e7)];
        let index = WallIndex::new(&walls, 100.0);
        assert!(index.cell_cm() > 100.0);
        assert!((index.nearest_distance(Point2::new(1e7, 1e7 - 3.0)) - 3.0).abs() < 1e-9);
    }

    fn walls_strategy() -> impl Strategy<Value = Vec<Wall>> {
        prop::collection::vec(
            (
                -400.0..400.0_f64,
                -400.0..400.0_f64,
                -150.0..150.0_f64,
                -150.0..150.0_f64,
            )
                .prop_map(|(x, y, dx, dy)| wall(x, y, x + dx, y + dy)),
            1..40,
        )
    }

    proptest! {
        #[test]
        fn indexed_queries_agree_with_brute_force(
            walls in walls_strategy(),
            x in -600.0..600.0_f64,
            y in -600.0..600.0_f64,
            bearing in -4.0..4.0_f64,
            reach in 0.0..900.0_f64,
            cell in prop::sample::select(vec![7.0, 50.0, 100.0, 333.0]),
        ) {
            let index = WallIndex::new(&walls, cell);
            let origin = Point2::new(x, y);
            let direction = bearing_vector(bearing);
            let got = index.cast_ray(origin, direction, reach);
            let want = brute_force_ray(&walls, origin, direction, reach);
            match (got, want) {
                (Some(g), Some(w)) => prop_assert!((g - w).abs() < 1e-9, "{g} vs {w}"),
                (g, w) => prop_assert_eq!(g, w),
            }

            let nearest = walls.iter().map(|w| point_segment_distance(origin, w.a, w.b)).fold(f64::INFINITY, f64::min);
            prop_assert!((index.nearest_distance(origin) - nearest).abs() < 1e-9);

            let to = origin + direction * 30.0;
            let overlap = walls.iter().any(|w| segment_segment_distance(origin, to, w.a, w.b) < 12.0);
            prop_assert_eq!(index.capsule_overlaps(origin, to, 12.0), overlap);
        }
    }
}
