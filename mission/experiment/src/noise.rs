//! Noise levels of an experiment: `--noise psd=4,compass=6,slip=0.12,rotation=12,start=5` laid
//! over a scenario's own noise, and the fractions of a level that a noise sweep runs.
//!
//! # Keys
//!
//! | key | what | scenario field | bound |
//! |---|---|---|---|
//! | `psd` | PSD range noise σ, cm | `noise.psd_sd_cm` | 0-50 cm |
//! | `compass` | compass noise σ, degrees | `noise.compass_sd_deg` | 0-45° |
//! | `slip` | wheel slip σ, a fraction of the wheel's speed | `noise.wheel_slip_sd` | 0-0.5 |
//! | `start` | start position σ (cm, each axis) and heading σ (°) | `noise.start_position_sd_cm`, `noise.start_heading_sd_deg` | 0-50 cm, 0-180° |
//! | `rotation` | the largest map rotation, degrees | `map_rotation_deg`, per trial | 0-45° |
//!
//! Every key is optional; a key not given keeps the scenario's own value. The bounds are the
//! scenario loader's ([`map::bounds::check_noise`] and [`map::bounds::MAP_ROTATION_DEG`]), checked
//! by the same functions, once when the text is parsed and again on each trial's values.
//!
//! # The map rotation
//!
//! `rotation=12` does not turn every trial's map by +12°: each trial's map is turned by an angle
//! drawn uniformly in [-12°, +12°) from the trial's seed alone, so the map is "rotated up to
//! ±12°", every method of a trial meets the same rotation, and the same seed always gives the
//! same one. The draw is its own hash of the seed, apart from the simulator's noise streams, so
//! it changes none of them. A scenario's own `map_rotation_deg` (fixed) is kept when `rotation`
//! is not given. The rotation is applied as the loader applies `map_rotation_deg`: the robot's
//! map is the true graph turned by it ([`map::graph::GraphMap::rotated`]); the world is not.
//!
//! # Sweeps
//!
//! A sweep runs a level at fractions of itself ([`SWEEP_FRACTIONS`]): every standard deviation
//! and the rotation (drawn or fixed) scaled by the fraction, so at 0 there is no noise at all
//! (σ 0 everywhere, the map unturned) and trial i's rotation at fraction f is f times its
//! rotation at the full level.

use std::fmt;
use std::str::FromStr;

use driver_sim::NoiseConfig;
use map::bounds::{self, MAP_ROTATION_DEG};
use map::scenario::Scenario;
use serde_json::{Value, json};

/// The keys of `--noise`, in the order they are printed.
pub const KEYS: [&str; 5] = ["psd", "compass", "slip", "rotation", "start"];

/// The level a noise sweep runs when none is given: heavy noise, at which the scenarios have
/// been seen to fail (4 cm on the PSDs, 6° on the compass, 12 % wheel slip, the map off by up
/// to 12°).
pub const DEFAULT_SWEEP_LEVEL: &str = "psd=4,compass=6,slip=0.12,rotation=12";

/// The fractions of the level a noise sweep runs: none, a quarter, a half, three quarters, all.
pub const SWEEP_FRACTIONS: [f64; 5] = [0.0, 0.25, 0.5, 0.75, 1.0];

/// A `--noise` text as parsed: the values given, each checked against its bound.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NoiseSpec {
    /// `psd`: `noise.psd_sd_cm`, cm.
    pub psd_sd_cm: Option<f64>,
    /// `compass`: `noise.compass_sd_deg`, degrees.
    pub compass_sd_deg: Option<f64>,
    /// `slip`: `noise.wheel_slip_sd`, a fraction.
    pub wheel_slip_sd: Option<f64>,
    /// `rotation`: each trial's map rotation is drawn in ± this, degrees.
    pub rotation_max_deg: Option<f64>,
    /// `start`: `noise.start_position_sd_cm` (cm) and `noise.start_heading_sd_deg` (degrees).
    pub start_sd: Option<f64>,
}

