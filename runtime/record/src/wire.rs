//! The serde form of a record: the header and the entries as they are stored (postcard) and
//! exported (JSON). The frames are `#[repr(C)]` and not serde; these structs mirror them, keep
//! only the directions in use, and convert back exactly (the reserved fields are zero).

use super::entry::{Entry, EventEntry, ProcessRole, TickEntry};
use composer::{AngleMean, ComposerConfig, Defuzz, Method, OnStale, StalenessPolicy};
use frames::{
    ActiveSetFrame, FrameHeader, LandmarkId, LandmarkReading, MAX_DIRECTIONS, MAX_MODULES,
    ModuleId, ModuleMask, MotorCommand, PoseFrame, PotentialFrame, SensorFrame, Tick, TickPeriod,
};
use serde::{Deserialize, Serialize};

/// How the recorded run was driven.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum RecordMode {
    /// One process, lockstep (`pfnav run --in-process`).
    InProcess,
    /// The process set, lockstep.
    Lockstep,
    /// The process set on 50 ms wall-clock ticks.
    Realtime,
}

impl RecordMode {
    /// `in-process`, `lockstep` or `realtime`.
    pub const fn name(self) -> &'static str {
        match self {
            Self::InProcess => "in-process",
            Self::Lockstep => "lockstep",
            Self::Realtime => "realtime",
        }
    }
}

/// [`composer::Method`], stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum MethodRecord {
    /// Potential functions.
    Pf,
    /// PMF, algebraic sum.
    PmfAlgebraic,
    /// PMF, logical OR.
    PmfOr,
    /// PMF, limiting sum.
    PmfLimit,
    /// Subsumption.
    Subsumption,
}

/// [`composer::Defuzz`], stored.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum DefuzzRecord {
    /// BADD with exponent λ.
    Badd {
        /// λ, dimensionless.
        lambda: f64,
    },
    /// Mean of maxima.
    Mom,
}

/// [`composer::AngleMean`], stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum MeanRecord {
    /// The paper's linear mean.
    Linear,
    /// The circular mean.
    Circular,
}

/// The composer configuration of the run: replay composes with exactly this, whatever the
/// scenario file says today.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ComposerRecord {
    /// How activations combine.
    pub method: MethodRecord,
    /// How θ is read off F*.
    pub defuzz: DefuzzRecord,
    /// How directions are averaged.
    pub mean: MeanRecord,
    /// K_v, 1/s.
    pub k_v: f64,
    /// K_ω, 1/s.
    pub k_omega: f64,
    /// Forward speed limit, cm/s.
    pub max_speed_cm_s: f64,
    /// Turning rate limit, rad/s.
    pub max_turn_rad_s: f64,
}

impl From<&ComposerConfig> for ComposerRecord {
    fn from(c: &ComposerConfig) -> Self {
        Self {
            method: match c.method {
                Method::Pf => MethodRecord::Pf,
                Method::PmfAlgebraic => MethodRecord::PmfAlgebraic,
                Method::PmfOr => MethodRecord::PmfOr,
                Method::PmfLimit => MethodRecord::PmfLimit,
                Method::Subsumption => MethodRecord::Subsumption,
            },
            defuzz: match c.defuzz {
                Defuzz::Badd { lambda } => DefuzzRecord::Badd { lambda },
                Defuzz::Mom => DefuzzRecord::Mom,
            },
            mean: match c.mean {
                AngleMean::Linear => MeanRecord::Linear,
                AngleMean::Circular => MeanRecord::Circular,
            },
            k_v: c.k_v,
            k_omega: c.k_omega,
            max_speed_cm_s: c.max_speed_cm_s,
            max_turn_rad_s: c.max_turn_rad_s,
        }
    }
}

