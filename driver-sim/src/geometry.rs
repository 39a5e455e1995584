//! Planar geometry the plant needs: ray casts against segments, point and segment distances,
//! and segment crossings. Every length is in cm, every direction a vector in world coordinates
//! (x east, y north).
//!
//! These are total functions: degenerate input (a zero-length segment, a ray parallel to a
//! segment) has a defined answer rather than a NaN.

use nalgebra::{Point2, Vector2};

/// Below this |d × e| / |e| a ray and a segment count as parallel.
const PARALLEL_TOLERANCE: f64 = 1e-12;

/// A ray this close (cm) to a parallel segment's line runs along it.
const COLLINEAR_TOLERANCE_CM: f64 = 1e-9;

/// Slack on the segment parameter, so that a ray through the shared end of two walls hits.
const END_TOLERANCE: f64 = 1e-9;

/// The 2-D cross product `u × v` (the z component of the 3-D one).
pub fn cross(u: Vector2<f64>, v: Vector2<f64>) -> f64 {
    u.x * v.y - u.y * v.x
}

/// Distance from `origin` along the unit vector `direction` to the first point of the segment
/// `a`–`b`, if the ray meets it within `max_distance`.
///
/// A ray that runs along the segment's line hits its nearer end (0 if it starts on it). A
/// zero-length segment is a point: hit only if it lies on the ray.
pub fn ray_segment_distance(
    origin: Point2<f64>,
    direction: Vector2<f64>,
    max_distance: f64,
    a: Point2<f64>,
    b: Point2<f64>,
) -> Option<f64> {
    let edge = b - a;
    let to_a = a - origin;
    let denominator = cross(direction, edge);
    let t = if denominator.abs() <= PARALLEL_TOLERANCE * edge.norm() {
        // Parallel (or a point): only a ray along the segment's own line can meet it.
        if cross(to_a, direction).abs() > COLLINEAR_TOLERANCE_CM {
            return None;
        }
        let t_a = to_a.dot(&direction);
        let t_b = (b - origin).dot(&direction);
        let (near, far) = if t_a <= t_b { (t_a, t_b) } else { (t_b, t_a) };
        if far < 0.0 {
            return None;
        }
        near.max(0.0)
    } else {
        let t = cross(to_a, edge) / denominator;
        let u = cross(to_a, direction) / denominator;
        if t < 0.0 || !(-END_TOLERANCE..=1.0 + END_TOLERANCE).contains(&u) {
            return None;
        }
        t
    };
    (t <= max_distance).then_some(t)
}

/// Distance from `point` to the nearest point of the segment `a`–`b`.
pub fn point_segment_distance(point: Point2<f64>, a: Point2<f64>, b: Point2<f64>) -> f64 {
    let edge = b - a;
    let length_squared = edge.norm_squared();
    if length_squared == 0.0 {
        return (point - a).norm();
    }
    let s = ((point - a).dot(&edge) / length_squared).clamp(0.0, 1.0);
    (point - (a + edge * s)).norm()
}

/// Whether the closed segments `p1`–`p2` and `q1`–`q2` share a point (crossing, touching, or
/// overlapping along a common line).
pub fn segments_intersect(
    p1: Point2<f64>,
    p2: Point2<f64>,
    q1: Point2<f64>,
    q2: Point2<f64>,
) -> bool {
    let d1 = cross(q2 - q1, p1 - q1);
    let d2 = cross(q2 - q1, p2 - q1);
    let d3 = cross(p2 - p1, q1 - p1);
    let d4 = cross(p2 - p1, q2 - p1);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    // Touching or collinear: some end lies on the other segment.
    (d1 == 0.0 && within_box(p1, q1, q2))
        || (d2 == 0.0 && within_box(p2, q1, q2))
        || (d3 == 0.0 && within_box(q1, p1, p2))
        || (d4 == 0.0 && within_box(q2, p1, p2))
}

