//! The Avoid module (paper 5.4.1, Fig. 6): keeps the robot off walls and obstacles using its PSD
//! ranges, in three states: Avoid, Rotate (wall ahead) and Narrow (walls on both sides).
//!
//! # PF
//!
//! - **Avoid**: the distance x (cm) the robot's body can travel toward each θ_i before it meets
//!   an echo (the *clear distance*, see TF below; at most the PSD range of θ_i itself) becomes a
//!   potential by Eq. 16: -1 below 20 cm, rising linearly to 0 at 25 cm, to 1 at 40 cm and
//!   beyond. The paper applies Eq. 16 to "the distance to an obstacle" and says the PF "is
//!   processed based on the environment"; taking the swept distance rather than the bare range
//!   matters with only 8 PSDs: an obstacle read at π/2 beside the robot also forbids π/4, which
//!   the body would sweep into, instead of letting the robot turn onto it. *Rule for directions behind the robot*:
//!   a direction farther than [`AvoidConfig::attract_within_rad`] (π/2) from the front keeps only
//!   the restraint part, min(p, 0): open space behind never attracts, a wall behind still
//!   restrains. This is what the paper's Table 2 row shows: 0 at -π and 3π/4 (open), -1 at -3π/4
//!   (a wall), and positive values only in the front half.
//! - **Rotate**: the restraints of Eq. 16 are kept (nothing may pull the robot into the wall);
//!   every other direction gets a steering potential centred on the side (±π/2) that was the
//!   more open when the state was entered (sum of the ranges on each side; a tie turns left).
//!   The side is latched so that the turn does not dither.
//! - **Narrow**: side readings that are tight but not touching (≥
//!   [`AvoidConfig::narrow_touch_cm`]) no longer restrain; only touching directions get -1.
//!   Every other direction gets a forward preference (1 ahead, falling off as a heading
//!   potential), so the robot threads straight through the gap.
//!
//! # TF
//!
//! A safe free distance (cm) toward θ_i times the weight W(θ_i) of Table 1 (1 ahead, 0.75,
//! 0.5, 0.25, 0 behind; linear in |θ| on finer grids). The free distance is how far the robot's
//! body, a band [`AvoidConfig::body_half_width_cm`] either side of its path, can travel toward
//! θ_i before some PSD echo enters the band, less [`AvoidConfig::stop_margin_cm`] (the robot's
//! radius and a safety gap; ranges are measured from the robot's centre). In Rotate, TF is 0
//! everywhere: the robot turns on the spot.
//!
//! # Transitions (at most one per tick, on that tick's readings)
//!
//! - Avoid → Rotate when the free distance straight ahead is below
//!   [`AvoidConfig::rotate_enter_front_cm`]; Avoid → Narrow when the left and right ranges are
//!   both below [`AvoidConfig::narrow_enter_side_cm`].
//! - Rotate → Avoid once the free distance ahead reaches [`AvoidConfig::rotate_exit_front_cm`]
//!   (hysteresis: larger than the entry threshold).
//! - Narrow → Rotate on a wall ahead (as from Avoid); Narrow → Avoid when either side reaches
//!   [`AvoidConfig::narrow_exit_side_cm`].
//!
//! # Claims (subsumption baseline)
//!
//! Avoid claims control in Rotate and Narrow, and in Avoid when some PSD in the front half
//! (|θ| ≤ π/2) reads less than [`AvoidConfig::reaction_range_cm`], i.e. when Eq. 16 gives less
//! than full priority somewhere the robot could go.

use crate::{
    AngularProfile, Behaviour, ConfigError, ModuleInput, ResetLatch, increasing, non_negative,
    sanitise,
};
use frames::{DirectionGrid, MAX_DIRECTIONS, ModuleId, PotentialFrame, angle_difference};
use serde::Deserialize;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_8};

/// Tolerance for comparing grid angles with configured angles.
const ANGLE_EPSILON: f64 = 1e-9;

