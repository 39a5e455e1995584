//! The physical bounds of every number a scenario or drawing gives, and of the files read: the one
//! list the scenario loader checks, so that nothing it accepts is refused later by the simulator
//! or the mission, and nothing absurd (a noise of 1e300 cm, a 1e300 cm corridor) gets through.
//!
//! Each bound is closed and says why it is where it is. A value outside it is refused with the
//! bound in the message:
//!
//! ```text
//! scenario.toml: line 12, column 13: noise.psd_sd_cm is 1e300: it must be at most 50 cm
//! ```
//!
//! The bounds are wider than any robot of the paper's kind needs and narrower than what would
//! make the numbers meaningless (a sensor noise larger than the sensor's range) or the work
//! unbounded (a drawing of a million rows). Bounds that tie two values together (a near zone
//! inside the observable radius, a corridor wider than the robot) are checked by the loader
//! beside these ([`crate::scenario`]).

pub use crate::format::number;
use crate::options::DrawingOptions;
use crate::params::{Parameters, SECTIONS};
use composer::ComposerParams;
use driver_sim::{NoiseConfig, RobotConfig};
use frames::{MAX_DIRECTIONS, TickPeriod};
use modules::{ConfigError, MissionStateCodes};
use std::f64::consts::PI;
use std::fmt;

/// A refused value: the key at fault (dotted, `noise.psd_sd_cm`) and what is wrong with it, in a
/// message that names the key.
pub type Refusal = (&'static str, String);

/// A closed range of a physical quantity, in `unit`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bound {
    /// The smallest value allowed.
    pub min: f64,
    /// The largest value allowed.
    pub max: f64,
    /// The unit, as messages print it after a number (`cm`, `°`; empty for a plain ratio).
    pub unit: &'static str,
}

impl Bound {
    /// The range `min` to `max` (both allowed) of a quantity in `unit`.
    pub const fn new(min: f64, max: f64, unit: &'static str) -> Self {
        Self { min, max, unit }
    }

    /// `value` if it lies within the bound; else what is wrong, as `is 1e300: it must be at
    /// most 50 cm` (the caller puts the key in front).
    pub fn check(&self, value: f64) -> Result<f64, String> {
        let is = number(value);
        if value.is_nan() || value.is_infinite() {
            Err(format!(
                "is {is}: it must be a number from {} to {}",
                self.quantity(self.min),
                self.quantity(self.max)
            ))
        } else if value < self.min {
            Err(format!(
                "is {is}: it must be at least {}",
                self.quantity(self.min)
            ))
        } else if value > self.max {
            Err(format!(
                "is {is}: it must be at most {}",
                self.quantity(self.max)
            ))
        } else {
            Ok(value)
        }
    }

    /// `value` with the unit, as messages print it.
    fn quantity(&self, value: f64) -> String {
        match self.unit {
            "" => number(value),
            "°" => format!("{}°", number(value)),
            unit => format!("{} {unit}", number(value)),
        }
    }
}

impl fmt::Display for Bound {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} to {}", number(self.min), self.quantity(self.max))
    }
}