/// Why a `--noise` text is refused. Every message names the key at fault.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum NoiseSpecError {
    /// Nothing, or an empty item between commas.
    #[error(
        "empty item in {text:?}: give comma-separated KEY=VALUE pairs, e.g. {DEFAULT_SWEEP_LEVEL}"
    )]
    Empty {
        /// The whole text.
        text: String,
    },
    /// An item without `=`.
    #[error("{item:?} has no value: write {item}=NUMBER")]
    NoValue {
        /// The item.
        item: String,
    },
    /// A key that is not one of [`KEYS`].
    #[error(
        "unknown key {key:?}: the keys are psd (PSD σ, cm), compass (compass σ, °), slip (wheel \
         slip σ, a fraction), rotation (the largest map rotation, °), start (start position σ, \
         cm, and heading σ, °)"
    )]
    UnknownKey {
        /// The key.
        key: String,
    },
    /// A key given twice.
    #[error("{key} is given twice")]
    Repeated {
        /// The key.
        key: &'static str,
    },
    /// A value that is not a number.
    #[error("{key}={value}: {value:?} is not a number")]
    NotANumber {
        /// The key.
        key: &'static str,
        /// The value as written.
        value: String,
    },
    /// A value outside the bound a scenario accepts for it.
    #[error("{key}: {message}")]
    OutOfBounds {
        /// The key.
        key: &'static str,
        /// The bound check's message, naming the scenario field and the bound.
        message: String,
    },
}

impl FromStr for NoiseSpec {
    type Err = NoiseSpecError;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let mut spec = Self::default();
        for item in text.split(',').map(str::trim) {
            if item.is_empty() {
                return Err(NoiseSpecError::Empty {
                    text: text.to_owned(),
                });
            }
            let Some((key, value)) = item.split_once('=') else {
                return Err(NoiseSpecError::NoValue {
                    item: item.to_owned(),
                });
            };
            let (key, value) = (key.trim(), value.trim());
            let Some(&key) = KEYS.iter().find(|&&known| known == key) else {
                return Err(NoiseSpecError::UnknownKey {
                    key: key.to_owned(),
                });
            };
            let number: f64 = value.parse().map_err(|_| NoiseSpecError::NotANumber {
                key,
                value: value.to_owned(),
            })?;
            let slot = match key {
                "psd" => &mut spec.psd_sd_cm,
                "compass" => &mut spec.compass_sd_deg,
                "slip" => &mut spec.wheel_slip_sd,
                "rotation" => &mut spec.rotation_max_deg,
                _ => &mut spec.start_sd,
            };
            if slot.replace(number).is_some() {
                return Err(NoiseSpecError::Repeated { key });
            }
        }
        spec.check()?;
        Ok(spec)
    }
}

impl NoiseSpec {
    /// The given values against the scenario loader's bounds, through its own checks: the noise
    /// by [`bounds::check_noise`] (keys not given stand at 0, which it accepts), the rotation by
    /// [`MAP_ROTATION_DEG`], which must also not be negative, being the size of a range.
    fn check(&self) -> Result<(), NoiseSpecError> {
        let start = self.start_sd.unwrap_or(0.0);
        let noise = NoiseConfig {
            psd_sd_cm: self.psd_sd_cm.unwrap_or(0.0),
            compass_sd_deg: self.compass_sd_deg.unwrap_or(0.0),
            start_position_sd_cm: start,
            start_heading_sd_deg: start,
            wheel_slip_sd: self.wheel_slip_sd.unwrap_or(0.0),
        };
        bounds::check_noise(&noise).map_err(|(field, message)| NoiseSpecError::OutOfBounds {
            key: key_of_field(field),
            message,
        })?;
        if let Some(rotation) = self.rotation_max_deg {
            let rotation = MAP_ROTATION_DEG.check(rotation).map_err(|problem| {
                NoiseSpecError::OutOfBounds {
                    key: "rotation",
                    message: format!("map_rotation_deg {problem}"),
                }
            })?;
            if rotation < 0.0 {
                return Err(NoiseSpecError::OutOfBounds {
                    key: "rotation",
                    message: format!(
                        "the largest rotation is {}°: each trial's is drawn within ±rotation, so \
                         it must be at least 0°",
                        bounds::number(rotation)
                    ),
                });
            }
        }
        Ok(())
    }

