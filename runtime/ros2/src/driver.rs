//! The other way round: a ROS 2 robot's `/scan`, `/odom` (or `/imu`) and `/pfnav/landmark` as
//! what pfnav's driver gives the modules (PSD ranges on the direction grid, in cm; a compass
//! heading, clockwise from north; the landmark sensor's reading, `msg::Landmark::to_reading`).
//! Pure: the ROS 2 driver role (`launch::node::driver_ros2`) calls these on what DDS brought.

use crate::msg::{Imu, LaserScan, Odometry, Quaternion};
use frames::MAX_DIRECTIONS;
use std::f64::consts::PI;

/// What resampling one scan found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Resampled {
    /// Rays in the scan.
    pub rays: u32,
    /// Rays with no reading: NaN, a negative number, or a finite range under the scan's
    /// `range_min` (REP 117's erroneous and invalid measurements). None is taken as free space:
    /// a direction only they cover reads the nearest valid ray instead.
    pub bad: u32,
}

impl Resampled {
    /// Whether the scan said anything: a scan of bad rays only is no scan (the driver then
    /// stops the robot as for a silent one).
    pub fn has_reading(self) -> bool {
        self.bad < self.rays
    }
}

/// The clockwise angle from the front of direction `i` of `n`: θ_i = -π + 2πi/N (the frames'
/// grid).
fn direction_angle(i: usize, n: usize) -> f64 {
    -PI + 2.0 * PI * i as f64 / n as f64
}

/// `a` wrapped into [-π, π).
fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

/// `scan` as the PSD ranges of `out.len()` directions (at most [`MAX_DIRECTIONS`]), cm, each in
/// [`min_cm`, `max_cm`]: direction i takes the nearest obstacle of the valid rays in its sector
/// (the rays nearer θ_i than any other direction: within ±π/N); nothing in reach is `max_cm`. A
/// sector no valid ray falls in (a scan of fewer rays than directions, a partial field of view,
/// rays that failed) takes the valid ray nearest in angle to θ_i. A ray's angle is
/// counter-clockwise (ROS), the grid's clockwise. By REP 117, `+inf` or a range beyond
/// `range_max` is nothing in reach and `-inf` something too close to measure (`min_cm`); a bad
/// ray (see [`Resampled::bad`]) is no reading at all. A scan without a valid ray (or without
/// rays) leaves every direction at `max_cm` and says so ([`Resampled::has_reading`]): the
/// caller must not take it for open space.
pub fn resample(scan: &LaserScan, min_cm: f64, max_cm: f64, out: &mut [f64]) -> Resampled {
    let n = out.len().min(MAX_DIRECTIONS);
    let out = &mut out[..n];
    out.fill(max_cm);
    let mut found = Resampled {
        rays: scan.ranges.len() as u32,
        bad: 0,
    };
    if n == 0 {
        return found;
    }
    // Per direction: whether some ray fell in its sector.
    let mut covered = [false; MAX_DIRECTIONS];
    let reading = |r: f32| -> Option<f64> {
        let r = f64::from(r);
        if r == f64::NEG_INFINITY {
            return Some(min_cm);
        }
        if r.is_nan() || r < 0.0 || r < f64::from(scan.range_min) {
            return None;
        }
        if r.is_infinite() || (scan.range_max > 0.0 && r > f64::from(scan.range_max)) {
            return Some(max_cm);
        }
        Some((r * 100.0).clamp(min_cm, max_cm))
    };
    let ray_angle =
        |j: usize| -(f64::from(scan.angle_min) + f64::from(scan.angle_increment) * j as f64);
    let step = 2.0 * PI / n as f64;
    for (j, &r) in scan.ranges.iter().enumerate() {
        let Some(value) = reading(r) else {
            found.bad += 1;
            continue;
        };
        let i = ((wrap(ray_angle(j)) + PI) / step).round() as usize % n;
        covered[i] = true;
        out[i] = out[i].min(value);
    }
    if !found.has_reading() {
        return found;
    }
    for i in (0..n).filter(|&i| !covered[i]) {
        let theta = direction_angle(i, n);
        let nearest = (0..scan.ranges.len())
            .filter_map(|j| reading(scan.ranges[j]).map(|value| (j, value)))
            .min_by(|&(a, _), &(b, _)| {
                let da = wrap(ray_angle(a) - theta).abs();
                let db = wrap(ray_angle(b) - theta).abs();
                da.total_cmp(&db)
            });
        if let Some((_, value)) = nearest {
            out[i] = value;
        }
    }
    found
}

/// The heading `odom` gives, as the frames' compass reads it: clockwise from north (the odom
/// frame's y), in [-π, π); REP 103's yaw is counter-clockwise from x (east).
pub fn heading_of(odom: &Odometry) -> f64 {
    heading_of_orientation(odom.pose.pose.orientation)
}

/// The heading an IMU's orientation gives, as [`heading_of`] reads odometry's.
pub fn heading_of_imu(imu: &Imu) -> f64 {
    heading_of_orientation(imu.orientation)
}

