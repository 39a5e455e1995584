//! A run as Foxglove sees it: the channels of the MCAP export and of the live bridge, and the
//! conversion of a run's frames into Foxglove's well-known messages (`foxglove.SceneUpdate`,
//! `FrameTransform`, `PoseInFrame`, `LaserScan`, `Log`) and our plottable ones. One
//! [`FoxgloveView`] logs to whatever sinks its `foxglove::Context` has: an MCAP writer
//! ([`super::export_mcap`]) or a WebSocket server (the bridge), so that the file and the live
//! view are the same channels with the same messages.
//!
//! | topic | schema | one message per |
//! |---|---|---|
//! | `/scene` | `foxglove.SceneUpdate` | start: walls, obstacles, landmarks (label, observable and near radii), the path, the robot's body; again when the path changes |
//! | `/tf` | `foxglove.FrameTransform` | tick with a pose: `world` → `robot` |
//! | `/pose` | `foxglove.PoseInFrame` | tick with a pose, in `world` |
//! | `/scan` | `foxglove.LaserScan` | tick with sensors: the PSD ranges in `robot`, metres |
//! | `/command/arrow` | `foxglove.SceneUpdate` | tick: the chosen direction θ as an arrow on the robot |
//! | `/log` | `foxglove.Log` | mission event, restart, deadline miss, new unsafe command |
//! | `/modules/<name>` | `potentials.Potentials` | tick, for each module frame held (PF, TF) |
//! | `/composer` | `composed.Composed` | tick: F* and G* |
//! | `/command` | `command.Command` | tick |
//! | `/active_set` | `activeset.ActiveSet` | tick (the set in force) |
//! | `/sensors` | `sensors.Sensors` | tick with sensors (compass, landmark, motor speeds) |
//! | `/ground_truth` | `groundtruth.GroundTruth` | tick with a pose (cm, metrics) |
//! | `/mission/events` | `missionevent.MissionEvent` | mission event |
//! | `/restarts` | `restart.Restart` | restart |
//! | `/deadline_misses` | `deadlinemiss.DeadlineMiss` | deadline miss |
//!
//! Frames: `world` is x east, y north, metres; `robot` has x forward and y to the left (z up),
//! so a yaw is counter-clockwise from east: a compass heading h is the yaw π/2 - h. Our
//! directions are clockwise-positive from the front (θ_i = -π + 2πi/N), Foxglove's angles
//! counter-clockwise: the ray toward θ lies at angle -θ in `robot`, and the scan lists the rays
//! by increasing angle ([`scan_of`]).

use super::entry::module_name;
use super::wire::{LandmarkRecord, SceneRecord};
use foxglove::messages::{
    ArrowPrimitive, Color, CubePrimitive, CylinderPrimitive, FrameTransform, KeyValuePair,
    LaserScan, LinePrimitive, Log, Point3, Pose, PoseInFrame, Quaternion, SceneEntity,
    SceneEntityDeletion, SceneUpdate, TextPrimitive, Timestamp, Vector3, line_primitive,
    log::Level, scene_entity_deletion,
};
use foxglove::{Channel, Context};
use frames::{
    ActiveSetFrame, DirectionGrid, FrameHeader, LandmarkId, MAX_MODULES, ModuleId, ModuleMask,
    MotorCommand, PoseFrame, PotentialFrame, SensorFrame, Tick, TickPeriod,
};
use std::f64::consts::{FRAC_PI_2, PI};
use std::sync::Arc;

/// The world frame: x east, y north, metres.
pub const WORLD_FRAME: &str = "world";
/// The robot's frame: x forward, y left.
pub const ROBOT_FRAME: &str = "robot";

