//! Avoid's parameters: [`AvoidConfig`], a scenario's `[modules.avoid]` section, with the paper's
//! defaults and the checks a configuration must pass before a module is built from it.
//!
//! Kept apart from the mechanisms that read it: it is the module's serialised surface (a
//! scenario file names these fields, each ending in its unit), and it depends on nothing else in
//! Avoid.

use crate::perception::EchoParams;
use crate::{AngularProfile, ConfigError, increasing, non_negative};
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI};

/// Avoid's thresholds and shapes. Distances in cm from the robot's centre, angles in radians.
///
/// A scenario's `[modules.avoid]` section is this struct (every key optional, unknown ones
/// refused): the field names are the file's keys, each ending in its unit (`_cm`, `_rad`,
/// `_ticks`, ...), which is how the scenario loader finds each one's bound.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct AvoidConfig {
    /// Eq. 16: below this path distance the direction is forbidden (p = -1). Paper: 20 cm.
    pub forbid_below_cm: f64,
    /// Eq. 16: the path distance at which p = 0. Paper: 25 cm.
    pub neutral_cm: f64,
    /// Eq. 16: from this path distance on p = 1. Paper: 40 cm.
    pub open_cm: f64,
    /// How far ahead along each direction the path distance looks.
    pub lookahead_cm: f64,
    /// Eq. 16 read on a direction's own PSD range is fully open from this range on (the PSD's
    /// maximum range by default).
    pub range_open_cm: f64,
    /// Eq. 16 read for the travel distance: below this the direction is forbidden.
    pub block_forbid_cm: f64,
    /// ... p = 0 at this travel distance.
    pub block_neutral_cm: f64,
    /// ... p = 1 from this travel distance on.
    pub block_open_cm: f64,
    /// Directions farther than this from the front only restrain (their p is min(p, 0)).
    pub attract_within_rad: f64,
    /// Ranges above this (and infinite ones) are read as this: the PSD's maximum range. A range
    /// at the maximum is no echo.
    pub max_range_cm: f64,
    /// The robot's radius: the room the body keeps is the path distance less this.
    pub robot_radius_cm: f64,
    /// Added to the radius for the travel distance: the gap kept when the robot stops.
    pub travel_margin_cm: f64,
    /// A neighbour this much farther than an echo (or no echo) leaves a shadow point.
    pub shadow_jump_cm: f64,
    /// How far toward the farther neighbour a shadow point lies, as a fraction of the spacing.
    pub shadow_fraction: f64,
    /// Echoes are remembered this many ticks, carried along by the motor velocities the
    /// sensor frame reports (0: no memory).
    pub memory_ticks: u64,
    /// Only echoes nearer than this are remembered.
    pub memory_range_cm: f64,
    /// An echo is fused into a remembered one that lies at most this much nearer or farther
    /// along its ray (about three and a half times the range noise of a PSD of σ = 4 cm)...
    pub fuse_depth_cm: f64,
    /// ... and at most this much to either side of the ray: the PSD's noise is in its range, not
    /// its bearing, so echoes of one spot seen from nearly the same place line up along the ray
    /// (0: no fusion, every echo is a point of its own).
    pub fuse_across_cm: f64,
    /// A fused point is the mean of its echoes, the newest weighing as much as 1/this of it at
    /// least, so it follows a remembered point's drift with the motors' error.
    pub fuse_max_echoes: usize,
    /// Subtracted from the travel distance for the TF.
    pub stop_margin_cm: f64,
    /// TF is at most this times the room the body keeps along the path (cm of TF per cm).
    pub clearance_speed_gain: f64,
    /// TF weight by angle from the front (Table 1), values in [0, 1].
    pub weight: AngularProfile,
    /// The front counts as blocked for the passing side and for claims when its travel distance
    /// is below this.
    pub reaction_cm: f64,
    /// The way counts as blocked for a pass when the body with this much to spare meets a point;
    /// the robot moves aside to pass this much farther from the obstacle (or to the middle of a
    /// narrower gap).
    pub pass_margin_cm: f64,
    /// The narrowest gap the robot passes through: 1.5 diameters of the default robot.
    pub min_gap_cm: f64,
    /// A gap that reads this much narrower than the minimum still counts as one (echo noise).
    pub gap_slack_cm: f64,
    /// A gap shows as a jump at least this wide between neighbouring echoes across the way.
    pub gap_jump_cm: f64,
    /// ... even with this many stray echoes inside it.
    pub gap_stray_echoes: usize,
    /// A blockage is at least this many echoes in the body's band...
    pub block_min_echoes: usize,
    /// ... within this much of each other along the way.
    pub block_window_cm: f64,
    /// Moving aside, the robot drives only along directions at least this far from the way.
    pub aside_min_rad: f64,
    /// Moving aside, the speed cap is this times the distance left to the line (plus the
    /// tolerance), so the robot slows onto it.
    pub aside_speed_gain: f64,
    /// On the line, the robot turns on the spot until it faces the way within this.
    pub align_tolerance_rad: f64,
    /// A gap counts only if the line through it runs clear at least this far past the
    /// blockage's face.
    pub pass_beyond_cm: f64,
    /// A pass begins only while the robot drives at least this fast...
    pub pass_min_speed_cm_s: f64,
    /// ... and turns no faster than this.
    pub pass_max_turn_rad_s: f64,
    /// Moving aside, a pass is given up once its gap has not shown for this many ticks; and,
    /// farther than [`AvoidConfig::pass_margin_cm`] from the line, a way that reads clear ends
    /// the move aside only once it has read so for longer than this.
    pub pass_shut_patience_ticks: u64,
    /// Facing the way takes at most this many ticks; then the pass goes on as it is.
    pub align_patience_ticks: u64,
    /// Moving aside, a robot within [`AvoidConfig::pass_margin_cm`] of the line that has come
    /// no nearer to it for this many ticks faces the way from where it is: the line keeps that
    /// margin beyond the body's reach of the gap's edge, and a line read a few cm off (noise,
    /// a slanted wall beside) would otherwise hold it creeping at the wall for ever.
    pub aside_patience_ticks: u64,
    /// A pass ends once its way lies farther than this from the front.
    pub pass_abandon_rad: f64,
    /// A pass ends after this many ticks, whatever it has achieved.
    pub pass_max_ticks: u64,
    /// A pass blocked ahead for more than this many ticks in a row is given up.
    pub pass_blocked_patience_ticks: u64,
    /// A new reading of the line through the gap counts only within this of where the line is
    /// expected.
    pub line_gate_cm: f64,
    /// ... and moves the line this fraction of the way toward it.
    pub line_gain: f64,
    /// Once this near the line through the gap, the robot follows the way again.
    pub pass_tolerance_cm: f64,
    /// While passing, a direction on the passing side is forbidden with less travel than this...
    pub pass_forbid_cm: f64,
    /// ... neutral with this much...
    pub pass_neutral_cm: f64,
    /// ... and fully open with this much.
    pub pass_open_cm: f64,
    /// While an obstacle ahead is being passed, the directions on the other side are restrained
    /// at least this much, in [0, 1]: a preference the other modules can still overrule.
    pub other_side_restraint: f64,
    /// The passing side is kept this many ticks after the front was last blocked.
    pub side_hold_ticks: u64,
    /// Avoid/Narrow → Rotate when the travel distance straight ahead is below this.
    pub rotate_enter_front_cm: f64,
    /// Rotate → Avoid when the travel distance straight ahead is at least this (and Eq. 16 does
    /// not forbid the front).
    pub rotate_exit_front_cm: f64,
    /// After this many ticks in Rotate a front that is merely not blocked ends the turn.
    pub rotate_patience_ticks: u64,
    /// Steering potential around the latched side in Rotate, values in [0, 1].
    pub rotate_steer_profile: AngularProfile,
    /// In Rotate, an open direction on the turning side attracts at least this much, wherever
    /// the steering profile puts it.
    pub rotate_open_floor: f64,
    /// Avoid → Narrow when both side ranges are below this.
    pub narrow_enter_side_cm: f64,
    /// Narrow → Avoid when either side range is at least this.
    pub narrow_exit_side_cm: f64,
    /// In Narrow, only directions whose path comes closer than this are forbidden.
    pub narrow_touch_cm: f64,
    /// The lookahead of the path distance in Narrow.
    pub narrow_lookahead_cm: f64,
    /// In Narrow, directions with less travel than this are forbidden.
    pub narrow_block_cm: f64,
    /// Corridor centring acts only when the walls on both sides are nearer than this.
    pub centre_walls_within_cm: f64,
    /// ... and the robot is off the middle by more than this.
    pub centre_deadband_cm: f64,
    /// ... steering fully toward the middle this far beyond the deadband.
    pub centre_span_cm: f64,
    /// Fully steering, the front's potential is multiplied by 1 - this.
    pub centre_gain: f64,
    /// The room on either side is measured beside the robot and up to this far ahead.
    pub narrow_window_cm: f64,
    /// In Narrow, the heading wanted (from the axis, toward the middle) is this at most...
    pub narrow_heading_max_rad: f64,
    /// ... reached this far off the middle, and in proportion nearer it.
    pub narrow_heading_span_cm: f64,
    /// In Narrow, the robot turns only when the heading wanted lies farther than this from its
    /// front.
    pub narrow_heading_tolerance_rad: f64,
    /// Forward preference in Narrow by angle from the front, values in [0, 1].
    pub narrow_forward_profile: AngularProfile,
}

