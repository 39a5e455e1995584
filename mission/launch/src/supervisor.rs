//! The mission supervisor (`pfnav run --lockstep|--realtime`): starts the process set of the
//! launch description, follows MapNavi's events through the mission state machine, publishes the
//! active set and module control, shows progress, stops everything at the goal, on Ctrl-C or at
//! the step limit, removes the run's shared memory, and summarises the run like the in-process
//! engine does.
//!
//! The supervisor is the only process that starts or stops processes and the only one that
//! decides the active set.

use crate::launch::{Launch, ProcessSpec};
use crate::node::Mode;
use anyhow::{Context, bail};
use frames::{
    ActiveSetFrame, MissionEventFrame, MissionEventKind, ModuleControlFrame, MotorCommand,
    NodeState, NodeStatusFrame, PoseFrame,
};
use ipc::{IpcNode, Publisher, RunId, Subscriber, Topic, WaitOutcome};
use map::scenario::Scenario;
use mission::engine::{EventRecord, RunMethod, RunSummary};
use mission::mission::Mission;
use std::io::{IsTerminal, Write};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// How long the processes have to report ready.
const READY_TIMEOUT: Duration = Duration::from_secs(30);

/// Real time: tick 0 lies this far after the go, so every process is waiting for it.
const REALTIME_LEAD_NS: u64 = 200_000_000;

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
    /// Record every tick the composer composes to this file.
    pub record: Option<std::path::PathBuf>,
}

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

/// One process of the run, as the supervisor keeps it.
#[derive(Debug)]
pub struct Process {
    /// Its launch entry.
    pub spec: ProcessSpec,
    /// The running child.
    child: Option<Child>,
    /// Its pid.
    pub pid: u32,
    /// Its generation.
    pub generation: u32,
    /// Restarts so far.
    pub restarts: u32,
    /// Its last status report.
    pub status: NodeStatusFrame,
    /// Restart times within the policy's window.
    recent_restarts: std::collections::VecDeque<Instant>,
    /// A restart under way: when the old generation was killed (or found dead), and whether
    /// the new one's first frame has been seen (at which tick).
    pending: Option<PendingRestart>,
}

#[derive(Clone, Copy, Debug)]
struct PendingRestart {
    since: Instant,
    announced: bool,
    frame_tick: Option<u64>,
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
    /// Ticks it reported working.
    pub ticks: u64,
    /// Deadline misses it reported (real time).
    pub deadline_misses: u64,
    /// Worst wake-up lateness it reported, ms.
    pub max_lateness_ms: f64,
    /// Faults it reported (lockstep timeouts).
    pub faults: u64,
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
    /// Commands that asked for forward motion while Avoid's frame was missing or stale (judged
    /// by the driver).
    pub unsafe_commands: u32,
    /// Restart times.
    pub restart_ms: RestartFigures,
}

struct Ports {
    events: Subscriber<MissionEventFrame>,
    pose: Subscriber<PoseFrame>,
    status: Subscriber<NodeStatusFrame>,
    command: Subscriber<MotorCommand>,
    control: Publisher<ModuleControlFrame>,
    active: Publisher<ActiveSetFrame>,
    potentials: Vec<(frames::ModuleId, Subscriber<frames::PotentialFrame>)>,
}

/// Runs the scenario as a process set and returns its summary.
pub fn supervise(
    scenario: &Scenario,
    launch: &Launch,
    options: &SuperviseOptions,
) -> anyhow::Result<SupervisedRun> {
    let cleaned = clean_leftovers();
    if cleaned > 0 && options.progress {
        eprintln!("pfnav: removed the shared memory of {cleaned} earlier run(s) that had crashed");
    }
    let run = RunId::fresh();
    let result = supervise_run(&run, scenario, launch, options);
    // Every process of the run has ended (or been killed): remove what is left of it.
    if let Err(error) = ipc::remove_run_resources(&run) {
        eprintln!("pfnav: warning: cleaning the run's shared memory: {error}");
    }
    result
}

