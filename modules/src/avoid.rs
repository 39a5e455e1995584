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
//!   *Passing.* When the body's way straight ahead is blocked within
//!   [`AvoidConfig::reaction_cm`] (an obstacle genuinely ahead), the two ways around it may look
//!   alike, and a defuzzifier would average them into the obstacle. Avoid then passes it on one
//!   side (`passing.rs`: move aside onto the line through the gap, face the way, go through), and
//!   while it does the directions on the other side are restrained at least
//!   [`AvoidConfig::other_side_restraint`]: a preference, not a veto, so the other modules can
//!   still choose the other side when they want it enough. The pass ends once its way has been
//!   clear for [`AvoidConfig::side_hold_ticks`].
//! - **Rotate**: the front and every direction not yet open (path distance below Eq. 16's
//!   forbidding distance, or travel below [`AvoidConfig::rotate_exit_front_cm`], the same
//!   thresholds that end the state) are forbidden; the others get a steering potential centred on
//!   the latched side (±π/2). Nothing may pull the robot into the wall, and the composer's
//!   maximum lies on the turning side, so the robot turns (TF is 0: on the spot).
//! - **Narrow**: the breakpoints shrink to the gap: only directions whose path (over
//!   [`AvoidConfig::narrow_lookahead_cm`]) comes within [`AvoidConfig::narrow_touch_cm`] are
//!   forbidden; the others get a forward preference (1 ahead, falling off as a heading potential).
//!   The heading wanted leans from the axis (a pass's way, else the front) toward the middle of
//!   the gap, the more the farther off it, up to [`AvoidConfig::narrow_heading_max_rad`]; while
//!   it lies beyond [`AvoidConfig::narrow_heading_tolerance_rad`] from the front, the nearest
//!   direction on its side gains and the front loses, so the robot turns onto it and no farther.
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
//!
//! # Layout
//!
//! Avoid is split by mechanism. This file is the behaviour itself: its states, the transitions
//! between them, its claims, and the step that runs the others once a tick.
//!
//! - `config`: the parameters ([`AvoidConfig`]), their defaults and their checks.
//! - `readings`: what one tick's ranges and the echo memory show: echoes, shadow points, the
//!   room on either side, and the path and travel distances of every direction.
//! - `passing`: the passing of an obstacle ahead ([`PassPhase`]): the gap beside it, the side,
//!   the move aside onto the line through the gap, and the way past it.
//! - `potential`: Eq. 16, Table 1's weights, and the PF and TF each state writes.

mod config;
mod passing;
mod potential;
mod readings;

pub use config::AvoidConfig;
pub use passing::PassPhase;

use crate::perception::EchoMemory;
use crate::{Behaviour, ModuleInput, ResetLatch, sanitise};
use frames::{DirectionGrid, MAX_DIRECTIONS, ModuleId, PotentialFrame, Tick};
use passing::Passing;
use readings::{Distances, Readings, Room};
use std::f64::consts::{FRAC_PI_2, PI};

/// Tolerance for comparing grid angles with configured angles.
const ANGLE_EPSILON: f64 = 1e-9;

frames::code_enum! {
    /// Avoid's states (Fig. 6).
    pub enum State {
        /// Basic obstacle avoidance.
        Avoid = 0,
        /// A wall ahead: turn on the spot toward the more open side.
        Rotate = 1,
        /// Walls on both sides: pass straight through.
        Narrow = 2,
    }
}

impl State {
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

/// The Avoid module.
#[derive(Clone, Debug)]
pub struct Avoid {
    config: AvoidConfig,
    state: State,
    /// The side Rotate turns toward.
    rotate_side: Side,
    /// The tick Rotate was entered.
    rotate_since: Tick,
    /// The side Rotate turned toward, while Narrow lasts after a Rotate handed over to it.
    narrow_after_turn: Option<Side>,
    /// The obstacle being passed, if any.
    passing: Option<Passing>,
    memory: Box<EchoMemory>,
    reset_latch: ResetLatch,
    /// The room measured at the last step, for displays.
    last_room: Room,
}

impl Avoid {
    /// An Avoid module with `config`, in state Avoid.
    pub fn new(config: AvoidConfig) -> Self {
        Self {
            config,
            state: State::Avoid,
            rotate_side: Side::Left,
            rotate_since: 0,
            narrow_after_turn: None,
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

    fn transition(&mut self, readings: &Readings, distances: &Distances, tick: Tick) {
        let c = self.config;
        let grid = readings.grid;
        let n = grid.len();
        let front = grid.front();
        let front_travel = distances.travel[front];
        let between_walls = distances.room.between_walls(c.narrow_enter_side_cm);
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
                    self.narrow_after_turn = Some(self.rotate_side);
                    State::Narrow
                } else {
                    State::Rotate
                }
            }
            unchanged => unchanged,
        };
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
        // What a turn left behind is kept shut only while Narrow follows it, whichever way the
        // transition went (a pass decides the state on a path of its own).
        if self.state != State::Narrow {
            self.narrow_after_turn = None;
        }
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
        self.narrow_after_turn = None;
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
