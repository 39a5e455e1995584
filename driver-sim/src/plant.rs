//! The plant: a two-wheel robot in a static world, with its sensors, its drive and seeded noise.
//!
//! The plant turns a [`MotorCommand`] into motion ([`Plant::step`]) and the true state into what
//! the robot's sensors report ([`Plant::sense`]). It knows nothing of modules or the mission, reads
//! no clock and does no I/O: the tick and the step length are arguments, and every random number
//! comes from the seed.
//!
//! # Drive
//!
//! The commanded v (cm/s) and ω (rad/s, clockwise-positive) are clamped to the robot's limits and
//! then approached at no more than the acceleration limits from the current motor velocities
//! ([`Plant::velocity`]). They become wheel speeds v ± ω·b/2 (b = wheel base; the left wheel is
//! the faster one in a clockwise turn); each wheel is scaled by (1 + slip), slip drawn per step
//! from N(0, wheel_slip_sd²); the wheels' speeds give the true body velocity, integrated exactly
//! as a unicycle arc.
//!
//! # Collisions
//!
//! The robot is a disc of `radius_cm`; a pose overlaps a wall when a wall passes closer than the
//! radius to the centre. The step's motion is cut into chords of at most
//! [`MAX_SUBSTEP_CM`]; each chord's swept disc is checked. At the first chord that would overlap,
//! the robot stays at the last free position (it does not slide along the wall), its forward
//! motor velocity is zeroed, and its heading still turns by the full step (rotation in place
//! never changes the disc's footprint). The step is then *blocked*.
//!
//! A blocked step counts as a new collision only when the robot was not already in contact: the
//! contact starts with a blocked step and lasts until the robot's clearance (distance from its
//! boundary to the nearest wall) exceeds [`CONTACT_RELEASE_CM`]. Pushing against a wall for many
//! ticks is one collision; backing off and hitting it again is two.

use crate::config::{NoiseConfig, RobotConfig};
use crate::geometry::{bearing_of, bearing_vector};
use crate::index::{DEFAULT_CELL_CM, WallIndex};
use crate::noise::{Gaussian, Source};
use crate::world::{Pose, World};
use frames::{
    DirectionGrid, FrameHeader, GridError, LandmarkId, LandmarkReading, MotorCommand, PoseFrame,
    SensorFrame, Tick, TickPeriod, angle_difference, wrap_angle,
};
use nalgebra::Vector2;
use std::f64::consts::PI;

/// The longest chord (cm) of one collision check within a step: where a blocked robot stops is
/// within this distance of the contact.
pub const MAX_SUBSTEP_CM: f64 = 0.5;

/// A contact ends once the robot's clearance exceeds this (cm); only then can a new blocked step
/// count as another collision.
pub const CONTACT_RELEASE_CM: f64 = 2.0;

/// The landmark sensor ignores a wall within this distance (cm) of the landmark itself, so a
/// landmark mounted on a wall is still seen from the corridor.
pub const LANDMARK_MOUNT_TOLERANCE_CM: f64 = 1.0;

/// The PSD ray reaches this many noise standard deviations past the maximum range, so that a wall
/// just beyond the range can still read a little short of it.
const PSD_NOISE_REACH_SD: f64 = 6.0;

/// Attempts at drawing a start pose whose swept path from the nominal start is free.
const START_ATTEMPTS: usize = 16;

/// A step shorter than the clearance by this margin (cm) skips the collision check.
const FREE_STEP_MARGIN_CM: f64 = 1e-6;

/// Limit on chords per step, so an absurd `dt_s` cannot stall the plant.
const MAX_SUBSTEPS: usize = 4096;

