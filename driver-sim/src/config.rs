//! The robot's physical parameters and the simulator's noise, as a scenario states them.

use serde::Deserialize;

/// The robot: size, limits, sensors. Defaults follow the paper's small two-wheel robot.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotConfig {
    /// Body radius in cm (the robot is a disc for collisions).
    pub radius_cm: f64,
    /// Distance between the wheels in cm.
    pub wheel_base_cm: f64,
    /// Forward speed limit in cm/s.
    pub max_speed_cm_s: f64,
    /// Forward acceleration limit in cm/s².
    pub max_accel_cm_s2: f64,
    /// Turning rate limit in rad/s.
    pub max_turn_rad_s: f64,
    /// Turning acceleration limit in rad/s².
    pub max_turn_accel_rad_s2: f64,
    /// Number of PSDs, one per grid direction (8 on the paper's robot).
    pub directions: usize,
    /// PSD minimum range in cm, measured from the robot's centre: nearer objects read this.
    pub psd_min_range_cm: f64,
    /// PSD maximum range in cm, measured from the robot's centre: nothing in reach reads this.
    pub psd_max_range_cm: f64,
}

impl Default for RobotConfig {
    fn default() -> Self {
        Self {
            radius_cm: 12.0,
            wheel_base_cm: 20.0,
            max_speed_cm_s: 30.0,
            max_accel_cm_s2: 120.0,
            max_turn_rad_s: 2.0,
            max_turn_accel_rad_s2: 10.0,
            directions: frames::DEFAULT_DIRECTIONS,
            psd_min_range_cm: 10.0,
            psd_max_range_cm: 80.0,
        }
    }
}

/// Seeded noise. Every standard deviation may be 0 for a noise-free run.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NoiseConfig {
    /// PSD range noise, standard deviation in cm.
    pub psd_sd_cm: f64,
    /// Compass noise, standard deviation in degrees.
    pub compass_sd_deg: f64,
    /// Start position noise, standard deviation in cm (each axis).
    pub start_position_sd_cm: f64,
    /// Start heading noise, standard deviation in degrees.
    pub start_heading_sd_deg: f64,
    /// Wheel slip: standard deviation of each wheel's relative speed error (0.05 = 5 %).
    pub wheel_slip_sd: f64,
}

impl Default for NoiseConfig {
    fn default() -> Self {
        Self {
            psd_sd_cm: 1.0,
            compass_sd_deg: 2.0,
            start_position_sd_cm: 3.0,
            start_heading_sd_deg: 3.0,
            wheel_slip_sd: 0.05,
        }
    }
}
