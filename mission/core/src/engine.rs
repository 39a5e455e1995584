//! The in-process lockstep engine: the plant, the scenario's modules (the three built-in ones by
//! default, up to `frames::MAX_MODULES`, built by a [`Registry`]), the composer and the mission
//! state machine wired together in one process, one tick at a time.
//!
//! Each tick k runs, in this order (the multi-process lockstep run keeps the same order, which is
//! what makes both give the same trajectory):
//! 1. the plant senses: `SensorFrame` k (and the ground-truth metrics see pose k);
//! 2. every module steps on it with the module control in force, in slot order;
//! 3. the composer composes tick k from the active modules' frames, with the active set in force;
//! 4. the mission handles the events raised with frames k (its switches hold from tick k + 1);
//! 5. the plant moves under command k for one 50 ms step.
//!
//! A run ends at tick k when MapNavi raises GOAL with its frame k (the summary then describes the
//! robot at the start of tick k: k + 1 steps), or when the step limit L is reached (the summary
//! describes the robot after L steps, and the trajectory hash covers poses 0..=L).
//!
//! Pure: no clock, no I/O. Everything comes from the scenario and the seed.

use crate::metrics::{CorridorTracker, TrajectoryHash};
use crate::mission::{Mission, MissionError, MissionState};
use crate::registry::{Registry, RegistryError};
use composer::{ComposerConfig, Defuzz, Method, TickComposer};
use driver_sim::{Plant, PlantError, Pose};
use frames::{
    LandmarkId, MissionEventKind, ModuleControlFrame, MotorCommand, PotentialFrame, SensorFrame,
    Tick,
};
use map::drawing::MapLayout;
use map::scenario::Scenario;
use modules::{Behaviour, ModuleInput};
use serde::Serialize;
use std::fmt;
use std::str::FromStr;

/// A decision-making method as the experiments name it: a composition method and a defuzzifier.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RunMethod {
    /// The paper's potential functions, BADD (λ = 20).
    Pf,
    /// PF with mean-of-maxima defuzzification (Table 6).
    PfMom,
    /// Fuzzy PMF, activations by algebraic sum (Table 5).
    Pmf,
    /// PMF with logical OR.
    PmfOr,
    /// PMF with the limiting sum.
    PmfLimit,
    /// Subsumption: the highest claiming layer decides alone (Table 5).
    Sa,
}

impl RunMethod {
    /// Every method.
    pub const ALL: [Self; 6] = [
        Self::Pf,
        Self::Pmf,
        Self::Sa,
        Self::PfMom,
        Self::PmfOr,
        Self::PmfLimit,
    ];

    /// Short name: `pf`, `pf-mom`, `pmf`, `pmf-or`, `pmf-limit`, `sa`.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Pf => "pf",
            Self::PfMom => "pf-mom",
            Self::Pmf => "pmf",
            Self::PmfOr => "pmf-or",
            Self::PmfLimit => "pmf-limit",
            Self::Sa => "sa",
        }
    }

    /// The composer configuration for this method, with the robot's speed limits and the
    /// scenario's `[composer]` parameters (λ, K_v, K_ω, limits, mean) over both.
    pub fn composer_config(self, scenario: &Scenario) -> ComposerConfig {
        let (method, defuzz) = match self {
            Self::Pf => (Method::Pf, Defuzz::paper()),
            Self::PfMom => (Method::Pf, Defuzz::Mom),
            Self::Pmf => (Method::PmfAlgebraic, Defuzz::paper()),
            Self::PmfOr => (Method::PmfOr, Defuzz::paper()),
            Self::PmfLimit => (Method::PmfLimit, Defuzz::paper()),
            Self::Sa => (Method::Subsumption, Defuzz::paper()),
        };
        scenario.params.composer.apply(ComposerConfig {
            method,
            defuzz,
            max_speed_cm_s: scenario.robot.max_speed_cm_s,
            max_turn_rad_s: scenario.robot.max_turn_rad_s,
            ..ComposerConfig::DEFAULT
        })
    }
}

impl fmt::Display for RunMethod {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for RunMethod {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown method {s:?}: expected one of pf, pmf, sa, pf-mom, pmf-or, pmf-limit"
                )
            })
    }
}

