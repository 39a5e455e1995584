//! Angular profiles: the paper's 8-direction rows (Tables 1-3) as functions of an angle, so that
//! every grid size reads the same shape.

use crate::ConfigError;
use frames::wrap_angle;
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_4;

/// A symmetric function of an angle's magnitude, given by its values at 0, π/4, π/2, 3π/4 and π
/// (the paper's 8-grid spacing) and linear in between.
///
/// The paper's fall-off of a heading potential (Table 2: 1.0, 0.5, 0.2, 0 at 0°, 45°, 90°,
/// 135° away) and its fixed transform rows (Table 3) are such profiles; on a finer grid the
/// directions between the paper's get the interpolated value.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
#[serde(transparent)]
pub struct AngularProfile(pub [f64; 5]);

impl AngularProfile {
    /// Table 2's fall-off of a heading potential: 1.0, 0.5, 0.2, 0 at 0°, 45°, 90°, ≥ 135°.
    pub const HEADING_FALL_OFF: Self = Self([1.0, 0.5, 0.2, 0.0, 0.0]);

    /// The value at `angle_rad` (any real angle; wrapped first, only its magnitude counts).
    /// A non-finite angle has no direction: the value is 0.
    pub fn at(&self, angle_rad: f64) -> f64 {
        if !angle_rad.is_finite() {
            return 0.0;
        }
        let magnitude = wrap_angle(angle_rad).abs().min(std::f64::consts::PI);
        let position = magnitude / FRAC_PI_4;
        let segment = (position.floor() as usize).min(3);
        let fraction = (position - segment as f64).clamp(0.0, 1.0);
        let [a, b] = [self.0[segment], self.0[segment + 1]];
        a + (b - a) * fraction
    }

    /// Checks every value is finite and in [min, max].
    pub(crate) fn validate(
        &self,
        field: &'static str,
        min: f64,
        max: f64,
    ) -> Result<(), ConfigError> {
        match self
            .0
            .iter()
            .find(|v| !(v.is_finite() && (min..=max).contains(*v)))
        {
            Some(&value) => Err(ConfigError::OutOfRange {
                field,
                value,
                min,
                max,
            }),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_8, PI};

    #[test]
    fn profile_hits_its_breakpoints_and_interpolates_between() {
        let profile = AngularProfile([100.0, 75.0, 5.0, 0.0, 0.0]);
        for (angle, want) in [
            (0.0, 100.0),
            (FRAC_PI_4, 75.0),
            (-FRAC_PI_4, 75.0),
            (FRAC_PI_2, 5.0),
            (3.0 * FRAC_PI_4, 0.0),
            (PI, 0.0),
            (-PI, 0.0),
            (FRAC_PI_8, 87.5),
            (-3.0 * FRAC_PI_8, 40.0),
            (2.0 * PI + FRAC_PI_4, 75.0),
        ] {
            let got = profile.at(angle);
            assert!((got - want).abs() < 1e-9, "at {angle}: {got} != {want}");
        }
        assert_eq!(profile.at(f64::NAN), 0.0);
    }

    #[test]
    fn validate_names_the_value_out_of_range() {
        let profile = AngularProfile([1.0, 0.5, 2.0, 0.0, 0.0]);
        assert_eq!(
            profile.validate("pf_fall_off", 0.0, 1.0),
            Err(ConfigError::OutOfRange {
                field: "pf_fall_off",
                value: 2.0,
                min: 0.0,
                max: 1.0
            })
        );
        assert_eq!(
            AngularProfile::HEADING_FALL_OFF.validate("pf", 0.0, 1.0),
            Ok(())
        );
    }
}