/// Checks each `(key, value, bound)`; the first value outside its bound is refused.
fn within(values: &[(&'static str, f64, Bound)]) -> Result<(), Refusal> {
    for &(key, value, bound) in values {
        bound
            .check(value)
            .map_err(|problem| (key, format!("{key} {problem}")))?;
    }
    Ok(())
}

/// Whether a drawing's sizes lie within their bounds, the near zone inside the observable
/// radius and a corridor at most [`MAX_CORRIDOR_CELLS`] cells wide.
pub fn check_options(options: &DrawingOptions) -> Result<(), Refusal> {
    within(&[
        ("cell_cm", options.cell_cm, CELL_CM),
        (
            "corridor_width_cm",
            options.corridor_width_cm,
            CORRIDOR_WIDTH_CM,
        ),
        ("obstacle_cm", options.obstacle_cm, OBSTACLE_CM),
        (
            "landmark_observable_cm",
            options.landmark_observable_cm,
            LANDMARK_OBSERVABLE_CM,
        ),
        (
            "landmark_near_cm",
            options.landmark_near_cm,
            LANDMARK_NEAR_CM,
        ),
    ])?;
    if options.corridor_width_cm > MAX_CORRIDOR_CELLS * options.cell_cm {
        return Err((
            "corridor_width_cm",
            format!(
                "corridor_width_cm is {}: it must be at most {MAX_CORRIDOR_CELLS} cells of {} cm \
                 (cell_cm), {} cm: corridors are drawn one character wide",
                number(options.corridor_width_cm),
                number(options.cell_cm),
                number(MAX_CORRIDOR_CELLS * options.cell_cm)
            ),
        ));
    }
    if options.landmark_near_cm >= options.landmark_observable_cm {
        return Err((
            "landmark_near_cm",
            format!(
                "landmark_near_cm is {}: the near zone must be smaller than the observable \
                 radius landmark_observable_cm ({} cm)",
                number(options.landmark_near_cm),
                number(options.landmark_observable_cm)
            ),
        ));
    }
    Ok(())
}

/// Whether a robot lies within its bounds: every limit below, a direction count the grid takes
/// (even, 4 to 64), the wheels under the body, and PSD ranges in order that reach beyond the
/// body. Everything the simulator refuses in a robot is refused here first.
pub fn check_robot(robot: &RobotConfig) -> Result<(), Refusal> {
    within(&[
        ("robot.radius_cm", robot.radius_cm, RADIUS_CM),
        ("robot.wheel_base_cm", robot.wheel_base_cm, WHEEL_BASE_CM),
        ("robot.max_speed_cm_s", robot.max_speed_cm_s, MAX_SPEED_CM_S),
        (
            "robot.max_accel_cm_s2",
            robot.max_accel_cm_s2,
            MAX_ACCEL_CM_S2,
        ),
        ("robot.max_turn_rad_s", robot.max_turn_rad_s, MAX_TURN_RAD_S),
        (
            "robot.max_turn_accel_rad_s2",
            robot.max_turn_accel_rad_s2,
            MAX_TURN_ACCEL_RAD_S2,
        ),
        (
            "robot.psd_min_range_cm",
            robot.psd_min_range_cm,
            PSD_MIN_RANGE_CM,
        ),
        (
            "robot.psd_max_range_cm",
            robot.psd_max_range_cm,
            PSD_MAX_RANGE_CM,
        ),
    ])?;
    if frames::DirectionGrid::new(robot.directions).is_err() {
        return Err((
            "robot.directions",
            format!(
                "robot.directions is {}: it must be an even count from 4 to {MAX_DIRECTIONS} (one \
                 PSD per direction of the grid, straight ahead among them)",
                robot.directions
            ),
        ));
    }
    let diameter = 2.0 * robot.radius_cm;
    if robot.wheel_base_cm > diameter {
        return Err((
            "robot.wheel_base_cm",
            format!(
                "robot.wheel_base_cm is {}: the wheels are under the robot, so it must be at most \
                 its diameter, {} cm (robot.radius_cm {} cm)",
                number(robot.wheel_base_cm),
                number(diameter),
                number(robot.radius_cm)
            ),
        ));
    }
    if robot.psd_min_range_cm >= robot.psd_max_range_cm {
        return Err((
            "robot.psd_min_range_cm",
            format!(
                "robot.psd_min_range_cm is {}: it must be less than robot.psd_max_range_cm ({} cm)",
                number(robot.psd_min_range_cm),
                number(robot.psd_max_range_cm)
            ),
        ));
    }
    if robot.psd_max_range_cm <= robot.radius_cm {
        return Err((
            "robot.psd_max_range_cm",
            format!(
                "robot.psd_max_range_cm is {}: it must reach beyond the robot's body, more than \
                 robot.radius_cm ({} cm)",
                number(robot.psd_max_range_cm),
                number(robot.radius_cm)
            ),
        ));
    }
    Ok(())
}

/// Whether every noise standard deviation lies within its bound (each may be 0).
pub fn check_noise(noise: &NoiseConfig) -> Result<(), Refusal> {
    within(&[
        ("noise.psd_sd_cm", noise.psd_sd_cm, PSD_SD_CM),
        ("noise.compass_sd_deg", noise.compass_sd_deg, COMPASS_SD_DEG),
        (
            "noise.start_position_sd_cm",
            noise.start_position_sd_cm,
            START_POSITION_SD_CM,
        ),
        (
            "noise.start_heading_sd_deg",
            noise.start_heading_sd_deg,
            START_HEADING_SD_DEG,
        ),
        ("noise.wheel_slip_sd", noise.wheel_slip_sd, WHEEL_SLIP_SD),
    ])
}

// ---- The drawing -------------------------------------------------------------------------------

/// A drawing cell, cm: 5 cm to 5 m. Finer than 5 cm, one character is less than the smallest
/// robot's radius and a drawing of a building runs to thousands of columns; coarser than 5 m, a
/// landmark is placed no better than 2.5 m from where it stands, farther than its sensor sees.
pub const CELL_CM: Bound = Bound::new(5.0, 500.0, "cm");

/// A corridor's free width, cm: 10 cm to 10 m (a hall). It must also be wider than the robot
/// (checked with the robot) and at most [`MAX_CORRIDOR_CELLS`] cells.
pub const CORRIDOR_WIDTH_CM: Bound = Bound::new(10.0, 1000.0, "cm");

/// A corridor is at most this many drawing cells wide. Corridors are drawn one character wide,
/// and parallel ones need more than their width of blank cells between them; beyond 10 cells
/// the drawing no longer looks like the place, and the spacing check, which looks that many
/// cells around every drawn cell, would grow with the square of the ratio.
pub const MAX_CORRIDOR_CELLS: f64 = 10.0;

/// An obstacle's side (`obstacle_cm`, and each side of a listed obstacle's `size_cm`), cm: 1 cm
/// to 10 m, the widest corridor. Whether it fits where it stands is the obstacle check's
/// business ([`crate::obstacle`]).
pub const OBSTACLE_CM: Bound = Bound::new(1.0, 1000.0, "cm");

/// A listed obstacle's offset from its cell or landmark, each axis, cm: at most 10 m either way.
/// An obstacle is placed by the nearest cell or landmark; one farther away is better named by
/// a nearer cell.
pub const OFFSET_CM: Bound = Bound::new(-1000.0, 1000.0, "cm");

/// The landmark sensor's reach (`landmark_observable_cm`), cm: 10 cm to 10 m. Beyond, a landmark
/// would be seen from other corridors; the start must also lie within it of the path's first
/// landmark.
pub const LANDMARK_OBSERVABLE_CM: Bound = Bound::new(10.0, 1000.0, "cm");

/// The near zone (`landmark_near_cm`), cm: 1 cm up to, and less than, the observable radius.
pub const LANDMARK_NEAR_CM: Bound = Bound::new(1.0, 1000.0, "cm");

/// Rows of a drawing (its lines, comment lines and the blank lines around it not counted).
/// With [`MAX_DRAWING_COLUMNS`] it bounds the parser's grid to a million cells: the parser holds
/// at most 16 MB for any text (8 MB measured for the widest grid, `tests/allocation.rs`), and
/// its checks take a second or two in a debug build. 1000 cells are 50 m at the default 50 cm,
/// 5 km at the coarsest cell.
pub const MAX_DRAWING_ROWS: usize = 1000;

/// Columns of a drawing (characters of its widest row, comments cut). See [`MAX_DRAWING_ROWS`].
pub const MAX_DRAWING_COLUMNS: usize = 1000;

/// Obstacles of a scenario, drawn and listed together. The gap check compares every pair of
/// obstacles in a corridor (cubic in their number); 200 is more than a corridor map of 35
/// landmarks can hold with a way past each.
pub const MAX_OBSTACLES: usize = 200;

/// The largest scenario or drawing file read, bytes (1 MiB), checked before it is read: a full
/// drawing of [`MAX_DRAWING_ROWS`] × [`MAX_DRAWING_COLUMNS`] fits, and loading the largest file
/// holds at most 64 MB (9 MB measured, `tests/allocation.rs`). A larger file is refused with
/// its size, having allocated nothing for its contents.
pub const MAX_FILE_BYTES: u64 = 1 << 20;

// ---- The scenario ------------------------------------------------------------------------------

/// The robot's map error (`map_rotation_deg`): at most 45° either way. Corridors meet at right
/// angles, so beyond 45° a drawn direction lies nearer another corridor's true direction than
/// its own and the map no longer says which way to go.
pub const MAP_ROTATION_DEG: Bound = Bound::new(-45.0, 45.0, "°");

/// The start's compass heading (`start.heading_deg`): one turn either way (it is wrapped).
pub const START_HEADING_DEG: Bound = Bound::new(-360.0, 360.0, "°");

/// The longest run (`max_steps`), s: an hour of robot time. A robot that has not arrived within
/// an hour is stuck, and a run's trace and record grow with it.
pub const MAX_RUN_S: u64 = 3_600;

/// Steps a run may take (`max_steps`) at `tick` periods: 1 to an hour of them ([`MAX_RUN_S`];
/// 72,000 of 50 ms).
pub fn max_steps(tick: TickPeriod) -> std::ops::RangeInclusive<u64> {
    1..=MAX_RUN_S * 1_000_000_000 / tick.ns()
}

/// The tick period (`timing.tick_ms`), ms: 1 (a 1 kHz loop) to 50, the paper's.
pub const TICK_MS: std::ops::RangeInclusive<u64> = TickPeriod::MIN_MS..=TickPeriod::MAX_MS;

// ---- The robot (driver_sim::RobotConfig) -------------------------------------------------------

/// Body radius, cm: 2 cm to 1 m (a robot 4 cm to 2 m across).
pub const RADIUS_CM: Bound = Bound::new(2.0, 100.0, "cm");

/// Distance between the wheels, cm: 1 cm up to the robot's diameter (the wheels are under the
/// body, checked with the radius) and at most 2 m.
pub const WHEEL_BASE_CM: Bound = Bound::new(1.0, 200.0, "cm");

/// Forward speed limit, cm/s: 1 cm/s to 2 m/s. At 2 m/s the robot moves 10 cm a tick of 50 ms,
/// well inside its sensors' range, so Avoid sees a wall several ticks before it is reached.
pub const MAX_SPEED_CM_S: Bound = Bound::new(1.0, 200.0, "cm/s");

/// Forward acceleration limit, cm/s²: 1 cm/s² to 10 m/s², about 1 g: a wheeled robot does not
/// accelerate harder without its wheels slipping.
pub const MAX_ACCEL_CM_S2: Bound = Bound::new(1.0, 1000.0, "cm/s²");

/// Turning rate limit, rad/s: 0.1 to 10 (a turn in 0.6 s; 29° a tick).
pub const MAX_TURN_RAD_S: Bound = Bound::new(0.1, 10.0, "rad/s");

/// Turning acceleration limit, rad/s²: 0.1 to 100.
pub const MAX_TURN_ACCEL_RAD_S2: Bound = Bound::new(0.1, 100.0, "rad/s²");

/// A PSD's minimum range (`psd_min_range_cm`), cm: 1 cm up to, and less than, its maximum range.
pub const PSD_MIN_RANGE_CM: Bound = Bound::new(1.0, 1000.0, "cm");

/// A PSD's maximum range (`psd_max_range_cm`), cm: up to 10 m, an ultrasonic ranger's reach,
/// and beyond the robot's body (checked with the radius).
pub const PSD_MAX_RANGE_CM: Bound = Bound::new(1.0, 1000.0, "cm");

// ---- The noise (driver_sim::NoiseConfig); every standard deviation may be 0 -------------------

/// PSD range noise, standard deviation, cm: at most 50 cm. More than half a corridor's width of
/// noise on an 80 cm reading says nothing about where the wall is.
pub const PSD_SD_CM: Bound = Bound::new(0.0, 50.0, "cm");

/// Compass noise, standard deviation, degrees: at most 45°, beyond which the compass cannot tell
/// one corridor from the next (they meet at right angles).
pub const COMPASS_SD_DEG: Bound = Bound::new(0.0, 45.0, "°");

/// Start position noise, standard deviation per axis, cm: at most 50 cm, half the default
/// corridor. (The simulator keeps the noisy start clear of the walls whatever the draw.)
pub const START_POSITION_SD_CM: Bound = Bound::new(0.0, 50.0, "cm");

/// Start heading noise, standard deviation, degrees: at most 180°, a heading drawn anywhere.
pub const START_HEADING_SD_DEG: Bound = Bound::new(0.0, 180.0, "°");

/// Wheel slip, standard deviation of each wheel's relative speed error: at most 0.5 (50 %).
/// Already at 0.5 a wheel commanded forward turns backward in one step in 40 (a slip below -1
/// is two standard deviations away).
pub const WHEEL_SLIP_SD: Bound = Bound::new(0.0, 0.5, "");

// ---- The parameters ([modules.*], [composer]; crate::params) ----------------------------------
//
// A module's keys are its configuration's field names, which end in their unit: the unit gives
// the bound (`module_parameter_bound`), so no second list of fields is kept here; a test checks
// that every field of every module has one.

/// A module's distance (`_cm`, and each value of a TF row `tf_cm`), cm: 0 to 10 m, the reach of
/// the longest-ranging sensor a robot may have (`PSD_MAX_RANGE_CM`).
pub const PARAM_DISTANCE_CM: Bound = Bound::new(0.0, 1000.0, "cm");

/// A module's angle from the front (`_rad`), radians: 0 to π, straight behind.
pub const PARAM_ANGLE_RAD: Bound = Bound::new(0.0, PI, "rad");

/// A module's count of ticks (`_ticks`): 0 to 72,000, an hour of 50 ms ticks, the longest run
/// at the paper's period ([`max_steps`]).
pub const PARAM_TICKS: Bound = Bound::new(0.0, 72_000.0, "ticks");

/// A module's speed (`_cm_s`), cm/s: 0 to 2 m/s, the fastest robot (`MAX_SPEED_CM_S`).
pub const PARAM_SPEED_CM_S: Bound = Bound::new(0.0, 200.0, "cm/s");

/// A module's turning rate (`_rad_s`), rad/s: 0 to 10, the fastest turn (`MAX_TURN_RAD_S`).
pub const PARAM_TURN_RAD_S: Bound = Bound::new(0.0, 10.0, "rad/s");

/// A module's count of echoes (`_echoes`): 0 to 2048, what Avoid's echo memory holds.
pub const PARAM_ECHOES: Bound = Bound::new(0.0, 2048.0, "echoes");

/// A fraction or a grade (`_fraction`, `_restraint`, `_floor`, `_scale`, a `_gain` that is not
/// a speed gain, and every value of a profile: `weight`, `_profile`, `_fall_off`): 0 to 1.
pub const PARAM_FRACTION: Bound = Bound::new(0.0, 1.0, "");

/// A speed cap per cm of room (`_speed_gain`), cm of TF per cm: 0 to 20. At 20 the cap stops
/// binding within a centimetre of room of the default 30 cm/s robot (K_v = 0.5).
pub const PARAM_SPEED_GAIN: Bound = Bound::new(0.0, 20.0, "");

/// BADD's λ (`composer.lambda`): 0 (the plain mean of the admissible directions) to 100.
/// Beyond, a direction at 95 % of the best weighs under 0.6 %: BADD is MOM in all but name.
pub const LAMBDA: Bound = Bound::new(0.0, 100.0, "");

/// K_v and K_ω (`composer.k_v`, `composer.k_omega`), 1/s: 0 to 20, one per tick of 50 ms (the
/// longest period). Beyond, the robot would cover more than its safe distance φ, or turn past θ,
/// in one tick of it.
pub const GAIN_PER_S: Bound = Bound::new(0.0, 1e9 / TickPeriod::DEFAULT.ns() as f64, "1/s");

/// The bound of a module's key, by the unit its name ends in; `None` for a name this list does
/// not know (a test checks that no module field is left without one).
pub fn module_parameter_bound(key: &str) -> Option<Bound> {
    let fraction = [
        "_fraction",
        "_restraint",
        "_floor",
        "_scale",
        "_profile",
        "_fall_off",
    ];
    if key.ends_with("_speed_gain") {
        Some(PARAM_SPEED_GAIN)
    } else if key == "weight" || key.ends_with("_gain") || fraction.iter().any(|f| key.ends_with(f))
    {
        Some(PARAM_FRACTION)
    } else if key.ends_with("_cm_s") {
        Some(PARAM_SPEED_CM_S)
    } else if key.ends_with("_rad_s") {
        Some(PARAM_TURN_RAD_S)
    } else if key.ends_with("_cm") {
        Some(PARAM_DISTANCE_CM)
    } else if key.ends_with("_rad") {
        Some(PARAM_ANGLE_RAD)
    } else if key.ends_with("_ticks") {
        Some(PARAM_TICKS)
    } else if key.ends_with("_echoes") {
        Some(PARAM_ECHOES)
    } else {
        None
    }
}

/// A refused parameter: the keys at fault, dotted (`modules.avoid.stop_margin_cm`; a rule
/// between two names both, the file's place is that of the first it writes), and what is wrong.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParameterRefusal {
    /// The keys concerned, the one at fault first.
    pub keys: Vec<String>,
    /// What is wrong, naming the key and the allowed range or rule.
    pub message: String,
}

/// Whether every parameter lies within its bound, the rules between a module's fields hold (its
/// own `validate`), MapNavi's mission state codes are the mission's, and the composer's limits
/// lie within the robot's.
pub fn check_parameters(params: &Parameters, robot: &RobotConfig) -> Result<(), ParameterRefusal> {
    let refuse = |keys: Vec<String>, message: String| ParameterRefusal { keys, message };
    for (section, table) in params.tables(robot).iter().take(3) {
        check_by_unit(section, table)?;
    }
    if params.modules.mapnavi.mission_states != MissionStateCodes::DEFAULT {
        let key = "modules.mapnavi.mission_states".to_owned();
        return Err(refuse(
            vec![key.clone()],
            format!(
                "{key}: the supervisor's mission state codes are the mission's own, not a \
                 parameter: leave them out"
            ),
        ));
    }
    let modules = &params.modules;
    for (section, result) in [
        (SECTIONS[0], modules.avoid.validate()),
        (SECTIONS[1], modules.compass.validate()),
        (SECTIONS[2], modules.mapnavi.validate()),
    ] {
        if let Err(error) = result {
            let keys = match &error {
                ConfigError::NotIncreasing { lower, upper, .. } => {
                    vec![format!("{section}.{lower}"), format!("{section}.{upper}")]
                }
                ConfigError::NotFiniteNonNegative { field, .. }
                | ConfigError::OutOfRange { field, .. } => vec![format!("{section}.{field}")],
            };
            return Err(refuse(keys, format!("{section}: {error}")));
        }
    }
    check_composer(&params.composer, robot)
        .map_err(|(key, message)| refuse(vec![key.into()], message))
}

/// Whether every number of `table`, the section `section` (`modules.avoid`, `modules.fifth`),
/// lies within the bound its key's unit gives ([`module_parameter_bound`]; a key without a unit
/// is not bounded here), alone or as each value of an array. The built-in modules' sections and
/// those of the modules of the user's own are checked alike.
pub fn check_by_unit(section: &str, table: &toml::Table) -> Result<(), ParameterRefusal> {
    let refuse = |keys: Vec<String>, message: String| ParameterRefusal { keys, message };
    for (key, value) in table {
        let dotted = format!("{section}.{key}");
        let Some(bound) = module_parameter_bound(key) else {
            continue;
        };
        let number = |value: &toml::Value| match value {
            toml::Value::Float(x) => Some(*x),
            toml::Value::Integer(n) => Some(*n as f64),
            _ => None,
        };
        if let toml::Value::Array(items) = value {
            if let Some(problem) = items
                .iter()
                .filter_map(number)
                .find_map(|x| bound.check(x).err())
            {
                // "is 2: it must be at most 1" → "holds 2: each value must be at most 1".
                let (is, rule) = problem.split_once(": it ").unwrap_or((&problem, ""));
                let holds = is.replacen("is ", "holds ", 1);
                return Err(refuse(
                    vec![dotted.clone()],
                    format!("{dotted} {holds}: each value {rule}"),
                ));
            }
        } else if let Some(x) = number(value) {
            bound
                .check(x)
                .map_err(|problem| refuse(vec![dotted.clone()], format!("{dotted} {problem}")))?;
        }
    }
    Ok(())
}

/// Whether the composer's numbers lie within their bounds and its limits within the robot's.
fn check_composer(params: &ComposerParams, robot: &RobotConfig) -> Result<(), Refusal> {
    within(&[
        ("composer.lambda", params.lambda, LAMBDA),
        ("composer.k_v", params.k_v, GAIN_PER_S),
        ("composer.k_omega", params.k_omega, GAIN_PER_S),
    ])?;
    let limits = [
        (
            "composer.max_speed_cm_s",
            params.max_speed_cm_s,
            MAX_SPEED_CM_S,
            "robot.max_speed_cm_s",
            robot.max_speed_cm_s,
            "cm/s",
        ),
        (
            "composer.max_turn_rad_s",
            params.max_turn_rad_s,
            MAX_TURN_RAD_S,
            "robot.max_turn_rad_s",
            robot.max_turn_rad_s,
            "rad/s",
        ),
    ];
    for (key, value, bound, robot_key, robot_value, unit) in limits {
        let Some(value) = value else { continue };
        within(&[(key, value, bound)])?;
        if value > robot_value {
            return Err((
                key,
                format!(
                    "{key} is {}: it must be at most the robot's {robot_key} ({} {unit}), which \
                     the simulator holds the robot to anyway",
                    number(value),
                    number(robot_value)
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each value against its bound and the message it must give (`ok` when accepted).
    #[test]
    fn a_value_outside_its_bound_is_refused_with_the_bound_in_the_message() {
        let check = |bound: Bound, value: f64| match bound.check(value) {
            Ok(_) => "ok".to_owned(),
            Err(message) => message,
        };
        let cases = [
            (PSD_SD_CM, 1e300, "is 1e300: it must be at most 50 cm"),
            (PSD_SD_CM, -1.0, "is -1: it must be at least 0 cm"),
            (
                PSD_SD_CM,
                f64::NAN,
                "is NaN: it must be a number from 0 cm to 50 cm",
            ),
            (
                PSD_SD_CM,
                f64::INFINITY,
                "is inf: it must be a number from 0 cm to 50 cm",
            ),
            (PSD_SD_CM, 0.0, "ok"),
            (PSD_SD_CM, 50.0, "ok"),
            (CELL_CM, 1e300, "is 1e300: it must be at most 500 cm"),
            (CELL_CM, 4.5, "is 4.5: it must be at least 5 cm"),
            (CELL_CM, 1e-7, "is 1e-7: it must be at least 5 cm"),
            (COMPASS_SD_DEG, 90.0, "is 90: it must be at most 45°"),
            (MAP_ROTATION_DEG, -46.0, "is -46: it must be at least -45°"),
            (WHEEL_SLIP_SD, 2.0, "is 2: it must be at most 0.5"),
            (MAX_SPEED_CM_S, 0.0, "is 0: it must be at least 1 cm/s"),
        ];
        for (bound, value, expected) in cases {
            assert_eq!(check(bound, value), expected, "{value} against {bound}");
        }
    }

    /// Every key of every module's configuration has a bound by its unit, and the defaults lie
    /// within them: a new field with a name this list does not know fails here, not silently.
    #[test]
    fn every_module_parameter_has_a_bound_and_the_defaults_pass() {
        let params = Parameters::default();
        let robot = RobotConfig::default();
        let mut keys = 0;
        for (section, table) in params.tables(&robot).iter().take(3) {
            for (key, value) in table {
                if value.is_table() {
                    continue;
                }
                keys += 1;
                assert!(
                    module_parameter_bound(key).is_some(),
                    "{section}.{key} has no bound: name it by its unit or add one"
                );
            }
        }
        assert!(keys > 60, "{keys}");
        assert_eq!(check_parameters(&params, &robot), Ok(()));
        assert_eq!(
            module_parameter_bound("clearance_speed_gain"),
            Some(PARAM_SPEED_GAIN)
        );
        assert_eq!(module_parameter_bound("centre_gain"), Some(PARAM_FRACTION));
        assert_eq!(
            module_parameter_bound("pass_min_speed_cm_s"),
            Some(PARAM_SPEED_CM_S)
        );
        assert_eq!(module_parameter_bound("colour"), None);
    }

    #[test]
    fn numbers_print_plainly_unless_huge_or_tiny() {
        let cases = [
            (50.0, "50"),
            (-1.5, "-1.5"),
            (0.0, "0"),
            (123456789.0, "123456789"),
            (1e9, "1e9"),
            (-2.5e300, "-2.5e300"),
            (0.00001, "1e-5"),
            (f64::NAN, "NaN"),
            (f64::NEG_INFINITY, "-inf"),
        ];
        for (value, expected) in cases {
            assert_eq!(number(value), expected);
        }
    }

    /// Every bound lies inside what the simulator itself accepts (positive, finite limits;
    /// noise finite and not negative), so a scenario the bounds accept the plant accepts.
    #[test]
    fn every_robot_and_noise_bound_lies_inside_what_the_simulator_accepts() {
        for bound in [
            RADIUS_CM,
            WHEEL_BASE_CM,
            MAX_SPEED_CM_S,
            MAX_ACCEL_CM_S2,
            MAX_TURN_RAD_S,
            MAX_TURN_ACCEL_RAD_S2,
            PSD_MIN_RANGE_CM,
            PSD_MAX_RANGE_CM,
            CELL_CM,
            CORRIDOR_WIDTH_CM,
            OBSTACLE_CM,
            LANDMARK_OBSERVABLE_CM,
            LANDMARK_NEAR_CM,
        ] {
            assert!(bound.min > 0.0 && bound.max.is_finite(), "{bound}");
        }
        for bound in [
            PSD_SD_CM,
            COMPASS_SD_DEG,
            START_POSITION_SD_CM,
            START_HEADING_SD_DEG,
            WHEEL_SLIP_SD,
        ] {
            assert!(bound.min == 0.0 && bound.max.is_finite(), "{bound}");
        }
    }
}
