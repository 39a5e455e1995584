//! A bench harness that plays the driver (and the supervisor) for the real module processes:
//! under a run of its own it starts `pfnav node avoid|compass|mapnavi --mode realtime` (or the
//! first `n` slots: Avoid alone, the three, or the three and copies of Compass in slots 3..n,
//! each a program of its own, `pfnav bench-peer --role compass-copy`), waits for their `Ready`
//! status, publishes module control and sensor frames, and reads back every module's
//! `PotentialFrame`. The module-reaction, restart, end-to-end and scaling sections use it.
//!
//! The sensor frames are real ones: [`SensorScript`] records, tick by tick, what
//! `driver_sim::Plant::sense` gave in an in-process run of the scenario, with the module control
//! in force at each tick, so the modules compute on the inputs of a real mission.
//!
//! Whatever happens, the harness leaves nothing behind: dropping it kills (SIGKILL) and reaps
//! every module process it started, then removes the run's shared memory.

use super::peer::PeerRole;
use anyhow::{Context as _, bail};
use frames::{
    ActiveSetFrame, ModuleControlFrame, ModuleId, MotorCommand, NodeState, NodeStatusFrame,
    PotentialFrame, SensorFrame, Tick,
};
use ipc::{IpcNode, Publisher, RunId, Subscriber, Topic, WaitOutcome, Waiter, topics};
use launch::launch::{Launch, ProcessSpec};
use launch::node::{Compose, Mode, ModulePolicyArg};
use launch::role::Role;
use map::scenario::Scenario;
use mission::engine::{Engine, RunMethod, RunOptions};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The module processes the harness starts, in the order of its slots.
pub const MODULE_ROLES: [Role; 3] = [Role::Avoid, Role::Compass, Role::Mapnavi];

/// The module slot of each of [`MODULE_ROLES`].
pub const MODULE_IDS: [ModuleId; 3] = [ModuleId::AVOID, ModuleId::COMPASS, ModuleId::MAPNAVI];

/// What plays `slot`: the built-in role of slots 0-2, `None` for a copy of Compass (3 and up).
pub fn builtin_role(slot: usize) -> Option<Role> {
    MODULE_ROLES.get(slot).copied()
}

/// The name of `slot`'s process kind in the figures: `avoid`, `compass`, `mapnavi`, or
/// `compass_copy` for slots 3 and up.
pub fn process_kind(slot: usize) -> &'static str {
    builtin_role(slot).map_or(COMPASS_COPY, Role::as_str)
}

/// The process kind of a copy of Compass in a slot of its own.
pub const COMPASS_COPY: &str = "compass_copy";

/// How long the module processes have to report ready.
pub const READY_PATIENCE: Duration = Duration::from_secs(10);

/// The seed of the sensor script's run and of the module processes.
pub const SEED: u64 = 1;

/// The inputs of an in-process run of a scenario, tick by tick: the sensor frame the plant gave,
/// the module control and the active module set in force (the mission's, as a supervisor
/// publishes them).
#[derive(Clone, Debug)]
pub struct SensorScript {
    ticks: Vec<(SensorFrame, ModuleControlFrame)>,
    active: Vec<ActiveSetFrame>,
}

impl SensorScript {
    /// Runs `scenario` in process (PF, [`SEED`]) for at most `ticks` ticks (it may end sooner, at
    /// the goal) and keeps each tick's sensors and control.
    pub fn record(scenario: &Scenario, ticks: usize) -> anyhow::Result<Self> {
        let options = RunOptions {
            method: RunMethod::Pf,
            seed: SEED,
            keep_trajectory: false,
        };
        let mut engine = Engine::new(scenario, options).context("starting the in-process run")?;
        let mut recorded = Vec::with_capacity(ticks.min(scenario.max_steps as usize));
        let mut active = Vec::with_capacity(recorded.capacity());
        while !engine.is_done() && recorded.len() < ticks {
            let control = *engine.mission().control();
            active.push(*engine.mission().active_set());
            engine.step();
            recorded.push((*engine.last_sensors(), control));
        }
        if recorded.is_empty() {
            bail!("scenario {:?} ran no tick", scenario.name);
        }
        Ok(Self {
            ticks: recorded,
            active,
        })
    }