impl ComposerRecord {
    /// The configuration recorded.
    pub fn to_config(&self) -> ComposerConfig {
        ComposerConfig {
            method: match self.method {
                MethodRecord::Pf => Method::Pf,
                MethodRecord::PmfAlgebraic => Method::PmfAlgebraic,
                MethodRecord::PmfOr => Method::PmfOr,
                MethodRecord::PmfLimit => Method::PmfLimit,
                MethodRecord::Subsumption => Method::Subsumption,
            },
            defuzz: match self.defuzz {
                DefuzzRecord::Badd { lambda } => Defuzz::Badd { lambda },
                DefuzzRecord::Mom => Defuzz::Mom,
            },
            mean: match self.mean {
                MeanRecord::Linear => AngleMean::Linear,
                MeanRecord::Circular => AngleMean::Circular,
            },
            k_v: self.k_v,
            k_omega: self.k_omega,
            max_speed_cm_s: self.max_speed_cm_s,
            max_turn_rad_s: self.max_turn_rad_s,
        }
    }
}

/// A module slot's staleness policy, stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct PolicyRecord {
    /// A frame answering tick t still counts at tick t + this.
    pub max_age_ticks: u64,
    /// true: stop forward motion past that (fail safe); false: drop the module.
    pub stop: bool,
}

impl From<&StalenessPolicy> for PolicyRecord {
    fn from(p: &StalenessPolicy) -> Self {
        Self {
            max_age_ticks: p.max_age_ticks,
            stop: p.on_stale == OnStale::Stop,
        }
    }
}

impl PolicyRecord {
    /// The policy recorded.
    pub fn to_policy(self) -> StalenessPolicy {
        StalenessPolicy {
            max_age_ticks: self.max_age_ticks,
            on_stale: if self.stop {
                OnStale::Stop
            } else {
                OnStale::Drop
            },
        }
    }
}

/// What a record is of: enough to re-create the composer and to find the scenario again.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RecordHeader {
    /// The pfnav version that wrote it.
    pub pfnav_version: String,
    /// The scenario as given on the command line (a built-in name or a file path).
    pub scenario_spec: String,
    /// The scenario's name.
    pub scenario_name: String,
    /// The method's short name (`pf`, `sa`, ...).
    pub method: String,
    /// The seed of every noise source.
    pub seed: u64,
    /// N, the number of grid directions.
    pub directions: u32,
    /// How the run was driven.
    pub mode: RecordMode,
    /// The scenario's step limit.
    pub max_steps: u64,
    /// The run's tick period, ns (the scenario's `[timing] tick_ms`).
    pub tick_ns: u64,
    /// The composer's configuration.
    pub composer: ComposerRecord,
    /// The staleness policy of every module slot, slot 0 first ([`MAX_MODULES`] of them).
    pub policies: Vec<PolicyRecord>,
    /// The wall clock (Unix time, ns) of tick 0: a record's messages are placed on the run's
    /// real time line by it (tick k at `start_unix_ns + k × tick_ns`). Given by the recording
    /// process; 0 when unknown.
    pub start_unix_ns: u64,
    /// The world as the run's simulator had it: walls, obstacles, landmarks, start and path.
    pub scene: SceneRecord,
    /// The scenario as written: its TOML text and the drawing it was made from.
    pub source: ScenarioSourceRecord,
}

/// The scenario's text, kept so that a record (and its export) says what was run even when the
/// file has changed or gone.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ScenarioSourceRecord {
    /// The scenario file's TOML (a built-in's embedded text); empty when it could not be read.
    pub toml: String,
    /// The map drawing, one line per drawn row, as the parser read it.
    pub drawing: String,
}

/// A wall segment, cm, world frame (x east, y north).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WallRecord {
    /// One end, cm.
    pub a_cm: [f64; 2],
    /// The other end, cm.
    pub b_cm: [f64; 2],
}

/// An obstacle block: an axis-aligned rectangle, cm.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObstacleRecord {
    /// Its centre, cm.
    pub centre_cm: [f64; 2],
    /// Its width (x) and height (y), cm.
    pub size_cm: [f64; 2],
}

/// A landmark, cm.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LandmarkRecord {
    /// Its ID (named `0`-`9`, `A`-`Z`).
    pub id: u8,
    /// Where it is, cm.
    pub position_cm: [f64; 2],
    /// The robot hears it within this distance, cm.
    pub observable_radius_cm: f64,
    /// The near zone's radius, cm.
    pub near_radius_cm: f64,
}