    /// This spec laid over `scenario`'s noise: the values given replace the scenario's, the others
    /// stay; the map rotation is drawn per trial when `rotation` is given, else it is the
    /// scenario's own (fixed).
    pub fn over(&self, scenario: &Scenario) -> NoiseLevel {
        let own = scenario.noise;
        NoiseLevel {
            noise: NoiseConfig {
                psd_sd_cm: self.psd_sd_cm.unwrap_or(own.psd_sd_cm),
                compass_sd_deg: self.compass_sd_deg.unwrap_or(own.compass_sd_deg),
                start_position_sd_cm: self.start_sd.unwrap_or(own.start_position_sd_cm),
                start_heading_sd_deg: self.start_sd.unwrap_or(own.start_heading_sd_deg),
                wheel_slip_sd: self.wheel_slip_sd.unwrap_or(own.wheel_slip_sd),
            },
            rotation: match self.rotation_max_deg {
                Some(max_deg) => Rotation::Drawn { max_deg },
                None => Rotation::Fixed {
                    deg: scenario.map_rotation_rad.to_degrees(),
                },
            },
        }
    }
}

/// `psd=4,compass=6`: the keys given, in [`KEYS`] order.
impl fmt::Display for NoiseSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let pairs: Vec<String> = [
            ("psd", self.psd_sd_cm),
            ("compass", self.compass_sd_deg),
            ("slip", self.wheel_slip_sd),
            ("rotation", self.rotation_max_deg),
            ("start", self.start_sd),
        ]
        .into_iter()
        .filter_map(|(key, value)| value.map(|v| format!("{key}={}", bounds::number(v))))
        .collect();
        f.write_str(&pairs.join(","))
    }
}

/// The `--noise` key of a `[noise]` field that [`bounds::check_noise`] names.
fn key_of_field(field: &str) -> &'static str {
    match field {
        "noise.psd_sd_cm" => "psd",
        "noise.compass_sd_deg" => "compass",
        "noise.wheel_slip_sd" => "slip",
        _ => "start",
    }
}

/// How far each trial's map is turned against the world, clockwise-positive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rotation {
    /// The same for every trial: the scenario's own `map_rotation_deg`.
    Fixed {
        /// Degrees.
        deg: f64,
    },
    /// Drawn for each trial uniformly in [-max, max) from its seed ([`rotation_draw`]).
    Drawn {
        /// The largest rotation either way, degrees.
        max_deg: f64,
    },
}

/// All the noise of a run: the simulator's noise and the map's rotation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseLevel {
    /// The simulator's noise (`[noise]`).
    pub noise: NoiseConfig,
    /// The map's rotation against the world.
    pub rotation: Rotation,
}

/// Why a noise level cannot be applied to a scenario.
#[derive(Debug, thiserror::Error)]
pub enum NoiseError {
    /// A value lies outside the bound the scenario loader sets.
    #[error("{message}")]
    OutOfBounds {
        /// The scenario field at fault (`noise.psd_sd_cm`, `map_rotation_deg`).
        key: &'static str,
        /// The bound check's message.
        message: String,
    },
    /// The simulator refuses the noisy scenario (a bound check is missing if so).
    #[error("the simulator refuses the noise: {0}")]
    Plant(#[from] driver_sim::PlantError),
}

impl NoiseLevel {
    /// No noise at all: every σ 0 and the map unturned.
    pub const NONE: Self = Self {
        noise: NoiseConfig {
            psd_sd_cm: 0.0,
            compass_sd_deg: 0.0,
            start_position_sd_cm: 0.0,
            start_heading_sd_deg: 0.0,
            wheel_slip_sd: 0.0,
        },
        rotation: Rotation::Fixed { deg: 0.0 },
    };

    /// This level with every standard deviation and the rotation multiplied by `fraction`.
    pub fn scaled(&self, fraction: f64) -> Self {
        let n = &self.noise;
        Self {
            noise: NoiseConfig {
                psd_sd_cm: n.psd_sd_cm * fraction,
                compass_sd_deg: n.compass_sd_deg * fraction,
                start_position_sd_cm: n.start_position_sd_cm * fraction,
                start_heading_sd_deg: n.start_heading_sd_deg * fraction,
                wheel_slip_sd: n.wheel_slip_sd * fraction,
            },
            rotation: match self.rotation {
                Rotation::Fixed { deg } => Rotation::Fixed {
                    deg: deg * fraction,
                },
                Rotation::Drawn { max_deg } => Rotation::Drawn {
                    max_deg: max_deg * fraction,
                },
            },
        }
    }

