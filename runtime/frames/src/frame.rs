//! The frame types: fixed-size `#[repr(C)]` payloads for iceoryx2 shared memory.
//!
//! Enumerations are stored as plain integers (a foreign process could write any bit pattern, and
//! an invalid Rust enum value is undefined behaviour); typed accessors convert them.

use crate::grid::{DirectionGrid, MAX_DIRECTIONS};
use crate::layout::{CType, HasCType, HasLayout, StructLayout, c_struct};
use crate::time::{Tick, TickPeriod};
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;

/// How many module slots a run has: what a frame mask (`u32`, one bit per slot) and the gain
/// table hold. 32 is the mask's width; the cost of a slot is its frame in [`ComposedFrame`] and
/// in a record's queued tick (about 1.1 KiB each, used or not).
pub const MAX_MODULES: usize = 32;

/// Capacity of a landmark path carried in [`ModuleControlFrame`].
pub const MAX_PATH: usize = 32;

c_struct! {
    /// Header carried by every frame.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend)]
    pub struct FrameHeader {
        /// The tick this frame belongs to (for a module: the sensor tick it answers).
        pub tick: Tick,
        /// Frames sent by this writer generation so far, starting at 0.
        pub sequence: u64,
        /// Writer's CLOCK_MONOTONIC in ns when it sent the frame; in lockstep runs the tick's
        /// nominal time, so that records are reproducible.
        pub stamp_ns: u64,
        /// Writer generation: 0 for the first start, incremented by the supervisor on every
        /// restart.
        pub generation: u32,
        /// Reserved, zero.
        pub reserved: u32,
    }
}

impl FrameHeader {
    /// A header for `tick` with everything else zero.
    pub const fn at(tick: Tick) -> Self {
        Self {
            tick,
            sequence: 0,
            stamp_ns: 0,
            generation: 0,
            reserved: 0,
        }
    }
}

/// A behaviour module's slot number: its bit in masks, its index in gain tables.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, ZeroCopySend)]
pub struct ModuleId(pub u8);

impl ModuleId {
    /// Obstacle avoidance (paper 5.4.1); the top SA layer.
    pub const AVOID: Self = Self(0);
    /// Corridor traversal by compass heading (paper 5.4.2).
    pub const COMPASS: Self = Self(1);
    /// Landmark navigation over the graph map (paper 5.4.3); the bottom SA layer.
    pub const MAPNAVI: Self = Self(2);
    /// The three built-in modules, in SA layer order (highest priority first).
    pub const BUILT_IN: [Self; 3] = [Self::AVOID, Self::COMPASS, Self::MAPNAVI];

    /// This module's bit in a module mask; none (0) for an id past the slots.
    pub const fn bit(self) -> u32 {
        match 1_u32.checked_shl(self.0 as u32) {
            Some(bit) => bit,
            None => 0,
        }
    }

    /// Index into per-module tables.
    pub const fn index(self) -> usize {
        self.0 as usize
    }

    /// The built-in module's name, `module<N>` for another slot of a run, `module` for an id
    /// past [`MAX_MODULES`] (no slot).
    pub fn name(self) -> &'static str {
        const NAMES: [&str; MAX_MODULES] = [
            "avoid", "compass", "mapnavi", "module3", "module4", "module5", "module6", "module7",
            "module8", "module9", "module10", "module11", "module12", "module13", "module14",
            "module15", "module16", "module17", "module18", "module19", "module20", "module21",
            "module22", "module23", "module24", "module25", "module26", "module27", "module28",
            "module29", "module30", "module31",
        ];
        NAMES.get(self.index()).copied().unwrap_or("module")
    }
}

/// A set of modules as a bit mask over [`ModuleId`].
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, ZeroCopySend)]
pub struct ModuleMask(pub u32);

impl ModuleMask {
    /// No module.
    pub const EMPTY: Self = Self(0);

    /// The set of the given modules.
    pub fn of(modules: &[ModuleId]) -> Self {
        Self(modules.iter().fold(0, |mask, m| mask | m.bit()))
    }

    /// Whether `module` is in the set.
    pub const fn contains(self, module: ModuleId) -> bool {
        self.0 & module.bit() != 0
    }

    /// The set with `module` added.
    pub const fn with(self, module: ModuleId) -> Self {
        Self(self.0 | module.bit())
    }

    /// Members in ascending id order (which is SA layer order for the built-in modules). Steps
    /// over the set bits only: a walk costs the members, not the slots.
    pub fn iter(self) -> impl Iterator<Item = ModuleId> {
        let mut rest = self.0;
        std::iter::from_fn(move || {
            if rest == 0 {
                return None;
            }
            let slot = rest.trailing_zeros();
            rest &= rest - 1;
            Some(ModuleId(slot as u8))
        })
    }

    /// Number of members.
    pub const fn len(self) -> u32 {
        self.0.count_ones()
    }

    /// Whether the set is empty.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }
}

/// A landmark's ID. IDs 0-35 are named by one character, in base 36: `0`-`9`, then `A`-`Z`
/// (so 0-15 read as the hex digits older drawings used, and 16 is `G`); frames may carry up to
/// 0xFE, printed in hex.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, ZeroCopySend)]
pub struct LandmarkId(pub u8);

impl LandmarkId {
    /// "No landmark" in frames.
    pub const NONE: Self = Self(0xFF);

    /// How many IDs have a one-character name (`0`-`9`, `A`-`Z`).
    pub const NAMED: u8 = 36;

