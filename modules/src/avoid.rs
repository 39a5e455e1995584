//! The Avoid module (paper 5.4.1, Fig. 6): keeps the robot off walls and obstacles using its PSD
//! ranges, in three states: Avoid, Rotate (wall ahead) and Narrow (walls on both sides).
//!
//! # What Avoid sees
//!
//! Each PSD that reads less than its maximum range gives an *echo*: a point of some surface, in
//! the robot's frame. Between two neighbouring rays Avoid cannot see; where the nearer of two
//! neighbours is much nearer ([`AvoidConfig::shadow_jump_cm`]), the nearer surface is assumed to
//! reach [`AvoidConfig::shadow_fraction`] of the way toward the other ray (a *shadow point*): an
//! obstacle's corner hides there. From the echoes and shadow points, for every direction θ_i:
//!
//! - the **path distance** d_i: the smallest distance from a point to the robot's path over the
//!   next [`AvoidConfig::lookahead_cm`] along θ_i (the segment from the centre to lookahead ahead;
//!   points behind the start do not count). Eq. 16's "distance x to an obstacle" is read as this
//!   distance, so a direction is as good as the room the robot keeps while it drives that way for
//!   about a second. With no lookahead it is the plain distance to the nearest echo; with one,
//!   a wall the robot converges on, or an obstacle ahead, lowers the directions that lead there
//!   before the robot is on top of them.
//! - the **travel distance** h_i: how far the robot's centre can travel along θ_i before its body
//!   (a disc of [`AvoidConfig::robot_radius_cm`] plus [`AvoidConfig::travel_margin_cm`]) touches a
//!   point.
//!
//! # PF
//!
//! - **Avoid**: p_i = Eq. 16 of d_i with the paper's breakpoints (-1 below 20 cm, 0 at 25 cm, 1 from
//!   40 cm). In a 100 cm corridor the front reads 1, the diagonals about 0.7 and the sides about
//!   0.3: graded, as the paper's Table 2 row is, so the other modules still have a say. Directions
//!   farther than [`AvoidConfig::attract_within_rad`] from the front keep only the restraint part,
//!   min(p, 0): open space behind never attracts, a wall behind still restrains (Table 2: 0 at -π
//!   and 3π/4, -1 at -3π/4).
//!
//!   *Passing side.* When the body's path straight ahead is blocked within
//!   [`AvoidConfig::reaction_cm`] (an obstacle genuinely ahead), the two ways around it may look
//!   alike, and a defuzzifier would average them into the obstacle. Avoid then latches the side
//!   that is more open (larger sum of path distances; a tie passes left) and multiplies the
//!   activations on the other side of the front by [`AvoidConfig::other_side_scale`]: a preference,
//!   not a veto, so the other modules can still choose the other side when they want it enough.
//!   The latch holds while the front stays blocked and [`AvoidConfig::side_hold_ticks`] after.
//! - **Rotate**: the front and every direction not yet open (path distance below Eq. 16's
//!   forbidding distance, or travel below [`AvoidConfig::rotate_exit_front_cm`], the same
//!   thresholds that end the state) are forbidden; the others get a steering potential centred on
//!   the latched side (±π/2). Nothing may pull the robot into the wall, and the composer's
//!   maximum lies on the turning side, so the robot turns (TF is 0: on the spot).
//! - **Narrow**: the breakpoints shrink to the gap: only directions whose path (over
//!   [`AvoidConfig::narrow_lookahead_cm`]) comes within [`AvoidConfig::narrow_touch_cm`] are
//!   forbidden; the others get a forward preference (1 ahead, falling off as a heading potential).
//!   The side with more room keeps its preference, the other side's is multiplied by
//!   [`AvoidConfig::other_side_scale`], so the robot drifts toward the middle of the gap.
//!
//! # TF
//!
//! The travel distance less [`AvoidConfig::stop_margin_cm`], capped by
//! [`AvoidConfig::clearance_speed_gain`] times the room the body keeps along the path (d_i less the
//! robot's radius), times the weight W(θ_i) of Table 1 (1 ahead, 0.75, 0.5, 0.25, 0 behind; linear
//! in |θ| on finer grids). The robot slows where it passes close to things, and stops before it
//! touches them. In Rotate, TF is 0 everywhere: the robot turns on the spot.
//!
//! # Transitions (at most one per tick, on that tick's readings)
//!
//! - Avoid → Rotate when the travel distance straight ahead is below
//!   [`AvoidConfig::rotate_enter_front_cm`]; Avoid → Narrow when the left and right ranges are
//!   both below [`AvoidConfig::narrow_enter_side_cm`].
//! - Rotate → Avoid once the front is open: travel at least
//!   [`AvoidConfig::rotate_exit_front_cm`] and a path distance Eq. 16 does not forbid. After
//!   [`AvoidConfig::rotate_patience_ticks`] in Rotate (a full turn found nothing that open), a
//!   front that is merely not blocked (travel at least twice the entry threshold) is enough.
//! - Narrow → Rotate on a blocked front (as from Avoid); Narrow → Avoid when either side reaches
//!   [`AvoidConfig::narrow_exit_side_cm`].
//!
//! # Claims (subsumption baseline)
//!
//! Avoid claims control in Rotate and Narrow, and in Avoid when an obstacle is genuinely ahead:
//! the body's path straight ahead is blocked within [`AvoidConfig::reaction_cm`], or Eq. 16 forbids
//! the front.

use crate::perception::{EchoMemory, EchoParams, MEMORY_POINTS, Point, finite_or_zero};
use crate::{
    AngularProfile, Behaviour, ConfigError, ModuleInput, ResetLatch, increasing, non_negative,
    sanitise,
};
use frames::{
    DirectionGrid, MAX_DIRECTIONS, ModuleId, PotentialFrame, TICK_SECONDS, Tick, angle_difference,
    wrap_angle,
};
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI};

/// Tolerance for comparing grid angles with configured angles.
const ANGLE_EPSILON: f64 = 1e-9;