/// The world of the run: what a viewer draws around the robot.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SceneRecord {
    /// The corridor walls (obstacle edges are in `obstacles`, not here).
    pub walls: Vec<WallRecord>,
    /// The obstacle blocks.
    pub obstacles: Vec<ObstacleRecord>,
    /// The landmarks.
    pub landmarks: Vec<LandmarkRecord>,
    /// The landmark path of the mission as planned at the start.
    pub path: Vec<u8>,
    /// The start pose: x, y cm and compass heading rad.
    pub start: [f64; 3],
    /// The robot's radius, cm.
    pub robot_radius_cm: f64,
    /// The PSDs' maximum range, cm.
    pub max_range_cm: f64,
}

impl RecordHeader {
    /// The run's tick period; a `tick_ns` out of range (a header written by hand) reads as the
    /// paper's 50 ms.
    pub fn tick_period(&self) -> TickPeriod {
        TickPeriod::from_ns(self.tick_ns).unwrap_or_default()
    }

    /// A header with made-up but valid values, for examples and tests.
    pub fn example() -> Self {
        Self {
            pfnav_version: env!("CARGO_PKG_VERSION").to_owned(),
            scenario_spec: "small".to_owned(),
            scenario_name: "small".to_owned(),
            method: "pf".to_owned(),
            seed: 1,
            directions: 8,
            mode: RecordMode::InProcess,
            max_steps: 6000,
            tick_ns: frames::TickPeriod::DEFAULT.ns(),
            composer: ComposerRecord::from(&ComposerConfig::DEFAULT),
            policies: composer::DEFAULT_POLICIES
                .iter()
                .map(PolicyRecord::from)
                .collect(),
            start_unix_ns: 0,
            scene: SceneRecord::default(),
            source: ScenarioSourceRecord::default(),
        }
    }

    /// The policies as the composer takes them; slots the header lacks keep the defaults.
    pub fn policies(&self) -> [StalenessPolicy; MAX_MODULES] {
        let mut policies = composer::DEFAULT_POLICIES;
        for (slot, policy) in policies.iter_mut().zip(&self.policies) {
            *slot = policy.to_policy();
        }
        policies
    }
}

/// One stored entry of a record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum RecordEntry {
    /// One composed tick (boxed: the other entries are small).
    Tick(Box<TickRecord>),
    /// A mission event as the mission handled it.
    Event(MissionEventRecord),
    /// A process was restarted.
    Restart(RestartRecord),
    /// A periodic process woke too late.
    DeadlineMiss(DeadlineMissRecord),
    /// The writer fell behind: entries were lost before this point.
    Dropped(DropRecord),
    /// The run closed its record; always the last entry.
    End(EndRecord),
}

/// The header fields of a frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct HeaderRecord {
    /// The tick the frame belongs to.
    pub tick: Tick,
    /// The writer's sequence number.
    pub sequence: u64,
    /// The writer's stamp, ns (the nominal tick time in lockstep).
    pub stamp_ns: u64,
    /// The writer's generation (restarts so far).
    pub generation: u32,
}

impl From<&FrameHeader> for HeaderRecord {
    fn from(h: &FrameHeader) -> Self {
        // Destructured whole, here and in every record below: a field added to a frame does not
        // compile until its record says what becomes of it.
        let FrameHeader {
            tick,
            sequence,
            stamp_ns,
            generation,
            reserved: _,
        } = *h;
        Self {
            tick,
            sequence,
            stamp_ns,
            generation,
        }
    }
}

impl HeaderRecord {
    /// The frame header (reserved zero).
    pub fn to_header(self) -> FrameHeader {
        FrameHeader {
            tick: self.tick,
            sequence: self.sequence,
            stamp_ns: self.stamp_ns,
            generation: self.generation,
            reserved: 0,
        }
    }
}

