//! The process roles of a run: `pfnav node driver|avoid|compass|mapnavi|composer|recorder|bridge
//! ...`, each a thin loop over the pure libraries (driver-sim's plant, the modules, the
//! composer's `TickComposer`, the record crate's writer and Foxglove view) and the `ipc` crate.
//! The supervisor (`crate::supervisor`) starts them. The recorder and the bridge only subscribe:
//! the run does not wait for them (but a lockstep driver for the recorder's progress).
//!
//! Every role loads the same scenario from the same spec (a built-in name or a file), so every
//! process of a run works on identical inputs; the seed, the method and the timing mode come on
//! the command line.

use anyhow::Context;
use frames::{FrameHeader, NodeState, NodeStatusFrame, Tick};
use ipc::{IpcNode, Publisher, RunId, topics};
use map::scenario;
use mission::registry::Registry;
use modules::Behaviour;
use std::process::ExitCode;

use crate::role::Role;
use std::time::Duration;

mod args;
pub mod bridge;
mod composer;
mod driver;
mod driver_ros2;
mod foxglove;
mod module;
mod recorder;
mod ros2_bridge;
pub mod standby;

pub use args::{FlagSpec, NodeArgs, RUN_ARGUMENTS, ValueKind};
pub use composer::{Compose, DEFAULT_COMPOSE_DEADLINE_MS, FORMER_FIXED_OFFSET_MS, ModulePolicyArg};
pub use driver::{AVOID_MAX_AGE_TICKS, DEADMAN_TICKS};
pub use driver_ros2::{Heading, Robot, SCAN_MAX_AGE_LIMIT_TICKS, SCAN_MAX_AGE_TICKS};
pub use foxglove::{
    DEFAULT_ADDR as FOXGLOVE_DEFAULT_ADDR, parse_addr as parse_foxglove_addr,
    serve as serve_foxglove,
};
pub use ros2_bridge::publish_notice as publish_ros2_notice;
pub use ros2_dds::domain_id_from_env as ros2_domain_id;

/// Every process publishes its status at least this often while it lives, ns (a heartbeat for
/// the supervisor's watchdog: a process silent for longer than its watchdog limit is hung or
/// stopped).
pub const HEARTBEAT_NS: u64 = 100_000_000;

/// How a run keeps time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Mode {
    /// Each tick advances as soon as every module has answered it: reproducible, full speed.
    Lockstep,
    /// 50 ms wall-clock ticks on an absolute-time grid.
    Realtime,
}

impl NodeArgs {
    /// The spin before blocking of this process's waits ([`ipc::Spin`]): `--spin-us` in
    /// lockstep, none in real time.
    pub(crate) fn spin(&self) -> ipc::Spin {
        let us = match self.mode {
            Mode::Lockstep => self.spin_us,
            Mode::Realtime => 0,
        };
        ipc::Spin::new(Duration::from_micros(us))
    }
}

/// Runs `pfnav node ...` with the built-in modules.
pub fn main(args: NodeArgs) -> anyhow::Result<ExitCode> {
    main_with(args, &Registry::builtin())
}

/// Runs `pfnav node ...`, a module role built by `registry` from the scenario's declaration of
/// its slot (the same registry the program's in-process engine uses: `pfnav::cli::main_with`).
pub fn main_with(args: NodeArgs, registry: &Registry) -> anyhow::Result<ExitCode> {
    serve(args, |node, args, scenario, status| match args.role {
        Role::Driver => match args.robot {
            Robot::Sim => driver::run(node, args, scenario, status),
            Robot::Ros2 => driver_ros2::run(node, args, scenario, status),
        },
        Role::Composer => composer::run(node, args, scenario, status),
        Role::Avoid | Role::Compass | Role::Mapnavi | Role::Module => {
            let behaviour = module_of(args, scenario, registry)?;
            module::run(node, args, behaviour, status)
        }
        Role::Recorder => recorder::run(node, args, scenario, status),
        Role::Foxglove => foxglove::run(node, args, scenario, status),
        Role::Bridge => bridge::run(node, args, status),
        Role::Ros2 => ros2_bridge::run(node, args, scenario, status),
    })
}

/// A module process around `behaviour`: the whole node protocol (the scenario, the ports, ready,
/// the generation on every frame, module control, status and heartbeat, the end), for a program
/// of one's own that a launch description starts as a module's `command` (it is given the run's
/// arguments, [`NodeArgs`], after its own). The module's slot is `behaviour.id()`.
pub fn run_module(args: NodeArgs, behaviour: Box<dyn Behaviour>) -> anyhow::Result<ExitCode> {
    serve(args, |node, args, _, status| {
        module::run(node, args, behaviour, status)
    })
}

/// The module `args` plays: the built-in role's slot, or `--slot`, as the scenario declares it.
fn module_of(
    args: &NodeArgs,
    scenario: &scenario::Scenario,
    registry: &Registry,
) -> anyhow::Result<Box<dyn Behaviour>> {
    let slot = match args.role.builtin_module() {
        Some(slot) => slot,
        None => frames::ModuleId(args.slot.context("a module process needs --slot")?),
    };
    let decl = scenario.module_sets.by_slot(slot).with_context(|| {
        format!(
            "scenario {} declares no module in slot {} ([[mission.modules]])",
            scenario.origin, slot.0
        )
    })?;
    Ok(registry.build(scenario, decl)?)
}