    /// The landmark named `name`: a digit or a capital letter (base 36). `None` for anything
    /// else, lowercase included.
    pub const fn from_name(name: char) -> Option<Self> {
        match name {
            '0'..='9' => Some(Self(name as u8 - b'0')),
            'A'..='Z' => Some(Self(name as u8 - b'A' + 10)),
            _ => None,
        }
    }

    /// Its one-character name; `None` from [`LandmarkId::NAMED`] up (and for
    /// [`LandmarkId::NONE`]).
    pub const fn name(self) -> Option<char> {
        match self.0 {
            0..=9 => Some((b'0' + self.0) as char),
            10..=35 => Some((b'A' + self.0 - 10) as char),
            _ => None,
        }
    }

    /// `Some(self)` unless this is [`LandmarkId::NONE`].
    pub const fn get(self) -> Option<Self> {
        if self.0 == Self::NONE.0 {
            None
        } else {
            Some(self)
        }
    }
}

impl Default for LandmarkId {
    fn default() -> Self {
        Self::NONE
    }
}

impl std::fmt::Display for LandmarkId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.name() {
            Some(name) => write!(f, "{name}"),
            None => write!(f, "{:X}", self.0),
        }
    }
}

/// The newtypes over one integer are stored as that integer.
macro_rules! newtype_c_types {
    ($($name:ident($inner:ty)),* $(,)?) => {
        $(impl HasCType for $name {
            fn c_type() -> CType {
                CType::Newtype(stringify!($name), Box::new(<$inner as HasCType>::c_type()))
            }
        })*
    };
}

newtype_c_types!(ModuleId(u8), ModuleMask(u32), LandmarkId(u8));

c_struct! {
    /// What the landmark sensor reports: the infrared ID received, from which of its receivers.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend)]
    pub struct LandmarkReading {
        /// The ID received, or [`LandmarkId::NONE`] when no landmark is observable.
        pub id: LandmarkId,
        /// Horizontal receiver 0..6 that heard it: receiver k faces k·60° clockwise from the front,
        /// and covers ±30° around that. [`LandmarkReading::SECTOR_ABOVE`] when only the upward
        /// receiver hears it (the robot is in the near zone, under the landmark).
        pub sector: u8,
        /// 1 when the robot is inside the landmark's near zone.
        pub near: u8,
        /// Reserved, zero.
        pub reserved: [u8; 5],
    }
}

impl LandmarkReading {
    /// Number of horizontal receivers.
    pub const HORIZONTAL_SECTORS: u8 = 6;
    /// The sector value of the upward receiver.
    pub const SECTOR_ABOVE: u8 = 6;

    /// Nothing received.
    pub const NOTHING: Self = Self {
        id: LandmarkId::NONE,
        sector: 0,
        near: 0,
        reserved: [0; 5],
    };

    /// The landmark heard, if any.
    pub const fn landmark(&self) -> Option<LandmarkId> {
        self.id.get()
    }

    /// Whether the robot is in the heard landmark's near zone.
    pub const fn is_near(&self) -> bool {
        self.near != 0 && self.id.get().is_some()
    }

    /// Centre bearing of the horizontal receiver that heard the landmark, relative to the front,
    /// clockwise-positive, in [-π, π); `None` when nothing is heard or it is heard from above.
    pub fn bearing_rad(&self) -> Option<f64> {
        if self.id.get().is_none() || self.sector >= Self::HORIZONTAL_SECTORS {
            return None;
        }
        Some(crate::grid::wrap_angle(
            self.sector as f64 * std::f64::consts::PI / 3.0,
        ))
    }
}

c_struct! {
    #[type_name("pfnav.SensorFrame.v2")]
    /// The robot's sensors at one tick, published by the driver (the simulator or real hardware).
    /// There is no odometry: the robot never knows its position. It knows how its own motors moved
    /// over the last step (as a motor controller does), which lets a module carry what it saw a
    /// moment ago along with it.
    #[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
    pub struct SensorFrame {
        /// Tick, sequence, generation, stamp.
        pub header: FrameHeader,
        /// Number N of PSDs (= grid directions) in use.
        pub direction_count: u32,
        /// The run's tick period, µs: how long the step that led to this reading lasted, the
        /// modules' dead-reckoning step. 0 (a writer that predates it) reads as 50 ms.
        pub tick_us: u32,
        /// PSD range in cm toward θ_i; the sensor's maximum range when nothing is in reach.
        pub ranges_cm: [f64; MAX_DIRECTIONS],
        /// Electronic compass: heading of the robot's front, clockwise from north, in [-π, π).
        pub compass_rad: f64,
        /// The landmark sensor.
        pub landmark: LandmarkReading,
        /// Forward speed the motors drove at over the step that led to this reading, cm/s (0 before
        /// the first step). Wheel slip is not in it: it is what the motors were told after their
        /// limits, not the true motion.
        pub motor_v_cm_s: f64,
        /// Turn rate of the motors over that step, rad/s, clockwise-positive.
        pub motor_omega_rad_s: f64,
    }
}

impl SensorFrame {
    /// A frame for `grid` with every range at `max_range_cm`, heading 0, no landmark.
    pub fn empty(grid: DirectionGrid, max_range_cm: f64) -> Self {
        Self {
            header: FrameHeader::default(),
            direction_count: grid.len() as u32,
            tick_us: TickPeriod::DEFAULT.us(),
            ranges_cm: [max_range_cm; MAX_DIRECTIONS],
            compass_rad: 0.0,
            landmark: LandmarkReading::NOTHING,
            motor_v_cm_s: 0.0,
            motor_omega_rad_s: 0.0,
        }
    }