    /// The map rotation of the trial with `seed`, degrees: the fixed one, or its draw.
    pub fn rotation_deg(&self, seed: u64) -> f64 {
        match self.rotation {
            Rotation::Fixed { deg } => deg,
            Rotation::Drawn { max_deg } => max_deg * rotation_draw(seed),
        }
    }

    /// `scenario` as the trial with `seed` runs it at this level: its noise replaced, and its
    /// map turned by [`Self::rotation_deg`] from the true graph as the loader turns it for
    /// `map_rotation_deg`. The new values go through the loader's checks: the bounds of
    /// [`bounds::check_noise`] and [`MAP_ROTATION_DEG`], then the simulator's own, by building
    /// the plant.
    pub fn apply(&self, scenario: &Scenario, seed: u64) -> Result<Scenario, NoiseError> {
        bounds::check_noise(&self.noise)
            .map_err(|(key, message)| NoiseError::OutOfBounds { key, message })?;
        let rotation_deg = MAP_ROTATION_DEG
            .check(self.rotation_deg(seed))
            .map_err(|problem| NoiseError::OutOfBounds {
                key: "map_rotation_deg",
                message: format!("map_rotation_deg {problem}"),
            })?;
        let mut noisy = scenario.clone();
        noisy.noise = self.noise;
        noisy.map_rotation_rad = rotation_deg.to_radians();
        noisy.robot_map = noisy.layout.graph.rotated(noisy.map_rotation_rad);
        noisy.plant(0)?;
        Ok(noisy)
    }

    /// The rotation as a table cell: `±12` (drawn per trial) or `-5 fixed`, degrees.
    pub fn rotation_cell(&self) -> String {
        match self.rotation {
            Rotation::Drawn { max_deg } => format!("±{}", short(max_deg)),
            Rotation::Fixed { deg } => format!("{} fixed", short(deg)),
        }
    }

    /// The level as JSON: the `[noise]` fields and `map_rotation`, `{"drawn_within_deg": 12}` or
    /// `{"fixed_deg": 0}`.
    pub fn to_json(&self) -> Value {
        let n = &self.noise;
        json!({
            "psd_sd_cm": n.psd_sd_cm,
            "compass_sd_deg": n.compass_sd_deg,
            "wheel_slip_sd": n.wheel_slip_sd,
            "start_position_sd_cm": n.start_position_sd_cm,
            "start_heading_sd_deg": n.start_heading_sd_deg,
            "map_rotation": match self.rotation {
                Rotation::Drawn { max_deg } => json!({ "drawn_within_deg": max_deg }),
                Rotation::Fixed { deg } => json!({ "fixed_deg": deg }),
            },
        })
    }
}

/// `PSD σ 4 cm, compass σ 6°, wheel slip σ 0.12, start σ 3 cm / 3°, map rotation drawn in ±12°`.
impl fmt::Display for NoiseLevel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = &self.noise;
        write!(
            f,
            "PSD σ {} cm, compass σ {}°, wheel slip σ {}, start σ {} cm / {}°, ",
            short(n.psd_sd_cm),
            short(n.compass_sd_deg),
            short(n.wheel_slip_sd),
            short(n.start_position_sd_cm),
            short(n.start_heading_sd_deg)
        )?;
        match self.rotation {
            Rotation::Drawn { max_deg } => {
                write!(f, "map rotation drawn in ±{}° per trial", short(max_deg))
            }
            Rotation::Fixed { deg } => write!(f, "map rotation {}° (fixed)", short(deg)),
        }
    }
}

