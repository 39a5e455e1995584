//! A whole run and a host's part of one: starting every process, waiting until all are ready
//! (here and on the other hosts), the end (the recorder's last ticks, stopping every process),
//! and the run's log and files.

use super::follow::{Outcome, follow, take_status};
use super::options::SuperviseOptions;
use super::ports::{Ports, publish_mission};
use super::process::{Children, last_words, log_fd, reports_of, stop_all};
use super::remote::{RemoteProcess, RemoteReport};
use super::report::{HostEnd, HostRun, ROBOT_SILENCE, RestartFigures, SupervisedRun};
use super::restart::{Supervision, carry_out, reap};
use crate::launch::Launch;
use crate::node::Mode;
use crate::role::Role;
use ::supervisor::machine::{Action, Config, End, Input, Pace, Part};
use anyhow::{Context, bail};
use frames::{NodeState, NoticeKind, RunNoticeFrame};
use ipc::{IpcNode, RunId, Topic, WaitOutcome, topics};
use map::scenario::Scenario;
use mission::engine::RunSummary;
use mission::mission::Mission;
use std::time::{Duration, Instant};

/// How long the processes have to report ready.
const READY_TIMEOUT: Duration = Duration::from_secs(30);

/// Real time: tick 0 lies this far after the go, so every process is waiting for it.
const REALTIME_LEAD_NS: u64 = 200_000_000;

/// At the end of a recorded run, how long the recorder has to write the last ticks and its end
/// entry after the supervisor's end notice, before every process is stopped.
const RECORDER_END_GRACE: Duration = Duration::from_secs(5);

