//! Unit tests of Avoid.
//!
//! Single readings are built from range functions of the angle (`sensors`); runs over several
//! ticks use a small ray-cast world (`Sim`) in which the robot moves exactly as the motor
//! velocities it reports say, so that the echo memory sees a consistent world.

use super::passing::PassPlan;
use super::potential::eq_16;
use super::*;
use crate::perception::Point;
use crate::{AngularProfile, ConfigError};
use frames::{ModuleControlFrame, SensorFrame, TickPeriod};
use proptest::prelude::*;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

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

/// Walls `left` cm to the left and `right` cm to the right of the heading, open ahead and
/// behind (the PSD reads its maximum where the wall is beyond it).
fn walls(left: f64, right: f64) -> impl Fn(f64) -> f64 {
    move |angle: f64| {
        let lateral = angle.sin();
        if lateral > 1e-9 {
            (right / lateral).min(80.0)
        } else if lateral < -1e-9 {
            (left / -lateral).min(80.0)
        } else {
            80.0
        }
    }
}

/// A corridor `width` cm wide along the heading, the robot in its middle.
fn corridor(width: f64) -> impl Fn(f64) -> f64 {
    walls(width / 2.0, width / 2.0)
}

/// A wall `distance` cm straight ahead, across the `width` cm corridor.
fn wall_ahead(width: f64, distance: f64) -> impl Fn(f64) -> f64 {
    let corridor = corridor(width);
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

/// A straight wall from `a` to `b`, world coordinates in cm.
#[derive(Clone, Copy, Debug)]
struct Segment {
    a: (f64, f64),
    b: (f64, f64),
}

fn segment(a: (f64, f64), b: (f64, f64)) -> Segment {
    Segment { a, b }
}

/// An axis-aligned box from `(x0, y0)` to `(x1, y1)`, as its four sides.
fn block(x0: f64, y0: f64, x1: f64, y1: f64) -> [Segment; 4] {
    [
        segment((x0, y0), (x1, y0)),
        segment((x1, y0), (x1, y1)),
        segment((x1, y1), (x0, y1)),
        segment((x0, y1), (x0, y0)),
    ]
}

/// A little world of walls, the robot in it, and Avoid stepped once per tick on what the PSDs
/// see from where the robot is. The world's frame is the robot's convention: x, y with angles
/// positive from x toward y (clockwise seen from above, as the robot's θ).
struct Sim {
    avoid: Avoid,
    walls: Vec<Segment>,
    grid: DirectionGrid,
    x: f64,
    y: f64,
    heading: f64,
    tick: Tick,
}

impl Sim {
    fn new(n: usize, walls: Vec<Segment>) -> Self {
        Self::with_config(n, walls, AvoidConfig::DEFAULT)
    }

    fn with_config(n: usize, walls: Vec<Segment>, config: AvoidConfig) -> Self {
        Self {
            avoid: Avoid::new(config),
            walls,
            grid: DirectionGrid::new(n).unwrap(),
            x: 0.0,
            y: 0.0,
            heading: 0.0,
            tick: 0,
        }
    }

    /// The PSD range toward the robot-relative angle `angle` (80 cm when nothing is in reach).
    fn range(&self, angle: f64) -> f64 {
        let (dx, dy) = ((self.heading + angle).cos(), (self.heading + angle).sin());
        let mut nearest = 80.0_f64;
        for wall in &self.walls {
            let (ex, ey) = (wall.b.0 - wall.a.0, wall.b.1 - wall.a.1);
            let denominator = dx * ey - dy * ex;
            if denominator.abs() < 1e-12 {
                continue;
            }
            let (wx, wy) = (wall.a.0 - self.x, wall.a.1 - self.y);
            let t = (wx * ey - wy * ex) / denominator;
            let u = (wx * dy - wy * dx) / denominator;
            if t >= 0.0 && (0.0..=1.0).contains(&u) {
                nearest = nearest.min(t);
            }
        }
        nearest
    }

    /// What the PSDs read now, with the motor velocities of the step that led here.
    fn frame(&self, v: f64, omega: f64) -> SensorFrame {
        let mut frame = SensorFrame::empty(self.grid, 80.0);
        for (i, slot) in frame.ranges_mut().iter_mut().enumerate() {
            *slot = self.range(self.grid.angle(i));
        }
        frame.header.tick = self.tick;
        frame.motor_v_cm_s = v;
        frame.motor_omega_rad_s = omega;
        frame
    }

    /// Avoid's answer to the first reading, before any motion.
    fn look(&mut self) -> PotentialFrame {
        let frame = self.frame(0.0, 0.0);
        step(&mut self.avoid, &frame)
    }

    /// Drives one tick at `v` cm/s and `omega` rad/s (on the arc the memory assumes), then
    /// steps Avoid on the new reading.
    fn drive(&mut self, v: f64, omega: f64) -> PotentialFrame {
        let turn = omega * TickPeriod::DEFAULT.seconds();
        let half = turn / 2.0;
        let chord = if half.abs() < 1e-9 {
            v * TickPeriod::DEFAULT.seconds()
        } else {
            v * TickPeriod::DEFAULT.seconds() * half.sin() / half
        };
        self.x += chord * (self.heading + half).cos();
        self.y += chord * (self.heading + half).sin();
        self.heading += turn;
        self.tick += 1;
        let frame = self.frame(v, omega);
        step(&mut self.avoid, &frame)
    }
}

fn index_of(grid: DirectionGrid, angle: f64) -> usize {
    let i = grid.nearest(angle);
    assert!(
        (grid.angle(i) - angle).abs() < 1e-9,
        "{angle} is no grid angle"
    );
    i
}

/// The direction of the largest potential (the first of equals).
fn best(frame: &PotentialFrame) -> usize {
    let pf = frame.pf();
    (0..pf.len()).fold(0, |b, i| if pf[i] > pf[b] { i } else { b })
}

/// The paper's 8-direction grid.
fn paper() -> DirectionGrid {
    DirectionGrid::paper()
}

/// A frame on the `n`-grid at `tick`, reporting the motor velocities `v`, `omega`.
fn moving(n: usize, tick: Tick, v: f64, omega: f64, range: impl Fn(f64) -> f64) -> SensorFrame {
    let mut frame = sensors(n, range);
    frame.header.tick = tick;
    frame.motor_v_cm_s = v;
    frame.motor_omega_rad_s = omega;
    frame
}

/// Nothing in reach of any PSD.
fn open(_: f64) -> f64 {
    80.0
}

/// A wall ahead at 18 cm (inside the body's stopping distance: travel 3 cm), `left` and `right`
/// the ranges of every other direction on either side (straight behind counts as left).
fn wall_18_with_sides(left: f64, right: f64) -> impl Fn(f64) -> f64 {
    move |angle: f64| {
        if angle.abs() < 1e-9 {
            18.0
        } else if angle < 0.0 {
            left
        } else {
            right
        }
    }
}

fn on_side(side: Side, angle: f64) -> bool {
    side.contains(angle)
}

fn config_without_memory() -> AvoidConfig {
    AvoidConfig {
        memory_ticks: 0,
        ..AvoidConfig::DEFAULT
    }
}

// ---------------------------------------------------------------------------------------------
// Eq. 16 and Table 1
// ---------------------------------------------------------------------------------------------

#[test]
fn eq_16_holds_at_the_papers_breakpoints() {
    // The paper's Eq. 16: -1 below 20 cm, linear to 0 at 25 cm and to 1 at 40 cm.
    for (x, want) in [
        (0.0, -1.0),
        (19.99, -1.0),
        (20.0, -1.0),
        (22.5, -0.5),
        (25.0, 0.0),
        (32.5, 0.5),
        (37.0, 0.8),
        (40.0, 1.0),
        (80.0, 1.0),
        (f64::INFINITY, 1.0),
        (f64::NEG_INFINITY, -1.0),
        (f64::NAN, -1.0),
    ] {
        let got = eq_16(x, 20.0, 25.0, 40.0);
        assert!(
            (got - want).abs() < 1e-12,
            "Eq. 16({x}) = {got}, want {want}"
        );
    }
}

#[test]
fn range_potential_is_eq_16_on_the_configured_breakpoints() {
    let c = AvoidConfig::DEFAULT;
    let (forbid, neutral, open) = (c.forbid_below_cm, c.neutral_cm, c.open_cm);
    let mid_low = (forbid + neutral) / 2.0;
    let mid_high = (neutral + open) / 2.0;
    for (x, want) in [
        (forbid - 0.01, -1.0),
        (mid_low, -0.5),
        (neutral, 0.0),
        (mid_high, 0.5),
        (open, 1.0),
        (2.0 * open, 1.0),
        (f64::NAN, -1.0),
    ] {
        let got = c.range_potential(x);
        assert!((got - want).abs() < 1e-12, "p({x}) = {got}, want {want}");
    }
}

#[test]
fn direction_potential_is_the_smallest_of_eq_16_on_path_travel_and_range() {
    let c = AvoidConfig::DEFAULT;
    let far = c.max_range_cm;
    assert_eq!(c.direction_potential(far, far, far), 1.0);
    // Travel alone: Eq. 16 on block_forbid / block_neutral / block_open (10 / 30 / 60 cm).
    for (travel, want) in [
        (9.0, -1.0),
        (20.0, -0.5),
        (30.0, 0.0),
        (45.0, 0.5),
        (60.0, 1.0),
    ] {
        let got = c.direction_potential(far, travel, far);
        assert!(
            (got - want).abs() < 1e-12,
            "travel {travel}: {got} != {want}"
        );
    }
    // Range alone: Eq. 16 from forbid_below / neutral up to range_open (15 / 20 / 80 cm): only
    // a PSD that sees nothing is fully open.
    for (range, want) in [(14.0, -1.0), (20.0, 0.0), (50.0, 0.5), (79.0, 59.0 / 60.0)] {
        let got = c.direction_potential(far, far, range);
        assert!((got - want).abs() < 1e-12, "range {range}: {got} != {want}");
    }
    // Path alone: range_potential.
    assert!((c.direction_potential(30.0, far, far) - c.range_potential(30.0)).abs() < 1e-12);
    // Together: the smallest. Path 30 → 0.5, travel 40 → 1/3, range 80 → 1.
    let got = c.direction_potential(30.0, 40.0, far);
    assert!((got - 1.0 / 3.0).abs() < 1e-12, "{got}");
    // NaN anywhere forbids.
    assert_eq!(c.direction_potential(far, f64::NAN, far), -1.0);
}

#[test]
fn table_1_weights_hold_on_the_paper_grid_and_interpolate_on_finer_ones() {
    let c = AvoidConfig::DEFAULT;
    let grid = paper();
    // θ = -π, -3π/4, ..., 3π/4: W = 0, 0.25, 0.5, 0.75, 1 ahead, then back down.
    let want = [0.0, 0.25, 0.5, 0.75, 1.0, 0.75, 0.5, 0.25];
    for (i, w) in want.iter().enumerate() {
        assert!((c.weight_at(grid.angle(i)) - w).abs() < 1e-12, "θ_{i}");
    }
    // Linear in |θ| between the paper's directions (16- and 32-grid angles).
    for (angle, w) in [
        (PI / 8.0, 0.875),
        (-PI / 8.0, 0.875),
        (-5.0 * PI / 8.0, 0.375),
        (PI / 16.0, 0.9375),
        (15.0 * PI / 16.0, 0.0625),
        (PI, 0.0),
    ] {
        assert!((c.weight_at(angle) - w).abs() < 1e-12, "θ = {angle}");
    }
    for n in [16, 32, 64] {
        let grid = DirectionGrid::new(n).unwrap();
        for i in 0..n {
            let want = 1.0 - grid.angle(i).abs() / PI;
            assert!(
                (c.weight_at(grid.angle(i)) - want).abs() < 1e-12,
                "N = {n}, θ_{i}"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Avoid state: PF, TF, centring, claims
// ---------------------------------------------------------------------------------------------

#[test]
fn an_open_corridor_grades_the_pf_drives_ahead_and_claims_nothing() {
    let grid = paper();
    let mut avoid = Avoid::new(AvoidConfig::DEFAULT);
    // 100 cm wide, centred: the walls 50 cm either side.
    let frame = step(&mut avoid, &sensors(8, corridor(100.0)));
    assert_eq!(avoid.state(), State::Avoid);
    assert_eq!(frame.state, State::Avoid.code());
    let pf = frame.pf();
    let front = grid.front();
    let (diagonals, sides) = ([3, 5], [2, 6]);
    assert_eq!(pf[front], 1.0, "nothing in reach ahead: fully open");
    for d in diagonals {
        // The diagonal PSDs see the walls at 71 cm: below 1 (graded), but open.
        assert!(pf[d] > 0.0 && pf[d] < 1.0, "diagonal θ_{d}: {}", pf[d]);
    }
    for s in sides {
        assert!(pf[s] > 0.0 && pf[s] <= pf[front], "side θ_{s}: {}", pf[s]);
        for d in diagonals {
            assert!(pf[s] <= pf[d], "the sides are no better than the diagonals");
        }
    }
    assert_eq!(pf[3], pf[5], "a centred robot sees both ways alike");
    // Open space behind never attracts.
    for behind in [0, 1, 7] {
        assert_eq!(pf[behind], 0.0, "θ_{behind}");
    }
    // TF ahead: the free travel (80 cm, the PSD's maximum) less the stop margin; the room cap
    // (3 × (50 - 12) cm) does not bind.
    let c = AvoidConfig::DEFAULT;
    let want = c.max_range_cm - c.stop_margin_cm;
    assert!(want < c.clearance_speed_gain * (50.0 - c.robot_radius_cm));
    assert!(
        (frame.tf()[front] - want).abs() < 1e-9,
        "{}",
        frame.tf()[front]
    );
    assert_eq!(frame.tf()[0], 0.0, "W = 0 behind");
    assert!(
        !frame.claims(),
        "a centred robot in a corridor reacts to nothing"
    );
}

#[test]
fn tf_is_the_weighted_free_travel_capped_by_the_room() {
    let c = AvoidConfig::DEFAULT;
    let grid = paper();
    let body = c.robot_radius_cm + c.travel_margin_cm;
    // Every PSD reads 50 cm: along each direction the body meets the echo straight ahead of it
    // after 50 - 15 cm, and the nearest echoes beside the path are the ones at ±90°, 50 cm
    // away. TF_i = W(θ_i) · min(travel - stop margin, gain · (path - radius)).
    let mut avoid = Avoid::new(c);
    let frame = step(&mut avoid, &sensors(8, |_| 50.0));
    let free = 50.0 - body - c.stop_margin_cm;
    let room = c.clearance_speed_gain * (50.0 - c.robot_radius_cm);
    assert!(free < room, "this case is capped by the travel");
    for (i, &g) in frame.tf().iter().enumerate() {
        let want = c.weight_at(grid.angle(i)) * free.min(room);
        assert!((g - want).abs() < 1e-9, "θ_{i}: {g} != {want}");
    }
    // A 70 cm corridor: nothing ahead (travel 80 cm) but the walls 35 cm beside the path: the
    // room caps the speed at gain · (35 - 12) cm.
    let mut avoid = Avoid::new(c);
    let frame = step(&mut avoid, &sensors(8, corridor(70.0)));
    assert_eq!(avoid.state(), State::Avoid);
    let want = c.clearance_speed_gain * (35.0 - c.robot_radius_cm);
    assert!(
        want < c.max_range_cm - c.stop_margin_cm,
        "this case is capped by the room"
    );
    let got = frame.tf()[grid.front()];
    assert!((got - want).abs() < 1e-9, "{got} != {want}");
}

#[test]
fn corridor_centring_moves_the_preference_toward_the_middle() {
    let grid = paper();
    let (front, right_diagonal, left_diagonal) = (grid.front(), 5, 3);
    let c = AvoidConfig::DEFAULT;
    // Walls 35 cm left and 65 cm right: the room reads 35 cm left and at least 60 cm right
    // (the shadow point beside the right echo lies at 65 sin(3π/8) cm), so the robot is at least
    // 12.5 cm off the middle, beyond the deadband plus span (3 + 6 cm): full steering.
    let mut avoid = Avoid::new(c);
    let frame = step(&mut avoid, &sensors(8, walls(35.0, 65.0)));
    assert_eq!(avoid.state(), State::Avoid);
    let (left, right) = avoid.room_cm();
    assert!(
        (right - left) / 2.0 >= c.centre_deadband_cm + c.centre_span_cm,
        "{left} {right}"
    );
    let pf = frame.pf();
    assert!(
        pf[right_diagonal] > pf[front],
        "the diagonal toward the middle wins: {pf:?}"
    );
    assert_eq!(
        pf[left_diagonal], 0.0,
        "the diagonal away from the middle is dropped"
    );
    assert!(
        pf[front] < 1.0 && pf[front] > 0.0,
        "the front loses but stays open"
    );
    // The mirror image steers the other way.
    let mut avoid = Avoid::new(AvoidConfig::DEFAULT);
    let frame = step(&mut avoid, &sensors(8, walls(65.0, 35.0)));
    let pf = frame.pf();
    assert!(pf[left_diagonal] > pf[front], "{pf:?}");
    assert_eq!(pf[right_diagonal], 0.0);
    // One wall only (the other beyond centre_walls_within_cm): no centring, the front keeps
    // its Eq. 16 value (its path passes the left wall 35 cm away), not 1 - centre_gain of it.
    let mut avoid = Avoid::new(c);
    let frame = step(&mut avoid, &sensors(8, walls(35.0, 200.0)));
    assert!((frame.pf()[front] - c.range_potential(35.0)).abs() < 1e-12);
}

#[test]
fn avoid_claims_for_an_obstacle_within_reaction_distance_ahead_but_not_for_one_behind() {
    let c = AvoidConfig::DEFAULT;
    let body = c.robot_radius_cm + c.travel_margin_cm;
    let grid = paper();
    let ahead = |distance: f64| move |angle: f64| if angle == 0.0 { distance } else { 80.0 };
    // An echo straight ahead at 60 cm: the body reaches it after 45 cm < reaction (50 cm).
    let near = c.reaction_cm + body - 5.0;
    let mut avoid = Avoid::new(c);
    let frame = step(&mut avoid, &sensors(8, ahead(near)));
    assert_eq!(avoid.state(), State::Avoid);
    assert!(frame.claims(), "an obstacle {near} cm ahead");
    // At 70 cm the body has 55 cm: beyond the reaction distance.
    let far = c.reaction_cm + body + 5.0;
    let mut avoid = Avoid::new(c);
    assert!(
        !step(&mut avoid, &sensors(8, ahead(far))).claims(),
        "{far} cm ahead"
    );
    // Close behind: straight behind at 15 cm (farther back than the robot's radius, so no wall
    // beside it): nothing to claim for, and the obstacle behind only restrains.
    let mut avoid = Avoid::new(c);
    let behind = |angle: f64| if angle.abs() > 3.0 { 15.0 } else { 80.0 };
    let frame = step(&mut avoid, &sensors(8, behind));
    assert_eq!(avoid.state(), State::Avoid);
    assert!(!frame.claims());
    assert_eq!(frame.pf()[0], -1.0, "straight behind, 15 cm: forbidden");
    assert_eq!(frame.pf()[grid.front()], 1.0, "ahead is untouched");
}

// ---------------------------------------------------------------------------------------------
// Rotate
// ---------------------------------------------------------------------------------------------

#[test]
fn a_wall_close_ahead_enters_rotate_toward_the_more_open_side() {
    let grid = paper();
    for (left, right, side) in [(30.0, 70.0, Side::Right), (70.0, 30.0, Side::Left)] {
        let mut avoid = Avoid::new(AvoidConfig::DEFAULT);
        let frame = step(&mut avoid, &sensors(8, wall_18_with_sides(left, right)));
        assert_eq!(avoid.state(), State::Rotate, "left {left}, right {right}");
        assert_eq!(frame.state, State::Rotate.code());
        assert_eq!(avoid.rotate_side_rad(), side.angle_rad());
        assert!(
            frame.tf().iter().all(|&g| g == 0.0),
            "TF 0: turn on the spot"
        );
        assert_eq!(frame.pf()[grid.front()], -1.0, "the wall stays forbidden");
        for i in 0..8 {
            let angle = grid.angle(i);
            if !on_side(side, angle) {
                assert_eq!(frame.pf()[i], -1.0, "θ_{i} is not on the turning side");
            }
        }
        let best = best(&frame);
        assert!(frame.pf()[best] > 0.0);
        assert!(
            on_side(side, grid.angle(best)),
            "best θ_{best} on the latched side"
        );
        assert!(frame.claims());
    }
}

#[test]
fn rotate_attracts_open_directions_on_its_side_at_least_the_open_floor() {
    // A steering profile that is zero away from the side itself, so that whatever an open
    // direction gets comes from the floor.
    let config = AvoidConfig {
        rotate_steer_profile: AngularProfile([1.0, 0.0, 0.0, 0.0, 0.0]),
        ..AvoidConfig::DEFAULT
    };
    let grid = paper();
    // A wall 18 cm ahead across a 100 cm corridor: a tie, so Rotate turns left. Back-left the
    // PSD sees the side wall 71 cm away: open; ahead-left it sees the wall ahead 25.5 cm away,
    // too near for the exit travel: closed.
    let mut avoid = Avoid::new(config);
    let frame = step(&mut avoid, &sensors(8, wall_ahead(100.0, 18.0)));
    assert_eq!(avoid.state(), State::Rotate);
    assert_eq!(avoid.rotate_side_rad(), -FRAC_PI_2);
    let pf = frame.pf();
    let back_left = index_of(grid, -3.0 * FRAC_PI_4);
    assert_eq!(pf[back_left], config.rotate_open_floor, "{pf:?}");
    assert_eq!(
        pf[index_of(grid, -FRAC_PI_4)],
        -1.0,
        "ahead-left touches the wall ahead"
    );
    for (i, &p) in pf.iter().enumerate() {
        let angle = grid.angle(i);
        if on_side(Side::Left, angle) {
            assert!(p == -1.0 || p >= config.rotate_open_floor, "θ_{i}: {p}");
        } else {
            assert_eq!(p, -1.0, "θ_{i}");
        }
    }
}

#[test]
fn rotate_holds_between_its_entry_and_exit_thresholds() {
    // The readings jump between scenes no motion explains: no memory, so that each tick is
    // judged on its own readings.
    let config = config_without_memory();
    let c = config;
    let body = c.robot_radius_cm + c.travel_margin_cm;
    // The wall at 35 cm leaves the body 20 cm of travel: more than the entry threshold (5 cm),
    // less than the exit one (25 cm).
    let between = 35.0;
    assert!(between - body > c.rotate_enter_front_cm && between - body < c.rotate_exit_front_cm);
    let mut avoid = Avoid::new(config);
    step(
        &mut avoid,
        &moving(8, 1, 0.0, 0.0, wall_18_with_sides(30.0, 70.0)),
    );
    assert_eq!(avoid.state(), State::Rotate);
    let side = avoid.rotate_side_rad();
    for tick in 2..10 {
        let frame = step(
            &mut avoid,
            &moving(8, tick, 0.0, 1.0, wall_ahead(100.0, between)),
        );
        assert_eq!(avoid.state(), State::Rotate, "tick {tick}");
        assert_eq!(avoid.rotate_side_rad(), side, "the side stays latched");
        assert!(frame.tf().iter().all(|&g| g == 0.0));
    }
    // The same reading does not send a fresh Avoid into Rotate: it is the hysteresis.
    let mut fresh = Avoid::new(config);
    step(
        &mut fresh,
        &moving(8, 1, 0.0, 0.0, wall_ahead(100.0, between)),
    );
    assert_eq!(fresh.state(), State::Avoid);
    // Open ahead: back to Avoid.
    let frame = step(&mut avoid, &moving(8, 10, 0.0, 1.0, corridor(100.0)));
    assert_eq!(avoid.state(), State::Avoid);
    assert!(frame.tf()[paper().front()] > 0.0);
}

#[test]
fn rotate_gives_up_waiting_for_an_open_front_after_its_patience() {
    let config = config_without_memory();
    let c = config;
    let mut avoid = Avoid::new(config);
    step(
        &mut avoid,
        &moving(8, 1, 0.0, 0.0, wall_18_with_sides(30.0, 70.0)),
    );
    assert_eq!(avoid.state(), State::Rotate);
    // The wall 35 cm ahead: travel 20 cm, not open (< 25 cm) but not blocked either (at least
    // twice the entry threshold).
    let mut left_at = None;
    for tick in 2..(2 + 2 * c.rotate_patience_ticks) {
        step(
            &mut avoid,
            &moving(8, tick, 0.0, 1.0, wall_ahead(100.0, 35.0)),
        );
        if avoid.state() != State::Rotate {
            left_at = Some(tick);
            break;
        }
    }
    assert_eq!(
        left_at,
        Some(1 + c.rotate_patience_ticks),
        "patience counts from the entry"
    );
    assert_eq!(avoid.state(), State::Avoid);
}

/// A corridor 100 cm wide along +x, closed by a wall 18 cm ahead of the robot, with a side
/// corridor opening to the right (+y) just before the end wall.
fn corner_to_the_right() -> Vec<Segment> {
    vec![
        segment((-300.0, -50.0), (18.0, -50.0)),
        segment((18.0, -50.0), (18.0, 300.0)),
        segment((-300.0, 50.0), (-80.0, 50.0)),
        segment((-80.0, 50.0), (-80.0, 300.0)),
    ]
}

#[test]
fn rotate_ends_once_the_turn_faces_open_space() {
    let c = AvoidConfig::DEFAULT;
    let body = c.robot_radius_cm + c.travel_margin_cm;
    let mut sim = Sim::new(8, corner_to_the_right());
    let frame = sim.look();
    assert_eq!(sim.avoid.state(), State::Rotate);
    assert_eq!(
        sim.avoid.rotate_side_rad(),
        FRAC_PI_2,
        "the side corridor is on the right"
    );
    assert!(frame.claims());
    let front = sim.grid.front();
    let mut exit = None;
    // Turn right (clockwise) at 1 rad/s, as the composer would on this PF, for at most a
    // half turn.
    for _ in 0..63 {
        let frame = sim.drive(0.0, 1.0);
        if sim.avoid.state() != State::Rotate {
            exit = Some(frame);
            break;
        }
        assert!(frame.tf().iter().all(|&g| g == 0.0));
        assert_eq!(frame.pf()[front], -1.0);
        assert_eq!(sim.avoid.rotate_side_rad(), FRAC_PI_2);
    }
    let frame = exit.expect("Rotate ends within a half turn");
    assert_eq!(sim.avoid.state(), State::Avoid);
    // It ended facing open space: the PSD ahead sees at least the exit travel beyond the body,
    // the Avoid PF ahead is positive, and the robot turned to the right, into the side
    // corridor, not back down the corridor it came from.
    assert!(
        sim.range(0.0) >= c.rotate_exit_front_cm + body,
        "{}",
        sim.range(0.0)
    );
    assert!(frame.pf()[front] > 0.0);
    assert!(frame.tf()[front] > 0.0);
    assert!(
        sim.heading > FRAC_PI_4 && sim.heading < 3.0 * FRAC_PI_4,
        "{}",
        sim.heading
    );
}

#[test]
fn rotate_turns_on_toward_its_side_when_nothing_is_open_yet() {
    let grid = paper();
    // A box around the robot: 18 cm ahead and behind, 18 cm on one side and 20 cm on the other
    // (the roomier side is latched). No direction can travel the exit distance: all closed.
    for (left, right, side) in [(18.0, 20.0, Side::Right), (20.0, 18.0, Side::Left)] {
        let walls = vec![
            segment((18.0, -100.0), (18.0, 100.0)),
            segment((-18.0, -100.0), (-18.0, 100.0)),
            segment((-100.0, -left), (100.0, -left)),
            segment((-100.0, right), (100.0, right)),
        ];
        let mut sim = Sim::new(8, walls);
        sim.look();
        assert_eq!(sim.avoid.state(), State::Rotate);
        assert_eq!(sim.avoid.rotate_side_rad(), side.angle_rad());
        let omega = side.angle_rad().signum();
        // Turning on the spot in the box never opens anything; the PF must keep the composed
        // θ on the latched side all the same, tick after tick.
        for k in 0..40 {
            let frame = sim.drive(0.0, omega);
            assert_eq!(sim.avoid.state(), State::Rotate, "tick {k}");
            assert_eq!(sim.avoid.rotate_side_rad(), side.angle_rad(), "tick {k}");
            let pf = frame.pf();
            let (mut this_side, mut other) = (false, false);
            for (i, &p) in pf.iter().enumerate() {
                let angle = grid.angle(i);
                if p > 0.0 {
                    if on_side(side, angle) {
                        this_side = true;
                    } else {
                        other = true;
                    }
                }
            }
            assert!(
                this_side,
                "tick {k}: something on the latched side attracts: {pf:?}"
            );
            assert!(!other, "tick {k}: nothing elsewhere attracts: {pf:?}");
            assert!(on_side(side, grid.angle(best(&frame))), "tick {k}");
            assert!(frame.tf().iter().all(|&g| g == 0.0));
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Narrow
// ---------------------------------------------------------------------------------------------

/// A corridor 120 cm wide (±60 cm) up to x = 0, then a passage 44 cm wide (±22 cm) up to
/// x = `end`, closed there when `closed`.
fn passage(end: f64, closed: bool) -> Vec<Segment> {
    let mut walls = Vec::new();
    for sign in [-1.0, 1.0] {
        walls.push(segment((-300.0, 60.0 * sign), (0.0, 60.0 * sign)));
        walls.push(segment((0.0, 60.0 * sign), (0.0, 22.0 * sign)));
        walls.push(segment((0.0, 22.0 * sign), (end, 22.0 * sign)));
    }
    if closed {
        walls.push(segment((end, -22.0), (end, 22.0)));
    }
    walls
}

/// Drives straight at 20 cm/s from x = -60 (`y` off the passage's axis) until `x` cm into the
/// 44 cm passage; the last frame.
fn drive_into_passage(n: usize, y: f64, x: f64) -> (Sim, PotentialFrame) {
    let mut sim = Sim::new(n, passage(400.0, false));
    sim.x = -60.0;
    sim.y = y;
    let mut frame = sim.look();
    while sim.x < x {
        frame = sim.drive(20.0, 0.0);
    }
    (sim, frame)
}

#[test]
fn two_close_walls_enter_narrow_which_prefers_ahead_when_centred() {
    let c = AvoidConfig::DEFAULT;
    let grid = paper();
    // The passage's walls are 22 cm either side, below narrow_enter_side_cm (30 cm).
    assert!(22.0 < c.narrow_enter_side_cm);
    let (sim, frame) = drive_into_passage(8, 0.0, 30.0);
    assert_eq!(sim.avoid.state(), State::Narrow);
    assert_eq!(frame.state, State::Narrow.code());
    let pf = frame.pf();
    assert_eq!(best(&frame), grid.front(), "{pf:?}");
    assert_eq!(pf[grid.front()], 1.0);
    assert!(pf.iter().all(|&p| p >= 0.0), "nothing touches: {pf:?}");
    assert_eq!(pf[3], pf[5], "centred: no side preferred");
    assert!(frame.tf()[grid.front()] > 0.0, "keeps driving");
    assert!(frame.claims());
}

#[test]
fn narrow_steers_toward_the_middle_when_off_centre() {
    let grid = paper();
    let (front, left_diagonal, right_diagonal) = (grid.front(), 3, 5);
    // 4 cm right of the passage's axis the left side is roomier, 4 cm left the right side.
    for (y, toward, away) in [
        (4.0, left_diagonal, right_diagonal),
        (-4.0, right_diagonal, left_diagonal),
    ] {
        let (sim, frame) = drive_into_passage(8, y, 30.0);
        assert_eq!(sim.avoid.state(), State::Narrow, "y = {y}");
        let pf = frame.pf();
        assert!(pf[toward] > pf[front], "y = {y}: {pf:?}");
        assert!(pf[toward] > pf[away], "y = {y}: {pf:?}");
        assert!(pf[front] > 0.0, "y = {y}: ahead stays passable");
        assert_eq!(best(&frame), toward, "y = {y}: {pf:?}");
    }
}

/// Narrow steers on the heading as well as the offset: going through a gap centred but 20°
/// off the pass's way, the robot turns back onto the way; steering on the offset alone, it
/// would drive on along its front (the grid direction nearest the way), 20° off, toward the
/// gap's side.
#[test]
fn narrow_turns_a_centred_robot_back_onto_the_pass_way() {
    let grid = paper();
    let (front, right_diagonal) = (grid.front(), 5);
    // 30 cm into the passage, on its axis, heading 20° left of it (no memory: what the PSDs
    // see now is all there is).
    let mut sim = Sim::with_config(8, passage(400.0, false), config_without_memory());
    sim.x = 30.0;
    sim.heading = -20f64.to_radians();
    let plan = PassPlan {
        shift_cm: 0.0,
        gap_cm: 44.0,
    };
    sim.avoid.passing = Some(Passing {
        side: Side::Right,
        way_rad: 20f64.to_radians(),
        last_blocked: sim.tick,
        started: sim.tick,
        phase_since: sim.tick,
        shut_ticks: 0,
        open_ticks: 0,
        blocked_ticks: 0,
        aside_best: (0.0, sim.tick),
        plan: Some(plan),
        last_plan: plan,
        phase: PassPhase::Through,
    });
    let frame = sim.look();
    assert_eq!(sim.avoid.state(), State::Narrow);
    let pf = frame.pf();
    assert_eq!(
        best(&frame),
        right_diagonal,
        "turns right, back onto the way: {pf:?}"
    );
    assert!(pf[front] > 0.0, "ahead stays passable: {pf:?}");
}

#[test]
fn narrow_forbids_the_directions_that_touch() {
    let c = AvoidConfig::DEFAULT;
    let body = c.robot_radius_cm + c.travel_margin_cm;
    let grid = paper();
    // 4 cm left of the axis: the left PSD reads 18 cm, so the body could travel only 3 cm to
    // the left, less than narrow_block_cm.
    let (sim, frame) = drive_into_passage(8, -4.0, 30.0);
    assert_eq!(sim.avoid.state(), State::Narrow);
    let left = index_of(grid, -FRAC_PI_2);
    assert!(sim.range(-FRAC_PI_2) - body < c.narrow_block_cm);
    assert_eq!(frame.pf()[left], -1.0, "{:?}", frame.pf());
    assert_eq!(frame.tf()[left], 0.0, "no travel into the wall");
    // The right PSD reads 26 cm: 11 cm of travel, not touching.
    let right = index_of(grid, FRAC_PI_2);
    assert!(frame.pf()[right] >= 0.0, "{:?}", frame.pf());
}

/// A corridor 120 cm wide up to x = 0, a passage 44 cm wide (±22 cm) up to x = 80, 68 cm wide
/// (±34 cm) up to x = 180, then a corridor 120 cm wide again.
fn widening_passage() -> Vec<Segment> {
    let mut walls = Vec::new();
    for sign in [-1.0, 1.0] {
        walls.push(segment((-300.0, 60.0 * sign), (0.0, 60.0 * sign)));
        walls.push(segment((0.0, 60.0 * sign), (0.0, 22.0 * sign)));
        walls.push(segment((0.0, 22.0 * sign), (80.0, 22.0 * sign)));
        walls.push(segment((80.0, 22.0 * sign), (80.0, 34.0 * sign)));
        walls.push(segment((80.0, 34.0 * sign), (180.0, 34.0 * sign)));
        walls.push(segment((180.0, 34.0 * sign), (180.0, 60.0 * sign)));
        walls.push(segment((180.0, 60.0 * sign), (500.0, 60.0 * sign)));
    }
    walls
}

#[test]
fn narrow_holds_between_its_thresholds_and_returns_to_avoid_when_a_side_opens() {
    let c = AvoidConfig::DEFAULT;
    assert!(34.0 >= c.narrow_enter_side_cm && 34.0 < c.narrow_exit_side_cm);
    let mut sim = Sim::new(8, widening_passage());
    sim.x = -60.0;
    sim.look();
    assert_eq!(sim.avoid.state(), State::Avoid);
    let mut narrow = false;
    // Drive straight through at 40 cm/s (2 cm per tick).
    while sim.x < 260.0 {
        let frame = sim.drive(40.0, 0.0);
        let state = sim.avoid.state();
        if (20.0..160.0).contains(&sim.x) {
            // In the passage, and then 34 cm either side: between the thresholds, Narrow holds.
            assert_eq!(state, State::Narrow, "x = {:.0}", sim.x);
            assert!(frame.claims());
            narrow = true;
        }
        if (130.0..160.0).contains(&sim.x) {
            // A fresh Avoid on the same reading would not enter Narrow: it is the hysteresis.
            let mut fresh = Avoid::new(c);
            step(&mut fresh, &sim.frame(0.0, 0.0));
            assert_eq!(fresh.state(), State::Avoid, "x = {:.0}", sim.x);
        }
        if sim.x > 220.0 {
            // 60 cm either side, the narrow parts behind: Avoid again.
            assert_eq!(state, State::Avoid, "x = {:.0}", sim.x);
        }
    }
    assert!(narrow);
}

#[test]
fn narrow_turns_to_rotate_on_a_wall_ahead() {
    let c = AvoidConfig::DEFAULT;
    let body = c.robot_radius_cm + c.travel_margin_cm;
    // The 44 cm passage closed by a wall at x = 80.
    let mut sim = Sim::new(8, passage(80.0, true));
    sim.x = -60.0;
    sim.look();
    let mut narrow = false;
    let mut rotated = false;
    for _ in 0..200 {
        sim.drive(20.0, 0.0);
        let wall = 80.0 - sim.x;
        if sim.x > 20.0 && wall > body + c.rotate_enter_front_cm + 0.5 {
            assert_eq!(sim.avoid.state(), State::Narrow, "wall {wall:.1} cm ahead");
            narrow = true;
        } else if wall < body + c.rotate_enter_front_cm - 0.5 {
            assert_eq!(sim.avoid.state(), State::Rotate, "wall {wall:.1} cm ahead");
            rotated = true;
            break;
        }
    }
    assert!(narrow && rotated);
}

// ---------------------------------------------------------------------------------------------
// Echo memory
// ---------------------------------------------------------------------------------------------

fn remembered(avoid: &Avoid) -> Vec<(f64, f64)> {
    avoid.memory.points().iter().map(|p| (p.x, p.y)).collect()
}

#[test]
fn a_remembered_echo_keeps_restraining_after_the_psds_lose_it() {
    let c = AvoidConfig::DEFAULT;
    let body = c.robot_radius_cm + c.travel_margin_cm;
    let grid = paper();
    let right = index_of(grid, FRAC_PI_2);
    let post = |angle: f64| {
        if (angle - FRAC_PI_4).abs() < 1e-9 {
            30.0
        } else {
            80.0
        }
    };
    let mut avoid = Avoid::new(c);
    step(&mut avoid, &moving(8, 1, 0.0, 0.0, post));
    let (px, py) = (30.0 * FRAC_PI_4.cos(), 30.0 * FRAC_PI_4.sin());
    // Drive 10 ticks at 20 cm/s: 10 cm ahead. The post (at 45° and 30 cm when seen) is now at
    // 62°, between two PSDs: none sees it.
    let mut frame = None;
    for tick in 2..=11 {
        frame = Some(step(&mut avoid, &moving(8, tick, 20.0, 0.0, open)));
    }
    let frame = frame.unwrap();
    let points = remembered(&avoid);
    assert_eq!(points.len(), 1, "{points:?}");
    let (x, y) = points[0];
    assert!(
        (x - (px - 10.0)).abs() < 1e-9 && (y - py).abs() < 1e-9,
        "{points:?}"
    );
    // Toward the right the body touches it after along - √(r² - across²); the point lies
    // beyond the 20 cm lookahead of that path, so only the travel limits the TF.
    let travel = y - (body * body - x * x).sqrt();
    let want_tf = c.weight_at(FRAC_PI_2) * (travel - c.stop_margin_cm);
    assert!(
        (frame.tf()[right] - want_tf).abs() < 1e-9,
        "{} != {want_tf}",
        frame.tf()[right]
    );
    let want_pf = c.direction_potential(c.max_range_cm, travel, c.max_range_cm);
    assert!(want_pf < 0.0);
    assert!(
        (frame.pf()[right] - want_pf).abs() < 1e-9,
        "{:?}",
        frame.pf()
    );
    // Without the memory the same reading leaves the right fully open.
    let mut fresh = Avoid::new(c);
    let frame = step(&mut fresh, &moving(8, 11, 20.0, 0.0, open));
    assert_eq!(frame.pf()[right], 1.0);
}

#[test]
fn a_remembered_echo_beside_the_robot_keeps_its_room() {
    let mut avoid = Avoid::new(AvoidConfig::DEFAULT);
    // A wall post 20 cm to the right, seen once; then driving on at 20 cm/s (1 cm per tick).
    let post = |angle: f64| {
        if (angle - FRAC_PI_2).abs() < 1e-9 {
            20.0
        } else {
            80.0
        }
    };
    step(&mut avoid, &moving(8, 1, 0.0, 0.0, post));
    // While the PSD sees it, its shadow points (half a spacing to either side, at 3π/8 and
    // 5π/8) are the nearest.
    let shadow = 20.0 * (3.0 * PI / 8.0).sin();
    assert!(
        (avoid.room_cm().1 - shadow).abs() < 1e-9,
        "{:?}",
        avoid.room_cm()
    );
    for tick in 2..=6 {
        step(&mut avoid, &moving(8, tick, 20.0, 0.0, open));
        // 1 to 5 cm behind the centre: still beside the body.
        assert!(
            (avoid.room_cm().1 - 20.0).abs() < 1e-9,
            "tick {tick}: {:?}",
            avoid.room_cm()
        );
    }
    // Once more than the radius behind the centre (12 cm), it is no longer beside the robot.
    for tick in 7..=20 {
        step(&mut avoid, &moving(8, tick, 20.0, 0.0, open));
    }
    assert_eq!(avoid.room_cm().1, 80.0);
    assert_eq!(remembered(&avoid).len(), 1, "behind, but still remembered");
}

#[test]
fn a_remembered_echo_is_forgotten_after_memory_ticks() {
    let c = AvoidConfig::DEFAULT;
    let mut avoid = Avoid::new(c);
    let post = |angle: f64| {
        if (angle - FRAC_PI_2).abs() < 1e-9 {
            20.0
        } else {
            80.0
        }
    };
    let seen = 1;
    step(&mut avoid, &moving(8, seen, 0.0, 0.0, post));
    // Standing still, seeing nothing more.
    for tick in seen + 1..seen + c.memory_ticks {
        step(&mut avoid, &moving(8, tick, 0.0, 0.0, open));
        assert_eq!(remembered(&avoid).len(), 1, "tick {tick}");
        assert!((avoid.room_cm().1 - 20.0).abs() < 1e-9);
    }
    step(
        &mut avoid,
        &moving(8, seen + c.memory_ticks, 0.0, 0.0, open),
    );
    assert!(
        remembered(&avoid).is_empty(),
        "forgotten {} ticks on",
        c.memory_ticks
    );
    assert_eq!(avoid.room_cm().1, 80.0);
}

#[test]
fn a_remembered_echo_beyond_memory_range_is_forgotten() {
    let c = AvoidConfig::DEFAULT;
    let mut avoid = Avoid::new(c);
    // Something straight behind at 70 cm; driving away at 60 cm/s (3 cm per tick).
    let behind = |angle: f64| if angle.abs() > 3.0 { 70.0 } else { 80.0 };
    step(&mut avoid, &moving(8, 1, 0.0, 0.0, behind));
    for (tick, distance) in [(2, 73.0), (3, 76.0), (4, 79.0)] {
        step(&mut avoid, &moving(8, tick, 60.0, 0.0, open));
        let points = remembered(&avoid);
        assert_eq!(points.len(), 1, "tick {tick}");
        assert!((points[0].0 + distance).abs() < 1e-9 && points[0].1.abs() < 1e-9);
    }
    // 82 cm: beyond memory_range_cm (80 cm).
    step(&mut avoid, &moving(8, 5, 60.0, 0.0, open));
    assert!(remembered(&avoid).is_empty());
    // Echoes at or beyond the memory range are not remembered at all.
    let short = AvoidConfig {
        memory_range_cm: 50.0,
        ..c
    };
    let mut avoid = Avoid::new(short);
    step(
        &mut avoid,
        &moving(8, 1, 0.0, 0.0, |a| if a == 0.0 { 60.0 } else { 80.0 }),
    );
    assert!(remembered(&avoid).is_empty());
}

#[test]
fn a_turn_rotates_the_remembered_echoes() {
    let c = AvoidConfig::DEFAULT;
    let body = c.robot_radius_cm + c.travel_margin_cm;
    let grid = paper();
    let mut avoid = Avoid::new(c);
    // An echo 40 cm straight ahead, then a turn on the spot of π/4 to the right (clockwise,
    // positive ω) over 5 ticks, seeing nothing.
    step(
        &mut avoid,
        &moving(8, 1, 0.0, 0.0, |a| if a == 0.0 { 40.0 } else { 80.0 }),
    );
    let omega = FRAC_PI_4 / (5.0 * TickPeriod::DEFAULT.seconds());
    let mut frame = None;
    for tick in 2..=6 {
        frame = Some(step(&mut avoid, &moving(8, tick, 0.0, omega, open)));
    }
    let frame = frame.unwrap();
    // The robot turned right, so the echo now lies ahead-left, at -π/4.
    let points = remembered(&avoid);
    assert_eq!(points.len(), 1);
    let (x, y) = points[0];
    assert!((x - 40.0 * FRAC_PI_4.cos()).abs() < 1e-9, "{points:?}");
    assert!((y + 40.0 * FRAC_PI_4.sin()).abs() < 1e-9, "{points:?}");
    // Toward -π/4 the body meets it after 40 - 15 cm; ahead and to the right is clear.
    let ahead_left = index_of(grid, -FRAC_PI_4);
    let want = c.direction_potential(c.max_range_cm, 40.0 - body, c.max_range_cm);
    assert!(
        (frame.pf()[ahead_left] - want).abs() < 1e-9,
        "{:?}",
        frame.pf()
    );
    assert_eq!(frame.pf()[index_of(grid, FRAC_PI_4)], 1.0);
    assert_eq!(frame.pf()[grid.front()], 1.0);
}

#[test]
fn the_memory_starts_afresh_when_time_goes_back_and_is_off_with_no_memory_ticks() {
    let post = |angle: f64| {
        if (angle - FRAC_PI_2).abs() < 1e-9 {
            20.0
        } else {
            80.0
        }
    };
    let mut avoid = Avoid::new(AvoidConfig::DEFAULT);
    step(&mut avoid, &moving(8, 10, 0.0, 0.0, post));
    step(&mut avoid, &moving(8, 11, 0.0, 0.0, open));
    assert_eq!(remembered(&avoid).len(), 1);
    // A restarted driver counts from 0 again.
    step(&mut avoid, &moving(8, 0, 0.0, 0.0, open));
    assert!(remembered(&avoid).is_empty());
    let mut avoid = Avoid::new(config_without_memory());
    step(&mut avoid, &moving(8, 1, 0.0, 0.0, post));
    step(&mut avoid, &moving(8, 2, 0.0, 0.0, open));
    assert!(remembered(&avoid).is_empty());
    assert_eq!(avoid.room_cm().1, 80.0);
}

// ---------------------------------------------------------------------------------------------
// Passing
// ---------------------------------------------------------------------------------------------

/// A corridor 120 cm wide (±60 cm) with a box from x = 90 to 120 and y = `y0` to `y1`.
fn blocked_corridor(y0: f64, y1: f64) -> Vec<Segment> {
    let mut walls = vec![
        segment((-300.0, -60.0), (500.0, -60.0)),
        segment((-300.0, 60.0), (500.0, 60.0)),
    ];
    walls.extend(block(90.0, y0, 120.0, y1));
    walls
}

/// Drives straight at `v` cm/s for at most `ticks` ticks or until a pass begins.
fn approach(sim: &mut Sim, v: f64, ticks: usize) -> Option<PotentialFrame> {
    for _ in 0..ticks {
        let frame = sim.drive(v, 0.0);
        if sim.avoid.passing().is_some() {
            return Some(frame);
        }
    }
    None
}

#[test]
fn an_obstacle_ahead_with_room_beside_is_passed_on_the_side_with_the_smaller_move_aside() {
    let c = AvoidConfig::DEFAULT;
    // 32 PSDs, so that the box's width shows before it is within reach (with 8, only the ray
    // straight ahead meets a box this size at this distance, and both ways look alike).
    let n = 32;
    let grid = DirectionGrid::new(n).unwrap();
    // The box reaches 10 cm to one side of the robot's line and 22 cm to the other; both gaps
    // to the walls (50 and 38 cm) are wide enough. Passing on the near edge's side is the
    // smaller move.
    for (y0, y1, side) in [(-10.0, 22.0, Side::Left), (-22.0, 10.0, Side::Right)] {
        let mut sim = Sim::new(n, blocked_corridor(y0, y1));
        sim.look();
        let frame = approach(&mut sim, 20.0, 60).expect("a pass begins");
        assert_eq!(sim.avoid.passing_side(), Some(side), "box {y0}..{y1}");
        let (phase, way, shift) = sim.avoid.passing().unwrap();
        assert_eq!(phase, PassPhase::Aside);
        assert_eq!(way, 0.0, "the way is the front it was met on");
        let shift = shift.expect("a plan while the way is blocked");
        assert_eq!(shift.signum(), side.angle_rad().signum(), "shift {shift}");
        // The line through the gap keeps the body a pass margin clear of the box's edge (the
        // edge is at least on the robot's line, and the gap is wide enough that its middle
        // lies farther out).
        assert!(
            shift.abs() >= c.robot_radius_cm + 2.0 * c.pass_margin_cm,
            "shift {shift}"
        );
        // Moving aside: state Avoid, claiming; the way ahead is restrained, the best direction
        // leads toward the passing side.
        assert_eq!(sim.avoid.state(), State::Avoid);
        assert!(frame.claims());
        assert!(frame.pf()[grid.front()] < 0.0, "{:?}", frame.pf());
        assert!(on_side(side, grid.angle(best(&frame))), "{:?}", frame.pf());
        for i in 0..n {
            if on_side(side, -grid.angle(i)) {
                assert!(
                    frame.pf()[i] <= -c.other_side_restraint,
                    "θ_{i}: {}",
                    frame.pf()[i]
                );
            }
        }
    }
}

#[test]
fn no_pass_begins_inside_a_gap_where_one_would_begin_with_room_beside() {
    let c = AvoidConfig::DEFAULT;
    // Beside a box (x 90-120, y -30..20) in the 40 cm gap to the wall at y = 60, the robot's
    // heading turned 25° toward the box: its face is in the body's way, and a pass would plan
    // a move aside from inside the gap. With the gap's wall there, walls stand within Narrow's
    // threshold on both sides beside the robot, and no pass begins; without it, one does.
    assert!(20.0 < c.narrow_enter_side_cm);
    let pass_begins = |wall_beside: bool| {
        let mut walls = vec![segment((-300.0, -60.0), (500.0, -60.0))];
        if wall_beside {
            walls.push(segment((-300.0, 60.0), (500.0, 60.0)));
        }
        walls.extend(block(90.0, -30.0, 120.0, 20.0));
        let mut sim = Sim::new(32, walls);
        (sim.x, sim.y, sim.heading) = (95.0, 40.0, -25f64.to_radians());
        sim.look();
        (0..10).any(|_| {
            sim.drive(c.pass_min_speed_cm_s + 1.0, 0.0);
            sim.avoid.passing().is_some()
        })
    };
    assert!(!pass_begins(true));
    assert!(pass_begins(false));
}

#[test]
fn a_gap_narrower_than_min_gap_starts_no_pass() {
    let c = AvoidConfig::DEFAULT;
    // A box 80 cm wide in the 120 cm corridor: 20 cm either side, less than min_gap_cm.
    assert!(20.0 < c.min_gap_cm - c.gap_slack_cm);
    let mut sim = Sim::new(32, blocked_corridor(-40.0, 40.0));
    sim.look();
    // Up to the box (its face 20 cm ahead).
    while sim.x < 70.0 {
        sim.drive(20.0, 0.0);
        assert_eq!(sim.avoid.passing(), None, "x = {:.0}", sim.x);
    }
}

#[test]
fn a_pass_begins_only_while_driving_ahead() {
    let c = AvoidConfig::DEFAULT;
    let mut sim = Sim::new(32, blocked_corridor(-10.0, 22.0));
    // The box's face 60 cm ahead: within reach of a pass.
    sim.x = 30.0;
    sim.look();
    // Creeping slower than pass_min_speed_cm_s.
    let slow = c.pass_min_speed_cm_s * 0.8;
    assert!(approach(&mut sim, slow, 20).is_none());
    // Driving fast enough, but turning faster than pass_max_turn_rad_s.
    for _ in 0..5 {
        sim.drive(20.0, 2.0 * c.pass_max_turn_rad_s);
        assert!(sim.avoid.passing().is_none());
    }
    for _ in 0..5 {
        sim.drive(0.0, -2.0 * c.pass_max_turn_rad_s);
    }
    // Driving ahead: the pass begins.
    assert!(approach(&mut sim, 20.0, 5).is_some());
}

#[test]
fn moving_aside_a_robot_near_the_line_that_comes_no_nearer_faces_the_way() {
    let c = AvoidConfig::DEFAULT;
    // 32 PSDs, as for the pass above: the box reaches 10 cm to one side of the robot's line.
    let n = 32;
    // The phase after `ticks` ticks of standing still, with the line held `left_cm` away (the
    // readings, 20 cm off that, are beyond the line's gate: as a line read off by noise that
    // the robot no longer moves toward).
    let phase_after = |left_cm: f64, ticks: u64| {
        let mut sim = Sim::new(n, blocked_corridor(-10.0, 22.0));
        sim.look();
        approach(&mut sim, 20.0, 60).expect("a pass begins");
        let passing = sim.avoid.passing.as_mut().unwrap();
        let sign = passing.last_plan.shift_cm.signum();
        assert!(passing.last_plan.shift_cm.abs() - left_cm > c.line_gate_cm);
        passing.last_plan.shift_cm = left_cm * sign;
        for _ in 0..ticks {
            sim.drive(0.0, 0.0);
        }
        sim.avoid.passing().map(|(phase, _, _)| phase)
    };
    // 4 cm short of the line, within the pass margin and above the tolerance: it waits its
    // patience for the last cm, then faces the way from where it is (it faces it already, so
    // it goes on through).
    assert!(c.pass_tolerance_cm < 4.0 && 4.0 < c.pass_margin_cm);
    assert_eq!(
        phase_after(4.0, c.aside_patience_ticks - 5),
        Some(PassPhase::Aside)
    );
    let after = phase_after(4.0, c.aside_patience_ticks + 5);
    assert!(
        matches!(after, Some(PassPhase::Align | PassPhase::Through)),
        "{after:?}"
    );
    // 10 cm short the body would not clear the edge by its reach: it goes on moving aside.
    assert!(10.0 > c.pass_margin_cm);
    assert_eq!(
        phase_after(10.0, 2 * c.aside_patience_ticks),
        Some(PassPhase::Aside)
    );
}

#[test]
fn moving_aside_far_from_the_line_a_way_that_reads_clear_for_a_moment_is_not_the_end() {
    let c = AvoidConfig::DEFAULT;
    // A pass begins in front of the box; then the box is gone from view (the walls and the
    // memory without it: the front ray slipping off its face as the robot turns reads so),
    // with the line held `left_cm` away. The phase after `ticks` ticks of standing still:
    let phase_after = |left_cm: f64, ticks: u64| {
        let mut sim = Sim::new(8, blocked_corridor(-10.0, 22.0));
        sim.look();
        approach(&mut sim, 20.0, 60).expect("a pass begins");
        let passing = sim.avoid.passing.as_mut().unwrap();
        assert_eq!(passing.phase, PassPhase::Aside);
        passing.last_plan.shift_cm = left_cm * passing.last_plan.shift_cm.signum();
        passing.aside_best = (left_cm, sim.tick);
        sim.walls.truncate(2);
        sim.avoid.memory.clear();
        for _ in 0..ticks {
            sim.drive(0.0, 0.0);
        }
        sim.avoid.passing().map(|(phase, _, _)| phase)
    };
    // 20 cm from the line: a clear way is a misreading until it has lasted.
    assert!(20.0 > c.pass_margin_cm);
    assert_eq!(phase_after(20.0, 1), Some(PassPhase::Aside));
    assert_eq!(
        phase_after(20.0, c.pass_shut_patience_ticks),
        Some(PassPhase::Aside)
    );
    assert_ne!(
        phase_after(20.0, c.pass_shut_patience_ticks + 2),
        Some(PassPhase::Aside)
    );
    // Within the pass margin the body's band has left the box: the robot faces the way at once.
    assert!(4.0 < c.pass_margin_cm);
    assert_ne!(phase_after(4.0, 1), Some(PassPhase::Aside));
}

#[test]
fn a_pass_carries_its_way_and_line_with_the_motors() {
    let c = AvoidConfig::DEFAULT;
    let mut avoid = Avoid::new(c);
    step(&mut avoid, &moving(8, 1, 0.0, 0.0, open));
    // A pass in progress: the way 30° to the left of the front, the line through its gap
    // 10 cm to the right of the way.
    let plan = PassPlan {
        shift_cm: 10.0,
        gap_cm: 50.0,
    };
    avoid.passing = Some(Passing {
        side: Side::Right,
        way_rad: -PI / 6.0,
        last_blocked: 1,
        started: 1,
        phase_since: 1,
        shut_ticks: 0,
        open_ticks: 0,
        blocked_ticks: 0,
        aside_best: (plan.shift_cm.abs(), 1),
        plan: Some(plan),
        last_plan: plan,
        phase: PassPhase::Aside,
    });
    // One tick at 20 cm/s (1 cm, of which sin 30° = 0.5 cm toward the line) turning right at
    // 1 rad/s (0.05 rad: the way seems to turn left by as much).
    step(&mut avoid, &moving(8, 2, 20.0, 1.0, open));
    let passing = avoid.passing.expect("the pass goes on");
    let turn = 1.0 * TickPeriod::DEFAULT.seconds();
    assert!(
        (passing.way_rad - (-PI / 6.0 - turn)).abs() < 1e-9,
        "{}",
        passing.way_rad
    );
    let moved = 20.0 * TickPeriod::DEFAULT.seconds();
    let want = 10.0 - moved * (PI / 6.0).sin();
    assert!(
        (passing.last_plan.shift_cm - want).abs() < 1e-9,
        "{}",
        passing.last_plan.shift_cm
    );
}

/// What `avoid` reads of `sensors` (its memory updated), with the path distance over
/// `lookahead_cm`: the inputs of its PF and TF, without a step's transitions.
fn measure(avoid: &mut Avoid, sensors: &SensorFrame, lookahead_cm: f64) -> (Readings, Distances) {
    let input = ModuleInput {
        sensors,
        control: &ModuleControlFrame::default(),
    };
    let readings = Readings::new(&avoid.config, &input, &mut avoid.memory);
    let distances = avoid.distances(&readings, lookahead_cm);
    (readings, distances)
}

#[test]
fn moving_aside_drives_within_the_same_angle_of_the_front_on_every_grid() {
    let c = AvoidConfig::DEFAULT;
    // Moving aside onto a line 20 cm to the right of a way 60° to the left: the front meets the
    // line at 60°, and every direction within 22.5° of it at a workable angle. The speed is given within 22.5° of the front (half the
    // paper's spacing): on 8 directions the front alone, on 32 its two neighbours as well (so
    // that a θ between them is not read as a stop), never farther out.
    for n in [8, 32] {
        let grid = DirectionGrid::new(n).unwrap();
        let mut avoid = Avoid::new(c);
        let plan = PassPlan {
            shift_cm: 20.0,
            gap_cm: 50.0,
        };
        avoid.passing = Some(Passing {
            side: Side::Right,
            way_rad: -PI / 3.0,
            last_blocked: 1,
            started: 1,
            phase_since: 1,
            shut_ticks: 0,
            open_ticks: 0,
            blocked_ticks: 0,
            aside_best: (plan.shift_cm.abs(), 1),
            plan: Some(plan),
            last_plan: plan,
            phase: PassPhase::Aside,
        });
        let sensors = moving(n, 1, 0.0, 0.0, open);
        let (readings, distances) = measure(&mut avoid, &sensors, c.lookahead_cm);
        let mut tf = [0.0; MAX_DIRECTIONS];
        avoid.write_transform(&readings, &distances, &mut tf[..n]);
        for i in 0..n {
            let angle = grid.angle(i);
            let driven = angle.abs() <= PI / 8.0 + 1e-9;
            assert_eq!(
                tf[i] > 0.0,
                driven,
                "n = {n}, θ = {angle:.3}: {:?}",
                &tf[..n]
            );
        }
    }
}

#[test]
fn narrow_after_a_turn_on_the_spot_keeps_shut_what_the_turn_left_behind() {
    let c = AvoidConfig::DEFAULT;
    // Something 30 cm away 45° to either side: travel toward it 16 cm, enough for Narrow's
    // touch rule, short of what ends a Rotate.
    let grid = DirectionGrid::paper();
    let near = |angle: f64| {
        if (angle.abs() - FRAC_PI_4).abs() < 1e-6 {
            30.0
        } else {
            80.0
        }
    };
    let left = grid.nearest(-FRAC_PI_4);
    let right = grid.nearest(FRAC_PI_4);
    let mut avoid = Avoid::new(c);
    avoid.state = State::Narrow;
    let sensors = moving(8, 1, 0.0, 0.0, near);
    let (readings, distances) = measure(&mut avoid, &sensors, c.narrow_lookahead_cm);
    assert!(distances.travel[left] > c.narrow_block_cm);
    assert!(distances.travel[left] < c.rotate_exit_front_cm);
    let mut pf = [0.0; 8];
    avoid.write_potential(&readings, &distances, &mut pf);
    assert!(pf[left] > 0.0 && pf[right] > 0.0, "{pf:?}");
    // Entered from a Rotate that turned right: the left, which it turned from, stays shut.
    avoid.narrow_after_turn = Some(Side::Right);
    avoid.write_potential(&readings, &distances, &mut pf);
    assert_eq!(pf[left], -1.0, "{pf:?}");
    assert!(pf[right] > 0.0, "{pf:?}");
    // Driving through the gap, Narrow steers both ways again.
    let sensors = moving(8, 2, c.pass_min_speed_cm_s, 0.0, near);
    let (readings, distances) = measure(&mut avoid, &sensors, c.narrow_lookahead_cm);
    avoid.write_potential(&readings, &distances, &mut pf);
    assert!(pf[left] > 0.0 && pf[right] > 0.0, "{pf:?}");
}

#[test]
fn what_a_turn_left_behind_is_forgotten_once_a_pass_takes_the_robot_out_of_narrow() {
    let c = AvoidConfig::DEFAULT;
    let mut avoid = Avoid::new(c);
    step(&mut avoid, &moving(8, 1, 0.0, 0.0, open));
    avoid.state = State::Narrow;
    avoid.narrow_after_turn = Some(Side::Right);
    // A pass decides the state (here: not Narrow) on a path of its own.
    let plan = PassPlan {
        shift_cm: 10.0,
        gap_cm: 50.0,
    };
    avoid.passing = Some(Passing {
        side: Side::Right,
        way_rad: 0.0,
        last_blocked: 1,
        started: 1,
        phase_since: 1,
        shut_ticks: 0,
        open_ticks: 0,
        blocked_ticks: 0,
        aside_best: (plan.shift_cm.abs(), 1),
        plan: Some(plan),
        last_plan: plan,
        phase: PassPhase::Aside,
    });
    step(&mut avoid, &moving(8, 2, 0.0, 0.0, open));
    assert!(avoid.passing.is_some(), "the pass goes on");
    assert_ne!(avoid.state(), State::Narrow);
    assert_eq!(avoid.narrow_after_turn, None);
}

// ---------------------------------------------------------------------------------------------
// Reset, grids, states
// ---------------------------------------------------------------------------------------------

#[test]
fn a_control_reset_returns_to_avoid_and_clears_the_memory_once() {
    let mut avoid = Avoid::new(AvoidConfig::DEFAULT);
    let wall = wall_18_with_sides(30.0, 70.0);
    for tick in 1..=3 {
        step(&mut avoid, &moving(8, tick, 0.0, 0.0, &wall));
    }
    assert_eq!(avoid.state(), State::Rotate);
    assert!(!remembered(&avoid).is_empty());
    let control = ModuleControlFrame {
        epoch: 2,
        reset: 1,
        ..ModuleControlFrame::default()
    };
    let with = |avoid: &mut Avoid, frame: &SensorFrame| {
        avoid.step(&ModuleInput {
            sensors: frame,
            control: &control,
        })
    };
    // Open space: had the wall been remembered, the front would still be blocked.
    let frame = with(&mut avoid, &moving(8, 4, 0.0, 0.0, open));
    assert_eq!(avoid.state(), State::Avoid);
    assert_eq!(frame.state, State::Avoid.code());
    assert!(remembered(&avoid).is_empty());
    // The same request again (every frame of the epoch carries it) is not acted on: the wall
    // seen now is remembered and keeps Rotate although the next reading is open.
    with(&mut avoid, &moving(8, 5, 0.0, 0.0, &wall));
    assert_eq!(avoid.state(), State::Rotate);
    with(&mut avoid, &moving(8, 6, 0.0, 0.0, open));
    assert_eq!(avoid.state(), State::Rotate);
    assert!(!remembered(&avoid).is_empty());
}

#[test]
fn fine_grids_give_frames_of_their_length_and_the_same_states() {
    let c = AvoidConfig::DEFAULT;
    for n in [16, 32, 64] {
        let grid = DirectionGrid::new(n).unwrap();
        let front = grid.front();
        let mut avoid = Avoid::new(c);
        let frame = step(&mut avoid, &sensors(n, corridor(100.0)));
        assert_eq!(avoid.state(), State::Avoid, "N = {n}");
        assert_eq!(frame.direction_count as usize, n);
        assert_eq!((frame.pf().len(), frame.tf().len()), (n, n));
        assert_eq!(frame.pf()[front], 1.0, "N = {n}");
        assert!((frame.tf()[front] - (c.max_range_cm - c.stop_margin_cm)).abs() < 1e-9);
        assert!(!frame.claims());

        let mut avoid = Avoid::new(c);
        let frame = step(&mut avoid, &sensors(n, wall_18_with_sides(30.0, 70.0)));
        assert_eq!(avoid.state(), State::Rotate, "N = {n}");
        assert_eq!(frame.state, State::Rotate.code());
        assert_eq!(avoid.rotate_side_rad(), FRAC_PI_2, "N = {n}");
        assert!(frame.tf().iter().all(|&g| g == 0.0));
        assert_eq!(frame.pf()[front], -1.0);
        assert!(on_side(Side::Right, grid.angle(best(&frame))), "N = {n}");

        let mut avoid = Avoid::new(c);
        let frame = step(&mut avoid, &sensors(n, corridor(44.0)));
        assert_eq!(avoid.state(), State::Narrow, "N = {n}");
        assert_eq!(frame.state, State::Narrow.code());
        assert_eq!(best(&frame), front, "N = {n}");
        assert!(frame.claims());
    }
}

#[test]
fn state_codes_round_trip() {
    for state in State::ALL {
        assert_eq!(State::from_code(state.code()), Some(state));
        assert!(!state.name().is_empty());
    }
    assert_eq!(State::from_code(3), None);
    let mut avoid = Avoid::new(AvoidConfig::DEFAULT);
    step(&mut avoid, &sensors(8, wall_18_with_sides(30.0, 70.0)));
    assert_eq!(avoid.state_code(), State::Rotate.code());
    assert_eq!(avoid.state_name(), "Rotate");
    assert_eq!(avoid.id(), ModuleId::AVOID);
}

// ---------------------------------------------------------------------------------------------
// Configuration
// ---------------------------------------------------------------------------------------------

#[test]
fn config_parses_from_toml_and_refuses_unknown_fields() {
    let config: AvoidConfig = toml::from_str(
        "forbid_below_cm = 18.0\nmemory_ticks = 40\nweight = [1.0, 0.8, 0.4, 0.1, 0.0]\n",
    )
    .unwrap();
    assert_eq!(config.forbid_below_cm, 18.0);
    assert_eq!(config.memory_ticks, 40);
    assert_eq!(config.weight, AngularProfile([1.0, 0.8, 0.4, 0.1, 0.0]));
    assert_eq!(
        config.open_cm,
        AvoidConfig::DEFAULT.open_cm,
        "the rest is the default"
    );
    assert_eq!(config.validate(), Ok(()));
    let empty: AvoidConfig = toml::from_str("").unwrap();
    assert_eq!(empty, AvoidConfig::DEFAULT);
    assert_eq!(AvoidConfig::default(), AvoidConfig::DEFAULT);
    assert!(toml::from_str::<AvoidConfig>("forbid_cm = 18.0").is_err());
    assert!(toml::from_str::<AvoidConfig>("other_side_scale = 0.5").is_err());
}

#[test]
fn validate_catches_bad_orderings_nans_and_values_out_of_range() {
    assert_eq!(AvoidConfig::DEFAULT.validate(), Ok(()));
    let bad = AvoidConfig {
        neutral_cm: 45.0,
        ..AvoidConfig::DEFAULT
    };
    assert_eq!(
        bad.validate().unwrap_err().to_string(),
        "neutral_cm (45) must be less than open_cm (40): Eq. 16 forbids, then is neutral, then \
         open as the distance grows"
    );
    for (bad, lower, upper) in [
        (
            AvoidConfig {
                forbid_below_cm: 20.0,
                ..AvoidConfig::DEFAULT
            },
            "forbid_below_cm",
            "neutral_cm",
        ),
        (
            AvoidConfig {
                rotate_exit_front_cm: 5.0,
                ..AvoidConfig::DEFAULT
            },
            "rotate_enter_front_cm",
            "rotate_exit_front_cm",
        ),
        (
            AvoidConfig {
                narrow_exit_side_cm: 29.0,
                ..AvoidConfig::DEFAULT
            },
            "narrow_enter_side_cm",
            "narrow_exit_side_cm",
        ),
        (
            AvoidConfig {
                block_open_cm: 30.0,
                ..AvoidConfig::DEFAULT
            },
            "block_neutral_cm",
            "block_open_cm",
        ),
        (
            AvoidConfig {
                pass_forbid_cm: 6.0,
                ..AvoidConfig::DEFAULT
            },
            "pass_forbid_cm",
            "pass_neutral_cm",
        ),
        (
            AvoidConfig {
                rotate_enter_front_cm: 5.0,
                ..AvoidConfig::DEFAULT
            },
            "stop_margin_cm",
            "rotate_enter_front_cm",
        ),
    ] {
        assert!(
            matches!(
                bad.validate(),
                Err(ConfigError::NotIncreasing { lower: l, upper: u, .. }) if l == lower && u == upper
            ),
            "{lower} < {upper}: {:?}",
            bad.validate()
        );
    }
    for (bad, field) in [
        (
            AvoidConfig {
                stop_margin_cm: f64::NAN,
                ..AvoidConfig::DEFAULT
            },
            "stop_margin_cm",
        ),
        (
            AvoidConfig {
                lookahead_cm: f64::INFINITY,
                ..AvoidConfig::DEFAULT
            },
            "lookahead_cm",
        ),
        (
            AvoidConfig {
                robot_radius_cm: -1.0,
                ..AvoidConfig::DEFAULT
            },
            "robot_radius_cm",
        ),
    ] {
        assert!(
            matches!(bad.validate(), Err(ConfigError::NotFiniteNonNegative { field: f, .. }) if f == field),
            "{field}: {:?}",
            bad.validate()
        );
    }
    for (bad, field) in [
        (
            AvoidConfig {
                other_side_restraint: 1.5,
                ..AvoidConfig::DEFAULT
            },
            "other_side_restraint",
        ),
        (
            AvoidConfig {
                weight: AngularProfile([1.0, 0.75, 2.0, 0.25, 0.0]),
                ..AvoidConfig::DEFAULT
            },
            "weight",
        ),
        (
            AvoidConfig {
                rotate_steer_profile: AngularProfile([1.0, f64::NAN, 0.2, 0.0, 0.0]),
                ..AvoidConfig::DEFAULT
            },
            "rotate_steer_profile",
        ),
    ] {
        assert!(
            matches!(bad.validate(), Err(ConfigError::OutOfRange { field: f, .. }) if f == field),
            "{field}: {:?}",
            bad.validate()
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Bugs found while writing these tests, fixed: a passage entered from inside, a dead end left
// after turning round, a pass followed without echo memory.
// ---------------------------------------------------------------------------------------------

#[test]
fn a_robot_in_avoid_inside_a_44_cm_passage_enters_narrow_on_the_paper_grid() {
    let c = AvoidConfig::DEFAULT;
    // Walls 22 cm either side (below narrow_enter_side_cm), nothing ahead (the front's travel
    // is far above rotate_enter_front_cm): the documented transition is Avoid → Narrow, as on
    // the finer grids.
    let mut avoid = Avoid::new(c);
    step(&mut avoid, &sensors(8, corridor(44.0)));
    assert_eq!(avoid.state(), State::Narrow);
}

#[test]
fn a_robot_turned_round_in_a_44_cm_dead_end_drives_back_out() {
    // The 44 cm passage closed at x = 80, the robot 18 cm from the end wall, facing it. A
    // simple composer: turn toward the latched side while Rotate lasts, else drive ahead at
    // 10 cm/s. Turned round, the way out is straight ahead and open for metres.
    let mut sim = Sim::new(8, passage(80.0, true));
    sim.x = 62.0;
    sim.look();
    assert_eq!(sim.avoid.state(), State::Rotate);
    for _ in 0..400 {
        if sim.avoid.state() == State::Rotate {
            let omega = sim.avoid.rotate_side_rad().signum();
            sim.drive(0.0, omega);
        } else {
            sim.drive(10.0, 0.0);
        }
        if sim.x < 40.0 {
            break;
        }
    }
    assert!(
        sim.x < 40.0,
        "still at x = {:.1} after {} ticks, heading {:.1} rad, {:?}",
        sim.x,
        sim.tick,
        sim.heading,
        sim.avoid.state()
    );
}

#[test]
fn a_pass_turns_its_way_with_the_motors_even_without_echo_memory() {
    // memory_ticks = 0 turns the echo memory off. With 64 PSDs a pass still begins (the box's
    // echoes of one tick are enough); the way it passes must then turn with the robot as it
    // does with the memory on: turning left on the spot by 0.2 rad puts the way, fixed in the
    // world, 0.2 rad to the right of the front.
    for config in [AvoidConfig::DEFAULT, config_without_memory()] {
        let mut sim = Sim::with_config(64, blocked_corridor(-10.0, 22.0), config);
        sim.look();
        approach(&mut sim, 20.0, 75).expect("a pass begins");
        for _ in 0..4 {
            sim.drive(0.0, -1.0);
        }
        let (_, way, _) = sim.avoid.passing().expect("the pass goes on");
        let want = 4.0 * TickPeriod::DEFAULT.seconds();
        assert!(
            (way - want).abs() < 1e-9,
            "memory_ticks {}: way {way}, want {want}",
            config.memory_ticks
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Properties
// ---------------------------------------------------------------------------------------------

proptest! {
    /// The module's hot loop, every direction at once, gives exactly what the per-direction
    /// measures give, on this tick's echoes and remembered ones alike.
    #[test]
    fn path_and_travel_of_all_directions_equal_the_per_direction_measures(
        n in prop::sample::select(vec![8usize, 16, 32]),
        ranges in prop::collection::vec(0.0f64..100.0, 32),
        remembered in prop::collection::vec((-90.0f64..90.0, -90.0f64..90.0), 0..300),
        lookahead in 0.0f64..40.0,
    ) {
        let config = AvoidConfig::DEFAULT;
        let points: Vec<Point> = remembered.iter().map(|&(x, y)| Point { x, y }).collect();
        let mut memory = EchoMemory::holding(&points);
        let frame = sensors(n, |angle| {
            ranges[DirectionGrid::new(n).unwrap().nearest(angle)]
        });
        let input = ModuleInput { sensors: &frame, control: &ModuleControlFrame::default() };
        // (A first tick: the memory is kept as it is and this tick's echoes join it.)
        let readings = Readings::new(&config, &input, &mut memory);
        let max_range = config.max_range();
        let radius = config.robot_radius_cm + config.travel_margin_cm;
        let (mut path, mut travel) = ([max_range; MAX_DIRECTIONS], [max_range; MAX_DIRECTIONS]);
        readings.path_and_travel(&memory, lookahead, radius, &mut path, &mut travel);
        for i in 0..n {
            let expected_path = readings.path_distance(&memory, i, lookahead, max_range);
            let expected_travel = readings.travel_distance(&memory, i, radius, max_range);
            prop_assert_eq!(path[i].to_bits(), expected_path.to_bits(), "path {}", i);
            prop_assert_eq!(travel[i].to_bits(), expected_travel.to_bits(), "travel {}", i);
        }
    }
}

proptest! {
    #[test]
    fn avoid_output_is_bounded_for_any_input(
        n in prop::sample::select(vec![8usize, 16, 32, 64]),
        ticks in prop::collection::vec(
            (
                prop::collection::vec(proptest::num::f64::ANY, 64),
                proptest::num::f64::ANY,
                proptest::num::f64::ANY,
                proptest::num::f64::ANY,
                0u64..3,
            ),
            1..12,
        ),
    ) {
        let grid = DirectionGrid::new(n).unwrap();
        let mut avoid = Avoid::new(AvoidConfig::DEFAULT);
        let mut tick = 0;
        for (ranges, compass, v, omega, advance) in ticks {
            tick += advance;
            let mut frame = SensorFrame::empty(grid, 80.0);
            frame.ranges_mut().copy_from_slice(&ranges[..n]);
            frame.compass_rad = compass;
            frame.motor_v_cm_s = v;
            frame.motor_omega_rad_s = omega;
            frame.header.tick = tick;
            let out = step(&mut avoid, &frame);
            prop_assert_eq!(out.pf().len(), n);
            prop_assert_eq!(out.tf().len(), n);
            prop_assert_eq!(out.header.tick, tick);
            for &p in out.pf() {
                prop_assert!((-1.0..=1.0).contains(&p), "pf {}", p);
            }
            for &g in out.tf() {
                prop_assert!(g.is_finite() && g >= 0.0, "tf {}", g);
            }
            prop_assert!(State::from_code(out.state).is_some());
            prop_assert_eq!(out.state, avoid.state().code());
            prop_assert!(out.claims_control <= 1);
        }
    }

    #[test]
    fn avoid_output_is_bounded_over_plausible_runs(
        n in prop::sample::select(vec![8usize, 16, 32, 64]),
        ticks in prop::collection::vec(
            (
                prop::collection::vec(0.0f64..=100.0, 64),
                -60.0f64..60.0,
                -3.0f64..3.0,
            ),
            1..40,
        ),
    ) {
        // Finite, realistic readings and velocities over longer runs reach Rotate, Narrow and
        // passes; the bounds hold throughout.
        let grid = DirectionGrid::new(n).unwrap();
        let mut avoid = Avoid::new(AvoidConfig::DEFAULT);
        for (k, (ranges, v, omega)) in ticks.into_iter().enumerate() {
            let mut frame = SensorFrame::empty(grid, 80.0);
            frame.ranges_mut().copy_from_slice(&ranges[..n]);
            frame.motor_v_cm_s = v;
            frame.motor_omega_rad_s = omega;
            frame.header.tick = k as u64 + 1;
            let out = step(&mut avoid, &frame);
            for &p in out.pf() {
                prop_assert!((-1.0..=1.0).contains(&p));
            }
            for &g in out.tf() {
                prop_assert!(g.is_finite() && g >= 0.0);
            }
            prop_assert!(State::from_code(out.state).is_some());
            if avoid.state() == State::Rotate {
                prop_assert!(out.tf().iter().all(|&g| g == 0.0), "Rotate turns on the spot");
            }
            if avoid.state() == State::Rotate && avoid.passing().is_none() {
                // Rotate keeps the composed θ on its latched side: the front is forbidden,
                // something on that side attracts, nothing elsewhere does.
                let side = avoid.rotate_side;
                prop_assert_eq!(out.pf()[grid.front()], -1.0);
                let attracts = |i: usize| out.pf()[i] > 0.0;
                prop_assert!((0..n).any(|i| attracts(i) && side.contains(grid.angle(i))));
                prop_assert!(!(0..n).any(|i| attracts(i) && !side.contains(grid.angle(i))));
            }
        }
    }

    #[test]
    fn direction_potential_is_bounded_and_grows_with_each_distance(
        path in proptest::num::f64::ANY,
        travel in proptest::num::f64::ANY,
        range in proptest::num::f64::ANY,
        more in 0.0f64..100.0,
    ) {
        let c = AvoidConfig::DEFAULT;
        let p = c.direction_potential(path, travel, range);
        prop_assert!((-1.0..=1.0).contains(&p));
        if !(path.is_nan() || travel.is_nan() || range.is_nan()) {
            prop_assert!(c.direction_potential(path + more, travel, range) >= p);
            prop_assert!(c.direction_potential(path, travel + more, range) >= p);
            prop_assert!(c.direction_potential(path, travel, range + more) >= p);
        }
    }
}
