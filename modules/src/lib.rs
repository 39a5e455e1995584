//! The behaviour modules of pfnav (paper 5.4): Avoid, Compass and MapNavi, each a pure state
//! machine that answers one sensor tick with a potential function (PF) and a transform function
//! (TF) over the direction grid.
//!
//! A module knows nothing of the others, of iceoryx2, of clocks or files: it is a
//! [`Behaviour`] whose [`Behaviour::step`] turns a [`SensorFrame`] and the supervisor's
//! [`ModuleControlFrame`] into a [`PotentialFrame`]. The process adapters, the in-process
//! lockstep engine and the tests all drive the same code.
//!
//! Units: PSD ranges and TF values are in cm (TF is a free distance; the composer drives at
//! v = K_v·G*(θ)), angles in radians, relative to the robot's front and clockwise-positive.
//! Every module works on any grid the frame names (8, 16, 32, 64 directions): the paper's
//! 8-direction tables are interpolated by angle ([`AngularProfile`]).
//!
//! Every output is total: PF in [-1, 1], TF finite and ≥ 0, never NaN, whatever the sensors say.
//!
//! # Examples
//!
//! Compass reproduces the paper's Table 2 and 3 rows for a desired heading π/4 to the right:
//!
//! ```
//! use frames::{DirectionGrid, ModuleControlFrame, SensorFrame};
//! use modules::{Behaviour, Compass, CompassConfig, ModuleInput};
//!
//! let sensors = SensorFrame::empty(DirectionGrid::paper(), 80.0);
//! let control = ModuleControlFrame {
//!     epoch: 1,
//!     desired_heading_rad: std::f64::consts::FRAC_PI_4,
//!     ..ModuleControlFrame::default()
//! };
//! let mut compass = Compass::new(CompassConfig::default());
//! let frame = compass.step(&ModuleInput { sensors: &sensors, control: &control });
//! let pf: Vec<f64> = frame.pf().iter().map(|p| (p * 100.0).round() / 100.0).collect();
//! assert_eq!(pf, [0.0, 0.0, 0.0, 0.2, 0.5, 1.0, 0.5, 0.2]);
//! assert_eq!(frame.tf(), &[0.0, 0.0, 5.0, 75.0, 100.0, 75.0, 5.0, 0.0]);
//! assert!(frame.claims());
//! ```

pub mod avoid;
pub mod compass;
pub mod mapnavi;
pub mod perception;
mod profile;

use frames::{ModuleControlFrame, ModuleId, PotentialFrame, SensorFrame};

pub use avoid::{Avoid, AvoidConfig, PassPhase, State as AvoidState};
pub use compass::{Compass, CompassConfig, State as CompassState};
pub use mapnavi::{MapNavi, MapNaviConfig, MissionStateCodes, State as MapNaviState};
pub use profile::AngularProfile;

/// What a module reads at one tick: the sensors it answers and the supervisor's latest control.
#[derive(Clone, Copy, Debug)]
pub struct ModuleInput<'a> {
    /// The sensor frame of the tick being answered; its grid is the grid of the answer.
    pub sensors: &'a SensorFrame,
    /// The latest control frame from the mission supervisor (default, epoch 0, before any).
    pub control: &'a ModuleControlFrame,
}

/// A behaviour module: a pure state machine stepped once per sensor tick. This is the one way
/// to write a module: the in-process engine steps it (`mission::engine`), and in a process run
/// `launch::node::run_module` does the whole node protocol around it (ports, ready, generation,
/// control, status). A module a scenario names (`[[mission.modules]]`) is built by a
/// `mission::registry::Registry` from the scenario's parameters; see `examples/wall-follow` for
/// a module of one file (a plug-in reaches this trait through the module SDK, `pfnav-sdk`).
///
/// `Send`, so that an engine can run on a worker thread (experiments); `Debug`, so that it shows
/// in an engine's dump.
pub trait Behaviour: Send + std::fmt::Debug {
    /// The module's slot: the one its scenario declares (`[[mission.modules]]`), 0-2 for the
    /// built-in modules. Its frames carry it.
    fn id(&self) -> ModuleId;

