//! The composer's typed configuration: the method, the defuzzifier, and the speed law's gains and
//! limits (Eq. 15).

use crate::method::{AngleMean, Defuzz, Method};

/// Everything `compose` needs besides the modules' frames.
///
/// The speed law is v = K_v φ clamped to [0, `max_speed_cm_s`] and ω = K_ω θ clamped to
/// ±`max_turn_rad_s`. φ is in the TF's unit (cm of safe free distance), so K_v in 1/s turns it
/// into cm/s: with K_v = 0.5 the robot covers half its safe distance per second.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ComposerConfig {
    /// How activations combine.
    pub method: Method,
    /// How θ is read off F*.
    pub defuzz: Defuzz,
    /// How directions are averaged (the paper's linear mean by default).
    pub mean: AngleMean,
    /// K_v in 1/s: forward speed in cm/s per cm of φ.
    pub k_v: f64,
    /// K_ω in 1/s: turning rate in rad/s per rad of θ.
    pub k_omega: f64,
    /// Forward speed limit in cm/s (≥ 0).
    pub max_speed_cm_s: f64,
    /// Turning rate limit in rad/s (≥ 0), either way.
    pub max_turn_rad_s: f64,
}

impl ComposerConfig {
    /// The defaults: PF, BADD with λ = 20, linear mean, K_v = 0.5/s, K_ω = 1.5/s, 30 cm/s,
    /// 2 rad/s.
    pub const DEFAULT: Self = Self {
        method: Method::Pf,
        defuzz: Defuzz::paper(),
        mean: AngleMean::Linear,
        k_v: 0.5,
        k_omega: 1.5,
        max_speed_cm_s: 30.0,
        max_turn_rad_s: 2.0,
    };

    /// The defaults with another method.
    pub const fn with_method(method: Method) -> Self {
        Self {
            method,
            ..Self::DEFAULT
        }
    }

    /// Checks that every number is usable: gains and limits finite and ≥ 0, λ finite and ≥ 0.
    /// `compose` never fails or produces NaN on a bad configuration (it reads NaN as 0), but a
    /// loader should refuse one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let fields = [
            ("k_v", self.k_v),
            ("k_omega", self.k_omega),
            ("max_speed_cm_s", self.max_speed_cm_s),
            ("max_turn_rad_s", self.max_turn_rad_s),
        ];
        if let Defuzz::Badd { lambda } = self.defuzz {
            check("lambda", lambda)?;
        }
        for (field, value) in fields {
            check(field, value)?;
        }
        Ok(())
    }
}

/// The composer's tunable numbers, as a scenario's `[composer]` section gives them (every key
/// optional, unknown ones refused); the method and the defuzzifier are the run's choice
/// (`--method`), so they are not here. The defaults are [`ComposerConfig::DEFAULT`]'s.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct ComposerParams {
    /// BADD's exponent λ (Eq. 10), dimensionless; unused with MOM.
    pub lambda: f64,
    /// K_v in 1/s: forward speed in cm/s per cm of φ.
    pub k_v: f64,
    /// K_ω in 1/s: turning rate in rad/s per rad of θ.
    pub k_omega: f64,
    /// Forward speed limit in cm/s; none: the one the caller gives (the robot's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_speed_cm_s: Option<f64>,
    /// Turning rate limit in rad/s; none: the one the caller gives (the robot's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_turn_rad_s: Option<f64>,
    /// How directions are averaged.
    pub mean: AngleMean,
}

impl ComposerParams {
    /// [`ComposerConfig::DEFAULT`]'s numbers, the limits left to the caller.
    pub const DEFAULT: Self = Self {
        lambda: Defuzz::PAPER_LAMBDA,
        k_v: ComposerConfig::DEFAULT.k_v,
        k_omega: ComposerConfig::DEFAULT.k_omega,
        max_speed_cm_s: None,
        max_turn_rad_s: None,
        mean: ComposerConfig::DEFAULT.mean,
    };