    /// The active set in force at harness tick `tick`: recorded tick `tick mod len`'s, its
    /// epoch and effective tick moved on by a lap's (a composer takes only a newer epoch).
    pub fn active_at(&self, tick: Tick) -> ActiveSetFrame {
        let len = self.active.len() as u64;
        let lap = tick / len;
        let mut set = self.active[(tick % len) as usize];
        let last_epoch = self.active.last().map_or(0, |set| set.epoch);
        set.epoch += lap * last_epoch;
        set.effective_tick += lap * len;
        set
    }

    /// Ticks recorded.
    #[cfg(test)]
    pub fn len(&self) -> usize {
        self.ticks.len()
    }

    /// Whether no tick was recorded (never, for a script made by [`SensorScript::record`]).
    #[cfg(test)]
    pub fn is_empty(&self) -> bool {
        self.ticks.is_empty()
    }

    /// The inputs for harness tick `tick`: recorded tick `tick mod len`, its sensor frame
    /// renumbered to `tick` (modules answer each tick once, so ticks must keep increasing).
    pub fn at(&self, tick: Tick) -> (SensorFrame, &ModuleControlFrame) {
        let (sensors, control) = &self.ticks[(tick % self.ticks.len() as u64) as usize];
        let mut sensors = *sensors;
        sensors.header.tick = tick;
        sensors.header.sequence = tick;
        (sensors, control)
    }
}

/// One started module process.
#[derive(Debug)]
struct ModuleChild {
    child: Child,
    generation: u32,
}

/// The harness's ports, dropped before its run is removed (the node last).
#[derive(Debug)]
struct Ports {
    sensors: Publisher<SensorFrame>,
    control: Publisher<ModuleControlFrame>,
    /// Slot i's potential topic.
    potentials: Vec<Subscriber<PotentialFrame>>,
    status: Subscriber<NodeStatusFrame>,
    /// Wakes on the modules' potential topics.
    potential_waiter: Waiter,
    /// Wakes on the modules' potential topics and the status topic.
    any_waiter: Waiter,
    node: IpcNode,
}

/// The driver's side of a run of the module processes; see the module doc.
#[derive(Debug)]
pub struct ModuleHarness {
    run: RunId,
    /// The built-in launch: each process starts with the arguments it gives.
    launch: Launch,
    program: PathBuf,
    scenario_spec: String,
    /// The modules' SCHED_FIFO priority (0 for the normal scheduler) when not the launch's.
    module_priority: Option<i32>,
    ports: Option<Ports>,
    /// Slot i runs `MODULE_ROLES[i]` (a copy of Compass from slot 3); `None` between a kill and
    /// the restart.
    children: Vec<Option<ModuleChild>>,
    /// A real composer process, when [`ModuleHarness::start_composer`] started one.
    composer: Option<Child>,
}

/// The harness's ports toward a composer process: the go, and the commands it sends back.
#[derive(Debug)]
struct ComposerPorts {
    active: Publisher<ActiveSetFrame>,
    commands: Subscriber<MotorCommand>,
    command_waiter: Waiter,
}

impl ModuleHarness {
    /// Under a fresh run: opens the ports, publishes `control`, starts the three module
    /// processes (`program node <role> ... --mode realtime --generation 0`) and waits until each
    /// has reported ready.
    pub fn start(
        program: &Path,
        scenario_spec: &str,
        control: &ModuleControlFrame,
    ) -> anyhow::Result<Self> {
        Self::start_with_priority(program, scenario_spec, control, None)
    }

