//! Every decision of the machine, driven by a made-up time (one base `Instant` and offsets).

use super::*;

const STALE: Duration = Duration::from_millis(300);
const WATCHDOG: Duration = Duration::from_millis(500);
const GRACE: Duration = Duration::from_secs(10);

/// A run and its clock: every input is given at `base + ms`.
struct Run {
    sup: Supervisor,
    base: Instant,
}

fn member(name: &str, kind: Kind) -> MemberConfig {
    MemberConfig {
        name: name.to_owned(),
        kind,
        policy: RestartPolicy::OnFailure,
        window: RestartWindow::new(Duration::from_secs(10), 2, 100, 60_000),
        stale_limit: STALE,
        watchdog_limit: WATCHDOG,
        startup_grace: GRACE,
        publishes_potentials: kind == Kind::Worker,
        has_standby: false,
    }
}

fn config(pace: Pace, part: Part, chaos: &[(&str, u64)]) -> Config {
    Config {
        pace,
        part,
        chaos: chaos.iter().map(|(n, e)| (n.to_string(), *e)).collect(),
    }
}

const ROBOT: Part = Part::Robot { max_steps: 1_000 };

impl Run {
    /// The built-in launch's shape: driver 0, avoid 1, composer 2 (pids 100, 101, 102).
    fn new() -> Self {
        Self::with(config(Pace::Lockstep, ROBOT, &[]), |_| {})
    }

    fn with(config: Config, edit: impl Fn(&mut MemberConfig)) -> Self {
        let base = Instant::now();
        let mut sup = Supervisor::new(config);
        for (i, (name, kind)) in [
            ("driver", Kind::Driver),
            ("avoid", Kind::Worker),
            ("composer", Kind::Worker),
        ]
        .into_iter()
        .enumerate()
        {
            let mut m = member(name, kind);
            m.publishes_potentials = name == "avoid";
            edit(&mut m);
            sup.add(m, 100 + i as u32, 0, false, base);
        }
        Self { sup, base }
    }

    /// Avoid (1) with a standby (2, pid 200, generation 1); the composer is 3.
    fn with_standby(pace: Pace) -> Self {
        let base = Instant::now();
        let mut sup = Supervisor::new(config(pace, ROBOT, &[]));
        sup.add(member("driver", Kind::Driver), 100, 0, false, base);
        let mut avoid = member("avoid", Kind::Worker);
        avoid.has_standby = true;
        sup.add(avoid.clone(), 101, 0, false, base);
        sup.add(avoid, 200, 1, true, base);
        let mut composer = member("composer", Kind::Worker);
        composer.publishes_potentials = false;
        sup.add(composer, 102, 0, false, base);
        Self { sup, base }
    }

    fn at(&self, ms: u64) -> Instant {
        self.base + Duration::from_millis(ms)
    }

    fn on(&mut self, input: Input<'_>, ms: u64) -> Vec<Action> {
        let mut out = Vec::new();
        let now = self.at(ms);
        self.sup.on(input, now, &mut out);
        out
    }

    fn exited(&mut self, member: usize, exit: Exit, ms: u64) -> Vec<Action> {
        self.on(Input::Exited { member, exit }, ms)
    }

    fn tick(&mut self, tick: u64, ms: u64) -> Vec<Action> {
        self.on(Input::Tick { tick }, ms)
    }

    /// Every member reports `state` at `ms`.
    fn all_heard(&mut self, state: Reported, ms: u64) {
        for member in 0..self.sup.members().len() {
            self.on(Input::Heard { member, state }, ms);
        }
    }

    /// Carries out every start asked for in `actions`, as pids from `pid` up.
    fn start(&mut self, actions: &[Action], pid: u32, ms: u64) -> Vec<Action> {
        let mut out = Vec::new();
        for (k, a) in actions.iter().enumerate() {
            if let Action::Start { member, .. } = *a {
                out.extend(self.on(
                    Input::Started {
                        member,
                        pid: pid + k as u32,
                    },
                    ms,
                ));
            }
        }
        out
    }
}

