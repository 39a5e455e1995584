//! The mission supervisor (`pfnav run --lockstep|--realtime`): starts the process set of the
//! launch description, follows MapNavi's events through the mission state machine, publishes the
//! active set and module control, shows progress, stops everything at the goal, on Ctrl-C or at
//! the step limit, removes the run's shared memory, and summarises the run like the in-process
//! engine does.
//!
//! The supervisor is the only process that starts or stops processes and the only one that
//! decides the active set. Its loop never blocks on anything but its event wait, which wakes on
//! frames, on SIGINT/SIGTERM and at the next timer due (at most every 50 ms): a restart's backoff
//! is a due time in that loop, a killed child is reaped without waiting for it, and a watchdog
//! kills and restarts a process that is alive but has published nothing for its watchdog limit.
//! Every child is reaped, on every path (the process records kill and reap theirs on drop).

use crate::launch::{Launch, ProcessSpec, RestartPolicy};
use crate::node::{HEARTBEAT_NS, Mode, NodeArgs};
use crate::role::Role;
use ::supervisor::events::EventGate;
use ::supervisor::liveness::Liveness;
use ::supervisor::takeover::{
    ChaosClock, RestartAnswer, RestartTarget, StandbyView, Takeover, next_generation,
    on_primary_death, restart_request, standby_may_start,
};
use ::supervisor::{Death, EndCause, Exit, KillReason, Kind, RestartWindow, Verdict};
use anyhow::{Context, bail};
use frames::{
    ActiveSetFrame, MissionEventFrame, MissionEventKind, ModuleControlFrame, MotorCommand,
    NodeState, NodeStatusFrame, NoticeKind, PoseFrame, RequestAction, RestartOutcome,
    RestartReplyFrame, RestartRequestFrame, RunNoticeFrame, TICK_PERIOD_NS,
};
use ipc::{IpcNode, Publisher, RunId, Subscriber, Topic, WaitOutcome, topics};
use map::scenario::Scenario;
use mission::engine::{EventRecord, RunMethod, RunSummary};
use mission::mission::Mission;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// How long the processes have to report ready.
const READY_TIMEOUT: Duration = Duration::from_secs(30);

/// Real time: tick 0 lies this far after the go, so every process is waiting for it.
const REALTIME_LEAD_NS: u64 = 200_000_000;

/// One tick of wall time: the unit of the watchdog's and the staleness limits.
const TICK: Duration = Duration::from_nanos(TICK_PERIOD_NS);

/// The event loop's longest wait: how often it looks at the watchdog, the chaos schedule and the
/// progress line when no frame wakes it.
const LOOP_PERIOD: Duration = Duration::from_millis(50);

/// While a killed child has not been reaped yet, the loop looks again this soon (SIGKILL takes
/// well under a millisecond to end a process; the restart follows the reap).
const REAP_POLL: Duration = Duration::from_millis(2);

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

/// Options of a supervised run.
#[derive(Clone, Debug)]
pub struct SuperviseOptions {
    /// The scenario spec as given (every process loads it).
    pub scenario_spec: String,
    /// Method.
    pub method: RunMethod,
    /// Seed.
    pub seed: u64,
    /// Timing.
    pub mode: Mode,
    /// Show progress on stderr.
    pub progress: bool,
    /// Faults to inject.
    pub chaos: Vec<Chaos>,
    /// Record every tick to this file: a recorder process of the launch writes it.
    pub record: Option<std::path::PathBuf>,
    /// Serve the run over Foxglove's WebSocket protocol on this HOST:PORT: a bridge process
    /// of the launch does.
    pub foxglove: Option<String>,
    /// Lockstep: how long each process re-checks its input before blocking, µs
    /// (`pfnav node --spin-us`; 0 blocks at once; [`DEFAULT_LOCKSTEP_SPIN_US`] by default).
    pub lockstep_spin_us: u64,
    /// A launch over hosts: the host this supervisor runs the part of (`pfnav run --host`).
    pub host: Option<String>,
}

/// Lockstep: the default spin before blocking of every process's wait, µs (`ipc::Spin`; see
/// BENCHMARKS.md, throughput).
pub const DEFAULT_LOCKSTEP_SPIN_US: u64 = 200;

/// At the end of a recorded run, how long the recorder has to write the last ticks and its end
/// entry after the supervisor's end notice, before every process is stopped.
const RECORDER_END_GRACE: Duration = Duration::from_secs(5);

/// A fault to inject: `kill:NAME:EVERY_TICKS` kills process NAME with SIGKILL every EVERY_TICKS
/// ticks of the run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Chaos {
    /// The launch name of the process to kill.
    pub name: String,
    /// Ticks between kills.
    pub every_ticks: u64,
}

impl std::str::FromStr for Chaos {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let parts: Vec<&str> = s.split(':').collect();
        match parts[..] {
            ["kill", name, every] if !name.is_empty() => {
                let every_ticks = every
                    .parse::<u64>()
                    .ok()
                    .filter(|&n| n > 0)
                    .ok_or_else(|| format!("{s:?}: {every:?} is not a positive tick count"))?;
                Ok(Self {
                    name: name.to_owned(),
                    every_ticks,
                })
            }
            _ => Err(format!(
                "{s:?}: expected kill:PROCESS:EVERY_TICKS, e.g. kill:avoid:100"
            )),
        }
    }
}

/// Checks that every `--chaos` fault names a process of the launch that can be restarted.
pub fn check_chaos(launch: &Launch, chaos: &[Chaos]) -> anyhow::Result<()> {
    for fault in chaos {
        let Some(spec) = launch.process.iter().find(|p| p.name == fault.name) else {
            bail!(
                "--chaos kill:{}:{}: the launch has no process {:?}; its processes are {}",
                fault.name,
                fault.every_ticks,
                fault.name,
                launch.names().join(", ")
            );
        };
        if spec.restart == RestartPolicy::Never || spec.role == Role::Driver {
            bail!(
                "--chaos kill:{}:{}: process {:?} is never restarted (restart = \"never\"{}), so \
                 killing it would only end the run",
                fault.name,
                fault.every_ticks,
                fault.name,
                if spec.role == Role::Driver {
                    ", the driver is the robot"
                } else {
                    ""
                }
            );
        }
    }
    Ok(())
}

/// Counters a process reports, summed over its generations.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Totals {
    ticks: u64,
    deadline_misses: u64,
    max_lateness_ns: u64,
    faults: u64,
    fail_safe_ticks: u64,
    loop_ticks: u64,
    loop_allocations: u64,
    allocations_counted: bool,
}

