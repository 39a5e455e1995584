//! The driver process: the simulated robot. It publishes the sensors and the ground truth of
//! every tick and applies the composer's commands, in lockstep (the next tick once the command
//! of this one has arrived) or in real time (every 50 ms on an absolute grid, with a deadman that
//! stops the robot when commands stop coming).
//!
//! The ground-truth metrics (trajectory hash, wrong-corridor entries) are computed here, from the
//! true pose, exactly as the in-process engine computes them, and travel in the `PoseFrame`.

use super::composer::late_ns;
use super::{Mode, NodeArgs, POLL, Status};
use anyhow::Context;
use driver_sim::Plant;
use frames::{
    ActiveSetFrame, LandmarkId, ModuleControlFrame, MotorCommand, NodeState, PoseFrame,
    RecordProgressFrame, SensorFrame, Tick,
};
use ipc::{IpcNode, PeriodicTimer, Publisher, Subscriber, Topic, WaitOutcome, Waiter, topics};
use map::scenario::Scenario;
use mission::engine::tracker_for;
use mission::metrics::{CorridorTracker, TrajectoryHash};
use std::time::Instant;

/// Real time: with no command newer than this many ticks, the robot stops (deadman).
pub const DEADMAN_TICKS: u64 = 3;

/// Forward motion with an Avoid frame older than this (ticks) is an unsafe command.
pub const AVOID_MAX_AGE_TICKS: u64 = 2;

/// Lockstep with a recorder: the driver observes tick k only once the recorder has written tick
/// k - this. Half the recorder's buffer ([`ipc::RECORDER_BUFFER`]), so that however long the
/// recorder is held up (or restarted: the publishers' history refills it), no frame it has to
/// write is overwritten before it reads it.
pub const RECORDER_WINDOW_TICKS: u64 = ipc::RECORDER_BUFFER as u64 / 2;

struct Driver {
    plant: Plant,
    tracker: CorridorTracker,
    hash: TrajectoryHash,
    sensors: Publisher<SensorFrame>,
    pose: Publisher<PoseFrame>,
    commands: Subscriber<MotorCommand>,
    control_sub: Subscriber<ModuleControlFrame>,
    control: ModuleControlFrame,
    avoid: Subscriber<frames::PotentialFrame>,
    avoid_tick: Option<Tick>,
    unsafe_commands: u32,
    waiter: Waiter,
    generation: u32,
    sequence: u64,
    /// Lockstep with a recorder: its progress, and the newest tick it has written.
    recorder: Option<(Subscriber<RecordProgressFrame>, Option<Tick>)>,
    /// The supervisor's active sets: the go, and in lockstep the mission's end.
    active: Subscriber<ActiveSetFrame>,
    /// Lockstep: the tick from which the mission has finished (its last set's effective tick).
    finished_from: Option<Tick>,
}

pub(super) fn run(
    node: &IpcNode,
    args: &NodeArgs,
    scenario: &Scenario,
    status: &mut Status,
) -> anyhow::Result<()> {
    let plant = scenario
        .plant(args.seed)
        .context("building the simulated robot")?;
    let mut driver = Driver {
        plant,
        tracker: tracker_for(&scenario.layout),
        hash: TrajectoryHash::default(),
        sensors: node.publisher(topics::SENSORS)?,
        pose: node.publisher(topics::POSE)?,
        commands: node.subscriber(topics::COMMAND)?,
        control_sub: node.subscriber(topics::CONTROL)?,
        control: ModuleControlFrame::default(),
        avoid: node.subscriber(topics::potential(frames::ModuleId::AVOID))?,
        avoid_tick: None,
        unsafe_commands: 0,
        waiter: node.waiter(&[
            Topic::Command,
            Topic::ActiveSet,
            Topic::Control,
            Topic::RecordProgress,
        ])?,
        generation: args.generation,
        sequence: 0,
        recorder: if args.wait_for_recorder && args.mode == Mode::Lockstep {
            Some((node.subscriber(topics::RECORD_PROGRESS)?, None))
        } else {
            None
        },
        active: node.subscriber(topics::ACTIVE_SET)?,
        finished_from: None,
    };
    status.publish(NodeState::Ready);
    // The supervisor's first active set is the go: every process is up by then. In real time
    // its stamp is the run's tick 0.
    let Some(go) = super::wait_for_go(&driver.active, &driver.waiter, status)? else {
        return Ok(());
    };
    status.publish(NodeState::Running);
    let mut ports: Vec<&dyn ipc::Connect> = vec![
        &driver.active,
        &driver.sensors,
        &driver.pose,
        &driver.commands,
        &driver.control_sub,
        &driver.avoid,
    ];
    if let Some((progress, _)) = &driver.recorder {
        ports.push(progress);
    }
    super::connect_before_the_first_tick(status, &ports);
    drop(ports);
    match args.mode {
        Mode::Lockstep => driver.lockstep(args, scenario.max_steps, status),
        Mode::Realtime => driver.realtime(super::start_ns(args, &go), node, status),
    }
}

