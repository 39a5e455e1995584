//! What Avoid answers: Eq. 16 (a direction's potential from its distances), the PF each state
//! writes (Avoid, with the corridor centring and a pass's move aside; Rotate; Narrow), and the
//! TF: the free travel, capped by the room the body keeps, times Table 1's weight W(θ).
//!
//! Kept apart from the states: they decide which PF is written, this file only shapes it, so
//! the paper's equations and tables read here in one place.

use super::passing::PassPhase;
use super::readings::{Distances, Readings};
use super::{ANGLE_EPSILON, Avoid, AvoidConfig, Side, State};
use frames::DirectionGrid;
use std::f64::consts::{FRAC_PI_4, FRAC_PI_8};

impl AvoidConfig {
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
}

/// Eq. 16 with breakpoints `forbid` < `neutral` < `open`: -1 below `forbid`, linear to 0 at
/// `neutral` and to 1 at `open`, 1 beyond. NaN reads as -1.
pub(super) fn eq_16(x: f64, forbid: f64, neutral: f64, open: f64) -> f64 {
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

impl Avoid {
    /// The Avoid-state PF: Eq. 16 of the path and travel distances, behind the robot restraint
    /// only. While moving aside to pass an obstacle: the directions that reach the line through
    /// its gap at a workable angle, with room, are wanted; the way itself is restrained the more
    /// the nearer the obstacle; the rest is restrained.
    pub(super) fn avoid_potential(
        &self,
        grid: DirectionGrid,
        distances: &Distances,
        pf: &mut [f64],
    ) {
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

    pub(super) fn write_potential(
        &self,
        readings: &Readings,
        distances: &Distances,
        pf: &mut [f64],
    ) {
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
                let between_walls = distances.room.between_walls(c.narrow_enter_side_cm);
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
                // Off the middle by `offset` (positive: more room on the right), the heading
                // wanted leans from the axis toward the middle, the more the farther off, up to
                // its maximum; centred, it is the axis. The robot turns only while that heading
                // lies beyond the tolerance from its front: then the front loses, the nearest
                // direction on that side (one grid step at least, a diagonal at most) gains and
                // the diagonal on the other side is shut. So a robot already heading toward the
                // middle drives on without turning farther (a lean on the offset alone would
                // turn it on until it reached the middle, far across), and one that is centred
                // but off the axis turns back onto it.
                let offset = (distances.room.right_cm - distances.room.left_cm) / 2.0;
                let lean = if c.narrow_heading_span_cm > 0.0 {
                    (offset / c.narrow_heading_span_cm).clamp(-1.0, 1.0)
                } else if offset == 0.0 {
                    0.0
                } else {
                    offset.signum()
                };
                let turn = self.axis_rad() + lean * c.narrow_heading_max_rad;
                let steer = turn.abs() > c.narrow_heading_tolerance_rad;
                let spacing = grid.spacing_rad();
                let toward = grid.nearest(turn.signum() * turn.abs().min(FRAC_PI_4).max(spacing));
                let away = grid.nearest(-turn.signum() * spacing.max(FRAC_PI_4));
                let on_the_spot = readings.motor_v_cm_s.abs() < c.pass_min_speed_cm_s;
                for (i, p) in pf.iter_mut().enumerate() {
                    let angle = grid.angle(i);
                    let mut value = c.narrow_forward_profile.at(angle);
                    if steer {
                        if i == front {
                            value *= 0.4;
                        } else if i == toward {
                            value = 1.0;
                        } else if i == away {
                            value = 0.0;
                        }
                    }
                    let touching = distances.path[i] < c.narrow_touch_cm
                        || distances.travel[i] < c.narrow_block_cm;
                    // After a Rotate, while the robot still turns on the spot, what the turn
                    // left behind stays shut until it opens: Narrow would turn back into it and
                    // Rotate away again, on the spot, for ever. Once the robot drives, Narrow
                    // steers through the gap as ever.
                    let turned_from = on_the_spot
                        && self.narrow_after_turn.is_some_and(|side| {
                            !side.contains(angle) && !self.narrow_open(distances, i)
                        });
                    *p = if touching || turned_from { -1.0 } else { value };
                }
            }
        }
    }

    pub(super) fn write_transform(
        &self,
        readings: &Readings,
        distances: &Distances,
        tf: &mut [f64],
    ) {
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
                cap = if angle.abs() <= FRAC_PI_8 + ANGLE_EPSILON
                    && self.is_aside(&passing, &plan, angle)
                {
                    let to_line = Self::distance_to_line(&passing, &plan, angle);
                    cap.min(c.aside_speed_gain * to_line + c.pass_tolerance_cm)
                } else {
                    0.0
                };
            }
            *g = c.weight_at(angle) * cap;
        }
    }
}