/// Why a run could not start.
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    /// The plant refused the scenario's robot or start.
    #[error("the simulator refused the scenario: {0}")]
    Plant(#[from] PlantError),
    /// The mission refused the path.
    #[error("the mission refused the path: {0}")]
    Mission(#[from] MissionError),
    /// A module of the scenario is unknown to the registry, or refused its parameters.
    #[error(transparent)]
    Module(#[from] RegistryError),
}

/// One event as the mission handled it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct EventRecord {
    /// The tick of the frame that raised it.
    pub tick: Tick,
    /// `ARRIVAL`, `NEXT`, ...
    pub event: &'static str,
    /// The landmark it concerns, as hex.
    #[serde(serialize_with = "serialize_landmark")]
    pub landmark: LandmarkId,
    /// The mission state entered.
    pub state: &'static str,
}

fn serialize_landmark<S: serde::Serializer>(id: &LandmarkId, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(id)
}

/// What a run did. The names of the serialised fields are an interface: scripts read them.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunSummary {
    /// Scenario name.
    pub scenario: String,
    /// Method name.
    pub method: &'static str,
    /// The seed.
    pub seed: u64,
    /// Whether MapNavi raised GOAL.
    pub reached_goal: bool,
    /// Steps (ticks) until the goal (or until the limit).
    pub steps: u64,
    /// How long a step lasts, ms (the scenario's `[timing] tick_ms`).
    pub tick_ms: f64,
    /// Collisions with walls or obstacles.
    pub collisions: u64,
    /// True distance travelled, cm.
    pub path_length_cm: f64,
    /// Entries into corridors off the current leg.
    pub wrong_corridor_entries: u32,
    /// Smallest distance from the robot's boundary to a wall over the run, cm.
    pub min_clearance_cm: f64,
    /// The longest stretch of ticks, before the goal, over which the robot moved less than 1 cm
    /// and turned less than 1°: a deadlock shows here.
    pub longest_stall_ticks: u64,
    /// Landmarks reached, in order, as hex IDs.
    pub landmarks_visited: Vec<String>,
    /// Times the mission re-planned after an unintended landmark.
    pub replans: u32,
    /// Hash of the pose sequence (ticks 0..steps): equal hashes, equal trajectories.
    pub trajectory_hash: String,
    /// Every mission event handled.
    pub events: Vec<EventRecord>,
}

/// Options of one run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunOptions {
    /// The method.
    pub method: RunMethod,
    /// The seed of all noise.
    pub seed: u64,
    /// Keep every pose (for pictures); off for experiments that only need the summary.
    pub keep_trajectory: bool,
}

/// The modules of a run, in slot order, as the engine builds them (each module process of a
/// process run builds its own one through the same [`Registry`]).
#[derive(Debug)]
pub struct ModuleSet {
    modules: Vec<Box<dyn Behaviour>>,
}

impl ModuleSet {
    /// The modules `scenario` declares (`[[mission.modules]]`, the three built-in ones by
    /// default), built by `registry` from the scenario's parameters.
    pub fn new(registry: &Registry, scenario: &Scenario) -> Result<Self, RegistryError> {
        Ok(Self {
            modules: registry.build_all(scenario)?,
        })
    }

    /// The modules, in slot order.
    pub fn modules(&self) -> &[Box<dyn Behaviour>] {
        &self.modules
    }

    /// Steps every module on `sensors` under `control`, writing module i's frame into
    /// `frames[i]` (as many as there are modules; allocates nothing).
    pub fn step_into(
        &mut self,
        sensors: &SensorFrame,
        control: &ModuleControlFrame,
        frames: &mut [PotentialFrame],
    ) {
        let input = ModuleInput { sensors, control };
        for (module, frame) in self.modules.iter_mut().zip(frames) {
            *frame = module.step(&input);
        }
    }
}

/// A run in progress.
#[derive(Debug)]
pub struct Engine {
    scenario_name: String,
    options: RunOptions,
    plant: Plant,
    modules: ModuleSet,
    composer: TickComposer,
    mission: Mission,
    tracker: CorridorTracker,
    hash: TrajectoryHash,
    tick: Tick,
    max_steps: u64,
    trajectory: Vec<Pose>,
    events: Vec<EventRecord>,
    reached_goal: bool,
    last_command: MotorCommand,
    last_sensors: SensorFrame,
    /// The last frame of each module, in slot order.
    frames: Vec<PotentialFrame>,
}