/// One composed tick: what the composer read and what it decided.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TickRecord {
    /// The tick composed.
    pub tick: Tick,
    /// The clock the composer composed with, ns (real time); `None` in lockstep.
    pub now_ns: Option<u64>,
    /// The latest frame the composer held for each module slot that had one, by slot.
    pub frames: Vec<FrameRecord>,
    /// The active set in force for this tick.
    pub active: ActiveSetRecord,
    /// The command composed.
    pub command: CommandRecord,
    /// The sensor frame of this tick, where the recording process has it.
    pub sensors: Option<SensorRecord>,
    /// The true pose at the start of this tick, where the recording process has it.
    pub pose: Option<PoseRecord>,
}

/// A module's frame as the composer held it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameRecord {
    /// The module's slot.
    pub module: u8,
    /// Tick answered, sequence, stamp, generation.
    pub header: HeaderRecord,
    /// Ticks between the frame's tick and the tick composed (0: fresh).
    pub age_ticks: u64,
    /// The module's state code.
    pub state: u8,
    /// A mission event code, or 0.
    pub event: u8,
    /// The event's landmark, 0xFF for none.
    pub event_landmark: u8,
    /// 1 when the module claims control under SA.
    pub claims_control: u8,
    /// The frame's direction count as written.
    pub direction_count: u32,
    /// f(θ_i), the directions in use.
    pub pf: Vec<f64>,
    /// g(θ_i), cm, the directions in use.
    pub tf: Vec<f64>,
}

impl FrameRecord {
    /// The record of `frame` held at `tick`.
    pub fn from_frame(frame: &PotentialFrame, tick: Tick) -> Self {
        Self::reusing(frame, tick, Vec::new(), Vec::new())
    }

    /// [`FrameRecord::from_frame`] with `pf` and `tf`'s memory (their contents replaced).
    fn reusing(frame: &PotentialFrame, tick: Tick, mut pf: Vec<f64>, mut tf: Vec<f64>) -> Self {
        pf.clear();
        tf.clear();
        // The directions in use only (the accessors cut at the direction count).
        pf.extend_from_slice(frame.pf());
        tf.extend_from_slice(frame.tf());
        let PotentialFrame {
            header,
            module,
            state,
            event,
            event_landmark,
            claims_control,
            reserved: _,
            direction_count,
            pf: _,
            tf: _,
        } = *frame;
        Self {
            module: module.0,
            header: HeaderRecord::from(&header),
            age_ticks: tick.saturating_sub(header.tick),
            state,
            event,
            event_landmark: event_landmark.0,
            claims_control,
            direction_count,
            pf,
            tf,
        }
    }

    /// The frame recorded (directions past those in use are zero).
    pub fn to_frame(&self) -> PotentialFrame {
        let mut pf = [0.0; MAX_DIRECTIONS];
        let mut tf = [0.0; MAX_DIRECTIONS];
        for (slot, value) in pf.iter_mut().zip(&self.pf) {
            *slot = *value;
        }
        for (slot, value) in tf.iter_mut().zip(&self.tf) {
            *slot = *value;
        }
        PotentialFrame {
            header: self.header.to_header(),
            module: ModuleId(self.module),
            state: self.state,
            event: self.event,
            event_landmark: LandmarkId(self.event_landmark),
            claims_control: self.claims_control,
            reserved: [0; 3],
            direction_count: self.direction_count,
            pf,
            tf,
        }
    }
}

/// An active set, stored.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ActiveSetRecord {
    /// When the supervisor decided.
    pub header: HeaderRecord,
    /// The module mask.
    pub modules: u32,
    /// The mission state code that chose it.
    pub mission_state: u8,
    /// 1 once the run has ended.
    pub finished: u8,
    /// Per-slot activation gains.
    pub gains: [f64; MAX_MODULES],
    /// The first tick it holds for.
    pub effective_tick: Tick,
    /// Its epoch.
    pub epoch: u64,
    /// Mission events handled when it was published.
    pub events_handled: u64,
}

impl From<&ActiveSetFrame> for ActiveSetRecord {
    fn from(s: &ActiveSetFrame) -> Self {
        let ActiveSetFrame {
            header,
            modules,
            mission_state,
            finished,
            reserved: _,
            gains,
            effective_tick,
            epoch,
            events_handled,
        } = *s;
        Self {
            header: HeaderRecord::from(&header),
            modules: modules.0,
            mission_state,
            finished,
            gains,
            effective_tick,
            epoch,
            events_handled,
        }
    }
}