impl Totals {
    fn add(mut self, status: &NodeStatusFrame) -> Self {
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
    child: Option<Child>,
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
    ended: Totals,
    /// Its restart window, restart count and backoff.
    recent_restarts: RestartWindow,
    /// A restart under way: when the old generation was killed (or found dead), and whether
    /// the new one's first frame has been seen (at which tick).
    pending: Option<PendingRestart>,
    /// Set when the supervisor has killed it and not reaped it yet.
    killed: Option<KillReason>,
    /// Dead and reaped: when its next generation starts (the backoff is this due time).
    restart_due: Option<Instant>,
    /// A `pfnav restart` request to answer once the next generation has started.
    reply_to: Option<(u64, u32)>,
    /// Its reports: when it was last heard, stale episodes, the longest silence.
    liveness: Liveness,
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
    fn totals(&self) -> Totals {
        self.ended.add(&self.status)
    }

    /// Its staleness limit: silent past it, its output is missing (alive or not).
    fn stale_limit(&self) -> Duration {
        TICK * self.spec.staleness_limit_ticks() as u32 + STALE_SLACK
    }

    /// Alive, not already being killed, and silent past its watchdog limit (counted from its
    /// start when this generation has not reported yet, with the start-up grace).
    fn watchdog_expired(&self, now: Instant) -> bool {
        self.child.is_some()
            && self.killed.is_none()
            && self.liveness.watchdog_expired(
                now,
                TICK * self.spec.watchdog_ticks() as u32,
                STARTUP_GRACE,
            )
    }

    /// What it is to the run when it dies.
    fn kind(&self) -> Kind {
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
struct PendingRestart {
    since: Instant,
    /// `since` on CLOCK_MONOTONIC, ns: a real-time frame's stamp is its publication on it.
    since_ns: u64,
    announced: bool,
    frame_tick: Option<u64>,
    /// The first frame's stamp.
    frame_ns: Option<u64>,
    /// A standby took over: timed to its first frame, as a failover.
    failover: bool,
}

/// What the supervisor reports besides the common run summary.
#[derive(Debug, serde::Serialize)]
pub struct ProcessReport {
    /// Launch name.
    pub name: String,
    /// Role.
    pub role: String,
    /// Pid of the last generation.
    pub pid: u32,
    /// Restarts.
    pub restarts: u32,
    /// Restarts after the watchdog killed it (alive but silent past `watchdog_ticks`).
    pub watchdog_restarts: u32,
    /// Times its standby took over when it died (`standby = true`); not counted in `restarts`.
    pub failovers: u32,
    /// Whether it has a hot standby.
    pub standby: bool,
    /// Ticks it reported working, over all generations (a promoted standby's shadow ticks
    /// included).
    pub ticks: u64,
    /// Deadline misses it reported (real time), over all generations.
    pub deadline_misses: u64,
    /// Worst wake-up lateness it reported, ms, over all generations (each counts from its own
    /// start).
    pub max_lateness_ms: f64,
    /// Faults it reported (lockstep timeouts).
    pub faults: u64,
    /// Composer: ticks on which it forbade forward motion because Avoid was stale.
    pub fail_safe_ticks: u64,
    /// Loop iterations (ticks after each generation's first) whose allocations were counted.
    pub loop_ticks: u64,
    /// Heap allocations its loop made over those `loop_ticks`, counted inside the process by the
    /// binary's counting allocator; `None` when the process does not count.
    pub loop_allocations: Option<u64>,
    /// Times it went stale (silent past its staleness limit).
    pub stale_episodes: u32,
    /// The longest time it was silent, ms.
    pub longest_silence_ms: f64,
}

/// One check that the composer took the modules the mission asked for: at each event, the last
/// command (of the tick before the event's) against the active set of the state then in force.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct ModeCheck {
    /// The tick of the command checked.
    pub tick: u64,
    /// The mission state in force.
    pub state: &'static str,
    /// The modules of that state, as names.
    pub expected: Vec<&'static str>,
    /// The modules the command says were composed or stale (active), as names.
    pub commanded: Vec<&'static str>,
}

fn module_names(mask: frames::ModuleMask) -> Vec<&'static str> {
    mask.iter().map(frames::ModuleId::name).collect()
}

/// A supervised run's result.
#[derive(Debug, serde::Serialize)]
pub struct SupervisedRun {
    /// Same fields as the in-process summary.
    #[serde(flatten)]
    pub summary: RunSummary,
    /// `lockstep` or `realtime`.
    pub mode: &'static str,
    /// The run id (its shared-memory prefix).
    pub run_id: String,
    /// Wall time of the run, s.
    pub wall_s: f64,
    /// The processes.
    pub processes: Vec<ProcessReport>,
    /// Lockstep: the active-set checks made at each event (see [`ModeCheck`]).
    pub mode_checks: Vec<ModeCheck>,
    /// Restarts of all processes.
    pub restarts: u32,
    /// Restarts after the watchdog killed a silent process.
    pub watchdog_restarts: u32,
    /// Ticks on which the composer forbade forward motion because Avoid was stale.
    pub fail_safe_ticks: u64,
    /// The processes that went stale at some point of the run.
    pub stale_processes: Vec<String>,
    /// Commands that asked for forward motion while Avoid's frame was missing or stale (judged
    /// by the driver).
    pub unsafe_commands: u32,
    /// Restart times.
    pub restart_ms: RestartFigures,
    /// Standby takeovers of all processes.
    pub failovers: u32,
    /// Failover times: the primary's kill (or death) to its standby's first frame, in ms.
    pub failover_ms: RestartFigures,
    /// How the run ended: at the goal, at the step limit, on SIGINT/SIGTERM or on a stop
    /// request (`pfnav stop`).
    pub ended_by: EndedBy,
    /// A launch over hosts: the modules of the other hosts, as their reports came through the
    /// bridges (their own host's summary has the rest).
    pub elsewhere: Vec<RemoteReport>,
}

/// How a supervised run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum EndedBy {
    /// The robot reached the goal.
    Goal,
    /// The scenario's step limit.
    StepLimit,
    /// SIGINT or SIGTERM (Ctrl-C).
    Interrupted,
    /// A stop request on the run's control topic (`pfnav stop`).
    Stopped,
}

impl EndedBy {
    /// How the summary says it.
    pub fn describe(self) -> &'static str {
        match self {
            Self::Goal => "the goal",
            Self::StepLimit => "the step limit",
            Self::Interrupted => "an interrupt (SIGINT/SIGTERM)",
            Self::Stopped => "a stop request (pfnav stop)",
        }
    }
}

struct Ports {
    events: Subscriber<MissionEventFrame>,
    pose: Subscriber<PoseFrame>,
    status: Subscriber<NodeStatusFrame>,
    command: Subscriber<MotorCommand>,
    control: Publisher<ModuleControlFrame>,
    active: Publisher<ActiveSetFrame>,
    potentials: Vec<(frames::ModuleId, Subscriber<frames::PotentialFrame>)>,
    restart_requests: Subscriber<RestartRequestFrame>,
    restart_replies: Publisher<RestartReplyFrame>,
    notices: Publisher<RunNoticeFrame>,
    /// A launch over hosts, on the robot's host: the modules of the other hosts, whose status
    /// comes through the bridge.
    elsewhere: std::cell::RefCell<Vec<RemoteProcess>>,
}

/// A module of another host, as the robot's supervisor hears of it: its status reports,
/// through the bridges.
#[derive(Debug)]
struct RemoteProcess {
    name: String,
    host: String,
    role: u8,
    module: u8,
    status: Option<NodeStatusFrame>,
    last_heard: Option<Instant>,
    longest_silence: Duration,
    reports: u64,
}

impl RemoteProcess {
    fn of(launch: &Launch, spec: &ProcessSpec) -> Option<Self> {
        Some(Self {
            name: spec.name.clone(),
            host: launch.host_of(spec).unwrap_or_default().to_owned(),
            role: spec.role.code(),
            module: launch.slot(spec)?,
            status: None,
            last_heard: None,
            longest_silence: Duration::ZERO,
            reports: 0,
        })
    }

    /// Whether `status` is this module's report (not its standby's: none runs elsewhere).
    fn reports(&self, status: &NodeStatusFrame) -> bool {
        status.role == self.role && status.module == self.module && status.standby == 0
    }

    fn take(&mut self, status: &NodeStatusFrame, now: Instant) {
        if let Some(last) = self.last_heard {
            self.longest_silence = self
                .longest_silence
                .max(now.saturating_duration_since(last));
        }
        self.status = Some(*status);
        self.last_heard = Some(now);
        self.reports += 1;
    }

    fn is_ready(&self) -> bool {
        self.status.is_some_and(|s| {
            s.state == NodeState::Ready.code() || s.state == NodeState::Running.code()
        })
    }

    fn report(&self) -> RemoteReport {
        let status = self.status.unwrap_or_default();
        RemoteReport {
            name: self.name.clone(),
            host: self.host.clone(),
            generation: status.header.generation,
            state: match self.status {
                Some(status) => frames::NodeState::name_of(status.state).to_owned(),
                None => "never heard".to_owned(),
            },
            ticks: status.ticks,
            faults: status.faults,
            reports: self.reports,
            longest_silence_ms: self.longest_silence.as_secs_f64() * 1e3,
        }
    }
}

/// A module of another host in the robot's summary: its last status report (through the
/// bridges) and the longest gap between two of them, where a lost link shows.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RemoteReport {
    /// Its launch name.
    pub name: String,
    /// Its host.
    pub host: String,
    /// Its generation in the last report (its host's supervisor restarts it).
    pub generation: u32,
    /// Its state in the last report.
    pub state: String,
    /// Ticks it had worked in the last report.
    pub ticks: u64,
    /// Its faults in the last report.
    pub faults: u64,
    /// Reports heard.
    pub reports: u64,
    /// The longest gap between two reports heard, ms (a report comes at least every 100 ms).
    pub longest_silence_ms: f64,
}

impl Ports {
    fn open(node: &IpcNode, scenario: &Scenario) -> anyhow::Result<Self> {
        Ok(Self {
            events: node.subscriber(topics::EVENTS)?,
            pose: node.subscriber(topics::POSE)?,
            status: node.subscriber(topics::STATUS)?,
            command: node.subscriber(topics::COMMAND)?,
            control: node.publisher(topics::CONTROL)?,
            active: node.publisher(topics::ACTIVE_SET)?,
            potentials: scenario
                .module_sets
                .present()
                .iter()
                .map(|m| Ok((m, node.subscriber(topics::potential(m))?)))
                .collect::<anyhow::Result<_>>()?,
            restart_requests: node.subscriber(topics::RESTART_REQUESTS)?,
            restart_replies: node.publisher(topics::RESTART_REPLIES)?,
            notices: node.publisher(topics::NOTICES)?,
            elsewhere: std::cell::RefCell::new(Vec::new()),
        })
    }

    /// Brings every port's connections up to date: ports of processes that died are let go,
    /// those of their successors taken. A port does this by itself only when it sends or
    /// receives, and some of these do so seldom (control and the active set change with the
    /// mission's events): without this, each would hold the descriptors of dead peers until
    /// then. Allocates only when the set of peers changed. A failure (a peer still creating
    /// its port) is tried again on the next call.
    fn refresh_connections(&self) {
        let _ = self.events.update_connections();
        let _ = self.pose.update_connections();
        let _ = self.status.update_connections();
        let _ = self.command.update_connections();
        let _ = self.control.update_connections();
        let _ = self.active.update_connections();
        for (_, potential) in &self.potentials {
            let _ = potential.update_connections();
        }
        let _ = self.restart_requests.update_connections();
        let _ = self.restart_replies.update_connections();
        let _ = self.notices.update_connections();
    }

    /// Publishes a notice for the observers (recorder, bridge), numbered in order. A lost one
    /// is the observers' loss only: never an error of the run.
    fn notice(&self, mut notice: RunNoticeFrame, sequence: &mut u64) {
        notice.header.sequence = *sequence;
        notice.header.stamp_ns = ipc::monotonic_ns();
        *sequence += 1;
        let _ = self.notices.publish(&notice);
    }
}