/// The frame of every role: the log lines, the parent-death signal, scheduling, the scenario,
/// the node and its status, `body`, and the status and exit code its result gives.
fn serve(
    args: NodeArgs,
    body: impl FnOnce(&IpcNode, &NodeArgs, &scenario::Scenario, &mut Status) -> anyhow::Result<()>,
) -> anyhow::Result<ExitCode> {
    // A node never outlives its supervisor.
    tracing::info!(
        role = args.role.as_str(),
        generation = args.generation,
        pid = std::process::id(),
        run = %args.run_id,
        mode = ?args.mode,
        "started"
    );
    if let Err(error) = ipc::set_parent_death_signal(libc::SIGKILL) {
        tracing::warn!(%error, "no parent-death signal");
    }
    apply_scheduling(&args);
    let scenario = scenario::load(&args.scenario)
        .with_context(|| format!("loading scenario {:?}", args.scenario))?;
    let run = RunId::new(&args.run_id).context("--run-id")?;
    let kind = if args.standby { "-standby" } else { "" };
    let node = IpcNode::create(
        &run,
        &format!("{}{kind}-{}", args.role.as_str(), args.generation),
    )
    .context("creating the iceoryx2 node")?;
    let mut status = Status::open(&node, &args)?;
    tracing::debug!(scenario = %scenario.name, "node created, scenario loaded");
    let result = body(&node, &args, &scenario, &mut status);
    match result {
        Ok(()) => {
            status.publish(NodeState::Exiting);
            let counters = status.counters();
            tracing::info!(
                ticks = counters.ticks,
                deadline_misses = counters.deadline_misses,
                faults = counters.faults,
                "ended"
            );
            Ok(ExitCode::SUCCESS)
        }
        Err(error) => {
            status.publish(NodeState::Failed);
            tracing::error!("failed: {error:#}");
            Err(error)
        }
    }
}

fn apply_scheduling(args: &NodeArgs) {
    if !args.cpus.is_empty() {
        match ipc::set_affinity(&args.cpus) {
            Ok(()) => tracing::debug!(cpus = ?args.cpus, "pinned"),
            Err(error) => tracing::warn!(cpus = ?args.cpus, %error, "CPU affinity refused"),
        }
    }
    // Lockstep has no deadline: a real-time priority there would only take the CPUs from other
    // work (other runs, the tests beside it) without making any tick more punctual.
    if args.mode != Mode::Realtime {
        return;
    }
    let fifo = args.priority > 0
        && match ipc::set_fifo_priority(args.priority) {
            Ok(()) => {
                tracing::debug!(priority = args.priority, "SCHED_FIFO");
                true
            }
            Err(error) => {
                tracing::warn!(
                    priority = args.priority,
                    %error,
                    slice_us = NORMAL_SLICE_NS / 1_000,
                    "SCHED_FIFO priority refused: running under the normal scheduler, with a \
                     short time slice"
                );
                false
            }
        };
    if !fifo {
        match ipc::set_normal_slice(NORMAL_SLICE_NS) {
            Ok(()) => tracing::debug!(slice_us = NORMAL_SLICE_NS / 1_000, "normal scheduler"),
            Err(error) => tracing::warn!(%error, "a short time slice refused"),
        }
    }
    if args.priority > 0
        && let Err(error) = ipc::lock_memory()
    {
        tracing::warn!(%error, "mlockall refused");
    }
}

/// Real time under the normal scheduler (a priority of 0, or SCHED_FIFO refused): each process's
/// time slice, ns. The default slice (about 3 ms) lets a CPU-bound neighbour run on for up to
/// that long after a module or the composer wakes; a short one lets the woken process preempt
/// it at once (EEVDF's earlier deadline). Module and composer work per tick is tens of µs.
pub const NORMAL_SLICE_NS: u64 = 200_000;

/// A process's status reports to the supervisor.
pub(crate) struct Status {
    publisher: Publisher<NodeStatusFrame>,
    frame: NodeStatusFrame,
    last_publish_ns: u64,
    /// The process's allocation count at the end of its first tick, from which the loop's are
    /// counted (`None` before that, or when the binary does not count).
    allocations_at_first_tick: Option<u64>,
}

impl Status {
    fn open(node: &IpcNode, args: &NodeArgs) -> anyhow::Result<Self> {
        let publisher = node
            .publisher::<NodeStatusFrame>(topics::STATUS)
            .context("opening the status topic")?;
        let module = match (args.role, args.role.builtin_module()) {
            (_, Some(slot)) => slot.0,
            (Role::Module, None) => args.slot.unwrap_or(0xFF),
            _ => 0xFF,
        };
        let mut status = Self {
            publisher,
            frame: NodeStatusFrame {
                header: FrameHeader {
                    generation: args.generation,
                    ..FrameHeader::default()
                },
                role: args.role.code(),
                module,
                pid: std::process::id(),
                allocations_counted: u8::from(ipc::allocation_count().is_some()),
                standby: u8::from(args.standby),
                ..NodeStatusFrame::default()
            },
            last_publish_ns: 0,
            allocations_at_first_tick: None,
        };
        status.publish(NodeState::Starting);
        Ok(status)
    }