fn starts(actions: &[Action]) -> Vec<(usize, u32)> {
    actions
        .iter()
        .filter_map(|a| match *a {
            Action::Start {
                member, generation, ..
            } => Some((member, generation)),
            _ => None,
        })
        .collect()
}

fn kills(actions: &[Action]) -> Vec<(usize, KillReason)> {
    actions
        .iter()
        .filter_map(|a| match *a {
            Action::Kill { member, reason } => Some((member, reason)),
            _ => None,
        })
        .collect()
}

fn ends(actions: &[Action]) -> Vec<End> {
    actions
        .iter()
        .filter_map(|a| match *a {
            Action::EndRun(end) => Some(end),
            _ => None,
        })
        .collect()
}

#[test]
fn a_crashed_module_restarts_after_its_backoff_with_the_next_generation() {
    let mut run = Run::new();
    let out = run.exited(1, Exit::SIGNALLED, 1_000);
    assert_eq!(
        out,
        [
            Action::RestartUnderWay { member: 1 },
            Action::GenerationEnded { member: 1 }
        ]
    );
    assert_eq!(run.sup.member(1).restart_due(), Some(run.at(1_100)));
    assert!(
        starts(&run.tick(5, 1_099)).is_empty(),
        "not before its due time"
    );
    let out = run.tick(6, 1_100);
    assert_eq!(starts(&out), [(1, 1)]);
    let out = run.start(&out, 300, 1_101);
    assert_eq!(
        out,
        [Action::AnnounceRestart {
            member: 1,
            generation: 1,
            tick: 6
        }]
    );
    let m = run.sup.member(1);
    assert_eq!((m.pid(), m.generation(), m.restarts()), (300, 1, 1));
    assert!(m.alive());
}

#[test]
fn the_backoff_doubles_with_each_restart_in_the_window() {
    let mut run = Run::new();
    run.exited(1, Exit::SIGNALLED, 0);
    let out = run.tick(1, 100);
    run.start(&out, 300, 100);
    run.exited(1, Exit::SIGNALLED, 1_000);
    assert_eq!(run.sup.member(1).restart_due(), Some(run.at(1_200)));
}

#[test]
fn a_module_dying_more_often_than_its_window_allows_ends_the_run() {
    let mut run = Run::new();
    for (k, ms) in [0, 1_000].into_iter().enumerate() {
        run.exited(1, Exit::SIGNALLED, ms);
        let out = run.tick(1, ms + 500);
        run.start(&out, 300 + k as u32, ms + 500);
    }
    let out = run.exited(1, Exit::SIGNALLED, 2_000);
    assert_eq!(
        ends(&out),
        [End::Died {
            member: 1,
            cause: EndCause::DiedTooOften { deaths: 3 },
            reason: None
        }]
    );
    assert!(!out.contains(&Action::GenerationEnded { member: 1 }));
}

#[test]
fn an_observer_dying_too_often_stays_down_and_the_run_goes_on() {
    let mut run = Run::new();
    let mut bridge = member("foxglove", Kind::Observer);
    bridge.window = RestartWindow::new(Duration::from_secs(10), 1, 0, 60_000);
    let i = run.sup.add(bridge, 400, 0, false, run.base);
    run.exited(i, Exit::code(0), 0);
    let out = run.tick(1, 0);
    run.start(&out, 401, 0);
    let out = run.exited(i, Exit::code(0), 10);
    assert_eq!(
        out,
        [
            Action::StayDown {
                member: i,
                deaths: 2
            },
            Action::GenerationEnded { member: i }
        ]
    );
    assert_eq!(run.sup.member(i).restart_due(), None);
    assert_eq!(run.sup.member(i).restarting(), None);
    assert!(starts(&run.tick(2, 60_000)).is_empty());
}