/// A REP 103 orientation (yaw counter-clockwise from x, east) as a compass heading.
fn heading_of_orientation(orientation: Quaternion) -> f64 {
    wrap(PI / 2.0 - orientation.to_yaw())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::yaw_of_heading;

    /// Equal to f32's precision (a scan's ranges are f32 metres).
    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-4
    }

    fn scan(ranges: Vec<f32>) -> LaserScan {
        let n = ranges.len();
        LaserScan {
            angle_min: -PI as f32,
            angle_increment: (2.0 * PI / n as f64) as f32,
            range_min: 0.0,
            range_max: 4.0,
            ranges,
            ..LaserScan::default()
        }
    }

    #[test]
    fn a_scan_of_the_grid_s_own_rays_gives_back_the_psd_ranges() {
        // of_sensors puts PSD i at entry (N - i) mod N; resample must undo it.
        let mut sensors = frames::SensorFrame::empty(frames::DirectionGrid::default(), 80.0);
        for (i, r) in sensors.ranges_mut().iter_mut().enumerate() {
            *r = 20.0 + 5.0 * i as f64;
        }
        let message = LaserScan::of_sensors(&sensors, Default::default(), 0.05, 80.0);
        let mut out = [0.0; 8];
        let found = resample(&message, 10.0, 80.0, &mut out);
        assert_eq!(found, Resampled { rays: 8, bad: 0 });
        for (got, want) in out.iter().zip(sensors.ranges()) {
            assert!((got - want).abs() < 1e-4, "{out:?}");
        }
    }

    #[test]
    fn each_direction_takes_the_nearest_obstacle_of_its_sector_and_bad_rays_are_no_reading() {
        // 360 rays, 1° apart from behind, counter-clockwise; all clear but three.
        let mut ranges = vec![f32::INFINITY; 360];
        ranges[180] = 0.15; // straight ahead: 15 cm
        ranges[185] = 0.5; // 5° left of the front, same sector, farther
        ranges[90] = f32::NAN; // 90° clockwise from behind: right, bad
        ranges[270] = -1.0; // left, bad
        let message = scan(ranges);
        let mut out = [0.0; 8];
        let found = resample(&message, 10.0, 80.0, &mut out);
        assert_eq!(found, Resampled { rays: 360, bad: 2 });
        assert!(found.has_reading());
        // Direction 4 is the front (θ = 0).
        assert!(close(out[4], 15.0), "{out:?}");
        for (i, r) in out.iter().enumerate().filter(|&(i, _)| i != 4) {
            assert_eq!(*r, 80.0, "direction {i}");
        }
        // Nearer than the PSDs read, farther than they reach: clamped.
        let mut ranges = vec![0.05f32; 8];
        ranges[0] = 3.0;
        let mut out = [0.0; 8];
        resample(&scan(ranges), 10.0, 80.0, &mut out);
        assert_eq!(out, [80.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0]);
    }

    #[test]
    fn failed_rays_never_read_as_open_space_and_too_close_reads_as_an_obstacle() {
        // 8 rays, one per direction: the front's ray failed (NaN), its neighbours see a wall
        // 20 cm away; behind is too close to measure (-inf).
        let mut ranges = vec![f32::INFINITY; 8];
        ranges[4] = f32::NAN; // entry 4 is direction 4, the front
        ranges[3] = 0.2;
        ranges[5] = 0.2;
        ranges[0] = f32::NEG_INFINITY;
        let mut out = [0.0; 8];
        let found = resample(&scan(ranges), 10.0, 80.0, &mut out);
        assert_eq!(found, Resampled { rays: 8, bad: 1 });
        // The front takes its nearest valid neighbour (20 cm), not free space.
        assert!(close(out[4], 20.0), "{out:?}");
        assert_eq!(out[0], 10.0, "{out:?}");
        // A scan of failed rays only is no reading.
        let mut out = [0.0; 8];
        let found = resample(&scan(vec![f32::NAN; 8]), 10.0, 80.0, &mut out);
        assert_eq!(found, Resampled { rays: 8, bad: 8 });
        assert!(!found.has_reading());
    }

    #[test]
    fn a_scan_of_fewer_rays_than_directions_fills_each_sector_from_the_nearest_ray() {
        // Two rays: ahead (0.3 m) and behind (clear).
        let message = LaserScan {
            angle_min: -PI as f32,
            angle_increment: PI as f32,
            range_max: 4.0,
            ranges: vec![f32::INFINITY, 0.3],
            ..LaserScan::default()
        };
        let mut out = [0.0; 8];
        resample(&message, 10.0, 80.0, &mut out);
        // Front and the two beside it (45° off) are nearer the front ray.
        for i in [3, 4, 5] {
            assert!(close(out[i], 30.0), "{out:?}");
        }
        assert_eq!(out[0], 80.0);
        let mut out = [1.0; 8];
        let found = resample(&scan(Vec::new()), 10.0, 80.0, &mut out);
        assert_eq!(found.rays, 0);
        assert!(!found.has_reading());
        assert_eq!(out, [80.0; 8]);
    }

    #[test]
    fn the_heading_of_odometry_or_an_imu_is_clockwise_from_north() {
        for heading in [-3.0, -PI / 2.0, 0.0, 0.4, PI / 2.0, 3.0] {
            let mut odom = Odometry::default();
            odom.pose.pose.orientation = Quaternion::yaw(yaw_of_heading(heading));
            assert!((heading_of(&odom) - heading).abs() < 1e-9, "{heading}");
        }
        // Yaw 0 faces east: a compass heading of π/2.
        assert!((heading_of(&Odometry::default()) - PI / 2.0).abs() < 1e-12);
        // An IMU's orientation likewise.
        let imu = Imu {
            orientation: Quaternion::yaw(yaw_of_heading(-1.2)),
            ..Imu::default()
        };
        assert!((heading_of_imu(&imu) + 1.2).abs() < 1e-9);
    }
}