/// Why a plant could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlantError {
    /// `robot.directions` is not a valid direction grid count.
    #[error("robot.directions: {0}")]
    Directions(#[from] GridError),
    /// A robot parameter is out of range.
    #[error("robot.{field} is {value}: {requirement}")]
    Robot {
        /// The parameter's name in [`RobotConfig`].
        field: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
    /// A noise standard deviation is negative or not finite.
    #[error("noise.{field} is {value}: it must be finite and not negative")]
    Noise {
        /// The parameter's name in [`NoiseConfig`].
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// A wall has a non-finite end.
    #[error("wall {index} has a non-finite end point")]
    Wall {
        /// Its position in `World::walls`.
        index: usize,
    },
    /// A landmark has a non-finite position or radius.
    #[error("landmark {id} has a non-finite position or radius")]
    Landmark {
        /// Its ID.
        id: LandmarkId,
    },
    /// The start pose has a non-finite coordinate or heading.
    #[error("the start pose is not finite")]
    StartNotFinite,
    /// The robot's disc at the start overlaps a wall.
    #[error(
        "the start position ({x_cm:.1}, {y_cm:.1}) cm is {distance_cm:.1} cm from a wall, less than the robot's radius"
    )]
    StartInsideWall {
        /// Start x in cm.
        x_cm: f64,
        /// Start y in cm.
        y_cm: f64,
        /// Distance from the start to the nearest wall in cm.
        distance_cm: f64,
    },
}

/// The motor velocities: the command after the speed and acceleration limits, before wheel slip.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Velocity {
    /// Forward speed in cm/s.
    pub v_cm_s: f64,
    /// Turning rate in rad/s, clockwise-positive.
    pub omega_rad_s: f64,
}

/// What one step did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepOutcome {
    /// A wall stopped the robot during this step.
    pub blocked: bool,
    /// This step started a new contact, counted in [`Plant::collisions`].
    pub new_collision: bool,
    /// True distance travelled this step, in cm.
    pub distance_cm: f64,
    /// Distance from the robot's boundary to the nearest wall after the step, in cm (infinite in a
    /// world without walls).
    pub clearance_cm: f64,
}

/// The simulated robot in its world.
#[derive(Clone, Debug)]
pub struct Plant {
    world: World,
    robot: RobotConfig,
    noise: NoiseConfig,
    grid: DirectionGrid,
    walls: WallIndex,
    pose: Pose,
    velocity: Velocity,
    psd_noise: Gaussian,
    compass_noise: Gaussian,
    slip_noise: Gaussian,
    collisions: u64,
    in_contact: bool,
    path_length_cm: f64,
    clearance_cm: f64,
    min_clearance_cm: f64,
    stall: StallTracker,
    tick: TickPeriod,
}

impl Plant {
    /// A robot at `start` (perturbed by the start noise drawn from `seed`) in `world`, at rest.
    ///
    /// The nominal start must be free (the robot's disc overlaps no wall). The noisy start is
    /// redrawn while the robot's disc swept from the nominal start to it would overlap a wall
    /// (so noise never puts the robot inside or behind a wall); after a few failed draws the
    /// nominal position is kept, with the noisy heading.
    pub fn new(
        world: World,
        robot: RobotConfig,
        noise: NoiseConfig,
        start: Pose,
        seed: u64,
    ) -> Result<Self, PlantError> {
        let grid = DirectionGrid::new(robot.directions)?;
        validate_robot(&robot)?;
        validate_noise(&noise)?;
        for (index, wall) in world.walls.iter().enumerate() {
            if !(wall.a.coords.iter().chain(wall.b.coords.iter())).all(|c| c.is_finite()) {
                return Err(PlantError::Wall { index });
            }
        }
        for landmark in &world.landmarks {
            let finite = landmark.position.coords.iter().all(|c| c.is_finite())
                && landmark.observable_radius_cm.is_finite()
                && landmark.near_radius_cm.is_finite();
            if !finite {
                return Err(PlantError::Landmark { id: landmark.id });
            }
        }
        if !(start.position.x.is_finite()
            && start.position.y.is_finite()
            && start.heading_rad.is_finite())
        {
            return Err(PlantError::StartNotFinite);
        }
        let walls = WallIndex::new(&world.walls, DEFAULT_CELL_CM);
        let distance_cm = walls.nearest_distance(start.position);
        if distance_cm < robot.radius_cm {
            return Err(PlantError::StartInsideWall {
                x_cm: start.position.x,
                y_cm: start.position.y,
                distance_cm,
            });
        }

        let mut start_noise = Gaussian::new(seed, Source::Start);
        let mut pose = start;
        for _ in 0..START_ATTEMPTS {
            let offset = Vector2::new(
                start_noise.sample(noise.start_position_sd_cm),
                start_noise.sample(noise.start_position_sd_cm),
            );
            let heading =
                start.heading_rad + start_noise.sample(noise.start_heading_sd_deg.to_radians());
            pose.heading_rad = wrap_heading(heading);
            let candidate = start.position + offset;
            if !walls.capsule_overlaps(start.position, candidate, robot.radius_cm) {
                pose.position = candidate;
                break;
            }
        }

        let clearance_cm = walls.nearest_distance(pose.position) - robot.radius_cm;
        Ok(Self {
            world,
            robot,
            noise,
            grid,
            walls,
            pose,
            velocity: Velocity::default(),
            psd_noise: Gaussian::new(seed, Source::Psd),
            compass_noise: Gaussian::new(seed, Source::Compass),
            slip_noise: Gaussian::new(seed, Source::Slip),
            collisions: 0,
            in_contact: false,
            path_length_cm: 0.0,
            clearance_cm,
            min_clearance_cm: clearance_cm,
            stall: StallTracker::new(pose),
            tick: TickPeriod::DEFAULT,
        })
    }