/// Whether `point` (known to be on the line through `a` and `b`) lies between them.
fn within_box(point: Point2<f64>, a: Point2<f64>, b: Point2<f64>) -> bool {
    point.x >= a.x.min(b.x)
        && point.x <= a.x.max(b.x)
        && point.y >= a.y.min(b.y)
        && point.y <= a.y.max(b.y)
}

/// Smallest distance between the segments `p1`–`p2` and `q1`–`q2` (0 when they intersect).
/// A disc of radius r swept from `p1` to `p2` overlaps the segment `q1`–`q2` exactly when this is
/// less than r.
pub fn segment_segment_distance(
    p1: Point2<f64>,
    p2: Point2<f64>,
    q1: Point2<f64>,
    q2: Point2<f64>,
) -> f64 {
    if segments_intersect(p1, p2, q1, q2) {
        return 0.0;
    }
    point_segment_distance(p1, q1, q2)
        .min(point_segment_distance(p2, q1, q2))
        .min(point_segment_distance(q1, p1, p2))
        .min(point_segment_distance(q2, p1, p2))
}

/// Whether the segment `a`–`b` meets the closed axis-aligned box `[low, high]`
/// (Liang–Barsky clipping).
pub fn segment_meets_box(
    a: Point2<f64>,
    b: Point2<f64>,
    low: Point2<f64>,
    high: Point2<f64>,
) -> bool {
    let delta = b - a;
    let (mut enter, mut leave) = (0.0_f64, 1.0_f64);
    for axis in 0..2 {
        if delta[axis] == 0.0 {
            if a[axis] < low[axis] || a[axis] > high[axis] {
                return false;
            }
        } else {
            let t1 = (low[axis] - a[axis]) / delta[axis];
            let t2 = (high[axis] - a[axis]) / delta[axis];
            enter = enter.max(t1.min(t2));
            leave = leave.min(t1.max(t2));
        }
    }
    enter <= leave
}

/// The unit vector of a compass bearing (clockwise from north, radians): (sin b, cos b).
pub fn bearing_vector(bearing_rad: f64) -> Vector2<f64> {
    let (sin, cos) = bearing_rad.sin_cos();
    Vector2::new(sin, cos)
}