/// Topics, as in the table of the module doc.
pub mod topics {
    /// The static scene and the robot's body.
    pub const SCENE: &str = "/scene";
    /// world → robot.
    pub const TF: &str = "/tf";
    /// The true pose.
    pub const POSE: &str = "/pose";
    /// The PSD rays.
    pub const SCAN: &str = "/scan";
    /// The chosen direction, as an arrow.
    pub const COMMAND_ARROW: &str = "/command/arrow";
    /// Events, restarts, deadline misses, unsafe commands.
    pub const LOG: &str = "/log";
    /// Prefix of the module channels: `/modules/avoid`, ...
    pub const MODULES_PREFIX: &str = "/modules/";
    /// F* and G*.
    pub const COMPOSER: &str = "/composer";
    /// The command.
    pub const COMMAND: &str = "/command";
    /// The active set in force.
    pub const ACTIVE_SET: &str = "/active_set";
    /// Compass, landmark sensor, motor speeds.
    pub const SENSORS: &str = "/sensors";
    /// The simulator's ground truth and metrics.
    pub const GROUND_TRUTH: &str = "/ground_truth";
    /// Mission events with their state changes.
    pub const EVENTS: &str = "/mission/events";
    /// Process restarts.
    pub const RESTARTS: &str = "/restarts";
    /// Deadline misses.
    pub const MISSES: &str = "/deadline_misses";
}

/// One module's frame as the composer held it: plot `pf` or `tf_cm` against the index (the
/// direction θ_i of `directions_deg`).
#[derive(Debug, Clone, foxglove::Encode)]
pub struct Potentials {
    /// The tick composed.
    pub tick: u64,
    /// The tick the frame answers.
    pub frame_tick: u64,
    /// Ticks between them.
    pub age_ticks: u64,
    /// The module process's generation.
    pub generation: u32,
    /// The module's state code.
    pub state: u32,
    /// θ_i in degrees, clockwise-positive from the front (-180 is behind).
    pub directions_deg: Vec<f64>,
    /// f(θ_i) in [-1, 1].
    pub pf: Vec<f64>,
    /// g(θ_i), cm.
    pub tf_cm: Vec<f64>,
}

/// The composition of one tick: F* and G* over the directions.
#[derive(Debug, Clone, foxglove::Encode)]
pub struct Composed {
    /// The tick.
    pub tick: u64,
    /// θ_i in degrees, clockwise-positive from the front.
    pub directions_deg: Vec<f64>,
    /// F*(θ_i) in [0, m]: where the robot wants to go.
    pub f_star: Vec<f64>,
    /// G*(θ_i), cm (empty when no module gave a TF).
    pub g_star_cm: Vec<f64>,
}

/// The motor command of one tick.
#[derive(Debug, Clone, foxglove::Encode)]
pub struct Command {
    /// The tick composed.
    pub tick: u64,
    /// The composer's generation.
    pub generation: u32,
    /// Forward speed, cm/s.
    pub v_cm_s: f64,
    /// Turn rate, rad/s, clockwise-positive.
    pub omega_rad_s: f64,
    /// The chosen direction, degrees, clockwise-positive from the front.
    pub theta_deg: f64,
    /// G* at θ, cm.
    pub phi_cm: f64,
    /// Some direction was admissible.
    pub admissible: bool,
    /// Forward motion forbidden: Avoid was stale.
    pub fail_safe: bool,
    /// Modules composed, comma-separated.
    pub composed: String,
    /// Active modules found stale, comma-separated.
    pub stale: String,
    /// The active set's epoch.
    pub active_epoch: u64,
}

/// The active set in force at a tick.
#[derive(Debug, Clone, foxglove::Encode)]
pub struct ActiveSet {
    /// The tick.
    pub tick: u64,
    /// Modules, comma-separated.
    pub modules: String,
    /// The mission state that chose it.
    pub mission_state: String,
    /// The run has ended.
    pub finished: bool,
    /// Its epoch.
    pub epoch: u64,
    /// The first tick it held for.
    pub effective_tick: u64,
}

/// What the robot sensed besides the PSDs (on `/scan`).
#[derive(Debug, Clone, foxglove::Encode)]
pub struct Sensors {
    /// The tick.
    pub tick: u64,
    /// Compass heading, degrees clockwise from north.
    pub compass_deg: f64,
    /// The landmark heard (`0`-`9`, `A`-`Z`), empty for none.
    pub landmark: String,
    /// Its receiver sector, 0-5, 6 for above.
    pub sector: u32,
    /// In its near zone.
    pub near: bool,
    /// Motor forward speed over the last step, cm/s.
    pub motor_v_cm_s: f64,
    /// Motor turn rate over the last step, rad/s.
    pub motor_omega_rad_s: f64,
}