impl Engine {
    /// Sets up a run of `scenario` with the modules it declares, of the built-in ones.
    pub fn new(scenario: &Scenario, options: RunOptions) -> Result<Self, EngineError> {
        Self::with_registry(scenario, options, &Registry::builtin())
    }

    /// Sets up a run of `scenario` with its modules built by `registry`.
    pub fn with_registry(
        scenario: &Scenario,
        options: RunOptions,
        registry: &Registry,
    ) -> Result<Self, EngineError> {
        let modules = ModuleSet::new(registry, scenario)?;
        Self::with_modules(scenario, options, modules)
    }

    /// Sets up a run of `scenario` with the given modules, which must be the ones it declares
    /// (in slot order).
    pub fn with_modules(
        scenario: &Scenario,
        options: RunOptions,
        modules: ModuleSet,
    ) -> Result<Self, EngineError> {
        let plant = scenario.plant(options.seed)?;
        let sets = &scenario.module_sets;
        let mission = Mission::with_sets(
            scenario.robot_map.clone(),
            scenario.path.clone(),
            sets.active,
        )?;
        let grid = plant.grid();
        let mut composer = TickComposer::new(
            options.method.composer_config(scenario),
            grid,
            composer::DEFAULT_POLICIES,
        );
        composer.set_present(sets.present());
        composer.set_tick_period(scenario.tick_period);
        let frames = modules
            .modules()
            .iter()
            .map(|m| PotentialFrame::empty(m.id(), grid))
            .collect();
        Ok(Self {
            scenario_name: scenario.name.clone(),
            options,
            plant,
            modules,
            composer,
            mission,
            tracker: tracker_for(&scenario.layout),
            hash: TrajectoryHash::default(),
            tick: 0,
            max_steps: scenario.max_steps,
            trajectory: Vec::new(),
            events: Vec::new(),
            reached_goal: false,
            last_command: MotorCommand::default(),
            last_sensors: SensorFrame::empty(grid, scenario.robot.psd_max_range_cm),
            frames,
        })
    }

    /// Whether the run is over (goal reached or step limit).
    pub fn is_done(&self) -> bool {
        self.reached_goal || self.tick >= self.max_steps
    }

    /// The next tick to run.
    pub fn tick(&self) -> Tick {
        self.tick
    }

    /// The mission's state.
    pub fn mission(&self) -> &Mission {
        &self.mission
    }

    /// The plant (true pose, collisions).
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The command of the last tick.
    pub fn last_command(&self) -> &MotorCommand {
        &self.last_command
    }

    /// The sensor frame of the last tick.
    pub fn last_sensors(&self) -> &SensorFrame {
        &self.last_sensors
    }

    /// The modules, in the state the last tick left them.
    pub fn modules(&self) -> &ModuleSet {
        &self.modules
    }

    /// Every stage of the last tick's composition (F, F̄, F*, G*, θ, φ).
    pub fn composition(&self) -> &composer::Composition {
        self.composer.composition()
    }

    /// The module frames of the last tick, in slot order (Avoid, Compass, MapNavi by default).
    pub fn last_frames(&self) -> &[PotentialFrame] {
        &self.frames
    }

    /// The last frame of the module in `slot`, if the run has one there.
    pub fn last_frame(&self, slot: frames::ModuleId) -> Option<&PotentialFrame> {
        self.frames.iter().find(|f| f.module == slot)
    }

    /// Runs one tick. Does nothing once the run is over.
    pub fn step(&mut self) {
        if self.is_done() {
            return;
        }
        let tick = self.tick;
        self.observe_pose();

        let sensors = self.plant.sense(tick);
        self.last_sensors = sensors;
        self.modules
            .step_into(&sensors, self.mission.control(), &mut self.frames);
        self.composer.offer_active_set(self.mission.active_set());
        for frame in &self.frames {
            self.composer.offer(frame);
        }
        let command = self.composer.compose(tick, None);
        self.last_command = command;

        for frame in &self.frames {
            if let Some(event) = frame.event() {
                let transition = self.mission.handle(event, frame.event_landmark, tick);
                self.events.push(EventRecord {
                    tick,
                    event: event.name(),
                    landmark: frame.event_landmark,
                    state: transition.to.name(),
                });
                if event == MissionEventKind::Goal {
                    self.reached_goal = true;
                }
            }
        }
        self.tick += 1;
        if !self.reached_goal {
            self.plant
                .step(&command, self.plant.tick_period().seconds());
            if self.tick == self.max_steps {
                // The step limit: the run ends on the pose reached, as the driver process ends.
                self.observe_pose();
            }
        }
    }

