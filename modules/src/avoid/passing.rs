//! Passing an obstacle ahead: what blocks the way and the gap beside it, read from the echoes;
//! the side to pass on; and the pass's phases ([`PassPhase`]): aside onto the line through the
//! gap, turning to face the way again, and through past the obstacle.
//!
//! Kept apart because a pass is a machine of its own nested in Avoid's three states: it outlives
//! a tick (its way and line are carried along with the motors), keeps its own patience counters,
//! and while it lasts decides the state and reshapes the Avoid-state PF and TF.

use super::readings::{MAX_POINTS, Readings};
use super::{ANGLE_EPSILON, Avoid, Side};
use crate::perception::{MEMORY_POINTS, Point};
use frames::{Tick, angle_difference, wrap_angle};
use std::f64::consts::FRAC_PI_2;

/// An obstacle being passed. The way that was blocked is held relative to the front and turned
/// with the motors (like the remembered echoes), so it stays the same way while the robot turns
/// to go around.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Passing {
    /// The side the robot passes on, as seen looking along the way.
    pub(super) side: Side,
    /// The way that was blocked, relative to the front, rad.
    pub(super) way_rad: f64,
    /// The last tick the way was blocked.
    pub(super) last_blocked: Tick,
    /// The tick the pass began.
    pub(super) started: Tick,
    /// The tick the current phase began.
    pub(super) phase_since: Tick,
    /// Consecutive ticks the gap has not shown (noise hides it now and then).
    pub(super) shut_ticks: u64,
    /// Consecutive ticks the way has read clear.
    pub(super) open_ticks: u64,
    /// Consecutive ticks the way ahead has been blocked (travel below the Rotate threshold).
    pub(super) blocked_ticks: u64,
    /// Moving aside: the nearest the robot has come to the line (cm, the distance's size), and
    /// the tick it came that near.
    pub(super) aside_best: (f64, Tick),
    /// This tick's plan, while the way is blocked: how far to move aside.
    pub(super) plan: Option<PassPlan>,
    /// The last plan seen, kept over a tick or two in which noise hides the gap.
    pub(super) last_plan: PassPlan,
    /// Where the pass stands.
    pub(super) phase: PassPhase,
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
pub(super) struct PassPlan {
    /// Signed distance from the robot to that line, cm, positive to the right of the way.
    pub(super) shift_cm: f64,
    /// Width of the gap, cm (infinite when nothing bounds it).
    pub(super) gap_cm: f64,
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

impl Avoid {
    /// The pass being made and its plan while it moves aside.
    pub(super) fn aside(&self) -> Option<(Passing, PassPlan)> {
        let passing = self.passing?;
        (passing.phase == PassPhase::Aside).then_some((passing, passing.last_plan))
    }

    /// The angle of `angle_rad` (relative to the front) from the pass's way, positive toward the
    /// side the pass moves onto.
    pub(super) fn from_way(passing: &Passing, plan: &PassPlan, angle_rad: f64) -> f64 {
        angle_difference(passing.way_rad, angle_rad) * plan.shift_cm.signum()
    }

    /// Whether direction `angle_rad` moves onto the pass's line at a workable angle.
    pub(super) fn is_aside(&self, passing: &Passing, plan: &PassPlan, angle_rad: f64) -> bool {
        let from_way = Self::from_way(passing, plan, angle_rad);
        from_way >= self.config.aside_min_rad - ANGLE_EPSILON
            && from_way <= FRAC_PI_2 + ANGLE_EPSILON
    }

    /// How far along `angle_rad` the robot must drive to reach the pass's line, cm.
    pub(super) fn distance_to_line(passing: &Passing, plan: &PassPlan, angle_rad: f64) -> f64 {
        let from_way = Self::from_way(passing, plan, angle_rad);
        plan.shift_cm.abs() / from_way.sin().max(1e-6)
    }

    /// Starts, follows or ends the passing of an obstacle ahead (see [`PassPhase`]). The way is
    /// blocked when the body, with [`AvoidConfig::pass_margin_cm`] to spare, meets an echo
    /// within [`AvoidConfig::reaction_cm`] along it. A new obstacle is met straight ahead, passed
    /// on the side with the smaller move aside (a pass needs a gap of
    /// [`AvoidConfig::min_gap_cm`]); a pass ends once its way has been clear for
    /// [`AvoidConfig::side_hold_ticks`].
    ///
    /// [`AvoidConfig::pass_margin_cm`]: super::AvoidConfig::pass_margin_cm
    /// [`AvoidConfig::reaction_cm`]: super::AvoidConfig::reaction_cm
    /// [`AvoidConfig::min_gap_cm`]: super::AvoidConfig::min_gap_cm
    /// [`AvoidConfig::side_hold_ticks`]: super::AvoidConfig::side_hold_ticks
    pub(super) fn update_passing(&mut self, readings: &Readings, tick: Tick) {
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
            passing.open_ticks = if gap == Gap::Open {
                passing.open_ticks.saturating_add(1)
            } else {
                0
            };
            // Moving aside and no nearer the line for a while, within the pass margin of it:
            // the robot faces the way from where it is.
            let left_cm = passing.last_plan.shift_cm.abs();
            // Nearer by a step that is no noise of the line's reading.
            if left_cm < passing.aside_best.0 - c.pass_tolerance_cm / 4.0 {
                passing.aside_best = (left_cm, tick);
            }
            let stalled = left_cm <= c.pass_margin_cm
                && tick.saturating_sub(passing.aside_best.1) > c.aside_patience_ticks;
            // The way reads clear once the body's band has moved off the obstacle, just short
            // of the line; far from the line a clear tick is a misreading (the front ray
            // slipping off the obstacle's face as the robot turns), unless it lasts.
            let cleared = gap == Gap::Open
                && (left_cm <= c.pass_margin_cm || passing.open_ticks > c.pass_shut_patience_ticks);
            let hopeless = passing.phase == PassPhase::Aside
                && passing.shut_ticks > c.pass_shut_patience_ticks;
            self.passing = (!lost && !hopeless).then_some(passing);
            if let Some(passing) = self.passing.as_mut() {
                let before = passing.phase;
                passing.phase = match passing.phase {
                    PassPhase::Aside if left_cm <= c.pass_tolerance_cm || stalled || cleared => {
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
        // Nor inside a gap: with walls close on both sides right beside the robot, Narrow takes
        // it through. A pass begun there plans the gap beyond the obstacle beside it, or one
        // whose far wall is a corner ahead, and turns the robot on the spot toward it.
        let beside = readings.room(
            &self.memory,
            0.0,
            c.robot_radius_cm,
            c.robot_radius_cm,
            c.max_range(),
        );
        if beside.between_walls(c.narrow_enter_side_cm) {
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
                open_ticks: 0,
                blocked_ticks: 0,
                aside_best: (plan.shift_cm.abs(), tick),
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
}
