//! "Safe by construction": launch rules, exit statuses, a supervisor that never
//! blocks, the watchdog, and `pfnav restart` acting only through the run's own supervisor.
//!
//! Each test starts its own runs (each has its own run id, hence its own service names and
//! shared-memory files), checks that they leave no file behind, and stops what it starts through
//! [`ChildGuard`]. Timing bounds are generous and say why: this 2-vCPU VM loses its vCPU for up
//! to 90-170 ms at a time and other test binaries share it.

use super::{ChildGuard, collision_free_real_time_run, pfnav, run_json, shm_files_of, wait_until};
use crate::procs::{self, NodeProcess};
use serde_json::Value;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A directory of this test's own, removed on drop.
fn scratch(name: &str) -> tempfile::TempDir {
    crate::state::private_dir(&std::env::temp_dir(), &format!("pfnav-{name}-"))
}

/// Writes `text` to `dir/file` and gives the path.
fn write(dir: &tempfile::TempDir, file: &str, text: &str) -> String {
    let path = dir.path().join(file);
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_owned()
}

/// The built-in launch with `settings` added to process `name`'s entry.
fn launch_with(name: &str, settings: &str) -> String {
    let builtin = include_str!("../runtime/launch/default.toml");
    let entry = format!("name = \"{name}\"\n");
    assert!(
        builtin.contains(&entry),
        "no process {name} in the built-in launch"
    );
    builtin.replace(&entry, &format!("{entry}{settings}\n"))
}

fn signal(pid: i32, signal: libc::c_int) {
    // SAFETY: kill(2) on a pid this test found as a child of its own supervisor (or its own
    // child); at worst the process has just ended and the call fails.
    unsafe { libc::kill(pid, signal) };
}

/// The node processes of the run supervised by `guard`, once all five run and the run is
/// under way. A process that dies before the go ends the run (start-up fails fast), so tests
/// that kill or stop one wait for the go: until the driver has published the pose of tick 1,
/// which it does only after the go (tick 0 lies 200 ms after it). Waiting for that, not for a
/// fixed time: on a loaded machine the five may take seconds to report ready.
fn five_nodes(guard: &ChildGuard) -> Vec<NodeProcess> {
    let supervisor = guard.0.as_ref().unwrap().id();
    wait_until(
        "the run's five processes run",
        Duration::from_secs(60),
        || procs::nodes_of(supervisor).len() == 5,
    );
    let run_id = procs::nodes_of(supervisor)[0].run_id.clone();
    {
        // A subscriber of the test's own, gone before the run ends (it removes the run's
        // shared memory, which a live node would keep).
        let run = ipc::RunId::new(&run_id).unwrap();
        let node =
            ipc::IpcNode::create_in(&run, "test-go-watch", &super::state::ipc_root()).unwrap();
        let pose = node
            .subscriber::<frames::PoseFrame>(ipc::topics::POSE)
            .unwrap();
        wait_until("the run is under way", Duration::from_secs(60), || {
            pose.latest().is_some_and(|p| p.header.tick >= 1)
        });
    }
    let nodes = procs::nodes_of(supervisor);
    assert_eq!(nodes.len(), 5, "the run ended early: {nodes:?}");
    nodes
}

fn node<'a>(nodes: &'a [NodeProcess], role: &str) -> &'a NodeProcess {
    nodes.iter().find(|n| n.role == role).unwrap()
}

fn process<'a>(run: &'a Value, name: &str) -> &'a Value {
    run["processes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == name)
        .unwrap_or_else(|| panic!("no process {name} in {run}"))
}

/// Waits for `guard`'s pfnav to end and returns its exit status and its JSON summary.
fn finish(guard: ChildGuard, timeout: Duration) -> (Option<i32>, Value) {
    let output = guard.wait_with_timeout(timeout);
    let stdout = String::from_utf8_lossy(&output.stdout);
    let run = serde_json::from_str(&stdout).unwrap_or_else(|e| {
        panic!(
            "no JSON summary ({e}); status {}, stderr:\n{}",
            output.status,
            String::from_utf8_lossy(&output.stderr)
        )
    });
    (output.status.code(), run)
}