    /// Folds the true pose into the ground-truth metrics (and the kept trajectory).
    fn observe_pose(&mut self) {
        let pose = self.plant.pose();
        self.hash
            .push(pose.position.x, pose.position.y, pose.heading_rad);
        self.tracker.update(pose.position, self.mission.leg());
        if self.options.keep_trajectory {
            self.trajectory.push(pose);
        }
    }

    /// Runs to the end and summarises.
    pub fn run_to_end(mut self) -> (RunSummary, Vec<Pose>) {
        while !self.is_done() {
            self.step();
        }
        self.finish()
    }

    /// The summary of the run so far, and the poses kept.
    pub fn finish(self) -> (RunSummary, Vec<Pose>) {
        let summary = RunSummary {
            scenario: self.scenario_name,
            method: self.options.method.name(),
            seed: self.options.seed,
            reached_goal: self.reached_goal,
            steps: self.tick,
            tick_ms: self.plant.tick_period().ms(),
            collisions: self.plant.collisions(),
            path_length_cm: self.plant.path_length_cm(),
            wrong_corridor_entries: self.tracker.wrong_entries(),
            min_clearance_cm: self.plant.min_clearance_cm(),
            longest_stall_ticks: self.plant.longest_stall_steps(),
            landmarks_visited: self
                .mission
                .visited()
                .iter()
                .map(ToString::to_string)
                .collect(),
            replans: self.mission.replans(),
            trajectory_hash: self.hash.to_string(),
            events: self.events,
        };
        (summary, self.trajectory)
    }

    /// The mission state name, for progress displays.
    pub fn state_name(&self) -> &'static str {
        MissionState::name(self.mission.state())
    }
}

/// The corridor tracker for a layout.
pub fn tracker_for(layout: &MapLayout) -> CorridorTracker {
    CorridorTracker::new(layout.corridors.clone(), layout.options.corridor_width_cm)
}

/// Runs `scenario` once, in process.
pub fn run(
    scenario: &Scenario,
    options: RunOptions,
) -> Result<(RunSummary, Vec<Pose>), EngineError> {
    Ok(Engine::new(scenario, options)?.run_to_end())
}

#[cfg(test)]
mod tests {
    use super::*;
    use frames::ModuleMask;

    fn small() -> Scenario {
        map::scenario::load("small").unwrap()
    }

    fn options(method: RunMethod, seed: u64) -> RunOptions {
        RunOptions {
            method,
            seed,
            keep_trajectory: true,
        }
    }

    /// The modules a command says it took: composed, or active and stale.
    fn taken(command: &MotorCommand) -> ModuleMask {
        ModuleMask(command.composed.0 | command.stale.0)
    }

    #[test]
    fn the_same_seed_gives_the_same_run_and_another_seed_another() {
        let scenario = small();
        assert!(scenario.noise.psd_sd_cm > 0.0 && scenario.noise.wheel_slip_sd > 0.0);
        for method in [RunMethod::Pf, RunMethod::Sa] {
            let (first, poses) = run(&scenario, options(method, 7)).unwrap();
            let (again, poses_again) = run(&scenario, options(method, 7)).unwrap();
            assert_eq!(first, again, "{method}");
            assert_eq!(poses, poses_again, "{method}");
            let (other, _) = run(&scenario, options(method, 8)).unwrap();
            // The seed drives the sensor and slip noise, so the trajectory moves with it.
            assert_ne!(first.trajectory_hash, other.trajectory_hash, "{method}");
        }
    }