    /// Answers one sensor tick: header.tick = sensors.header.tick; sequence/generation/stamp are
    /// left 0 (the process adapter fills them).
    fn step(&mut self, input: &ModuleInput<'_>) -> PotentialFrame;

    /// Drops all state (a restart or a control reset).
    fn reset(&mut self);

    /// Current state code (the value written to [`PotentialFrame::state`]).
    fn state_code(&self) -> u8;

    /// Name of the current state, for logs and records.
    fn state_name(&self) -> &'static str;
}

/// Why a module configuration was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// A distance, angle or count that must be a finite number ≥ 0 is not.
    #[error("{field} is {value}: it must be a finite number ≥ 0")]
    NotFiniteNonNegative {
        /// The field's name.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// Two thresholds that must increase strictly do not.
    #[error("{lower} ({lower_value}) must be less than {upper} ({upper_value}): {why}")]
    NotIncreasing {
        /// The field that must be the smaller.
        lower: &'static str,
        /// Its value.
        lower_value: f64,
        /// The field that must be the larger.
        upper: &'static str,
        /// Its value.
        upper_value: f64,
        /// What the module relies on the order for.
        why: &'static str,
    },
    /// A profile holds a value outside its allowed range.
    #[error("{field} holds {value}: its values must lie in [{min}, {max}]")]
    OutOfRange {
        /// The field's name.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// Smallest allowed value.
        min: f64,
        /// Largest allowed value.
        max: f64,
    },
}

/// Checks that `value` is finite and ≥ 0.
fn non_negative(field: &'static str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::NotFiniteNonNegative { field, value })
    }
}

/// Checks that `lower < upper` (both already known to be finite); `why` says what relies on it.
fn increasing(
    lower: (&'static str, f64),
    upper: (&'static str, f64),
    why: &'static str,
) -> Result<(), ConfigError> {
    if lower.1 < upper.1 {
        Ok(())
    } else {
        Err(ConfigError::NotIncreasing {
            lower: lower.0,
            lower_value: lower.1,
            upper: upper.0,
            upper_value: upper.1,
            why,
        })
    }
}

/// Remembers which control `reset` request was honoured, so that a request is acted on once
/// although every later frame of the same epoch still carries the flag. It survives
/// [`Behaviour::reset`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct ResetLatch {
    handled_epoch: Option<u64>,
}

impl ResetLatch {
    /// Whether `control` asks for a reset not yet honoured; marks it honoured.
    fn take(&mut self, control: &ModuleControlFrame) -> bool {
        if control.reset == 0 || self.handled_epoch == Some(control.epoch) {
            return false;
        }
        self.handled_epoch = Some(control.epoch);
        true
    }
}

/// The last line of defence of every `step`: PF clamped to [-1, 1], TF to [0, ∞), NaN to 0, so
/// that no sensor or configuration oddity can leak a non-number to the composer.
fn sanitise(frame: &mut PotentialFrame) {
    for p in frame.pf_mut() {
        *p = if p.is_nan() { 0.0 } else { p.clamp(-1.0, 1.0) };
    }
    for g in frame.tf_mut() {
        *g = if g.is_finite() { g.max(0.0) } else { 0.0 };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reset_request_is_honoured_once_per_epoch() {
        let mut latch = ResetLatch::default();
        let mut control = ModuleControlFrame {
            epoch: 3,
            reset: 1,
            ..ModuleControlFrame::default()
        };
        assert!(latch.take(&control));
        assert!(!latch.take(&control));
        control.epoch = 4;
        assert!(latch.take(&control));
        control.reset = 0;
        control.epoch = 5;
        assert!(!latch.take(&control));
    }

    #[test]
    fn sanitise_clamps_and_removes_nan() {
        let mut frame =
            PotentialFrame::empty(ModuleId::AVOID, frames::DirectionGrid::new(4).unwrap());
        frame.pf_mut().copy_from_slice(&[f64::NAN, 2.0, -3.0, 0.5]);
        frame
            .tf_mut()
            .copy_from_slice(&[f64::NAN, f64::INFINITY, -1.0, 7.0]);
        sanitise(&mut frame);
        assert_eq!(frame.pf(), &[0.0, 1.0, -1.0, 0.5]);
        assert_eq!(frame.tf(), &[0.0, 0.0, 0.0, 7.0]);
    }
}