/// Avoid's thresholds and shapes. Distances in cm from the robot's centre, angles in radians.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AvoidConfig {
    /// Eq. 16: below this range the direction is forbidden (p = -1). Paper: 20 cm.
    pub forbid_below_cm: f64,
    /// Eq. 16: the range at which p = 0. Paper: 25 cm.
    pub neutral_cm: f64,
    /// Eq. 16: from this range on p = 1. Paper: 40 cm.
    pub open_cm: f64,
    /// Directions farther than this from the front only restrain (their p is min(p, 0)).
    pub attract_within_rad: f64,
    /// Ranges above this (and infinite ones) are read as this: the PSD's maximum range.
    pub max_range_cm: f64,
    /// Subtracted from the clear distance for the TF: the robot's radius plus a safety gap.
    pub stop_margin_cm: f64,
    /// Half the width of the band the robot's body sweeps when it drives.
    pub body_half_width_cm: f64,
    /// TF weight by angle from the front (Table 1), values in [0, 1].
    pub weight: AngularProfile,
    /// Avoid/Narrow → Rotate when the free distance straight ahead is below this.
    pub rotate_enter_front_cm: f64,
    /// Rotate → Avoid when the free distance straight ahead is at least this.
    pub rotate_exit_front_cm: f64,
    /// Steering potential around the latched side in Rotate, values in [0, 1].
    pub rotate_steer_profile: AngularProfile,
    /// The left and right ranges are the minimum over this half-angle around ±π/2 (the nearest
    /// grid directions to ±π/2 always count).
    pub side_cone_rad: f64,
    /// Avoid → Narrow when both side ranges are below this.
    pub narrow_enter_side_cm: f64,
    /// Narrow → Avoid when either side range is at least this.
    pub narrow_exit_side_cm: f64,
    /// In Narrow, only ranges below this (touching, or nearly) restrain.
    pub narrow_touch_cm: f64,
    /// Forward preference in Narrow by angle from the front, values in [0, 1].
    pub narrow_forward_profile: AngularProfile,
    /// In Avoid, the module claims control (SA) when a front-half range is below this.
    pub reaction_range_cm: f64,
}

impl AvoidConfig {
    /// The paper's thresholds (Eq. 16, Table 1) and this project's choices for the rest.
    pub const DEFAULT: Self = Self {
        forbid_below_cm: 20.0,
        neutral_cm: 25.0,
        open_cm: 40.0,
        attract_within_rad: FRAC_PI_2,
        max_range_cm: 80.0,
        stop_margin_cm: 15.0,
        body_half_width_cm: 18.0,
        weight: AngularProfile([1.0, 0.75, 0.5, 0.25, 0.0]),
        rotate_enter_front_cm: 20.0,
        rotate_exit_front_cm: 40.0,
        rotate_steer_profile: AngularProfile::HEADING_FALL_OFF,
        side_cone_rad: FRAC_PI_8,
        narrow_enter_side_cm: 30.0,
        narrow_exit_side_cm: 38.0,
        narrow_touch_cm: 16.0,
        narrow_forward_profile: AngularProfile::HEADING_FALL_OFF,
        reaction_range_cm: 40.0,
    };

    /// Checks every distance is finite and ≥ 0, the thresholds increase where they must, and
    /// the profiles lie in [0, 1].
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (field, value) in [
            ("forbid_below_cm", self.forbid_below_cm),
            ("neutral_cm", self.neutral_cm),
            ("open_cm", self.open_cm),
            ("attract_within_rad", self.attract_within_rad),
            ("max_range_cm", self.max_range_cm),
            ("stop_margin_cm", self.stop_margin_cm),
            ("body_half_width_cm", self.body_half_width_cm),
            ("rotate_enter_front_cm", self.rotate_enter_front_cm),
            ("rotate_exit_front_cm", self.rotate_exit_front_cm),
            ("side_cone_rad", self.side_cone_rad),
            ("narrow_enter_side_cm", self.narrow_enter_side_cm),
            ("narrow_exit_side_cm", self.narrow_exit_side_cm),
            ("narrow_touch_cm", self.narrow_touch_cm),
            ("reaction_range_cm", self.reaction_range_cm),
        ] {
            non_negative(field, value)?;
        }
        increasing(
            ("forbid_below_cm", self.forbid_below_cm),
            ("neutral_cm", self.neutral_cm),
        )?;
        increasing(("neutral_cm", self.neutral_cm), ("open_cm", self.open_cm))?;
        increasing(
            ("rotate_enter_front_cm", self.rotate_enter_front_cm),
            ("rotate_exit_front_cm", self.rotate_exit_front_cm),
        )?;
        increasing(
            ("narrow_enter_side_cm", self.narrow_enter_side_cm),
            ("narrow_exit_side_cm", self.narrow_exit_side_cm),
        )?;
        self.weight.validate("weight", 0.0, 1.0)?;
        self.rotate_steer_profile
            .validate("rotate_steer_profile", 0.0, 1.0)?;
        self.narrow_forward_profile
            .validate("narrow_forward_profile", 0.0, 1.0)
    }

    /// Eq. 16: the potential of a direction whose PSD reads `range_cm`, in [-1, 1].
    pub fn range_potential(&self, range_cm: f64) -> f64 {
        let x = range_cm;
        let p = if x.is_nan() || x < self.forbid_below_cm {
            -1.0
        } else if x < self.neutral_cm {
            (x - self.neutral_cm) / (self.neutral_cm - self.forbid_below_cm)
        } else if x < self.open_cm {
            (x - self.neutral_cm) / (self.open_cm - self.neutral_cm)
        } else {
            1.0
        };
        p.clamp(-1.0, 1.0)
    }

    /// Table 1: the TF weight W(θ) in [0, 1].
    pub fn weight_at(&self, angle_rad: f64) -> f64 {
        self.weight.at(angle_rad).clamp(0.0, 1.0)
    }
}

