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
use mission::engine::RunMethod;
use mission::registry::Registry;
use modules::Behaviour;
use std::ffi::OsString;
use std::process::ExitCode;

use crate::role::Role;
use std::time::Duration;

pub mod bridge;
mod composer;
mod driver;
mod foxglove;
mod module;
mod recorder;
pub mod standby;

pub use composer::{Compose, DEFAULT_COMPOSE_DEADLINE_MS, FORMER_FIXED_OFFSET_MS, ModulePolicyArg};
pub use driver::{AVOID_MAX_AGE_TICKS, DEADMAN_TICKS};
pub use foxglove::{
    DEFAULT_ADDR as FOXGLOVE_DEFAULT_ADDR, parse_addr as parse_foxglove_addr,
    serve as serve_foxglove,
};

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

/// Arguments every role takes. The supervisor and the bench write them with
/// [`NodeArgs::to_args`], the one place that turns them into a command line, so a flag added
/// here cannot be forgotten by one of them (a unit test parses `to_args` back).
#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct NodeArgs {
    /// The role to play.
    #[arg(value_enum)]
    pub role: Role,
    /// The run's id: every service name and shared-memory file of the run carries it.
    #[arg(long)]
    pub run_id: String,
    /// The scenario, as given to `pfnav run`.
    #[arg(long)]
    pub scenario: String,
    /// Seed of every noise source.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Decision-making method (the composer uses it).
    #[arg(long, default_value = "pf")]
    pub method: RunMethod,
    /// Timing mode.
    #[arg(long, value_enum, default_value = "lockstep")]
    pub mode: Mode,
    /// This process's generation: 0 on the first start, +1 on each restart.
    #[arg(long, default_value_t = 0)]
    pub generation: u32,
    /// Real time: CLOCK_MONOTONIC ns of tick 0 (the supervisor's choice, shared by all roles).
    #[arg(long, default_value_t = 0)]
    pub start_ns: u64,
    /// The wall clock (Unix ns) of tick 0, for a restarted process (0: from the go).
    #[arg(long, default_value_t = 0)]
    pub start_unix_ns: u64,
    /// CPUs to pin this process to.
    #[arg(long, value_delimiter = ',')]
    pub cpus: Vec<usize>,
    /// SCHED_FIFO priority (1-99) in real time; 0 keeps the normal scheduler (always in
    /// lockstep).
    #[arg(long, default_value_t = 0)]
    pub priority: i32,
    /// Module only: the slot of the scenario's module to play (`[[mission.modules]]`).
    #[arg(long)]
    pub slot: Option<u8>,
    /// Composer only: one module's staleness policy, `SLOT:MAX_AGE_TICKS:drop|stop`.
    #[arg(long = "module")]
    pub modules: Vec<ModulePolicyArg>,
    /// Recorder only: record every tick to this file (a restarted recorder appends to it).
    #[arg(long, value_name = "FILE")]
    pub record: Option<std::path::PathBuf>,
    /// Driver only, lockstep: a recorder records the run; never get more than
    /// `driver::RECORDER_WINDOW_TICKS` ahead of what it has written.
    #[arg(long)]
    pub wait_for_recorder: bool,
    /// Foxglove bridge only: the address to serve Foxglove's WebSocket protocol on, HOST:PORT.
    #[arg(long, value_name = "HOST:PORT")]
    pub foxglove: Option<String>,
    /// Composer, real time: compose each tick on the modules' answers (at the latest at the
    /// deadline), or at the deadline only.
    #[arg(long, value_enum, default_value = "on-answers")]
    pub compose: Compose,
    /// Composer, real time: the deadline after each sensor frame, ms (1-45).
    #[arg(long, default_value_t = DEFAULT_COMPOSE_DEADLINE_MS,
          value_parser = clap::value_parser!(u64).range(1..=45))]
    pub compose_deadline_ms: u64,
    /// Modules: run as the module's hot standby (follow the primary's input log in shadow,
    /// take over when the supervisor promotes this generation); needs `--input-log-fd`.
    #[arg(long, requires = "input_log_fd")]
    pub standby: bool,
    /// Modules with a standby: the descriptor of the module's input log (the supervisor's).
    #[arg(long, value_name = "FD")]
    pub input_log_fd: Option<i32>,
    /// Lockstep: how long to wait for an input before counting a fault, ms.
    #[arg(long, default_value_t = 2000)]
    pub timeout_ms: u64,
    /// Lockstep: how long a waiting process re-checks its input, giving the CPU away on every
    /// round (`sched_yield`), before it blocks, µs; 0 blocks at once. Real time never spins.
    #[arg(long, default_value_t = 0)]
    pub spin_us: u64,
    /// The bridge between hosts: its run, topics and endpoints.
    #[command(flatten)]
    pub bridge: bridge::BridgeArgs,
}