    /// The tick period the frame was sampled at ([`Self::tick_us`]).
    pub fn tick_period(&self) -> TickPeriod {
        TickPeriod::from_frame_us(self.tick_us)
    }

    /// The ranges in use, in grid order.
    pub fn ranges(&self) -> &[f64] {
        &self.ranges_cm[..self.count()]
    }

    /// The ranges in use, mutable.
    pub fn ranges_mut(&mut self) -> &mut [f64] {
        let n = self.count();
        &mut self.ranges_cm[..n]
    }

    /// The grid these ranges are on. A frame from a foreign writer with a bad count falls back to
    /// the paper's grid rather than indexing out of bounds.
    pub fn grid(&self) -> DirectionGrid {
        DirectionGrid::new(self.direction_count as usize).unwrap_or_default()
    }

    fn count(&self) -> usize {
        (self.direction_count as usize).min(MAX_DIRECTIONS)
    }
}

crate::code_enum! {
    /// Events MapNavi raises for the mission supervisor (paper Fig. 7 and Fig. 9); code 0 is no
    /// event.
    pub enum MissionEventKind {
        /// Reached a landmark (or finished a recovery re-plan there): rotate toward the next arc.
        Arrival = 1,
        /// Facing the next arc: start travelling to the next landmark.
        Next = 2,
        /// Entered the next landmark's observable area.
        Found = 3,
        /// Lost the landmark for too long while approaching it.
        Lost = 4,
        /// Reached the final landmark.
        Goal = 5,
    }
}

impl MissionEventKind {
    /// Upper-case name as in the paper.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Arrival => "ARRIVAL",
            Self::Next => "NEXT",
            Self::Found => "FOUND",
            Self::Lost => "LOST",
            Self::Goal => "GOAL",
        }
    }
}

c_struct! {
    #[type_name("pfnav.PotentialFrame.v1")]
    /// A module's answer to one sensor tick: its potential function (PF) and transform function
    /// (TF) over the direction grid, its state and an optional mission event.
    #[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
    pub struct PotentialFrame {
        /// `tick` is the sensor tick answered.
        pub header: FrameHeader,
        /// Which module wrote this.
        pub module: ModuleId,
        /// The module's own state code (see each module's `State` enum).
        pub state: u8,
        /// A [`MissionEventKind`] code, or 0.
        pub event: u8,
        /// The landmark the event is about, or [`LandmarkId::NONE`].
        pub event_landmark: LandmarkId,
        /// 1 when this module claims control under the subsumption architecture (SA): the highest
        /// active layer that claims decides alone. Ignored by PF and PMF.
        pub claims_control: u8,
        /// Reserved, zero.
        pub reserved: [u8; 3],
        /// Number N of grid directions in use.
        pub direction_count: u32,
        /// f(θ_i) in [-1, 1]: positive is priority (activation), ≤ 0 restraint with ratio 1 - |f|.
        pub pf: [f64; MAX_DIRECTIONS],
        /// g(θ_i) ≥ 0: the module's transform function, the free distance it deems safe toward θ_i,
        /// in cm. The composer takes the minimum over modules (G*) and drives at v = K_v · G*(θ).
        pub tf: [f64; MAX_DIRECTIONS],
    }
}

impl PotentialFrame {
    /// All-zero PF (no opinion), all-zero TF, no event, for `module` on `grid`.
    pub fn empty(module: ModuleId, grid: DirectionGrid) -> Self {
        Self {
            header: FrameHeader::default(),
            module,
            state: 0,
            event: 0,
            event_landmark: LandmarkId::NONE,
            claims_control: 0,
            reserved: [0; 3],
            direction_count: grid.len() as u32,
            pf: [0.0; MAX_DIRECTIONS],
            tf: [0.0; MAX_DIRECTIONS],
        }
    }

    /// f(θ_i) in grid order.
    pub fn pf(&self) -> &[f64] {
        &self.pf[..self.count()]
    }

    /// f(θ_i), mutable.
    pub fn pf_mut(&mut self) -> &mut [f64] {
        let n = self.count();
        &mut self.pf[..n]
    }

    /// g(θ_i) in grid order.
    pub fn tf(&self) -> &[f64] {
        &self.tf[..self.count()]
    }

    /// g(θ_i), mutable.
    pub fn tf_mut(&mut self) -> &mut [f64] {
        let n = self.count();
        &mut self.tf[..n]
    }

    /// The event raised with this frame, if any.
    pub fn event(&self) -> Option<MissionEventKind> {
        MissionEventKind::from_code(self.event)
    }

    /// Raises `kind` about `landmark` with this frame.
    pub fn set_event(&mut self, kind: MissionEventKind, landmark: LandmarkId) {
        self.event = kind.code();
        self.event_landmark = landmark;
    }

    /// Whether the module claims control under SA.
    pub fn claims(&self) -> bool {
        self.claims_control != 0
    }

    fn count(&self) -> usize {
        (self.direction_count as usize).min(MAX_DIRECTIONS)
    }
}