/// Echoes and shadow points: at most one echo and two shadow points per direction.
const MAX_POINTS: usize = 3 * MAX_DIRECTIONS;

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
    /// Moving aside, a pass is given up once its gap has not shown for this many ticks.
    pub pass_shut_patience_ticks: u64,
    /// Facing the way takes at most this many ticks; then the pass goes on as it is.
    pub align_patience_ticks: u64,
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
    /// In Narrow, the robot steers toward the middle once it is off it by more than this.
    pub narrow_centre_deadband_cm: f64,
    /// ... and steers fully toward the middle when off by the deadband plus this.
    pub narrow_centre_span_cm: f64,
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
        narrow_centre_deadband_cm: 0.5,
        narrow_centre_span_cm: 2.0,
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
            ("narrow_centre_deadband_cm", self.narrow_centre_deadband_cm),
            ("narrow_centre_span_cm", self.narrow_centre_span_cm),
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

    /// Eq. 16: the potential of a direction whose obstacle distance is `distance_cm`, in [-1, 1].
    pub fn range_potential(&self, distance_cm: f64) -> f64 {
        eq_16(
            distance_cm,
            self.forbid_below_cm,
            self.neutral_cm,
            self.open_cm,
        )
    }

    /// The potential of a direction whose path keeps `path_cm` from every point and whose
    /// travel distance is `travel_cm`: the smaller of Eq. 16 read for each.
    pub fn direction_potential(&self, path_cm: f64, travel_cm: f64, range_cm: f64) -> f64 {
        let beside = self.range_potential(path_cm);
        let ahead = eq_16(
            travel_cm,
            self.block_forbid_cm,
            self.block_neutral_cm,
            self.block_open_cm,
        );
        // The paper's reading of Eq. 16, on the PSD's own range, scaled so that only nothing in
        // reach is fully open: in a corridor the front reads 1, the diagonals less, the sides
        // less still (Table 2's grading), and a fuzzy combination is not saturated everywhere.
        let seen = eq_16(
            range_cm,
            self.forbid_below_cm,
            self.neutral_cm,
            self.range_open_cm.max(self.neutral_cm + 1e-9),
        );
        beside.min(ahead).min(seen)
    }

    /// Table 1: the TF weight W(θ) in [0, 1].
    pub fn weight_at(&self, angle_rad: f64) -> f64 {
        self.weight.at(angle_rad).clamp(0.0, 1.0)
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
    fn max_range(&self) -> f64 {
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

/// Eq. 16 with breakpoints `forbid` < `neutral` < `open`: -1 below `forbid`, linear to 0 at
/// `neutral` and to 1 at `open`, 1 beyond. NaN reads as -1.
fn eq_16(x: f64, forbid: f64, neutral: f64, open: f64) -> f64 {
    let p = if x.is_nan() || x < forbid {
        -1.0
    } else if x < neutral {
        (x - neutral) / (neutral - forbid)
    } else if x < open {
        (x - neutral) / (open - neutral)
    } else {
        1.0
    };
    p.clamp(-1.0, 1.0)
}

/// Avoid's states (Fig. 6).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum State {
    /// Basic obstacle avoidance.
    Avoid,
    /// A wall ahead: turn on the spot toward the more open side.
    Rotate,
    /// Walls on both sides: pass straight through.
    Narrow,
}

impl State {
    /// Every state, in code order.
    pub const ALL: [Self; 3] = [Self::Avoid, Self::Rotate, Self::Narrow];

    /// The code written to [`PotentialFrame::state`].
    pub const fn code(self) -> u8 {
        match self {
            Self::Avoid => 0,
            Self::Rotate => 1,
            Self::Narrow => 2,
        }
    }

    /// The state for a frame code.
    pub const fn from_code(code: u8) -> Option<Self> {
        match code {
            0 => Some(Self::Avoid),
            1 => Some(Self::Rotate),
            2 => Some(Self::Narrow),
            _ => None,
        }
    }

    /// Name for logs and records.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Avoid => "Avoid",
            Self::Rotate => "Rotate",
            Self::Narrow => "Narrow",
        }
    }
}

/// A side of the robot: the sign of the angles on it (left is negative).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Side {
    /// Negative angles.
    Left,
    /// Positive angles.
    Right,
}

impl Side {
    /// ±π/2.
    pub fn angle_rad(self) -> f64 {
        match self {
            Self::Left => -FRAC_PI_2,
            Self::Right => FRAC_PI_2,
        }
    }

    /// Whether `angle_rad` lies strictly on this side (neither ahead nor behind).
    fn contains(self, angle_rad: f64) -> bool {
        match self {
            Self::Left => angle_rad < -ANGLE_EPSILON && angle_rad > ANGLE_EPSILON - PI,
            Self::Right => angle_rad > ANGLE_EPSILON && angle_rad < PI - ANGLE_EPSILON,
        }
    }
}

/// An obstacle being passed. The way that was blocked is held relative to the front and turned
/// with the motors (like the remembered echoes), so it stays the same way while the robot turns
/// to go around.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Passing {
    /// The side the robot passes on, as seen looking along the way.
    side: Side,
    /// The way that was blocked, relative to the front, rad.
    way_rad: f64,
    /// The last tick the way was blocked.
    last_blocked: Tick,
    /// The tick the pass began.
    started: Tick,
    /// The tick the current phase began.
    phase_since: Tick,
    /// Consecutive ticks the gap has not shown (noise hides it now and then).
    shut_ticks: u64,
    /// Consecutive ticks the way ahead has been blocked (travel below the Rotate threshold).
    blocked_ticks: u64,
    /// This tick's plan, while the way is blocked: how far to move aside.
    plan: Option<PassPlan>,
    /// The last plan seen, kept over a tick or two in which noise hides the gap.
    last_plan: PassPlan,
    /// Where the pass stands.
    phase: PassPhase,
}

/// The steps of a pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PassPhase {
    /// Moving aside (state Avoid): onto the line through the gap, at a good angle, stopping on
    /// it.
    Aside,
    /// Turning on the spot (state Rotate) to face the way again, on the line.
    Align,
    /// Following the way past the obstacle (state Narrow in a narrow gap, else Avoid).
    Through,
}

/// What lies beside the way on one side.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Gap {
    /// Nothing blocks the way.
    Open,
    /// Something blocks it; the plan moves the robot into the gap beside it.
    Beside(PassPlan),
    /// Something blocks it and leaves no gap wide enough on this side.
    Shut,
}

/// How to get past the obstacle blocking the way: move aside (perpendicular to the way) onto the
/// line that runs through the gap beside it, then follow the way.
#[derive(Clone, Copy, Debug, PartialEq)]
struct PassPlan {
    /// Signed distance from the robot to that line, cm, positive to the right of the way.
    shift_cm: f64,
    /// Width of the gap, cm (infinite when nothing bounds it).
    gap_cm: f64,
}

/// The Avoid module.
#[derive(Clone, Debug)]
pub struct Avoid {
    config: AvoidConfig,
    state: State,
    /// The side Rotate turns toward.
    rotate_side: Side,
    /// The tick Rotate was entered.
    rotate_since: Tick,
    /// The obstacle being passed, if any.
    passing: Option<Passing>,
    memory: Box<EchoMemory>,
    reset_latch: ResetLatch,
    /// The room measured at the last step, for displays.
    last_room: Room,
}