impl ActiveSetRecord {
    /// The frame recorded.
    pub fn to_frame(&self) -> ActiveSetFrame {
        ActiveSetFrame {
            header: self.header.to_header(),
            modules: ModuleMask(self.modules),
            mission_state: self.mission_state,
            finished: self.finished,
            reserved: [0; 2],
            gains: self.gains,
            effective_tick: self.effective_tick,
            epoch: self.epoch,
            events_handled: self.events_handled,
        }
    }
}

/// A motor command, stored.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CommandRecord {
    /// Tick composed, the composer's sequence, the process's stamp and generation.
    pub header: HeaderRecord,
    /// v, cm/s.
    pub v_cm_s: f64,
    /// ω, rad/s, clockwise-positive.
    pub omega_rad_s: f64,
    /// θ, rad relative to the front.
    pub theta_rad: f64,
    /// φ, cm.
    pub phi: f64,
    /// Modules composed.
    pub composed: u32,
    /// Active modules found stale.
    pub stale: u32,
    /// The active set's epoch.
    pub active_epoch: u64,
    /// 1 when some direction was admissible.
    pub admissible: u8,
    /// 1 when a fail-safe module was stale.
    pub fail_safe: u8,
}

impl From<&MotorCommand> for CommandRecord {
    fn from(c: &MotorCommand) -> Self {
        let MotorCommand {
            header,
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
            header: HeaderRecord::from(&header),
            v_cm_s,
            omega_rad_s,
            theta_rad,
            phi,
            composed: composed.0,
            stale: stale.0,
            active_epoch,
            admissible,
            fail_safe,
        }
    }
}

impl CommandRecord {
    /// The command recorded (reserved zero).
    pub fn to_frame(&self) -> MotorCommand {
        MotorCommand {
            header: self.header.to_header(),
            v_cm_s: self.v_cm_s,
            omega_rad_s: self.omega_rad_s,
            theta_rad: self.theta_rad,
            phi: self.phi,
            composed: ModuleMask(self.composed),
            stale: ModuleMask(self.stale),
            active_epoch: self.active_epoch,
            admissible: self.admissible,
            fail_safe: self.fail_safe,
            reserved: [0; 6],
        }
    }

    /// The names of the fields whose bits differ between `self` and `other` (floats compared
    /// by their bits: a NaN equals the same NaN, and 0.0 differs from -0.0).
    pub fn differing_fields(&self, other: &Self) -> Vec<&'static str> {
        // Every field is compared: a field added to the record does not compile here until it
        // is listed below.
        let Self {
            header:
                HeaderRecord {
                    tick: _,
                    sequence: _,
                    stamp_ns: _,
                    generation: _,
                },
            v_cm_s: _,
            omega_rad_s: _,
            theta_rad: _,
            phi: _,
            composed: _,
            stale: _,
            active_epoch: _,
            admissible: _,
            fail_safe: _,
        } = self;
        let floats = [
            ("v_cm_s", self.v_cm_s, other.v_cm_s),
            ("omega_rad_s", self.omega_rad_s, other.omega_rad_s),
            ("theta_rad", self.theta_rad, other.theta_rad),
            ("phi", self.phi, other.phi),
        ];
        let integers = [
            ("tick", self.header.tick, other.header.tick),
            ("sequence", self.header.sequence, other.header.sequence),
            ("stamp_ns", self.header.stamp_ns, other.header.stamp_ns),
            (
                "generation",
                u64::from(self.header.generation),
                u64::from(other.header.generation),
            ),
            (
                "composed",
                u64::from(self.composed),
                u64::from(other.composed),
            ),
            ("stale", u64::from(self.stale), u64::from(other.stale)),
            ("active_epoch", self.active_epoch, other.active_epoch),
            (
                "admissible",
                u64::from(self.admissible),
                u64::from(other.admissible),
            ),
            (
                "fail_safe",
                u64::from(self.fail_safe),
                u64::from(other.fail_safe),
            ),
        ];
        let mut fields = Vec::new();
        for (name, a, b) in integers {
            if a != b {
                fields.push(name);
            }
        }
        for (name, a, b) in floats {
            if a.to_bits() != b.to_bits() {
                fields.push(name);
            }
        }
        fields
    }
}