/// A number for a table: at most three decimals, no trailing zeros (`0.12`, `1.5`, `3`).
pub(crate) fn short(value: f64) -> String {
    let text = format!("{value:.3}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" {
        "0".to_owned()
    } else {
        text.to_owned()
    }
}

/// A number in [-1, 1) that depends on `seed` alone: the trial's share of the largest map
/// rotation. SplitMix64's finaliser of the seed, mixed with a constant of its own so it is
/// unrelated to the simulator's ChaCha8 streams; its top 53 bits make a uniform fraction.
pub fn rotation_draw(seed: u64) -> f64 {
    /// Marks the map rotation's draw ("map-rot" in ASCII).
    const STREAM: u64 = 0x006D_6170_2D72_6F74;
    let mut z = (seed ^ STREAM).wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    let unit = (z >> 11) as f64 / (1u64 << 53) as f64;
    2.0 * unit - 1.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use map::scenario;

    fn parse(text: &str) -> Result<NoiseSpec, NoiseSpecError> {
        text.parse()
    }

    #[test]
    fn every_key_is_read_into_its_field() {
        let spec = parse("psd=4, compass=6,slip=0.12 ,rotation=12,start=5").unwrap();
        assert_eq!(
            spec,
            NoiseSpec {
                psd_sd_cm: Some(4.0),
                compass_sd_deg: Some(6.0),
                wheel_slip_sd: Some(0.12),
                rotation_max_deg: Some(12.0),
                start_sd: Some(5.0),
            }
        );
        assert_eq!(
            spec.to_string(),
            "psd=4,compass=6,slip=0.12,rotation=12,start=5"
        );
        assert_eq!(
            parse("slip=0").unwrap(),
            NoiseSpec {
                wheel_slip_sd: Some(0.0),
                ..NoiseSpec::default()
            }
        );
        // The bounds' own ends are accepted.
        parse("psd=50,compass=45,slip=0.5,rotation=45,start=50").unwrap();
        parse(DEFAULT_SWEEP_LEVEL).unwrap();
    }

    #[test]
    fn bad_forms_are_refused_naming_the_key() {
        let cases = [
            ("", "empty item"),
            ("psd=4,", "empty item"),
            ("psd", "\"psd\" has no value"),
            ("psd=4,gyro=2", "unknown key \"gyro\""),
            ("Psd=4", "unknown key \"Psd\""),
            ("psd=4,psd=5", "psd is given twice"),
            ("start=1,start=1", "start is given twice"),
            ("compass=six", "compass=six: \"six\" is not a number"),
            ("slip=", "slip=: \"\" is not a number"),
            (
                "psd=60",
                "psd: noise.psd_sd_cm is 60: it must be at most 50 cm",
            ),
            (
                "psd=-1",
                "psd: noise.psd_sd_cm is -1: it must be at least 0 cm",
            ),
            (
                "compass=nan",
                "compass: noise.compass_sd_deg is NaN: it must be a number from 0° to 45°",
            ),
            (
                "slip=0.6",
                "slip: noise.wheel_slip_sd is 0.6: it must be at most 0.5",
            ),
            (
                "start=60",
                "start: noise.start_position_sd_cm is 60: it must be at most 50 cm",
            ),
            (
                "rotation=50",
                "rotation: map_rotation_deg is 50: it must be at most 45°",
            ),
            (
                "rotation=inf",
                "rotation: map_rotation_deg is inf: it must be a number from -45° to 45°",
            ),
            (
                "rotation=-12",
                "rotation: the largest rotation is -12°: each trial's is drawn within ±rotation, \
                 so it must be at least 0°",
            ),
        ];
        for (text, message) in cases {
            let error = parse(text).unwrap_err().to_string();
            assert!(error.starts_with(message), "{text:?}: {error}");
        }
    }

    #[test]
    fn a_spec_replaces_only_the_values_it_gives() {
        let small = scenario::load("small").unwrap();
        let level = parse("psd=4").unwrap().over(&small);
        assert_eq!(level.noise.psd_sd_cm, 4.0);
        assert_eq!(
            NoiseConfig {
                psd_sd_cm: small.noise.psd_sd_cm,
                ..level.noise
            },
            small.noise
        );
        assert_eq!(level.rotation, Rotation::Fixed { deg: 0.0 });
        let level = parse("start=5,rotation=10").unwrap().over(&small);
        assert_eq!(level.noise.start_position_sd_cm, 5.0);
        assert_eq!(level.noise.start_heading_sd_deg, 5.0);
        assert_eq!(level.rotation, Rotation::Drawn { max_deg: 10.0 });
    }

    #[test]
    fn the_rotation_is_drawn_from_the_seed_within_the_range() {
        let level = parse("rotation=12")
            .unwrap()
            .over(&scenario::load("small").unwrap());
        let draws: Vec<f64> = (1..=200).map(|seed| level.rotation_deg(seed)).collect();
        assert!(draws.iter().all(|r| (-12.0..12.0).contains(r)), "{draws:?}");
        assert!(draws.iter().any(|&r| r < -8.0) && draws.iter().any(|&r| r > 8.0));
        assert!(draws.windows(2).all(|w| w[0] != w[1]));
        // The same seed, the same rotation.
        assert_eq!(level.rotation_deg(7), level.rotation_deg(7));
        // Scaling the level scales each trial's rotation.
        let half = level.scaled(0.5);
        for seed in 1..20 {
            assert_eq!(half.rotation_deg(seed), 0.5 * level.rotation_deg(seed));
        }
    }

    #[test]
    fn scaling_scales_every_value_and_zero_is_no_noise() {
        let level = parse("psd=4,compass=6,slip=0.12,rotation=12,start=2")
            .unwrap()
            .over(&scenario::load("small").unwrap());
        let quarter = level.scaled(0.25);
        assert_eq!(quarter.noise.psd_sd_cm, 1.0);
        assert_eq!(quarter.noise.compass_sd_deg, 1.5);
        assert_eq!(quarter.noise.wheel_slip_sd, 0.03);
        assert_eq!(quarter.noise.start_position_sd_cm, 0.5);
        assert_eq!(quarter.noise.start_heading_sd_deg, 0.5);
        assert_eq!(quarter.rotation, Rotation::Drawn { max_deg: 3.0 });
        let none = level.scaled(0.0);
        assert_eq!(none.noise, NoiseLevel::NONE.noise);
        for seed in 1..10 {
            assert_eq!(none.rotation_deg(seed), 0.0);
        }
        assert_eq!(level.scaled(1.0), level);
    }

    #[test]
    fn applying_a_level_sets_the_noise_and_turns_the_robots_map() {
        let small = scenario::load("small").unwrap();
        let level = parse("psd=3,rotation=20").unwrap().over(&small);
        let seed = 5;
        let noisy = level.apply(&small, seed).unwrap();
        assert_eq!(noisy.noise, level.noise);
        let rotation = level.rotation_deg(seed).to_radians();
        assert!(rotation != 0.0);
        assert_eq!(noisy.map_rotation_rad, rotation);
        assert_eq!(noisy.robot_map, small.layout.graph.rotated(rotation));
        assert_eq!(noisy.layout, small.layout);
        // Applying is idempotent: the turn is from the true graph, not the scenario's map.
        assert_eq!(level.apply(&noisy, seed).unwrap(), noisy);
    }

    #[test]
    fn applying_refuses_values_outside_the_loaders_bounds() {
        let small = scenario::load("small").unwrap();
        let mut level = NoiseLevel::NONE;
        level.noise.wheel_slip_sd = 0.7;
        let error = level.apply(&small, 1).unwrap_err();
        assert!(
            error.to_string().starts_with("noise.wheel_slip_sd is 0.7"),
            "{error}"
        );
        let level = NoiseLevel {
            rotation: Rotation::Fixed { deg: 60.0 },
            ..NoiseLevel::NONE
        };
        let error = level.apply(&small, 1).unwrap_err();
        assert_eq!(
            error.to_string(),
            "map_rotation_deg is 60: it must be at most 45°"
        );
    }

    #[test]
    fn short_numbers_drop_trailing_zeros() {
        for (value, text) in [
            (0.0, "0"),
            (-0.0, "0"),
            (3.0, "3"),
            (0.12, "0.12"),
            (0.03, "0.03"),
            (1.5, "1.5"),
            (-4.25, "-4.25"),
        ] {
            assert_eq!(short(value), text);
        }
    }
}
