//! One process of the run as the shell keeps it ([`Process`]) and all of them with the
//! supervisor's machine ([`Children`]): starting a generation (its arguments, its log, its death
//! signal), killing and stopping processes, what the machine is told of each launch entry, and
//! what each did over the run.

use super::options::SuperviseOptions;
use super::report::ProcessReport;
use crate::launch::{Launch, ProcessSpec};
use crate::node::{HEARTBEAT_NS, Mode, NodeArgs};
use crate::role::Role;
use ::supervisor::machine::{Action, Config, Input, MemberConfig, Reported, Supervisor};
use ::supervisor::{KillReason, Kind};
use anyhow::Context;
use frames::{NodeState, NodeStatusFrame};
use ipc::RunId;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The unit of the watchdog's and the staleness limits: a tick of 50 ms of wall time, whatever
/// the scenario's period (a launch guards processes in wall time; [`crate::launch::LIMIT_TICK_NS`]).
const TICK: Duration = Duration::from_nanos(crate::launch::LIMIT_TICK_NS);

/// A new generation's first status may come this much later than its watchdog limit: starting
/// a process (exec, scenario, iceoryx2 node) on a loaded 2-vCPU machine takes tens of ms, and
/// up to seconds when the machine is busy building.
const STARTUP_GRACE: Duration = Duration::from_secs(10);

/// A process counts as stale once silent this much longer than its staleness limit: one status
/// heartbeat, plus four ticks for the stalls of this VM (up to 170 ms).
const STALE_SLACK: Duration = Duration::from_millis(HEARTBEAT_NS / 1_000_000 + 200);

/// At the end of a run, how long the processes have to end after SIGTERM before SIGKILL. They
/// answer within a tick; a stopped (SIGSTOP) one cannot, and gets SIGKILL.
const STOP_GRACE: Duration = Duration::from_secs(1);

/// Counters a process reports, summed over its generations.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct Totals {
    pub(super) ticks: u64,
    pub(super) deadline_misses: u64,
    pub(super) max_lateness_ns: u64,
    pub(super) faults: u64,
    pub(super) fail_safe_ticks: u64,
    pub(super) loop_ticks: u64,
    pub(super) loop_allocations: u64,
    pub(super) allocations_counted: bool,
}

impl Totals {
    pub(super) fn add(mut self, status: &NodeStatusFrame) -> Self {
        self.ticks += status.ticks;
        self.deadline_misses += status.deadline_misses;
        self.max_lateness_ns = self.max_lateness_ns.max(status.max_lateness_ns);
        self.faults += status.faults;
        self.fail_safe_ticks += status.fail_safe_ticks;
        self.loop_ticks += status.loop_ticks;
        self.loop_allocations += status.loop_allocations;
        self.allocations_counted |= status.allocations_counted != 0;
        self
    }
}

/// One process of the run, as the shell keeps it: its child and its reports. What it is to the
/// supervisor's decisions (its pid, generation, restarts, liveness) is its
/// [`Member`](::supervisor::machine::Member) of the same index.
#[derive(Debug)]
pub(super) struct Process {
    /// Its launch entry.
    pub(super) spec: ProcessSpec,
    /// The running child (or its exit, not yet reaped); `None` once reaped.
    pub(super) child: Option<Child>,
    /// The current generation's last status report.
    pub(super) status: NodeStatusFrame,
    /// The counters of its ended generations.
    pub(super) ended: Totals,
    /// The restart under way began then, on CLOCK_MONOTONIC, ns (a real-time frame's stamp is
    /// its publication on it).
    pub(super) since_ns: u64,
    /// The stamp of the new generation's first frame.
    pub(super) frame_ns: Option<u64>,
}