    /// [`ModuleHarness::start`] with the modules at SCHED_FIFO `priority` where allowed (0:
    /// the normal scheduler) instead of the built-in launch's priority (`None`).
    pub fn start_with_priority(
        program: &Path,
        scenario_spec: &str,
        control: &ModuleControlFrame,
        priority: Option<i32>,
    ) -> anyhow::Result<Self> {
        Self::start_modules(
            program,
            scenario_spec,
            control,
            priority,
            MODULE_ROLES.len(),
        )
    }

    /// [`ModuleHarness::start_with_priority`] with the modules of slots `0..count` (1 to
    /// `frames::MAX_MODULES`): Avoid alone, the three built-ins, or the built-ins and copies of
    /// Compass in slots 3 and up.
    pub fn start_modules(
        program: &Path,
        scenario_spec: &str,
        control: &ModuleControlFrame,
        priority: Option<i32>,
        count: usize,
    ) -> anyhow::Result<Self> {
        if !(1..=frames::MAX_MODULES).contains(&count) {
            bail!("{count} modules: a run has 1 to {}", frames::MAX_MODULES);
        }
        let run = RunId::fresh();
        let mut harness = Self {
            run: run.clone(),
            launch: Launch::builtin(),
            program: program.to_owned(),
            scenario_spec: scenario_spec.to_owned(),
            module_priority: priority,
            ports: None,
            children: (0..count).map(|_| None).collect(),
            composer: None,
        };
        let node = IpcNode::create(&run, "bench-driver").context("creating the harness node")?;
        let slots: Vec<ModuleId> = (0..count as u8).map(ModuleId).collect();
        let potentials = (slots.iter())
            .map(|&slot| node.subscriber(topics::potential(slot)))
            .collect::<Result<Vec<_>, _>>()?;
        let mut potential_topics: Vec<Topic> = slots.into_iter().map(Topic::Potential).collect();
        let potential_waiter = node.waiter(&potential_topics)?;
        potential_topics.push(Topic::Status);
        let ports = Ports {
            sensors: node.publisher(topics::SENSORS)?,
            control: node.publisher(topics::CONTROL)?,
            potentials,
            status: node.subscriber(topics::STATUS)?,
            potential_waiter,
            any_waiter: node.waiter(&potential_topics)?,
            node,
        };
        ports.control.publish(control)?;
        harness.ports = Some(ports);
        for slot in 0..count {
            harness.spawn(slot, 0)?;
        }
        harness.wait_ready()?;
        Ok(harness)
    }

    fn ports(&self) -> &Ports {
        self.ports.as_ref().expect("the ports live until drop")
    }

    /// The built-in launch's entry for `role`.
    fn spec(&self, role: Role) -> anyhow::Result<&ProcessSpec> {
        self.launch
            .process
            .iter()
            .find(|p| p.role == role)
            .with_context(|| format!("the built-in launch has no {} process", role.as_str()))
    }

    /// Starts a real composer process in real time with the arguments the built-in launch gives
    /// it (its module policies and SCHED_FIFO priority among them) but `--compose COMPOSE
    /// --compose-deadline-ms DEADLINE_MS`, waits until it is ready, and gives it the go `go` (the
    /// mission's first active set, as a supervisor sends it) with tick 0 at `start_ns`
    /// (CLOCK_MONOTONIC). Returns the ports to read its commands from.
    pub fn start_composer(
        &mut self,
        compose: &str,
        deadline_ms: u64,
        go: &ActiveSetFrame,
        start_ns: u64,
    ) -> anyhow::Result<ComposerLink> {
        self.start_composer_at(compose, deadline_ms, None, go, start_ns)
    }