#[test]
fn the_driver_dying_ends_the_run() {
    let mut run = Run::new();
    assert_eq!(
        ends(&run.exited(0, Exit::code(0), 5)),
        [End::Died {
            member: 0,
            cause: EndCause::DriverDied,
            reason: None
        }]
    );
}

#[test]
fn a_clean_exit_under_on_failure_ends_the_run_and_under_always_restarts() {
    let mut run = Run::new();
    assert_eq!(
        ends(&run.exited(1, Exit::code(0), 5)),
        [End::Died {
            member: 1,
            cause: EndCause::NotRestarted,
            reason: None
        }]
    );
    let mut run = Run::with(config(Pace::Lockstep, ROBOT, &[]), |m| {
        m.policy = RestartPolicy::Always
    });
    assert!(ends(&run.exited(1, Exit::code(0), 5)).is_empty());
    assert_eq!(run.sup.member(1).restart_due(), Some(run.at(105)));
}

#[test]
fn deaths_while_the_run_is_ending_restart_nothing() {
    let mut run = Run::new();
    run.on(Input::Terminating, 0);
    assert!(
        run.exited(0, Exit::SIGNALLED, 1).is_empty(),
        "not even the driver"
    );
    assert!(run.exited(1, Exit::SIGNALLED, 1).is_empty());
    assert_eq!(run.sup.member(1).restart_due(), None);
    assert!(!run.sup.member(1).alive());
}

#[test]
fn the_watchdog_kills_a_silent_process_once_and_it_comes_back() {
    let mut run = Run::new();
    run.all_heard(Reported::Running, 0);
    for member in [0, 2] {
        run.on(
            Input::Heard {
                member,
                state: Reported::Running,
            },
            600,
        );
    }
    assert!(kills(&run.tick(10, 500)).is_empty(), "at the limit");
    let out = run.tick(11, 501);
    assert_eq!(kills(&out), [(1, KillReason::Watchdog)]);
    assert!(out.contains(&Action::RestartUnderWay { member: 1 }));
    assert_eq!(run.sup.member(1).watchdog_restarts(), 1);
    assert!(kills(&run.tick(12, 700)).is_empty(), "being killed already");
    // Killed by the supervisor, it restarts whatever its exit, after its backoff.
    let out = run.exited(1, Exit::code(0), 702);
    assert!(ends(&out).is_empty());
    assert_eq!(run.sup.member(1).killed(), None);
    assert_eq!(run.sup.member(1).restart_due(), Some(run.at(802)));
}

#[test]
fn a_new_generation_has_its_startup_grace_before_the_watchdog() {
    let mut run = Run::new();
    run.all_heard(Reported::Running, 0);
    run.exited(1, Exit::SIGNALLED, 0);
    let out = run.tick(1, 100);
    run.start(&out, 300, 100);
    let quiet = |run: &mut Run, ms| {
        for member in [0, 2] {
            run.on(
                Input::Heard {
                    member,
                    state: Reported::Running,
                },
                ms,
            );
        }
    };
    quiet(&mut run, 10_600);
    assert!(kills(&run.tick(2, 10_600)).is_empty());
    quiet(&mut run, 10_601);
    assert_eq!(kills(&run.tick(3, 10_601)), [(1, KillReason::Watchdog)]);
}

#[test]
fn staleness_is_recorded_as_episodes_and_the_longest_silence() {
    let mut run = Run::new();
    run.tick(1, 200);
    run.tick(2, 400);
    run.tick(3, 450);
    run.all_heard(Reported::Running, 460);
    run.tick(4, 470);
    let l = run.sup.member(1).liveness();
    assert_eq!(l.stale_episodes(), 1);
    assert_eq!(l.longest_silence(), Duration::from_millis(450));
}