/// The simulator's ground truth at the start of a tick.
#[derive(Debug, Clone, foxglove::Encode)]
pub struct GroundTruth {
    /// The tick.
    pub tick: u64,
    /// x east, cm.
    pub x_cm: f64,
    /// y north, cm.
    pub y_cm: f64,
    /// Compass heading, degrees.
    pub heading_deg: f64,
    /// Collisions so far.
    pub collisions: u64,
    /// Distance travelled, cm.
    pub path_length_cm: f64,
    /// Smallest clearance so far, cm.
    pub min_clearance_cm: f64,
    /// Wrong-corridor entries so far.
    pub wrong_corridor_entries: u32,
    /// Unsafe commands so far.
    pub unsafe_commands: u32,
    /// The longest stretch so far of ticks without 1 cm or 1° of motion.
    pub longest_stall_ticks: u64,
    /// Trajectory hash so far, hex.
    pub trajectory_hash: String,
}

/// A mission event and the state change it caused.
#[derive(Debug, Clone, foxglove::Encode)]
pub struct MissionEvent {
    /// The tick that raised it.
    pub tick: u64,
    /// `ARRIVAL`, `NEXT`, `FOUND`, `LOST`, `GOAL`.
    pub event: String,
    /// The landmark.
    pub landmark: String,
    /// The state before.
    pub from: String,
    /// The state after.
    pub to: String,
    /// The path after, landmark names.
    pub path: String,
}

/// A process restart.
#[derive(Debug, Clone, foxglove::Encode)]
pub struct Restart {
    /// The run's tick then.
    pub tick: u64,
    /// The process.
    pub process: String,
    /// Its new generation.
    pub generation: u32,
}

/// A deadline miss.
#[derive(Debug, Clone, foxglove::Encode)]
pub struct DeadlineMiss {
    /// The tick that woke late.
    pub tick: u64,
    /// The process.
    pub process: String,
    /// How late, ms.
    pub lateness_ms: f64,
    /// Periods skipped.
    pub skipped_periods: u64,
}

// The messages of the frames. Each destructures its frame whole: a field added to a frame does
// not compile until its message shows it or says here that it does not.

impl From<&MotorCommand> for Command {
    fn from(c: &MotorCommand) -> Self {
        let MotorCommand {
            header:
                FrameHeader {
                    tick,
                    generation,
                    sequence: _,
                    stamp_ns: _,
                    reserved: _,
                },
            v_cm_s,
            omega_rad_s,
            theta_rad,
            phi,
            composed,
            stale,
            active_epoch,
            admissible,
            fail_safe,
            reserved: _,
        } = *c;
        Self {
            tick,
            generation,
            v_cm_s,
            omega_rad_s,
            theta_deg: theta_rad.to_degrees(),
            phi_cm: phi,
            admissible: admissible != 0,
            fail_safe: fail_safe != 0,
            composed: mask_names(composed),
            stale: mask_names(stale),
            active_epoch,
        }
    }
}

impl ActiveSet {
    /// The message of `set`, in force at `tick`. The gains are not shown (the built-in sets
    /// weigh every module 1), nor what only the lockstep handshake uses (events handled).
    pub fn in_force(set: &ActiveSetFrame, tick: Tick) -> Self {
        let ActiveSetFrame {
            header: _,
            modules,
            mission_state,
            finished,
            reserved: _,
            gains: _,
            effective_tick,
            epoch,
            events_handled: _,
        } = *set;
        Self {
            tick,
            modules: mask_names(modules),
            mission_state: mission::mission::MissionState::from_code(mission_state)
                .map_or_else(|| mission_state.to_string(), |s| s.name().to_owned()),
            finished: finished != 0,
            epoch,
            effective_tick,
        }
    }
}

impl From<&SensorFrame> for Sensors {
    /// The PSD ranges go to `/scan` ([`scan_of`]), not here.
    fn from(s: &SensorFrame) -> Self {
        let SensorFrame {
            header,
            direction_count: _,
            tick_us: _,
            ranges_cm: _,
            compass_rad,
            landmark,
            motor_v_cm_s,
            motor_omega_rad_s,
        } = *s;
        let frames::LandmarkReading {
            id: _,
            sector,
            near,
            reserved: _,
        } = landmark;
        Self {
            tick: header.tick,
            compass_deg: compass_rad.to_degrees(),
            landmark: landmark
                .landmark()
                .map(|id| id.to_string())
                .unwrap_or_default(),
            sector: u32::from(sector),
            near: near != 0,
            motor_v_cm_s,
            motor_omega_rad_s,
        }
    }
}

