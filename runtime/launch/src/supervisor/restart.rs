//! Carrying out the supervisor's decisions ([`::supervisor::machine`]): reaping children and
//! telling the machine, starting, killing and promoting as it says, answering `pfnav restart`
//! and `pfnav stop`, publishing restart notices and replies, and timing restarts.

use super::options::SuperviseOptions;
use super::ports::{Ports, publish_mission};
use super::process::{Children, Totals, last_words, log_fd, spawn};
use crate::launch::{Launch, ProcessSpec};
use crate::node::Mode;
use crate::role::Role;
use ::supervisor::machine::{Action, End, Input, ReplyOutcome};
use ::supervisor::{EndCause, Exit, KillReason};
use anyhow::bail;
use frames::{
    MotorCommand, NoticeKind, RequestAction, RestartOutcome, RestartReplyFrame, RunNoticeFrame,
};
use ipc::{IpcNode, RunId};
use mission::mission::Mission;
use std::process::ExitStatus;
use std::time::Instant;

/// What the supervision loop needs besides the ports.
pub(super) struct Supervision<'a> {
    pub(super) run: &'a RunId,
    pub(super) node: &'a IpcNode,
    pub(super) launch: &'a Launch,
    pub(super) options: &'a SuperviseOptions,
    pub(super) start_ns: u64,
    pub(super) start_unix_ns: u64,
    pub(super) restart_ms: Vec<f64>,
    pub(super) failover_ms: Vec<f64>,
    /// Notices published so far.
    pub(super) notices: u64,
    /// The input log of each module with a standby, by launch name (`node::standby`).
    pub(super) input_logs: &'a [(String, std::os::fd::OwnedFd)],
}

/// Carries out `actions` in order; the run's end among them, if any. The actions that answer
/// one input only (an event's handling, publishing the mission, a first frame) are its caller's.
pub(super) fn carry_out(
    children: &mut Children,
    ports: &Ports,
    ctx: &mut Supervision<'_>,
    actions: &[Action],
) -> anyhow::Result<Option<End>> {
    let mut end = None;
    for &action in actions {
        match action {
            Action::Start {
                member,
                generation,
                standby,
            } => {
                let spec = &children.list[member].spec;
                let child = spawn(
                    ctx.run,
                    spec,
                    ctx.launch,
                    ctx.options,
                    generation,
                    ctx.start_ns,
                    ctx.start_unix_ns,
                    log_fd(ctx.input_logs, &spec.name),
                    standby,
                )?;
                let spawned = Instant::now();
                // Its ports are dead but still count until someone removes them. Cleaning after
                // the spawn keeps it off the restart's critical path (the limits leave room).
                ctx.node.cleanup_dead_nodes();
                let pid = child.id();
                children.list[member].child = Some(child);
                let started = children.on(Input::Started { member, pid }, spawned);
                carry_out(children, ports, ctx, &started)?;
            }
            Action::Kill { member, reason } => {
                if reason == KillReason::Watchdog && ctx.options.progress {
                    let m = children.core.member(member);
                    let spec = &children.list[member].spec;
                    eprintln!(
                        "\npfnav: watchdog: {} (pid {}) has published nothing for {:.1} s (limit \
                         {} ticks): killing it",
                        spec.name,
                        m.pid(),
                        m.liveness().watched_silence(Instant::now()).as_secs_f64(),
                        spec.watchdog_ticks()
                    );
                }
                children.kill(member, reason);
            }
            Action::RestartUnderWay { member } => {
                let p = &mut children.list[member];
                p.since_ns = ipc::monotonic_ns();
                p.frame_ns = None;
            }
            Action::GenerationEnded { member } => {
                let p = &mut children.list[member];
                p.ended = p.ended.add(&p.status);
                p.status = frames::NodeStatusFrame::default();
            }
            Action::Promote { primary, standby } => {
                children.list.swap(primary, standby);
                let (head, tail) = children.list.split_at_mut(standby);
                let (promoted, dead) = (&mut head[primary], &mut tail[0]);
                promoted.ended = dead.ended;
                promoted.since_ns = dead.since_ns;
                promoted.frame_ns = dead.frame_ns.take();
                dead.ended = Totals::default();
                let m = children.core.member(primary);
                tracing::info!(process = %promoted.spec.name, pid = m.pid(), generation = m.generation(), "standby promoted");
            }
            Action::AnnounceRestart {
                member,
                generation,
                tick,
            } => {
                let spec = &children.list[member].spec;
                let mut notice = RunNoticeFrame {
                    kind: NoticeKind::Restart.code(),
                    role: spec.role.code(),
                    module: ctx.launch.slot(spec).unwrap_or(0xFF),
                    generation,
                    ..RunNoticeFrame::default()
                };
                notice.header.tick = tick;
                notice.set_name(&spec.name);
                ports.notice(notice, &mut ctx.notices);
            }
            Action::Reply {
                request_id,
                outcome,
                old_pid,
                new_pid,
                generation,
            } => {
                let mut reply = RestartReplyFrame {
                    request_id,
                    outcome: outcome_code(outcome),
                    old_pid,
                    new_pid,
                    generation,
                    ..RestartReplyFrame::default()
                };
                reply.header.stamp_ns = ipc::monotonic_ns();
                reply.set_names(&ctx.launch.names());
                let _ = ports.restart_replies.publish(&reply);
            }
            Action::StayDown { member, deaths } => {
                let spec = &children.list[member].spec;
                // Its restarts never stop the run: it stays down, the robot goes on.
                eprintln!(
                    "\npfnav: warning: the {} died {deaths} times within {} s: not restarting \
                     it again; the run goes on without it",
                    match spec.role {
                        Role::Bridge => "bridge to the other hosts",
                        Role::Ros2 => "ROS 2 bridge",
                        _ => "Foxglove bridge",
                    },
                    spec.window_s
                );
            }
            Action::RestartTimed {
                member,
                since,
                failover,
            } => {
                let p = &children.list[member];
                let ms = match (failover, ctx.options.mode, p.frame_ns) {
                    // Real time: to the frame's own publication (its stamp), not to when this
                    // loop saw it.
                    (true, Mode::Realtime, Some(stamp)) => {
                        stamp.saturating_sub(p.since_ns) as f64 / 1e6
                    }
                    _ => since.elapsed().as_secs_f64() * 1e3,
                };
                if failover {
                    ctx.failover_ms.push(ms);
                } else {
                    ctx.restart_ms.push(ms);
                }
            }
            Action::EndRun(cause) => end = Some(cause),
            Action::HandleEvent { .. } | Action::PublishMission | Action::FirstFrame { .. } => {}
        }
    }
    Ok(end)
}