impl Drop for Process {
    /// A child is never left behind as an orphan or a zombie, whatever path ends the run.
    fn drop(&mut self) {
        if let Some(child) = &mut self.child {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

impl Process {
    /// Its counters over every generation.
    pub(super) fn totals(&self) -> Totals {
        self.ended.add(&self.status)
    }
}

/// The processes of the run and the supervisor's state machine over them, one record each, of
/// the same index.
#[derive(Debug)]
pub(super) struct Children {
    pub(super) list: Vec<Process>,
    pub(super) core: Supervisor,
}

impl Children {
    /// No process yet, for a run of `config`.
    pub(super) fn new(config: Config) -> Self {
        Self {
            list: Vec::new(),
            core: Supervisor::new(config),
        }
    }

    /// Tells the machine `input`, seen at `now`: what to do.
    pub(super) fn on(&mut self, input: Input<'_>, now: Instant) -> Vec<Action> {
        let mut actions = Vec::new();
        self.core.on(input, now, &mut actions);
        actions
    }

    /// The pid of process `i`'s current (or last) generation.
    pub(super) fn pid(&self, i: usize) -> u32 {
        self.core.member(i).pid()
    }

    /// Starts the first generation `generation` of `spec` (its standby when `standby`).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn start_first(
        &mut self,
        run: &RunId,
        spec: &ProcessSpec,
        launch: &Launch,
        options: &SuperviseOptions,
        generation: u32,
        input_log: Option<std::os::fd::RawFd>,
        standby: bool,
    ) -> anyhow::Result<()> {
        let child = spawn(
            run, spec, launch, options, generation, 0, 0, input_log, standby,
        )?;
        let pid = child.id();
        self.list.push(Process {
            spec: spec.clone(),
            child: Some(child),
            status: NodeStatusFrame::default(),
            ended: Totals::default(),
            since_ns: 0,
            frame_ns: None,
        });
        self.core.add(
            member_config(spec, launch),
            pid,
            generation,
            standby,
            Instant::now(),
        );
        Ok(())
    }

    /// Kills process `i` with SIGKILL (its death comes back through the reap). SIGKILL also
    /// ends a stopped process.
    pub(super) fn kill(&mut self, i: usize, reason: KillReason) {
        let pid = self.pid(i);
        let p = &mut self.list[i];
        let Some(child) = &mut p.child else { return };
        // A child not reaped yet keeps its pid: the signal cannot reach another process.
        tracing::info!(process = %p.spec.name, pid, ?reason, "killing");
        let _ = child.kill();
    }
}

/// What the machine needs of `spec`: its kind, policy and window, its staleness and watchdog
/// limits (in ticks of wall time, with their slack and grace), how its restart is timed.
pub(super) fn member_config(spec: &ProcessSpec, launch: &Launch) -> MemberConfig {
    MemberConfig {
        name: spec.name.clone(),
        kind: kind_of(spec.role),
        policy: spec.restart,
        window: crate::restart_policy::for_process(spec),
        stale_limit: TICK * spec.staleness_limit_ticks() as u32 + STALE_SLACK,
        watchdog_limit: TICK * spec.watchdog_ticks() as u32,
        startup_grace: STARTUP_GRACE,
        publishes_potentials: launch.slot(spec).is_some(),
        has_standby: spec.standby,
    }
}

/// What a process of `role` is to the run when it dies.
fn kind_of(role: Role) -> Kind {
    match role {
        Role::Driver => Kind::Driver,
        Role::Recorder => Kind::Recorder,
        Role::Foxglove | Role::Bridge | Role::Ros2 => Kind::Observer,
        Role::Avoid | Role::Compass | Role::Mapnavi | Role::Module | Role::Composer => Kind::Worker,
    }
}

/// What a status report's state code says, to the machine.
pub(super) fn reported(state: u8) -> Reported {
    match state {
        s if s < NodeState::Ready.code() => Reported::Starting,
        s if s == NodeState::Ready.code() => Reported::Ready,
        s if s == NodeState::Running.code() => Reported::Running,
        _ => Reported::Ending,
    }
}

/// What each process (not the standbys) did over the run.
pub(super) fn reports_of(children: &Children) -> Vec<ProcessReport> {
    children
        .list
        .iter()
        .zip(children.core.members())
        .filter(|(_, m)| !m.standby())
        .map(|(p, m)| {
            let totals = p.totals();
            ProcessReport {
                name: p.spec.name.clone(),
                role: p.spec.role.as_str().to_owned(),
                pid: m.pid(),
                restarts: m.restarts(),
                watchdog_restarts: m.watchdog_restarts(),
                failovers: m.failovers(),
                standby: p.spec.standby,
                ticks: totals.ticks,
                deadline_misses: totals.deadline_misses,
                max_lateness_ms: totals.max_lateness_ns as f64 / 1e6,
                faults: totals.faults,
                fail_safe_ticks: totals.fail_safe_ticks,
                loop_ticks: totals.loop_ticks,
                loop_allocations: totals
                    .allocations_counted
                    .then_some(totals.loop_allocations),
                stale_episodes: m.liveness().stale_episodes(),
                longest_silence_ms: m.liveness().longest_silence().as_secs_f64() * 1e3,
            }
        })
        .collect()
}

/// The descriptor of the input log of process `name`, if it has a standby.
pub(super) fn log_fd(
    logs: &[(String, std::os::fd::OwnedFd)],
    name: &str,
) -> Option<std::os::fd::RawFd> {
    use std::os::fd::AsRawFd;
    logs.iter()
        .find(|(n, _)| n == name)
        .map(|(_, fd)| fd.as_raw_fd())
}

/// What a child said last, from its log (its error, or its panic), for the message about its
/// death: `" (its log, PATH, ends: ...)"`, or `""`.
pub(super) fn last_words(run: &RunId, name: &str) -> String {
    match crate::logs::last_error(run, name) {
        Some(words) => format!(
            " (its log, {}/{name}.log, ends: {words})",
            crate::logs::run_dir(run).display()
        ),
        None => String::new(),
    }
}

/// What one start of a process is given besides its launch entry and the run's options.
#[derive(Clone, Copy, Debug)]
pub(super) struct Start {
    pub(super) generation: u32,
    pub(super) start_ns: u64,
    pub(super) start_unix_ns: u64,
    pub(super) input_log: Option<std::os::fd::RawFd>,
    pub(super) standby: bool,
}

/// The arguments of `spec`'s process in run `run` (see [`spawn`]): its launch entry's
/// ([`Launch::process_args`]), the run's and, by role, the recorder's file, the bridge's address
/// and a lockstep driver's wait for the recorder.
pub(super) fn node_args(
    run: &RunId,
    spec: &ProcessSpec,
    launch: &Launch,
    options: &SuperviseOptions,
    start: Start,
) -> NodeArgs {
    let mut args = launch.process_args(spec, run.as_str(), &options.scenario_spec);
    args.seed = options.seed;
    args.method = options.method;
    args.mode = options.mode;
    args.generation = start.generation;
    args.start_ns = start.start_ns;
    args.start_unix_ns = start.start_unix_ns;
    args.input_log_fd = start.input_log;
    args.standby = start.input_log.is_some() && start.standby;
    if options.mode == Mode::Lockstep {
        args.spin_us = options.lockstep_spin_us;
    }
    match spec.role {
        Role::Recorder => args.record.clone_from(&options.record),
        Role::Foxglove => args.foxglove.clone_from(&options.foxglove),
        Role::Bridge => {
            if let Some(host) = &options.host {
                args.bridge = launch.bridge_args(host);
            }
        }
        Role::Driver => {
            args.wait_for_recorder = options.record.is_some() && options.mode == Mode::Lockstep;
        }
        Role::Avoid
        | Role::Compass
        | Role::Mapnavi
        | Role::Module
        | Role::Composer
        | Role::Ros2 => {}
    }
    args
}

/// Starts one process of the launch: generation `generation`, on the run's real-time grid
/// `start_ns` (0 before the go); a module with a standby gets its input log (`input_log`), and
/// `standby` starts the standby.
#[allow(clippy::too_many_arguments)]
pub(super) fn spawn(
    run: &RunId,
    spec: &ProcessSpec,
    launch: &Launch,
    options: &SuperviseOptions,
    generation: u32,
    start_ns: u64,
    start_unix_ns: u64,
    input_log: Option<std::os::fd::RawFd>,
    standby: bool,
) -> anyhow::Result<Child> {
    let exe = std::env::current_exe().context("finding the pfnav binary")?;
    let args = node_args(
        run,
        spec,
        launch,
        options,
        Start {
            generation,
            start_ns,
            start_unix_ns,
            input_log,
            standby,
        },
    );
    let mut command = if spec.command.is_empty() {
        let mut c = Command::new(&exe);
        c.arg("node").args(args.to_args());
        c
    } else {
        let mut c = Command::new(&spec.command[0]);
        c.args(&spec.command[1..]).args(args.to_run_args());
        c
    };
    // Its stdout and stderr (its log, a panic, its last error) go to its own file of the run's
    // directory, every generation appended; its log filter is the supervisor's.
    command
        .stdin(Stdio::null())
        .env(crate::logs::FILTER_ENV, crate::logs::filter_in_force());
    match crate::logs::open_process_log(run, &spec.name) {
        Some(log) => {
            let stderr = log.try_clone().context("sharing a log file")?;
            command.stdout(log).stderr(stderr);
        }
        None => {
            command.stdout(Stdio::null());
        }
    }
    // The child dies with the supervisor. Set before exec (the setting survives it), so that
    // there is no window in which a SIGKILLed supervisor leaves an orphan behind; and if the
    // supervisor died between fork and here, the child ends at once.
    let supervisor = std::process::id() as libc::pid_t;
    // SAFETY: between fork and exec only async-signal-safe calls (prctl, getppid, _exit).
    unsafe {
        use std::os::unix::process::CommandExt;
        command.pre_exec(move || {
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL as libc::c_ulong);
            if libc::getppid() != supervisor {
                libc::_exit(1);
            }
            // Its module's input log, and no other descriptor of the supervisor's.
            if let Some(fd) = input_log {
                crate::node::standby::inherit(fd)?;
            }
            Ok(())
        });
    }
    let child = command
        .spawn()
        .with_context(|| format!("starting process {:?}", spec.name))?;
    tracing::info!(process = %spec.name, pid = child.id(), generation, standby, "started");
    Ok(child)
}

/// Sends `signal` to a child that has not been reaped (so its pid is still its own).
fn signal_child(child: &Child, signal: libc::c_int) {
    // SAFETY: kill(2) on the pid of our own child, not yet reaped: it cannot name another
    // process.
    unsafe {
        libc::kill(child.id() as libc::pid_t, signal);
    }
}

/// Stops every process: SIGTERM, then SIGKILL after [`STOP_GRACE`]; every child is reaped.
///
/// No SIGCONT for a stopped child: iceoryx2 keeps only the last signal it caught, and SIGCONT
/// is one of them, so a SIGCONT delivered after the SIGTERM (pending signals are delivered in
/// number order: 15 before 18) would erase the termination request and the child would run on.
pub(super) fn stop_all(processes: &mut [Process]) {
    for p in processes.iter() {
        if let Some(child) = &p.child {
            signal_child(child, libc::SIGTERM);
        }
    }
    let deadline = Instant::now() + STOP_GRACE;
    for p in processes.iter_mut() {
        let Some(child) = &mut p.child else { continue };
        loop {
            match child.try_wait() {
                Ok(Some(_)) | Err(_) => break,
                Ok(None) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(5));
                }
                Ok(None) => {
                    let _ = child.kill();
                    let _ = child.wait();
                    break;
                }
            }
        }
        p.child = None;
    }
}