impl Default for AvoidConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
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

/// The Avoid module.
#[derive(Clone, Debug)]
pub struct Avoid {
    config: AvoidConfig,
    state: State,
    /// The side latched on entering Rotate: -π/2 (left) or π/2 (right).
    rotate_side_rad: f64,
    reset_latch: ResetLatch,
}

/// What Avoid derives from one tick's PSD ranges.
struct Readings {
    grid: DirectionGrid,
    /// Sanitised ranges in cm: NaN and negatives read 0, large values the PSD maximum.
    ranges: [f64; MAX_DIRECTIONS],
    /// How far the body can travel toward each θ_i before an echo enters its band, in cm.
    clear: [f64; MAX_DIRECTIONS],
    /// The clear distance straight ahead.
    front_cm: f64,
    /// The smallest range around -π/2.
    left_cm: f64,
    /// The smallest range around π/2.
    right_cm: f64,
}

impl Readings {
    fn new(config: &AvoidConfig, input: &ModuleInput<'_>) -> Self {
        let grid = input.sensors.grid();
        let n = grid.len();
        let max_range = if config.max_range_cm.is_finite() {
            config.max_range_cm.max(0.0)
        } else {
            AvoidConfig::DEFAULT.max_range_cm
        };
        let mut ranges = [0.0; MAX_DIRECTIONS];
        for (slot, &x) in ranges.iter_mut().zip(input.sensors.ranges()) {
            *slot = if x.is_nan() {
                0.0
            } else {
                x.clamp(0.0, max_range)
            };
        }
        let mut clear = [0.0; MAX_DIRECTIONS];
        for (i, slot) in clear.iter_mut().enumerate().take(n) {
            *slot = clear_distance(grid, &ranges[..n], i, config.body_half_width_cm, max_range);
        }
        Self {
            grid,
            ranges,
            clear,
            front_cm: clear[grid.front()],
            left_cm: side_range(grid, &ranges[..n], -FRAC_PI_2, config.side_cone_rad),
            right_cm: side_range(grid, &ranges[..n], FRAC_PI_2, config.side_cone_rad),
        }
    }

    fn ranges(&self) -> &[f64] {
        &self.ranges[..self.grid.len()]
    }

    fn clear(&self) -> &[f64] {
        &self.clear[..self.grid.len()]
    }

    /// The more open side: -π/2 (left) or π/2 (right), by the sum of ranges on each side
    /// (straight ahead and straight behind excluded); a tie turns left.
    fn more_open_side(&self) -> f64 {
        let (mut left, mut right) = (0.0, 0.0);
        for (i, &x) in self.ranges().iter().enumerate() {
            let angle = self.grid.angle(i);
            if angle.abs() < ANGLE_EPSILON || i == 0 {
                continue;
            }
            if angle < 0.0 {
                left += x;
            } else {
                right += x;
            }
        }
        if right > left { FRAC_PI_2 } else { -FRAC_PI_2 }
    }
}