impl AvoidConfig {
    /// The paper's thresholds (Eq. 16, Table 1) and this project's choices for the rest.
    pub const DEFAULT: Self = Self {
        forbid_below_cm: 15.0,
        neutral_cm: 20.0,
        open_cm: 40.0,
        lookahead_cm: 20.0,
        range_open_cm: 80.0,
        block_forbid_cm: 10.0,
        block_neutral_cm: 30.0,
        block_open_cm: 60.0,
        attract_within_rad: FRAC_PI_2,
        max_range_cm: 80.0,
        robot_radius_cm: 12.0,
        travel_margin_cm: 2.0,
        shadow_jump_cm: 25.0,
        shadow_fraction: 0.5,
        memory_ticks: 200,
        memory_range_cm: 80.0,
        fuse_depth_cm: 14.0,
        fuse_across_cm: 2.0,
        fuse_max_echoes: 16,
        stop_margin_cm: 5.0,
        clearance_speed_gain: 3.0,
        weight: AngularProfile([1.0, 0.75, 0.5, 0.25, 0.0]),
        reaction_cm: 60.0,
        pass_margin_cm: 6.0,
        min_gap_cm: 36.0,
        gap_slack_cm: 4.0,
        gap_jump_cm: 16.0,
        gap_stray_echoes: 2,
        block_min_echoes: 3,
        block_window_cm: 15.0,
        aside_min_rad: 30.0 * PI / 180.0,
        aside_speed_gain: 2.0,
        align_tolerance_rad: 8.0 * PI / 180.0,
        pass_beyond_cm: 30.0,
        pass_min_speed_cm_s: 5.0,
        pass_max_turn_rad_s: 0.5,
        align_patience_ticks: 40,
        aside_patience_ticks: 40,
        pass_shut_patience_ticks: 10,
        pass_abandon_rad: 110.0 * PI / 180.0,
        pass_max_ticks: 300,
        pass_blocked_patience_ticks: 20,
        line_gate_cm: 8.0,
        line_gain: 0.3,
        pass_tolerance_cm: 2.0,
        pass_forbid_cm: 3.0,
        pass_neutral_cm: 5.0,
        pass_open_cm: 15.0,
        other_side_restraint: 0.2,
        side_hold_ticks: 20,
        rotate_enter_front_cm: 7.0,
        rotate_exit_front_cm: 25.0,
        rotate_patience_ticks: 100,
        rotate_steer_profile: AngularProfile::HEADING_FALL_OFF,
        rotate_open_floor: 0.3,
        narrow_enter_side_cm: 30.0,
        narrow_exit_side_cm: 38.0,
        narrow_touch_cm: 14.0,
        narrow_lookahead_cm: 5.0,
        narrow_block_cm: 5.0,
        centre_walls_within_cm: 70.0,
        centre_deadband_cm: 3.0,
        centre_span_cm: 6.0,
        centre_gain: 0.6,
        narrow_window_cm: 30.0,
        narrow_heading_max_rad: 15.0 * PI / 180.0,
        narrow_heading_span_cm: 5.0,
        narrow_heading_tolerance_rad: 4.0 * PI / 180.0,
        narrow_forward_profile: AngularProfile::HEADING_FALL_OFF,
    };