fn supervise_run(
    run: &RunId,
    scenario: &Scenario,
    launch: &Launch,
    options: &SuperviseOptions,
) -> anyhow::Result<SupervisedRun> {
    let started = Instant::now();
    let node = IpcNode::create(run, "supervisor").context("creating the supervisor's node")?;
    let ports = Ports {
        events: node.subscriber(Topic::Events)?,
        pose: node.subscriber(Topic::Pose)?,
        status: node.subscriber(Topic::Status)?,
        command: node.subscriber(Topic::Command)?,
        control: node.publisher(Topic::Control)?,
        active: node.publisher(Topic::ActiveSet)?,
        potentials: frames::ModuleId::BUILT_IN
            .iter()
            .map(|&m| Ok((m, node.subscriber(Topic::Potential(m))?)))
            .collect::<anyhow::Result<_>>()?,
    };
    let waiter = node.waiter(&[Topic::Events, Topic::Status])?;
    // While a process restarts (or chaos is on) the supervisor also wakes on frames and commands,
    // to time the restart; otherwise it stays out of the per-tick traffic.
    let mut watched = vec![Topic::Events, Topic::Status, Topic::Command];
    watched.extend(
        frames::ModuleId::BUILT_IN
            .iter()
            .map(|&m| Topic::Potential(m)),
    );
    let watchful = node.waiter(&watched)?;
    let mut mission = Mission::new(scenario.robot_map.clone(), scenario.path.clone())
        .context("setting up the mission")?;
    ports.control.publish(mission.control())?;

    let mut processes = Vec::new();
    let outcome = (|| -> anyhow::Result<(Outcome, Vec<f64>)> {
        for spec in &launch.process {
            processes.push(spawn(run, spec, launch, options, 0)?);
        }
        wait_ready(&mut processes, &ports, &waiter)?;
        let start_ns = ipc::monotonic_ns() + REALTIME_LEAD_NS;
        publish_mission(&ports, &mission, options.mode, start_ns)?;
        let mut ctx = Supervision {
            run,
            node: &node,
            launch,
            options,
            start_ns,
            restart_ms: Vec::new(),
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
        Ok((outcome, ctx.restart_ms))
    })();
    stop_all(&mut processes);
    // Their last reports (sent as they exited) carry the final counters.
    take_status(&mut processes, &ports);
    drop(ports);
    drop(waiter);
    drop(watchful);
    drop(node);
    let (outcome, restart_ms) = outcome?;
    if options.progress {
        eprintln!();
    }

    let pose = outcome.pose;
    let summary = RunSummary {
        scenario: scenario.name.clone(),
        method: options.method.name(),
        seed: options.seed,
        reached_goal: outcome.reached_goal,
        steps: if outcome.reached_goal {
            pose.header.tick + 1
        } else {
            pose.header.tick
        },
        collisions: pose.collisions,
        path_length_cm: pose.path_length_cm,
        wrong_corridor_entries: pose.wrong_corridor_entries,
        min_clearance_cm: pose.min_clearance_cm,
        landmarks_visited: mission.visited().iter().map(ToString::to_string).collect(),
        replans: mission.replans(),
        trajectory_hash: format!("{:016x}", pose.trajectory_hash),
        events: outcome.events,
    };
    Ok(SupervisedRun {
        summary,
        mode: match options.mode {
            Mode::Lockstep => "lockstep",
            Mode::Realtime => "realtime",
        },
        run_id: run.to_string(),
        wall_s: started.elapsed().as_secs_f64(),
        processes: processes
            .iter()
            .map(|p| ProcessReport {
                name: p.spec.name.clone(),
                role: format!("{:?}", p.spec.role).to_lowercase(),
                pid: p.pid,
                restarts: p.restarts,
                ticks: p.status.ticks,
                deadline_misses: p.status.deadline_misses,
                max_lateness_ms: p.status.max_lateness_ns as f64 / 1e6,
                faults: p.status.faults,
            })
            .collect(),
        mode_checks: outcome.mode_checks,
        restarts: processes.iter().map(|p| p.restarts).sum(),
        unsafe_commands: pose.unsafe_commands,
        restart_ms: RestartFigures::of(&restart_ms),
    })
}

/// Restart times: kill (or death) of a process to its new generation's first frame composed
/// (lockstep: its first frame, which the waiting composer composes at once; real time: the first
/// command composed after that frame), in ms.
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
    restart_ms: Vec<f64>,
}

