//! One process of the run as the supervisor keeps it ([`Process`]): starting a generation
//! (its arguments, its log, its death signal), killing and stopping processes, and what each
//! did over the run.

use super::options::SuperviseOptions;
use super::report::ProcessReport;
use crate::launch::{Launch, ProcessSpec};
use crate::node::{HEARTBEAT_NS, Mode, NodeArgs};
use crate::role::Role;
use ::supervisor::liveness::Liveness;
use ::supervisor::{KillReason, Kind, RestartWindow};
use anyhow::Context;
use frames::{NodeStatusFrame, TICK_PERIOD_NS};
use ipc::RunId;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// One tick of wall time: the unit of the watchdog's and the staleness limits.
const TICK: Duration = Duration::from_nanos(TICK_PERIOD_NS);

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

/// One process of the run, as the supervisor keeps it.
#[derive(Debug)]
pub struct Process {
    /// Its launch entry.
    pub spec: ProcessSpec,
    /// The running child (or its exit, not yet reaped); `None` once reaped.
    pub(super) child: Option<Child>,
    /// Its pid.
    pub pid: u32,
    /// Its generation.
    pub generation: u32,
    /// Restarts so far.
    pub restarts: u32,
    /// Restarts after the watchdog killed it.
    pub watchdog_restarts: u32,
    /// The current generation's last status report.
    pub status: NodeStatusFrame,
    /// The counters of its ended generations.
    pub(super) ended: Totals,
    /// Its restart window, restart count and backoff.
    pub(super) recent_restarts: RestartWindow,
    /// A restart under way: when the old generation was killed (or found dead), and whether
    /// the new one's first frame has been seen (at which tick).
    pub(super) pending: Option<PendingRestart>,
    /// Set when the supervisor has killed it and not reaped it yet.
    pub(super) killed: Option<KillReason>,
    /// Dead and reaped: when its next generation starts (the backoff is this due time).
    pub(super) restart_due: Option<Instant>,
    /// A `pfnav restart` request to answer once the next generation has started.
    pub(super) reply_to: Option<(u64, u32)>,
    /// Its reports: when it was last heard, stale episodes, the longest silence.
    pub(super) liveness: Liveness,
    /// A module's hot standby (`standby = true`): it follows the primary in shadow and is
    /// promoted when the primary dies; its record lies right after its primary's.
    pub standby: bool,
    /// Times a standby took over from this process's primary.
    pub failovers: u32,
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

    /// Its staleness limit: silent past it, its output is missing (alive or not).
    pub(super) fn stale_limit(&self) -> Duration {
        TICK * self.spec.staleness_limit_ticks() as u32 + STALE_SLACK
    }

    /// Alive, not already being killed, and silent past its watchdog limit (counted from its
    /// start when this generation has not reported yet, with the start-up grace).
    pub(super) fn watchdog_expired(&self, now: Instant) -> bool {
        self.child.is_some()
            && self.killed.is_none()
            && self.liveness.watchdog_expired(
                now,
                TICK * self.spec.watchdog_ticks() as u32,
                STARTUP_GRACE,
            )
    }

    /// What it is to the run when it dies.
    pub(super) fn kind(&self) -> Kind {
        match self.spec.role {
            Role::Driver => Kind::Driver,
            Role::Recorder => Kind::Recorder,
            Role::Foxglove | Role::Bridge => Kind::Observer,
            Role::Avoid | Role::Compass | Role::Mapnavi | Role::Module | Role::Composer => {
                Kind::Worker
            }
        }
    }
}

#[derive(Clone, Copy, Debug)]
pub(super) struct PendingRestart {
    pub(super) since: Instant,
    /// `since` on CLOCK_MONOTONIC, ns: a real-time frame's stamp is its publication on it.
    pub(super) since_ns: u64,
    pub(super) announced: bool,
    pub(super) frame_tick: Option<u64>,
    /// The first frame's stamp.
    pub(super) frame_ns: Option<u64>,
    /// A standby took over: timed to its first frame, as a failover.
    pub(super) failover: bool,
}

/// What each process (not the standbys) did over the run.
pub(super) fn reports_of(processes: &[Process]) -> Vec<ProcessReport> {
    processes
        .iter()
        .filter(|p| !p.standby)
        .map(|p| {
            let totals = p.totals();
            ProcessReport {
                name: p.spec.name.clone(),
                role: p.spec.role.as_str().to_owned(),
                pid: p.pid,
                restarts: p.restarts,
                watchdog_restarts: p.watchdog_restarts,
                failovers: p.failovers,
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
                stale_episodes: p.liveness.stale_episodes(),
                longest_silence_ms: p.liveness.longest_silence().as_secs_f64() * 1e3,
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
        Role::Avoid | Role::Compass | Role::Mapnavi | Role::Module | Role::Composer => {}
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
) -> anyhow::Result<Process> {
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
    Ok(Process::started(
        spec,
        child.id(),
        Some(child),
        generation,
        Instant::now(),
    ))
}

impl Process {
    /// The record of generation `generation` of `spec`, started at `now` as `pid` (its `child`,
    /// while it is not reaped).
    pub(super) fn started(
        spec: &ProcessSpec,
        pid: u32,
        child: Option<Child>,
        generation: u32,
        now: Instant,
    ) -> Self {
        Self {
            spec: spec.clone(),
            pid,
            child,
            generation,
            restarts: 0,
            watchdog_restarts: 0,
            status: NodeStatusFrame::default(),
            ended: Totals::default(),
            recent_restarts: crate::restart_policy::for_process(spec),
            pending: None,
            killed: None,
            restart_due: None,
            reply_to: None,
            liveness: Liveness::started(now),
            standby: false,
            failovers: 0,
        }
    }
}

/// Kills `p` with SIGKILL (it is reaped by [`reap`](super::restart::reap), which restarts it)
/// and starts timing its restart. SIGKILL also ends a stopped process.
pub(super) fn kill(p: &mut Process, reason: KillReason, now: Instant) {
    let Some(child) = &mut p.child else { return };
    // A child not reaped yet keeps its pid: the signal cannot reach another process.
    tracing::info!(process = %p.spec.name, pid = p.pid, ?reason, "killing");
    let _ = child.kill();
    p.killed = Some(reason);
    if p.standby {
        // A standby's restart is nobody's outage: not timed.
        return;
    }
    p.pending = Some(PendingRestart {
        since: now,
        since_ns: ipc::monotonic_ns(),
        announced: false,
        frame_tick: None,
        frame_ns: None,
        failover: false,
    });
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
        p.killed = None;
        p.restart_due = None;
    }
}