impl From<&PoseFrame> for GroundTruth {
    fn from(p: &PoseFrame) -> Self {
        let PoseFrame {
            header,
            x_cm,
            y_cm,
            heading_rad,
            collisions,
            path_length_cm,
            min_clearance_cm,
            trajectory_hash,
            wrong_corridor_entries,
            unsafe_commands,
            longest_stall_ticks,
        } = *p;
        Self {
            tick: header.tick,
            x_cm,
            y_cm,
            heading_deg: heading_rad.to_degrees(),
            collisions,
            path_length_cm,
            min_clearance_cm,
            wrong_corridor_entries,
            unsafe_commands,
            longest_stall_ticks,
            trajectory_hash: frames::TrajectoryHash::from(trajectory_hash).to_string(),
        }
    }
}

/// One tick's data, borrowed from wherever it lives (a record, shared memory, the engine).
#[derive(Clone, Copy, Debug)]
pub struct TickView<'a> {
    /// The tick composed.
    pub tick: Tick,
    /// The true pose at the start of the tick.
    pub pose: Option<&'a PoseFrame>,
    /// The tick's sensors.
    pub sensors: Option<&'a SensorFrame>,
    /// The module frames the composer held.
    pub frames: &'a [PotentialFrame],
    /// F*, when known.
    pub composed: Option<&'a [f64]>,
    /// G*, when known and some module gave a TF.
    pub speed_cap: Option<&'a [f64]>,
    /// The command.
    pub command: &'a MotorCommand,
    /// The active set in force.
    pub active: &'a ActiveSetFrame,
}

/// The channels of a run on one `foxglove::Context`, and what the conversion remembers between
/// ticks (the unsafe-command count, to log each new one).
#[derive(Debug)]
pub struct FoxgloveView {
    context: Arc<Context>,
    start_unix_ns: u64,
    period: TickPeriod,
    scene: Channel<SceneUpdate>,
    tf: Channel<FrameTransform>,
    pose: Channel<PoseInFrame>,
    scan: Channel<LaserScan>,
    arrow: Channel<SceneUpdate>,
    log: Channel<Log>,
    modules: [Option<Channel<Potentials>>; MAX_MODULES],
    composer: Channel<Composed>,
    command: Channel<Command>,
    active_set: Channel<ActiveSet>,
    sensors: Channel<Sensors>,
    ground_truth: Channel<GroundTruth>,
    events: Channel<MissionEvent>,
    restarts: Channel<Restart>,
    misses: Channel<DeadlineMiss>,
    unsafe_commands: u32,
    landmarks: Vec<LandmarkRecord>,
}

impl FoxgloveView {
    /// Creates every fixed channel on `context` (module channels come with the first frame of
    /// each module, or at once: [`FoxgloveView::with_module_channels`]); tick 0 of the run is at
    /// `start_unix_ns` (Unix ns), tick k `period` × k later.
    pub fn new(context: &Arc<Context>, start_unix_ns: u64, period: TickPeriod) -> Self {
        let build = |topic: &str| context.channel_builder(topic);
        Self {
            context: Arc::clone(context),
            start_unix_ns,
            period,
            scene: build(topics::SCENE).build(),
            tf: build(topics::TF).build(),
            pose: build(topics::POSE).build(),
            scan: build(topics::SCAN).build(),
            arrow: build(topics::COMMAND_ARROW).build(),
            log: build(topics::LOG).build(),
            modules: Default::default(),
            composer: build(topics::COMPOSER).build(),
            command: build(topics::COMMAND).build(),
            active_set: build(topics::ACTIVE_SET).build(),
            sensors: build(topics::SENSORS).build(),
            ground_truth: build(topics::GROUND_TRUTH).build(),
            events: build(topics::EVENTS).build(),
            restarts: build(topics::RESTARTS).build(),
            misses: build(topics::MISSES).build(),
            unsafe_commands: 0,
            landmarks: Vec::new(),
        }
    }

    /// Makes the channels of the modules in `modules` now rather than with each one's first
    /// frame: a live server's channels must all exist before any client connects (see
    /// `launch::node::serve_foxglove`).
    pub fn with_module_channels(mut self, modules: ModuleMask) -> Self {
        for module in modules.iter() {
            self.module_channel(module);
        }
        self
    }