    /// [`ModuleHarness::start_composer`] at SCHED_FIFO `priority` (0: the normal scheduler)
    /// instead of the launch's, when given.
    pub fn start_composer_at(
        &mut self,
        compose: &str,
        deadline_ms: u64,
        priority: Option<i32>,
        go: &ActiveSetFrame,
        start_ns: u64,
    ) -> anyhow::Result<ComposerLink> {
        let ports = self.ports();
        let link = ComposerPorts {
            active: ports.node.publisher(topics::ACTIVE_SET)?,
            commands: ports.node.subscriber(topics::COMMAND)?,
            command_waiter: ports.node.waiter(&[Topic::Command])?,
        };
        let mut args = self.launch.process_args(
            self.spec(Role::Composer)?,
            self.run.as_str(),
            &self.scenario_spec,
        );
        args.seed = SEED;
        args.mode = Mode::Realtime;
        args.modules = self.module_policies();
        args.compose = <Compose as clap::ValueEnum>::from_str(compose, false)
            .map_err(|e| anyhow::anyhow!("--compose {compose:?}: {e}"))?;
        args.compose_deadline_ms = deadline_ms;
        if let Some(priority) = priority {
            args.priority = priority;
        }
        let child = Command::new(&self.program)
            .arg("node")
            .args(args.to_args())
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            // Its warnings and the error it ends on show on the benchmark's stderr.
            .env(launch::logs::FILTER_ENV, "warn")
            .stderr(Stdio::inherit())
            .spawn()
            .context("starting pfnav node composer")?;
        let pid = child.id();
        self.composer = Some(child);
        let deadline = Instant::now() + READY_PATIENCE;
        let mut ready = false;
        while !ready {
            self.ports().status.drain(|status| {
                ready |= status.pid == pid && status.state >= NodeState::Ready.code();
            });
            if let Some(child) = &mut self.composer
                && let Some(exit) = child.try_wait()?
            {
                bail!("pfnav node composer ended at start: {exit}");
            }
            if Instant::now() > deadline {
                bail!("the composer did not report ready within {READY_PATIENCE:?}");
            }
            if !ready
                && let WaitOutcome::TerminationRequested =
                    self.ports().any_waiter.wait(Duration::from_millis(20))?
            {
                bail!("interrupted while the composer started");
            }
        }
        let mut go = *go;
        go.header.stamp_ns = start_ns;
        link.active.publish(&go).context("publishing the go")?;
        Ok(ComposerLink { ports: link, pid })
    }

    /// The composer's `--module` arguments for the harness's slots: the built-in launch's policy
    /// of each built-in module, Compass's for its copies.
    fn module_policies(&self) -> Vec<ModulePolicyArg> {
        let launch = self.launch.module_policies();
        let policy_of = |slot: ModuleId| launch.iter().find(|p| p.module == slot).copied();
        (0..self.children.len())
            .filter_map(|slot| {
                let builtin = MODULE_IDS.get(slot).copied();
                let policy = policy_of(builtin.unwrap_or(ModuleId::COMPASS))?;
                Some(ModulePolicyArg {
                    module: ModuleId(slot as u8),
                    ..policy
                })
            })
            .collect()
    }

    /// Starts slot `slot`'s module with `generation`: `pfnav node <role>` for a built-in,
    /// `pfnav bench-peer --role compass-copy -- module --slot N ...` with Compass's launch
    /// arguments for a copy.
    fn spawn(&mut self, slot: usize, generation: u32) -> anyhow::Result<()> {
        let role = builtin_role(slot).unwrap_or(Role::Compass);
        let mut args =
            self.launch
                .process_args(self.spec(role)?, self.run.as_str(), &self.scenario_spec);
        args.seed = SEED;
        args.mode = Mode::Realtime;
        args.generation = generation;
        if let Some(priority) = self.module_priority {
            args.priority = priority;
        }
        let mut command = Command::new(&self.program);
        if builtin_role(slot).is_some() {
            command.arg("node");
        } else {
            args.role = Role::Module;
            args.slot = Some(slot as u8);
            command.args(["bench-peer", "--role", PeerRole::CompassCopy.name()]);
            command.arg(format!("--parent-pid={}", std::process::id()));
            command.arg("--");
        }
        let child = command
            .args(args.to_args())
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            // Its warnings show on the benchmark's stderr; its start and end (info) do not.
            .env(launch::logs::FILTER_ENV, "warn")
            .stderr(Stdio::inherit())
            .spawn()
            .with_context(|| format!("starting the {} of slot {slot}", process_kind(slot)))?;
        self.children[slot] = Some(ModuleChild { child, generation });
        Ok(())
    }