/// Runs the scenario as a process set and returns its summary.
pub fn supervise(
    scenario: &Scenario,
    launch: &Launch,
    options: &SuperviseOptions,
) -> anyhow::Result<SupervisedRun> {
    let launch = &launch.with_observers(options.record.is_some(), options.foxglove.is_some());
    match (&options.host, launch.robot_host()) {
        (None, Some(_)) => bail!(
            "the launch runs on hosts {}: say which one this is",
            launch.hosts().join(", ")
        ),
        (Some(host), None) => bail!("host {host:?}: the launch declares no hosts"),
        (Some(host), Some(robot)) if host != robot => {
            bail!("host {host:?} is not the robot's ({robot:?}): its part is supervise_host's")
        }
        _ => {}
    }
    check_chaos(launch, &options.chaos)?;
    if let Some(host) = &options.host
        && let Some(fault) = options.chaos.iter().find(|c| {
            launch
                .process
                .iter()
                .any(|p| p.name == c.name && launch.host_of(p) != Some(host.as_str()))
        })
    {
        bail!(
            "--chaos kill:{}:{}: process {:?} runs on another host; its own supervisor \
             restarts it",
            fault.name,
            fault.every_ticks,
            fault.name
        );
    }
    let cleaned = crate::runs::clean_leftovers();
    if cleaned > 0 && options.progress {
        eprintln!("pfnav: removed the shared memory of {cleaned} earlier run(s) that had crashed");
    }
    let run = RunId::fresh();
    // First, while the run has no file and this process no descriptor of it.
    crate::janitor::start(&run);
    let run_log = start_run_log(&run, "");
    tracing::info!(
        run = %run,
        scenario = %scenario.name,
        method = options.method.name(),
        seed = options.seed,
        mode = ?options.mode,
        "run started"
    );
    let result = supervise_run(&run, scenario, launch, options);
    match &result {
        Ok(done) => tracing::info!(
            reached_goal = done.summary.reached_goal,
            steps = done.summary.steps,
            restarts = done.restarts,
            "run ended"
        ),
        // The command line prints it: to the run's log only.
        Err(error) => {
            tracing::error!(target: crate::logs::FILE_ONLY_TARGET, "run failed: {error:#}")
        }
    }
    // Every process of the run has ended (or been killed): remove what is left of it. A tool
    // watching the run (`pfnav top`, `topic echo`) leaves on the end notice; give it a moment.
    remove_run_files(&run);
    drop(run_log);
    result
}

/// How a host's part of a run over hosts ended (a host that is not the robot's).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum HostEnd {
    /// The robot's supervisor announced the run's end.
    RunEnded,
    /// Nothing came from the robot's host (no sensor frame) for [`ROBOT_SILENCE`], after it had
    /// been heard: it is gone.
    RobotSilent,
    /// SIGINT or SIGTERM.
    Interrupted,
}

/// A host that is not the robot's ends its part when the robot's host has sent nothing for this
/// long (it ended without a notice that reached us, or it is gone).
pub const ROBOT_SILENCE: Duration = Duration::from_secs(10);

/// What the supervisor of a host that is not the robot's reports: its processes, their
/// restarts, how its part ended.
#[derive(Debug, serde::Serialize)]
pub struct HostRun {
    /// The host.
    pub host: String,
    /// This host's run id (its shared-memory prefix; every host has its own).
    pub run_id: String,
    /// Wall time, s.
    pub wall_s: f64,
    /// How it ended.
    pub ended_by: HostEnd,
    /// Its processes.
    pub processes: Vec<ProcessReport>,
    /// Restarts of all its processes.
    pub restarts: u32,
    /// Restarts after the watchdog killed a silent process.
    pub watchdog_restarts: u32,
}

/// Runs the part of a run over hosts that lives on `options.host`, a host that is not the
/// robot's: starts its processes (its modules and its bridge), watches and restarts them like
/// any supervisor, and ends them when the robot's supervisor announces the run's end (or the
/// robot's host falls silent, or on SIGINT/SIGTERM). It decides nothing of the mission: the
/// modules get their control, the sensors and the active set from the robot's host through the
/// bridges.
pub fn supervise_host(
    scenario: &Scenario,
    launch: &Launch,
    options: &SuperviseOptions,
) -> anyhow::Result<HostRun> {
    let host = options
        .host
        .clone()
        .context("a host's part needs the host's name")?;
    if !launch.hosts().contains(&host.as_str()) || launch.robot_host() == Some(host.as_str()) {
        bail!(
            "host {host:?} is not one of the launch's hosts but the robot's ({})",
            launch.hosts().join(", ")
        );
    }
    if !options.chaos.is_empty() {
        bail!(
            "--chaos: only the robot's host ({:?}) injects faults",
            launch.robot_host().unwrap_or_default()
        );
    }
    crate::runs::clean_leftovers();
    let run = RunId::fresh();
    crate::janitor::start(&run);
    let run_log = start_run_log(&run, &format!("host {host}: "));
    tracing::info!(run = %run, host = %host, scenario = %scenario.name, "host's part started");
    let result = supervise_part(&run, &host, scenario, launch, options);
    match &result {
        Ok(done) => {
            tracing::info!(ended_by = ?done.ended_by, restarts = done.restarts, "host's part ended")
        }
        Err(error) => {
            tracing::error!(target: crate::logs::FILE_ONLY_TARGET, "host's part failed: {error:#}")
        }
    }
    remove_run_files(&run);
    drop(run_log);
    result
}

/// The run's log directory, said at the start (stderr, also with --json; `about` before the run,
/// the host of a host's part) so that one can follow it (`pfnav logs --follow`); without it the
/// run goes on, its processes unlogged.
fn start_run_log(run: &RunId, about: &str) -> Option<crate::logs::RunLog> {
    match crate::logs::RunLog::start(run) {
        Ok(log) => {
            eprintln!("pfnav: {about}run {run}: logs in {}", log.dir().display());
            Some(log)
        }
        Err(error) => {
            eprintln!("pfnav: {about}run {run}: warning: {error:#}: its processes log nowhere");
            None
        }
    }
}

/// Removes what is left of `run` once every process has ended, giving the tools that watch it
/// [`TOOLS_LEAVE_GRACE`] to leave.
fn remove_run_files(run: &RunId) {
    let deadline = Instant::now() + TOOLS_LEAVE_GRACE;
    loop {
        match ipc::remove_run_resources(run) {
            Err(ipc::CleanupError::RunStillAlive { .. }) if Instant::now() < deadline => {
                std::thread::sleep(Duration::from_millis(20));
            }
            Err(error) => {
                eprintln!("pfnav: warning: cleaning the run's shared memory: {error}");
                break;
            }
            Ok(_) => break,
        }
    }
}

fn supervise_part(
    run: &RunId,
    host: &str,
    scenario: &Scenario,
    launch: &Launch,
    options: &SuperviseOptions,
) -> anyhow::Result<HostRun> {
    let started = Instant::now();
    let node = IpcNode::create(run, "supervisor").context("creating the supervisor's node")?;
    let ports = Ports::open(&node, scenario)?;
    let notices = node.subscriber(topics::NOTICES)?;
    let sensors = node.subscriber(topics::SENSORS)?;
    let waiter = node.waiter(&[Topic::Status, Topic::Notices, Topic::RestartRequests])?;
    let mut processes = Vec::new();
    let ended_by = (|| -> anyhow::Result<HostEnd> {
        for spec in &launch.processes_on(Some(host)) {
            processes.push(spawn(run, spec, launch, options, 0, 0, 0, None, false)?);
        }
        wait_ready(&mut processes, &ports, &waiter)?;
        tracing::debug!("every process of this host is ready");
        if options.progress {
            let names: Vec<&str> = processes.iter().map(|p| p.spec.name.as_str()).collect();
            eprintln!(
                "pfnav: host {host}: {} ready; following the robot's run",
                names.join(", ")
            );
        }
        let mut ctx = Supervision {
            run,
            node: &node,
            launch,
            options,
            start_ns: 0,
            start_unix_ns: 0,
            restart_ms: Vec::new(),
            failover_ms: Vec::new(),
            notices: 0,
            input_logs: &[],
        };
        let mut robot_heard: Option<Instant> = None;
        let mut tick = 0;
        loop {
            if let WaitOutcome::TerminationRequested =
                waiter.wait(next_wait(&processes, Instant::now()))?
            {
                return Ok(HostEnd::Interrupted);
            }
            let now = Instant::now();
            let mut ended = false;
            notices.drain(|notice| ended |= notice.kind == NoticeKind::End.code());
            if ended {
                return Ok(HostEnd::RunEnded);
            }
            if let Some(sensor) = sensors.latest() {
                robot_heard = Some(now);
                tick = sensor.header.tick;
            }
            if robot_heard.is_some_and(|heard| now.duration_since(heard) > ROBOT_SILENCE) {
                return Ok(HostEnd::RobotSilent);
            }
            take_status(&mut processes, &ports, now);
            watch(&mut processes, now, options.progress);
            reap(&mut processes, &ports, &mut ctx, now)?;
            start_due(&mut processes, &ports, &mut ctx, tick)?;
        }
    })();
    stop_all(&mut processes);
    take_status(&mut processes, &ports, Instant::now());
    drop(ports);
    drop(notices);
    drop(sensors);
    drop(waiter);
    drop(node);
    let ended_by = ended_by?;
    if options.progress {
        eprintln!("pfnav: host {host}: its part ended: {ended_by:?}");
    }
    let processes = reports_of(&processes);
    Ok(HostRun {
        host: host.to_owned(),
        run_id: run.to_string(),
        wall_s: started.elapsed().as_secs_f64(),
        ended_by,
        restarts: processes.iter().map(|p| p.restarts).sum(),
        watchdog_restarts: processes.iter().map(|p| p.watchdog_restarts).sum(),
        processes,
    })
}

