//! The Compass module (paper 5.4.2): traverses a corridor by holding the desired compass heading.
//!
//! PF is maximal (1.0) toward the desired heading as seen from the robot and falls off with the
//! angular distance from it (Table 2's f_Compass row: 1.0, 0.5, 0.2, 0 at 0°, 45°, 90°, ≥ 135°).
//! TF is fixed and maximal to the front (Table 3's g_Compass row: 100, 75, 5, 0, 0 cm at 0°,
//! ±45°, ±90°, ±135°, behind).
//!
//! The desired heading is the supervisor's `control.desired_heading_rad` (a compass bearing): the
//! supervisor sets it on entering Next LM, which is the paper's "initialised to the desired
//! direction". The module has no behaviour states; its [`State`] only records whether it has a
//! heading yet.
//!
//! The heading it steers by is the compass, or with `[modules.compass.heading] compass_sd_deg`
//! set, the compass filtered by the motors' turn ([`crate::perception::HeadingFilter`]).

use crate::perception::{HeadingFilter, HeadingParams};
use crate::{AngularProfile, Behaviour, ConfigError, ModuleInput, ResetLatch, sanitise};
use frames::{ModuleId, PotentialFrame, angle_difference};
use serde::{Deserialize, Serialize};

/// Compass's shapes.
///
/// A scenario's `[modules.compass]` section (every key optional, unknown ones refused).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct CompassConfig {
    /// PF by angular distance from the desired heading, values in [0, 1].
    pub pf_fall_off: AngularProfile,
    /// TF in cm by angle from the robot's front (fixed, not turned with the heading).
    pub tf_cm: AngularProfile,
    /// The compass's and the wheels' noise, for the heading filter (off by default).
    pub heading: HeadingParams,
}

impl CompassConfig {
    /// The paper's Table 2 and Table 3 rows.
    pub const DEFAULT: Self = Self {
        pf_fall_off: AngularProfile::HEADING_FALL_OFF,
        tf_cm: AngularProfile([100.0, 75.0, 5.0, 0.0, 0.0]),
        heading: HeadingParams::DEFAULT,
    };

    /// Checks the profiles: PF values in [0, 1], TF values finite and ≥ 0.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.pf_fall_off.validate("pf_fall_off", 0.0, 1.0)?;
        self.tf_cm.validate("tf_cm", 0.0, f64::MAX)?;
        self.heading.validate()
    }
}

impl Default for CompassConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

frames::code_enum! {
    /// Compass's state code. The paper's module has no states; this records whether the supervisor
    /// has given it a heading.
    pub enum State {
        /// No control frame yet (`control.epoch == 0`): PF 0 everywhere, no claim.
        NoHeading = 0,
        /// Steering toward `control.desired_heading_rad`.
        Steering = 1,
    }
}

impl State {
    /// Name for logs and records.
    pub const fn name(self) -> &'static str {
        match self {
            Self::NoHeading => "NoHeading",
            Self::Steering => "Steering",
        }
    }
}

/// The Compass module.
#[derive(Clone, Debug)]
pub struct Compass {
    config: CompassConfig,
    state: State,
    heading: HeadingFilter,
    reset_latch: ResetLatch,
}

impl Compass {
    /// A Compass module with `config`.
    pub fn new(config: CompassConfig) -> Self {
        Self {
            config,
            state: State::NoHeading,
            heading: HeadingFilter::new(),
            reset_latch: ResetLatch::default(),
        }
    }

    /// The current state.
    pub fn state(&self) -> State {
        self.state
    }
}

/// Writes a heading potential into `pf`: `fall_off` of the angular distance between each grid
/// direction and `target_rad` (relative to the front). A non-finite target gives 0 everywhere.
pub(crate) fn heading_potential(
    grid: frames::DirectionGrid,
    target_rad: f64,
    fall_off: &AngularProfile,
    pf: &mut [f64],
) {
    for (i, p) in pf.iter_mut().enumerate() {
        *p = if target_rad.is_finite() {
            fall_off.at(grid.angle(i) - target_rad)
        } else {
            0.0
        };
    }
}

