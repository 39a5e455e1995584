//! Recording an in-process run: before and after each `Engine::step`, copy what the engine's
//! composer read and decided into the recorder, with the sensors, the true pose and the events.

use super::entry::{Entry, EventEntry, TickEntry};
use super::format::RecordError;
use super::recorder::{Recorder, RecorderStats};
use super::wire::{
    ComposerRecord, EndRecord, LandmarkRecord, ObstacleRecord, PolicyRecord, RecordHeader,
    RecordMode, ScenarioSourceRecord, SceneRecord, WallRecord,
};
use frames::MAX_MODULES;
use map::scenario::Scenario;
use mission::engine::{Engine, RunMethod, RunSummary, tracker_for};
use mission::metrics::{CorridorTracker, TrajectoryHash};
use std::path::Path;

/// The header of a record of `scenario` (as given by `spec`) run with `method` and `seed`,
/// composed with the engine's composer configuration and default staleness policies, whose
/// tick 0 was at `start_unix_ns` (wall clock, Unix ns; the caller reads the clock).
pub fn header_for(
    scenario: &Scenario,
    spec: &str,
    method: RunMethod,
    seed: u64,
    mode: RecordMode,
    start_unix_ns: u64,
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
        tick_ns: scenario.tick_period.ns(),
        composer: ComposerRecord::from(&method.composer_config(scenario)),
        policies: composer::DEFAULT_POLICIES
            .iter()
            .map(PolicyRecord::from)
            .collect(),
        start_unix_ns,
        scene: scene_of(scenario),
        source: source_of(scenario, spec),
    }
}

/// The world of `scenario` as a record keeps it: corridor walls apart from obstacle edges.
pub fn scene_of(scenario: &Scenario) -> SceneRecord {
    let layout = &scenario.layout;
    let obstacle_walls: Vec<_> = layout.obstacles.iter().flat_map(|o| o.walls()).collect();
    SceneRecord {
        walls: layout
            .world
            .walls
            .iter()
            .filter(|wall| !obstacle_walls.contains(wall))
            .map(|wall| WallRecord {
                a_cm: [wall.a.x, wall.a.y],
                b_cm: [wall.b.x, wall.b.y],
            })
            .collect(),
        obstacles: layout
            .obstacles
            .iter()
            .map(|o| ObstacleRecord {
                centre_cm: [o.centre.x, o.centre.y],
                size_cm: [o.width_cm, o.height_cm],
            })
            .collect(),
        landmarks: layout
            .world
            .landmarks
            .iter()
            .map(|l| LandmarkRecord {
                id: l.id.0,
                position_cm: [l.position.x, l.position.y],
                observable_radius_cm: l.observable_radius_cm,
                near_radius_cm: l.near_radius_cm,
            })
            .collect(),
        path: scenario.path.iter().map(|id| id.0).collect(),
        start: [
            scenario.start.position.x,
            scenario.start.position.y,
            scenario.start.heading_rad,
        ],
        robot_radius_cm: scenario.robot.radius_cm,
        max_range_cm: scenario.robot.psd_max_range_cm,
    }
}

/// The text of the scenario `spec` names (a built-in's embedded TOML, else the file's, empty if
/// it cannot be read now) and its drawing as parsed.
pub fn source_of(scenario: &Scenario, spec: &str) -> ScenarioSourceRecord {
    let toml = match map::scenario::find_builtin(spec) {
        Some(builtin) => builtin.source.to_owned(),
        None => std::fs::read_to_string(spec).unwrap_or_default(),
    };
    let mut drawing = String::new();
    for row in &scenario.layout.drawn_rows {
        drawing.extend(row.cells.iter());
        drawing.push('\n');
    }
    ScenarioSourceRecord { toml, drawing }
}

/// Records every tick of an in-process run: call [`Self::step`] instead of `Engine::step`.
#[derive(Debug)]
pub struct EngineRecording {
    recorder: Recorder,
    hash: TrajectoryHash,
    tracker: CorridorTracker,
}

impl EngineRecording {
    /// Starts a record at `path` of `scenario` (as given by `spec`), whose tick 0 is at
    /// `start_unix_ns` (wall clock).
    pub fn create(
        path: &Path,
        scenario: &Scenario,
        spec: &str,
        method: RunMethod,
        seed: u64,
        start_unix_ns: u64,
    ) -> Result<Self, RecordError> {
        let header = header_for(
            scenario,
            spec,
            method,
            seed,
            RecordMode::InProcess,
            start_unix_ns,
        );
        Ok(Self {
            recorder: Recorder::create(path, &header, Recorder::DEFAULT_CAPACITY)?,
            hash: TrajectoryHash::default(),
            tracker: tracker_for(&scenario.layout),
        })
    }

    /// Runs one tick of `engine` and records it: the three module frames (age 0: the engine
    /// composes the frames of the same tick), the active set in force, the command, the
    /// sensors, the pose at the start of the tick, and the events with their state changes.
    /// Waits for the writer rather than drop a tick. Fails once the writer has failed to write
    /// (disk full, file-size limit): the record cannot be completed, so the run should end.
    pub fn step(&mut self, engine: &mut Engine) -> Result<(), RecordError> {
        if self.recorder.failed() {
            return Err(RecordError::WriterFailed);
        }
        if engine.is_done() {
            return Ok(());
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
                let mut event = EventEntry {
                    tick,
                    kind: frame.event,
                    landmark: frame.event_landmark,
                    from_state: state,
                    to_state,
                    path: [frames::LandmarkId::NONE; frames::MAX_PATH],
                    path_len: 0,
                };
                event.set_path(engine.mission().path());
                self.recorder.push_waiting(&Entry::Event(event));
                state = to_state;
            }
        }
        Ok(())
    }

    /// Stops the writer after a failure and returns its error (the record stays cut short).
    pub fn abort(self) -> RecordError {
        match self.recorder.abort() {
            Err(error) => error,
            Ok(_) => RecordError::WriterFailed,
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