#[test]
fn the_watchdog_leaves_a_dead_process_alone() {
    let mut run = Run::new();
    run.exited(1, Exit::SIGNALLED, 0);
    run.on(Input::Tick { tick: 1 }, 50);
    // Its restart waits: a huge backoff.
    let mut run = Run::with(config(Pace::Lockstep, ROBOT, &[]), |m| {
        m.window = RestartWindow::new(Duration::from_secs(10), 2, 60_000, 60_000)
    });
    run.exited(1, Exit::SIGNALLED, 0);
    let out = run.tick(1, 30_000);
    assert!(!kills(&out).iter().any(|&(m, _)| m == 1));
}

#[test]
fn chaos_kills_its_process_on_schedule_and_lets_a_restarting_one_pass() {
    let mut run = Run::with(config(Pace::Lockstep, ROBOT, &[("avoid", 10)]), |_| {});
    run.all_heard(Reported::Running, 0);
    assert!(kills(&run.tick(9, 10)).is_empty());
    assert_eq!(kills(&run.tick(10, 20)), [(1, KillReason::Chaos)]);
    run.exited(1, Exit::SIGNALLED, 21);
    let out = run.tick(11, 200);
    run.start(&out, 300, 200);
    // At tick 20 its restart is still under way (no frame composed yet): the strike passes.
    assert!(kills(&run.tick(20, 210)).is_empty());
    run.on(
        Input::Frame {
            member: 1,
            generation: 1,
            tick: 21,
        },
        220,
    );
    run.on(
        Input::Command {
            tick: 21,
            generation: 0,
        },
        220,
    );
    assert_eq!(kills(&run.tick(30, 230)), [(1, KillReason::Chaos)]);
}

#[test]
fn a_ready_standby_takes_over_at_once_and_a_fresh_one_starts_behind_it() {
    let mut run = Run::with_standby(Pace::Lockstep);
    run.all_heard(Reported::Ready, 0);
    let out = run.exited(1, Exit::SIGNALLED, 1_000);
    assert_eq!(
        out,
        [
            Action::RestartUnderWay { member: 1 },
            Action::GenerationEnded { member: 1 },
            Action::Promote {
                primary: 1,
                standby: 2
            },
            Action::AnnounceRestart {
                member: 1,
                generation: 1,
                tick: 0
            },
        ]
    );
    let promoted = run.sup.member(1);
    assert_eq!((promoted.pid(), promoted.standby()), (200, false));
    assert_eq!(promoted.failovers(), 1);
    assert!(
        promoted
            .restarting()
            .is_some_and(|r| r.failover && r.announced)
    );
    let fresh = run.sup.member(2);
    assert!(fresh.standby() && fresh.restart_due() == Some(run.at(1_000)));
    // The fresh standby waits for the promoted one's first frame.
    run.all_heard(Reported::Running, 1_000);
    assert!(starts(&run.tick(5, 1_000)).is_empty());
    assert_eq!(run.sup.next_wait(run.at(1_000)), REAP_POLL);
    let out = run.on(
        Input::Frame {
            member: 1,
            generation: 1,
            tick: 6,
        },
        1_010,
    );
    assert_eq!(out, [Action::FirstFrame { member: 1 }]);
    let out = run.on(
        Input::Command {
            tick: 5,
            generation: 0,
        },
        1_010,
    );
    assert_eq!(
        out,
        [Action::RestartTimed {
            member: 1,
            since: run.at(1_000),
            failover: true
        }]
    );
    let out = run.tick(6, 1_011);
    assert_eq!(starts(&out), [(2, 2)], "above the promoted generation");
    assert!(
        run.start(&out, 201, 1_011).is_empty(),
        "a standby is not announced"
    );
    assert_eq!(run.sup.member(2).restarts(), 0);
}

