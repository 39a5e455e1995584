//! The event loop of a run: follows MapNavi's events through the mission state machine, takes
//! the processes' status reports, feeds the supervisor's machine each turn (chaos, the watchdog,
//! the starts due, the step limit), and shows the status line.

use super::ports::{Ports, publish_mission};
use super::process::{Children, Totals, reported};
use super::report::{EndedBy, ModeCheck, module_names};
use super::restart::{Supervision, answer_requests, carry_out, reap, track_restarts};
use crate::node::Mode;
use ::supervisor::machine::{Action, End, Input};
use anyhow::bail;
use frames::{MissionEventKind, MotorCommand, NoticeKind, PoseFrame, RunNoticeFrame};
use ipc::WaitOutcome;
use map::scenario::Scenario;
use mission::engine::EventRecord;
use mission::mission::Mission;
use std::time::{Duration, Instant};

/// How long a lockstep run that reached the goal waits for the goal's tick to be composed.
const GOAL_COMPOSE_WAIT: Duration = Duration::from_secs(10);

pub(super) struct Outcome {
    pub(super) reached_goal: bool,
    pub(super) ended_by: EndedBy,
    pub(super) pose: PoseFrame,
    pub(super) events: Vec<EventRecord>,
    pub(super) mode_checks: Vec<ModeCheck>,
}

/// Takes every status report into its process's record: a report is a sign of life.
pub(super) fn take_status(children: &mut Children, ports: &Ports, now: Instant) {
    ports.status.drain(|status| {
        // By pid and role: over hosts, a module of another host (its status comes through the
        // bridge) may have the pid of one of ours.
        if let Some(i) = (0..children.list.len()).find(|&i| {
            children.pid(i) == status.pid && children.list[i].spec.role.code() == status.role
        }) {
            children.list[i].status = *status;
            let state = reported(status.state);
            children.on(Input::Heard { member: i, state }, now);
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

pub(super) fn follow(
    children: &mut Children,
    ports: &Ports,
    calm: &ipc::Waiter,
    watchful: &ipc::Waiter,
    mission: &mut Mission,
    scenario: &Scenario,
    ctx: &mut Supervision<'_>,
) -> anyhow::Result<Outcome> {
    let options = ctx.options;
    let start_ns = ctx.start_ns;
    let mut events = Vec::new();
    let mut mode_checks = Vec::new();
    let mut pose = PoseFrame::default();
    let mut command = MotorCommand::default();
    let mut last_progress = Instant::now();
    let mut status_line = crate::status::StatusLine::new(options.progress);
    // In lockstep, the goal's tick and its pose once MapNavi raised GOAL: the run ends when
    // the composer has composed that tick, which a restart (a chaos kill on that very tick)
    // can hold back, so that the record has every tick up to the goal's. It waits at most
    // GOAL_COMPOSE_WAIT for it.
    let mut goal_pending: Option<(u64, PoseFrame, Instant)> = None;
    loop {
        let waiter =
            if children.core.restarting() || !options.chaos.is_empty() || goal_pending.is_some() {
                watchful
            } else {
                calm
            };
        let outcome = waiter.wait(children.core.next_wait(Instant::now()))?;
        ports.refresh_connections();
        if let WaitOutcome::TerminationRequested = outcome
            && children.on(Input::Interrupted, Instant::now()) == [Action::EndRun(End::Interrupted)]
        {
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
        let mut goal = None;
        let mut failure = None;
        let now = Instant::now();
        ports.events.drain(|event| {
            if failure.is_some() || goal.is_some() || goal_pending.is_some() {
                return;
            }
            let answer = children.on(
                Input::Event {
                    tick: event.header.tick,
                    goal: event.kind == MissionEventKind::Goal.code(),
                },
                now,
            );
            let Some(previous_state_in_force) = answer.iter().find_map(|a| match a {
                Action::HandleEvent {
                    previous_state_in_force,
                } => Some(*previous_state_in_force),
                _ => None,
            }) else {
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
                && previous_state_in_force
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
            if answer.contains(&Action::EndRun(End::Goal)) {
                goal = Some(event.header.tick);
            }
        });
        if let Some(failure) = failure {
            bail!(failure);
        }
        if let Some(tick) = goal {
            goal_pending = Some((tick, pose, now));
        }
        if let Some((tick, goal_pose, since)) = goal_pending
            && (options.mode != Mode::Lockstep || {
                ports.command.latest_into(&mut command);
                let composed = command.header.tick >= tick;
                if !composed && since.elapsed() > GOAL_COMPOSE_WAIT {
                    tracing::warn!(
                        tick,
                        "the goal's tick was never composed: the run ends without it"
                    );
                    true
                } else {
                    composed
                }
            })
        {
            return Ok(Outcome {
                reached_goal: true,
                ended_by: EndedBy::Goal,
                pose: goal_pose,
                events,
                mode_checks,
            });
        }
        let now = Instant::now();
        take_status(children, ports, now);
        ports.pose.latest_into(&mut pose);
        if answer_requests(children, ports, ctx, now)? {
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
        reap(children, ports, ctx, now)?;
        // Chaos, the watchdog, the starts due, the step limit.
        let turn = children.on(
            Input::Tick {
                tick: pose.header.tick,
            },
            now,
        );
        if carry_out(children, ports, ctx, &turn)? == Some(End::StepLimit) {
            return Ok(Outcome {
                reached_goal: false,
                ended_by: EndedBy::StepLimit,
                pose,
                events,
                mode_checks,
            });
        }
        ports.command.latest_into(&mut command);
        track_restarts(children, ports, mission, &command, ctx)?;
        // A restarted observer gets the notices it missed (history) once the writer sends or
        // updates its connections; notices are rare, so update here.
        let _ = ports.notices.update_connections();
        // Likewise the module control, for a tool that joins late (`pfnav top` shows the leg).
        let _ = ports.control.update_connections();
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
            let fields = status_fields(children, mission, &pose, &command, eta_s, last_progress);
            status_line.show(last_progress, &fields);
        }
    }
}

/// The status line's fields: tick, mission state, leg, the latest command, the ETA, deadline
/// misses, fail-safe ticks, watchdog restarts, and the processes stale now with how long they
/// have been silent.
fn status_fields(
    children: &Children,
    mission: &Mission,
    pose: &PoseFrame,
    command: &MotorCommand,
    eta_s: Option<f64>,
    now: Instant,
) -> crate::status::StatusFields {
    let (from, to) = mission.leg();
    let totals: Vec<Totals> = children.list.iter().map(|p| p.totals()).collect();
    let misses: u64 = totals.iter().map(|t| t.deadline_misses).sum();
    let fail_safe: u64 = totals.iter().map(|t| t.fail_safe_ticks).sum();
    let members = children.core.members();
    let watchdog: u32 = members.iter().map(|m| m.watchdog_restarts()).sum();
    let stale: Vec<String> = members
        .iter()
        .filter(|m| m.liveness().is_stale(now, m.config().stale_limit))
        .map(|m| {
            format!(
                "{} {:.1} s",
                m.config().name,
                m.liveness().silence(now).as_secs_f64()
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
