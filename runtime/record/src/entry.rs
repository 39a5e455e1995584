//! The entries a running process hands to the [`super::Recorder`]: fixed-size `Copy` values
//! made of the frames themselves, so the real-time loop records a tick by copying, never by
//! allocating or encoding. The writer thread turns them into their serde form.

use composer::TickComposer;
use frames::{
    ActiveSetFrame, LandmarkId, MAX_MODULES, MAX_PATH, MissionEventKind, ModuleId, MotorCommand,
    PoseFrame, PotentialFrame, SensorFrame, Tick,
};
use serde::{Deserialize, Serialize};

/// A process of a run, as records name it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ProcessRole {
    /// The driver (the simulator or the hardware edge).
    Driver,
    /// The composer.
    Composer,
    /// The mission supervisor.
    Supervisor,
    /// A behaviour module, by slot.
    Module(u8),
    /// The recorder, which writes the record of a process run.
    Recorder,
    /// The Foxglove bridge, which serves a run to viewers.
    Foxglove,
    /// The bridge between hosts (Zenoh).
    Bridge,
    /// The ROS 2 bridge, which publishes a run over DDS.
    Ros2,
}

impl ProcessRole {
    /// `driver`, `composer`, `supervisor`, or the module's name (`avoid`, ..., `module<N>`).
    pub fn name(self) -> String {
        match self {
            Self::Driver => "driver".to_owned(),
            Self::Composer => "composer".to_owned(),
            Self::Supervisor => "supervisor".to_owned(),
            Self::Module(slot) => module_name(ModuleId(slot)),
            Self::Recorder => "recorder".to_owned(),
            Self::Foxglove => "foxglove".to_owned(),
            Self::Bridge => "bridge".to_owned(),
            Self::Ros2 => "ros2".to_owned(),
        }
    }
}

/// A module's name: the built-in ones by name, others as `module<slot>` (an id past the slots
/// too, with its number).
pub(super) fn module_name(module: ModuleId) -> String {
    match module.name() {
        "module" => format!("module{}", module.0),
        name => name.to_owned(),
    }
}

/// One composed tick, as the composer saw it: everything replay needs to compose it again.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickEntry {
    /// The tick composed.
    pub tick: Tick,
    /// The `now_ns` passed to `TickComposer::compose` (real time); `None` in lockstep.
    pub now_ns: Option<u64>,
    /// The latest frame the composer held per module slot when it composed (`None`: none yet).
    pub frames: [Option<PotentialFrame>; MAX_MODULES],
    /// The active set in force for this tick (`TickComposer::active_set` after composing).
    pub active: ActiveSetFrame,
    /// The command as published.
    pub command: MotorCommand,
    /// The sensor frame of the tick, where the recording process has it.
    pub sensors: Option<SensorFrame>,
    /// The true pose at the start of the tick, where the recording process has it.
    pub pose: Option<PoseFrame>,
}

impl TickEntry {
    /// The entry of the tick `composer` just composed into `command` (as published: with the
    /// process's generation and stamp). Copies frames only; allocation-free.
    pub fn from_composer(
        tick: Tick,
        now_ns: Option<u64>,
        composer: &TickComposer,
        command: &MotorCommand,
    ) -> Self {
        let mut frames = [None; MAX_MODULES];
        for (slot, frame) in frames.iter_mut().enumerate() {
            *frame = composer.latest(slot).copied();
        }
        Self {
            tick,
            now_ns,
            frames,
            active: *composer.active_set(),
            command: *command,
            sensors: None,
            pose: None,
        }
    }
}

/// A mission event as the mission handled it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EventEntry {
    /// The tick of the module frame that raised it.
    pub tick: Tick,
    /// The [`MissionEventKind`] code.
    pub kind: u8,
    /// The landmark concerned.
    pub landmark: LandmarkId,
    /// The mission state code before handling it.
    pub from_state: u8,
    /// The mission state code after.
    pub to_state: u8,
    /// The landmark path after handling it: `path_len` entries of `path`.
    pub path: [LandmarkId; MAX_PATH],
    /// Entries of `path` in use.
    pub path_len: u8,
}

impl EventEntry {
    /// The event's kind, if its code is known.
    pub fn kind(&self) -> Option<MissionEventKind> {
        MissionEventKind::from_code(self.kind)
    }

    /// The landmark path after the event.
    pub fn path(&self) -> &[LandmarkId] {
        &self.path[..usize::from(self.path_len).min(MAX_PATH)]
    }

    /// Sets the path after the event (cut at [`MAX_PATH`] landmarks).
    pub fn set_path(&mut self, path: &[LandmarkId]) {
        let n = path.len().min(MAX_PATH);
        self.path = [LandmarkId::NONE; MAX_PATH];
        self.path[..n].copy_from_slice(&path[..n]);
        self.path_len = n as u8;
    }
}

/// A process restart.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RestartEntry {
    /// The tick the run was at.
    pub tick: Tick,
    /// Which process. A restart of the composer makes replay start a fresh composer too.
    pub process: ProcessRole,
    /// Its new generation.
    pub generation: u32,
}

/// A deadline miss.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DeadlineMissEntry {
    /// The tick that woke late.
    pub tick: Tick,
    /// Which process.
    pub process: ProcessRole,
    /// How late, ns.
    pub lateness_ns: u64,
    /// Periods skipped.
    pub skipped_periods: u64,
}

/// Anything a process records, as it is queued: fixed size, `Copy`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[allow(
    clippy::large_enum_variant,
    reason = "queue slots are preallocated at the largest size: boxing would allocate per tick"
)]
pub enum Entry {
    /// A composed tick.
    Tick(TickEntry),
    /// A mission event and state change.
    Event(EventEntry),
    /// A restart.
    Restart(RestartEntry),
    /// A deadline miss.
    DeadlineMiss(DeadlineMissEntry),
}