c_struct! {
    #[type_name("pfnav.MotorCommand.v1")]
    /// The composer's decision for one tick, sent to the driver.
    #[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
    pub struct MotorCommand {
        /// `tick` is the tick composed.
        pub header: FrameHeader,
        /// Forward speed in cm/s, v = K_v φ clamped to the robot's limits.
        pub v_cm_s: f64,
        /// Turning rate in rad/s, clockwise-positive, ω = K_ω θ clamped.
        pub omega_rad_s: f64,
        /// Chosen direction θ in radians relative to the front.
        pub theta_rad: f64,
        /// φ: the composed transform G* at θ, in the TF's unit (cm).
        pub phi: f64,
        /// Modules whose frames were composed this tick.
        pub composed: ModuleMask,
        /// Active modules whose frame was missing or too old this tick.
        pub stale: ModuleMask,
        /// Epoch of the active set used.
        pub active_epoch: u64,
        /// 1 when some direction was admissible (F* > 0 somewhere); 0 means "stop and rotate".
        pub admissible: u8,
        /// 1 when the composer forbade forward motion because a fail-safe module (Avoid) was stale.
        pub fail_safe: u8,
        /// Reserved, zero.
        pub reserved: [u8; 6],
    }
}

c_struct! {
    #[type_name("pfnav.ActiveSetFrame.v2")]
    /// Which modules the composer takes, from which tick: published by the supervisor. In real
    /// time its `header.stamp_ns` is the run's tick 0 (CLOCK_MONOTONIC), which the driver and the
    /// composer put their tick grids on; 0 in lockstep.
    #[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
    pub struct ActiveSetFrame {
        /// `tick` is when the supervisor decided.
        pub header: FrameHeader,
        /// Modules to compose.
        pub modules: ModuleMask,
        /// The mission state that chose this set (the mission crate's state code).
        pub mission_state: u8,
        /// 1 when the run has ended (goal reached or stopped): the composer commands a stop.
        pub finished: u8,
        /// Reserved, zero.
        pub reserved: [u8; 2],
        /// Per-module activation gain (1.0 = as the paper).
        pub gains: [f64; MAX_MODULES],
        /// The first tick this set holds for.
        pub effective_tick: Tick,
        /// Incremented on every change; the composer reports the epoch it used.
        pub epoch: u64,
        /// How many mission events the supervisor had handled when it published this set; lockstep
        /// uses it to know the supervisor has answered an event before composing the next tick.
        pub events_handled: u64,
    }
}

c_struct! {
    #[type_name("pfnav.ModuleControlFrame.v1")]
    /// What the supervisor tells the modules: the goal of the current leg of the mission.
    #[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
    pub struct ModuleControlFrame {
        /// `tick` is when the supervisor decided.
        pub header: FrameHeader,
        /// Incremented on every change.
        pub epoch: u64,
        /// Compass bearing (clockwise from north, radians) of the current arc on the map: Compass's
        /// desired direction, and MapNavi's direction to turn to in Arrival.
        pub desired_heading_rad: f64,
        /// The landmark the robot is heading for.
        pub next_landmark: LandmarkId,
        /// 1 when `next_landmark` is the final one.
        pub next_is_goal: u8,
        /// 1 asks modules to drop their state and start over.
        pub reset: u8,
        /// The mission state code.
        pub mission_state: u8,
        /// Number of valid entries in `path`.
        pub path_len: u8,
        /// Index in `path` of `next_landmark`.
        pub path_index: u8,
        /// Reserved, zero.
        pub reserved: [u8; 2],
        /// The planned landmark path, start first; lets a restarted module resume.
        pub path: [LandmarkId; MAX_PATH],
    }
}

impl Default for ModuleControlFrame {
    fn default() -> Self {
        Self {
            header: FrameHeader::default(),
            epoch: 0,
            desired_heading_rad: 0.0,
            next_landmark: LandmarkId::NONE,
            next_is_goal: 0,
            reset: 0,
            mission_state: 0,
            path_len: 0,
            path_index: 0,
            reserved: [0; 2],
            path: [LandmarkId::NONE; MAX_PATH],
        }
    }
}

impl ModuleControlFrame {
    /// The planned path in use.
    pub fn path(&self) -> &[LandmarkId] {
        &self.path[..(self.path_len as usize).min(MAX_PATH)]
    }
}

c_struct! {
    #[type_name("pfnav.MissionEventFrame.v1")]
    /// A mission event as the supervisor handled it, for observers and records.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend)]
    pub struct MissionEventFrame {
        /// `tick` is the tick of the module frame that raised the event.
        pub header: FrameHeader,
        /// The [`MissionEventKind`] code.
        pub kind: u8,
        /// The landmark concerned.
        pub landmark: LandmarkId,
        /// The mission state entered.
        pub new_state: u8,
        /// Reserved, zero.
        pub reserved: [u8; 5],
    }
}

c_struct! {
    #[type_name("pfnav.PoseFrame.v2")]
    /// The simulator's ground truth, for records and viewers only: no module reads it.
    #[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
    pub struct PoseFrame {
        /// `tick` is the tick at whose start this pose held.
        pub header: FrameHeader,
        /// World position in cm (x east, y north).
        pub x_cm: f64,
        /// World position in cm (x east, y north).
        pub y_cm: f64,
        /// True heading, clockwise from north, radians.
        pub heading_rad: f64,
        /// Collisions so far.
        pub collisions: u64,
        /// True distance travelled so far, cm.
        pub path_length_cm: f64,
        /// Smallest distance from the robot's boundary to a wall so far, cm.
        pub min_clearance_cm: f64,
        /// Running hash of the poses of ticks 0..=tick (see [`crate::TrajectoryHash`]).
        pub trajectory_hash: u64,
        /// Entries into corridors off the current leg so far.
        pub wrong_corridor_entries: u32,
        /// Commands so far that asked for forward motion while Avoid's frame was missing or stale,
        /// as the driver judged them independently of the composer.
        pub unsafe_commands: u32,
        /// The longest stretch so far of ticks without motion (under 1 cm and 1°): a deadlock.
        pub longest_stall_ticks: u64,
    }
}