impl Driver {
    /// Applies `command` for `dt_s`, judging it first: forward motion while Avoid's latest frame
    /// is missing or more than two ticks old is an unsafe command (the composer should never
    /// send one; this checks it independently).
    fn apply(&mut self, command: &MotorCommand, dt_s: f64) {
        let mut frame = frames::PotentialFrame::empty(frames::ModuleId::AVOID, self.plant.grid());
        if self.avoid.latest_into(&mut frame) {
            self.avoid_tick = Some(frame.header.tick);
        }
        let avoid_fresh = self
            .avoid_tick
            .is_some_and(|t| t + AVOID_MAX_AGE_TICKS >= command.header.tick);
        if command.v_cm_s > 0.0 && !avoid_fresh {
            self.unsafe_commands += 1;
        }
        self.plant.step(command, dt_s);
    }

    /// Records the true pose of `tick` and publishes the ground truth, then the sensors.
    fn observe(&mut self, tick: Tick, stamp_ns: u64) -> anyhow::Result<()> {
        self.control_sub.latest_into(&mut self.control);
        let pose = self.plant.pose();
        self.hash
            .push(pose.position.x, pose.position.y, pose.heading_rad);
        self.tracker.update(pose.position, leg(&self.control));
        let mut truth = self.plant.pose_frame(tick);
        truth.trajectory_hash = self.hash.value();
        truth.wrong_corridor_entries = self.tracker.wrong_entries();
        truth.unsafe_commands = self.unsafe_commands;
        let mut sensors = self.plant.sense(tick);
        for header in [&mut truth.header, &mut sensors.header] {
            header.generation = self.generation;
            header.sequence = self.sequence;
            header.stamp_ns = stamp_ns;
        }
        self.sequence += 1;
        self.pose.publish(&truth).context("publishing the pose")?;
        self.sensors
            .publish(&sensors)
            .context("publishing the sensors")?;
        Ok(())
    }

    /// Lockstep: observe tick k, wait for command k, step; after the step limit, observe the
    /// last pose and idle until stopped (so the supervisor reads exactly that pose).
    fn lockstep(
        &mut self,
        args: &NodeArgs,
        max_steps: u64,
        status: &mut Status,
    ) -> anyhow::Result<()> {
        let timeout = std::time::Duration::from_millis(args.timeout_ms);
        let mut command = MotorCommand::default();
        let mut received = false;
        for tick in 0.. {
            if !self.wait_for_recorder(tick, status)? {
                return Ok(());
            }
            if self.mission_finished_by(tick) {
                // The goal's tick was the last: stop at this tick's boundary, every peer
                // answered, so that no process ticks on while its peers leave (iceoryx2 would
                // update a ticking one's connections, allocating in its loop).
                return self.idle_until_stopped(status);
            }
            self.observe(tick, self.plant.tick_period().stamp_ns(tick))?;
            if tick >= max_steps {
                return self.idle_until_stopped(status);
            }
            let asked = Instant::now();
            let mut fault_counted = false;
            let mut spin = args.spin();
            loop {
                received |= self.commands.latest_into(&mut command);
                if received && command.header.tick == tick {
                    break;
                }
                if spin.again() {
                    continue;
                }
                if let WaitOutcome::TerminationRequested = self.waiter.wait(POLL)? {
                    return Ok(());
                }
                status.heartbeat();
                // Restarted modules get this tick's sensors only once we send again or update
                // our connections: in lockstep nothing is sent while we wait.
                let _ = self.sensors.update_connections();
                if !fault_counted && asked.elapsed() > timeout {
                    status.counters().faults += 1;
                    fault_counted = true;
                }
            }
            self.apply(&command, self.plant.tick_period().seconds());
            status.tick(tick);
        }
        Ok(())
    }