/// A sensor frame, stored.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorRecord {
    /// Tick, sequence, stamp, generation.
    pub header: HeaderRecord,
    /// The tick period the frame was sampled at, µs (0: unknown, read as 50 ms).
    pub tick_us: u32,
    /// PSD ranges toward θ_i, cm.
    pub ranges_cm: Vec<f64>,
    /// Compass heading, clockwise from north, rad.
    pub compass_rad: f64,
    /// Landmark heard, 0xFF for none.
    pub landmark: u8,
    /// Receiver sector 0..6, 6 for above.
    pub sector: u8,
    /// 1 in the near zone.
    pub near: u8,
    /// Motor forward speed over the last step, cm/s.
    pub motor_v_cm_s: f64,
    /// Motor turn rate over the last step, rad/s.
    pub motor_omega_rad_s: f64,
}

impl From<&SensorFrame> for SensorRecord {
    fn from(s: &SensorFrame) -> Self {
        Self::reusing(s, Vec::new())
    }
}

impl SensorRecord {
    /// The record of `s` with `ranges`' memory (its contents replaced).
    fn reusing(s: &SensorFrame, mut ranges: Vec<f64>) -> Self {
        ranges.clear();
        // The directions in use only: their count is the length.
        ranges.extend_from_slice(s.ranges());
        let SensorFrame {
            header,
            direction_count: _,
            tick_us,
            ranges_cm: _,
            compass_rad,
            landmark:
                LandmarkReading {
                    id,
                    sector,
                    near,
                    reserved: _,
                },
            motor_v_cm_s,
            motor_omega_rad_s,
        } = *s;
        Self {
            header: HeaderRecord::from(&header),
            tick_us,
            ranges_cm: ranges,
            compass_rad,
            landmark: id.0,
            sector,
            near,
            motor_v_cm_s,
            motor_omega_rad_s,
        }
    }
}

impl SensorRecord {
    /// The frame recorded (ranges past those in use are 0).
    pub fn to_frame(&self) -> SensorFrame {
        let mut ranges_cm = [0.0; MAX_DIRECTIONS];
        for (slot, value) in ranges_cm.iter_mut().zip(&self.ranges_cm) {
            *slot = *value;
        }
        SensorFrame {
            header: self.header.to_header(),
            direction_count: self.ranges_cm.len().min(MAX_DIRECTIONS) as u32,
            tick_us: self.tick_us,
            ranges_cm,
            compass_rad: self.compass_rad,
            landmark: LandmarkReading {
                id: LandmarkId(self.landmark),
                sector: self.sector,
                near: self.near,
                reserved: [0; 5],
            },
            motor_v_cm_s: self.motor_v_cm_s,
            motor_omega_rad_s: self.motor_omega_rad_s,
        }
    }
}

/// The simulator's ground truth, stored.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseRecord {
    /// The tick at whose start it held.
    pub header: HeaderRecord,
    /// World x, cm (east).
    pub x_cm: f64,
    /// World y, cm (north).
    pub y_cm: f64,
    /// Heading, clockwise from north, rad.
    pub heading_rad: f64,
    /// Collisions so far.
    pub collisions: u64,
    /// Distance travelled so far, cm.
    pub path_length_cm: f64,
    /// Smallest clearance so far, cm.
    pub min_clearance_cm: f64,
    /// Trajectory hash over ticks 0..=tick.
    pub trajectory_hash: u64,
    /// Wrong-corridor entries so far.
    pub wrong_corridor_entries: u32,
    /// Commands so far that the driver judged unsafe (forward motion without a fresh Avoid
    /// frame).
    pub unsafe_commands: u32,
    /// The longest stretch so far of ticks without motion (under 1 cm and 1°).
    pub longest_stall_ticks: u64,
}