    /// The same robot sensing at `tick` periods ([`TickPeriod::DEFAULT`] unless set): its
    /// frames' stamps and period ([`SensorFrame::tick_us`]). How far a step drives is the
    /// caller's `dt_s` ([`Plant::step`]).
    pub fn with_tick_period(mut self, tick: TickPeriod) -> Self {
        self.tick = tick;
        self
    }

    /// The period it senses at.
    pub fn tick_period(&self) -> TickPeriod {
        self.tick
    }

    /// What the sensors read now, for `tick`: PSD ranges, compass, landmark sensor, and the motor
    /// velocities of the last step ([`Plant::velocity`]).
    ///
    /// PSD i looks along bearing heading + θ_i; its range is measured from the robot's centre,
    /// perturbed by N(0, psd_sd_cm²) and then clamped to [psd_min_range_cm, psd_max_range_cm]
    /// (nothing in reach reads the maximum). The compass reads the true heading plus
    /// N(0, compass_sd_deg²), wrapped to [-π, π). The header has `tick` and its nominal time
    /// tick × the tick period; a process may overwrite the stamp, sequence and generation.
    pub fn sense(&mut self, tick: Tick) -> SensorFrame {
        let robot = &self.robot;
        let mut frame = SensorFrame::empty(self.grid, robot.psd_max_range_cm);
        frame.header = self.header_at(tick);
        frame.tick_us = self.tick.us();
        let reach = robot.psd_max_range_cm + PSD_NOISE_REACH_SD * self.noise.psd_sd_cm;
        for (i, range) in frame.ranges_mut().iter_mut().enumerate() {
            let direction = bearing_vector(self.pose.heading_rad + self.grid.angle(i));
            let truth = self
                .walls
                .cast_ray(self.pose.position, direction, reach)
                .unwrap_or(f64::INFINITY);
            let measured = truth + self.psd_noise.sample(self.noise.psd_sd_cm);
            *range = measured.clamp(robot.psd_min_range_cm, robot.psd_max_range_cm);
        }
        let compass_error = self
            .compass_noise
            .sample(self.noise.compass_sd_deg.to_radians());
        frame.compass_rad = wrap_heading(self.pose.heading_rad + compass_error);
        frame.landmark = self.landmark_reading();
        frame.motor_v_cm_s = self.velocity.v_cm_s;
        frame.motor_omega_rad_s = self.velocity.omega_rad_s;
        frame
    }