/// The median of at most a few hundred values (the middle one of an odd count, the mean of the
/// two middle ones of an even count); NaN when there are none.
fn median(values: impl Iterator<Item = f64>) -> f64 {
    let mut sorted = [0.0; 256];
    let mut count = 0;
    for value in values {
        if count < sorted.len() {
            sorted[count] = value;
            count += 1;
        }
    }
    let sorted = &mut sorted[..count];
    sorted.sort_by(f64::total_cmp);
    match count {
        0 => f64::NAN,
        n if n % 2 == 1 => sorted[n / 2],
        n => (sorted[n / 2 - 1] + sorted[n / 2]) / 2.0,
    }
}

/// What Avoid derives from one tick's PSD ranges.
struct Readings {
    /// The turn the motors made since the last tick, rad, and the time since it, s.
    turned_rad: f64,
    dt_s: f64,
    /// The motor velocities of the last step.
    motor_v_cm_s: f64,
    motor_omega_rad_s: f64,
    grid: DirectionGrid,
    /// Sanitised ranges in cm: NaN and negatives read 0, large values the PSD maximum.
    ranges: [f64; MAX_DIRECTIONS],
    /// This tick's echoes, then its shadow points.
    points: [Point; MAX_POINTS],
    point_count: usize,
    /// How many of `points` are echoes.
    echo_count: usize,
}

/// The room on either side of the robot's heading, beside it and a little ahead.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Room {
    /// The smallest distance to a point on the left, cm.
    left_cm: f64,
    /// The smallest distance to a point on the right, cm.
    right_cm: f64,
}

impl Readings {
    fn new(config: &AvoidConfig, input: &ModuleInput<'_>, memory: &mut EchoMemory) -> Self {
        let grid = input.sensors.grid();
        let n = grid.len();
        let max_range = config.max_range();
        let mut ranges = [0.0; MAX_DIRECTIONS];
        for (slot, &x) in ranges.iter_mut().zip(input.sensors.ranges()) {
            *slot = if x.is_nan() {
                0.0
            } else {
                x.clamp(0.0, max_range)
            };
        }
        let dt_s = memory.last_tick().map_or(0.0, |last| {
            input.sensors.header.tick.saturating_sub(last) as f64
        }) * TICK_SECONDS;
        let turned_rad = memory.update(&config.echo_params(), input.sensors, &mut ranges[..n]);
        let mut readings = Self {
            turned_rad,
            dt_s,
            motor_v_cm_s: finite_or_zero(input.sensors.motor_v_cm_s),
            motor_omega_rad_s: finite_or_zero(input.sensors.motor_omega_rad_s),
            grid,
            ranges,
            points: [Point::default(); MAX_POINTS],
            point_count: 0,
            echo_count: 0,
        };
        let is_echo = |x: f64| x < max_range;
        let spacing = grid.spacing_rad();
        for (i, &x) in ranges[..n].iter().enumerate() {
            if is_echo(x) {
                readings.push(Point::at(x, grid.angle(i)));
            }
        }
        readings.echo_count = readings.point_count;
        for i in 0..n {
            let x = ranges[i];
            if !is_echo(x) {
                continue;
            }
            let angle = grid.angle(i);
            for (neighbour, sign) in [((i + n - 1) % n, -1.0), ((i + 1) % n, 1.0)] {
                let other = ranges[neighbour];
                if !is_echo(other) || other > x + config.shadow_jump_cm {
                    let shadow = angle + sign * spacing * config.shadow_fraction;
                    readings.push(Point::at(x, shadow));
                }
            }
        }
        readings
    }

    /// The room on either side of the heading: the nearest point to the left and to the right
    /// among those beside the robot (within its radius behind the centre) and up to
    /// `window_cm` ahead.
    fn room(
        &self,
        memory: &EchoMemory,
        axis_rad: f64,
        radius_cm: f64,
        window_cm: f64,
        max_range: f64,
    ) -> Room {
        let mut room = Room {
            left_cm: max_range,
            right_cm: max_range,
        };
        let (cos, sin) = (axis_rad.cos(), axis_rad.sin());
        for point in self.all_points(memory) {
            let along = point.x * cos + point.y * sin;
            let across = point.y * cos - point.x * sin;
            if along < -radius_cm || along > window_cm {
                continue;
            }
            if across < 0.0 {
                room.left_cm = room.left_cm.min(-across);
            } else {
                room.right_cm = room.right_cm.min(across);
            }
        }
        room
    }

    /// Whether this tick's ray nearest `point`'s bearing (within half a spacing) reached past it.
    fn sees_through(&self, point: Point) -> bool {
        let distance = point.x.hypot(point.y);
        let bearing = point.y.atan2(point.x);
        let i = self.grid.nearest(bearing);
        angle_difference(self.grid.angle(i), bearing).abs()
            <= self.grid.spacing_rad() / 2.0 + ANGLE_EPSILON
            && self.ranges[i] > distance
    }

    /// The echoes only: this tick's and the remembered ones (no guessed shadow points).
    fn echoes<'a>(&'a self, memory: &'a EchoMemory) -> impl Iterator<Item = &'a Point> {
        self.points[..self.echo_count].iter().chain(memory.points())
    }