/// At the end, how long the tools that watch a run (their nodes are the only ones left once
/// every process has been reaped) have to leave before its files are removed: they leave on
/// the end notice, or within the second in which they look whether the run still goes.
const TOOLS_LEAVE_GRACE: Duration = Duration::from_secs(2);

fn supervise_run(
    run: &RunId,
    scenario: &Scenario,
    launch: &Launch,
    options: &SuperviseOptions,
) -> anyhow::Result<SupervisedRun> {
    let started = Instant::now();
    let node = IpcNode::create(run, "supervisor").context("creating the supervisor's node")?;
    let ports = Ports::open(&node, scenario)?;
    let waiter = node.waiter(&[Topic::Events, Topic::Status, Topic::RestartRequests])?;
    // While a process restarts (or chaos is on) the supervisor also wakes on frames and commands,
    // to time the restart; otherwise it stays out of the per-tick traffic.
    let mut watched = vec![
        Topic::Events,
        Topic::Status,
        Topic::RestartRequests,
        Topic::Command,
    ];
    watched.extend(scenario.module_sets.present().iter().map(Topic::Potential));
    let watchful = node.waiter(&watched)?;
    let mut mission = Mission::with_sets(
        scenario.robot_map.clone(),
        scenario.path.clone(),
        scenario.module_sets.active,
    )
    .context("setting up the mission")?;
    ports.control.publish(mission.control())?;

    // One input log per module with a standby, held here so that it outlives every generation
    // of its processes; a record per tick up to the step limit, and a margin.
    let local = launch.processes_on(options.host.as_deref());
    if let Some(host) = &options.host {
        ports.elsewhere.replace(
            launch
                .processes_elsewhere(host)
                .into_iter()
                .filter_map(|spec| RemoteProcess::of(launch, spec))
                .collect(),
        );
    }
    let input_logs = local
        .iter()
        .filter(|p| p.standby)
        .map(|p| {
            crate::node::standby::create_log(&p.name, scenario.max_steps + 64)
                .map(|fd| (p.name.clone(), fd))
                .with_context(|| format!("creating the input log of {:?}", p.name))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let mut processes = Vec::new();
    let outcome = (|| -> anyhow::Result<(Outcome, Vec<f64>, Vec<f64>)> {
        for spec in &local {
            let log = log_fd(&input_logs, &spec.name);
            processes.push(spawn(run, spec, launch, options, 0, 0, 0, log, false)?);
            if spec.standby {
                let mut standby = spawn(run, spec, launch, options, 1, 0, 0, log, true)?;
                standby.standby = true;
                processes.push(standby);
            }
        }
        wait_ready(&mut processes, &ports, &waiter)?;
        wait_elsewhere(&mut processes, &ports, &waiter, options)?;
        tracing::debug!("every process is ready: go");
        let start_ns = ipc::monotonic_ns() + REALTIME_LEAD_NS;
        // The wall clock of tick 0, for restarted observers (the first ones take the go's).
        let start_unix_ns = match options.mode {
            Mode::Realtime => ipc::realtime_ns() + REALTIME_LEAD_NS,
            Mode::Lockstep => ipc::realtime_ns(),
        };
        publish_mission(&ports, &mission, options.mode, start_ns)?;
        let mut ctx = Supervision {
            run,
            node: &node,
            launch,
            options,
            start_ns,
            start_unix_ns,
            restart_ms: Vec::new(),
            failover_ms: Vec::new(),
            notices: 0,
            input_logs: &input_logs,
        };
        let outcome = follow(
            &mut processes,
            &ports,
            &waiter,
            &watchful,
            &mut mission,
            scenario,
            &mut ctx,
        )?;
        let steps = steps_of(&outcome);
        let mut end = RunNoticeFrame {
            kind: NoticeKind::End.code(),
            role: u8::from(outcome.reached_goal),
            steps,
            collisions: outcome.pose.collisions,
            trajectory_hash: outcome.pose.trajectory_hash,
            ..RunNoticeFrame::default()
        };
        end.header.tick = steps.saturating_sub(1);
        ports.notice(end, &mut ctx.notices);
        if options.record.is_some() {
            wait_for_recorder(run, &mut processes, &ports, options.progress)?;
        }
        Ok((outcome, ctx.restart_ms, ctx.failover_ms))
    })();
    stop_all(&mut processes);
    // Their last reports (sent as they exited) carry the final counters.
    take_status(&mut processes, &ports, Instant::now());
    let elsewhere: Vec<RemoteReport> = ports
        .elsewhere
        .borrow()
        .iter()
        .map(RemoteProcess::report)
        .collect();
    drop(ports);
    drop(waiter);
    drop(watchful);
    drop(node);
    drop(input_logs);
    let (outcome, restart_ms, failover_ms) = outcome?;
    if options.progress {
        eprintln!();
    }

    let pose = outcome.pose;
    let summary = RunSummary {
        scenario: scenario.name.clone(),
        method: options.method.name(),
        seed: options.seed,
        reached_goal: outcome.reached_goal,
        steps: steps_of(&outcome),
        collisions: pose.collisions,
        path_length_cm: pose.path_length_cm,
        wrong_corridor_entries: pose.wrong_corridor_entries,
        min_clearance_cm: pose.min_clearance_cm,
        longest_stall_ticks: pose.longest_stall_ticks,
        landmarks_visited: mission.visited().iter().map(ToString::to_string).collect(),
        replans: mission.replans(),
        trajectory_hash: frames::TrajectoryHash::from(pose.trajectory_hash).to_string(),
        events: outcome.events,
    };
    let reports = reports_of(&processes);
    Ok(SupervisedRun {
        summary,
        mode: match options.mode {
            Mode::Lockstep => "lockstep",
            Mode::Realtime => "realtime",
        },
        run_id: run.to_string(),
        wall_s: started.elapsed().as_secs_f64(),
        mode_checks: outcome.mode_checks,
        restarts: processes.iter().map(|p| p.restarts).sum(),
        watchdog_restarts: processes.iter().map(|p| p.watchdog_restarts).sum(),
        fail_safe_ticks: reports.iter().map(|r| r.fail_safe_ticks).sum(),
        stale_processes: reports
            .iter()
            .filter(|r| r.stale_episodes > 0)
            .map(|r| r.name.clone())
            .collect(),
        processes: reports,
        unsafe_commands: pose.unsafe_commands,
        restart_ms: RestartFigures::of(&restart_ms),
        failovers: processes.iter().map(|p| p.failovers).sum(),
        failover_ms: RestartFigures::of(&failover_ms),
        ended_by: outcome.ended_by,
        elsewhere,
    })
}

/// What each process (not the standbys) did over the run.
fn reports_of(processes: &[Process]) -> Vec<ProcessReport> {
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
fn log_fd(logs: &[(String, std::os::fd::OwnedFd)], name: &str) -> Option<std::os::fd::RawFd> {
    use std::os::fd::AsRawFd;
    logs.iter()
        .find(|(n, _)| n == name)
        .map(|(_, fd)| fd.as_raw_fd())
}

/// The steps a run took: to the goal's tick included, else to the last pose's tick.
fn steps_of(outcome: &Outcome) -> u64 {
    if outcome.reached_goal {
        outcome.pose.header.tick + 1
    } else {
        outcome.pose.header.tick
    }
}

/// At the end of a recorded run: lets the recorder write the last ticks and its end entry (it
/// exits by itself once it has), at most [`RECORDER_END_GRACE`]; the other processes keep
/// running meanwhile (the mission has ended: the robot stands). An error when it failed.
fn wait_for_recorder(
    run: &RunId,
    processes: &mut [Process],
    ports: &Ports,
    progress: bool,
) -> anyhow::Result<()> {
    let Some(p) = processes.iter_mut().find(|p| p.spec.role == Role::Recorder) else {
        return Ok(());
    };
    let deadline = Instant::now() + RECORDER_END_GRACE;
    while let Some(child) = &mut p.child {
        if let Some(exit) = child.try_wait()? {
            p.child = None;
            if !exit.success() {
                bail!(
                    "the recorder (pid {}) ended: {exit}: the record could not be finished{}",
                    p.pid,
                    last_words(run, &p.spec.name)
                );
            }
            return Ok(());
        }
        if Instant::now() > deadline {
            if progress {
                eprintln!(
                    "\npfnav: warning: the recorder did not finish the record within {} s",
                    RECORDER_END_GRACE.as_secs()
                );
            }
            return Ok(());
        }
        // A recorder restarted since the end notice gets it (history) once we update.
        let _ = ports.notices.update_connections();
        std::thread::sleep(Duration::from_millis(5));
    }
    Ok(())
}

/// What a child said last, from its log (its error, or its panic), for the message about its
/// death: `" (its log, PATH, ends: ...)"`, or `""`.
fn last_words(run: &RunId, name: &str) -> String {
    match crate::logs::last_error(run, name) {
        Some(words) => format!(
            " (its log, {}/{name}.log, ends: {words})",
            crate::logs::run_dir(run).display()
        ),
        None => String::new(),
    }
}

/// Restart times: kill (or death) of a process to its new generation's first frame composed
/// (lockstep: its first frame, which the waiting composer composes at once; real time: the first
/// command composed after that frame), in ms. A backoff, when the launch sets one, is included.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct RestartFigures {
    /// Restarts timed.
    pub samples: usize,
    /// Median, ms.
    pub p50: Option<f64>,
    /// Worst, ms.
    pub max: Option<f64>,
    /// Every restart, ms, in order.
    pub all: Vec<f64>,
}

impl RestartFigures {
    fn of(times: &[f64]) -> Self {
        let mut sorted = times.to_vec();
        sorted.sort_by(f64::total_cmp);
        Self {
            samples: times.len(),
            p50: sorted.get(sorted.len().saturating_sub(1) / 2).copied(),
            max: sorted.last().copied(),
            all: times.to_vec(),
        }
    }
}

/// What the supervision loop needs besides the ports.
struct Supervision<'a> {
    run: &'a RunId,
    node: &'a IpcNode,
    launch: &'a Launch,
    options: &'a SuperviseOptions,
    start_ns: u64,
    start_unix_ns: u64,
    restart_ms: Vec<f64>,
    failover_ms: Vec<f64>,
    /// Notices published so far.
    notices: u64,
    /// The input log of each module with a standby, by launch name (`node::standby`).
    input_logs: &'a [(String, std::os::fd::OwnedFd)],
}

struct Outcome {
    reached_goal: bool,
    ended_by: EndedBy,
    pose: PoseFrame,
    events: Vec<EventRecord>,
    mode_checks: Vec<ModeCheck>,
}

/// What one start of a process is given besides its launch entry and the run's options.
#[derive(Clone, Copy, Debug)]
struct Start {
    generation: u32,
    start_ns: u64,
    start_unix_ns: u64,
    input_log: Option<std::os::fd::RawFd>,
    standby: bool,
}

/// The arguments of `spec`'s process in run `run` (see [`spawn`]): its launch entry's
/// ([`Launch::process_args`]), the run's and, by role, the recorder's file, the bridge's address
/// and a lockstep driver's wait for the recorder.
fn node_args(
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
fn spawn(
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
    fn started(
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

/// Takes every status report into its process's record: a report is a sign of life.
fn take_status(processes: &mut [Process], ports: &Ports, now: Instant) {
    ports.status.drain(|status| {
        // By pid and role: over hosts, a module of another host (its status comes through the
        // bridge) may have the pid of one of ours.
        if let Some(p) = processes
            .iter_mut()
            .find(|p| p.pid == status.pid && p.spec.role.code() == status.role)
        {
            p.status = *status;
            p.liveness.heard(now);
        } else if let Some(remote) = ports
            .elsewhere
            .borrow_mut()
            .iter_mut()
            .find(|r| r.reports(status))
        {
            remote.take(status, now);
        }
    });
}

/// Fails if a process has exited (it is reaped).
fn check_alive(processes: &mut [Process]) -> anyhow::Result<()> {
    for p in processes.iter_mut() {
        if let Some(child) = &mut p.child
            && let Some(exit) = child.try_wait()?
        {
            p.child = None;
            bail!(
                "process {:?} (pid {}) ended: {exit}; the run cannot go on without it",
                p.spec.name,
                p.pid
            );
        }
    }
    Ok(())
}

fn wait_ready(
    processes: &mut [Process],
    ports: &Ports,
    waiter: &ipc::Waiter,
) -> anyhow::Result<()> {
    let deadline = Instant::now() + READY_TIMEOUT;
    loop {
        take_status(processes, ports, Instant::now());
        if processes
            .iter()
            .all(|p| p.status.state == NodeState::Ready.code() && p.status.pid == p.pid)
        {
            return Ok(());
        }
        check_alive(processes)?;
        if Instant::now() > deadline {
            let late: Vec<&str> = processes
                .iter()
                .filter(|p| p.status.state != NodeState::Ready.code())
                .map(|p| p.spec.name.as_str())
                .collect();
            bail!("processes {late:?} did not report ready within {READY_TIMEOUT:?}");
        }
        if let WaitOutcome::TerminationRequested = waiter.wait(Duration::from_millis(20))? {
            bail!("interrupted while starting");
        }
    }
}

/// How long the robot's supervisor waits for the modules of the other hosts, which may be
/// started by hand after it.
const ELSEWHERE_READY_TIMEOUT: Duration = Duration::from_secs(120);

/// A launch over hosts: waits until every module of the other hosts has reported ready (its
/// status comes through the bridges), so that the run starts with every module, as on one
/// machine. Meanwhile this host's processes' reports are taken as usual.
fn wait_elsewhere(
    processes: &mut [Process],
    ports: &Ports,
    waiter: &ipc::Waiter,
    options: &SuperviseOptions,
) -> anyhow::Result<()> {
    let waiting = || {
        ports
            .elsewhere
            .borrow()
            .iter()
            .filter(|r| !r.is_ready())
            .map(|r| format!("{} on {}", r.name, r.host))
            .collect::<Vec<_>>()
    };
    if waiting().is_empty() {
        return Ok(());
    }
    let names = waiting().join(", ");
    tracing::info!(modules = %names, "waiting for the modules of the other hosts");
    if options.progress {
        eprintln!(
            "pfnav: waiting for the modules of the other hosts: {names} (each host runs its \
             part: pfnav run --host NAME --launch FILE)"
        );
    }
    let deadline = Instant::now() + ELSEWHERE_READY_TIMEOUT;
    loop {
        // The mission, for the bridge to send on (a subscriber that joined after it was
        // published gets it once the publisher updates its connections).
        let _ = ports.control.update_connections();
        take_status(processes, ports, Instant::now());
        let late = waiting();
        if late.is_empty() {
            return Ok(());
        }
        check_alive(processes)?;
        if Instant::now() > deadline {
            bail!(
                "the modules of the other hosts did not report ready within {} s: {} (is each \
                 host's part running, and can its bridge reach this one's?)",
                ELSEWHERE_READY_TIMEOUT.as_secs(),
                late.join(", ")
            );
        }
        if let WaitOutcome::TerminationRequested = waiter.wait(Duration::from_millis(50))? {
            bail!("interrupted while waiting for the other hosts");
        }
    }
}

/// Publishes module control, then the active set: the order lockstep relies on (a process that
/// sees the new set also sees the new control).
fn publish_mission(
    ports: &Ports,
    mission: &Mission,
    mode: Mode,
    start_ns: u64,
) -> anyhow::Result<()> {
    ports.control.publish(mission.control())?;
    let mut set = *mission.active_set();
    set.header.stamp_ns = match mode {
        Mode::Realtime => start_ns,
        Mode::Lockstep => 0,
    };
    ports.active.publish(&set)?;
    Ok(())
}

/// How long the loop may wait now: until the next restart is due, soon when a killed child
/// awaits reaping, and at most [`LOOP_PERIOD`].
fn next_wait(processes: &[Process], now: Instant) -> Duration {
    processes
        .iter()
        .filter_map(|p| {
            if p.killed.is_some() || (p.standby && p.restart_due.is_some()) {
                // A fresh standby waits for its promoted predecessor's first frame (which wakes
                // the loop), at most this long each time.
                Some(REAP_POLL)
            } else {
                p.restart_due.map(|due| due.saturating_duration_since(now))
            }
        })
        .fold(LOOP_PERIOD, Duration::min)
}

fn follow(
    processes: &mut [Process],
    ports: &Ports,
    calm: &ipc::Waiter,
    watchful: &ipc::Waiter,
    mission: &mut Mission,
    scenario: &Scenario,
    ctx: &mut Supervision<'_>,
) -> anyhow::Result<Outcome> {
    let options = ctx.options;
    let start_ns = ctx.start_ns;
    let mut chaos_clocks: Vec<ChaosClock> = options
        .chaos
        .iter()
        .map(|c| ChaosClock::new(c.every_ticks))
        .collect();
    let mut events = Vec::new();
    let mut mode_checks = Vec::new();
    let mut event_gate = EventGate::default();
    let mut pose = PoseFrame::default();
    let mut command = MotorCommand::default();
    let mut last_progress = Instant::now();
    let mut status_line = crate::status::StatusLine::new(options.progress);
    loop {
        let restarting = processes
            .iter()
            .any(|p| p.pending.is_some() || p.killed.is_some() || p.restart_due.is_some());
        let waiter = if restarting || !options.chaos.is_empty() {
            watchful
        } else {
            calm
        };
        let outcome = waiter.wait(next_wait(processes, Instant::now()))?;
        ports.refresh_connections();
        if let WaitOutcome::TerminationRequested = outcome {
            if options.progress {
                status_line.println("pfnav: interrupted: stopping every process");
            }
            ports.pose.latest_into(&mut pose);
            return Ok(Outcome {
                reached_goal: false,
                ended_by: EndedBy::Interrupted,
                pose,
                events,
                mode_checks,
            });
        }
        let mut goal = false;
        let mut failure = None;
        ports.events.drain(|event| {
            if failure.is_some() || goal {
                return;
            }
            let Some(admitted) = event_gate.admit(event.header.tick) else {
                // A tick's event once more: MapNavi raises at most one per tick, so this is a
                // successor (standby or restart, replaying the input log) publishing again what
                // its dead predecessor had published just before it died (`node::standby`).
                tracing::debug!(tick = event.header.tick, "a repeated event ignored");
                return;
            };
            // The pose of the event's tick: the driver cannot move on before this is answered.
            ports.pose.latest_into(&mut pose);
            // In lockstep the latest command is the one of the tick before the event's: the
            // composer waits for this event's answer before composing the event's tick.
            // The state was in force then only if it was entered before that tick.
            if options.mode == Mode::Lockstep
                && admitted.previous_state_in_force
                && ports.command.latest_into(&mut command)
                && command.header.tick + 1 == event.header.tick
            {
                let state = mission.state();
                mode_checks.push(ModeCheck {
                    tick: command.header.tick,
                    state: state.name(),
                    expected: module_names(mission.modules_of(state)),
                    commanded: module_names(frames::ModuleMask(
                        command.composed.0 | command.stale.0,
                    )),
                });
            }
            let Some(kind) = MissionEventKind::from_code(event.kind) else {
                failure = Some(format!("unknown event code {}", event.kind));
                return;
            };
            let from_state = mission.state().code();
            let transition = mission.handle(kind, event.landmark, event.header.tick);
            tracing::info!(
                tick = event.header.tick,
                event = kind.name(),
                landmark = %event.landmark,
                state = transition.to.name(),
                "mission event"
            );
            let mut notice = RunNoticeFrame {
                kind: NoticeKind::Event.code(),
                event: event.kind,
                landmark: event.landmark,
                from_state,
                to_state: transition.to.code(),
                ..RunNoticeFrame::default()
            };
            notice.header.tick = event.header.tick;
            notice.set_path(mission.path());
            ports.notice(notice, &mut ctx.notices);
            events.push(EventRecord {
                tick: event.header.tick,
                event: kind.name(),
                landmark: event.landmark,
                state: transition.to.name(),
            });
            if let Err(error) = publish_mission(ports, mission, options.mode, start_ns) {
                failure = Some(error.to_string());
            }
            goal |= kind == MissionEventKind::Goal;
        });
        if let Some(failure) = failure {
            bail!(failure);
        }
        if goal {
            return Ok(Outcome {
                reached_goal: true,
                ended_by: EndedBy::Goal,
                pose,
                events,
                mode_checks,
            });
        }
        let now = Instant::now();
        take_status(processes, ports, now);
        ports.pose.latest_into(&mut pose);
        if answer_restart_requests(processes, ports, ctx.launch, now) {
            if options.progress {
                eprintln!("\npfnav: stop requested (pfnav stop): stopping every process");
            }
            return Ok(Outcome {
                reached_goal: false,
                ended_by: EndedBy::Stopped,
                pose,
                events,
                mode_checks,
            });
        }
        inject_chaos(
            processes,
            &options.chaos,
            &mut chaos_clocks,
            pose.header.tick,
            now,
        );
        watch(processes, now, options.progress);
        reap(processes, ports, ctx, now)?;
        start_due(processes, ports, ctx, pose.header.tick)?;
        ports.command.latest_into(&mut command);
        track_restarts(processes, ports, mission, &command, ctx)?;
        // A restarted observer gets the notices it missed (history) once the writer sends or
        // updates its connections; notices are rare, so update here.
        let _ = ports.notices.update_connections();
        // Likewise the module control, for a tool that joins late (`pfnav top` shows the leg).
        let _ = ports.control.update_connections();
        if pose.header.tick >= scenario.max_steps {
            return Ok(Outcome {
                reached_goal: false,
                ended_by: EndedBy::StepLimit,
                pose,
                events,
                mode_checks,
            });
        }
        if options.progress && last_progress.elapsed() > Duration::from_millis(250) {
            last_progress = Instant::now();
            status_line.travelled(last_progress, pose.path_length_cm);
            let remaining = crate::status::remaining_cm(
                &scenario.layout.graph,
                mission.remaining_path(),
                pose.x_cm,
                pose.y_cm,
            );
            let eta_s = status_line.eta_s(remaining);
            let fields = status_fields(processes, mission, &pose, &command, eta_s, last_progress);
            status_line.show(last_progress, &fields);
        }
    }
}

/// The status line's fields: tick, mission state, leg, the latest command, the ETA, deadline
/// misses, fail-safe ticks, watchdog restarts, and the processes stale now with how long they
/// have been silent.
fn status_fields(
    processes: &[Process],
    mission: &Mission,
    pose: &PoseFrame,
    command: &MotorCommand,
    eta_s: Option<f64>,
    now: Instant,
) -> crate::status::StatusFields {
    let (from, to) = mission.leg();
    let totals: Vec<Totals> = processes.iter().map(Process::totals).collect();
    let misses: u64 = totals.iter().map(|t| t.deadline_misses).sum();
    let fail_safe: u64 = totals.iter().map(|t| t.fail_safe_ticks).sum();
    let watchdog: u32 = processes.iter().map(|p| p.watchdog_restarts).sum();
    let stale: Vec<String> = processes
        .iter()
        .filter(|p| p.liveness.is_stale(now, p.stale_limit()))
        .map(|p| {
            format!(
                "{} {:.1} s",
                p.spec.name,
                p.liveness.silence(now).as_secs_f64()
            )
        })
        .collect();
    crate::status::StatusFields {
        tick: pose.header.tick,
        state: mission.state().name(),
        leg: (from, to),
        v_cm_s: command.v_cm_s,
        omega_rad_s: command.omega_rad_s,
        eta_s,
        misses,
        fail_safe,
        watchdog,
        stale,
    }
}

/// Kills `p` with SIGKILL (it is reaped by [`reap`], which restarts it) and starts timing its
/// restart. SIGKILL also ends a stopped process.
fn kill(p: &mut Process, reason: KillReason, now: Instant) {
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

/// The watchdog and the staleness record: kills a process that is alive but silent past its
/// watchdog limit; notes when processes go stale and come back.
fn watch(processes: &mut [Process], now: Instant, progress: bool) {
    for p in processes.iter_mut() {
        let limit = p.stale_limit();
        p.liveness.observe(now, limit);
        if p.watchdog_expired(now) {
            if progress {
                eprintln!(
                    "\npfnav: watchdog: {} (pid {}) has published nothing for {:.1} s (limit {} \
                     ticks): killing it",
                    p.spec.name,
                    p.pid,
                    p.liveness.watched_silence(now).as_secs_f64(),
                    p.spec.watchdog_ticks()
                );
            }
            p.watchdog_restarts += 1;
            kill(p, KillReason::Watchdog, now);
        }
    }
}

/// Reaps every child that has ended, without waiting for any, and schedules its restart by its
/// launch policy (the backoff is a due time, see [`start_due`]); fails the run when the policy
/// says so (the driver is the robot: its death ends the run).
fn reap(
    processes: &mut [Process],
    ports: &Ports,
    ctx: &mut Supervision<'_>,
    now: Instant,
) -> anyhow::Result<()> {
    for i in 0..processes.len() {
        let p = &mut processes[i];
        let Some(child) = &mut p.child else { continue };
        let Some(exit) = child.try_wait()? else {
            continue;
        };
        p.child = None;
        let reason = p.killed.take();
        tracing::info!(process = %p.spec.name, pid = p.pid, generation = p.generation, standby = p.standby, %exit, ?reason, "ended");
        if ctx.node.termination_requested() {
            // The run is ending (Ctrl-C reaches the whole process group): no restart.
            continue;
        }
        if let Err(error) = schedule_restart(p, exit, reason, now) {
            bail!("{error}{}", last_words(ctx.run, &p.spec.name));
        }
        if p.standby {
            // A standby comes back at once, whatever the backoff: it replays the log.
            p.restart_due = Some(now);
            p.pending = None;
        } else if p.spec.standby {
            take_over(processes, i, ports, ctx, now);
        }
    }
    Ok(())
}

/// The primary `processes[i]` has died and been reaped (so it can no longer write its input
/// log): if its standby (the next record) is up and following, promote it at once (a restart
/// notice with the standby's generation, which the standby waits for) and start a fresh standby
/// behind it; else the primary restarts as usual, replaying the log, and a standby whose
/// generation it overtakes is restarted above it.
fn take_over(
    processes: &mut [Process],
    i: usize,
    ports: &Ports,
    ctx: &mut Supervision<'_>,
    now: Instant,
) {
    let Some(j) = (i + 1..processes.len())
        .find(|&j| processes[j].standby && processes[j].spec.name == processes[i].spec.name)
    else {
        return;
    };
    let standby = &processes[j];
    let view = StandbyView {
        alive: standby.child.is_some(),
        being_killed: standby.killed.is_some(),
        ready: standby.status.pid == standby.pid && standby.status.state == NodeState::Ready.code(),
    };
    match on_primary_death(view) {
        Takeover::Promote => {}
        Takeover::KillOvertakenStandby => {
            // The primary restarts as usual (it replays the log, so its state is the same);
            // the standby, below its generation then, has to come back above it.
            kill(&mut processes[j], KillReason::Overtaken, now);
            return;
        }
        Takeover::PrimaryRestarts => return,
    }
    processes.swap(i, j);
    let (head, tail) = processes.split_at_mut(j);
    let (promoted, dead) = (&mut head[i], &mut tail[0]);
    promoted.standby = false;
    promoted.restarts = dead.restarts;
    promoted.watchdog_restarts = dead.watchdog_restarts;
    promoted.failovers = dead.failovers + 1;
    promoted.ended = dead.ended;
    promoted.recent_restarts = dead.recent_restarts.clone();
    promoted.liveness.carry_record_of(&dead.liveness);
    promoted.pending = dead.pending.take().map(|p| PendingRestart {
        announced: true,
        failover: true,
        ..p
    });
    promoted.reply_to = dead.reply_to.take();
    // The dead record becomes the fresh standby's, started at once above the promoted one.
    dead.standby = true;
    dead.restart_due = Some(now);
    dead.generation = promoted.generation;
    dead.failovers = 0;
    dead.ended = Totals::default();
    let mut notice = RunNoticeFrame {
        kind: NoticeKind::Restart.code(),
        role: promoted.spec.role.code(),
        module: ctx.launch.slot(&promoted.spec).unwrap_or(0xFF),
        generation: promoted.generation,
        ..RunNoticeFrame::default()
    };
    notice.set_name(&promoted.spec.name);
    ports.notice(notice, &mut ctx.notices);
    tracing::info!(process = %promoted.spec.name, pid = promoted.pid, generation = promoted.generation, "standby promoted");
    if let Some((request_id, old_pid)) = promoted.reply_to.take() {
        let mut reply = RestartReplyFrame {
            request_id,
            outcome: RestartOutcome::Restarted.code(),
            old_pid,
            new_pid: promoted.pid,
            generation: promoted.generation,
            ..RestartReplyFrame::default()
        };
        reply.header.stamp_ns = ipc::monotonic_ns();
        reply.set_names(&ctx.launch.names());
        let _ = ports.restart_replies.publish(&reply);
    }
}

/// Judges the death of `p` (`exit`, killed for `reason` if the supervisor killed it) by its
/// launch policy ([`::supervisor::death::judge`]) and schedules its next generation, or fails
/// the run with the reason.
fn schedule_restart(
    p: &mut Process,
    exit: ExitStatus,
    reason: Option<KillReason>,
    now: Instant,
) -> anyhow::Result<()> {
    let death = Death {
        kind: p.kind(),
        policy: p.spec.restart,
        exit: match exit.code() {
            Some(code) => Exit::code(code),
            None => Exit::SIGNALLED,
        },
        reason,
        at: now,
    };
    let verdict = ::supervisor::death::judge(&death, &mut p.recent_restarts);
    let silent = || {
        format!(
            "it published nothing for more than {} ticks of 50 ms (its watchdog limit)",
            p.spec.watchdog_ticks()
        )
    };
    let why = || match reason {
        Some(KillReason::Watchdog) => format!("was killed: {}", silent()),
        _ => format!("ended: {exit}"),
    };
    let due = match verdict {
        Verdict::EndRun(EndCause::DriverDied) => bail!(
            "the driver (pid {}) {}. It is the robot: the run ends here",
            p.pid,
            why()
        ),
        Verdict::EndRun(EndCause::RecorderFailed) => bail!(
            // Its message is in its log.
            "the recorder (pid {}) ended: {exit}: the record cannot be written; the run ends here",
            p.pid
        ),
        Verdict::EndRun(EndCause::NotRestarted) => bail!(
            "process {:?} (pid {}) {}; its restart policy is {:?}",
            p.spec.name,
            p.pid,
            why(),
            p.spec.restart
        ),
        Verdict::EndRun(EndCause::DiedTooOften { deaths }) => bail!(
            "process {:?} died {deaths} times within {} s: giving up",
            p.spec.name,
            p.spec.window_s
        ),
        Verdict::RestartAt(due) => Some(due),
        Verdict::StayDown { deaths } => {
            // Its restarts never stop the run: it stays down, the robot goes on.
            eprintln!(
                "\npfnav: warning: the {} died {deaths} times within {} s: not restarting it \
                 again; the run goes on without it",
                match p.spec.role {
                    Role::Bridge => "bridge to the other hosts",
                    _ => "Foxglove bridge",
                },
                p.spec.window_s
            );
            None
        }
    };
    p.ended = p.ended.add(&p.status);
    p.status = NodeStatusFrame::default();
    p.restart_due = due;
    p.pending = match (due, p.pending) {
        (None, _) => None,
        (Some(_), Some(pending)) => Some(pending),
        (Some(_), None) => Some(PendingRestart {
            since: now,
            since_ns: ipc::monotonic_ns(),
            announced: false,
            frame_tick: None,
            frame_ns: None,
            failover: false,
        }),
    };
    Ok(())
}

/// Starts the next generation of every process whose restart is due.
fn start_due(
    processes: &mut [Process],
    ports: &Ports,
    ctx: &mut Supervision<'_>,
    tick: u64,
) -> anyhow::Result<()> {
    let now = Instant::now();
    for i in 0..processes.len() {
        if processes[i].restart_due.is_none_or(|due| due > now) {
            continue;
        }
        let name = &processes[i].spec.name;
        let failover_pending = processes
            .iter()
            .any(|q| &q.spec.name == name && q.pending.is_some_and(|p| p.failover));
        if processes[i].standby && !standby_may_start(failover_pending) {
            continue;
        }
        let generation = next_generation(
            processes
                .iter()
                .filter(|q| &q.spec.name == name)
                .map(|q| q.generation),
        );
        let p = &mut processes[i];
        p.restart_due = None;
        let mut next = spawn(
            ctx.run,
            &p.spec,
            ctx.launch,
            ctx.options,
            generation,
            ctx.start_ns,
            ctx.start_unix_ns,
            log_fd(ctx.input_logs, &p.spec.name),
            p.standby,
        )?;
        // Its ports are dead but still count until someone removes them. Cleaning after the
        // spawn keeps it off the restart's critical path (the limits leave room for both).
        ctx.node.cleanup_dead_nodes();
        let old_pid = p.pid;
        p.child = next.child.take();
        p.pid = next.pid;
        p.generation = next.generation;
        p.liveness.restarted(next.liveness.spawned_at());
        if p.standby {
            // A standby publishes nothing: no notice (its generation's notice promotes it).
            continue;
        }
        p.restarts += 1;
        let mut notice = RunNoticeFrame {
            kind: NoticeKind::Restart.code(),
            role: p.spec.role.code(),
            module: ctx.launch.slot(&p.spec).unwrap_or(0xFF),
            generation: p.generation,
            ..RunNoticeFrame::default()
        };
        notice.header.tick = tick;
        notice.set_name(&p.spec.name);
        ports.notice(notice, &mut ctx.notices);
        if let Some((request_id, _)) = p.reply_to.take() {
            let mut reply = RestartReplyFrame {
                request_id,
                outcome: RestartOutcome::Restarted.code(),
                old_pid,
                new_pid: p.pid,
                generation: p.generation,
                ..RestartReplyFrame::default()
            };
            reply.header.stamp_ns = ipc::monotonic_ns();
            reply.set_names(&ctx.launch.names());
            let _ = ports.restart_replies.publish(&reply);
        }
    }
    Ok(())
}

/// Answers `pfnav restart`: kills the named process (its next generation starts at once, see
/// [`schedule_restart`]) and replies once that has started; refuses an unknown name, a process
/// that is never restarted, and one that is restarting already. Answers `pfnav stop` at once
/// and returns true: the run then ends as on Ctrl-C.
fn answer_restart_requests(
    processes: &mut [Process],
    ports: &Ports,
    launch: &Launch,
    now: Instant,
) -> bool {
    let mut stop = false;
    ports.restart_requests.drain(|request| {
        let name = request.name();
        let mut reply = RestartReplyFrame {
            request_id: request.request_id,
            ..RestartReplyFrame::default()
        };
        reply.header.stamp_ns = ipc::monotonic_ns();
        reply.set_names(&launch.names());
        if request.action() == Some(RequestAction::Stop) {
            stop = true;
            reply.outcome = RestartOutcome::Stopping.code();
            let _ = ports.restart_replies.publish(&reply);
            return;
        }
        let mut target = processes.iter_mut().find(|p| p.spec.name == name);
        let answer = restart_request(target.as_deref().map(|p| RestartTarget {
            restartable: p.spec.restart != RestartPolicy::Never && p.spec.role != Role::Driver,
            alive: p.child.is_some(),
            being_killed: p.killed.is_some(),
            restart_due: p.restart_due.is_some(),
            replying: p.reply_to.is_some(),
        }));
        let outcome = match answer {
            RestartAnswer::UnknownProcess => RestartOutcome::UnknownProcess,
            RestartAnswer::NotRestartable => RestartOutcome::NotRestartable,
            RestartAnswer::Busy => RestartOutcome::Busy,
            RestartAnswer::Kill => {
                let p = target.as_mut().expect("a Kill answers a process found");
                p.reply_to = Some((request.request_id, p.pid));
                kill(p, KillReason::Operator, now);
                // Answered by start_due, with the new pid.
                return;
            }
        };
        reply.outcome = outcome.code();
        let _ = ports.restart_replies.publish(&reply);
    });
    stop
}

/// Follows restarts under way: re-publishes the mission to a restarted process once it is ready
/// (it gets the last control and active set from that), and times the restart until its new
/// generation's first frame is composed.
///
/// `command` is the latest command seen (the default, tick 0 of generation 0, before any).
fn track_restarts(
    processes: &mut [Process],
    ports: &Ports,
    mission: &Mission,
    command: &MotorCommand,
    ctx: &mut Supervision<'_>,
) -> anyhow::Result<()> {
    let mut republish = false;
    for p in processes.iter_mut() {
        let Some(mut pending) = p.pending else {
            continue;
        };
        if p.child.is_none() || p.killed.is_some() {
            // Not started again yet.
            continue;
        }
        if !pending.announced && p.status.pid == p.pid && p.status.state >= NodeState::Ready.code()
        {
            pending.announced = true;
            republish = true;
        }
        let done = match ctx.launch.slot(&p.spec) {
            Some(slot) => {
                if pending.frame_tick.is_none()
                    && let Some((_, sub)) = ports.potentials.iter().find(|(m, _)| m.0 == slot)
                {
                    // The first frame of the new generation, not the latest: this loop may see
                    // them late.
                    sub.drain(|f| {
                        if f.header.generation == p.generation && pending.frame_tick.is_none() {
                            pending.frame_tick = Some(f.header.tick);
                            pending.frame_ns = Some(f.header.stamp_ns);
                        }
                    });
                }
                match (pending.frame_tick, ctx.options.mode) {
                    (Some(_), Mode::Lockstep) => true,
                    (Some(tick), Mode::Realtime) => command.header.tick >= tick,
                    (None, _) => false,
                }
            }
            // The composer: its new generation's first command.
            None => command.header.generation == p.generation,
        };
        let done = done || (pending.failover && pending.frame_tick.is_some());
        if done {
            let ms = match (pending.failover, ctx.options.mode, pending.frame_ns) {
                // Real time: to the frame's own publication (its stamp), not to when this loop
                // saw it.
                (true, Mode::Realtime, Some(stamp)) => {
                    stamp.saturating_sub(pending.since_ns) as f64 / 1e6
                }
                _ => pending.since.elapsed().as_secs_f64() * 1e3,
            };
            if pending.failover {
                ctx.failover_ms.push(ms);
            } else {
                ctx.restart_ms.push(ms);
            }
            p.pending = None;
        } else {
            p.pending = Some(pending);
        }
    }
    if republish {
        publish_mission(ports, mission, ctx.options.mode, ctx.start_ns)?;
    }
    Ok(())
}

/// Kills processes as `--chaos` asks, once the run has reached each kill's tick.
fn inject_chaos(
    processes: &mut [Process],
    chaos: &[Chaos],
    clocks: &mut [ChaosClock],
    tick: u64,
    now: Instant,
) {
    for (fault, clock) in chaos.iter().zip(clocks.iter_mut()) {
        if !clock.strikes(tick) {
            continue;
        }
        if let Some(p) = processes.iter_mut().find(|p| p.spec.name == fault.name)
            && p.child.is_some()
            && p.killed.is_none()
            && p.pending.is_none()
        {
            kill(p, KillReason::Chaos, now);
        }
    }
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
fn stop_all(processes: &mut [Process]) {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A record of the built-in launch's process `name` with no child, as the supervisor
    /// keeps it once the child is reaped, under `settings` added to its launch entry.
    fn reaped(name: &str, settings: &str) -> Process {
        let entry = format!("name = \"{name}\"\n");
        let text = include_str!("../default.toml").replace(&entry, &format!("{entry}{settings}\n"));
        let launch = Launch::parse_named(&text, "test.toml").unwrap();
        let spec = launch.process.into_iter().find(|p| p.name == name).unwrap();
        Process::started(&spec, 1, None, 0, Instant::now())
    }

    fn killed_by_sigkill() -> ExitStatus {
        use std::os::unix::process::ExitStatusExt;
        ExitStatus::from_raw(libc::SIGKILL)
    }

    #[test]
    fn each_process_is_given_the_runs_and_its_roles_arguments() {
        let launch = Launch::builtin().with_observers(true, true);
        let run = RunId::new("r7").unwrap();
        let mut options = SuperviseOptions {
            scenario_spec: "corridor".into(),
            method: RunMethod::Sa,
            seed: 9,
            mode: Mode::Lockstep,
            progress: false,
            chaos: Vec::new(),
            record: Some("/tmp/r7.pfrec".into()),
            foxglove: Some("127.0.0.1:0".into()),
            lockstep_spin_us: DEFAULT_LOCKSTEP_SPIN_US,
            host: None,
        };
        let start = Start {
            generation: 2,
            start_ns: 5,
            start_unix_ns: 6,
            input_log: None,
            standby: false,
        };
        let of = |role: Role, options: &SuperviseOptions, start: Start| {
            let spec = launch.process.iter().find(|p| p.role == role).unwrap();
            node_args(&run, spec, &launch, options, start)
        };
        let driver = of(Role::Driver, &options, start);
        let mut expected = NodeArgs::new(Role::Driver, "r7", "corridor");
        expected.seed = 9;
        expected.method = RunMethod::Sa;
        expected.generation = 2;
        expected.start_ns = 5;
        expected.start_unix_ns = 6;
        expected.spin_us = DEFAULT_LOCKSTEP_SPIN_US;
        expected.wait_for_recorder = true;
        expected.priority = 75;
        assert_eq!(driver, expected);
        let composer = of(Role::Composer, &options, start);
        assert_eq!(composer.modules, launch.module_policies());
        assert_eq!(composer.priority, 80);
        assert_eq!(of(Role::Recorder, &options, start).record, options.record);
        assert_eq!(
            of(Role::Foxglove, &options, start).foxglove,
            options.foxglove
        );
        // A module with a standby: its input log, and `--standby` for the standby only.
        let with_log = Start {
            input_log: Some(4),
            standby: true,
            ..start
        };
        let standby = of(Role::Avoid, &options, with_log);
        assert_eq!((standby.input_log_fd, standby.standby), (Some(4), true));
        assert_eq!(of(Role::Avoid, &options, start).input_log_fd, None);
        // A registered module's slot.
        let mut module = ProcessSpec::new("wall", Role::Module);
        module.module = Some(3);
        assert_eq!(
            node_args(&run, &module, &launch, &options, start).slot,
            Some(3)
        );
        // Real time: no spin, and the driver does not wait for the recorder.
        options.mode = Mode::Realtime;
        let driver = of(Role::Driver, &options, start);
        assert_eq!((driver.spin_us, driver.wait_for_recorder), (0, false));
    }

    #[test]
    fn a_backoff_is_a_due_time_the_event_loop_does_not_wait_for() {
        let mut p = reaped("compass", "backoff_ms = 60000\nmax_restarts = 3");
        let now = Instant::now();
        schedule_restart(&mut p, killed_by_sigkill(), Some(KillReason::Chaos), now).unwrap();
        assert_eq!(p.restart_due, Some(now + Duration::from_secs(60)));
        assert!(p.pending.is_some());
        // The loop still looks every LOOP_PERIOD (watchdog, events, signals) meanwhile ...
        let mut processes = [p];
        assert_eq!(next_wait(&processes, now), LOOP_PERIOD);
        // ... and not at all once the restart is due.
        let due = processes[0].restart_due.unwrap();
        assert_eq!(next_wait(&processes, due), Duration::ZERO);
        // A killed child not reaped yet is looked at again within REAP_POLL.
        processes[0].killed = Some(KillReason::Watchdog);
        assert_eq!(next_wait(&processes, now), REAP_POLL);
    }

    #[test]
    fn a_process_dying_too_often_ends_the_run_and_the_bridge_stays_down() {
        let mut p = reaped("mapnavi", "max_restarts = 2\nwindow_s = 10");
        let now = Instant::now();
        for i in 0..2 {
            p.restart_due = None;
            let died = now + Duration::from_secs(i);
            schedule_restart(&mut p, killed_by_sigkill(), Some(KillReason::Chaos), died).unwrap();
            assert_eq!(p.restart_due, Some(died), "restart {i}: default backoff 0");
        }
        let died = now + Duration::from_secs(2);
        let message = schedule_restart(&mut p, killed_by_sigkill(), Some(KillReason::Chaos), died)
            .unwrap_err()
            .to_string();
        assert_eq!(
            message,
            "process \"mapnavi\" died 3 times within 10 s: giving up"
        );
        // The bridge serves viewers only: past its limit it stays down and the run goes on.
        let mut bridge = reaped("composer", "");
        bridge.spec.name = "bridge".to_owned();
        bridge.spec.role = Role::Foxglove;
        bridge.spec.max_restarts = 1;
        bridge.recent_restarts = crate::restart_policy::for_process(&bridge.spec);
        schedule_restart(&mut bridge, killed_by_sigkill(), None, now).unwrap();
        assert_eq!(bridge.restart_due, Some(now));
        bridge.restart_due = None;
        schedule_restart(&mut bridge, killed_by_sigkill(), None, now).unwrap();
        assert_eq!(bridge.restart_due, None);
        assert!(
            bridge.pending.is_none(),
            "no restart under way: it stays down"
        );
        // Asked for by hand, a restart is at once and outside the window's count.
        let mut p = reaped("mapnavi", "max_restarts = 1\nwindow_s = 10");
        for _ in 0..3 {
            schedule_restart(&mut p, killed_by_sigkill(), Some(KillReason::Operator), now).unwrap();
            assert_eq!(p.restart_due, Some(now));
        }
        assert_eq!(p.recent_restarts.recent_restarts(), 0);
    }

    #[test]
    fn a_process_whose_policy_is_never_ends_the_run_when_it_exits() {
        use std::os::unix::process::ExitStatusExt;
        let mut p = reaped("compass", "restart = \"never\"");
        let message = schedule_restart(&mut p, ExitStatus::from_raw(0), None, Instant::now())
            .unwrap_err()
            .to_string();
        assert!(message.contains("its restart policy is Never"), "{message}");
        // On failure: a clean exit is not restarted, a crash is.
        let mut p = reaped("compass", "restart = \"on-failure\"");
        assert!(schedule_restart(&mut p, ExitStatus::from_raw(0), None, Instant::now()).is_err());
        let mut p = reaped("compass", "restart = \"on-failure\"");
        schedule_restart(&mut p, ExitStatus::from_raw(1 << 8), None, Instant::now()).unwrap();
        assert!(p.restart_due.is_some());
    }

    #[test]
    fn chaos_must_name_a_process_of_the_launch_that_restarts() {
        let launch = Launch::builtin();
        let chaos = |s: &str| vec![s.parse::<Chaos>().unwrap()];
        check_chaos(&launch, &chaos("kill:avoid:10")).unwrap();
        let message = check_chaos(&launch, &chaos("kill:bogus:10"))
            .unwrap_err()
            .to_string();
        assert_eq!(
            message,
            "--chaos kill:bogus:10: the launch has no process \"bogus\"; its processes are \
             driver, avoid, compass, mapnavi, composer"
        );
        let message = check_chaos(&launch, &chaos("kill:driver:10"))
            .unwrap_err()
            .to_string();
        assert!(message.contains("is never restarted"), "{message}");
    }
}