    /// Waits until every started module has reported `Ready` (or a later state) under its pid.
    fn wait_ready(&mut self) -> anyhow::Result<()> {
        let deadline = Instant::now() + READY_PATIENCE;
        let mut ready = vec![false; self.children.len()];
        loop {
            self.ports().status.drain(|status| {
                if status.state >= NodeState::Ready.code()
                    && let Some(slot) = self.slot_of_pid(status.pid)
                {
                    ready[slot] = true;
                }
            });
            if ready.iter().all(|r| *r) {
                return Ok(());
            }
            for (slot, child) in self.children.iter_mut().enumerate() {
                if let Some(module) = child
                    && let Some(exit) = module.child.try_wait()?
                {
                    bail!(
                        "the {} of slot {slot} ended at start: {exit}",
                        process_kind(slot)
                    );
                }
            }
            if Instant::now() > deadline {
                bail!("the module processes did not report ready within {READY_PATIENCE:?}");
            }
            if let WaitOutcome::TerminationRequested =
                self.ports().any_waiter.wait(Duration::from_millis(20))?
            {
                bail!("interrupted while the modules started");
            }
        }
    }

    /// The slot whose current process has `pid`.
    pub fn slot_of_pid(&self, pid: u32) -> Option<usize> {
        self.children
            .iter()
            .position(|c| c.as_ref().is_some_and(|m| m.child.id() == pid))
    }

    /// The pid of slot `slot`'s process, if it runs.
    pub fn pid(&self, slot: usize) -> Option<u32> {
        self.children[slot].as_ref().map(|m| m.child.id())
    }

    /// The generation of slot `slot`'s last started process.
    pub fn generation(&self, slot: usize) -> Option<u32> {
        self.children[slot].as_ref().map(|m| m.generation)
    }

    /// Publishes `frame` with its stamp set to CLOCK_MONOTONIC now, which it returns (ns): the
    /// instant the publish began.
    pub fn publish_sensors(&self, frame: &mut SensorFrame) -> anyhow::Result<u64> {
        let now = ipc::monotonic_ns();
        frame.header.stamp_ns = now;
        self.ports()
            .sensors
            .publish(frame)
            .context("publishing sensors")?;
        Ok(now)
    }

    /// Publishes module control.
    pub fn publish_control(&self, control: &ModuleControlFrame) -> anyhow::Result<()> {
        self.ports()
            .control
            .publish(control)
            .context("publishing module control")
    }

    /// Hands the last module control to subscribers that connected since (a restarted module).
    pub fn refresh_control(&self) -> anyhow::Result<()> {
        self.ports()
            .control
            .update_connections()
            .map_err(|e| anyhow::anyhow!("connecting module control: {e:?}"))
    }

    /// Blocks until a potential frame arrives (or `timeout`). With `status`, a status report
    /// wakes it too.
    pub fn wait(&self, timeout: Duration, status: bool) -> anyhow::Result<WaitOutcome> {
        let ports = self.ports();
        let waiter = if status {
            &ports.any_waiter
        } else {
            &ports.potential_waiter
        };
        Ok(waiter.wait(timeout)?)
    }

    /// Calls `each(slot, frame)` for every potential frame received since the last call.
    pub fn drain_potentials(&self, mut each: impl FnMut(usize, &PotentialFrame)) {
        for (slot, subscriber) in self.ports().potentials.iter().enumerate() {
            subscriber.drain(|frame| each(slot, frame));
        }
    }

    /// Calls `each` for every status report received since the last call.
    pub fn drain_status(&self, each: impl FnMut(&NodeStatusFrame)) {
        self.ports().status.drain(each);
    }