/// The compass bearing (clockwise from north, radians, in (-π, π]) of the vector `v`.
pub fn bearing_of(v: Vector2<f64>) -> f64 {
    v.x.atan2(v.y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

    fn p(x: f64, y: f64) -> Point2<f64> {
        Point2::new(x, y)
    }

    #[test]
    fn ray_meets_a_perpendicular_wall_at_its_distance() {
        let hit = ray_segment_distance(
            p(0.0, 0.0),
            bearing_vector(0.0),
            100.0,
            p(-10.0, 30.0),
            p(10.0, 30.0),
        );
        assert!((hit.unwrap() - 30.0).abs() < 1e-12);
    }

    #[test]
    fn ray_misses_walls_behind_beside_and_beyond_its_reach() {
        let north = bearing_vector(0.0);
        let origin = p(0.0, 0.0);
        let cases = [
            (p(-10.0, -30.0), p(10.0, -30.0), 100.0), // behind
            (p(5.0, 30.0), p(15.0, 30.0), 100.0),     // beside the ray's line
            (p(-10.0, 30.0), p(10.0, 30.0), 29.0),    // beyond reach
            (p(-10.0, 30.0), p(-10.0, 60.0), 100.0),  // parallel, off the line
        ];
        for (a, b, reach) in cases {
            assert_eq!(
                ray_segment_distance(origin, north, reach, a, b),
                None,
                "{a} {b}"
            );
        }
    }

    #[test]
    fn ray_along_a_walls_line_hits_its_nearer_end() {
        let north = bearing_vector(0.0);
        let hit = ray_segment_distance(p(0.0, 0.0), north, 100.0, p(0.0, 70.0), p(0.0, 40.0));
        assert!((hit.unwrap() - 40.0).abs() < 1e-12);
        let inside = ray_segment_distance(p(0.0, 50.0), north, 100.0, p(0.0, 70.0), p(0.0, 40.0));
        assert_eq!(inside, Some(0.0));
    }

    #[test]
    fn diagonal_ray_meets_a_wall_at_the_hypotenuse() {
        let hit = ray_segment_distance(
            p(0.0, 0.0),
            bearing_vector(FRAC_PI_4),
            100.0,
            p(50.0, -100.0),
            p(50.0, 100.0),
        );
        assert!((hit.unwrap() - 50.0 * 2.0_f64.sqrt()).abs() < 1e-9);
        let east = ray_segment_distance(
            p(0.0, 0.0),
            bearing_vector(FRAC_PI_2),
            100.0,
            p(50.0, -100.0),
            p(50.0, 100.0),
        );
        assert!((east.unwrap() - 50.0).abs() < 1e-9);
    }

    #[test]
    fn point_segment_distance_measures_to_the_interior_or_the_nearer_end() {
        let cases = [
            (p(0.0, 5.0), 5.0),
            (p(-13.0, 4.0), 5.0),
            (p(10.0, 0.0), 0.0),
            (p(14.0, -3.0), 5.0),
        ];
        for (point, want) in cases {
            let got = point_segment_distance(point, p(-10.0, 0.0), p(10.0, 0.0));
            assert!((got - want).abs() < 1e-12, "{point}: {got}");
        }
        assert_eq!(
            point_segment_distance(p(3.0, 4.0), p(0.0, 0.0), p(0.0, 0.0)),
            5.0
        );
    }

    #[test]
    fn segments_cross_touch_overlap_or_miss() {
        let cases = [
            (
                (p(0.0, 0.0), p(10.0, 10.0)),
                (p(0.0, 10.0), p(10.0, 0.0)),
                true,
            ),
            (
                (p(0.0, 0.0), p(10.0, 0.0)),
                (p(10.0, 0.0), p(10.0, 10.0)),
                true,
            ),
            (
                (p(0.0, 0.0), p(10.0, 0.0)),
                (p(5.0, 0.0), p(20.0, 0.0)),
                true,
            ),
            (
                (p(0.0, 0.0), p(10.0, 0.0)),
                (p(11.0, 0.0), p(20.0, 0.0)),
                false,
            ),
            (
                (p(0.0, 0.0), p(10.0, 0.0)),
                (p(5.0, 1.0), p(5.0, 10.0)),
                false,
            ),
        ];
        for ((p1, p2), (q1, q2), want) in cases {
            assert_eq!(
                segments_intersect(p1, p2, q1, q2),
                want,
                "{p1}-{p2} vs {q1}-{q2}"
            );
            assert_eq!(segments_intersect(q1, q2, p1, p2), want);
        }
        let gap = segment_segment_distance(p(0.0, 0.0), p(10.0, 0.0), p(5.0, 1.0), p(5.0, 10.0));
        assert!((gap - 1.0).abs() < 1e-12);
    }

    #[test]
    fn segment_meets_box_only_when_it_passes_through_it() {
        let (low, high) = (p(0.0, 0.0), p(10.0, 10.0));
        assert!(segment_meets_box(p(-5.0, 5.0), p(15.0, 5.0), low, high));
        assert!(segment_meets_box(p(2.0, 2.0), p(3.0, 3.0), low, high));
        assert!(!segment_meets_box(p(-5.0, 12.0), p(15.0, 12.0), low, high));
        assert!(!segment_meets_box(p(-5.0, 9.0), p(4.0, 20.0), low, high));
    }

    #[test]
    fn bearings_are_clockwise_from_north() {
        assert!((bearing_vector(FRAC_PI_2) - Vector2::new(1.0, 0.0)).norm() < 1e-12);
        assert!((bearing_of(Vector2::new(1.0, 0.0)) - FRAC_PI_2).abs() < 1e-12);
        assert!((bearing_of(Vector2::new(-1.0, 0.0)) + FRAC_PI_2).abs() < 1e-12);
        assert!(bearing_of(Vector2::new(0.0, 1.0)).abs() < 1e-12);
    }
}