    /// The landmark sensor's reading now (noise-free): the nearest landmark within its observable
    /// radius with a clear line of sight (ties go to the earlier landmark in `World::landmarks`).
    ///
    /// Its sector is the horizontal receiver k facing k·60° clockwise from the front that covers
    /// its bearing (±30°; a bearing exactly between two receivers goes to the one further
    /// clockwise, and straight behind is receiver 3). Within its near radius the upward receiver
    /// hears it: `near` = 1 and the sector is [`LandmarkReading::SECTOR_ABOVE`].
    pub fn landmark_reading(&self) -> LandmarkReading {
        let position = self.pose.position;
        let mut best: Option<(f64, usize)> = None;
        for (number, landmark) in self.world.landmarks.iter().enumerate() {
            let offset = landmark.position - position;
            let distance = offset.norm();
            if distance > landmark.observable_radius_cm
                || best.is_some_and(|(nearest, _)| distance >= nearest)
            {
                continue;
            }
            let sight = distance - LANDMARK_MOUNT_TOLERANCE_CM;
            let visible = sight <= 0.0
                || self
                    .walls
                    .cast_ray(position, offset / distance, sight)
                    .is_none();
            if visible {
                best = Some((distance, number));
            }
        }
        let Some((distance, number)) = best else {
            return LandmarkReading::NOTHING;
        };
        let landmark = &self.world.landmarks[number];
        let mut reading = LandmarkReading {
            id: landmark.id,
            ..LandmarkReading::NOTHING
        };
        if distance <= landmark.near_radius_cm {
            reading.near = 1;
            reading.sector = LandmarkReading::SECTOR_ABOVE;
        } else {
            let offset = landmark.position - position;
            let relative = angle_difference(self.pose.heading_rad, bearing_of(offset));
            reading.sector = sector_of(relative);
        }
        reading
    }

    /// Drives for `dt_s` seconds under `command` (see the module docs for the drive and the
    /// collision rule). A non-finite command component counts as 0; a `dt_s` that is not a
    /// positive finite number does nothing.
    pub fn step(&mut self, command: &MotorCommand, dt_s: f64) -> StepOutcome {
        if !(dt_s > 0.0 && dt_s.is_finite()) {
            return StepOutcome {
                clearance_cm: self.clearance_cm,
                ..StepOutcome::default()
            };
        }
        let robot = self.robot;
        let v_target =
            finite_or_zero(command.v_cm_s).clamp(-robot.max_speed_cm_s, robot.max_speed_cm_s);
        let omega_target =
            finite_or_zero(command.omega_rad_s).clamp(-robot.max_turn_rad_s, robot.max_turn_rad_s);
        let v = approach(self.velocity.v_cm_s, v_target, robot.max_accel_cm_s2 * dt_s);
        let omega = approach(
            self.velocity.omega_rad_s,
            omega_target,
            robot.max_turn_accel_rad_s2 * dt_s,
        );
        self.velocity = Velocity {
            v_cm_s: v,
            omega_rad_s: omega,
        };

        // Wheels, with slip; then the true body velocity.
        let half_base = robot.wheel_base_cm / 2.0;
        let left =
            (v + omega * half_base) * (1.0 + self.slip_noise.sample(self.noise.wheel_slip_sd));
        let right =
            (v - omega * half_base) * (1.0 + self.slip_noise.sample(self.noise.wheel_slip_sd));
        let true_v = (left + right) / 2.0;
        let true_omega = (left - right) / robot.wheel_base_cm;

        let start = self.pose;
        let travel = true_v.abs() * dt_s;
        // Far enough from every wall, the whole step is one arc and needs no check: the arc is no
        // longer than `travel`, so it cannot bring any wall within the radius.
        let checked = travel + FREE_STEP_MARGIN_CM >= self.clearance_cm;
        let substeps = if checked {
            ((travel / MAX_SUBSTEP_CM).ceil() as usize).clamp(1, MAX_SUBSTEPS)
        } else {
            1
        };
        let sub_dt = dt_s / substeps as f64;
        let mut position = start.position;
        let mut blocked = false;
        let mut distance_cm = 0.0;
        for k in 0..substeps {
            let heading = start.heading_rad + true_omega * sub_dt * k as f64;
            let next = position + arc_displacement(heading, true_v, true_omega, sub_dt);
            if checked && self.walls.capsule_overlaps(position, next, robot.radius_cm) {
                blocked = true;
                break;
            }
            position = next;
            distance_cm += true_v.abs() * sub_dt;
        }
        self.pose = Pose {
            position,
            heading_rad: wrap_heading(start.heading_rad + true_omega * dt_s),
        };
        self.path_length_cm += distance_cm;
        self.clearance_cm = self.walls.nearest_distance(position) - robot.radius_cm;
        self.min_clearance_cm = self.min_clearance_cm.min(self.clearance_cm);
        self.stall.step(self.pose);

        let mut new_collision = false;
        if blocked {
            self.velocity.v_cm_s = 0.0;
            new_collision = !self.in_contact;
            if new_collision {
                self.collisions += 1;
            }
            self.in_contact = true;
        } else if self.clearance_cm > CONTACT_RELEASE_CM {
            self.in_contact = false;
        }
        StepOutcome {
            blocked,
            new_collision,
            distance_cm,
            clearance_cm: self.clearance_cm,
        }
    }

