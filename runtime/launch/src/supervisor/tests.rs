//! Tests of the supervisor's shell: process arguments, restart scheduling and `--chaos` checks.

use super::follow::{LOOP_PERIOD, REAP_POLL, next_wait};
use super::process::{Process, Start, node_args};
use super::restart::schedule_restart;
use super::{Chaos, DEFAULT_LOCKSTEP_SPIN_US, SuperviseOptions, check_chaos};
use crate::launch::{Launch, ProcessSpec};
use crate::node::{Mode, NodeArgs};
use crate::role::Role;
use ::supervisor::KillReason;
use ipc::RunId;
use mission::engine::RunMethod;
use std::process::ExitStatus;
use std::time::{Duration, Instant};

/// A record of the built-in launch's process `name` with no child, as the supervisor
/// keeps it once the child is reaped, under `settings` added to its launch entry.
fn reaped(name: &str, settings: &str) -> Process {
    let entry = format!("name = \"{name}\"\n");
    let text = include_str!("../../default.toml").replace(&entry, &format!("{entry}{settings}\n"));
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