    /// [`Readings::echoes`], each with how many echoes it stands for: 1 for this tick's, the
    /// fused count for a remembered one. A blockage is recognised by its echoes, and a face the
    /// robot has seen for many ticks is one fused point of many echoes.
    fn weighted_echoes<'a>(
        &'a self,
        memory: &'a EchoMemory,
    ) -> impl Iterator<Item = (&'a Point, usize)> {
        self.points[..self.echo_count]
            .iter()
            .map(|point| (point, 1))
            .chain(memory.weighted_points())
    }

    /// The points to keep clear of: this tick's echoes and shadow points, and the remembered
    /// echoes.
    fn all_points<'a>(&'a self, memory: &'a EchoMemory) -> impl Iterator<Item = &'a Point> {
        self.points().iter().chain(memory.points())
    }

    fn push(&mut self, point: Point) {
        if self.point_count < MAX_POINTS {
            self.points[self.point_count] = point;
            self.point_count += 1;
        }
    }

    fn points(&self) -> &[Point] {
        &self.points[..self.point_count]
    }

    fn direction(&self, i: usize) -> (f64, f64) {
        let angle = self.grid.angle(i);
        (angle.cos(), angle.sin())
    }

    /// The smallest distance from a point to the path from the centre to `lookahead_cm` along
    /// θ_i (points behind the start do not count); `max_range` when none is near.
    #[cfg(test)]
    fn path_distance(
        &self,
        memory: &EchoMemory,
        i: usize,
        lookahead_cm: f64,
        max_range: f64,
    ) -> f64 {
        let direction = self.direction(i);
        let mut nearest = max_range;
        for point in self.all_points(memory) {
            let (along, across) = point.relative_to(direction);
            if along < -ANGLE_EPSILON {
                continue;
            }
            if along <= lookahead_cm {
                nearest = nearest.min(across);
            }
        }
        nearest
    }

    /// [`Readings::path_distance`] and [`Readings::travel_distance`] (kept as the reference, for
    /// the tests) of every direction of the grid at once, into `path` and `travel` (which hold `max_range` on entry): the same
    /// arithmetic for each point and direction, but each point is loaded once for every direction
    /// instead of once per direction and measure, and the inner loop over directions has no
    /// branch, so the compiler vectorises it. The minima do not depend on the order of the points.
    /// This is the module's hot loop (up to 2,048 remembered points by 16-32 directions a tick).
    fn path_and_travel(
        &self,
        memory: &EchoMemory,
        lookahead_cm: f64,
        radius_cm: f64,
        path: &mut [f64; MAX_DIRECTIONS],
        travel: &mut [f64; MAX_DIRECTIONS],
    ) {
        let n = self.grid.len();
        let (mut cos, mut sin) = ([0.0; MAX_DIRECTIONS], [0.0; MAX_DIRECTIONS]);
        for i in 0..n {
            (cos[i], sin[i]) = self.direction(i);
        }
        let radius_sq = radius_cm * radius_cm;
        let (cos, sin) = (&cos[..n], &sin[..n]);
        let (path, travel) = (&mut path[..n], &mut travel[..n]);
        for points in [self.points(), memory.points()] {
            for point in points {
                for i in 0..n {
                    let (along, across) = point.relative_to((cos[i], sin[i]));
                    // As in `path_distance`: not behind the start, within the lookahead (a NaN
                    // `along` fails the second test there, both here).
                    let on_path = along >= -ANGLE_EPSILON && along <= lookahead_cm;
                    path[i] = if on_path {
                        path[i].min(across)
                    } else {
                        path[i]
                    };
                    // As in `travel_toward`. The square root is taken for every direction: a
                    // branch to skip it for the few that have the point in the way measured
                    // slower than the vectorised loop.
                    let in_way = !(along <= 0.0 || across >= radius_cm);
                    let contact = (along - (radius_sq - across * across).sqrt()).max(0.0);
                    travel[i] = if in_way {
                        travel[i].min(contact)
                    } else {
                        travel[i]
                    };
                }
            }
        }
    }

    /// How far the centre can travel along θ_i before a disc of `radius_cm` touches a point;
    /// `max_range` when nothing is in the way.
    #[cfg(test)]
    fn travel_distance(
        &self,
        memory: &EchoMemory,
        i: usize,
        radius_cm: f64,
        max_range: f64,
    ) -> f64 {
        self.travel_toward(memory, self.direction(i), radius_cm, max_range)
    }

    /// [`Readings::travel_distance`] toward any unit direction `(cos, sin)`.
    #[cfg(test)]
    fn travel_toward(
        &self,
        memory: &EchoMemory,
        direction: (f64, f64),
        radius_cm: f64,
        max_range: f64,
    ) -> f64 {
        let mut travel = max_range;
        for point in self.all_points(memory) {
            let (along, across) = point.relative_to(direction);
            if along <= 0.0 || across >= radius_cm {
                continue;
            }
            let contact = along - (radius_cm * radius_cm - across * across).sqrt();
            travel = travel.min(contact.max(0.0));
        }
        travel
    }
}

/// Per-direction distances of one tick.
struct Distances {
    /// The PSD range toward each direction (sanitised).
    range: [f64; MAX_DIRECTIONS],
    /// The room on either side of the heading.
    room: Room,
    /// Path distance over the lookahead of the current state.
    path: [f64; MAX_DIRECTIONS],
    /// Travel distance of the body.
    travel: [f64; MAX_DIRECTIONS],
}

impl Avoid {
    /// An Avoid module with `config`, in state Avoid.
    pub fn new(config: AvoidConfig) -> Self {
        Self {
            config,
            state: State::Avoid,
            rotate_side: Side::Left,
            rotate_since: 0,
            passing: None,
            memory: Box::new(EchoMemory::new()),
            reset_latch: ResetLatch::default(),
            last_room: Room {
                left_cm: 0.0,
                right_cm: 0.0,
            },
        }
    }

    /// The current state.
    pub fn state(&self) -> State {
        self.state
    }

    /// The side Rotate turns toward: -π/2 (left) or π/2 (right). Meaningful in Rotate only.
    pub fn rotate_side_rad(&self) -> f64 {
        self.rotate_side.angle_rad()
    }

    /// The side an obstacle ahead is being passed on, if one is.
    pub fn passing_side(&self) -> Option<Side> {
        self.passing.map(|passing| passing.side)
    }

    /// The obstacle being passed, for displays: the phase, the blocked way relative to the front
    /// (rad) and, while the way is blocked, how far the robot still has to move aside (cm,
    /// positive to the right of the way).
    pub fn passing(&self) -> Option<(PassPhase, f64, Option<f64>)> {
        self.passing
            .map(|p| (p.phase, p.way_rad, p.plan.map(|plan| plan.shift_cm)))
    }

    /// The room to the left and right of the heading (cm) at the last step, for displays.
    pub fn room_cm(&self) -> (f64, f64) {
        (self.last_room.left_cm, self.last_room.right_cm)
    }

    fn distances(&self, readings: &Readings, lookahead_cm: f64) -> Distances {
        let c = &self.config;
        let max_range = c.max_range();
        let radius = c.robot_radius_cm + c.travel_margin_cm;
        let mut distances = Distances {
            room: readings.room(
                &self.memory,
                self.axis_rad(),
                c.robot_radius_cm,
                c.narrow_window_cm,
                max_range,
            ),
            range: readings.ranges,
            path: [max_range; MAX_DIRECTIONS],
            travel: [max_range; MAX_DIRECTIONS],
        };
        readings.path_and_travel(
            &self.memory,
            lookahead_cm,
            radius,
            &mut distances.path,
            &mut distances.travel,
        );
        distances
    }

