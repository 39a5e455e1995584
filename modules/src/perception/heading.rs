//! The heading filter: the compass fused with the turn the motors report.
//!
//! A compass reads the heading with an error of its own each tick (a few degrees, independent
//! from one tick to the next); the motors report the turn the robot made since the last tick,
//! wrong only by the wheels' slip, which is small over one tick but adds up. A one-state Kalman
//! filter on the circle takes the best of both: each tick it turns its estimate by the motors'
//! turn (its variance growing by the slip's), then moves it toward the compass by the gain that
//! the two variances give. At a compass σ of 6° and a wheel slip σ of 12 % it settles near a
//! σ of 2°, without the lag of a plain average: a turn the motors report is followed at once.
//!
//! Pure: no clock (the tick is the frame's), no I/O.

use super::finite_or_zero;
use crate::ConfigError;
use frames::{SensorFrame, Tick, angle_difference};
use serde::{Deserialize, Serialize};

/// The noise models the heading filter weighs its two sources by.
///
/// A module's `heading` table in the scenario (every key optional, unknown ones refused).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct HeadingParams {
    /// The compass's error, one standard deviation, degrees. 0, the default, trusts the
    /// compass alone: no filtering.
    pub compass_sd_deg: f64,
    /// Each wheel's relative slip, one standard deviation (0.05 is 5 %).
    pub wheel_slip_sd: f64,
    /// The distance between the wheels, cm (1-1000): slip at speed turns the robot by the
    /// difference of the two wheels' slips over it.
    pub wheel_base_cm: f64,
}

impl HeadingParams {
    /// No filtering (the compass alone), and wheels that slip 8 % on the simulated robot's
    /// 20 cm wheel base for a filter turned on by its compass σ alone.
    ///
    /// Off, because on the built-in scenarios it did not pay: PF composes broad heading
    /// profiles and the robot's turn acceleration smooths a noisy heading already. Turned on at
    /// a compass σ of 4°, over the nine built-in scenarios (20 trials each) PF's summed steps
    /// changed by -1.1 % at their own noise and +4.4 % at PSD 4 cm, compass 6°, slip 12 %,
    /// rotation ±12°, and PF-MOM and SA entered more wrong corridors. It pays where the compass
    /// is far worse: at σ 20° on `corridor`, PMF's wrong corridors fell from 48 to 23 in 40
    /// trials (docs/experiments.md, The heading filter).
    pub const DEFAULT: Self = Self {
        compass_sd_deg: 0.0,
        wheel_slip_sd: 0.08,
        wheel_base_cm: 20.0,
    };

    /// Checks the models: the compass's σ in [0, 90]°, the slip's in [0, 1], the wheel base in
    /// [1, 1000] cm.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let in_range = |field, value: f64, min, max| {
            if (min..=max).contains(&value) {
                Ok(())
            } else {
                Err(ConfigError::OutOfRange {
                    field,
                    value,
                    min,
                    max,
                })
            }
        };
        in_range("heading.compass_sd_deg", self.compass_sd_deg, 0.0, 90.0)?;
        in_range("heading.wheel_slip_sd", self.wheel_slip_sd, 0.0, 1.0)?;
        in_range("heading.wheel_base_cm", self.wheel_base_cm, 1.0, 1000.0)
    }
}

impl Default for HeadingParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The filter's belief: a heading (compass bearing, rad) and its variance (rad²), as of a tick.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Belief {
    heading_rad: f64,
    variance: f64,
    tick: Tick,
}

/// The compass heading filtered by the motors' turn (see the module's text).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HeadingFilter {
    belief: Option<Belief>,
}

impl HeadingFilter {
    /// A filter that has read nothing yet.
    pub const fn new() -> Self {
        Self { belief: None }
    }

    /// Forgets everything (a reset, or time that went backwards).
    pub fn clear(&mut self) {
        self.belief = None;
    }