    /// The true pose.
    pub fn pose(&self) -> Pose {
        self.pose
    }

    /// The motor velocities (after limits, before slip).
    pub fn velocity(&self) -> Velocity {
        self.velocity
    }

    /// Collisions so far (entries into contact, see the module docs).
    pub fn collisions(&self) -> u64 {
        self.collisions
    }

    /// Whether the robot is in contact with a wall (from a blocked step until its clearance
    /// exceeds [`CONTACT_RELEASE_CM`]).
    pub fn in_contact(&self) -> bool {
        self.in_contact
    }

    /// True distance travelled so far, in cm.
    pub fn path_length_cm(&self) -> f64 {
        self.path_length_cm
    }

    /// Distance from the robot's boundary to the nearest wall now, in cm (infinite without walls).
    pub fn clearance_cm(&self) -> f64 {
        self.clearance_cm
    }

    /// The smallest clearance (distance from the robot's boundary to any wall) over the run so
    /// far, start included, in cm (infinite without walls). Never negative: the robot never
    /// overlaps a wall.
    pub fn min_clearance_cm(&self) -> f64 {
        self.min_clearance_cm
    }

    /// The longest stall so far: the most consecutive steps over which the robot stayed within
    /// [`STALL_RADIUS_CM`] and [`STALL_TURN_RAD`] of where it was when the stretch began. A
    /// deadlock shows here; a run that stops at its goal stops stepping, so waiting there never
    /// counts.
    pub fn longest_stall_steps(&self) -> u64 {
        self.stall.longest
    }

    /// A header for `tick` stamped with the tick's nominal time.
    fn header_at(&self, tick: Tick) -> FrameHeader {
        FrameHeader {
            stamp_ns: self.tick.stamp_ns(tick),
            ..FrameHeader::at(tick)
        }
    }

    /// The ground truth for records and viewers, stamped for `tick`.
    pub fn pose_frame(&self, tick: Tick) -> PoseFrame {
        // The trajectory hash and the corridor metric are the mission's: its adapter fills them.
        PoseFrame {
            header: self.header_at(tick),
            x_cm: self.pose.position.x,
            y_cm: self.pose.position.y,
            heading_rad: self.pose.heading_rad,
            collisions: self.collisions,
            path_length_cm: self.path_length_cm(),
            min_clearance_cm: self.min_clearance_cm(),
            longest_stall_ticks: self.longest_stall_steps(),
            ..PoseFrame::default()
        }
    }

    /// The world simulated.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The direction grid of the PSDs.
    pub fn grid(&self) -> DirectionGrid {
        self.grid
    }

    /// The robot's parameters.
    pub fn robot(&self) -> &RobotConfig {
        &self.robot
    }

    /// The noise parameters.
    pub fn noise(&self) -> &NoiseConfig {
        &self.noise
    }

    /// The wall index, for geometric queries against the world (line of sight, clearance).
    pub fn walls(&self) -> &WallIndex {
        &self.walls
    }
}

/// The horizontal receiver covering a bearing `relative_rad` from the front (clockwise-positive).
fn sector_of(relative_rad: f64) -> u8 {
    let sixths = (relative_rad / (PI / 3.0) + 0.5).floor() as i64;
    sixths.rem_euclid(LandmarkReading::HORIZONTAL_SECTORS as i64) as u8
}