c_struct! {
    #[type_name("pfnav.NodeStatusFrame.v3")]
    /// What a process of the run is doing; each process publishes its status on start, when ready,
    /// at least every 100 ms while it lives (the supervisor's watchdog takes a long silence for a
    /// hung or stopped process), and when it ends.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend)]
    pub struct NodeStatusFrame {
        /// `tick` is the last tick the process worked on.
        pub header: FrameHeader,
        /// The process's role code (the mission crate's launch roles).
        pub role: u8,
        /// A [`NodeState`] code.
        pub state: u8,
        /// For module processes: the module's slot; otherwise 0xFF.
        pub module: u8,
        /// 1 for a module's hot standby (it steps in shadow and publishes no frame), else 0.
        pub standby: u8,
        /// The process id.
        pub pid: u32,
        /// Ticks worked so far.
        pub ticks: u64,
        /// Deadline misses so far (composer and driver in real time).
        pub deadline_misses: u64,
        /// Periods skipped after overruns so far.
        pub skipped_periods: u64,
        /// Worst wake-up lateness against the tick grid so far, ns.
        pub max_lateness_ns: u64,
        /// Faults so far (lockstep timeouts, refused frames).
        pub faults: u64,
        /// Composer: ticks so far on which it forbade forward motion because a fail-safe module
        /// (Avoid) was stale; 0 for the other roles.
        pub fail_safe_ticks: u64,
        /// Ticks whose loop iteration was counted in `loop_allocations`: every tick after the
        /// first (whose connections and lazily built state are the start's, not the loop's).
        pub loop_ticks: u64,
        /// Heap allocations the process made over those `loop_ticks` loop iterations (from the end
        /// of its first tick to the end of its last: waits, reads, work, publishes, status
        /// reports).
        pub loop_allocations: u64,
        /// 1 when the process counts its allocations (the `pfnav` binaries' counting global
        /// allocator), so that `loop_allocations` means something; 0 otherwise.
        pub allocations_counted: u8,
        /// Reserved, zero.
        pub reserved: [u8; 7],
    }
}

crate::code_enum! {
    /// The state a process reports in its [`NodeStatusFrame`].
    pub enum NodeState {
        /// Opening its ports.
        Starting = 0,
        /// Ports open, initial inputs received: ready to work.
        Ready = 1,
        /// Working.
        Running = 2,
        /// Ending normally.
        Exiting = 3,
        /// Ending on an error.
        Failed = 4,
    }
}

impl NodeState {
    /// Its name in logs, `pfnav ps` and JSON.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Starting => "starting",
            Self::Ready => "ready",
            Self::Running => "running",
            Self::Exiting => "exiting",
            Self::Failed => "failed",
        }
    }

    /// The name of the state a frame's code stands for, `unknown` for no state.
    pub const fn name_of(code: u8) -> &'static str {
        match Self::from_code(code) {
            Some(state) => state.name(),
            None => "unknown",
        }
    }
}

/// Longest launch name of a process, in bytes (a [`RestartRequestFrame`] carries it).
pub const PROCESS_NAME_LEN: usize = 32;

/// Room for the names of a run's processes in a [`RestartReplyFrame`], in bytes.
pub const PROCESS_NAMES_LEN: usize = 256;