#[test]
fn launches_that_are_not_safe_by_construction_are_refused_with_file_and_line() {
    let dir = scratch("unsafe-launch");
    let builtin = include_str!("../runtime/launch/default.toml");
    let no_avoid: String = builtin
        .split_inclusive("[[process]]")
        .map(|chunk| {
            if chunk.contains("name = \"avoid\"") {
                "[[process]]"
            } else {
                chunk
            }
        })
        .collect::<String>()
        .replacen("[[process]][[process]]", "[[process]]", 1);
    let two_drivers = format!("{builtin}\n[[process]]\nname = \"driver2\"\nrole = \"driver\"\n");
    let second_driver_line = two_drivers.lines().count();
    let backoff = launch_with("compass", "backoff_ms = 90000");
    let backoff_line = backoff
        .lines()
        .position(|line| line.starts_with("backoff_ms"))
        .unwrap()
        + 1;
    let cases = [
        (
            write(&dir, "no-avoid.toml", &no_avoid),
            "no-avoid.toml: no process has role avoid".to_owned(),
        ),
        (
            write(&dir, "two-drivers.toml", &two_drivers),
            format!(
                "two-drivers.toml:{second_driver_line}: process \"driver2\": a second driver: a \
                 run has exactly one driver"
            ),
        ),
        (
            write(
                &dir,
                "avoid-drops.toml",
                &launch_with("avoid", "on_stale = \"drop\"").replace("on_stale = \"stop\"\n", ""),
            ),
            "avoid-drops.toml:".to_owned(),
        ),
        (
            write(&dir, "backoff.toml", &backoff),
            format!(
                "backoff.toml:{backoff_line}: process \"compass\": backoff_ms = 90000 is more \
                 than 60000"
            ),
        ),
    ];
    for (file, expected) in cases {
        for mode in ["--lockstep", "--realtime"] {
            let output = pfnav(&["run", "small", mode, "--launch", &file])
                .wait_with_timeout(Duration::from_secs(30));
            let stderr = String::from_utf8_lossy(&output.stderr);
            assert_eq!(output.status.code(), Some(2), "{file}: {stderr}");
            assert!(
                stderr.contains(&expected),
                "expected {expected:?} in {stderr}"
            );
        }
    }
}

#[test]
fn chaos_naming_no_process_of_the_launch_is_refused_naming_the_known_ones() {
    let output = pfnav(&["run", "small", "--lockstep", "--chaos", "kill:bogus:10"])
        .wait_with_timeout(Duration::from_secs(30));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(
            "--chaos kill:bogus:10: the launch has no process \"bogus\"; its processes are \
             driver, avoid, compass, mapnavi, composer"
        ),
        "{stderr}"
    );
}

#[test]
fn a_run_short_of_the_goal_exits_1_in_every_mode() {
    let dir = scratch("short");
    let small = include_str!("../mission/map/scenarios/small.toml");
    let short = write(
        &dir,
        "short.toml",
        &small.replace("max_steps = 1500", "max_steps = 20"),
    );
    for mode in ["--in-process", "--lockstep", "--realtime"] {
        // run_json checks the exit status against the summary; here it must be 1.
        let run = run_json(&["run", &short, mode]);
        assert_eq!(run["reached_goal"], false, "{mode}: {run}");
        assert_eq!(run["collisions"], 0, "{mode}: {run}");
        assert_eq!(super::expected_exit_code(&run), 1, "{mode}: {run}");
        if let Some(run_id) = run["run_id"].as_str() {
            assert!(shm_files_of(run_id).is_empty(), "{mode}");
        }
    }
}

/// The longest restart backoff a launch may ask for: the supervisor of old slept it in its loop,
/// deaf to SIGTERM meanwhile.
const LONGEST_BACKOFF: Duration = Duration::from_secs(60);