#[test]
fn a_standby_not_yet_ready_is_killed_and_the_primary_restarts() {
    let mut run = Run::with_standby(Pace::Lockstep);
    run.on(
        Input::Heard {
            member: 2,
            state: Reported::Starting,
        },
        0,
    );
    let out = run.exited(1, Exit::SIGNALLED, 1_000);
    assert_eq!(kills(&out), [(2, KillReason::Overtaken)]);
    assert!(!out.iter().any(|a| matches!(a, Action::Promote { .. })));
    assert!(
        !out.contains(&Action::RestartUnderWay { member: 2 }),
        "a standby's restart is not timed"
    );
    // The standby comes back at once after its death, the primary after its backoff.
    run.exited(2, Exit::SIGNALLED, 1_001);
    assert_eq!(run.sup.member(2).restart_due(), Some(run.at(1_001)));
    let out = run.tick(3, 1_100);
    assert_eq!(starts(&out), [(1, 2), (2, 3)]);
}

#[test]
fn a_dead_standby_leaves_the_primary_to_restart() {
    let mut run = Run::with_standby(Pace::Lockstep);
    run.all_heard(Reported::Ready, 0);
    run.exited(2, Exit::SIGNALLED, 10);
    let out = run.exited(1, Exit::SIGNALLED, 11);
    assert!(kills(&out).is_empty());
    assert!(!out.iter().any(|a| matches!(a, Action::Promote { .. })));
    assert_eq!(run.sup.member(1).restart_due(), Some(run.at(111)));
}

#[test]
fn a_promoted_standby_carries_its_primarys_restarts_window_and_reply() {
    let mut run = Run::with_standby(Pace::Lockstep);
    run.all_heard(Reported::Ready, 0);
    // One restart by hand first: it is answered by the takeover.
    let out = run.on(
        Input::RestartRequested {
            name: "avoid",
            request_id: 7,
        },
        100,
    );
    assert_eq!(kills(&out), [(1, KillReason::Operator)]);
    let out = run.exited(1, Exit::SIGNALLED, 101);
    assert!(out.contains(&Action::Reply {
        request_id: 7,
        outcome: ReplyOutcome::Restarted,
        old_pid: 101,
        new_pid: 200,
        generation: 1
    }));
    assert_eq!(run.sup.member(1).config().window.recent_restarts(), 0);
}

#[test]
fn a_restart_request_kills_and_replies_once_the_next_generation_runs() {
    let mut run = Run::new();
    let out = run.on(
        Input::RestartRequested {
            name: "avoid",
            request_id: 3,
        },
        0,
    );
    assert_eq!(
        out,
        [
            Action::Kill {
                member: 1,
                reason: KillReason::Operator
            },
            Action::RestartUnderWay { member: 1 }
        ]
    );
    // Asked again while it restarts: busy.
    let out = run.on(
        Input::RestartRequested {
            name: "avoid",
            request_id: 4,
        },
        1,
    );
    assert_eq!(out, [reply(4, ReplyOutcome::Busy)]);
    run.exited(1, Exit::SIGNALLED, 2);
    assert_eq!(
        run.sup.member(1).restart_due(),
        Some(run.at(2)),
        "at once, no backoff"
    );
    let out = run.tick(1, 2);
    let out = run.start(&out, 300, 3);
    assert_eq!(
        out[1],
        Action::Reply {
            request_id: 3,
            outcome: ReplyOutcome::Restarted,
            old_pid: 101,
            new_pid: 300,
            generation: 1
        }
    );
}

#[test]
fn restarts_by_hand_do_not_count_against_the_window() {
    let mut run = Run::new();
    for k in 0..5u64 {
        run.on(
            Input::RestartRequested {
                name: "avoid",
                request_id: k,
            },
            k * 10,
        );
        assert!(ends(&run.exited(1, Exit::SIGNALLED, k * 10 + 1)).is_empty());
        let out = run.tick(k, k * 10 + 2);
        run.start(&out, 300 + k as u32, k * 10 + 2);
    }
    assert_eq!(run.sup.member(1).restarts(), 5);
    assert_eq!(run.sup.member(1).config().window.recent_restarts(), 0);
}