impl From<&PoseFrame> for PoseRecord {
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
            header: HeaderRecord::from(&header),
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
        }
    }
}

impl PoseRecord {
    /// The frame recorded.
    pub fn to_frame(&self) -> PoseFrame {
        PoseFrame {
            header: self.header.to_header(),
            x_cm: self.x_cm,
            y_cm: self.y_cm,
            heading_rad: self.heading_rad,
            collisions: self.collisions,
            path_length_cm: self.path_length_cm,
            min_clearance_cm: self.min_clearance_cm,
            trajectory_hash: self.trajectory_hash,
            wrong_corridor_entries: self.wrong_corridor_entries,
            unsafe_commands: self.unsafe_commands,
            longest_stall_ticks: self.longest_stall_ticks,
        }
    }
}

/// A mission event and the state change it caused.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct MissionEventRecord {
    /// The tick of the frame that raised it.
    pub tick: Tick,
    /// The [`frames::MissionEventKind`] code.
    pub kind: u8,
    /// The landmark concerned, 0xFF for none.
    pub landmark: u8,
    /// The mission state code before.
    pub from_state: u8,
    /// The mission state code after.
    pub to_state: u8,
    /// The landmark path after handling it (a re-plan changes it).
    pub path: Vec<u8>,
}

impl MissionEventRecord {
    /// The record of `e`, whose path's codes are `path`.
    pub(crate) fn of(e: &EventEntry, path: Vec<u8>) -> Self {
        Self {
            tick: e.tick,
            kind: e.kind,
            landmark: e.landmark.0,
            from_state: e.from_state,
            to_state: e.to_state,
            path,
        }
    }
}

/// A restart of a process.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RestartRecord {
    /// The tick the run was at.
    pub tick: Tick,
    /// Which process.
    pub process: ProcessRole,
    /// Its new generation.
    pub generation: u32,
}

/// A deadline miss of a periodic process.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct DeadlineMissRecord {
    /// The tick that woke late.
    pub tick: Tick,
    /// Which process.
    pub process: ProcessRole,
    /// How late it woke against its grid, ns.
    pub lateness_ns: u64,
    /// Periods skipped to catch up.
    pub skipped_periods: u64,
}

/// Entries lost because the writer fell behind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct DropRecord {
    /// Entries dropped since the recorder started, this one's count included.
    pub total_dropped: u64,
}

/// How the run ended.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct EndRecord {
    /// Whether MapNavi raised GOAL.
    pub reached_goal: bool,
    /// Steps of 50 ms run.
    pub steps: u64,
    /// Collisions.
    pub collisions: u64,
    /// The run's trajectory hash, hex.
    pub trajectory_hash: String,
    /// Entries the recorder dropped over the run.
    pub dropped_entries: u64,
}

impl RecordEntry {
    /// The stored form of a queued entry.
    pub fn from_entry(entry: &Entry) -> Self {
        match entry {
            Entry::Tick(tick) => Self::Tick(Box::new(TickRecord::from(tick))),
            Entry::Event(e) => Self::Event(MissionEventRecord::of(
                e,
                e.path().iter().map(|id| id.0).collect(),
            )),
            Entry::Restart(r) => Self::Restart(RestartRecord {
                tick: r.tick,
                process: r.process,
                generation: r.generation,
            }),
            Entry::DeadlineMiss(m) => Self::DeadlineMiss(DeadlineMissRecord {
                tick: m.tick,
                process: m.process,
                lateness_ns: m.lateness_ns,
                skipped_periods: m.skipped_periods,
            }),
        }
    }
}

impl From<&TickEntry> for TickRecord {
    fn from(t: &TickEntry) -> Self {
        Self::reusing(t, Vec::new(), Vec::new(), None)
    }
}

/// The vectors a [`TickRecord`] refilled by [`TickRecord::refill_keeping`] has no use for at a
/// tick: frame records (a module slot without a frame) and sensor ranges (a tick without
/// sensors).
#[derive(Debug)]
pub struct TickSpares {
    frames: Vec<FrameRecord>,
    ranges: Vec<f64>,
}