struct Outcome {
    reached_goal: bool,
    pose: PoseFrame,
    events: Vec<EventRecord>,
    mode_checks: Vec<ModeCheck>,
}

/// Starts one process of the launch.
fn spawn(
    run: &RunId,
    spec: &ProcessSpec,
    launch: &Launch,
    options: &SuperviseOptions,
    generation: u32,
) -> anyhow::Result<Process> {
    spawn_at(run, spec, launch, options, generation, 0)
}

fn spawn_at(
    run: &RunId,
    spec: &ProcessSpec,
    launch: &Launch,
    options: &SuperviseOptions,
    generation: u32,
    start_ns: u64,
) -> anyhow::Result<Process> {
    let exe = std::env::current_exe().context("finding the pfnav binary")?;
    let mut command = if spec.command.is_empty() {
        let role = spec
            .role
            .node_role()
            .expect("user modules always have a command");
        let mut c = Command::new(&exe);
        c.arg("node").arg(role.name());
        c
    } else {
        let mut c = Command::new(&spec.command[0]);
        c.args(&spec.command[1..]);
        c
    };
    command
        .arg("--run-id")
        .arg(run.as_str())
        .arg("--scenario")
        .arg(&options.scenario_spec)
        .arg("--seed")
        .arg(options.seed.to_string())
        .arg("--method")
        .arg(options.method.name())
        .arg("--mode")
        .arg(match options.mode {
            Mode::Lockstep => "lockstep",
            Mode::Realtime => "realtime",
        })
        .arg("--generation")
        .arg(generation.to_string())
        .arg("--priority")
        .arg(spec.priority.to_string())
        .arg("--start-ns")
        .arg(start_ns.to_string());
    if !spec.cpus.is_empty() {
        let cpus: Vec<String> = spec.cpus.iter().map(ToString::to_string).collect();
        command.arg("--cpus").arg(cpus.join(","));
    }
    if spec.role == crate::launch::RoleName::Composer {
        for policy in launch.module_policies() {
            command.arg("--module").arg(policy.to_string());
        }
        if let Some(path) = &options.record {
            command.arg("--record").arg(path);
        }
    }
    command.stdin(Stdio::null()).stdout(Stdio::null());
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
            Ok(())
        });
    }
    let child = command
        .spawn()
        .with_context(|| format!("starting process {:?}", spec.name))?;
    Ok(Process {
        spec: spec.clone(),
        pid: child.id(),
        child: Some(child),
        generation,
        restarts: 0,
        status: NodeStatusFrame::default(),
        recent_restarts: std::collections::VecDeque::new(),
        pending: None,
    })
}

/// Takes every status report into its process's record.
fn take_status(processes: &mut [Process], ports: &Ports) {
    ports.status.drain(|status| {
        if let Some(p) = processes.iter_mut().find(|p| p.pid == status.pid) {
            p.status = *status;
        }
    });
}