/// How far the robot's body (a band `half_width_cm` either side of its path) can travel toward
/// θ_i before one of the PSD echoes enters the band, in cm. A reading at `max_range_cm` is no
/// echo (nothing in reach) and blocks nothing but its own direction's reach.
fn clear_distance(
    grid: DirectionGrid,
    ranges: &[f64],
    i: usize,
    half_width_cm: f64,
    max_range_cm: f64,
) -> f64 {
    let heading = grid.angle(i);
    let mut clear = ranges[i];
    for (j, &range) in ranges.iter().enumerate() {
        let off = angle_difference(heading, grid.angle(j)).abs();
        if off >= FRAC_PI_2 - ANGLE_EPSILON || range >= max_range_cm {
            continue;
        }
        if range * off.sin() < half_width_cm {
            clear = clear.min(range * off.cos());
        }
    }
    clear.max(0.0)
}

/// The smallest range within `cone_rad` of `centre_rad`, the nearest grid direction included.
fn side_range(grid: DirectionGrid, ranges: &[f64], centre_rad: f64, cone_rad: f64) -> f64 {
    let nearest = grid.nearest(centre_rad);
    ranges
        .iter()
        .enumerate()
        .filter(|&(i, _)| {
            i == nearest
                || angle_difference(centre_rad, grid.angle(i)).abs() <= cone_rad + ANGLE_EPSILON
        })
        .map(|(_, &x)| x)
        .fold(f64::INFINITY, f64::min)
}

impl Avoid {
    /// An Avoid module with `config`, in state Avoid.
    pub fn new(config: AvoidConfig) -> Self {
        Self {
            config,
            state: State::Avoid,
            rotate_side_rad: -FRAC_PI_2,
            reset_latch: ResetLatch::default(),
        }
    }

    /// The current state.
    pub fn state(&self) -> State {
        self.state
    }

    /// The side Rotate turns toward: -π/2 (left) or π/2 (right). Meaningful in Rotate only.
    pub fn rotate_side_rad(&self) -> f64 {
        self.rotate_side_rad
    }

    fn transition(&mut self, readings: &Readings) {
        let c = &self.config;
        let wall_ahead = readings.front_cm < c.rotate_enter_front_cm;
        let next = match self.state {
            State::Avoid | State::Narrow if wall_ahead => {
                self.rotate_side_rad = readings.more_open_side();
                State::Rotate
            }
            State::Avoid
                if readings.left_cm < c.narrow_enter_side_cm
                    && readings.right_cm < c.narrow_enter_side_cm =>
            {
                State::Narrow
            }
            State::Narrow
                if readings.left_cm >= c.narrow_exit_side_cm
                    || readings.right_cm >= c.narrow_exit_side_cm =>
            {
                State::Avoid
            }
            State::Rotate if readings.front_cm >= c.rotate_exit_front_cm => State::Avoid,
            unchanged => unchanged,
        };
        self.state = next;
    }

    /// The Avoid-state PF: Eq. 16 per direction, behind the robot restraint only.
    fn avoid_potential(&self, grid: DirectionGrid, ranges: &[f64], pf: &mut [f64]) {
        for (i, (p, &x)) in pf.iter_mut().zip(ranges).enumerate() {
            let potential = self.config.range_potential(x);
            let behind = grid.angle(i).abs() > self.config.attract_within_rad + ANGLE_EPSILON;
            *p = if behind {
                potential.min(0.0)
            } else {
                potential
            };
        }
    }

    fn write_potential(&self, readings: &Readings, pf: &mut [f64]) {
        let c = &self.config;
        let grid = readings.grid;
        match self.state {
            State::Avoid => self.avoid_potential(grid, readings.clear(), pf),
            State::Rotate => {
                for (i, (p, &x)) in pf.iter_mut().zip(readings.ranges()).enumerate() {
                    let restraint = c.range_potential(x);
                    *p = if restraint < 0.0 {
                        restraint
                    } else {
                        c.rotate_steer_profile
                            .at(grid.angle(i) - self.rotate_side_rad)
                    };
                }
            }
            State::Narrow => {
                for (i, (p, &x)) in pf.iter_mut().zip(readings.ranges()).enumerate() {
                    *p = if x < c.narrow_touch_cm {
                        -1.0
                    } else {
                        c.narrow_forward_profile.at(grid.angle(i))
                    };
                }
            }
        }
    }