    /// `module`'s channel, made the first time it is asked for; `None` for a slot beyond
    /// [`MAX_MODULES`].
    fn module_channel(&mut self, module: ModuleId) -> Option<&mut Channel<Potentials>> {
        let context = &self.context;
        let slot = self.modules.get_mut(module.index())?;
        Some(slot.get_or_insert_with(|| context.channel_builder(module_topic(module)).build()))
    }

    /// Sets tick 0's Unix time, for a view whose channels were made before the run's start
    /// was known (a live server's channels must exist before any client connects: see
    /// `launch::node::serve_foxglove`).
    pub fn set_start_unix_ns(&mut self, start_unix_ns: u64) {
        self.start_unix_ns = start_unix_ns;
    }

    /// The context the channels are on.
    pub fn context(&self) -> &Arc<Context> {
        &self.context
    }

    /// The run's tick period.
    pub fn tick_period(&self) -> TickPeriod {
        self.period
    }

    /// The Unix time of `tick`, ns.
    pub fn time_ns(&self, tick: Tick) -> u64 {
        self.start_unix_ns
            .saturating_add(self.period.stamp_ns(tick))
    }

    /// Logs the static scene (walls, obstacles, landmarks, path, the robot's body) at `tick`.
    pub fn scene(&mut self, scene: &SceneRecord, tick: Tick) {
        self.landmarks.clone_from(&scene.landmarks);
        let time = self.time_ns(tick);
        let mut update = scene_update(scene, stamp(time));
        update
            .entities
            .push(self.path_entity(&scene.path, stamp(time)));
        self.scene.log_with_time(&update, time);
    }

    /// Logs the path again after a re-plan (`path` as landmark ids).
    pub fn path(&mut self, path: &[u8], tick: Tick) {
        let time = self.time_ns(tick);
        let update = SceneUpdate {
            deletions: Vec::new(),
            entities: vec![self.path_entity(path, stamp(time))],
        };
        self.scene.log_with_time(&update, time);
    }

    fn path_entity(&self, path: &[u8], timestamp: Timestamp) -> SceneEntity {
        let points = path
            .iter()
            .filter_map(|&id| self.landmarks.iter().find(|l| l.id == id))
            .map(|l| point3(l.position_cm[0] / 100.0, l.position_cm[1] / 100.0, 0.01))
            .collect();
        let names: Vec<String> = path.iter().map(|&id| LandmarkId(id).to_string()).collect();
        SceneEntity {
            timestamp: Some(timestamp),
            frame_id: WORLD_FRAME.to_owned(),
            id: "path".to_owned(),
            metadata: vec![KeyValuePair {
                key: "landmarks".to_owned(),
                value: names.join(" "),
            }],
            lines: vec![LinePrimitive {
                r#type: line_primitive::Type::LineStrip as i32,
                pose: Some(identity()),
                thickness: 0.03,
                scale_invariant: false,
                points,
                color: Some(rgba(0.2, 0.5, 1.0, 0.8)),
                ..LinePrimitive::default()
            }],
            ..SceneEntity::default()
        }
    }