/// Fails if a process has exited.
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
        take_status(processes, ports);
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
    let mut next_kill: Vec<u64> = options.chaos.iter().map(|c| c.every_ticks).collect();
    let mut events = Vec::new();
    let mut mode_checks = Vec::new();
    let mut last_event_tick: Option<u64> = None;
    let mut pose = PoseFrame::default();
    let mut command = MotorCommand::default();
    let mut last_progress = Instant::now();
    let tty = std::io::stderr().is_terminal();
    loop {
        let restarting = processes.iter().any(|p| p.pending.is_some());
        let waiter = if restarting || !options.chaos.is_empty() {
            watchful
        } else {
            calm
        };
        let outcome = waiter.wait(Duration::from_millis(50))?;
        if let WaitOutcome::TerminationRequested = outcome {
            if options.progress {
                eprintln!("\npfnav: interrupted: stopping every process");
            }
            ports.pose.latest_into(&mut pose);
            return Ok(Outcome {
                reached_goal: false,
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
            // The pose of the event's tick: the driver cannot move on before this is answered.
            ports.pose.latest_into(&mut pose);
            // In lockstep the latest command is the one of the tick before the event's: the
            // composer waits for this event's answer before composing the event's tick.
            // The state was in force then only if it was entered before that tick.
            let in_force = last_event_tick.is_some_and(|t| t + 1 < event.header.tick);
            last_event_tick = Some(event.header.tick);
            if options.mode == Mode::Lockstep
                && in_force
                && ports.command.latest_into(&mut command)
                && command.header.tick + 1 == event.header.tick
            {
                let state = mission.state();
                mode_checks.push(ModeCheck {
                    tick: command.header.tick,
                    state: state.name(),
                    expected: module_names(state.modules()),
                    commanded: module_names(frames::ModuleMask(
                        command.composed.0 | command.stale.0,
                    )),
                });
            }
            let Some(kind) = MissionEventKind::from_code(event.kind) else {
                failure = Some(format!("unknown event code {}", event.kind));
                return;
            };
            let transition = mission.handle(kind, event.landmark, event.header.tick);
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
                pose,
                events,
                mode_checks,
            });
        }
        take_status(processes, ports);
        ports.pose.latest_into(&mut pose);
        inject_chaos(processes, &options.chaos, &mut next_kill, pose.header.tick);
        restart_dead(processes, ctx)?;
        track_restarts(processes, ports, mission, ctx)?;
        if pose.header.tick >= scenario.max_steps {
            return Ok(Outcome {
                reached_goal: false,
                pose,
                events,
                mode_checks,
            });
        }
        if options.progress && last_progress.elapsed() > Duration::from_millis(250) {
            last_progress = Instant::now();
            ports.command.latest_into(&mut command);
            let (from, to) = mission.leg();
            let misses: u64 = processes.iter().map(|p| p.status.deadline_misses).sum();
            let line = format!(
                "tick {:>6}  {:<8} leg {from}→{to}  v {:>5.1} cm/s  ω {:>5.2} rad/s  misses {misses}",
                pose.header.tick,
                mission.state().name(),
                command.v_cm_s,
                command.omega_rad_s,
            );
            if tty {
                eprint!("\r{line}");
            } else {
                eprintln!("{line}");
            }
            let _ = std::io::stderr().flush();
        }
    }
}

/// Restarts every process that has died, by its launch policy; fails the run when the policy
/// says so (the driver is the robot: its death ends the run).
fn restart_dead(processes: &mut [Process], ctx: &mut Supervision<'_>) -> anyhow::Result<()> {
    use crate::launch::{RestartPolicy, RoleName};
    for p in processes.iter_mut() {
        let Some(child) = &mut p.child else { continue };
        let Some(exit) = child.try_wait()? else {
            continue;
        };
        p.child = None;
        if p.spec.role == RoleName::Driver {
            bail!(
                "the driver (pid {}) ended: {exit}. It is the robot: the run ends here",
                p.pid
            );
        }
        let restart = match p.spec.restart {
            RestartPolicy::Never => false,
            RestartPolicy::OnFailure => !exit.success(),
            RestartPolicy::Always => true,
        };
        if !restart {
            bail!(
                "process {:?} (pid {}) ended: {exit}; its restart policy is {:?}",
                p.spec.name,
                p.pid,
                p.spec.restart
            );
        }
        let now = Instant::now();
        let window = Duration::from_secs(p.spec.window_s);
        while p
            .recent_restarts
            .front()
            .is_some_and(|&t| now.duration_since(t) > window)
        {
            p.recent_restarts.pop_front();
        }
        if p.recent_restarts.len() >= p.spec.max_restarts as usize {
            bail!(
                "process {:?} died {} times within {} s: giving up",
                p.spec.name,
                p.recent_restarts.len() + 1,
                p.spec.window_s
            );
        }
        let backoff = p.spec.backoff_ms << p.recent_restarts.len().min(10);
        if backoff > 0 {
            std::thread::sleep(Duration::from_millis(backoff));
        }
        let since = p.pending.map_or(now, |pending| pending.since);
        let next = spawn_at(
            ctx.run,
            &p.spec,
            ctx.launch,
            ctx.options,
            p.generation + 1,
            ctx.start_ns,
        )?;
        // Its ports are dead but still count until someone removes them. Cleaning after the
        // spawn keeps it off the restart's critical path (the limits leave room for both).
        ctx.node.cleanup_dead_nodes();
        p.child = next.child;
        p.pid = next.pid;
        p.generation = next.generation;
        p.restarts += 1;
        p.recent_restarts.push_back(now);
        p.pending = Some(PendingRestart {
            since,
            announced: false,
            frame_tick: None,
        });
    }
    Ok(())
}

