//! The mission supervisor (`pfnav run --lockstep|--realtime`): starts the process set of the
//! launch description, follows MapNavi's events through the mission state machine, publishes the
//! active set and module control, shows progress, stops everything at the goal, on Ctrl-C or at
//! the step limit, removes the run's shared memory, and summarises the run like the in-process
//! engine does.
//!
//! The supervisor is the only process that starts or stops processes and the only one that
//! decides the active set.

use crate::engine::{EventRecord, RunMethod, RunSummary};
use crate::launch::{Launch, ProcessSpec};
use crate::mission::Mission;
use crate::node::Mode;
use crate::scenario::Scenario;
use anyhow::{Context, bail};
use frames::{
    ActiveSetFrame, MissionEventFrame, MissionEventKind, ModuleControlFrame, MotorCommand,
    NodeState, NodeStatusFrame, PoseFrame,
};
use ipc::{IpcNode, Publisher, RunId, Subscriber, Topic, WaitOutcome};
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
}

struct Ports {
    events: Subscriber<MissionEventFrame>,
    pose: Subscriber<PoseFrame>,
    status: Subscriber<NodeStatusFrame>,
    command: Subscriber<MotorCommand>,
    control: Publisher<ModuleControlFrame>,
    active: Publisher<ActiveSetFrame>,
}

/// Runs the scenario as a process set and returns its summary.
pub fn supervise(
    scenario: &Scenario,
    launch: &Launch,
    options: &SuperviseOptions,
) -> anyhow::Result<SupervisedRun> {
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
    };
    let waiter = node.waiter(&[Topic::Events, Topic::Status])?;
    let mut mission = Mission::new(scenario.robot_map.clone(), scenario.path.clone())
        .context("setting up the mission")?;
    ports.control.publish(mission.control())?;

    let mut processes = Vec::new();
    let outcome = (|| -> anyhow::Result<Outcome> {
        for spec in &launch.process {
            processes.push(spawn(run, spec, launch, options, 0)?);
        }
        wait_ready(&mut processes, &ports, &waiter)?;
        let start_ns = ipc::monotonic_ns() + REALTIME_LEAD_NS;
        publish_mission(&ports, &mission, options.mode, start_ns)?;
        follow(
            &mut processes,
            &ports,
            &waiter,
            &mut mission,
            scenario,
            options,
            start_ns,
        )
    })();
    stop_all(&mut processes);
    // Their last reports (sent as they exited) carry the final counters.
    take_status(&mut processes, &ports);
    drop(ports);
    drop(waiter);
    drop(node);
    let outcome = outcome?;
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
    })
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
        .arg(spec.priority.to_string());
    if !spec.cpus.is_empty() {
        let cpus: Vec<String> = spec.cpus.iter().map(ToString::to_string).collect();
        command.arg("--cpus").arg(cpus.join(","));
    }
    if spec.role == crate::launch::RoleName::Composer {
        for policy in launch.module_policies() {
            command.arg("--module").arg(policy.to_string());
        }
    }
    command.stdin(Stdio::null()).stdout(Stdio::null());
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

#[allow(clippy::too_many_arguments)]
fn follow(
    processes: &mut [Process],
    ports: &Ports,
    waiter: &ipc::Waiter,
    mission: &mut Mission,
    scenario: &Scenario,
    options: &SuperviseOptions,
    start_ns: u64,
) -> anyhow::Result<Outcome> {
    let mut events = Vec::new();
    let mut mode_checks = Vec::new();
    let mut last_event_tick: Option<u64> = None;
    let mut pose = PoseFrame::default();
    let mut command = MotorCommand::default();
    let mut last_progress = Instant::now();
    let tty = std::io::stderr().is_terminal();
    loop {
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
        check_alive(processes)?;
        ports.pose.latest_into(&mut pose);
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