    /// Logs one tick on every tick channel.
    pub fn tick(&mut self, t: &TickView<'_>) {
        let time = self.time_ns(t.tick);
        let ts = stamp(time);
        let n = t
            .frames
            .first()
            .map(|f| f.direction_count as usize)
            .or(t.sensors.map(|s| s.direction_count as usize))
            .or(t.composed.map(<[f64]>::len))
            .unwrap_or(frames::DEFAULT_DIRECTIONS);
        let grid = DirectionGrid::new(n).unwrap_or_default();
        let directions_deg: Vec<f64> = (0..grid.len())
            .map(|i| grid.angle(i).to_degrees())
            .collect();
        if let Some(p) = t.pose {
            let translation = Vector3 {
                x: p.x_cm / 100.0,
                y: p.y_cm / 100.0,
                z: 0.0,
            };
            let rotation = yaw_quaternion(yaw_of_heading(p.heading_rad));
            self.tf.log_with_time(
                &FrameTransform {
                    timestamp: Some(ts),
                    parent_frame_id: WORLD_FRAME.to_owned(),
                    child_frame_id: ROBOT_FRAME.to_owned(),
                    translation: Some(translation),
                    rotation: Some(rotation),
                },
                time,
            );
            self.pose.log_with_time(
                &PoseInFrame {
                    timestamp: Some(ts),
                    frame_id: WORLD_FRAME.to_owned(),
                    pose: Some(Pose {
                        position: Some(translation),
                        orientation: Some(rotation),
                    }),
                },
                time,
            );
            self.ground_truth.log_with_time(&GroundTruth::from(p), time);
            if p.unsafe_commands > self.unsafe_commands {
                let new = p.unsafe_commands - self.unsafe_commands;
                self.unsafe_commands = p.unsafe_commands;
                self.log(
                    Level::Error,
                    "driver",
                    &format!(
                        "tick {}: {new} unsafe command(s): forward motion without a fresh Avoid \
                         frame ({} so far)",
                        t.tick, p.unsafe_commands
                    ),
                    t.tick,
                );
            }
        }
        if let Some(s) = t.sensors {
            self.scan.log_with_time(&scan_of(s, ts), time);
            self.sensors.log_with_time(&Sensors::from(s), time);
        }
        for frame in t.frames {
            let Some(channel) = self.module_channel(frame.module) else {
                continue;
            };
            channel.log_with_time(
                &Potentials {
                    tick: t.tick,
                    frame_tick: frame.header.tick,
                    age_ticks: t.tick.saturating_sub(frame.header.tick),
                    generation: frame.header.generation,
                    state: u32::from(frame.state),
                    directions_deg: directions_deg.clone(),
                    pf: frame.pf().to_vec(),
                    tf_cm: frame.tf().to_vec(),
                },
                time,
            );
        }
        if let Some(composed) = t.composed {
            self.composer.log_with_time(
                &Composed {
                    tick: t.tick,
                    directions_deg: directions_deg.clone(),
                    f_star: composed.to_vec(),
                    g_star_cm: t.speed_cap.map(<[f64]>::to_vec).unwrap_or_default(),
                },
                time,
            );
        }
        let c = t.command;
        self.command.log_with_time(&Command::from(c), time);
        self.arrow.log_with_time(&command_arrow(c, ts), time);
        self.active_set
            .log_with_time(&ActiveSet::in_force(t.active, t.tick), time);
    }

    /// Logs a mission event (and, when the path changed, the new path).
    pub fn event(&mut self, event: &MissionEvent, path: &[u8], path_changed: bool) {
        let time = self.time_ns(event.tick);
        self.events.log_with_time(event, time);
        self.log(
            Level::Info,
            "mission",
            &format!(
                "tick {}: {} at landmark {}: {} -> {}",
                event.tick, event.event, event.landmark, event.from, event.to
            ),
            event.tick,
        );
        if path_changed {
            self.path(path, event.tick);
        }
    }

    /// Logs a restart.
    pub fn restart(&mut self, restart: &Restart) {
        self.restarts
            .log_with_time(restart, self.time_ns(restart.tick));
        self.log(
            Level::Warning,
            &restart.process,
            &format!(
                "tick {}: {} restarted (generation {})",
                restart.tick, restart.process, restart.generation
            ),
            restart.tick,
        );
    }

    /// Logs a deadline miss.
    pub fn deadline_miss(&mut self, miss: &DeadlineMiss) {
        self.misses.log_with_time(miss, self.time_ns(miss.tick));
        self.log(
            Level::Warning,
            &miss.process,
            &format!(
                "tick {}: {} woke {:.1} ms late ({} periods skipped)",
                miss.tick, miss.process, miss.lateness_ms, miss.skipped_periods
            ),
            miss.tick,
        );
    }

    /// Logs a line on `/log` at `tick`.
    pub fn log(&self, level: Level, name: &str, message: &str, tick: Tick) {
        let time = self.time_ns(tick);
        self.log.log_with_time(
            &Log {
                timestamp: Some(stamp(time)),
                level: level as i32,
                message: message.to_owned(),
                name: name.to_owned(),
                file: String::new(),
                line: 0,
            },
            time,
        );
    }
}

/// The topic of a module's channel: `/modules/avoid`, ...
pub fn module_topic(module: ModuleId) -> String {
    format!("{}{}", topics::MODULES_PREFIX, module_name(module))
}