impl TickSpares {
    /// Spares for the largest tick: a frame record for every module slot and ranges for every
    /// direction, each at its full size.
    pub fn full() -> Self {
        let frame = || FrameRecord {
            module: 0,
            header: HeaderRecord::default(),
            age_ticks: 0,
            state: 0,
            event: 0,
            event_landmark: 0,
            claims_control: 0,
            direction_count: 0,
            pf: Vec::with_capacity(frames::MAX_DIRECTIONS),
            tf: Vec::with_capacity(frames::MAX_DIRECTIONS),
        };
        Self {
            frames: (0..frames::MAX_MODULES).map(|_| frame()).collect(),
            ranges: Vec::with_capacity(frames::MAX_DIRECTIONS),
        }
    }
}

impl TickRecord {
    /// The record of `t`, in this record's place, keeping the memory of its vectors: a writer
    /// that records every tick into the same `TickRecord` allocates only while they grow.
    pub fn refill(&mut self, t: &TickEntry) {
        let frames = std::mem::take(&mut self.frames);
        let ranges = self
            .sensors
            .take()
            .map(|sensors| sensors.ranges_cm)
            .unwrap_or_default();
        *self = Self::reusing(t, frames, ranges, None);
    }

    /// A record of no tick, with room for a frame of every module slot, to refill
    /// ([`TickRecord::refill_keeping`]).
    pub fn empty() -> Self {
        Self {
            tick: 0,
            now_ns: None,
            frames: Vec::with_capacity(frames::MAX_MODULES),
            active: ActiveSetRecord::from(&frames::ActiveSetFrame::default()),
            command: CommandRecord::from(&frames::MotorCommand::default()),
            sensors: None,
            pose: None,
        }
    }

    /// [`TickRecord::refill`], but the frames and the ranges a tick has no use for are set aside
    /// in `spares` instead of freed, and taken back from there by a later tick that has: a
    /// writer whose spares hold the largest tick's vectors allocates nothing for any tick.
    pub fn refill_keeping(&mut self, t: &TickEntry, spares: &mut TickSpares) {
        let mut frames = std::mem::take(&mut self.frames);
        let needed = t.frames.iter().flatten().count();
        while frames.len() < needed {
            let Some(frame) = spares.frames.pop() else {
                break;
            };
            frames.push(frame);
        }
        let ranges = match self.sensors.take() {
            Some(sensors) => sensors.ranges_cm,
            None => std::mem::take(&mut spares.ranges),
        };
        *self = Self::reusing(t, frames, ranges, Some(spares));
    }

    /// The record of `t` in `frames` (refilled in place, the memory of each frame's vectors
    /// kept) and with the sensors' ranges in `ranges`.
    fn reusing(
        t: &TickEntry,
        mut frames: Vec<FrameRecord>,
        ranges: Vec<f64>,
        mut spares: Option<&mut TickSpares>,
    ) -> Self {
        let mut count = 0;
        for frame in t.frames.iter().flatten() {
            if let Some(slot) = frames.get_mut(count) {
                let pf = std::mem::take(&mut slot.pf);
                let tf = std::mem::take(&mut slot.tf);
                *slot = FrameRecord::reusing(frame, t.tick, pf, tf);
            } else {
                frames.push(FrameRecord::from_frame(frame, t.tick));
            }
            count += 1;
        }
        match spares.as_deref_mut() {
            Some(spares) => spares.frames.extend(frames.drain(count..)),
            None => frames.truncate(count),
        }
        let sensors = match &t.sensors {
            Some(sensors) => Some(SensorRecord::reusing(sensors, ranges)),
            None => {
                if let Some(spares) = spares {
                    spares.ranges = ranges;
                }
                None
            }
        };
        Self {
            tick: t.tick,
            now_ns: t.now_ns,
            frames,
            active: ActiveSetRecord::from(&t.active),
            command: CommandRecord::from(&t.command),
            sensors,
            pose: t.pose.as_ref().map(PoseRecord::from),
        }
    }
}

#[cfg(test)]
mod mirror_tests;