    /// Takes this tick's compass and motor turn; returns the filtered heading (a compass
    /// bearing in (-π, π]), or the compass as it reads (NaN included) before any reading was a
    /// number. A compass that is no number leaves the estimate turned by the motors alone.
    pub fn update(&mut self, params: &HeadingParams, sensors: &SensorFrame) -> f64 {
        let tick = sensors.header.tick;
        let compass = sensors.compass_rad;
        let compass_variance = params.compass_sd_deg.to_radians().powi(2);
        let belief = match self.belief {
            Some(last) if tick > last.tick && compass_variance > 0.0 => {
                let dt = sensors.tick_period().ticks_seconds(tick - last.tick);
                let v = finite_or_zero(sensors.motor_v_cm_s);
                let omega = finite_or_zero(sensors.motor_omega_rad_s);
                // Each wheel's speed is scaled by (1 + s), s ~ N(0, σ²): the turn is off by
                // ω (s₁ + s₂) / 2 + v (s₁ − s₂) / base, of variance σ² (ω² / 2 + 2 v² / base²).
                let slip_variance = params.wheel_slip_sd.powi(2)
                    * (omega * omega / 2.0 + 2.0 * (v / params.wheel_base_cm).powi(2))
                    * dt
                    * dt;
                let predicted = frames::wrap_angle(last.heading_rad + omega * dt);
                let variance = last.variance + slip_variance;
                if compass.is_finite() {
                    let gain = variance / (variance + compass_variance);
                    Belief {
                        heading_rad: frames::wrap_angle(
                            predicted + gain * angle_difference(predicted, compass),
                        ),
                        variance: (1.0 - gain) * variance,
                        tick,
                    }
                } else {
                    Belief {
                        heading_rad: predicted,
                        variance,
                        tick,
                    }
                }
            }
            _ if compass.is_finite() => Belief {
                heading_rad: compass,
                variance: compass_variance,
                tick,
            },
            // No number yet, or no filtering: the compass as it reads.
            _ => {
                self.belief = None;
                return compass;
            }
        };
        self.belief = Some(belief);
        belief.heading_rad
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::normal;
    use super::*;
    use frames::DirectionGrid;
    use std::f64::consts::PI;

    /// A compass of 4° and the default wheels.
    const FILTERING: HeadingParams = HeadingParams {
        compass_sd_deg: 4.0,
        ..HeadingParams::DEFAULT
    };

    fn frame(tick: Tick, compass_rad: f64, v: f64, omega: f64) -> SensorFrame {
        let mut frame = SensorFrame::empty(DirectionGrid::paper(), 80.0);
        frame.header.tick = tick;
        frame.compass_rad = compass_rad;
        frame.motor_v_cm_s = v;
        frame.motor_omega_rad_s = omega;
        frame
    }

    #[test]
    fn a_noisy_compass_on_a_straight_run_reads_several_times_steadier_filtered() {
        let params = HeadingParams {
            compass_sd_deg: 6.0,
            wheel_slip_sd: 0.12,
            ..FILTERING
        };
        let truth = 0.3;
        let mut filter = HeadingFilter::new();
        let mut state = 7;
        let (mut raw_sq, mut filtered_sq) = (0.0, 0.0);
        let n = 2000;
        for tick in 1..=n {
            let compass = truth + 6f64.to_radians() * normal(&mut state);
            let heading = filter.update(&params, &frame(tick, compass, 30.0, 0.0));
            if tick > 100 {
                raw_sq += angle_difference(truth, compass).powi(2);
                filtered_sq += angle_difference(truth, heading).powi(2);
            }
        }
        let (raw, filtered) = (raw_sq.sqrt(), filtered_sq.sqrt());
        assert!(filtered < raw / 2.5, "raw {raw}, filtered {filtered}");
    }

    #[test]
    fn a_turn_the_motors_report_is_followed_at_once_across_the_wrap() {
        let params = FILTERING;
        let mut filter = HeadingFilter::new();
        let omega = 1.0;
        let mut truth = PI - 0.2;
        filter.update(&params, &frame(1, truth, 0.0, 0.0));
        for tick in 2..=20 {
            truth = frames::wrap_angle(truth + omega * frames::TickPeriod::DEFAULT.seconds());
            let heading = filter.update(&params, &frame(tick, truth, 0.0, omega));
            assert!(
                angle_difference(truth, heading).abs() < 1e-9,
                "tick {tick}: truth {truth}, heading {heading}"
            );
        }
        assert!(truth < 0.0, "the turn crossed ±π");
    }

    #[test]
    fn a_compass_that_is_no_number_leaves_the_motors_turn() {
        let params = FILTERING;
        let mut filter = HeadingFilter::new();
        assert!(
            filter
                .update(&params, &frame(1, f64::NAN, 0.0, 0.0))
                .is_nan()
        );
        assert_eq!(filter.update(&params, &frame(2, 0.5, 0.0, 0.0)), 0.5);
        let heading = filter.update(&params, &frame(4, f64::NAN, 0.0, 0.5));
        assert!(
            (heading - (0.5 + 0.5 * 2.0 * frames::TickPeriod::DEFAULT.seconds())).abs() < 1e-12
        );
    }

    #[test]
    fn without_a_compass_error_the_filter_reads_the_compass() {
        let params = HeadingParams::DEFAULT;
        let mut filter = HeadingFilter::new();
        for (tick, compass) in [(1, 0.1), (2, -2.0), (3, 3.0)] {
            assert_eq!(
                filter.update(&params, &frame(tick, compass, 30.0, 1.0)),
                compass
            );
        }
    }

    #[test]
    fn time_that_goes_backwards_starts_afresh_from_the_compass() {
        let params = FILTERING;
        let mut filter = HeadingFilter::new();
        filter.update(&params, &frame(10, 0.0, 0.0, 0.0));
        filter.update(&params, &frame(11, 0.0, 0.0, 0.0));
        assert_eq!(filter.update(&params, &frame(3, 1.0, 0.0, 0.0)), 1.0);
    }

    #[test]
    fn out_of_range_models_are_refused_naming_the_key() {
        let bad = HeadingParams {
            wheel_base_cm: 0.0,
            ..HeadingParams::DEFAULT
        };
        let error = bad.validate().unwrap_err().to_string();
        assert!(error.contains("heading.wheel_base_cm"), "{error}");
        assert!(HeadingParams::DEFAULT.validate().is_ok());
    }
}