fn mask_names(mask: ModuleMask) -> String {
    mask.iter()
        .filter(|m| m.index() < MAX_MODULES)
        .map(module_name)
        .collect::<Vec<_>>()
        .join(",")
}

/// A compass heading (clockwise from north) as a yaw (counter-clockwise from east).
pub fn yaw_of_heading(heading_rad: f64) -> f64 {
    FRAC_PI_2 - heading_rad
}

/// The rotation by `yaw` about z.
pub fn yaw_quaternion(yaw: f64) -> Quaternion {
    Quaternion {
        x: 0.0,
        y: 0.0,
        z: (yaw / 2.0).sin(),
        w: (yaw / 2.0).cos(),
    }
}

/// The foxglove timestamp of `unix_ns`.
pub fn stamp(unix_ns: u64) -> Timestamp {
    let sec = (unix_ns / 1_000_000_000).min(u64::from(u32::MAX)) as u32;
    Timestamp::new(sec, (unix_ns % 1_000_000_000) as u32)
}

/// The PSD rays of `sensors` as a `foxglove.LaserScan` in the robot frame, metres.
///
/// Ray i points toward θ_i = -π + 2πi/N, clockwise-positive from the front; in Foxglove's
/// counter-clockwise convention that is the angle -θ_i. The scan lists rays by increasing angle:
/// entry j is ray N-1-j, from -π + 2π/N (just left of behind, going round by the right) to π
/// (behind), and entry N/2 - 1 is the front.
pub fn scan_of(sensors: &SensorFrame, timestamp: Timestamp) -> LaserScan {
    let ranges = sensors.ranges();
    let n = ranges.len().max(1) as f64;
    LaserScan {
        timestamp: Some(timestamp),
        frame_id: ROBOT_FRAME.to_owned(),
        pose: Some(identity()),
        start_angle: -PI + 2.0 * PI / n,
        end_angle: PI,
        ranges: ranges.iter().rev().map(|cm| cm / 100.0).collect(),
        intensities: Vec::new(),
    }
}

/// The angle, counter-clockwise in radians, of scan entry `j` of a scan of `n` rays.
pub fn scan_angle(scan: &LaserScan, j: usize) -> f64 {
    let n = scan.ranges.len();
    if n < 2 {
        return scan.start_angle;
    }
    scan.start_angle + (scan.end_angle - scan.start_angle) * j as f64 / (n - 1) as f64
}

fn command_arrow(c: &MotorCommand, timestamp: Timestamp) -> SceneUpdate {
    // The arrow along θ, as long as the speed (at least 5 cm, so that a stop still shows it).
    let length = (c.v_cm_s / 100.0).max(0.05);
    let colour = if c.fail_safe != 0 {
        rgba(1.0, 0.1, 0.1, 1.0)
    } else {
        rgba(1.0, 0.8, 0.0, 1.0)
    };
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![SceneEntity {
            timestamp: Some(timestamp),
            frame_id: ROBOT_FRAME.to_owned(),
            id: "command".to_owned(),
            frame_locked: true,
            arrows: vec![ArrowPrimitive {
                pose: Some(Pose {
                    position: Some(point(0.0, 0.0, 0.05)),
                    orientation: Some(yaw_quaternion(-c.theta_rad)),
                }),
                shaft_length: length,
                shaft_diameter: 0.015,
                head_length: 0.04,
                head_diameter: 0.04,
                color: Some(colour),
            }],
            ..SceneEntity::default()
        }],
    }
}