    /// `base` with these numbers: λ replaces BADD's (MOM has none), the limits replace
    /// `base`'s where given.
    pub fn apply(&self, base: ComposerConfig) -> ComposerConfig {
        ComposerConfig {
            defuzz: match base.defuzz {
                Defuzz::Badd { .. } => Defuzz::Badd {
                    lambda: self.lambda,
                },
                Defuzz::Mom => Defuzz::Mom,
            },
            mean: self.mean,
            k_v: self.k_v,
            k_omega: self.k_omega,
            max_speed_cm_s: self.max_speed_cm_s.unwrap_or(base.max_speed_cm_s),
            max_turn_rad_s: self.max_turn_rad_s.unwrap_or(base.max_turn_rad_s),
            ..base
        }
    }

    /// These numbers with the limits filled in from `base` where none are given: what a run
    /// with `base`'s limits composes with.
    pub fn resolved(&self, max_speed_cm_s: f64, max_turn_rad_s: f64) -> Self {
        Self {
            max_speed_cm_s: Some(self.max_speed_cm_s.unwrap_or(max_speed_cm_s)),
            max_turn_rad_s: Some(self.max_turn_rad_s.unwrap_or(max_turn_rad_s)),
            ..*self
        }
    }
}

impl Default for ComposerParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

fn check(field: &'static str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::NotFiniteNonNegative { field, value })
    }
}

impl Default for ComposerConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Why a [`ComposerConfig`] was refused.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// A gain, limit or λ that is negative, infinite or NaN.
    #[error("{field} is {value}: it must be a finite number ≥ 0")]
    NotFiniteNonNegative {
        /// The field's name.
        field: &'static str,
        /// Its value.
        value: f64,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_configuration_is_valid_and_follows_the_paper() {
        let config = ComposerConfig::default();
        assert_eq!(config.validate(), Ok(()));
        assert_eq!(config.method, Method::Pf);
        assert_eq!(config.defuzz, Defuzz::Badd { lambda: 20.0 });
    }

    #[test]
    fn default_params_change_nothing_and_given_ones_replace_the_numbers() {
        for base in [
            ComposerConfig::DEFAULT,
            ComposerConfig {
                defuzz: Defuzz::Mom,
                max_speed_cm_s: 12.0,
                ..ComposerConfig::DEFAULT
            },
        ] {
            assert_eq!(ComposerParams::DEFAULT.apply(base), base);
        }
        let params = ComposerParams {
            lambda: 5.0,
            k_v: 0.8,
            max_turn_rad_s: Some(1.0),
            mean: AngleMean::Circular,
            ..ComposerParams::DEFAULT
        };
        let config = params.apply(ComposerConfig::DEFAULT);
        assert_eq!(config.defuzz, Defuzz::Badd { lambda: 5.0 });
        assert_eq!((config.k_v, config.k_omega), (0.8, 1.5));
        assert_eq!((config.max_speed_cm_s, config.max_turn_rad_s), (30.0, 1.0));
        assert_eq!(config.mean, AngleMean::Circular);
        let mom = ComposerConfig {
            defuzz: Defuzz::Mom,
            ..ComposerConfig::DEFAULT
        };
        assert_eq!(params.apply(mom).defuzz, Defuzz::Mom);
        let resolved = params.resolved(20.0, 2.0);
        assert_eq!(
            (resolved.max_speed_cm_s, resolved.max_turn_rad_s),
            (Some(20.0), Some(1.0))
        );
    }

    #[test]
    fn a_negative_gain_or_nan_lambda_is_refused_by_name() {
        let config = ComposerConfig {
            k_v: -1.0,
            ..ComposerConfig::DEFAULT
        };
        assert_eq!(
            config.validate().unwrap_err().to_string(),
            "k_v is -1: it must be a finite number ≥ 0"
        );
        let config = ComposerConfig {
            defuzz: Defuzz::Badd { lambda: f64::NAN },
            ..ComposerConfig::DEFAULT
        };
        assert!(matches!(
            config.validate(),
            Err(ConfigError::NotFiniteNonNegative {
                field: "lambda",
                ..
            })
        ));
    }
}