    #[test]
    fn a_run_ends_at_the_goal_tick_with_goal_tick_plus_one_steps() {
        let scenario = small();
        let mut engine = Engine::new(&scenario, options(RunMethod::Pf, 1)).unwrap();
        while !engine.is_done() {
            engine.step();
        }
        let tick = engine.tick();
        // Stepping a finished run changes nothing.
        let pose = engine.plant().pose();
        engine.step();
        assert_eq!(engine.tick(), tick);
        assert_eq!(engine.plant().pose(), pose);
        assert!(engine.mission().is_finished());
        assert_eq!(engine.state_name(), "Goal");
        let (summary, poses) = engine.finish();
        assert!(summary.reached_goal);
        let goal = summary.events.last().unwrap();
        assert_eq!(goal.event, "GOAL");
        assert_eq!(goal.state, "Goal");
        assert_eq!(summary.steps, goal.tick + 1);
        assert!(summary.steps < scenario.max_steps);
        // Poses 0..=goal tick, and the hash is theirs.
        assert_eq!(poses.len() as u64, summary.steps);
        let mut hash = TrajectoryHash::default();
        for p in &poses {
            hash.push(p.position.x, p.position.y, p.heading_rad);
        }
        assert_eq!(summary.trajectory_hash, hash.to_string());
        let path: Vec<String> = scenario.path.iter().map(ToString::to_string).collect();
        assert_eq!(summary.landmarks_visited, path);
    }

    #[test]
    fn a_run_at_the_step_limit_ends_on_the_pose_reached() {
        let mut scenario = small();
        scenario.max_steps = 40;
        let (summary, poses) = run(&scenario, options(RunMethod::Pf, 1)).unwrap();
        assert!(!summary.reached_goal);
        assert_eq!(summary.steps, 40);
        // Poses 0..=40: the start of every tick and the pose after the last step.
        assert_eq!(poses.len(), 41);
        let (longer, longer_poses) = {
            let mut scenario = small();
            scenario.max_steps = 41;
            run(&scenario, options(RunMethod::Pf, 1)).unwrap()
        };
        assert_eq!(longer.steps, 41);
        // The first 40 steps are the same run: a limit only cuts it.
        assert_eq!(longer_poses[..41], poses[..]);
    }

    #[test]
    fn a_switch_holds_from_the_tick_after_its_event() {
        for method in [RunMethod::Pf, RunMethod::Sa] {
            let scenario = small();
            let mut engine = Engine::new(&scenario, options(method, 3)).unwrap();
            let mut switches = 0;
            while !engine.is_done() {
                let tick = engine.tick();
                let before = *engine.mission().active_set();
                let events = engine.mission().active_set().events_handled;
                engine.step();
                let command = *engine.last_command();
                assert_eq!(command.header.tick, tick);
                // Tick k composes with the set in force before its own events.
                assert_eq!(command.active_epoch, before.epoch, "{method} tick {tick}");
                assert_eq!(taken(&command), before.modules, "{method} tick {tick}");
                let after = *engine.mission().active_set();
                if after.epoch != before.epoch {
                    assert!(after.events_handled > events);
                    assert_eq!(after.effective_tick, tick + 1, "{method} tick {tick}");
                    switches += 1;
                    if !engine.is_done() {
                        engine.step();
                        let next = engine.last_command();
                        assert_eq!(next.active_epoch, after.epoch, "{method} tick {}", tick + 1);
                        assert_eq!(taken(next), after.modules, "{method} tick {}", tick + 1);
                    }
                }
            }
            // Arrival → Next LM → Found → Arrival → Next LM → Found → Arrival → Goal at least.
            assert!(switches >= 5, "{method}: {switches} switches");
        }
    }

    /// A scenario whose [mission] section takes Compass out of Lost and Next LM (Avoid and
    /// MapNavi only there) runs with those sets, a different run from the paper's.
    #[test]
    fn the_engine_composes_the_sets_of_the_scenario() {
        let source = format!(
            "{}\n[mission.active]\nnext_lm = [\"avoid\", \"mapnavi\"]\nlost = [\"avoid\", \"mapnavi\"]\n",
            map::scenario::find_builtin("small").unwrap().source
        );
        let scenario = map::scenario::parse(&source, "no-compass.toml").unwrap();
        let mut engine = Engine::new(&scenario, options(RunMethod::Pf, 1)).unwrap();
        let compass = frames::ModuleId::COMPASS;
        while !engine.is_done() {
            engine.step();
            assert!(!taken(engine.last_command()).contains(compass));
            // Compass still runs (it is declared), it is only never composed.
            assert!(engine.last_frame(compass).is_some());
        }
        let (summary, _) = engine.finish();
        let (paper, _) = run(&small(), options(RunMethod::Pf, 1)).unwrap();
        assert_ne!(summary.trajectory_hash, paper.trajectory_hash);
    }
}