    /// The more open side by the sum of travel distances on each side; a tie is left.
    fn more_open_side(grid: DirectionGrid, travel: &[f64]) -> Side {
        let (mut left, mut right) = (0.0, 0.0);
        for (i, &d) in travel.iter().enumerate() {
            let angle = grid.angle(i);
            if Side::Left.contains(angle) {
                left += d;
            } else if Side::Right.contains(angle) {
                right += d;
            }
        }
        if right > left + 1e-9 {
            Side::Right
        } else {
            Side::Left
        }
    }

    /// The axis the robot follows between two walls: the way of the obstacle being passed, or
    /// straight ahead.
    fn axis_rad(&self) -> f64 {
        self.passing.map_or(0.0, |passing| passing.way_rad)
    }

    /// Whether direction `i` is passable by Narrow's measure: its path keeps the touching
    /// distance and the body can travel [`AvoidConfig::rotate_exit_front_cm`].
    fn narrow_open(&self, distances: &Distances, i: usize) -> bool {
        let c = &self.config;
        distances.path[i] >= c.narrow_touch_cm && distances.travel[i] >= c.rotate_exit_front_cm
    }

    /// The pass being made and its plan while it moves aside.
    fn aside(&self) -> Option<(Passing, PassPlan)> {
        let passing = self.passing?;
        (passing.phase == PassPhase::Aside).then_some((passing, passing.last_plan))
    }

    /// The angle of `angle_rad` (relative to the front) from the pass's way, positive toward the
    /// side the pass moves onto.
    fn from_way(passing: &Passing, plan: &PassPlan, angle_rad: f64) -> f64 {
        angle_difference(passing.way_rad, angle_rad) * plan.shift_cm.signum()
    }

    /// Whether direction `angle_rad` moves onto the pass's line at a workable angle.
    fn is_aside(&self, passing: &Passing, plan: &PassPlan, angle_rad: f64) -> bool {
        let from_way = Self::from_way(passing, plan, angle_rad);
        from_way >= self.config.aside_min_rad - ANGLE_EPSILON
            && from_way <= FRAC_PI_2 + ANGLE_EPSILON
    }

    /// How far along `angle_rad` the robot must drive to reach the pass's line, cm.
    fn distance_to_line(passing: &Passing, plan: &PassPlan, angle_rad: f64) -> f64 {
        let from_way = Self::from_way(passing, plan, angle_rad);
        plan.shift_cm.abs() / from_way.sin().max(1e-6)
    }

    /// Starts, follows or ends the passing of an obstacle ahead (see [`PassPhase`]). The way is
    /// blocked when the body, with [`AvoidConfig::pass_margin_cm`] to spare, meets an echo
    /// within [`AvoidConfig::reaction_cm`] along it. A new obstacle is met straight ahead, passed
    /// on the side with the smaller move aside (a pass needs a gap of
    /// [`AvoidConfig::min_gap_cm`]); a pass ends once its way has been clear for
    /// [`AvoidConfig::side_hold_ticks`].
    fn update_passing(&mut self, readings: &Readings, tick: Tick) {
        let c = self.config;
        if let Some(mut passing) = self.passing {
            // The line through the gap, carried along: the robot's own move across the way
            // since the last tick comes off the distance to it.
            let moved = readings.motor_v_cm_s * readings.dt_s;
            passing.last_plan.shift_cm += moved * passing.way_rad.sin();
            passing.way_rad = wrap_angle(passing.way_rad - readings.turned_rad);
            let gap = self.gap_beside(readings, passing.way_rad, passing.side);
            passing.plan = match gap {
                Gap::Beside(plan) => Some(plan),
                Gap::Open | Gap::Shut => None,
            };
            if let Some(plan) = passing.plan {
                // A reading near where the line is expected refines it; one far off is noise
                // (a stray echo in the gap, a gap beyond a wall) and is ignored.
                let expected = passing.last_plan.shift_cm;
                if (plan.shift_cm - expected).abs() <= c.line_gate_cm {
                    passing.last_plan = PassPlan {
                        shift_cm: expected + c.line_gain * (plan.shift_cm - expected),
                        gap_cm: plan.gap_cm,
                    };
                } else {
                    passing.plan = None;
                }
            }
            if gap != Gap::Open {
                passing.last_blocked = tick;
            }
            // Over: the way has been clear a while, or the robot has turned away from it (a
            // corner, a turn at a landmark), or the pass has gone on too long to be one.
            let lost = tick.saturating_sub(passing.last_blocked) > c.side_hold_ticks
                || passing.way_rad.abs() > c.pass_abandon_rad
                || tick.saturating_sub(passing.started) > c.pass_max_ticks;
            // The gap vanished while moving aside (the echoes no longer show it): give up the
            // pass and let the states find another way.
            passing.shut_ticks = if gap == Gap::Shut {
                passing.shut_ticks.saturating_add(1)
            } else {
                0
            };
            let hopeless = passing.phase == PassPhase::Aside
                && passing.shut_ticks > c.pass_shut_patience_ticks;
            self.passing = (!lost && !hopeless).then_some(passing);
            if let Some(passing) = self.passing.as_mut() {
                let before = passing.phase;
                passing.phase = match passing.phase {
                    PassPhase::Aside
                        if passing.last_plan.shift_cm.abs() <= c.pass_tolerance_cm
                            || gap == Gap::Open =>
                    {
                        PassPhase::Align
                    }
                    PassPhase::Align
                        if passing.way_rad.abs() <= c.align_tolerance_rad
                            || tick.saturating_sub(passing.phase_since)
                                > c.align_patience_ticks =>
                    {
                        PassPhase::Through
                    }
                    phase => phase,
                };
                if passing.phase != before {
                    passing.phase_since = tick;
                }
            }
            return;
        }
        // A pass begins only while driving ahead: turning on the spot (at a landmark, in Rotate)
        // the front sweeps over walls that are nothing to pass.
        if !(readings.motor_v_cm_s >= c.pass_min_speed_cm_s
            && readings.motor_omega_rad_s.abs() <= c.pass_max_turn_rad_s)
        {
            return;
        }
        let left = self.gap_beside(readings, 0.0, Side::Left);
        let right = self.gap_beside(readings, 0.0, Side::Right);
        let choice = match (left, right) {
            (Gap::Beside(l), Gap::Beside(r)) => {
                // The smaller move aside; a tie passes left.
                if r.shift_cm.abs() + 1e-9 < l.shift_cm.abs() {
                    Some((Side::Right, r))
                } else {
                    Some((Side::Left, l))
                }
            }
            (Gap::Beside(l), _) => Some((Side::Left, l)),
            (_, Gap::Beside(r)) => Some((Side::Right, r)),
            _ => None,
        };
        if let Some((side, plan)) = choice {
            self.passing = Some(Passing {
                side,
                way_rad: 0.0,
                last_blocked: tick,
                started: tick,
                phase_since: tick,
                shut_ticks: 0,
                blocked_ticks: 0,
                plan: Some(plan),
                last_plan: plan,
                phase: if plan.shift_cm.abs() <= c.pass_tolerance_cm {
                    PassPhase::Through
                } else {
                    PassPhase::Aside
                },
            });
        }
    }

