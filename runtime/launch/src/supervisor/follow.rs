//! The event loop of a run: follows MapNavi's events through the mission state machine, takes
//! the processes' status reports, runs the watchdog, and shows the status line.

use super::ports::{Ports, publish_mission};
use super::process::{Process, Totals, kill};
use super::report::{EndedBy, ModeCheck, module_names};
use super::restart::{
    Supervision, answer_restart_requests, inject_chaos, reap, start_due, track_restarts,
};
use crate::node::Mode;
use ::supervisor::KillReason;
use ::supervisor::events::EventGate;
use ::supervisor::takeover::ChaosClock;
use anyhow::bail;
use frames::{MissionEventKind, MotorCommand, NoticeKind, PoseFrame, RunNoticeFrame};
use ipc::WaitOutcome;
use map::scenario::Scenario;
use mission::engine::EventRecord;
use mission::mission::Mission;
use std::time::{Duration, Instant};

/// The event loop's longest wait: how often it looks at the watchdog, the chaos schedule and the
/// progress line when no frame wakes it.
pub(super) const LOOP_PERIOD: Duration = Duration::from_millis(50);

/// While a killed child has not been reaped yet, the loop looks again this soon (SIGKILL takes
/// well under a millisecond to end a process; the restart follows the reap).
pub(super) const REAP_POLL: Duration = Duration::from_millis(2);

pub(super) struct Outcome {
    pub(super) reached_goal: bool,
    pub(super) ended_by: EndedBy,
    pub(super) pose: PoseFrame,
    pub(super) events: Vec<EventRecord>,
    pub(super) mode_checks: Vec<ModeCheck>,
}

/// Takes every status report into its process's record: a report is a sign of life.
pub(super) fn take_status(processes: &mut [Process], ports: &Ports, now: Instant) {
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

/// How long the loop may wait now: until the next restart is due, soon when a killed child
/// awaits reaping, and at most [`LOOP_PERIOD`].
pub(super) fn next_wait(processes: &[Process], now: Instant) -> Duration {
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

pub(super) fn follow(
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

/// The watchdog and the staleness record: kills a process that is alive but silent past its
/// watchdog limit; notes when processes go stale and come back.
pub(super) fn watch(processes: &mut [Process], now: Instant, progress: bool) {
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