    /// Lockstep, the run over: waits, reporting, until termination is requested.
    fn idle_until_stopped(&self, status: &mut Status) -> anyhow::Result<()> {
        while !matches!(self.waiter.wait(POLL)?, WaitOutcome::TerminationRequested) {
            status.heartbeat();
        }
        Ok(())
    }

    /// Lockstep: whether the mission has finished by `tick` (the supervisor's set that says so
    /// is in force from its effective tick).
    fn mission_finished_by(&mut self, tick: Tick) -> bool {
        let finished_from = &mut self.finished_from;
        self.active.drain(|set| {
            if set.finished != 0 {
                finished_from.get_or_insert(set.effective_tick);
            }
        });
        finished_from.is_some_and(|from| from <= tick)
    }

    /// Lockstep with a recorder: waits until it has written tick `tick` -
    /// [`RECORDER_WINDOW_TICKS`]. False when termination was requested meanwhile.
    fn wait_for_recorder(&mut self, tick: Tick, status: &mut Status) -> anyhow::Result<bool> {
        let Some((progress, written)) = &mut self.recorder else {
            return Ok(true);
        };
        loop {
            if let Some(frame) = progress.latest()
                && frame.written > 0
            {
                *written = Some(frame.header.tick);
            }
            if tick < RECORDER_WINDOW_TICKS
                || written.is_some_and(|w| w + RECORDER_WINDOW_TICKS >= tick)
            {
                return Ok(true);
            }
            if let WaitOutcome::TerminationRequested = self.waiter.wait(POLL)? {
                return Ok(false);
            }
            status.heartbeat();
            // A restarted recorder gets the history once the publishers send or update.
            let _ = self.sensors.update_connections();
            let _ = self.pose.update_connections();
        }
    }

    fn realtime(
        &mut self,
        start_ns: u64,
        node: &IpcNode,
        status: &mut Status,
    ) -> anyhow::Result<()> {
        let period = self.plant.tick_period();
        let mut timer = PeriodicTimer::starting_at(start_ns, period.ns());
        let mut command = MotorCommand::default();
        let mut have_command = false;
        loop {
            let wake = timer.wait();
            if node.termination_requested() {
                return Ok(());
            }
            let tick = wake.index;
            if tick > 0 {
                have_command |= self.commands.latest_into(&mut command);
                let fresh = have_command && command.header.tick + DEADMAN_TICKS >= tick;
                let applied = if fresh {
                    command
                } else {
                    MotorCommand::default()
                };
                let dt = period.ticks_seconds(wake.skipped + 1);
                self.apply(&applied, dt);
            }
            self.observe(tick, ipc::monotonic_ns())?;
            let counters = status.counters();
            counters.skipped_periods += wake.skipped;
            counters.max_lateness_ns = counters.max_lateness_ns.max(wake.lateness_ns);
            if wake.lateness_ns > late_ns(period) {
                counters.deadline_misses += 1;
            }
            status.tick(tick);
        }
    }
}

/// The leg the mission is on, from its module control: (the landmark left, the one aimed at).
fn leg(control: &ModuleControlFrame) -> (LandmarkId, LandmarkId) {
    let index = control.path_index as usize;
    let from = control
        .path()
        .get(index.wrapping_sub(1))
        .copied()
        .unwrap_or(LandmarkId::NONE);
    (from, control.next_landmark)
}