    fn write_transform(&self, readings: &Readings, tf: &mut [f64]) {
        if self.state == State::Rotate {
            tf.fill(0.0);
            return;
        }
        for (i, g) in tf.iter_mut().enumerate() {
            let free = (readings.clear[i] - self.config.stop_margin_cm).max(0.0);
            *g = self.config.weight_at(readings.grid.angle(i)) * free;
        }
    }

    fn claims(&self, readings: &Readings) -> bool {
        match self.state {
            State::Rotate | State::Narrow => true,
            State::Avoid => readings.ranges().iter().enumerate().any(|(i, &x)| {
                readings.grid.angle(i).abs() <= FRAC_PI_2 + ANGLE_EPSILON
                    && x < self.config.reaction_range_cm
            }),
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
        let readings = Readings::new(&self.config, input);
        self.transition(&readings);
        let mut frame = PotentialFrame::empty(ModuleId::AVOID, readings.grid);
        frame.header.tick = input.sensors.header.tick;
        self.write_potential(&readings, frame.pf_mut());
        self.write_transform(&readings, frame.tf_mut());
        frame.state = self.state.code();
        frame.claims_control = u8::from(self.claims(&readings));
        sanitise(&mut frame);
        frame
    }

    fn reset(&mut self) {
        self.state = State::Avoid;
        self.rotate_side_rad = -FRAC_PI_2;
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
    use frames::{ModuleControlFrame, SensorFrame};
    use proptest::prelude::*;
    use std::f64::consts::{FRAC_PI_4, PI};

    /// A frame on the `n`-grid whose ranges are `range(θ)`.
    fn sensors(n: usize, range: impl Fn(f64) -> f64) -> SensorFrame {
        let grid = DirectionGrid::new(n).unwrap();
        let mut frame = SensorFrame::empty(grid, 80.0);
        for (i, slot) in frame.ranges_mut().iter_mut().enumerate() {
            *slot = range(grid.angle(i));
        }
        frame
    }

    fn step(avoid: &mut Avoid, sensors: &SensorFrame) -> PotentialFrame {
        avoid.step(&ModuleInput {
            sensors,
            control: &ModuleControlFrame::default(),
        })
    }

    /// A 90 cm corridor along the robot's heading, centred: 45 cm either side, open ahead.
    fn corridor(angle: f64) -> f64 {
        let lateral = angle.sin().abs();
        if lateral < 1e-9 {
            80.0
        } else {
            (45.0 / lateral).min(80.0)
        }
    }

    /// A wall `distance` cm straight ahead, closing off the corridor.
    fn wall_ahead(distance: f64) -> impl Fn(f64) -> f64 {
        move |angle: f64| {
            let along = angle.cos();
            let to_wall = if along > 1e-9 {
                distance / along
            } else {
                f64::INFINITY
            };
            corridor(angle).min(to_wall)
        }
    }

    /// A gap `half_gap` cm either side of the robot, open ahead.
    fn gap(half_gap: f64) -> impl Fn(f64) -> f64 {
        move |angle: f64| {
            let lateral = angle.sin().abs();
            if lateral < 1e-9 {
                80.0
            } else {
                (half_gap / lateral).min(80.0)
            }
        }
    }

    #[test]
    fn eq_16_holds_at_its_breakpoints() {
        let config = AvoidConfig::default();
        for (range, want) in [
            (0.0, -1.0),
            (19.99, -1.0),
            (20.0, -1.0),
            (22.5, -0.5),
            (25.0, 0.0),
            (32.5, 0.5),
            (34.0, 0.6),
            (37.0, 0.8),
            (40.0, 1.0),
            (80.0, 1.0),
            (f64::NAN, -1.0),
        ] {
            let got = config.range_potential(range);
            assert!((got - want).abs() < 1e-9, "p({range}) = {got}, want {want}");
        }
    }

    #[test]
    fn table_1_weights_hold_on_the_paper_grid_and_interpolate_on_finer_ones() {
        let config = AvoidConfig::default();
        let grid = DirectionGrid::paper();
        let want = [0.0, 0.25, 0.5, 0.75, 1.0, 0.75, 0.5, 0.25];
        for (i, w) in want.iter().enumerate() {
            assert!((config.weight_at(grid.angle(i)) - w).abs() < 1e-12, "θ_{i}");
        }
        for (angle, w) in [(PI / 8.0, 0.875), (-5.0 * PI / 8.0, 0.375), (PI, 0.0)] {
            assert!((config.weight_at(angle) - w).abs() < 1e-12, "θ = {angle}");
        }
    }

    #[test]
    fn avoid_reproduces_table_2_from_ranges_with_the_rear_rule() {
        // Ranges that give the paper's row; behind (-π, 3π/4) open, back-left (-3π/4) a wall.
        let ranges = [80.0, 15.0, 15.0, 37.0, 15.0, 34.0, 32.5, 80.0];
        let avoid = Avoid::new(AvoidConfig::default());
        let mut pf = [0.0; 8];
        avoid.avoid_potential(DirectionGrid::paper(), &ranges, &mut pf);
        let want = [0.0, -1.0, -1.0, 0.8, -1.0, 0.6, 0.5, 0.0];
        for (i, (g, w)) in pf.iter().zip(want).enumerate() {
            assert!((g - w).abs() < 1e-9, "θ_{i}: {g} != {w}");
        }
    }

    #[test]
    fn avoid_in_an_open_corridor_prefers_ahead_and_drives_full_speed() {
        let mut avoid = Avoid::new(AvoidConfig::default());
        let frame = step(&mut avoid, &sensors(8, corridor));
        assert_eq!(avoid.state(), State::Avoid);
        let front = DirectionGrid::paper().front();
        assert_eq!(frame.pf()[front], 1.0);
        // Free distance ahead: 80 - 15 = 65 cm, weight 1.
        assert!((frame.tf()[front] - 65.0).abs() < 1e-9);
        assert_eq!(frame.tf()[0], 0.0, "nothing behind");
        assert!(
            !frame.claims(),
            "a centred robot in a corridor reacts to nothing"
        );
    }

    #[test]
    fn avoid_tf_is_the_weighted_free_distance() {
        let mut avoid = Avoid::new(AvoidConfig::default());
        let frame = step(&mut avoid, &sensors(8, |_| 50.0));
        // Each direction: clear 50 cm (no echo in the band), less 15 cm, times W.
        let want = [0.0, 8.75, 17.5, 26.25, 35.0, 26.25, 17.5, 8.75];
        for (i, (g, w)) in frame.tf().iter().zip(want).enumerate() {
            assert!((g - w).abs() < 1e-9, "θ_{i}: {g} != {w}");
        }
    }

    #[test]
    fn an_echo_in_the_body_band_shortens_the_free_distance() {
        let grid = DirectionGrid::paper();
        let ranges = [80.0, 80.0, 80.0, 80.0, 80.0, 18.0, 80.0, 80.0];
        // The echo at π/4, 18 cm, lies 12.7 cm to the side: inside the 14 cm band ahead.
        let clear = clear_distance(grid, &ranges, grid.front(), 14.0, 80.0);
        assert!((clear - 18.0 * FRAC_PI_4.cos()).abs() < 1e-9);
        // At 25 cm it lies 17.7 cm to the side: outside.
        let ranges = [80.0, 80.0, 80.0, 80.0, 80.0, 25.0, 80.0, 80.0];
        assert_eq!(
            clear_distance(grid, &ranges, grid.front(), 14.0, 80.0),
            80.0
        );
    }

    #[test]
    fn avoid_enters_rotate_when_a_wall_is_ahead_and_turns_on_the_spot() {
        let mut avoid = Avoid::new(AvoidConfig::default());
        // A wall 18 cm ahead; the right side more open than the left.
        let frame = step(
            &mut avoid,
            &sensors(8, |a| {
                if a.abs() < 1e-9 {
                    18.0
                } else if a < 0.0 {
                    30.0
                } else {
                    70.0
                }
            }),
        );
        assert_eq!(avoid.state(), State::Rotate);
        assert_eq!(avoid.rotate_side_rad(), FRAC_PI_2);
        assert!(frame.tf().iter().all(|&g| g == 0.0), "TF 0: rotate");
        let grid = DirectionGrid::paper();
        assert_eq!(frame.pf()[grid.front()], -1.0, "the wall stays forbidden");
        let best = (0..8)
            .max_by(|&a, &b| frame.pf()[a].total_cmp(&frame.pf()[b]))
            .unwrap();
        assert_eq!(grid.angle(best), FRAC_PI_2, "steers to the open right side");
        assert!(frame.claims());
    }

    #[test]
    fn rotate_keeps_its_side_and_returns_to_avoid_only_once_facing_open_space() {
        let mut avoid = Avoid::new(AvoidConfig::default());
        step(&mut avoid, &sensors(8, wall_ahead(18.0)));
        assert_eq!(avoid.state(), State::Rotate);
        let side = avoid.rotate_side_rad();
        // Hysteresis: 30 cm ahead is above the entry threshold but below the exit one.
        step(&mut avoid, &sensors(8, wall_ahead(30.0)));
        assert_eq!(avoid.state(), State::Rotate);
        assert_eq!(avoid.rotate_side_rad(), side);
        let frame = step(&mut avoid, &sensors(8, corridor));
        assert_eq!(avoid.state(), State::Avoid);
        assert!(frame.tf()[4] > 0.0);
    }

    #[test]
    fn avoid_enters_narrow_between_two_close_walls_and_prefers_straight_ahead() {
        let mut avoid = Avoid::new(AvoidConfig::default());
        // A 44 cm gap: 22 cm either side, tight but not touching.
        let frame = step(&mut avoid, &sensors(8, gap(22.0)));
        assert_eq!(avoid.state(), State::Narrow);
        let grid = DirectionGrid::paper();
        for side in [grid.nearest(-FRAC_PI_2), grid.nearest(FRAC_PI_2)] {
            assert!(frame.pf()[side] >= 0.0, "no restraint from tight sides");
        }
        let best = (0..8)
            .max_by(|&a, &b| frame.pf()[a].total_cmp(&frame.pf()[b]))
            .unwrap();
        assert_eq!(best, grid.front());
        assert!(frame.tf()[grid.front()] > 0.0, "keeps driving");
        assert!(frame.claims());
        // In Avoid the same reading restrains the sides (Eq. 16 at 22 cm).
        assert!(AvoidConfig::default().range_potential(22.0) < 0.0);
    }

    #[test]
    fn narrow_returns_to_avoid_when_the_sides_open_and_to_rotate_on_a_wall_ahead() {
        let mut avoid = Avoid::new(AvoidConfig::default());
        step(&mut avoid, &sensors(8, gap(22.0)));
        assert_eq!(avoid.state(), State::Narrow);
        // Between the entry and exit thresholds: stays.
        step(&mut avoid, &sensors(8, gap(34.0)));
        assert_eq!(avoid.state(), State::Narrow);
        step(&mut avoid, &sensors(8, corridor));
        assert_eq!(avoid.state(), State::Avoid);

        step(&mut avoid, &sensors(8, gap(22.0)));
        assert_eq!(avoid.state(), State::Narrow);
        step(
            &mut avoid,
            &sensors(8, |a| gap(22.0)(a).min(wall_ahead(18.0)(a))),
        );
        assert_eq!(avoid.state(), State::Rotate);
    }

    #[test]
    fn a_touching_side_still_restrains_in_narrow() {
        let mut avoid = Avoid::new(AvoidConfig::default());
        let frame = step(
            &mut avoid,
            &sensors(8, |a| if a < -1.0 { 14.0 } else { gap(25.0)(a) }),
        );
        assert_eq!(avoid.state(), State::Narrow);
        assert_eq!(frame.pf()[DirectionGrid::paper().nearest(-FRAC_PI_2)], -1.0);
    }

    #[test]
    fn avoid_claims_control_when_an_obstacle_is_within_reaction_range_in_front() {
        let mut avoid = Avoid::new(AvoidConfig::default());
        let near_front = sensors(8, |a| {
            if (a - FRAC_PI_4).abs() < 1e-9 {
                35.0
            } else {
                80.0
            }
        });
        assert!(step(&mut avoid, &near_front).claims());
        let near_behind = sensors(8, |a| if a.abs() > 2.0 { 15.0 } else { 80.0 });
        assert!(!step(&mut avoid, &near_behind).claims());
        assert_eq!(avoid.state(), State::Avoid);
    }

    #[test]
    fn a_control_reset_drops_the_rotate_state_once() {
        let mut avoid = Avoid::new(AvoidConfig::default());
        let wall = sensors(8, wall_ahead(18.0));
        step(&mut avoid, &wall);
        assert_eq!(avoid.state(), State::Rotate);
        let control = ModuleControlFrame {
            epoch: 2,
            reset: 1,
            ..ModuleControlFrame::default()
        };
        // The reset takes Avoid back to its first state; the wall sends it to Rotate again at
        // once, so check with open space.
        let open = sensors(8, |_| 30.0);
        avoid.step(&ModuleInput {
            sensors: &open,
            control: &control,
        });
        assert_eq!(avoid.state(), State::Avoid);
    }

    #[test]
    fn avoid_works_on_fine_grids() {
        for n in [16, 32, 64] {
            let grid = DirectionGrid::new(n).unwrap();
            let mut avoid = Avoid::new(AvoidConfig::default());
            let frame = step(&mut avoid, &sensors(n, corridor));
            assert_eq!(avoid.state(), State::Avoid, "N = {n}");
            assert_eq!(frame.pf()[grid.front()], 1.0);
            assert!((frame.tf()[grid.front()] - 65.0).abs() < 1e-9);
            assert_eq!(frame.pf().len(), n);
            step(&mut avoid, &sensors(n, wall_ahead(18.0)));
            assert_eq!(avoid.state(), State::Rotate, "N = {n}");
            step(&mut avoid, &sensors(n, corridor));
            step(&mut avoid, &sensors(n, gap(22.0)));
            assert_eq!(avoid.state(), State::Narrow, "N = {n}");
        }
    }

    #[test]
    fn state_codes_round_trip() {
        for state in State::ALL {
            assert_eq!(State::from_code(state.code()), Some(state));
            assert!(!state.name().is_empty());
        }
        assert_eq!(State::from_code(3), None);
    }

    #[test]
    fn config_parses_from_toml_validates_and_refuses_unknown_fields() {
        let config: AvoidConfig = toml::from_str("forbid_below_cm = 18.0").unwrap();
        assert_eq!(config.forbid_below_cm, 18.0);
        assert_eq!(config.open_cm, 40.0);
        assert_eq!(config.validate(), Ok(()));
        assert!(toml::from_str::<AvoidConfig>("forbid_cm = 18.0").is_err());
        let bad = AvoidConfig {
            neutral_cm: 45.0,
            ..AvoidConfig::DEFAULT
        };
        assert_eq!(
            bad.validate().unwrap_err().to_string(),
            "neutral_cm (45) must be less than open_cm (40)"
        );
        let bad = AvoidConfig {
            stop_margin_cm: f64::NAN,
            ..AvoidConfig::DEFAULT
        };
        assert!(matches!(
            bad.validate(),
            Err(ConfigError::NotFiniteNonNegative {
                field: "stop_margin_cm",
                ..
            })
        ));
    }

    proptest! {
        #[test]
        fn avoid_output_is_bounded_for_any_ranges(
            n in prop::sample::select(vec![8usize, 16, 32, 64]),
            ticks in prop::collection::vec(
                (prop::collection::vec(0.0f64..=200.0, 64), proptest::num::f64::ANY),
                1..12,
            ),
        ) {
            let grid = DirectionGrid::new(n).unwrap();
            let mut avoid = Avoid::new(AvoidConfig::default());
            for (ranges, compass) in ticks {
                let mut frame = SensorFrame::empty(grid, 80.0);
                frame.ranges_mut().copy_from_slice(&ranges[..n]);
                frame.compass_rad = compass;
                let out = step(&mut avoid, &frame);
                prop_assert_eq!(out.pf().len(), n);
                for &p in out.pf() {
                    prop_assert!((-1.0..=1.0).contains(&p));
                }
                for &g in out.tf() {
                    prop_assert!(g.is_finite() && g >= 0.0);
                }
                prop_assert!(State::from_code(out.state).is_some());
            }
        }

        #[test]
        fn avoid_never_yields_nan_even_for_non_finite_ranges(
            ranges in prop::collection::vec(proptest::num::f64::ANY, 8),
        ) {
            let mut frame = SensorFrame::empty(DirectionGrid::paper(), 80.0);
            frame.ranges_mut().copy_from_slice(&ranges);
            let out = step(&mut Avoid::new(AvoidConfig::default()), &frame);
            prop_assert!(out.pf().iter().all(|p| (-1.0..=1.0).contains(p)));
            prop_assert!(out.tf().iter().all(|g| g.is_finite() && *g >= 0.0));
        }
    }
}
