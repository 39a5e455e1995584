//! Tests of the supervisor's shell: process arguments, what the machine makes of a launch
//! entry's restart settings, the messages of a run's end, and `--chaos` checks.

use super::process::{Start, member_config, node_args};
use super::restart::{death_message, exit_of};
use super::{Chaos, DEFAULT_LOCKSTEP_SPIN_US, SuperviseOptions, check_chaos};
use crate::launch::{Launch, ProcessSpec};
use crate::node::{Mode, NodeArgs};
use crate::role::Role;
use ::supervisor::KillReason;
use ::supervisor::machine::{
    Action, Config, End, Input, LOOP_PERIOD, Pace, Part, REAP_POLL, Supervisor,
};
use ipc::RunId;
use mission::engine::RunMethod;
use std::process::ExitStatus;
use std::time::{Duration, Instant};

/// The built-in launch's process `name` under `settings` added to its launch entry, the only
/// process of a machine (index 0, pid 1), started at `now`.
fn machine_of(name: &str, settings: &str, now: Instant) -> (Supervisor, ProcessSpec) {
    let entry = format!("name = \"{name}\"\n");
    let text = include_str!("../../default.toml").replace(&entry, &format!("{entry}{settings}\n"));
    let launch = Launch::parse_named(&text, "test.toml").unwrap();
    let spec = launch
        .process
        .iter()
        .find(|p| p.name == name)
        .unwrap()
        .clone();
    machine_with(&spec, &launch, now)
}

fn machine_with(spec: &ProcessSpec, launch: &Launch, now: Instant) -> (Supervisor, ProcessSpec) {
    let mut machine = Supervisor::new(Config {
        pace: Pace::Lockstep,
        part: Part::Robot { max_steps: 1_000 },
        chaos: Vec::new(),
    });
    machine.add(member_config(spec, launch), 1, 0, false, now);
    (machine, spec.clone())
}

/// Process 0 ended (`exit`, killed for `reason` if the machine killed it) at `at`; its
/// restart, when due, is carried out at once: the actions of its death.
fn dies(
    machine: &mut Supervisor,
    exit: ExitStatus,
    reason: Option<KillReason>,
    at: Instant,
) -> Vec<Action> {
    let mut out = Vec::new();
    match reason {
        Some(KillReason::Operator) => machine.on(
            Input::RestartRequested {
                name: &machine.member(0).config().name.clone(),
                request_id: 1,
            },
            at,
            &mut out,
        ),
        Some(_) => {
            machine.on(
                Input::Tick { tick: 0 },
                at + Duration::from_secs(3_600),
                &mut out,
            );
            assert!(
                machine.member(0).killed().is_some(),
                "the watchdog kills it"
            );
        }
        None => {}
    }
    out.clear();
    machine.on(
        Input::Exited {
            member: 0,
            exit: exit_of(exit),
        },
        at,
        &mut out,
    );
    out
}

/// Starts process 0's next generation, as due at `at`.
fn restarted(machine: &mut Supervisor, at: Instant) {
    let mut out = Vec::new();
    machine.on(Input::Tick { tick: 0 }, at, &mut out);
    assert!(matches!(out[0], Action::Start { member: 0, .. }), "{out:?}");
    machine.on(Input::Started { member: 0, pid: 2 }, at, &mut out);
}

fn the_end(actions: &[Action]) -> Option<End> {
    actions.iter().find_map(|a| match a {
        Action::EndRun(end) => Some(*end),
        _ => None,
    })
}

fn killed_by_sigkill() -> ExitStatus {
    use std::os::unix::process::ExitStatusExt;
    ExitStatus::from_raw(libc::SIGKILL)
}

#[test]
fn each_process_is_given_the_runs_and_its_roles_arguments() {
    let launch = Launch::builtin().with_observers(true, true, true);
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
        ros2: true,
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
    let now = Instant::now();
    let (mut machine, _) = machine_of("compass", "backoff_ms = 60000\nmax_restarts = 3", now);
    let out = dies(
        &mut machine,
        killed_by_sigkill(),
        Some(KillReason::Watchdog),
        now,
    );
    assert_eq!(the_end(&out), None);
    assert_eq!(
        machine.member(0).restart_due(),
        Some(now + Duration::from_secs(60))
    );
    assert!(machine.member(0).restarting().is_some());
    // The loop still looks every LOOP_PERIOD (watchdog, events, signals) meanwhile ...
    assert_eq!(machine.next_wait(now), LOOP_PERIOD);
    // ... and not at all once the restart is due.
    let due = machine.member(0).restart_due().unwrap();
    assert_eq!(machine.next_wait(due), Duration::ZERO);
    // A killed child not reaped yet is looked at again within REAP_POLL.
    restarted(&mut machine, due);
    let mut out = Vec::new();
    machine.on(
        Input::RestartRequested {
            name: "compass",
            request_id: 2,
        },
        due,
        &mut out,
    );
    assert_eq!(machine.member(0).killed(), Some(KillReason::Operator));
    assert_eq!(machine.next_wait(due), REAP_POLL);
}