/// Displacement over `dt_s` of a unicycle starting at `heading_rad` with forward speed `v` and
/// clockwise turn rate `omega`: the chord of the arc, 2(v/ω)·sin(ωt/2), along the mean heading.
fn arc_displacement(heading_rad: f64, v: f64, omega: f64, dt_s: f64) -> Vector2<f64> {
    let half_turn = omega * dt_s / 2.0;
    let sinc = if half_turn.abs() < 1e-4 {
        1.0 - half_turn * half_turn / 6.0
    } else {
        half_turn.sin() / half_turn
    };
    bearing_vector(heading_rad + half_turn) * (v * dt_s * sinc)
}

/// `current` moved toward `target` by at most `max_change`.
fn approach(current: f64, target: f64, max_change: f64) -> f64 {
    current + (target - current).clamp(-max_change, max_change)
}

/// Wraps to [-π, π), leaving an angle already in range untouched (`frames::wrap_angle` moves
/// every input by ±π and back, which changes its last bits).
fn wrap_heading(angle_rad: f64) -> f64 {
    if (-PI..PI).contains(&angle_rad) {
        angle_rad
    } else {
        wrap_angle(angle_rad)
    }
}

fn finite_or_zero(value: f64) -> f64 {
    if value.is_finite() { value } else { 0.0 }
}

fn validate_robot(robot: &RobotConfig) -> Result<(), PlantError> {
    let positive: [(&'static str, f64); 8] = [
        ("radius_cm", robot.radius_cm),
        ("wheel_base_cm", robot.wheel_base_cm),
        ("max_speed_cm_s", robot.max_speed_cm_s),
        ("max_accel_cm_s2", robot.max_accel_cm_s2),
        ("max_turn_rad_s", robot.max_turn_rad_s),
        ("max_turn_accel_rad_s2", robot.max_turn_accel_rad_s2),
        ("psd_min_range_cm", robot.psd_min_range_cm),
        ("psd_max_range_cm", robot.psd_max_range_cm),
    ];
    for (field, value) in positive {
        if !(value > 0.0 && value.is_finite()) {
            return Err(PlantError::Robot {
                field,
                value,
                requirement: "it must be positive and finite",
            });
        }
    }
    if robot.psd_max_range_cm < robot.psd_min_range_cm {
        return Err(PlantError::Robot {
            field: "psd_max_range_cm",
            value: robot.psd_max_range_cm,
            requirement: "it must not be less than psd_min_range_cm",
        });
    }
    Ok(())
}

fn validate_noise(noise: &NoiseConfig) -> Result<(), PlantError> {
    let sds: [(&'static str, f64); 5] = [
        ("psd_sd_cm", noise.psd_sd_cm),
        ("compass_sd_deg", noise.compass_sd_deg),
        ("start_position_sd_cm", noise.start_position_sd_cm),
        ("start_heading_sd_deg", noise.start_heading_sd_deg),
        ("wheel_slip_sd", noise.wheel_slip_sd),
    ];
    for (field, value) in sds {
        if !(value >= 0.0 && value.is_finite()) {
            return Err(PlantError::Noise { field, value });
        }
    }
    Ok(())
}

/// A stretch shorter than this in position counts as no motion ([`Plant::longest_stall_steps`]).
pub const STALL_RADIUS_CM: f64 = 1.0;
/// ... and shorter than this in heading (1°).
pub const STALL_TURN_RAD: f64 = std::f64::consts::PI / 180.0;

/// The longest run of steps without motion: the pose a stretch began at, how long it has lasted.
#[derive(Clone, Copy, Debug)]
struct StallTracker {
    anchor: Pose,
    current: u64,
    longest: u64,
}

impl StallTracker {
    fn new(pose: Pose) -> Self {
        Self {
            anchor: pose,
            current: 0,
            longest: 0,
        }
    }

    fn step(&mut self, pose: Pose) {
        let moved = (pose.position - self.anchor.position).norm();
        let turned = wrap_heading(pose.heading_rad - self.anchor.heading_rad).abs();
        if moved < STALL_RADIUS_CM && turned < STALL_TURN_RAD {
            self.current += 1;
            self.longest = self.longest.max(self.current);
        } else {
            self.anchor = pose;
            self.current = 0;
        }
    }
}

#[cfg(test)]
mod tests;