    /// Checks every distance is finite and ≥ 0, the thresholds increase where they must, and
    /// the profiles and fractions lie in [0, 1].
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (field, value) in [
            ("forbid_below_cm", self.forbid_below_cm),
            ("neutral_cm", self.neutral_cm),
            ("open_cm", self.open_cm),
            ("lookahead_cm", self.lookahead_cm),
            ("range_open_cm", self.range_open_cm),
            ("block_forbid_cm", self.block_forbid_cm),
            ("block_neutral_cm", self.block_neutral_cm),
            ("block_open_cm", self.block_open_cm),
            ("attract_within_rad", self.attract_within_rad),
            ("max_range_cm", self.max_range_cm),
            ("robot_radius_cm", self.robot_radius_cm),
            ("travel_margin_cm", self.travel_margin_cm),
            ("shadow_jump_cm", self.shadow_jump_cm),
            ("shadow_fraction", self.shadow_fraction),
            ("memory_range_cm", self.memory_range_cm),
            ("fuse_depth_cm", self.fuse_depth_cm),
            ("fuse_across_cm", self.fuse_across_cm),
            ("stop_margin_cm", self.stop_margin_cm),
            ("clearance_speed_gain", self.clearance_speed_gain),
            ("reaction_cm", self.reaction_cm),
            ("pass_margin_cm", self.pass_margin_cm),
            ("min_gap_cm", self.min_gap_cm),
            ("gap_slack_cm", self.gap_slack_cm),
            ("gap_jump_cm", self.gap_jump_cm),
            ("block_window_cm", self.block_window_cm),
            ("aside_min_rad", self.aside_min_rad),
            ("aside_speed_gain", self.aside_speed_gain),
            ("align_tolerance_rad", self.align_tolerance_rad),
            ("pass_beyond_cm", self.pass_beyond_cm),
            ("pass_min_speed_cm_s", self.pass_min_speed_cm_s),
            ("pass_max_turn_rad_s", self.pass_max_turn_rad_s),
            ("pass_abandon_rad", self.pass_abandon_rad),
            ("line_gate_cm", self.line_gate_cm),
            ("line_gain", self.line_gain),
            ("pass_tolerance_cm", self.pass_tolerance_cm),
            ("pass_forbid_cm", self.pass_forbid_cm),
            ("pass_neutral_cm", self.pass_neutral_cm),
            ("pass_open_cm", self.pass_open_cm),
            ("other_side_restraint", self.other_side_restraint),
            ("rotate_enter_front_cm", self.rotate_enter_front_cm),
            ("rotate_exit_front_cm", self.rotate_exit_front_cm),
            ("rotate_open_floor", self.rotate_open_floor),
            ("narrow_enter_side_cm", self.narrow_enter_side_cm),
            ("narrow_exit_side_cm", self.narrow_exit_side_cm),
            ("narrow_touch_cm", self.narrow_touch_cm),
            ("narrow_lookahead_cm", self.narrow_lookahead_cm),
            ("narrow_block_cm", self.narrow_block_cm),
            ("centre_walls_within_cm", self.centre_walls_within_cm),
            ("centre_deadband_cm", self.centre_deadband_cm),
            ("centre_span_cm", self.centre_span_cm),
            ("centre_gain", self.centre_gain),
            ("narrow_window_cm", self.narrow_window_cm),
            ("narrow_heading_max_rad", self.narrow_heading_max_rad),
            ("narrow_heading_span_cm", self.narrow_heading_span_cm),
            (
                "narrow_heading_tolerance_rad",
                self.narrow_heading_tolerance_rad,
            ),
        ] {
            non_negative(field, value)?;
        }
        // Eq. 16 is read with its breakpoints in order: forbidden, then neutral, then open.
        const EQ_16: &str = "Eq. 16 forbids, then is neutral, then open as the distance grows";
        increasing(
            ("forbid_below_cm", self.forbid_below_cm),
            ("neutral_cm", self.neutral_cm),
            EQ_16,
        )?;
        increasing(
            ("neutral_cm", self.neutral_cm),
            ("open_cm", self.open_cm),
            EQ_16,
        )?;
        increasing(
            ("block_forbid_cm", self.block_forbid_cm),
            ("block_neutral_cm", self.block_neutral_cm),
            EQ_16,
        )?;
        increasing(
            ("block_neutral_cm", self.block_neutral_cm),
            ("block_open_cm", self.block_open_cm),
            EQ_16,
        )?;
        increasing(
            ("pass_forbid_cm", self.pass_forbid_cm),
            ("pass_neutral_cm", self.pass_neutral_cm),
            EQ_16,
        )?;
        increasing(
            ("pass_neutral_cm", self.pass_neutral_cm),
            ("pass_open_cm", self.pass_open_cm),
            EQ_16,
        )?;
        increasing(
            ("rotate_enter_front_cm", self.rotate_enter_front_cm),
            ("rotate_exit_front_cm", self.rotate_exit_front_cm),
            "Rotate must end farther from the wall than it begins, or it ends at once",
        )?;
        // The speed ahead falls with the travel left beyond the stop margin, so the robot only
        // approaches that margin, never reaches it: Rotate must begin before it, or the robot
        // creeps toward the wall for ever.
        increasing(
            ("stop_margin_cm", self.stop_margin_cm),
            ("rotate_enter_front_cm", self.rotate_enter_front_cm),
            "the robot only approaches the stop margin, so Rotate must begin before it",
        )?;
        increasing(
            ("narrow_enter_side_cm", self.narrow_enter_side_cm),
            ("narrow_exit_side_cm", self.narrow_exit_side_cm),
            "Narrow must end with more room than it begins, or it flickers",
        )?;
        for (field, value) in [
            ("shadow_fraction", self.shadow_fraction),
            ("other_side_restraint", self.other_side_restraint),
            ("rotate_open_floor", self.rotate_open_floor),
        ] {
            if value > 1.0 {
                return Err(ConfigError::OutOfRange {
                    field,
                    value,
                    min: 0.0,
                    max: 1.0,
                });
            }
        }
        self.weight.validate("weight", 0.0, 1.0)?;
        self.rotate_steer_profile
            .validate("rotate_steer_profile", 0.0, 1.0)?;
        self.narrow_forward_profile
            .validate("narrow_forward_profile", 0.0, 1.0)
    }

    /// What Avoid's echo memory keeps and fuses.
    pub fn echo_params(&self) -> EchoParams {
        EchoParams {
            memory_ticks: self.memory_ticks,
            memory_range_cm: self.memory_range_cm,
            max_range_cm: self.max_range(),
            fuse_depth_cm: self.fuse_depth_cm,
            fuse_across_cm: self.fuse_across_cm,
            fuse_max_echoes: self.fuse_max_echoes,
        }
    }

    /// The PSD range used: the configured maximum when it is a finite number ≥ 0.
    pub(super) fn max_range(&self) -> f64 {
        if self.max_range_cm.is_finite() {
            self.max_range_cm.max(0.0)
        } else {
            Self::DEFAULT.max_range_cm
        }
    }
}

impl Default for AvoidConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}