#[test]
fn sigterm_ends_every_child_then_the_supervisor_whatever_backoff_is_pending() {
    let dir = scratch("backoff");
    let backoff = format!("backoff_ms = {}", LONGEST_BACKOFF.as_millis());
    let launch = write(&dir, "backoff.toml", &launch_with("avoid", &backoff));
    let mut guard = pfnav(&["run", "small", "--realtime", "--launch", &launch, "--json"]);
    let supervisor = guard.0.as_ref().unwrap().id();
    let nodes = five_nodes(&guard);
    let avoid = node(&nodes, "avoid").pid;
    let avoid_start = procs::start_time(avoid);
    let killed = Instant::now();
    signal(avoid, libc::SIGKILL);
    // The supervisor reaps the dead Avoid at once (no zombie) and waits out the backoff in its
    // event loop; one that slept the backoff would reap it only after it. Its loop looks every
    // 50 ms at most: a quarter of the backoff is room enough for any load.
    wait_until(
        "the supervisor has reaped the killed avoid",
        LONGEST_BACKOFF / 4,
        || procs::ended(avoid, avoid_start),
    );
    assert_eq!(procs::nodes_of(supervisor).len(), 4);
    assert!(
        procs::children_of(supervisor as i32)
            .iter()
            .all(|&(_, state)| state != 'Z'),
        "a zombie child: {:?}",
        procs::children_of(supervisor as i32)
    );
    let children: Vec<(i32, Option<u64>)> = procs::nodes_of(supervisor)
        .iter()
        .map(|n| (n.pid, procs::start_time(n.pid)))
        .collect();
    let sent = Instant::now();
    // What is left of Avoid's backoff: a supervisor that waited it out would end only after.
    let pending = LONGEST_BACKOFF.saturating_sub(sent.duration_since(killed));
    signal(supervisor as i32, libc::SIGTERM);
    let child = guard.0.as_mut().unwrap();
    // The bound: half the backoff still pending. The supervisor answers within 100 ms (its wait
    // wakes on the signal), gives its children up to 1 s to end (they answer within a tick) and
    // removes the run's files, a second or so; seconds more on a loaded 2-vCPU VM stay far
    // within it, and a supervisor that waited out the backoff (or never ended) is far beyond.
    let bound = pending / 2;
    // The first child to end (a module, which ends as soon as its SIGTERM comes) tells when the
    // supervisor answered.
    let mut answered = None;
    while child.try_wait().unwrap().is_none() {
        assert!(
            sent.elapsed() < bound,
            "the supervisor was still running {bound:?} after SIGTERM, with {pending:?} of \
             Avoid's backoff pending"
        );
        if answered.is_none()
            && children
                .iter()
                .any(|&(pid, start)| procs::ended(pid, start))
        {
            answered = Some(sent.elapsed());
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    let supervisor_gone = sent.elapsed();
    // The order: the supervisor reaps every child before it ends, so none is left to the
    // parent-death signal (nor to init to reap).
    let left: Vec<i32> = children
        .iter()
        .filter(|&&(pid, start)| !procs::ended(pid, start))
        .map(|&(pid, _)| pid)
        .collect();
    assert!(
        left.is_empty(),
        "the supervisor ended before its children {left:?}"
    );
    eprintln!(
        "SIGTERM to the first child gone (the supervisor's answer): {:.1} ms; to supervisor \
         exit, every child gone: {:.1} ms; backoff pending: {:.1} s",
        answered.unwrap_or(supervisor_gone).as_secs_f64() * 1e3,
        supervisor_gone.as_secs_f64() * 1e3,
        pending.as_secs_f64()
    );
    let (code, run) = finish(guard, Duration::from_secs(10));
    assert_eq!(run["reached_goal"], false);
    assert_eq!(run["unsafe_commands"], 0, "{run}");
    assert_eq!(
        code,
        Some(1),
        "interrupted short of the goal, safely: {run}"
    );
    assert!(shm_files_of(run["run_id"].as_str().unwrap()).is_empty());
}

#[test]
fn a_permanently_stopped_avoid_is_replaced_by_the_watchdog_and_the_robot_stays_safe() {
    // Avoid's silence and the fail-safe ticks it causes are this test's own doing; a collision
    // is excused (and the run tried again) only by late ticks while the machine stalled, see
    // the helper.
    let (code, run) = collision_free_real_time_run(Some("avoid"), stop_avoid_for_good);
    assert_eq!(run["reached_goal"], true, "{run}");
    assert_eq!(run["collisions"], 0, "{run}");
    assert_eq!(run["unsafe_commands"], 0, "{run}");
    assert_eq!(code, Some(0), "{run}");
    let avoid_report = process(&run, "avoid");
    assert!(
        avoid_report["watchdog_restarts"].as_u64().unwrap() >= 1,
        "{run}"
    );
    assert!(run["watchdog_restarts"].as_u64().unwrap() >= 1, "{run}");
    // While Avoid was silent the composer held the robot: those ticks are counted.
    assert!(run["fail_safe_ticks"].as_u64().unwrap() >= 1, "{run}");
    assert!(
        run["stale_processes"]
            .as_array()
            .unwrap()
            .contains(&Value::from("avoid")),
        "{run}"
    );
    // Its watchdog limit is 22 ticks (1.1 s): it was silent at least that long.
    assert!(
        avoid_report["longest_silence_ms"].as_f64().unwrap() >= 1000.0,
        "{run}"
    );
    assert!(shm_files_of(run["run_id"].as_str().unwrap()).is_empty());
}

/// A real-time run in which Avoid is stopped (SIGSTOP) for good once the robot is under way,
/// until the watchdog has replaced it; its exit status and summary.
fn stop_avoid_for_good() -> (Option<i32>, Value) {
    let guard = pfnav(&["run", "small", "--realtime", "--seed", "2", "--json"]);
    let supervisor = guard.0.as_ref().unwrap().id();
    let nodes = five_nodes(&guard);
    let avoid = node(&nodes, "avoid").pid;
    let avoid_start = procs::start_time(avoid);
    // The robot is under way: stop Avoid for good.
    signal(avoid, libc::SIGSTOP);
    wait_until(
        "the watchdog has killed the stopped avoid and started another",
        Duration::from_secs(30),
        || {
            procs::ended(avoid, avoid_start)
                && procs::nodes_of(supervisor)
                    .iter()
                    .any(|n| n.role == "avoid" && n.pid != avoid)
        },
    );
    finish(guard, Duration::from_secs(240))
}

#[test]
fn a_restarted_composer_counts_its_lateness_from_its_own_start() {
    // The first kill comes at tick 100, 5 s into the run: a composer that counted from the
    // run's tick 0 would report at least 5,000 ms of lateness and a deadline miss at once.
    let run = run_json(&[
        "run",
        "small",
        "--realtime",
        "--seed",
        "2",
        "--chaos",
        "kill:composer:100",
    ]);
    assert_eq!(run["reached_goal"], true, "{run}");
    let composer = process(&run, "composer");
    assert!(composer["restarts"].as_u64().unwrap() >= 1, "{run}");
    // This VM's own stalls reach 170 ms; 2.5 s is far above them and far below 5 s.
    assert!(
        composer["max_lateness_ms"].as_f64().unwrap() < 2500.0,
        "{run}"
    );
    assert!(shm_files_of(run["run_id"].as_str().unwrap()).is_empty());
}

#[test]
fn pfnav_restart_acts_only_through_the_runs_own_supervisor() {
    let first = pfnav(&["run", "small", "--realtime", "--seed", "2", "--json"]);
    let second = pfnav(&["run", "small", "--realtime", "--seed", "3", "--json"]);
    let nodes = five_nodes(&first);
    let run_id = nodes[0].run_id.clone();
    let second_run = five_nodes(&second)[0].run_id.clone();
    let avoid = node(&nodes, "avoid").pid;
    let avoid_start = procs::start_time(avoid);
    // A process that only looks like a node of the run: the old `pfnav restart` killed it.
    let mut decoy = Command::new("bash")
        .args(["-c", "sleep 120; :", "node", "avoid", "--run-id", &run_id])
        .stdin(Stdio::null())
        .spawn()
        .unwrap();
    let restart = |args: &[&str]| {
        let output =
            pfnav(&[&["restart"], args].concat()).wait_with_timeout(Duration::from_secs(30));
        (
            output.status.code(),
            String::from_utf8_lossy(&output.stdout).into_owned(),
            String::from_utf8_lossy(&output.stderr).into_owned(),
        )
    };
    // Two runs going and none named: refused, naming both.
    let (code, _, stderr) = restart(&["avoid"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains("runs are going: name one (")
            && stderr.contains(&run_id)
            && stderr.contains(&second_run),
        "{stderr}"
    );
    let (code, _, stderr) = restart(&["bogus", "--run-id", &run_id]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains(
            "has no process \"bogus\"; its processes are driver, avoid, compass, mapnavi, composer"
        ),
        "{stderr}"
    );
    let (code, _, stderr) = restart(&["driver", "--run-id", &run_id]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("is never restarted"), "{stderr}");

    let (code, stdout, stderr) = restart(&["avoid", "--run-id", &run_id]);
    assert_eq!(code, Some(0), "{stdout}{stderr}");
    assert!(
        stdout.contains(&format!(
            "restarted avoid of run {run_id}: pid {avoid} ended"
        )),
        "{stdout}"
    );
    assert!(
        procs::ended(avoid, avoid_start),
        "the run's avoid still runs"
    );
    assert!(
        decoy.try_wait().unwrap().is_none(),
        "the look-alike process was touched"
    );
    let _ = decoy.kill();
    let _ = decoy.wait();
    // The other run's avoid was not touched either.
    let second_supervisor = second.0.as_ref().unwrap().id();
    let second_avoid = procs::nodes_of(second_supervisor)
        .into_iter()
        .find(|n| n.role == "avoid")
        .unwrap();
    assert_eq!(second_avoid.run_id, second_run);

    for (guard, restarted) in [(first, 1), (second, 0)] {
        let (code, run) = finish(guard, Duration::from_secs(240));
        assert_eq!(run["reached_goal"], true, "{run}");
        assert_eq!(run["unsafe_commands"], 0, "{run}");
        assert_eq!(code, Some(0), "{run}");
        // Restarts asked for, exactly; on a starved machine the watchdog may add its own
        // (Avoid silent past its 1.1 s limit), and counts them.
        let avoid = process(&run, "avoid");
        let asked =
            avoid["restarts"].as_u64().unwrap() - avoid["watchdog_restarts"].as_u64().unwrap();
        assert_eq!(asked, restarted, "{run}");
        assert!(shm_files_of(run["run_id"].as_str().unwrap()).is_empty());
    }
}