#[test]
fn a_process_dying_too_often_ends_the_run_and_the_bridge_stays_down() {
    let now = Instant::now();
    let (mut machine, spec) = machine_of("mapnavi", "max_restarts = 2\nwindow_s = 10", now);
    for i in 0..2 {
        let died = now + Duration::from_secs(i);
        let out = dies(&mut machine, killed_by_sigkill(), None, died);
        assert_eq!(the_end(&out), None);
        assert_eq!(
            machine.member(0).restart_due(),
            Some(died),
            "restart {i}: default backoff 0"
        );
        restarted(&mut machine, died);
    }
    let died = now + Duration::from_secs(2);
    let out = dies(&mut machine, killed_by_sigkill(), None, died);
    let Some(End::Died { cause, reason, .. }) = the_end(&out) else {
        panic!("the run goes on: {out:?}")
    };
    assert_eq!(
        death_message(&spec, 2, cause, reason, killed_by_sigkill()),
        "process \"mapnavi\" died 3 times within 10 s: giving up"
    );
    // The bridge serves viewers only: past its limit it stays down and the run goes on.
    let launch = Launch::builtin();
    let mut bridge = ProcessSpec::new("bridge", Role::Foxglove);
    bridge.max_restarts = 1;
    let (mut machine, _) = machine_with(&bridge, &launch, now);
    dies(&mut machine, killed_by_sigkill(), None, now);
    assert_eq!(machine.member(0).restart_due(), Some(now));
    restarted(&mut machine, now);
    let out = dies(&mut machine, killed_by_sigkill(), None, now);
    assert!(out.contains(&Action::StayDown {
        member: 0,
        deaths: 2
    }));
    assert_eq!(machine.member(0).restart_due(), None);
    assert!(
        machine.member(0).restarting().is_none(),
        "no restart under way: it stays down"
    );
    // Asked for by hand, a restart is at once and outside the window's count.
    let (mut machine, _) = machine_of("mapnavi", "max_restarts = 1\nwindow_s = 10", now);
    for _ in 0..3 {
        let out = dies(
            &mut machine,
            killed_by_sigkill(),
            Some(KillReason::Operator),
            now,
        );
        assert_eq!(the_end(&out), None);
        assert_eq!(machine.member(0).restart_due(), Some(now));
        restarted(&mut machine, now);
    }
    assert_eq!(machine.member(0).config().window.recent_restarts(), 0);
}

#[test]
fn a_process_whose_policy_is_never_ends_the_run_when_it_exits() {
    use std::os::unix::process::ExitStatusExt;
    let now = Instant::now();
    let (mut machine, spec) = machine_of("compass", "restart = \"never\"", now);
    let out = dies(&mut machine, ExitStatus::from_raw(0), None, now);
    let Some(End::Died { cause, reason, .. }) = the_end(&out) else {
        panic!("the run goes on: {out:?}")
    };
    let message = death_message(&spec, 1, cause, reason, ExitStatus::from_raw(0));
    assert!(message.contains("its restart policy is Never"), "{message}");
    // On failure: a clean exit is not restarted, a crash is.
    let (mut machine, _) = machine_of("compass", "restart = \"on-failure\"", now);
    assert!(the_end(&dies(&mut machine, ExitStatus::from_raw(0), None, now)).is_some());
    let (mut machine, _) = machine_of("compass", "restart = \"on-failure\"", now);
    assert!(the_end(&dies(&mut machine, ExitStatus::from_raw(1 << 8), None, now)).is_none());
    assert!(machine.member(0).restart_due().is_some());
}

#[test]
fn the_run_ends_with_a_message_naming_who_died_and_why() {
    let spec = |role| ProcessSpec::new("p", role);
    let sigkill = killed_by_sigkill();
    let driver = death_message(
        &spec(Role::Driver),
        7,
        ::supervisor::EndCause::DriverDied,
        Some(KillReason::Watchdog),
        sigkill,
    );
    assert!(
        driver.starts_with("the driver (pid 7) was killed: it published nothing for more than"),
        "{driver}"
    );
    assert!(
        driver.ends_with("It is the robot: the run ends here"),
        "{driver}"
    );
    let recorder = death_message(
        &spec(Role::Recorder),
        8,
        ::supervisor::EndCause::RecorderFailed,
        None,
        sigkill,
    );
    assert!(
        recorder.starts_with("the recorder (pid 8) ended: ")
            && recorder.ends_with(": the record cannot be written; the run ends here"),
        "{recorder}"
    );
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