/// The run's log directory, said at the start (stderr, also with --json; `about` before the run,
/// the host of a host's part) so that one can follow it (`pfnav logs --follow`); without it the
/// run goes on, its processes unlogged.
pub(super) fn start_run_log(run: &RunId, about: &str) -> Option<crate::logs::RunLog> {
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
pub(super) fn remove_run_files(run: &RunId) {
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

pub(super) fn supervise_part(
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
    let mut children = Children::new(Config {
        pace: pace_of(options.mode),
        part: Part::Host {
            robot_silence: ROBOT_SILENCE,
        },
        chaos: Vec::new(),
    });
    let ended_by = (|| -> anyhow::Result<HostEnd> {
        for spec in &launch.processes_on(Some(host)) {
            children.start_first(run, spec, launch, options, 0, None, false)?;
        }
        wait_ready(&mut children, &ports, &waiter)?;
        tracing::debug!("every process of this host is ready");
        if options.progress {
            let names: Vec<&str> = children.list.iter().map(|p| p.spec.name.as_str()).collect();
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
        loop {
            if let WaitOutcome::TerminationRequested =
                waiter.wait(children.core.next_wait(Instant::now()))?
            {
                return Ok(HostEnd::Interrupted);
            }
            let now = Instant::now();
            let mut ended = false;
            notices.drain(|notice| ended |= notice.kind == NoticeKind::End.code());
            if ended
                && children
                    .on(Input::RunEndAnnounced, now)
                    .contains(&Action::EndRun(End::RunEnded))
            {
                return Ok(HostEnd::RunEnded);
            }
            if let Some(sensor) = sensors.latest() {
                children.on(
                    Input::RobotHeard {
                        tick: sensor.header.tick,
                    },
                    now,
                );
            }
            take_status(&mut children, &ports, now);
            reap(&mut children, &ports, &mut ctx, now)?;
            // The robot's silence, the watchdog, the starts due.
            let tick = children.core.tick();
            let turn = children.on(Input::Tick { tick }, now);
            if carry_out(&mut children, &ports, &mut ctx, &turn)? == Some(End::RobotSilent) {
                return Ok(HostEnd::RobotSilent);
            }
        }
    })();
    stop_all(&mut children.list);
    take_status(&mut children, &ports, Instant::now());
    drop(ports);
    drop(notices);
    drop(sensors);
    drop(waiter);
    drop(node);
    let ended_by = ended_by?;
    if options.progress {
        eprintln!("pfnav: host {host}: its part ended: {ended_by:?}");
    }
    let members = children.core.members();
    Ok(HostRun {
        host: host.to_owned(),
        run_id: run.to_string(),
        wall_s: started.elapsed().as_secs_f64(),
        ended_by,
        restarts: members.iter().map(|m| m.restarts()).sum(),
        watchdog_restarts: members.iter().map(|m| m.watchdog_restarts()).sum(),
        processes: reports_of(&children),
    })
}

/// At the end, how long the tools that watch a run (their nodes are the only ones left once
/// every process has been reaped) have to leave before its files are removed: they leave on
/// the end notice, or within the second in which they look whether the run still goes.
const TOOLS_LEAVE_GRACE: Duration = Duration::from_secs(2);

pub(super) fn supervise_run(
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
    let mut children = Children::new(Config {
        pace: pace_of(options.mode),
        part: Part::Robot {
            max_steps: scenario.max_steps,
        },
        chaos: options
            .chaos
            .iter()
            .map(|c| (c.name.clone(), c.every_ticks))
            .collect(),
    });
    let outcome = (|| -> anyhow::Result<(Outcome, Vec<f64>, Vec<f64>)> {
        for spec in &local {
            let log = log_fd(&input_logs, &spec.name);
            children.start_first(run, spec, launch, options, 0, log, false)?;
            if spec.standby {
                children.start_first(run, spec, launch, options, 1, log, true)?;
            }
        }
        wait_ready(&mut children, &ports, &waiter)?;
        wait_elsewhere(&mut children, &ports, &waiter, options)?;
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
            &mut children,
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
            wait_for_recorder(run, &mut children, &ports, options.progress)?;
        }
        Ok((outcome, ctx.restart_ms, ctx.failover_ms))
    })();
    stop_all(&mut children.list);
    // Their last reports (sent as they exited) carry the final counters.
    take_status(&mut children, &ports, Instant::now());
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
        tick_ms: scenario.tick_period.ms(),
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
    let reports = reports_of(&children);
    let members = children.core.members();
    Ok(SupervisedRun {
        summary,
        mode: match options.mode {
            Mode::Lockstep => "lockstep",
            Mode::Realtime => "realtime",
        },
        run_id: run.to_string(),
        wall_s: started.elapsed().as_secs_f64(),
        mode_checks: outcome.mode_checks,
        restarts: members.iter().map(|m| m.restarts()).sum(),
        watchdog_restarts: members.iter().map(|m| m.watchdog_restarts()).sum(),
        fail_safe_ticks: reports.iter().map(|r| r.fail_safe_ticks).sum(),
        stale_processes: reports
            .iter()
            .filter(|r| r.stale_episodes > 0)
            .map(|r| r.name.clone())
            .collect(),
        processes: reports,
        unsafe_commands: pose.unsafe_commands,
        restart_ms: RestartFigures::of(&restart_ms),
        failovers: members.iter().map(|m| m.failovers()).sum(),
        failover_ms: RestartFigures::of(&failover_ms),
        ended_by: outcome.ended_by,
        elsewhere,
    })
}

/// How the run is paced, to the machine.
fn pace_of(mode: Mode) -> Pace {
    match mode {
        Mode::Lockstep => Pace::Lockstep,
        Mode::Realtime => Pace::Realtime,
    }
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
    children: &mut Children,
    ports: &Ports,
    progress: bool,
) -> anyhow::Result<()> {
    let Some(i) = children
        .list
        .iter()
        .position(|p| p.spec.role == Role::Recorder)
    else {
        return Ok(());
    };
    let pid = children.pid(i);
    let p = &mut children.list[i];
    let deadline = Instant::now() + RECORDER_END_GRACE;
    while let Some(child) = &mut p.child {
        if let Some(exit) = child.try_wait()? {
            p.child = None;
            if !exit.success() {
                bail!(
                    "the recorder (pid {}) ended: {exit}: the record could not be finished{}",
                    pid,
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

/// Fails if a process has exited (it is reaped).
fn check_alive(children: &mut Children) -> anyhow::Result<()> {
    for i in 0..children.list.len() {
        let pid = children.pid(i);
        let p = &mut children.list[i];
        if let Some(child) = &mut p.child
            && let Some(exit) = child.try_wait()?
        {
            p.child = None;
            bail!(
                "process {:?} (pid {}) ended: {exit}; the run cannot go on without it",
                p.spec.name,
                pid
            );
        }
    }
    Ok(())
}

fn wait_ready(children: &mut Children, ports: &Ports, waiter: &ipc::Waiter) -> anyhow::Result<()> {
    let deadline = Instant::now() + READY_TIMEOUT;
    loop {
        take_status(children, ports, Instant::now());
        if (0..children.list.len()).all(|i| {
            let status = &children.list[i].status;
            status.state == NodeState::Ready.code() && status.pid == children.pid(i)
        }) {
            return Ok(());
        }
        check_alive(children)?;
        if Instant::now() > deadline {
            let late: Vec<&str> = children
                .list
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
    children: &mut Children,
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
        take_status(children, ports, Instant::now());
        let late = waiting();
        if late.is_empty() {
            return Ok(());
        }
        check_alive(children)?;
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