/// Copies `text` into `out`, NUL-padded, cut at `out`'s length (on a character boundary).
fn write_text(out: &mut [u8], text: &str) {
    out.fill(0);
    let mut end = text.len().min(out.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    out[..end].copy_from_slice(&text.as_bytes()[..end]);
}

/// The text of a NUL-padded field (up to its first NUL; invalid UTF-8 is replaced).
fn read_text(field: &[u8]) -> String {
    let end = field.iter().position(|&b| b == 0).unwrap_or(field.len());
    String::from_utf8_lossy(&field[..end]).into_owned()
}

crate::code_enum! {
    /// What a [`RestartRequestFrame`] asks of the supervisor.
    pub enum RequestAction {
        /// Restart the named process (`pfnav restart`).
        Restart = 0,
        /// End the run as on Ctrl-C (`pfnav stop`); the name is not used.
        Stop = 1,
    }
}

c_struct! {
    #[type_name("pfnav.RestartRequestFrame.v2")]
    /// A request to a run's supervisor (`pfnav restart`, `pfnav stop`): restart one of its
    /// processes, or end the run. Only the supervisor ends and starts processes, and only its own
    /// children.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend)]
    pub struct RestartRequestFrame {
        /// Stamp of the request.
        pub header: FrameHeader,
        /// Chosen by the requester; the reply carries it back.
        pub request_id: u64,
        /// A [`RequestAction`] code.
        pub action: u8,
        /// Reserved, zero.
        pub reserved: [u8; 7],
        /// The process's launch name, UTF-8, NUL-padded.
        pub name: [u8; PROCESS_NAME_LEN],
    }
}

impl RestartRequestFrame {
    /// A request to restart process `name` (cut at [`PROCESS_NAME_LEN`] bytes).
    pub fn new(request_id: u64, name: &str) -> Self {
        let mut frame = Self {
            request_id,
            ..Self::default()
        };
        write_text(&mut frame.name, name);
        frame
    }

    /// A request to end the run.
    pub fn stop(request_id: u64) -> Self {
        Self {
            request_id,
            action: RequestAction::Stop.code(),
            ..Self::default()
        }
    }

    /// The action asked, if its code is known.
    pub fn action(&self) -> Option<RequestAction> {
        RequestAction::from_code(self.action)
    }

    /// The process's launch name.
    pub fn name(&self) -> String {
        read_text(&self.name)
    }
}

crate::code_enum! {
    /// What the supervisor did with a [`RestartRequestFrame`].
    pub enum RestartOutcome {
        /// It killed the process and started its next generation.
        Restarted = 1,
        /// The run has no process of that name.
        UnknownProcess = 2,
        /// The process may not be restarted (its restart policy is `never`: the driver).
        NotRestartable = 3,
        /// The process is restarting already.
        Busy = 4,
        /// The run is ending, as asked by a stop request.
        Stopping = 5,
    }
}

c_struct! {
    #[type_name("pfnav.RestartReplyFrame.v2")]
    /// The supervisor's answer to a [`RestartRequestFrame`].
    #[derive(Clone, Copy, Debug, PartialEq, Eq, ZeroCopySend)]
    pub struct RestartReplyFrame {
        /// Stamp of the reply.
        pub header: FrameHeader,
        /// The request's id.
        pub request_id: u64,
        /// A [`RestartOutcome`] code.
        pub outcome: u8,
        /// Reserved, zero.
        pub reserved: [u8; 3],
        /// The pid of the generation ended (0 if none).
        pub old_pid: u32,
        /// The pid of the generation started (0 if none).
        pub new_pid: u32,
        /// The generation started.
        pub generation: u32,
        /// The run's process names, comma-separated, NUL-padded (for an unknown name's message).
        pub names: [u8; PROCESS_NAMES_LEN],
    }
}

impl Default for RestartReplyFrame {
    fn default() -> Self {
        Self {
            header: FrameHeader::default(),
            request_id: 0,
            outcome: 0,
            reserved: [0; 3],
            old_pid: 0,
            new_pid: 0,
            generation: 0,
            names: [0; PROCESS_NAMES_LEN],
        }
    }
}

impl RestartReplyFrame {
    /// Sets the run's process names (cut at [`PROCESS_NAMES_LEN`] bytes).
    pub fn set_names(&mut self, names: &[&str]) {
        write_text(&mut self.names, &names.join(","));
    }

    /// The run's process names.
    pub fn names(&self) -> Vec<String> {
        read_text(&self.names)
            .split(',')
            .filter(|n| !n.is_empty())
            .map(str::to_owned)
            .collect()
    }

    /// The outcome, if the code is known.
    pub fn outcome(&self) -> Option<RestartOutcome> {
        RestartOutcome::from_code(self.outcome)
    }
}

c_struct! {
    #[type_name("pfnav.ComposedFrame.v2")]
    /// What the composer composed at one tick, published after the command for observers (the
    /// recorder, the Foxglove bridge): every module frame it held, the active set in force, the
    /// command, F* and G*, and how late it woke. Replay composes the tick again from exactly these
    /// frames and this set. Larger than the other frames (about 10 KiB); the composer fills one it
    /// keeps, so publishing it allocates nothing of ours.
    #[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
    pub struct ComposedFrame {
        /// `tick` is the tick composed; generation and stamp are the composer's.
        pub header: FrameHeader,
        /// The `now_ns` the composer composed with (real time), valid when `has_now` is 1.
        pub now_ns: u64,
        /// 1 in real time (`now_ns` is valid), 0 in lockstep.
        pub has_now: u8,
        /// 1 when `speed_cap` holds G* (some module gave a TF).
        pub has_speed_cap: u8,
        /// Reserved, zero.
        pub reserved: [u8; 2],
        /// The slots of `frames` that hold a frame (the composer held one for that module).
        pub present: ModuleMask,
        /// Real time: how late the composer woke for this tick, ns (0 in lockstep).
        pub lateness_ns: u64,
        /// Real time: periods it skipped to catch up before this tick.
        pub skipped_periods: u64,
        /// The active set in force for this tick.
        pub active: ActiveSetFrame,
        /// The command as published.
        pub command: MotorCommand,
        /// F*(θ_i), the directions in use.
        pub composed: [f64; MAX_DIRECTIONS],
        /// G*(θ_i), cm, when `has_speed_cap` is 1.
        pub speed_cap: [f64; MAX_DIRECTIONS],
        /// The latest frame the composer held per module slot, where `present` says so.
        pub frames: [PotentialFrame; MAX_MODULES],
    }
}

impl ComposedFrame {
    /// A frame with no module frame, on `grid`.
    pub fn empty(grid: DirectionGrid) -> Self {
        Self {
            header: FrameHeader::default(),
            now_ns: 0,
            has_now: 0,
            has_speed_cap: 0,
            reserved: [0; 2],
            present: ModuleMask::EMPTY,
            lateness_ns: 0,
            skipped_periods: 0,
            active: ActiveSetFrame::default(),
            command: MotorCommand::default(),
            composed: [0.0; MAX_DIRECTIONS],
            speed_cap: [0.0; MAX_DIRECTIONS],
            frames: [PotentialFrame::empty(ModuleId::AVOID, grid); MAX_MODULES],
        }
    }

    /// The `now_ns` composed with, `None` in lockstep.
    pub fn now(&self) -> Option<u64> {
        (self.has_now != 0).then_some(self.now_ns)
    }

    /// The frame held for `slot`, if any.
    pub fn frame(&self, slot: usize) -> Option<&PotentialFrame> {
        let module = ModuleId(u8::try_from(slot).ok()?);
        (slot < MAX_MODULES && self.present.contains(module)).then(|| &self.frames[slot])
    }

    /// The directions in use (the command's grid: the active frames' count).
    fn count(&self) -> usize {
        (0..MAX_MODULES)
            .find_map(|slot| self.frame(slot))
            .map_or(0, |f| (f.direction_count as usize).min(MAX_DIRECTIONS))
    }

    /// F* over the directions in use.
    pub fn composed(&self) -> &[f64] {
        &self.composed[..self.count()]
    }

    /// G* over the directions in use, if some module gave a TF.
    pub fn speed_cap(&self) -> Option<&[f64]> {
        (self.has_speed_cap != 0).then(|| &self.speed_cap[..self.count()])
    }
}

crate::code_enum! {
    /// What a [`RunNoticeFrame`] tells.
    pub enum NoticeKind {
        /// The supervisor handled a mission event (from and to states, the path after).
        Event = 1,
        /// The supervisor started a new generation of a process.
        Restart = 2,
        /// The run has ended (goal, steps, collisions, hash).
        End = 3,
    }
}

c_struct! {
    #[type_name("pfnav.RunNoticeFrame.v1")]
    /// What the supervisor did, for observers (the recorder, the Foxglove bridge): events handled,
    /// restarts, the end of the run. `header.sequence` numbers the notices of a run.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, ZeroCopySend)]
    pub struct RunNoticeFrame {
        /// `tick`: the event's tick, the run's tick at a restart, the last tick at the end.
        pub header: FrameHeader,
        /// A [`NoticeKind`] code.
        pub kind: u8,
        /// Event: the [`MissionEventKind`] code.
        pub event: u8,
        /// Event: the landmark.
        pub landmark: LandmarkId,
        /// Event: the mission state code before.
        pub from_state: u8,
        /// Event: the mission state code after.
        pub to_state: u8,
        /// Event: entries of `path` in use.
        pub path_len: u8,
        /// Restart: the process's role code (the launch roles); End: 1 when the goal was reached.
        pub role: u8,
        /// Restart: the module slot of a module process, else 0xFF.
        pub module: u8,
        /// Restart: the new generation.
        pub generation: u32,
        /// Reserved, zero.
        pub reserved: u32,
        /// Event: the landmark path after it.
        pub path: [LandmarkId; MAX_PATH],
        /// End: steps run.
        pub steps: u64,
        /// End: collisions.
        pub collisions: u64,
        /// End: the trajectory hash.
        pub trajectory_hash: u64,
        /// Restart: the process's launch name, UTF-8, NUL-padded.
        pub name: [u8; PROCESS_NAME_LEN],
    }
}

impl Default for RunNoticeFrame {
    fn default() -> Self {
        Self {
            header: FrameHeader::default(),
            kind: 0,
            event: 0,
            landmark: LandmarkId::NONE,
            from_state: 0,
            to_state: 0,
            path_len: 0,
            role: 0,
            module: 0xFF,
            generation: 0,
            reserved: 0,
            path: [LandmarkId::NONE; MAX_PATH],
            steps: 0,
            collisions: 0,
            trajectory_hash: 0,
            name: [0; PROCESS_NAME_LEN],
        }
    }
}

impl RunNoticeFrame {
    /// The notice's kind, if its code is known.
    pub fn kind(&self) -> Option<NoticeKind> {
        NoticeKind::from_code(self.kind)
    }

    /// The path in use.
    pub fn path(&self) -> &[LandmarkId] {
        &self.path[..(self.path_len as usize).min(MAX_PATH)]
    }

    /// Sets the path (cut at [`MAX_PATH`] landmarks).
    pub fn set_path(&mut self, path: &[LandmarkId]) {
        let n = path.len().min(MAX_PATH);
        self.path = [LandmarkId::NONE; MAX_PATH];
        self.path[..n].copy_from_slice(&path[..n]);
        self.path_len = n as u8;
    }

    /// Sets the process name (cut at [`PROCESS_NAME_LEN`] bytes).
    pub fn set_name(&mut self, name: &str) {
        write_text(&mut self.name, name);
    }

    /// The process name.
    pub fn name(&self) -> String {
        read_text(&self.name)
    }
}

c_struct! {
    #[type_name("pfnav.RecordProgressFrame.v1")]
    /// The recorder's progress: `header.tick` is the newest tick written to the record, `written`
    /// how many tick entries this generation wrote. A lockstep driver waits for it so that the run
    /// never gets further ahead of the record than the recorder's buffer holds.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend)]
    pub struct RecordProgressFrame {
        /// `tick`: the newest tick written.
        pub header: FrameHeader,
        /// Tick entries written by this recorder generation (0: none yet).
        pub written: u64,
    }
}

/// Every struct declared with its layout (`c_struct!`), in declaration order, a struct before
/// the structs that hold it: the header and the landmark reading, then every frame (those with
/// a type name).
pub fn layouts() -> Vec<StructLayout> {
    vec![
        FrameHeader::layout(),
        LandmarkReading::layout(),
        SensorFrame::layout(),
        PotentialFrame::layout(),
        MotorCommand::layout(),
        ActiveSetFrame::layout(),
        ModuleControlFrame::layout(),
        MissionEventFrame::layout(),
        PoseFrame::layout(),
        NodeStatusFrame::layout(),
        RestartRequestFrame::layout(),
        RestartReplyFrame::layout(),
        ComposedFrame::layout(),
        RunNoticeFrame::layout(),
        RecordProgressFrame::layout(),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn restart_frames_carry_names_and_outcomes_through_their_fixed_fields() {
        let request = RestartRequestFrame::new(7, "avoid");
        assert_eq!(
            (request.request_id, request.name()),
            (7, "avoid".to_owned())
        );
        let long = "x".repeat(PROCESS_NAME_LEN + 5);
        assert_eq!(
            RestartRequestFrame::new(1, &long).name().len(),
            PROCESS_NAME_LEN
        );
        assert_eq!(request.action(), Some(RequestAction::Restart));
        let stop = RestartRequestFrame::stop(9);
        assert_eq!(
            (stop.request_id, stop.action()),
            (9, Some(RequestAction::Stop))
        );
        let mut reply = RestartReplyFrame::default();
        reply.set_names(&["driver", "avoid", "composer"]);
        assert_eq!(reply.names(), ["driver", "avoid", "composer"]);
        for outcome in [
            RestartOutcome::Restarted,
            RestartOutcome::UnknownProcess,
            RestartOutcome::NotRestartable,
            RestartOutcome::Busy,
            RestartOutcome::Stopping,
        ] {
            reply.outcome = outcome.code();
            assert_eq!(reply.outcome(), Some(outcome));
        }
        reply.outcome = 0;
        assert_eq!(reply.outcome(), None);
    }

    fn type_name_of<T: ZeroCopySend>() -> &'static str {
        // SAFETY: type_name only returns the static name the derive attached.
        unsafe { <T as ZeroCopySend>::type_name() }
    }

    #[test]
    fn every_slot_has_a_name_of_its_own_and_an_id_past_the_slots_has_none() {
        let names: Vec<&str> = (0..MAX_MODULES as u8).map(|i| ModuleId(i).name()).collect();
        assert_eq!(&names[..4], ["avoid", "compass", "mapnavi", "module3"]);
        assert_eq!(names[MAX_MODULES - 1], format!("module{}", MAX_MODULES - 1));
        let distinct: std::collections::BTreeSet<&str> = names.iter().copied().collect();
        assert_eq!(distinct.len(), MAX_MODULES);
        assert_eq!(ModuleId(MAX_MODULES as u8).name(), "module");
        assert_eq!(ModuleId(255).name(), "module");
    }

    #[test]
    fn every_frame_has_a_versioned_type_name() {
        let layouts = layouts();
        let frames: Vec<&StructLayout> = layouts.iter().filter(|l| l.type_name.is_some()).collect();
        let names: std::collections::BTreeSet<&str> =
            frames.iter().filter_map(|f| f.type_name).collect();
        assert_eq!(names.len(), frames.len(), "two frames share a type name");
        assert_eq!(type_name_of::<SensorFrame>(), "pfnav.SensorFrame.v2");
        for frame in frames {
            let name = frame.type_name.unwrap();
            assert!(
                name.starts_with(&format!("pfnav.{}.v", frame.name)),
                "{name}"
            );
            let version = name.rsplit_once(".v").unwrap().1;
            assert!(version.parse::<u32>().is_ok(), "{name} has no version");
        }
    }

    #[test]
    fn event_codes_round_trip_and_zero_means_none() {
        for kind in MissionEventKind::ALL {
            assert_eq!(MissionEventKind::from_code(kind.code()), Some(kind));
        }
        assert_eq!(MissionEventKind::from_code(0), None);
        assert_eq!(MissionEventKind::from_code(200), None);
    }

    #[test]
    fn module_mask_iterates_in_layer_order() {
        let mask = ModuleMask::of(&[ModuleId::MAPNAVI, ModuleId::AVOID]);
        assert_eq!(
            mask.iter().collect::<Vec<_>>(),
            [ModuleId::AVOID, ModuleId::MAPNAVI]
        );
        assert!(!mask.contains(ModuleId::COMPASS));
        assert_eq!(mask.len(), 2);
    }

    #[test]
    fn landmark_names_are_base_36_and_the_old_hex_digits_print_as_before() {
        for value in 0..LandmarkId::NAMED {
            let id = LandmarkId(value);
            let name = id.name().unwrap();
            assert_eq!(LandmarkId::from_name(name), Some(id));
            assert_eq!(id.to_string(), name.to_string());
        }
        assert_eq!(LandmarkId(0xA).to_string(), "A");
        assert_eq!(LandmarkId(0xF).to_string(), "F");
        assert_eq!(LandmarkId(16).to_string(), "G");
        assert_eq!(LandmarkId(35).to_string(), "Z");
        assert_eq!(LandmarkId(36).to_string(), "24");
        assert_eq!(LandmarkId::NONE.to_string(), "FF");
        assert_eq!(LandmarkId::NONE.name(), None);
        assert_eq!(LandmarkId::from_name('g'), None);
        assert_eq!(LandmarkId::from_name('-'), None);
    }

    #[test]
    fn landmark_sectors_face_clockwise_from_the_front() {
        let mut reading = LandmarkReading {
            id: LandmarkId(3),
            ..LandmarkReading::NOTHING
        };
        reading.sector = 1;
        assert!((reading.bearing_rad().unwrap() - std::f64::consts::FRAC_PI_3).abs() < 1e-12);
        reading.sector = 5;
        assert!((reading.bearing_rad().unwrap() + std::f64::consts::FRAC_PI_3).abs() < 1e-12);
        reading.sector = LandmarkReading::SECTOR_ABOVE;
        assert_eq!(reading.bearing_rad(), None);
    }

    #[test]
    fn a_foreign_direction_count_never_indexes_out_of_bounds() {
        let mut frame = PotentialFrame::empty(ModuleId::AVOID, DirectionGrid::paper());
        frame.direction_count = 1000;
        assert_eq!(frame.pf().len(), MAX_DIRECTIONS);
    }
}