/// Writes a fixed front-maximal transform row into `tf`, scaled by `scale`.
pub(crate) fn front_transform(
    grid: frames::DirectionGrid,
    row: &AngularProfile,
    scale: f64,
    tf: &mut [f64],
) {
    for (i, g) in tf.iter_mut().enumerate() {
        *g = row.at(grid.angle(i)) * scale;
    }
}

impl Behaviour for Compass {
    fn id(&self) -> ModuleId {
        ModuleId::COMPASS
    }

    /// PF toward the desired heading relative to the (filtered) compass; claims control (SA)
    /// whenever it has a heading, i.e. once any control frame has arrived (`epoch > 0`) and the
    /// compass reads a number.
    fn step(&mut self, input: &ModuleInput<'_>) -> PotentialFrame {
        let control = input.control;
        if self.reset_latch.take(control) {
            self.reset();
        }
        let grid = input.sensors.grid();
        let mut frame = PotentialFrame::empty(ModuleId::COMPASS, grid);
        frame.header.tick = input.sensors.header.tick;
        self.state = if control.epoch > 0 {
            State::Steering
        } else {
            State::NoHeading
        };
        let heading = self.heading.update(&self.config.heading, input.sensors);
        let relative = angle_difference(heading, control.desired_heading_rad);
        let steering = self.state == State::Steering && relative.is_finite();
        if steering {
            heading_potential(grid, relative, &self.config.pf_fall_off, frame.pf_mut());
        }
        front_transform(grid, &self.config.tf_cm, 1.0, frame.tf_mut());
        frame.state = self.state.code();
        frame.claims_control = u8::from(steering);
        sanitise(&mut frame);
        frame
    }

    fn reset(&mut self) {
        self.state = State::NoHeading;
        self.heading.clear();
    }

    fn state_code(&self) -> u8 {
        self.state.code()
    }

    fn state_name(&self) -> &'static str {
        self.state.name()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use frames::{DirectionGrid, ModuleControlFrame, SensorFrame};
    use proptest::prelude::*;
    use std::f64::consts::FRAC_PI_4;

    fn step(compass_rad: f64, desired_rad: f64, grid: DirectionGrid) -> PotentialFrame {
        let mut sensors = SensorFrame::empty(grid, 80.0);
        sensors.compass_rad = compass_rad;
        sensors.header.tick = 17;
        let control = ModuleControlFrame {
            epoch: 1,
            desired_heading_rad: desired_rad,
            ..ModuleControlFrame::default()
        };
        Compass::new(CompassConfig::default()).step(&ModuleInput {
            sensors: &sensors,
            control: &control,
        })
    }

    fn assert_row(got: &[f64], want: &[f64]) {
        assert_eq!(got.len(), want.len());
        for (i, (g, w)) in got.iter().zip(want).enumerate() {
            assert!((g - w).abs() < 1e-9, "slot {i}: {g} != {w} in {got:?}");
        }
    }

    #[test]
    fn compass_reproduces_table_2_and_table_3_for_a_heading_pi_over_4_to_the_right() {
        // The same relative heading from two absolute headings: only the difference counts.
        for compass in [0.0, 2.5, -3.0] {
            let frame = step(compass, compass + FRAC_PI_4, DirectionGrid::paper());
            assert_row(frame.pf(), &[0.0, 0.0, 0.0, 0.2, 0.5, 1.0, 0.5, 0.2]);
            assert_row(frame.tf(), &[0.0, 0.0, 5.0, 75.0, 100.0, 75.0, 5.0, 0.0]);
            assert_eq!(frame.header.tick, 17);
            assert_eq!(frame.module, ModuleId::COMPASS);
            assert_eq!(frame.state, State::Steering.code());
            assert!(frame.claims());
        }
    }

    #[test]
    fn compass_without_control_has_no_opinion_and_does_not_claim() {
        let sensors = SensorFrame::empty(DirectionGrid::paper(), 80.0);
        let control = ModuleControlFrame::default();
        let mut compass = Compass::new(CompassConfig::default());
        let frame = compass.step(&ModuleInput {
            sensors: &sensors,
            control: &control,
        });
        assert!(frame.pf().iter().all(|&p| p == 0.0));
        assert!(!frame.claims());
        assert_eq!(compass.state_name(), "NoHeading");
    }