/// The static scene: one entity per wall, obstacle and landmark, and the robot's body.
pub fn scene_update(scene: &SceneRecord, timestamp: Timestamp) -> SceneUpdate {
    let mut entities = Vec::new();
    let entity = |id: String, frame: &str| SceneEntity {
        timestamp: Some(timestamp),
        frame_id: frame.to_owned(),
        id,
        ..SceneEntity::default()
    };
    for (i, wall) in scene.walls.iter().enumerate() {
        let mut e = entity(format!("wall/{i}"), WORLD_FRAME);
        e.lines.push(LinePrimitive {
            r#type: line_primitive::Type::LineList as i32,
            pose: Some(identity()),
            thickness: 0.02,
            scale_invariant: false,
            points: vec![
                point3(wall.a_cm[0] / 100.0, wall.a_cm[1] / 100.0, 0.0),
                point3(wall.b_cm[0] / 100.0, wall.b_cm[1] / 100.0, 0.0),
            ],
            color: Some(rgba(0.85, 0.85, 0.85, 1.0)),
            ..LinePrimitive::default()
        });
        entities.push(e);
    }
    for (i, o) in scene.obstacles.iter().enumerate() {
        let mut e = entity(format!("obstacle/{i}"), WORLD_FRAME);
        e.cubes.push(CubePrimitive {
            pose: Some(Pose {
                position: Some(point(o.centre_cm[0] / 100.0, o.centre_cm[1] / 100.0, 0.1)),
                orientation: Some(yaw_quaternion(0.0)),
            }),
            size: Some(point(o.size_cm[0] / 100.0, o.size_cm[1] / 100.0, 0.2)),
            color: Some(rgba(0.8, 0.3, 0.2, 1.0)),
        });
        entities.push(e);
    }
    for l in &scene.landmarks {
        let name = LandmarkId(l.id).to_string();
        let mut e = entity(format!("landmark/{name}"), WORLD_FRAME);
        let (x, y) = (l.position_cm[0] / 100.0, l.position_cm[1] / 100.0);
        let disc = |radius_cm: f64, z: f64, colour: Color| CylinderPrimitive {
            pose: Some(Pose {
                position: Some(point(x, y, z)),
                orientation: Some(yaw_quaternion(0.0)),
            }),
            size: Some(point(
                2.0 * radius_cm / 100.0,
                2.0 * radius_cm / 100.0,
                0.002,
            )),
            bottom_scale: 1.0,
            top_scale: 1.0,
            color: Some(colour),
        };
        e.cylinders.push(disc(
            l.observable_radius_cm,
            0.001,
            rgba(0.2, 0.8, 0.3, 0.12),
        ));
        e.cylinders
            .push(disc(l.near_radius_cm, 0.004, rgba(0.2, 0.8, 0.3, 0.35)));
        e.texts.push(TextPrimitive {
            pose: Some(Pose {
                position: Some(point(x, y, 0.3)),
                orientation: Some(yaw_quaternion(0.0)),
            }),
            billboard: true,
            font_size: 14.0,
            scale_invariant: true,
            color: Some(rgba(1.0, 1.0, 1.0, 1.0)),
            text: name.clone(),
        });
        e.metadata = vec![
            KeyValuePair {
                key: "observable_radius_cm".to_owned(),
                value: format!("{}", l.observable_radius_cm),
            },
            KeyValuePair {
                key: "near_radius_cm".to_owned(),
                value: format!("{}", l.near_radius_cm),
            },
        ];
        entities.push(e);
    }
    let radius_m = scene.robot_radius_cm / 100.0;
    let mut robot = entity("robot".to_owned(), ROBOT_FRAME);
    robot.frame_locked = true;
    robot.cylinders.push(CylinderPrimitive {
        pose: Some(Pose {
            position: Some(point(0.0, 0.0, 0.05)),
            orientation: Some(yaw_quaternion(0.0)),
        }),
        size: Some(point(2.0 * radius_m, 2.0 * radius_m, 0.1)),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: Some(rgba(0.3, 0.6, 1.0, 0.9)),
    });
    robot.arrows.push(ArrowPrimitive {
        pose: Some(Pose {
            position: Some(point(0.0, 0.0, 0.11)),
            orientation: Some(yaw_quaternion(0.0)),
        }),
        shaft_length: radius_m,
        shaft_diameter: 0.02,
        head_length: 0.04,
        head_diameter: 0.05,
        color: Some(rgba(1.0, 1.0, 1.0, 1.0)),
    });
    entities.push(robot);
    SceneUpdate {
        // Start from a clean slate: a viewer that saw an earlier run drops its entities.
        deletions: vec![SceneEntityDeletion {
            timestamp: Some(timestamp),
            r#type: scene_entity_deletion::Type::All as i32,
            id: String::new(),
        }],
        entities,
    }
}

fn identity() -> Pose {
    Pose {
        position: Some(point(0.0, 0.0, 0.0)),
        orientation: Some(yaw_quaternion(0.0)),
    }
}

fn point(x: f64, y: f64, z: f64) -> Vector3 {
    Vector3 { x, y, z }
}

fn point3(x: f64, y: f64, z: f64) -> Point3 {
    Point3 { x, y, z }
}

fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}