    /// The gap on `side` of whatever blocks the way `way_rad` (relative to the front): open (the
    /// way is clear), a plan to move aside into it, or shut (no gap wide enough that side).
    ///
    /// In the way's frame (along it, and across it positive toward `side`), the echoes blocking
    /// the way are those within the body's reach of the way line, ahead within the reaction
    /// distance; the obstacle is them and every echo beside them, around their depth, too close
    /// to pass between; the gap is the first lateral opening of at least the minimum gap beyond
    /// it. Shadow points are left out: they are guesses, and would close real gaps.
    fn gap_beside(&self, readings: &Readings, way_rad: f64, side: Side) -> Gap {
        let c = &self.config;
        let reach = c.robot_radius_cm + c.pass_margin_cm;
        let (cos, sin) = (way_rad.cos(), way_rad.sin());
        let sign = side.angle_rad().signum();
        let frame = |point: &Point| {
            let along = point.x * cos + point.y * sin;
            let across = (point.y * cos - point.x * sin) * sign;
            (along, across)
        };
        let to_robot = |along: f64, across: f64| {
            let across = across * sign;
            Point {
                x: along * cos - across * sin,
                y: along * sin + across * cos,
            }
        };
        // The echoes in the body's band along the way, nearest first. A blockage is a cluster of
        // them (a noisy echo of a wall beside the way may stray into the band; a thing in the way
        // returns many).
        // A fused point counts as the echoes it stands for, up to a cluster's worth.
        let cluster = c.block_min_echoes.max(1);
        let mut band = [(0.0, 0.0); 512];
        let mut in_band = 0;
        for (point, echoes) in readings.weighted_echoes(&self.memory) {
            let (along, across) = frame(point);
            if along > 0.0 && along < c.reaction_cm + reach && across.abs() < reach {
                for _ in 0..echoes.clamp(1, cluster) {
                    if in_band < band.len() {
                        band[in_band] = (along, across);
                        in_band += 1;
                    }
                }
            }
        }
        let band = &mut band[..in_band];
        band.sort_by(|a, b| a.0.total_cmp(&b.0));
        let face = band
            .windows(cluster)
            .find(|w| w[cluster - 1].0 - w[0].0 <= c.block_window_cm)
            .map_or(f64::INFINITY, |w| w[0].0);
        if !face.is_finite() {
            return Gap::Open;
        }
        // How far the blockage reaches toward the side, read robustly: the echoes of the band
        // around the face, the one a few in from the outermost.
        let mut reaching = [0.0; 512];
        let mut near_face = 0;
        for &(along, across) in band.iter() {
            if along <= face + c.min_gap_cm && near_face < reaching.len() {
                reaching[near_face] = across;
                near_face += 1;
            }
        }
        let reaching = &mut reaching[..near_face];
        reaching.sort_by(f64::total_cmp);
        let blocking = reaching[reaching.len().saturating_sub(cluster)];
        // Beside the obstacle: echoes from a body's reach before its face to a little beyond,
        // from the way line outward.
        let depth = face + c.min_gap_cm + reach;
        let mut beside = [0.0; MAX_POINTS + MEMORY_POINTS];
        let mut count = 0;
        for point in readings.echoes(&self.memory) {
            let (along, across) = frame(point);
            if along > face - reach && along < depth && across > -reach && count < beside.len() {
                beside[count] = across;
                count += 1;
            }
        }
        let beside = &mut beside[..count];
        beside.sort_by(f64::total_cmp);
        // The gap is the first opening beyond the blocking echoes: a jump between neighbouring
        // echoes (across the way) wide enough for a noisy reading of the narrowest gap. Its
        // sides are read as the medians of the echoes just below and just above it, so that
        // noise on single echoes neither closes nor invents a gap.
        let start = beside.partition_point(|&across| across < blocking);
        let mut jump = None;
        'search: for k in start..beside.len() {
            // A few stray echoes (noise) inside an opening do not close it.
            for skip in 0..=c.gap_stray_echoes {
                let next = beside.get(k + 1 + skip).copied().unwrap_or(f64::INFINITY);
                if next - beside[k] >= c.gap_jump_cm + skip as f64 * c.gap_jump_cm / 2.0 {
                    jump = Some((k, k + 1 + skip));
                    break 'search;
                }
            }
        }
        let Some((k, above)) = jump else {
            return Gap::Shut;
        };
        let band = c.gap_jump_cm / 2.0;
        let low = beside[k];
        let edge = median(
            beside
                .iter()
                .copied()
                .filter(|&a| a <= low && a >= low - band),
        );
        let wall = beside.get(above).map_or(f64::INFINITY, |&high| {
            median(
                beside
                    .iter()
                    .copied()
                    .filter(|&a| a >= high && a <= high + band),
            )
        });
        if wall - edge < c.min_gap_cm - c.gap_slack_cm || edge > c.max_range() {
            return Gap::Shut;
        }
        let passable = c.min_gap_cm - c.gap_slack_cm;
        if !wall.is_finite() && !readings.sees_through(to_robot(face, edge + passable / 2.0)) {
            // Nothing seen beyond the obstacle on this side may only mean that a wall hides
            // what lies there (the end of a corridor, seen from inside): a gap is only one if a
            // ray has looked into it.
            return Gap::Shut;
        }
        let target = (edge + reach + c.pass_margin_cm).min((edge + wall) / 2.0);
        // An obstacle has room beyond it: along the line through the gap the body gets past
        // its face by a clear stretch. A wall met at a slant does not (the line runs into it).
        let body = c.robot_radius_cm + c.travel_margin_cm;
        let mut line_travel = f64::INFINITY;
        for point in readings.echoes(&self.memory) {
            let (along, across) = frame(point);
            let off = (across - target).abs();
            if along > 0.0 && off < body {
                line_travel = line_travel.min(along - (body * body - off * off).sqrt());
            }
        }
        if line_travel < face + c.pass_beyond_cm {
            return Gap::Shut;
        }
        Gap::Beside(PassPlan {
            shift_cm: target * sign,
            gap_cm: wall - edge,
        })
    }

    fn transition(&mut self, readings: &Readings, distances: &Distances, tick: Tick) {
        let c = self.config;
        let grid = readings.grid;
        let n = grid.len();
        let front = grid.front();
        let front_travel = distances.travel[front];
        let between_walls = distances.room.left_cm < c.narrow_enter_side_cm
            && distances.room.right_cm < c.narrow_enter_side_cm;
        let blocked = front_travel < c.rotate_enter_front_cm;
        // A pass that has driven into something (the line through the gap was wrong, or the gap
        // closed) and stays blocked is given up: Rotate finds the way, as without a pass.
        if let Some(passing) = self.passing.as_mut() {
            passing.blocked_ticks = if blocked && passing.phase != PassPhase::Align {
                passing.blocked_ticks + 1
            } else {
                0
            };
            if passing.blocked_ticks > c.pass_blocked_patience_ticks {
                self.passing = None;
            }
        }
        // A pass decides the state for as long as it lasts.
        if let Some(passing) = self.passing {
            let narrow_gap = passing.last_plan.gap_cm < 2.0 * c.narrow_enter_side_cm;
            self.state = match passing.phase {
                PassPhase::Aside => State::Avoid,
                PassPhase::Align => State::Rotate,
                PassPhase::Through if narrow_gap || between_walls => State::Narrow,
                PassPhase::Through => State::Avoid,
            };
            self.rotate_since = tick;
            return;
        }
        let mut avoid_pf = [0.0; MAX_DIRECTIONS];
        self.avoid_potential(grid, distances, &mut avoid_pf[..n]);
        // Nothing ahead attracts: every direction of the front half is forbidden or restrained.
        let shut = (0..n).all(|i| {
            grid.angle(i).abs() > c.attract_within_rad + ANGLE_EPSILON || avoid_pf[i] <= 0.0
        });
        self.state = match self.state {
            // Between two walls nothing ahead may attract by Eq. 16 and the way still be open:
            // Narrow, not Rotate, unless the way is blocked.
            State::Avoid | State::Narrow
                if blocked || (shut && self.state == State::Avoid && !between_walls) =>
            {
                self.rotate_side = Self::more_open_side(grid, &distances.travel[..n]);
                self.rotate_since = tick;
                State::Rotate
            }
            State::Avoid if between_walls => State::Narrow,
            State::Narrow
                if distances.room.left_cm >= c.narrow_exit_side_cm
                    || distances.room.right_cm >= c.narrow_exit_side_cm =>
            {
                State::Avoid
            }
            State::Rotate => {
                let open = front_travel >= c.rotate_exit_front_cm && avoid_pf[front] > 0.0;
                let patient = tick.saturating_sub(self.rotate_since) >= c.rotate_patience_ticks;
                if open || (patient && front_travel >= 2.0 * c.rotate_enter_front_cm) {
                    State::Avoid
                } else if between_walls && self.narrow_open(distances, front) {
                    State::Narrow
                } else {
                    State::Rotate
                }
            }
            unchanged => unchanged,
        };
    }

    /// The Avoid-state PF: Eq. 16 of the path and travel distances, behind the robot restraint
    /// only. While moving aside to pass an obstacle: the directions that reach the line through
    /// its gap at a workable angle, with room, are wanted; the way itself is restrained the more
    /// the nearer the obstacle; the rest is restrained.
    fn avoid_potential(&self, grid: DirectionGrid, distances: &Distances, pf: &mut [f64]) {
        let c = &self.config;
        let aside = self.aside();
        let half_spacing = grid.spacing_rad() / 2.0;
        for (i, p) in pf.iter_mut().enumerate() {
            let angle = grid.angle(i);
            let mut potential =
                c.direction_potential(distances.path[i], distances.travel[i], distances.range[i]);
            if let Some((passing, plan)) = aside {
                let from_way = Self::from_way(&passing, &plan, angle);
                potential = if self.is_aside(&passing, &plan, angle) {
                    // Good as far as the body can go all the way to the line.
                    let needed = Self::distance_to_line(&passing, &plan, angle);
                    let reach = distances.travel[i] / needed.max(f64::EPSILON);
                    (2.0 * reach - 1.0).clamp(-1.0, 1.0)
                } else if from_way.abs() <= half_spacing + ANGLE_EPSILON {
                    // Along the way, blocked: the restraint grows from 0 at the reaction
                    // distance to 1 at the forbidding distance.
                    let span = (c.reaction_cm - c.block_forbid_cm).max(f64::EPSILON);
                    let restraint = ((c.reaction_cm - distances.travel[i]) / span).clamp(0.0, 1.0);
                    potential.min(-restraint.max(c.other_side_restraint))
                } else {
                    potential.min(-c.other_side_restraint)
                };
            }
            let behind = angle.abs() > c.attract_within_rad + ANGLE_EPSILON;
            *p = if behind {
                potential.min(0.0)
            } else {
                potential
            };
        }
        if aside.is_none() {
            self.centre(grid, distances, pf);
        }
    }

    /// Corridor centring: between two walls, off the middle by more than
    /// [`AvoidConfig::centre_deadband_cm`], the front loses and the diagonal toward the middle
    /// gains, fully at [`AvoidConfig::centre_span_cm`] beyond the deadband. With eight PSDs the
    /// robot sees only a thin line straight ahead; kept near the middle of a corridor it sees
    /// what stands in the middle (where a corridor's obstacles are drawn) long before it is near.
    fn centre(&self, grid: DirectionGrid, distances: &Distances, pf: &mut [f64]) {
        let c = &self.config;
        let room = distances.room;
        if room.left_cm >= c.centre_walls_within_cm || room.right_cm >= c.centre_walls_within_cm {
            return;
        }
        let offset = (room.right_cm - room.left_cm) / 2.0;
        let steer = ((offset.abs() - c.centre_deadband_cm) / c.centre_span_cm.max(f64::EPSILON))
            .clamp(0.0, 1.0);
        if steer <= 0.0 {
            return;
        }
        let toward = if offset > 0.0 {
            Side::Right
        } else {
            Side::Left
        };
        let front = grid.front();
        let diagonal = grid.nearest(toward.angle_rad() / 2.0);
        let away = grid.nearest(-toward.angle_rad() / 2.0);
        if pf[front] > 0.0 {
            pf[front] *= 1.0 - c.centre_gain * steer;
        }
        if pf[diagonal] > 0.0 {
            pf[diagonal] += (1.0 - pf[diagonal]) * steer;
        }
        if pf[away] > 0.0 {
            pf[away] *= 1.0 - steer;
        }
    }

    fn write_potential(&self, readings: &Readings, distances: &Distances, pf: &mut [f64]) {
        let c = &self.config;
        let grid = readings.grid;
        let front = grid.front();
        match self.state {
            State::Avoid => self.avoid_potential(grid, distances, pf),
            State::Rotate => {
                if let Some(passing) = self.passing.filter(|p| p.phase == PassPhase::Align) {
                    // Turning to face the way on the line through the gap: a heading potential
                    // on the way, nothing forbidden but what the body touches.
                    for (i, p) in pf.iter_mut().enumerate() {
                        let touching = distances.path[i] < c.narrow_touch_cm
                            && distances.travel[i] < c.narrow_block_cm;
                        *p = if touching {
                            -1.0
                        } else {
                            c.rotate_steer_profile.at(grid.angle(i) - passing.way_rad)
                        };
                    }
                    return;
                }
                let between_walls = distances.room.left_cm < c.narrow_enter_side_cm
                    && distances.room.right_cm < c.narrow_enter_side_cm;
                let closed = |i: usize| {
                    i == front
                        || if between_walls {
                            !self.narrow_open(distances, i)
                        } else {
                            distances.path[i] < c.neutral_cm
                                || distances.travel[i] < c.rotate_exit_front_cm
                        }
                };
                // The turn keeps to the latched side until the front opens: only directions on
                // that side attract (the open ones, at least `rotate_open_floor`), so θ never
                // flips sides and the robot never rocks between two half-open directions. With
                // nothing open on that side yet, the turn goes on all the same: a round robot
                // turning on the spot touches nothing.
                let on_side = |i: usize| self.rotate_side.contains(grid.angle(i));
                let any_open = (0..grid.len()).any(|i| on_side(i) && !closed(i));
                for (i, p) in pf.iter_mut().enumerate() {
                    let steer = c
                        .rotate_steer_profile
                        .at(grid.angle(i) - self.rotate_side.angle_rad());
                    *p = if !on_side(i) {
                        -1.0
                    } else if !any_open {
                        steer
                    } else if closed(i) {
                        -1.0
                    } else {
                        steer.max(c.rotate_open_floor)
                    };
                }
            }
            State::Narrow => {
                // Off the middle by `offset` (positive: more room on the right): the axis loses
                // and the diagonal toward the middle gains, so that the composed maximum moves
                // toward the middle as the offset grows.
                let offset = (distances.room.right_cm - distances.room.left_cm) / 2.0;
                let steer = if c.narrow_centre_span_cm > 0.0 {
                    ((offset.abs() - c.narrow_centre_deadband_cm) / c.narrow_centre_span_cm)
                        .clamp(0.0, 1.0)
                } else if offset.abs() > c.narrow_centre_deadband_cm {
                    1.0
                } else {
                    0.0
                };
                let toward = if offset > 0.0 {
                    Side::Right
                } else {
                    Side::Left
                };
                let axis = self.axis_rad();
                let along = grid.nearest(axis);
                let diagonal = grid.nearest(axis + toward.angle_rad() / 2.0);
                let other = grid.nearest(axis - toward.angle_rad() / 2.0);
                for (i, p) in pf.iter_mut().enumerate() {
                    let angle = grid.angle(i);
                    let mut value = c.narrow_forward_profile.at(angle - axis);
                    if i == along {
                        value *= 1.0 - 0.6 * steer;
                    } else if i == diagonal {
                        value += (1.0 - value) * steer;
                    } else if i == other {
                        value *= 1.0 - steer;
                    }
                    let touching = distances.path[i] < c.narrow_touch_cm
                        || distances.travel[i] < c.narrow_block_cm;
                    *p = if touching { -1.0 } else { value };
                }
            }
        }
    }

    fn write_transform(&self, readings: &Readings, distances: &Distances, tf: &mut [f64]) {
        if self.state == State::Rotate {
            tf.fill(0.0);
            return;
        }
        let c = &self.config;
        let grid = readings.grid;
        let aside = self.aside();
        for (i, g) in tf.iter_mut().enumerate() {
            let angle = grid.angle(i);
            let free = (distances.travel[i] - c.stop_margin_cm).max(0.0);
            let room = (distances.path[i] - c.robot_radius_cm).max(0.0);
            let mut cap = free.min(c.clearance_speed_gain * room);
            if let Some((passing, plan)) = aside {
                // Moving aside: drive only when facing the line at a workable angle, and stop on
                // it; otherwise turn on the spot first.
                cap = if i == grid.front() && self.is_aside(&passing, &plan, angle) {
                    let to_line = Self::distance_to_line(&passing, &plan, angle);
                    cap.min(c.aside_speed_gain * to_line + c.pass_tolerance_cm)
                } else {
                    0.0
                };
            }
            *g = c.weight_at(angle) * cap;
        }
    }

    fn claims(&self, readings: &Readings, distances: &Distances) -> bool {
        let c = &self.config;
        let front = readings.grid.front();
        match self.state {
            State::Rotate | State::Narrow => true,
            State::Avoid => {
                self.passing.is_some()
                    || distances.travel[front] < c.reaction_cm
                    || distances.path[front] < c.forbid_below_cm
            }
        }
    }
}