/// Follows restarts under way: re-publishes the mission to a restarted process once it is ready
/// (it gets the last control and active set from that), and times the restart until its new
/// generation's first frame is composed.
fn track_restarts(
    processes: &mut [Process],
    ports: &Ports,
    mission: &Mission,
    ctx: &mut Supervision<'_>,
) -> anyhow::Result<()> {
    let mut republish = false;
    let mut command = MotorCommand::default();
    let have_command = ports.command.latest_into(&mut command);
    let mut frame =
        frames::PotentialFrame::empty(frames::ModuleId::AVOID, frames::DirectionGrid::paper());
    for p in processes.iter_mut() {
        let Some(mut pending) = p.pending else {
            continue;
        };
        if !pending.announced && p.status.pid == p.pid && p.status.state >= NodeState::Ready.code()
        {
            pending.announced = true;
            republish = true;
        }
        let done = match ctx.launch.slot(&p.spec) {
            Some(slot) => {
                if pending.frame_tick.is_none()
                    && let Some((_, sub)) = ports.potentials.iter().find(|(m, _)| m.0 == slot)
                    && sub.latest_into(&mut frame)
                    && frame.header.generation == p.generation
                {
                    pending.frame_tick = Some(frame.header.tick);
                }
                match (pending.frame_tick, ctx.options.mode) {
                    (Some(_), Mode::Lockstep) => true,
                    (Some(tick), Mode::Realtime) => have_command && command.header.tick >= tick,
                    (None, _) => false,
                }
            }
            // The composer: its new generation's first command.
            None => have_command && command.header.generation == p.generation,
        };
        if done {
            ctx.restart_ms
                .push(pending.since.elapsed().as_secs_f64() * 1e3);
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
fn inject_chaos(processes: &mut [Process], chaos: &[Chaos], next_kill: &mut [u64], tick: u64) {
    for (fault, next) in chaos.iter().zip(next_kill.iter_mut()) {
        if tick < *next {
            continue;
        }
        *next = tick + fault.every_ticks;
        if let Some(p) = processes.iter_mut().find(|p| p.spec.name == fault.name)
            && p.child.is_some()
            && p.pending.is_none()
        {
            // SAFETY: kill(2) on a child we spawned and have not reaped.
            unsafe {
                libc::kill(p.pid as libc::pid_t, libc::SIGKILL);
            }
            // SIGKILL is final: reap it now, so that the restart follows at once.
            if let Some(child) = &mut p.child {
                let _ = child.wait();
            }
            p.pending = Some(PendingRestart {
                since: Instant::now(),
                announced: false,
                frame_tick: None,
            });
        }
    }
}

/// Removes what crashed earlier runs left in shared memory: every run whose supervisor (the pid
/// its run id begins with) is gone. Returns how many runs were cleaned.
pub(crate) fn clean_leftovers() -> usize {
    ipc::runs_with_files()
        .into_iter()
        .filter(|run| {
            let pid = run
                .as_str()
                .split('-')
                .next()
                .and_then(|p| p.parse::<i32>().ok());
            // SAFETY: kill with signal 0 only asks whether the process exists.
            pid.is_some_and(|pid| {
                let status = unsafe { libc::kill(pid, 0) };
                status != 0 && std::io::Error::last_os_error().raw_os_error() == Some(libc::ESRCH)
            })
        })
        .filter(|run| ipc::remove_run_resources(run).is_ok())
        .count()
}

/// Stops every process: SIGTERM, then SIGKILL after a grace period.
fn stop_all(processes: &mut [Process]) {
    for p in processes.iter() {
        if p.child.is_some() {
            // SAFETY: kill(2) with a pid we spawned and still own (not yet reaped).
            unsafe {
                libc::kill(p.pid as libc::pid_t, libc::SIGTERM);
            }
        }
    }
    let deadline = Instant::now() + Duration::from_secs(2);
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