fn outcome_code(outcome: ReplyOutcome) -> u8 {
    match outcome {
        ReplyOutcome::Restarted => RestartOutcome::Restarted,
        ReplyOutcome::UnknownProcess => RestartOutcome::UnknownProcess,
        ReplyOutcome::NotRestartable => RestartOutcome::NotRestartable,
        ReplyOutcome::Busy => RestartOutcome::Busy,
        ReplyOutcome::Stopping => RestartOutcome::Stopping,
    }
    .code()
}

/// How a child ended, to the machine.
pub(super) fn exit_of(exit: ExitStatus) -> Exit {
    match exit.code() {
        Some(code) => Exit::code(code),
        None => Exit::SIGNALLED,
    }
}

/// Why a death of `spec`'s process `pid` (`exit`, killed for `reason` if the supervisor killed
/// it) ends the run, as the run's error says it.
pub(super) fn death_message(
    spec: &ProcessSpec,
    pid: u32,
    cause: EndCause,
    reason: Option<KillReason>,
    exit: ExitStatus,
) -> String {
    let why = || match reason {
        Some(KillReason::Watchdog) => format!(
            "was killed: it published nothing for more than {} ticks of 50 ms (its watchdog \
             limit)",
            spec.watchdog_ticks()
        ),
        _ => format!("ended: {exit}"),
    };
    match cause {
        EndCause::DriverDied => format!(
            "the driver (pid {pid}) {}. It is the robot: the run ends here",
            why()
        ),
        // Its message is in its log.
        EndCause::RecorderFailed => format!(
            "the recorder (pid {pid}) ended: {exit}: the record cannot be written; the run ends \
             here"
        ),
        EndCause::NotRestarted => format!(
            "process {:?} (pid {pid}) {}; its restart policy is {:?}",
            spec.name,
            why(),
            spec.restart
        ),
        EndCause::DiedTooOften { deaths } => format!(
            "process {:?} died {deaths} times within {} s: giving up",
            spec.name, spec.window_s
        ),
    }
}