impl Behaviour for Avoid {
    fn id(&self) -> ModuleId {
        ModuleId::AVOID
    }

    fn step(&mut self, input: &ModuleInput<'_>) -> PotentialFrame {
        if self.reset_latch.take(input.control) {
            self.reset();
        }
        let tick = input.sensors.header.tick;
        let readings = Readings::new(&self.config, input, &mut self.memory);
        let distances = self.distances(&readings, self.config.lookahead_cm);
        self.update_passing(&readings, tick);
        self.transition(&readings, &distances, tick);
        let distances = if self.state == State::Narrow {
            self.distances(&readings, self.config.narrow_lookahead_cm)
        } else {
            distances
        };
        let mut frame = PotentialFrame::empty(ModuleId::AVOID, readings.grid);
        frame.header.tick = tick;
        self.write_potential(&readings, &distances, frame.pf_mut());
        self.write_transform(&readings, &distances, frame.tf_mut());
        frame.state = self.state.code();
        frame.claims_control = u8::from(self.claims(&readings, &distances));
        self.last_room = distances.room;
        sanitise(&mut frame);
        frame
    }

    fn reset(&mut self) {
        self.state = State::Avoid;
        self.rotate_side = Side::Left;
        self.rotate_since = 0;
        self.passing = None;
        self.memory.clear();
    }

    fn state_code(&self) -> u8 {
        self.state.code()
    }

    fn state_name(&self) -> &'static str {
        self.state.name()
    }
}

#[cfg(test)]
mod tests;