    /// kill -9 of slot `slot`'s process, then reaps it.
    pub fn kill(&mut self, slot: usize) -> anyhow::Result<()> {
        let Some(mut module) = self.children[slot].take() else {
            bail!("slot {slot} runs no process");
        };
        // SAFETY: kill(2) takes plain integers; the pid is our own child, not yet reaped.
        let sent = unsafe { libc::kill(module.child.id() as libc::pid_t, libc::SIGKILL) };
        if sent != 0 {
            bail!(
                "kill -9 {}: {}",
                module.child.id(),
                std::io::Error::last_os_error()
            );
        }
        module.child.wait().context("reaping the killed module")?;
        Ok(())
    }

    /// Removes the resources of the run's dead nodes, as a supervisor does after a death;
    /// returns how many nodes were removed.
    pub fn cleanup_dead_nodes(&self) -> usize {
        self.ports().node.cleanup_dead_nodes()
    }

    /// Starts slot `slot`'s module again with `generation` (after [`ModuleHarness::kill`]).
    pub fn restart(&mut self, slot: usize, generation: u32) -> anyhow::Result<()> {
        if self.children[slot].is_some() {
            bail!("slot {slot} still runs a process");
        }
        self.spawn(slot, generation)
    }
}

/// The harness's side of a composer process: see [`ModuleHarness::start_composer`].
#[derive(Debug)]
pub struct ComposerLink {
    ports: ComposerPorts,
    pid: u32,
}

impl ComposerLink {
    /// Publishes a new active module set (the mission's next, as a supervisor does).
    pub fn publish_active(&self, set: &ActiveSetFrame) -> anyhow::Result<()> {
        self.ports
            .active
            .publish(set)
            .context("publishing the active set")
    }

    /// The composer process's pid.
    pub fn pid(&self) -> u32 {
        self.pid
    }

    /// Waits until the composer's command for `tick` arrives, at most until
    /// CLOCK_MONOTONIC `until_ns`; returns when it was in hand (CLOCK_MONOTONIC ns), or `None`.
    pub fn command_for(&self, tick: Tick, until_ns: u64) -> anyhow::Result<Option<u64>> {
        loop {
            let mut answered = false;
            self.ports
                .commands
                .drain(|command| answered |= command.header.tick == tick);
            let now = ipc::monotonic_ns();
            if answered {
                return Ok(Some(now));
            }
            if now >= until_ns {
                return Ok(None);
            }
            if let WaitOutcome::TerminationRequested = self
                .ports
                .command_waiter
                .wait(Duration::from_nanos(until_ns - now))?
            {
                bail!("interrupted");
            }
        }
    }
}

impl Drop for ModuleHarness {
    fn drop(&mut self) {
        if let Some(mut child) = self.composer.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
        for module in self.children.iter_mut().filter_map(Option::take) {
            let mut child = module.child;
            let _ = child.kill();
            let _ = child.wait();
        }
        // Every process of the run is gone once our own node is: remove what is left.
        self.ports = None;
        if let Err(error) = ipc::remove_run_resources(&self.run) {
            eprintln!(
                "bench: warning: removing the resources of run {}: {error}",
                self.run
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_script_renumbers_ticks_and_wraps_around_the_recorded_run() {
        let scenario = map::scenario::load("small").unwrap();
        let script = SensorScript::record(&scenario, 40).unwrap();
        assert_eq!(script.len(), 40);
        let (first, _) = script.at(0);
        let (again, _) = script.at(40);
        assert_eq!(again.header.tick, 40);
        assert_eq!(again.header.sequence, 40);
        assert_eq!(first.header.tick, 0);
        // Same recorded tick, so the same readings.
        assert_eq!(first.ranges(), again.ranges());
        // The robot moves: later ticks see other ranges.
        let (later, _) = script.at(39);
        assert_ne!(first.ranges(), later.ranges());
    }

    #[test]
    fn a_short_scenario_ends_the_script_at_its_goal() {
        let scenario = map::scenario::load("small").unwrap();
        let script = SensorScript::record(&scenario, 100_000).unwrap();
        assert!(!script.is_empty());
        assert!(script.len() < 100_000);
    }
}
