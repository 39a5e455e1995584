//! Recording an in-process run: before and after each `Engine::step`, copy what the engine's
//! composer read and decided into the recorder, with the sensors, the true pose and the events.

use super::entry::{Entry, EventEntry, TickEntry};
use super::format::RecordError;
use super::recorder::{Recorder, RecorderStats};
use super::wire::{ComposerRecord, EndRecord, PolicyRecord, RecordHeader, RecordMode};
use frames::MAX_MODULES;
use map::scenario::Scenario;
use mission::engine::{Engine, RunMethod, RunSummary, tracker_for};
use mission::metrics::{CorridorTracker, TrajectoryHash};
use std::path::Path;

/// The header of a record of `scenario` (as given by `spec`) run with `method` and `seed`,
/// composed with the engine's composer configuration and default staleness policies.
pub fn header_for(
    scenario: &Scenario,
    spec: &str,
    method: RunMethod,
    seed: u64,
    mode: RecordMode,
) -> RecordHeader {
    RecordHeader {
        pfnav_version: env!("CARGO_PKG_VERSION").to_owned(),
        scenario_spec: spec.to_owned(),
        scenario_name: scenario.name.clone(),
        method: method.name().to_owned(),
        seed,
        directions: scenario.robot.directions as u32,
        mode,
        max_steps: scenario.max_steps,
        composer: ComposerRecord::from(&method.composer_config(scenario)),
        policies: composer::DEFAULT_POLICIES
            .iter()
            .map(PolicyRecord::from)
            .collect(),
    }
}

/// Records every tick of an in-process run: call [`Self::step`] instead of `Engine::step`.
#[derive(Debug)]
pub struct EngineRecording {
    recorder: Recorder,
    hash: TrajectoryHash,
    tracker: CorridorTracker,
}

impl EngineRecording {
    /// Starts a record at `path` of `scenario` (as given by `spec`).
    pub fn create(
        path: &Path,
        scenario: &Scenario,
        spec: &str,
        method: RunMethod,
        seed: u64,
    ) -> Result<Self, RecordError> {
        let header = header_for(scenario, spec, method, seed, RecordMode::InProcess);
        Ok(Self {
            recorder: Recorder::create(path, &header, Recorder::DEFAULT_CAPACITY)?,
            hash: TrajectoryHash::default(),
            tracker: tracker_for(&scenario.layout),
        })
    }

    /// Runs one tick of `engine` and records it: the three module frames (age 0: the engine
    /// composes the frames of the same tick), the active set in force, the command, the
    /// sensors, the pose at the start of the tick, and the events with their state changes.
    /// Waits for the writer rather than drop a tick.
    pub fn step(&mut self, engine: &mut Engine) {
        if engine.is_done() {
            return;
        }
        let tick = engine.tick();
        let pose = engine.plant().pose();
        self.hash
            .push(pose.position.x, pose.position.y, pose.heading_rad);
        self.tracker.update(pose.position, engine.mission().leg());
        let mut truth = engine.plant().pose_frame(tick);
        truth.trajectory_hash = self.hash.value();
        truth.wrong_corridor_entries = self.tracker.wrong_entries();
        // The engine offers this set before composing tick k; a set decided at tick k - 1
        // holds from tick k, so it is the one in force.
        let active = *engine.mission().active_set();
        let mut state = engine.mission().state().code();

        engine.step();

        let mut frames = [None; MAX_MODULES];
        for frame in engine.last_frames() {
            if let Some(slot) = frames.get_mut(frame.module.index()) {
                *slot = Some(*frame);
            }
        }
        let entry = TickEntry {
            tick,
            now_ns: None,
            frames,
            active,
            command: *engine.last_command(),
            sensors: Some(*engine.last_sensors()),
            pose: Some(truth),
        };
        self.recorder.push_waiting(&Entry::Tick(entry));
        for frame in engine.last_frames() {
            if frame.event().is_some() {
                let to_state = engine.mission().state().code();
                self.recorder.push_waiting(&Entry::Event(EventEntry {
                    tick,
                    kind: frame.event,
                    landmark: frame.event_landmark,
                    from_state: state,
                    to_state,
                }));
                state = to_state;
            }
        }
    }

    /// Closes the record with the run's summary.
    pub fn finish(self, summary: &RunSummary) -> Result<RecorderStats, RecordError> {
        self.recorder.finish(EndRecord {
            reached_goal: summary.reached_goal,
            steps: summary.steps,
            collisions: summary.collisions,
            trajectory_hash: summary.trajectory_hash.clone(),
            dropped_entries: 0,
        })
    }
}