    #[test]
    fn compass_peaks_at_the_nearest_direction_on_fine_grids() {
        for n in [16, 32, 64] {
            let grid = DirectionGrid::new(n).unwrap();
            let desired = -1.0;
            let frame = step(0.3, 0.3 + desired, grid);
            let best = (0..n)
                .max_by(|&a, &b| frame.pf()[a].total_cmp(&frame.pf()[b]))
                .unwrap();
            assert_eq!(best, grid.nearest(desired), "N = {n}");
            assert!(frame.pf()[best] > 0.87, "within half a spacing of the peak");
            assert_eq!(frame.tf()[grid.front()], 100.0);
        }
    }

    #[test]
    fn state_codes_round_trip() {
        for state in State::ALL {
            assert_eq!(State::from_code(state.code()), Some(state));
        }
        assert_eq!(State::from_code(9), None);
    }

    #[test]
    fn config_parses_from_toml_and_refuses_unknown_fields() {
        let config: CompassConfig = toml::from_str("tf_cm = [90, 60, 4, 0, 0]").unwrap();
        assert_eq!(config.tf_cm.0[0], 90.0);
        assert_eq!(config.pf_fall_off, AngularProfile::HEADING_FALL_OFF);
        assert!(toml::from_str::<CompassConfig>("speed = 1").is_err());
        assert_eq!(CompassConfig::default().validate(), Ok(()));
        let bad = CompassConfig {
            pf_fall_off: AngularProfile([1.5, 0.5, 0.2, 0.0, 0.0]),
            ..CompassConfig::DEFAULT
        };
        assert!(bad.validate().is_err());
    }

    #[test]
    fn one_ticks_compass_jump_the_motors_did_not_report_moves_the_heading_steered_by_a_part_only() {
        let front_pf = |config: CompassConfig| {
            let mut compass = Compass::new(config);
            let control = ModuleControlFrame {
                epoch: 1,
                ..ModuleControlFrame::default()
            };
            let mut sensors = SensorFrame::empty(DirectionGrid::paper(), 80.0);
            let mut pf = 0.0;
            // Three ticks facing the desired heading, then a compass reading 40° off while
            // the motors report no turn: noise, not motion.
            for (tick, reading) in [(1, 0.0), (2, 0.0), (3, 0.0), (4, 40f64.to_radians())] {
                sensors.header.tick = tick;
                sensors.compass_rad = reading;
                let frame = compass.step(&ModuleInput {
                    sensors: &sensors,
                    control: &control,
                });
                pf = frame.pf()[DirectionGrid::paper().len() / 2];
            }
            pf
        };
        let filtered = front_pf(CompassConfig {
            heading: HeadingParams {
                compass_sd_deg: 4.0,
                ..HeadingParams::DEFAULT
            },
            ..CompassConfig::DEFAULT
        });
        let raw = front_pf(CompassConfig::default());
        // Unfiltered the front falls to the profile's value at 40°. Filtered, after three
        // readings of a robot standing still the jump weighs a quarter: 10°.
        assert!((raw - AngularProfile::HEADING_FALL_OFF.at(40f64.to_radians())).abs() < 1e-9);
        let at_10 = AngularProfile::HEADING_FALL_OFF.at(10f64.to_radians());
        assert!(
            (filtered - at_10).abs() < 1e-9,
            "filtered front PF {filtered}, raw {raw}"
        );
    }

    proptest! {
        #[test]
        fn compass_output_is_bounded_for_any_heading(
            compass in proptest::num::f64::ANY,
            desired in proptest::num::f64::ANY,
            n in prop::sample::select(vec![8usize, 16, 32, 64]),
        ) {
            let frame = step(compass, desired, DirectionGrid::new(n).unwrap());
            for &p in frame.pf() {
                prop_assert!((-1.0..=1.0).contains(&p));
            }
            for &g in frame.tf() {
                prop_assert!(g.is_finite() && g >= 0.0);
            }
        }
    }
}