#[test]
fn a_restart_request_for_an_unknown_or_unrestartable_process_is_refused() {
    let mut run = Run::new();
    let ask = |run: &mut Run, name| {
        run.on(
            Input::RestartRequested {
                name,
                request_id: 1,
            },
            0,
        )
    };
    assert_eq!(
        ask(&mut run, "bogus"),
        [reply(1, ReplyOutcome::UnknownProcess)]
    );
    assert_eq!(
        ask(&mut run, "driver"),
        [reply(1, ReplyOutcome::NotRestartable)]
    );
    let mut run = Run::with(config(Pace::Lockstep, ROBOT, &[]), |m| {
        m.policy = RestartPolicy::Never
    });
    assert_eq!(
        ask(&mut run, "avoid"),
        [reply(1, ReplyOutcome::NotRestartable)]
    );
}

#[test]
fn a_stop_request_is_answered_and_ends_the_run() {
    let mut run = Run::new();
    assert_eq!(
        run.on(Input::StopRequested { request_id: 9 }, 0),
        [
            reply(9, ReplyOutcome::Stopping),
            Action::EndRun(End::Stopped)
        ]
    );
}

#[test]
fn an_interrupt_ends_the_run() {
    let mut run = Run::new();
    assert_eq!(
        run.on(Input::Interrupted, 0),
        [Action::EndRun(End::Interrupted)]
    );
}

#[test]
fn an_event_is_handled_once_and_the_goal_ends_the_run() {
    let mut run = Run::new();
    let event = |run: &mut Run, tick, goal| run.on(Input::Event { tick, goal }, 0);
    assert_eq!(
        event(&mut run, 10, false),
        [Action::HandleEvent {
            previous_state_in_force: false
        }]
    );
    assert!(event(&mut run, 10, false).is_empty(), "a repeat");
    assert_eq!(
        event(&mut run, 11, false),
        [Action::HandleEvent {
            previous_state_in_force: false
        }]
    );
    assert_eq!(
        event(&mut run, 20, true),
        [
            Action::HandleEvent {
                previous_state_in_force: true
            },
            Action::EndRun(End::Goal)
        ]
    );
}

#[test]
fn the_step_limit_ends_the_run() {
    let mut run = Run::with(
        config(Pace::Lockstep, Part::Robot { max_steps: 100 }, &[]),
        |_| {},
    );
    run.all_heard(Reported::Running, 0);
    assert!(ends(&run.tick(99, 1)).is_empty());
    assert_eq!(ends(&run.tick(100, 2)), [End::StepLimit]);
}

#[test]
fn another_hosts_part_ends_on_the_runs_end_or_the_robots_silence() {
    let part = Part::Host {
        robot_silence: Duration::from_secs(10),
    };
    let mut run = Run::with(config(Pace::Realtime, part, &[]), |_| {});
    run.all_heard(Reported::Running, 0);
    assert!(ends(&run.tick(0, 60_000)).is_empty(), "never heard: waits");
    run.on(Input::RobotHeard { tick: 5 }, 1_000);
    assert!(
        ends(&run.tick(5, 11_000)).is_empty(),
        "silent for the limit exactly"
    );
    assert_eq!(ends(&run.tick(5, 11_001)), [End::RobotSilent]);
    assert!(ends(&run.tick(u64::MAX, 1_001)).is_empty(), "no step limit");
    assert_eq!(
        run.on(Input::RunEndAnnounced, 0),
        [Action::EndRun(End::RunEnded)]
    );
}