    /// Publishes `state` now.
    pub(crate) fn publish(&mut self, state: NodeState) {
        self.frame.state = state.code();
        self.frame.header.stamp_ns = ipc::monotonic_ns();
        self.frame.header.sequence += 1;
        self.last_publish_ns = self.frame.header.stamp_ns;
        // A lost status report is harmless: the next one says the same and more.
        let _ = self.publisher.publish(&self.frame);
    }

    /// Publishes `Running` with the counters if the last report is older than
    /// [`HEARTBEAT_NS`]. Every role calls it once at the end of each tick's work, so the
    /// allocations between two calls are one loop iteration's (read here: one atomic load).
    pub(crate) fn tick(&mut self, tick: Tick) {
        self.frame.header.tick = tick;
        self.frame.ticks += 1;
        if let Some(now) = ipc::allocation_count() {
            match self.allocations_at_first_tick {
                None => self.allocations_at_first_tick = Some(now),
                Some(first) => {
                    self.frame.loop_ticks += 1;
                    self.frame.loop_allocations = now - first;
                }
            }
        }
        if self.heartbeat_due() {
            self.publish(NodeState::Running);
        }
    }

    /// Publishes the current state again if the last report is older than [`HEARTBEAT_NS`]:
    /// every wait loop calls it, so that a process that waits is told apart from a hung one.
    pub(crate) fn heartbeat(&mut self) {
        if self.heartbeat_due() {
            let state = NodeState::from_code(self.frame.state).unwrap_or(NodeState::Running);
            self.publish(state);
        }
    }

    fn heartbeat_due(&self) -> bool {
        ipc::monotonic_ns().saturating_sub(self.last_publish_ns) > HEARTBEAT_NS
    }

    /// The status port, to connect before the first tick ([`connect_before_the_first_tick`]).
    pub(crate) fn port(&self) -> &dyn ipc::Connect {
        &self.publisher
    }

    /// The counters, to update.
    pub(crate) fn counters(&mut self) -> &mut NodeStatusFrame {
        &mut self.frame
    }
}

/// How long roles wait in one call before re-checking: for termination, and in lockstep for
/// frames a restarted peer receives without a notification (history), which bounds how long a
/// lockstep restart stalls the run.
pub(crate) const POLL: Duration = Duration::from_millis(20);

/// Waits for the supervisor's first active set, the go of the run, republishing `Ready` while
/// waiting. `None` when termination was requested first.
pub(crate) fn wait_for_go(
    active: &ipc::Subscriber<frames::ActiveSetFrame>,
    waiter: &ipc::Waiter,
    status: &mut Status,
) -> anyhow::Result<Option<frames::ActiveSetFrame>> {
    loop {
        if let Some(set) = active.latest() {
            tracing::debug!(epoch = set.epoch, start_ns = set.header.stamp_ns, "go");
            return Ok(Some(set));
        }
        if let ipc::WaitOutcome::TerminationRequested = waiter.wait(POLL)? {
            return Ok(None);
        }
        status.heartbeat();
    }
}

/// Connects every port of a role to every peer before its first tick, once the peers are known to
/// be there: the supervisor sends the go (the first active set, which reaches the modules as
/// the driver's first sensor frame) only once every process of the run has opened its ports and
/// reported ready, so a port connected now makes no connection, and no allocation, in the loop.
/// Only a process that opens its ports later (a restarted generation, a tool joining the run)
/// is connected to in the loop, at its peers' next send or receive.
pub(crate) fn connect_before_the_first_tick(status: &Status, ports: &[&dyn ipc::Connect]) {
    let failed = ipc::connect_all(ports) + ipc::connect_all(&[status.port()]);
    if failed > 0 {
        tracing::warn!(failed, "ports not connected before the first tick");
    }
}

/// Real time: tick 0 of the run, from the command line (a restarted process) or from the go.
pub(crate) fn start_ns(args: &NodeArgs, go: &frames::ActiveSetFrame) -> u64 {
    if args.start_ns != 0 {
        args.start_ns
    } else {
        go.header.stamp_ns
    }
}

/// The wall clock (Unix ns) of tick 0: from the command line (a restarted process), else in
/// real time the go's CLOCK_MONOTONIC tick 0 carried over to CLOCK_REALTIME, and in lockstep the
/// time of the go (tick 0 follows at once).
pub(crate) fn start_unix_ns(args: &NodeArgs, go: &frames::ActiveSetFrame) -> u64 {
    if args.start_unix_ns != 0 {
        return args.start_unix_ns;
    }
    let now_unix = ipc::realtime_ns();
    match args.mode {
        Mode::Lockstep => now_unix,
        Mode::Realtime => {
            let now = ipc::monotonic_ns();
            let start = start_ns(args, go);
            if start >= now {
                now_unix + (start - now)
            } else {
                now_unix.saturating_sub(now - start)
            }
        }
    }
}
