//! Deaths and restarts: reaping children, judging each death by its launch policy, starting
//! the next generation when due, promoting a hot standby, answering `pfnav restart` and
//! `pfnav stop`, timing restarts, and the faults `--chaos` injects.

use super::options::{Chaos, SuperviseOptions};
use super::ports::{Ports, publish_mission};
use super::process::{PendingRestart, Process, Totals, kill, last_words, log_fd, spawn};
use crate::launch::{Launch, RestartPolicy};
use crate::node::Mode;
use crate::role::Role;
use ::supervisor::takeover::{
    ChaosClock, RestartAnswer, RestartTarget, StandbyView, Takeover, next_generation,
    on_primary_death, restart_request,
};
use ::supervisor::{Death, EndCause, Exit, KillReason, Verdict};
use anyhow::bail;
use frames::{
    MotorCommand, NodeState, NodeStatusFrame, NoticeKind, RequestAction, RestartOutcome,
    RestartReplyFrame, RunNoticeFrame,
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

/// Reaps every child that has ended, without waiting for any, and schedules its restart by its
/// launch policy (the backoff is a due time, see [`start_due`]); fails the run when the policy
/// says so (the driver is the robot: its death ends the run).
pub(super) fn reap(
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
pub(super) fn schedule_restart(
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
pub(super) fn start_due(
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
        if processes[i].standby
            && processes
                .iter()
                .any(|q| &q.spec.name == name && q.pending.is_some_and(|p| p.failover))
        {
            // Not before the promoted standby's first frame: starting a process (and the
            // dead-node cleanup after it) would hold this loop while the takeover is timed.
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
pub(super) fn answer_restart_requests(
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
pub(super) fn track_restarts(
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
pub(super) fn inject_chaos(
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