/// Reaps every child that has ended, without waiting for any, and tells the machine, which
/// schedules its restart by its launch policy (the backoff is a due time), promotes its standby,
/// or ends the run (the driver is the robot: its death ends the run).
pub(super) fn reap(
    children: &mut Children,
    ports: &Ports,
    ctx: &mut Supervision<'_>,
    now: Instant,
) -> anyhow::Result<()> {
    for i in 0..children.list.len() {
        let p = &mut children.list[i];
        let Some(child) = &mut p.child else { continue };
        let Some(exit) = child.try_wait()? else {
            continue;
        };
        p.child = None;
        let m = children.core.member(i);
        tracing::info!(process = %p.spec.name, pid = m.pid(), generation = m.generation(), standby = m.standby(), %exit, reason = ?m.killed(), "ended");
        let pid = m.pid();
        if ctx.node.termination_requested() {
            children.on(Input::Terminating, now);
        }
        let actions = children.on(
            Input::Exited {
                member: i,
                exit: exit_of(exit),
            },
            now,
        );
        if let Some(Action::EndRun(End::Died { cause, reason, .. })) = actions
            .iter()
            .find(|a| matches!(a, Action::EndRun(End::Died { .. })))
        {
            let spec = &children.list[i].spec;
            bail!(
                "{}{}",
                death_message(spec, pid, *cause, *reason, exit),
                last_words(ctx.run, &spec.name)
            );
        }
        carry_out(children, ports, ctx, &actions)?;
    }
    Ok(())
}

/// Answers `pfnav restart` (the machine kills the named process, and replies once its next
/// generation has started, or refuses) and `pfnav stop`: true when the run is to end, as on
/// Ctrl-C.
pub(super) fn answer_requests(
    children: &mut Children,
    ports: &Ports,
    ctx: &mut Supervision<'_>,
    now: Instant,
) -> anyhow::Result<bool> {
    let mut actions = Vec::new();
    ports.restart_requests.drain(|request| {
        let input_name;
        let input = if request.action() == Some(RequestAction::Stop) {
            Input::StopRequested {
                request_id: request.request_id,
            }
        } else {
            input_name = request.name();
            Input::RestartRequested {
                name: &input_name,
                request_id: request.request_id,
            }
        };
        children.core.on(input, now, &mut actions);
    });
    Ok(carry_out(children, ports, ctx, &actions)? == Some(End::Stopped))
}

/// Follows restarts under way: hands the machine the first frames of new generations and the
/// latest command (`command`: the default, tick 0 of generation 0, before any); it says when a
/// restarted process is to be told the mission again and when a restart is over.
pub(super) fn track_restarts(
    children: &mut Children,
    ports: &Ports,
    mission: &Mission,
    command: &MotorCommand,
    ctx: &mut Supervision<'_>,
) -> anyhow::Result<()> {
    let now = Instant::now();
    let mut seen = Vec::new();
    for i in 0..children.list.len() {
        if !children.core.awaits_first_frame(i) {
            continue;
        }
        let Some(slot) = ctx.launch.slot(&children.list[i].spec) else {
            continue;
        };
        let Some((_, sub)) = ports.potentials.iter().find(|(m, _)| m.0 == slot) else {
            continue;
        };
        // The first frame of the new generation, not the latest: this loop may see them late.
        let mut first_ns = None;
        sub.drain(|f| {
            seen.clear();
            let frame = Input::Frame {
                member: i,
                generation: f.header.generation,
                tick: f.header.tick,
            };
            children.core.on(frame, now, &mut seen);
            if seen.contains(&Action::FirstFrame { member: i }) {
                first_ns = Some(f.header.stamp_ns);
            }
        });
        if first_ns.is_some() {
            children.list[i].frame_ns = first_ns;
        }
    }
    let actions = children.on(
        Input::Command {
            tick: command.header.tick,
            generation: command.header.generation,
        },
        now,
    );
    carry_out(children, ports, ctx, &actions)?;
    if actions.contains(&Action::PublishMission) {
        publish_mission(ports, mission, ctx.options.mode, ctx.start_ns)?;
    }
    Ok(())
}