#[test]
fn a_restarted_module_is_told_the_mission_once_ready_and_timed_to_its_first_frame() {
    let mut run = Run::new();
    let cmd = |run: &mut Run, tick, ms| {
        run.on(
            Input::Command {
                tick,
                generation: 0,
            },
            ms,
        )
    };
    run.on(
        Input::RestartRequested {
            name: "avoid",
            request_id: 1,
        },
        0,
    );
    assert!(cmd(&mut run, 1, 1).is_empty(), "not restarted yet");
    run.exited(1, Exit::SIGNALLED, 2);
    let out = run.tick(1, 2);
    run.start(&out, 300, 2);
    run.on(
        Input::Heard {
            member: 1,
            state: Reported::Ready,
        },
        3,
    );
    assert_eq!(cmd(&mut run, 1, 4), [Action::PublishMission]);
    assert!(cmd(&mut run, 2, 5).is_empty(), "told once");
    assert!(run.sup.awaits_first_frame(1));
    // A frame of the dead generation does not count.
    let stale = Input::Frame {
        member: 1,
        generation: 0,
        tick: 2,
    };
    assert!(run.on(stale, 6).is_empty());
    let first = Input::Frame {
        member: 1,
        generation: 1,
        tick: 3,
    };
    assert_eq!(run.on(first, 7), [Action::FirstFrame { member: 1 }]);
    assert!(!run.sup.awaits_first_frame(1));
    assert_eq!(
        cmd(&mut run, 2, 8),
        [Action::RestartTimed {
            member: 1,
            since: run.at(0),
            failover: false
        }]
    );
    assert_eq!(run.sup.member(1).restarting(), None);
}

#[test]
fn in_real_time_a_restart_ends_with_the_command_of_its_first_frames_tick() {
    let mut run = Run::with(config(Pace::Realtime, ROBOT, &[]), |m| {
        m.window = RestartWindow::new(Duration::from_secs(10), 2, 0, 0)
    });
    run.exited(1, Exit::SIGNALLED, 0);
    let out = run.tick(1, 0);
    run.start(&out, 300, 0);
    let frame = Input::Frame {
        member: 1,
        generation: 1,
        tick: 40,
    };
    run.on(frame, 1);
    let cmd = |tick| Input::Command {
        tick,
        generation: 0,
    };
    assert!(run.on(cmd(39), 2).is_empty());
    assert_eq!(
        run.on(cmd(40), 3),
        [Action::RestartTimed {
            member: 1,
            since: run.at(0),
            failover: false
        }]
    );
}

#[test]
fn a_restarted_composer_is_timed_to_its_generations_first_command() {
    let mut run = Run::new();
    run.exited(2, Exit::SIGNALLED, 0);
    let out = run.tick(1, 100);
    run.start(&out, 300, 100);
    let cmd = |generation| Input::Command {
        tick: 5,
        generation,
    };
    assert!(run.on(cmd(0), 101).is_empty());
    assert_eq!(
        run.on(cmd(1), 102),
        [Action::RestartTimed {
            member: 2,
            since: run.at(0),
            failover: false
        }]
    );
}

#[test]
fn the_loop_waits_for_the_next_due_restart_and_polls_a_killed_child() {
    let mut run = Run::with(config(Pace::Lockstep, ROBOT, &[]), |m| {
        m.window = RestartWindow::new(Duration::from_secs(10), 2, 60_000, 60_000)
    });
    assert_eq!(run.sup.next_wait(run.at(0)), LOOP_PERIOD);
    assert!(!run.sup.restarting());
    run.exited(1, Exit::SIGNALLED, 0);
    assert!(run.sup.restarting());
    assert_eq!(run.sup.next_wait(run.at(0)), LOOP_PERIOD);
    assert_eq!(run.sup.next_wait(run.at(59_990)), Duration::from_millis(10));
    assert_eq!(run.sup.next_wait(run.at(60_000)), Duration::ZERO);
    run.on(
        Input::RestartRequested {
            name: "composer",
            request_id: 1,
        },
        1,
    );
    assert_eq!(run.sup.next_wait(run.at(1)), REAP_POLL);
}

#[test]
fn a_report_refreshes_liveness_only_for_its_process() {
    let mut run = Run::new();
    run.on(
        Input::Heard {
            member: 1,
            state: Reported::Running,
        },
        400,
    );
    assert!(!run.sup.member(1).liveness().is_stale(run.at(500), STALE));
    assert!(run.sup.member(2).liveness().is_stale(run.at(500), STALE));
}