/// `pfnav node`'s arguments as a command of their own, for [`NodeArgs::new`] and the tests that
/// parse [`NodeArgs::to_args`] back.
#[derive(Debug, clap::Parser)]
#[command(name = "node")]
struct NodeCommand {
    #[command(flatten)]
    args: NodeArgs,
}

impl NodeArgs {
    /// A process of `role` in run `run_id` on `scenario` with every other argument at its
    /// default: clap's, parsed here, so the defaults are written once, on the fields above.
    pub fn new(role: Role, run_id: &str, scenario: &str) -> Self {
        let argv: [OsString; 4] = [
            "node".into(),
            role.as_str().into(),
            format!("--run-id={run_id}").into(),
            format!("--scenario={scenario}").into(),
        ];
        <NodeCommand as clap::Parser>::try_parse_from(argv)
            .expect("a role, a run id and a scenario are all pfnav node needs")
            .args
    }

    /// The command line of `pfnav node` for these arguments, after `node`: the role, then
    /// [`NodeArgs::to_run_args`].
    pub fn to_args(&self) -> Vec<OsString> {
        let mut args = vec![OsString::from(self.role.as_str())];
        args.extend(self.to_run_args());
        args
    }

    /// The flags of these arguments, without the role: what a launch entry's `command` (a
    /// module program of the user's own) is given after its own arguments. The run's arguments
    /// (`--run-id`, `--scenario`, `--seed`, `--method`, `--mode`, `--generation`, `--priority`,
    /// `--start-ns`, `--start-unix-ns`) are always written, since such a program may parse them
    /// with defaults of its own (the Python kit's `parse_args` knows only those and `--cpus`);
    /// the others only when they differ from their default, as the roles that need them take
    /// them.
    pub fn to_run_args(&self) -> Vec<OsString> {
        // Every field, so that a new one does not compile until it is written below.
        let Self {
            role: _,
            run_id,
            scenario,
            seed,
            method,
            mode,
            generation,
            start_ns,
            start_unix_ns,
            cpus,
            priority,
            slot,
            modules,
            record,
            wait_for_recorder,
            foxglove,
            compose,
            compose_deadline_ms,
            standby,
            input_log_fd,
            timeout_ms,
            spin_us,
            bridge,
        } = self;
        let defaults = Self::new(self.role, run_id, scenario);
        let mut args: Vec<OsString> = Vec::new();
        let mut flag = |name: &str, value: &dyn AsRef<std::ffi::OsStr>| {
            args.push(format!("--{name}").into());
            args.push(value.as_ref().to_owned());
        };
        flag("run-id", run_id);
        flag("scenario", scenario);
        flag("seed", &seed.to_string());
        flag("method", &method.name());
        flag("mode", &value_name(*mode));
        flag("generation", &generation.to_string());
        flag("priority", &priority.to_string());
        flag("start-ns", &start_ns.to_string());
        flag("start-unix-ns", &start_unix_ns.to_string());
        if let Some(fd) = input_log_fd {
            flag("input-log-fd", &fd.to_string());
        }
        if *spin_us != defaults.spin_us {
            flag("spin-us", &spin_us.to_string());
        }
        if !cpus.is_empty() {
            let cpus: Vec<String> = cpus.iter().map(ToString::to_string).collect();
            flag("cpus", &cpus.join(","));
        }
        if let Some(slot) = slot {
            flag("slot", &slot.to_string());
        }
        for policy in modules {
            flag("module", &policy.to_string());
        }
        if *compose != defaults.compose {
            flag("compose", &value_name(*compose));
        }
        if *compose_deadline_ms != defaults.compose_deadline_ms {
            flag("compose-deadline-ms", &compose_deadline_ms.to_string());
        }
        if let Some(path) = record {
            flag("record", path);
        }
        if let Some(addr) = foxglove {
            flag("foxglove", addr);
        }
        if *timeout_ms != defaults.timeout_ms {
            flag("timeout-ms", &timeout_ms.to_string());
        }
        args.extend(bridge.to_args());
        for (set, name) in [
            (*standby, "--standby"),
            (*wait_for_recorder, "--wait-for-recorder"),
        ] {
            if set {
                args.push(name.into());
            }
        }
        args
    }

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

/// The name clap gives `value` on the command line.
fn value_name(value: impl clap::ValueEnum) -> String {
    value
        .to_possible_value()
        .expect("no value of ours is hidden from the command line")
        .get_name()
        .to_owned()
}

/// Runs `pfnav node ...` with the built-in modules.
pub fn main(args: NodeArgs) -> anyhow::Result<ExitCode> {
    main_with(args, &Registry::builtin())
}

/// Runs `pfnav node ...`, a module role built by `registry` from the scenario's declaration of
/// its slot (the same registry the program's in-process engine uses: `pfnav::cli::main_with`).
pub fn main_with(args: NodeArgs, registry: &Registry) -> anyhow::Result<ExitCode> {
    serve(args, |node, args, scenario, status| match args.role {
        Role::Driver => driver::run(node, args, scenario, status),
        Role::Composer => composer::run(node, args, scenario, status),
        Role::Avoid | Role::Compass | Role::Mapnavi | Role::Module => {
            let behaviour = module_of(args, scenario, registry)?;
            module::run(node, args, behaviour, status)
        }
        Role::Recorder => recorder::run(node, args, scenario, status),
        Role::Foxglove => foxglove::run(node, args, scenario, status),
        Role::Bridge => bridge::run(node, args, status),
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
    if args.priority > 0 && args.mode == Mode::Realtime {
        match ipc::set_fifo_priority(args.priority) {
            Ok(()) => tracing::debug!(priority = args.priority, "SCHED_FIFO"),
            Err(error) => tracing::warn!(
                priority = args.priority,
                %error,
                "SCHED_FIFO priority refused: running under the normal scheduler"
            ),
        }
        if let Err(error) = ipc::lock_memory() {
            tracing::warn!(%error, "mlockall refused");
        }
    }
}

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

#[cfg(test)]
mod tests {
    use super::*;
    use ::composer::{OnStale, StalenessPolicy};
    use frames::ModuleId;

    fn parse(argv: Vec<OsString>) -> NodeArgs {
        let mut full = vec![OsString::from("node")];
        full.extend(argv);
        <NodeCommand as clap::Parser>::try_parse_from(full)
            .unwrap_or_else(|e| panic!("{e}"))
            .args
    }

    /// Every field away from its default, so that a flag `to_args` forgot, or wrote in a form
    /// clap does not read back, changes what parses.
    fn every_field_set() -> NodeArgs {
        NodeArgs {
            role: Role::Module,
            run_id: "r42".into(),
            scenario: "mission/map/scenarios/x y.toml".into(),
            seed: 7,
            method: RunMethod::PmfOr,
            mode: Mode::Realtime,
            generation: 3,
            start_ns: 11,
            start_unix_ns: 13,
            cpus: vec![0, 2],
            priority: 70,
            slot: Some(5),
            modules: vec![
                ModulePolicyArg {
                    module: ModuleId::AVOID,
                    policy: StalenessPolicy {
                        max_age_ticks: 2,
                        on_stale: OnStale::Stop,
                    },
                },
                ModulePolicyArg {
                    module: ModuleId(5),
                    policy: StalenessPolicy {
                        max_age_ticks: 4,
                        on_stale: OnStale::Drop,
                    },
                },
            ],
            record: Some("/tmp/run 1.pfrec".into()),
            wait_for_recorder: true,
            foxglove: Some("127.0.0.1:8765".into()),
            compose: Compose::FixedOffset,
            compose_deadline_ms: 25,
            standby: true,
            input_log_fd: Some(9),
            timeout_ms: 500,
            spin_us: 200,
            bridge: bridge::BridgeArgs {
                bridge_run: Some("demo".into()),
                exports: vec![
                    bridge::TopicArg(ipc::Topic::Control),
                    bridge::TopicArg(ipc::Topic::Sensors),
                ],
                imports: vec![bridge::TopicArg(ipc::Topic::Potential(ModuleId(2)))],
                listen: vec!["tcp/127.0.0.1:7447".into()],
                connect: vec!["tcp/10.0.0.2:7447".into(), "tcp/10.0.0.3:7447".into()],
                no_scouting: true,
            },
        }
    }

    #[test]
    fn to_args_parses_back_to_the_same_arguments_with_every_field_set() {
        let args = every_field_set();
        let defaults = NodeArgs::new(Role::Driver, "other", "other");
        // The fixture really sets every field: each differs from its default.
        let NodeArgs {
            role,
            run_id,
            scenario,
            seed,
            method,
            mode,
            generation,
            start_ns,
            start_unix_ns,
            cpus,
            priority,
            slot,
            modules,
            record,
            wait_for_recorder,
            foxglove,
            compose,
            compose_deadline_ms,
            standby,
            input_log_fd,
            timeout_ms,
            spin_us,
            bridge,
        } = &args;
        let differs = [
            *role != defaults.role,
            *run_id != defaults.run_id,
            *scenario != defaults.scenario,
            *seed != defaults.seed,
            *method != defaults.method,
            *mode != defaults.mode,
            *generation != defaults.generation,
            *start_ns != defaults.start_ns,
            *start_unix_ns != defaults.start_unix_ns,
            *cpus != defaults.cpus,
            *priority != defaults.priority,
            *slot != defaults.slot,
            *modules != defaults.modules,
            *record != defaults.record,
            *wait_for_recorder != defaults.wait_for_recorder,
            *foxglove != defaults.foxglove,
            *compose != defaults.compose,
            *compose_deadline_ms != defaults.compose_deadline_ms,
            *standby != defaults.standby,
            *input_log_fd != defaults.input_log_fd,
            *timeout_ms != defaults.timeout_ms,
            *spin_us != defaults.spin_us,
            *bridge != defaults.bridge,
        ];
        // Every field of the bridge's part, likewise.
        let bridge::BridgeArgs {
            bridge_run,
            exports,
            imports,
            listen,
            connect,
            no_scouting,
        } = bridge;
        let none = bridge::BridgeArgs::default();
        assert!(
            [
                *bridge_run != none.bridge_run,
                *exports != none.exports,
                *imports != none.imports,
                *listen != none.listen,
                *connect != none.connect,
                *no_scouting != none.no_scouting,
            ]
            .iter()
            .all(|d| *d)
        );
        assert!(differs.iter().all(|d| *d), "{differs:?}");
        assert_eq!(parse(args.to_args()), args);
        // Without the role, the flags are what a launch `command` is given.
        assert_eq!(args.to_args()[1..], args.to_run_args()[..]);
    }

    #[test]
    fn a_launch_entry_and_the_command_line_spell_compose_alike() {
        #[derive(serde::Deserialize)]
        struct Entry {
            compose: Compose,
        }
        for compose in <Compose as clap::ValueEnum>::value_variants() {
            let name = value_name(*compose);
            let entry: Entry = toml::from_str(&format!("compose = \"{name}\"")).unwrap();
            assert_eq!(entry.compose, *compose, "{name}");
        }
    }

    #[test]
    fn defaults_parse_back_and_the_run_arguments_are_always_written() {
        for role in Role::ALL {
            let args = NodeArgs::new(role, "r1", "corridor");
            assert_eq!(args.role, role);
            assert_eq!(parse(args.to_args()), args);
            let written: Vec<String> = args
                .to_run_args()
                .iter()
                .map(|a| a.to_string_lossy().into_owned())
                .filter(|a| a.starts_with("--"))
                .collect();
            assert_eq!(
                written,
                [
                    "--run-id",
                    "--scenario",
                    "--seed",
                    "--method",
                    "--mode",
                    "--generation",
                    "--priority",
                    "--start-ns",
                    "--start-unix-ns"
                ]
            );
        }
    }
}
