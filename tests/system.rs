//! System tests: they spawn the real `pfnav` process set (supervisor, driver, three modules,
//! composer) over iceoryx2 shared memory. Each run has its own run id, hence its own service
//! names and shared-memory prefix, so tests run in parallel without crossing; a guard kills the
//! supervisor (and with it, by the parent-death signal, its children) if a test fails midway.

use serde_json::Value;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
mod alloc;
mod child;
mod foxglove_live;
mod logs;
mod params;
mod private_ipc;
mod procs;
mod safety;
mod standby;
mod state;
use child::ChildGuard;
use state::test_env;

const PFNAV: &str = env!("CARGO_BIN_EXE_pfnav-system");

fn pfnav(args: &[&str]) -> ChildGuard {
    let child = Command::new(PFNAV)
        .args(args)
        .envs(test_env())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting pfnav");
    ChildGuard(Some(child))
}

/// The exit status a run's summary calls for: 3 for any collision or unsafe
/// command, else 0 at the goal and 1 short of it.
fn expected_exit_code(run: &Value) -> i32 {
    let count = |key: &str| run[key].as_u64().unwrap_or(0);
    if count("collisions") > 0 || count("unsafe_commands") > 0 {
        3
    } else if run["reached_goal"] == true {
        0
    } else {
        1
    }
}

/// Runs pfnav with `--json` and returns the summary object, checking that the exit status is
/// the one the summary calls for.
fn run_json(args: &[&str]) -> Value {
    let mut all = args.to_vec();
    all.push("--json");
    let output = pfnav(&all).wait_with_timeout(Duration::from_secs(240));
    let stdout = String::from_utf8_lossy(&output.stdout);
    let run: Value = serde_json::from_str(&stdout).unwrap_or_else(|e| {
        panic!(
            "pfnav {args:?} printed no JSON ({e}); status {}, stderr:\n{}",
            output.status,
            String::from_utf8_lossy(&output.stderr)
        )
    });
    assert_eq!(
        output.status.code(),
        Some(expected_exit_code(&run)),
        "pfnav {args:?}: the exit status does not say how the run ended: {run}"
    );
    run
}

/// Every file of run `run_id` left in `/dev/shm` or in the test's iceoryx2 root.
fn shm_files_of(run_id: &str) -> Vec<String> {
    state::run_files(run_id)
        .iter()
        .map(|path| path.display().to_string())
        .collect()
}

#[test]
fn lockstep_process_runs_match_in_process_runs_tick_for_tick() {
    for scenario in ["corridor", "small", "loop", "dead-ends", "rotated-map"] {
        for method in ["pf", "sa"] {
            let args = ["run", scenario, "--method", method, "--seed", "3"];
            let reference = run_json(&[&args[..], &["--in-process"]].concat());
            let processes = run_json(&[&args[..], &["--lockstep"]].concat());
            for key in [
                "trajectory_hash",
                "steps",
                "collisions",
                "reached_goal",
                "landmarks_visited",
            ] {
                assert_eq!(
                    processes[key], reference[key],
                    "{scenario}/{method}: {key} differs between --lockstep and --in-process"
                );
            }
            assert_eq!(processes["mode"], "lockstep");
            let run_id = processes["run_id"].as_str().unwrap();
            assert!(
                shm_files_of(run_id).is_empty(),
                "{scenario}/{method}: the run left shared memory behind: {:?}",
                shm_files_of(run_id)
            );
        }
    }
}

/// The built-in `small` at a `tick_ms` tick, without its step limit (given in 50 ms steps), as
/// a scenario file in `dir`.
fn small_at_tick(dir: &std::path::Path, tick_ms: u64) -> String {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../mission/map/scenarios/small.toml"
    ))
    .unwrap();
    let body: String = (text.lines())
        .filter(|line| !line.starts_with("max_steps"))
        .map(|line| format!("{line}\n"))
        .collect();
    let path = dir.join(format!("small-{tick_ms}ms.toml"));
    std::fs::write(&path, format!("{body}\n[timing]\ntick_ms = {tick_ms}\n")).unwrap();
    path.display().to_string()
}

#[test]
fn a_shorter_tick_is_honoured_by_every_process_in_lockstep_and_in_real_time() {
    let dir = state::private_dir(state::state_dir(), "tick");
    let scenario = small_at_tick(dir.path(), 10);
    let reference = run_json(&["run", &scenario, "--in-process"]);
    assert_eq!(reference["tick_ms"], 10.0);
    assert_eq!(reference["reached_goal"], true, "{reference}");
    let lockstep = run_json(&["run", &scenario, "--lockstep"]);
    for key in ["trajectory_hash", "steps", "reached_goal"] {
        assert_eq!(lockstep[key], reference[key], "{key}: {lockstep}");
    }
    // The robot drives the same route at any tick: about 12 s of robot time, in several times
    // the steps of the 50 ms tick.
    let steps = reference["steps"].as_f64().unwrap();
    assert!(steps > 3.0 * 254.0, "{reference}");
    let (_, run) =
        collision_free_real_time_run(None, || (None, run_json(&["run", &scenario, "--realtime"])));
    assert_eq!(run["reached_goal"], true, "{run}");
    // Real time took a tick of 10 ms of wall time per step, not 50.
    let steps = run["steps"].as_f64().unwrap();
    let wall = run["wall_s"].as_f64().unwrap();
    assert!(wall >= steps * 0.010 * 0.9, "{wall} s for {steps} steps");
    assert!(wall < steps * 0.025 + 10.0, "{wall} s for {steps} steps");
    assert!(shm_files_of(run["run_id"].as_str().unwrap()).is_empty());
}

#[test]
fn the_composer_takes_the_modules_of_each_mission_state() {
    let run = run_json(&["run", "corridor", "--lockstep", "--seed", "1"]);
    assert_eq!(run["reached_goal"], true);
    let checks = run["mode_checks"].as_array().unwrap();
    let mut states_seen = std::collections::BTreeSet::new();
    for check in checks {
        assert_eq!(
            check["commanded"], check["expected"],
            "the command of tick {} composed other modules than state {} asks for",
            check["tick"], check["state"]
        );
        states_seen.insert(check["state"].as_str().unwrap().to_owned());
    }
    for state in ["Next LM", "Found", "Arrival"] {
        assert!(
            states_seen.contains(state),
            "no check in state {state}: {states_seen:?}"
        );
    }
    // And the switches follow Fig. 9: MapNavi alone in Arrival, Compass out in Found.
    let arrival = checks.iter().find(|c| c["state"] == "Arrival").unwrap();
    assert_eq!(arrival["commanded"], serde_json::json!(["mapnavi"]));
    let found = checks.iter().find(|c| c["state"] == "Found").unwrap();
    assert_eq!(found["commanded"], serde_json::json!(["avoid", "mapnavi"]));
}

/// What a real-time run measured of its own lateness that could have moved the robot on old
/// information: a driver or composer waking a tick or more after its grid point (the driver
/// then steps the plant over the skipped periods under the last command), a process silent past
/// its staleness limit, or ticks the composer stopped the robot because Avoid was stale. `None`
/// when every tick was on time. `silenced` names a process the test itself stops: its silence
/// and the fail-safe ticks it causes are expected, not the machine's.
fn late_ticks(run: &Value, silenced: Option<&str>) -> Option<String> {
    let tick_ms = 50.0;
    let mut late = Vec::new();
    for p in run["processes"].as_array().unwrap() {
        let name = p["name"].as_str().unwrap();
        let lateness = p["max_lateness_ms"].as_f64().unwrap();
        if lateness >= tick_ms {
            late.push(format!("{name} woke {lateness:.0} ms late"));
        }
        let stale = p["stale_episodes"].as_u64().unwrap();
        if stale > 0 && silenced != Some(name) {
            late.push(format!("{name} went stale {stale} times"));
        }
    }
    let fail_safe = run["fail_safe_ticks"].as_u64().unwrap();
    if fail_safe > 0 && silenced.is_none() {
        late.push(format!("{fail_safe} fail-safe ticks"));
    }
    (!late.is_empty()).then(|| late.join(", "))
}

/// A probe wake-up this much later than it asked is the machine's stall: half a tick, above
/// what a busy CPU here takes to wake a sleeper (tens of µs idle, up to about 20 ms measured
/// while two real-time runs went on), far below the 90-170 ms this VM loses its vCPU for.
const MACHINE_STALL: Duration = Duration::from_millis(25);

/// How long each probe thread of [`StallProbe`] sleeps at a time.
const PROBE_SLEEP: Duration = Duration::from_millis(2);

/// The machine's own stalls over an attempt, seen by the test itself: one thread per CPU the
/// test may run on, pinned to it, sleeping [`PROBE_SLEEP`] at a time and keeping how much later
/// than asked it woke. When the hypervisor takes a vCPU away, or other work holds it, that CPU's
/// probe wakes late by as much. A process of the run that woke a tick late while every probe
/// woke on time was late of its own doing.
struct StallProbe {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    threads: Vec<std::thread::JoinHandle<Duration>>,
}

impl StallProbe {
    fn start() -> Self {
        use std::sync::atomic::{AtomicBool, Ordering};
        let stop = std::sync::Arc::new(AtomicBool::new(false));
        let cpus = allowed_cpus();
        let cpus: Vec<Option<usize>> = if cpus.is_empty() {
            vec![None]
        } else {
            cpus.into_iter().map(Some).collect()
        };
        let threads = cpus
            .into_iter()
            .map(|cpu| {
                let stop = std::sync::Arc::clone(&stop);
                std::thread::spawn(move || {
                    if let Some(cpu) = cpu {
                        pin_to(cpu);
                    }
                    let mut worst = Duration::ZERO;
                    while !stop.load(Ordering::Relaxed) {
                        let asked = Instant::now();
                        std::thread::sleep(PROBE_SLEEP);
                        worst = worst.max(asked.elapsed().saturating_sub(PROBE_SLEEP));
                    }
                    worst
                })
            })
            .collect();
        Self { stop, threads }
    }

    /// The longest any probe overslept since [`StallProbe::start`].
    fn stop(self) -> Duration {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        self.threads
            .into_iter()
            .map(|thread| thread.join().expect("a probe thread"))
            .max()
            .unwrap_or_default()
    }
}

/// The CPUs this process may run on; none when that cannot be read.
fn allowed_cpus() -> Vec<usize> {
    // SAFETY: a cpu_set_t is plain bits; sched_getaffinity fills the one we give it, of its size.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        if libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) != 0 {
            return Vec::new();
        }
        (0..libc::CPU_SETSIZE as usize)
            .filter(|&cpu| libc::CPU_ISSET(cpu, &set))
            .collect()
    }
}

/// Pins the calling thread to `cpu` (best effort: unpinned, the probe still sees stalls of the
/// CPU it runs on).
fn pin_to(cpu: usize) {
    // SAFETY: a cpu_set_t is plain bits; sched_setaffinity(0) reads it, for the calling thread.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(cpu, &mut set);
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set);
    }
}

/// Writes `line` to the test binary's own stderr, past libtest's capture (which takes only
/// `print!` and `eprint!`): what a passing test must still tell, such as a run it tried again.
fn tell(line: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr().lock(), "{line}");
}

/// What becomes of a real-time attempt of [`collision_free_real_time_run`].
#[derive(Debug, PartialEq)]
enum Verdict {
    /// No collision and no unsafe command: the run is the test's.
    Keep,
    /// A collision the machine may have caused: tried again, saying why.
    TryAgain(String),
    /// A failure of the code: the test fails, saying why.
    Fail(String),
}

/// The verdict on `run`, during which the machine's longest stall was `stall`
/// ([`StallProbe`]). An unsafe command fails whatever the timing. A collision is tried again
/// only when both the run measured late ticks ([`late_ticks`]) and the machine itself stalled
/// ([`MACHINE_STALL`]) meanwhile; a collision with every tick on time, or late ticks on a
/// machine that never stalled, is the code's.
fn verdict(run: &Value, silenced: Option<&str>, stall: Duration) -> Verdict {
    let unsafe_commands = run["unsafe_commands"].as_u64().unwrap();
    if unsafe_commands > 0 {
        return Verdict::Fail(format!(
            "{unsafe_commands} unsafe commands: forward motion without Avoid"
        ));
    }
    let collisions = run["collisions"].as_u64().unwrap();
    if collisions == 0 {
        return Verdict::Keep;
    }
    let stalled = format!(
        "the machine's longest stall {:.1} ms",
        stall.as_secs_f64() * 1e3
    );
    match late_ticks(run, silenced) {
        None => Verdict::Fail(format!(
            "{collisions} collisions in a real-time run with every tick on time ({stalled})"
        )),
        Some(late) if stall < MACHINE_STALL => Verdict::Fail(format!(
            "{collisions} collisions with {late}, but {stalled}, under {} ms: the lateness is \
             the run's own",
            MACHINE_STALL.as_millis()
        )),
        Some(late) => Verdict::TryAgain(format!("{collisions} collisions with {late}, {stalled}")),
    }
}

/// Runs a real-time run with `attempt` until it has no collision, at most 3 times, and returns
/// it. Every run must be safe in what the code guarantees whatever the timing: no forward motion
/// applied without a fresh Avoid frame (the composer's fail-safe, judged independently by the
/// driver: `unsafe_commands`; the driver's deadman replaces a command more than 3 ticks old by
/// a stop). A collision is tried again only when it may be the machine's ([`verdict`]): this
/// shared 2-vCPU VM may take a vCPU away for 90-170 ms, and the robot then moved on old
/// information for more than a tick. Anything else fails at once, and three collisions in a row
/// fail too. Each retry is told on the test binary's stderr, past the capture ([`tell`]), with
/// the run and why.
fn collision_free_real_time_run(
    silenced: Option<&str>,
    mut attempt: impl FnMut() -> (Option<i32>, Value),
) -> (Option<i32>, Value) {
    const ATTEMPTS: usize = 3;
    let test = std::thread::current()
        .name()
        .unwrap_or("a system test")
        .to_owned();
    for n in 1..=ATTEMPTS {
        let probe = StallProbe::start();
        let (code, run) = attempt();
        let stall = probe.stop();
        match verdict(&run, silenced, stall) {
            Verdict::Keep => {
                let late =
                    late_ticks(&run, silenced).unwrap_or_else(|| "every tick on time".into());
                eprintln!(
                    "attempt {n}: no collision, with {late}; the machine's longest stall {:.1} ms",
                    stall.as_secs_f64() * 1e3
                );
                if n > 1 {
                    tell(&format!("{test}: attempt {n} of {ATTEMPTS} kept"));
                }
                return (code, run);
            }
            Verdict::Fail(why) => panic!("attempt {n} of {ATTEMPTS}: {why}: {run}"),
            Verdict::TryAgain(why) => {
                assert!(
                    n < ATTEMPTS,
                    "a collision in each of {ATTEMPTS} real-time runs, the last: {why}: {run}"
                );
                tell(&format!(
                    "{test}: attempt {n} of {ATTEMPTS} tried again (run {}): {why}",
                    run["run_id"]
                ));
            }
        }
    }
    unreachable!("the last attempt returns or fails")
}

#[test]
fn a_collision_is_tried_again_only_when_the_run_was_late_and_the_machine_stalled() {
    let run = |unsafe_commands: u64, collisions: u64, driver_ms: f64| {
        serde_json::json!({
            "unsafe_commands": unsafe_commands,
            "collisions": collisions,
            "fail_safe_ticks": 0,
            "processes": [
                {"name": "driver", "max_lateness_ms": driver_ms, "stale_episodes": 0},
            ],
        })
    };
    let ms = Duration::from_millis;
    // (run, the machine's longest stall, verdict)
    let cases = [
        (run(0, 0, 120.0), ms(150), Verdict::Keep),
        (run(0, 0, 0.0), ms(0), Verdict::Keep),
        (
            run(1, 0, 120.0),
            ms(150),
            Verdict::Fail("1 unsafe commands: forward motion without Avoid".to_owned()),
        ),
        (
            run(0, 2, 10.0),
            ms(150),
            Verdict::Fail(
                "2 collisions in a real-time run with every tick on time (the machine's longest \
                 stall 150.0 ms)"
                    .to_owned(),
            ),
        ),
        (
            run(0, 2, 120.0),
            ms(3),
            Verdict::Fail(
                "2 collisions with driver woke 120 ms late, but the machine's longest stall 3.0 \
                 ms, under 25 ms: the lateness is the run's own"
                    .to_owned(),
            ),
        ),
        (
            run(0, 2, 120.0),
            ms(130),
            Verdict::TryAgain(
                "2 collisions with driver woke 120 ms late, the machine's longest stall 130.0 ms"
                    .to_owned(),
            ),
        ),
    ];
    for (run, stall, expected) in cases {
        assert_eq!(verdict(&run, None, stall), expected, "{run} {stall:?}");
    }
}

#[test]
fn late_ticks_are_told_from_a_run_on_time() {
    let run = |driver_ms: f64, avoid_stale: u64, fail_safe: u64| {
        serde_json::json!({
            "fail_safe_ticks": fail_safe,
            "processes": [
                {"name": "driver", "max_lateness_ms": driver_ms, "stale_episodes": 0},
                {"name": "avoid", "max_lateness_ms": 0.0, "stale_episodes": avoid_stale},
            ],
        })
    };
    assert_eq!(late_ticks(&run(49.9, 0, 0), None), None);
    assert_eq!(
        late_ticks(&run(50.0, 0, 0), None).as_deref(),
        Some("driver woke 50 ms late")
    );
    assert_eq!(
        late_ticks(&run(0.0, 2, 7), None).as_deref(),
        Some("avoid went stale 2 times, 7 fail-safe ticks")
    );
    assert_eq!(late_ticks(&run(0.0, 2, 7), Some("avoid")), None);
}

#[test]
fn a_real_time_run_reaches_the_goal_with_every_role_its_own_process() {
    let (_, run) = collision_free_real_time_run(None, || {
        (
            None,
            run_json(&["run", "small", "--realtime", "--seed", "2"]),
        )
    });
    assert_eq!(run["reached_goal"], true, "{run}");
    let processes = run["processes"].as_array().unwrap();
    let names: Vec<&str> = processes
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["driver", "avoid", "compass", "mapnavi", "composer"]);
    let mut pids: Vec<u64> = processes
        .iter()
        .map(|p| p["pid"].as_u64().unwrap())
        .collect();
    pids.sort_unstable();
    pids.dedup();
    assert_eq!(pids.len(), 5, "each role has a process of its own");
    // Real time took wall-clock time: 50 ms per tick.
    let steps = run["steps"].as_f64().unwrap();
    assert!(run["wall_s"].as_f64().unwrap() >= steps * 0.05 * 0.9);
    assert!(shm_files_of(run["run_id"].as_str().unwrap()).is_empty());
}

#[test]
fn a_bad_launch_description_is_refused_before_anything_starts() {
    let dir = std::env::temp_dir().join(format!("pfnav-launch-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("bad.toml");
    std::fs::write(&file, "[[process]]\nname = \"driver\"\nrole = \"driver\"\n").unwrap();
    let output = pfnav(&[
        "run",
        "small",
        "--lockstep",
        "--launch",
        file.to_str().unwrap(),
    ])
    .wait_with_timeout(Duration::from_secs(30));
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("bad.toml"), "{stderr}");
    assert!(stderr.contains("no process has role composer"), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn killed_modules_and_composer_are_restarted_and_the_robot_stays_safe() {
    let run = run_json(&[
        "run",
        "small",
        "--lockstep",
        "--seed",
        "4",
        "--chaos",
        "kill:avoid:40",
        "--chaos",
        "kill:mapnavi:60",
        "--chaos",
        "kill:composer:100",
    ]);
    assert_eq!(run["reached_goal"], true, "{run}");
    assert_eq!(run["collisions"], 0);
    assert_eq!(run["unsafe_commands"], 0);
    let restarts = |name: &str| {
        run["processes"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["name"] == name)
            .unwrap()["restarts"]
            .as_u64()
            .unwrap()
    };
    for name in ["avoid", "mapnavi", "composer"] {
        assert!(restarts(name) >= 1, "{name} was never restarted: {run}");
    }
    assert_eq!(restarts("driver"), 0);
    assert!(run["restart_ms"]["samples"].as_u64().unwrap() >= 3);
    assert!(shm_files_of(run["run_id"].as_str().unwrap()).is_empty());
}

fn wait_until(what: &str, timeout: Duration, mut done: impl FnMut() -> bool) {
    let deadline = Instant::now() + timeout;
    while !done() {
        assert!(Instant::now() < deadline, "timed out waiting until {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// A supervisor killed with SIGKILL mid-run takes its children down (their parent-death
/// signal), and its janitor removes every file of the run within 2 s, without another run.
#[test]
fn a_killed_supervisor_takes_its_children_down_and_leaves_no_file_behind() {
    let mut guard = pfnav(&["run", "corridor", "--realtime", "--seed", "5"]);
    let supervisor = guard.0.as_ref().unwrap().id();
    // Run ids begin with the supervisor's pid.
    let run_prefix = format!("{supervisor}-");
    let children = || {
        procs::node_processes()
            .into_iter()
            .filter(|n| n.run_id.starts_with(&run_prefix))
            .count()
    };
    wait_until("the five processes run", Duration::from_secs(30), || {
        children() == 5
    });
    let run_id = procs::node_processes()
        .into_iter()
        .find(|n| n.run_id.starts_with(&run_prefix))
        .unwrap()
        .run_id;
    assert!(!shm_files_of(&run_id).is_empty());
    let child = guard.0.as_mut().unwrap();
    child.kill().unwrap();
    child.wait().unwrap();
    let killed = Instant::now();
    wait_until(
        "the children have died with their supervisor",
        Duration::from_secs(10),
        || children() == 0,
    );
    // The janitor polls every 50 ms and waits for the children; 2 s is its whole patience, and
    // a loaded machine gets one more second.
    wait_until("the run's files are gone", Duration::from_secs(3), || {
        shm_files_of(&run_id).is_empty()
    });
    println!(
        "the run's files were gone {:?} after the kill",
        killed.elapsed()
    );
}

/// `pfnav clean` removes the files of a run whose supervisor is gone (as a crash of the whole
/// machine leaves them), in `/dev/shm` and in the user's root, and nothing else.
#[test]
fn pfnav_clean_removes_a_dead_runs_files_and_no_others() {
    use std::os::unix::fs::{DirBuilderExt, PermissionsExt};
    // A pid nobody has: the dead run's supervisor.
    let dead = (1_000_000..4_000_000)
        .rev()
        // SAFETY: kill with signal 0 only asks whether the process exists.
        .find(|&pid| unsafe { libc::kill(pid, 0) } != 0)
        .expect("a free pid");
    let run = format!("{dead}-00000000000000ab");
    let root = state::ipc_root();
    std::fs::DirBuilder::new()
        .recursive(true)
        .mode(0o700)
        .create(root.join("nodes"))
        .unwrap();
    std::fs::set_permissions(&root, std::fs::Permissions::from_mode(0o700)).unwrap();
    let shm = Path::new("/dev/shm").join(format!("pfnav.{run}.leftover.connection"));
    let in_root = root.join(format!("pfnav.{run}.leftover.event"));
    let other = Path::new("/dev/shm").join("pfnav-clean-test-not-a-run");
    for file in [&shm, &in_root, &other] {
        std::fs::write(file, b"").unwrap();
    }
    let output = pfnav(&["clean"]).wait_with_timeout(Duration::from_secs(30));
    let stdout = String::from_utf8_lossy(&output.stdout);
    let kept = other.exists();
    let _ = std::fs::remove_file(&other);
    assert!(kept, "pfnav clean removed {other:?}, which is no run's");
    assert!(
        output.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(
        stdout.contains(&format!("removed run {run}: 2 files")),
        "{stdout}"
    );
    assert!(!shm.exists() && !in_root.exists(), "{stdout}");
}

/// Runs killed with their whole process group at random moments of their first 400 ms (while
/// processes are still making their iceoryx2 ports, files half made included) never keep the
/// next run from starting and finishing: a run's start removes dead runs' files by name and
/// opens none of them.
#[test]
fn runs_killed_while_they_start_never_keep_the_next_from_running() {
    use std::os::unix::process::CommandExt;
    let mut state = ipc::realtime_ns() | 1;
    let mut moments = Vec::new();
    for _ in 0..20 {
        // xorshift64: moments that differ from one test run to the next, printed on failure.
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let at = Duration::from_millis(state % 400);
        moments.push(at.as_millis());
        let mut killed = Command::new(PFNAV)
            .args(["run", "small", "--realtime"])
            .envs(test_env())
            .process_group(0)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("starting pfnav");
        std::thread::sleep(at);
        // SAFETY: killpg on the process group of our own child, which we have not reaped.
        unsafe { libc::killpg(killed.id() as libc::pid_t, libc::SIGKILL) };
        killed.wait().unwrap();
        let output = pfnav(&["run", "small", "--lockstep", "--json"])
            .wait_with_timeout_or(Duration::from_secs(120), || {
                format!("after kills at {moments:?} ms")
            });
        let run: Value = serde_json::from_slice(&output.stdout).unwrap_or_else(|e| {
            panic!(
                "after kills at {moments:?} ms the next run printed no summary ({e}): {}",
                String::from_utf8_lossy(&output.stderr)
            )
        });
        assert_eq!(
            run["reached_goal"], true,
            "after kills at {moments:?} ms: {run}"
        );
    }
}

#[test]
fn a_soak_under_random_kills_restarts_every_process_and_nothing_unsafe_or_left_grows() {
    let output = pfnav(&[
        "soak",
        "small",
        "--duration",
        "20s",
        "--chaos-every",
        "1500ms",
        "--seed",
        "3",
        "--json",
    ])
    .wait_with_timeout(Duration::from_secs(180));
    let report: Value = serde_json::from_slice(&output.stdout).unwrap_or_else(|e| {
        panic!(
            "pfnav soak printed no report ({e}); status {}, stderr:\n{}",
            output.status,
            String::from_utf8_lossy(&output.stderr)
        )
    });
    let count = |key: &str| {
        report[key]
            .as_i64()
            .unwrap_or_else(|| panic!("{key}: {report}"))
    };
    let missions = count("missions");
    assert!(missions >= 1, "{report}");
    assert_eq!(count("goals"), missions, "{report}");
    assert_eq!(count("unsafe_commands"), 0, "{report}");
    assert_eq!(count("collisions"), 0, "{report}");
    assert_eq!(count("leftover_files"), 0, "{report}");
    assert!(count("fd_growth") <= 0, "{report}");
    assert!(
        report["rss_growth_pct"].as_f64().unwrap() < 10.0,
        "{report}"
    );
    // Kills come every 0.75-2.25 s from 3 s into the soak; one in the last moments of a mission
    // may find the run ending, so each mission may leave one kill without its restart.
    let kills = count("kills");
    assert!(kills >= 5, "{report}");
    assert!(count("restarts") >= kills - missions, "{report}");
    let killed: std::collections::BTreeSet<&str> = report["mission_list"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|m| m["kills"].as_object().unwrap().keys())
        .map(String::as_str)
        .collect();
    assert!(killed.len() >= 2, "kills fell on {killed:?} only: {report}");
    assert!(!killed.contains("driver"), "{report}");
    let roles: Vec<&str> = report["processes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["role"].as_str().unwrap())
        .collect();
    for role in [
        "supervisor",
        "driver",
        "avoid",
        "composer",
        "recorder",
        "foxglove",
    ] {
        assert!(roles.contains(&role), "{role} was never seen: {report}");
    }
    // /dev/shm is shared with the tests running beside this one, so its count can move: the
    // exit status says whether the report met its targets, whatever they were.
    let expected = if report["targets_met"] == true { 0 } else { 1 };
    assert_eq!(output.status.code(), Some(expected), "{report}");
}

#[test]
fn a_lockstep_run_recorded_through_composer_kills_replays_bit_for_bit() {
    let dir = std::env::temp_dir().join(format!("pfnav-record-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let record = dir.join("run.pfrec");
    let record = record.to_str().unwrap();
    let run = run_json(&[
        "run",
        "small",
        "--lockstep",
        "--seed",
        "6",
        "--record",
        record,
        "--chaos",
        "kill:composer:70",
        "--chaos",
        "kill:avoid:50",
    ]);
    assert_eq!(run["reached_goal"], true, "{run}");
    let output =
        pfnav(&["replay", record, "--verify", "--json"]).wait_with_timeout(Duration::from_secs(60));
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let replay: Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(replay["mismatches"], 0, "{replay}");
    assert!(replay["ticks"].as_u64().unwrap() > 100, "{replay}");
    assert!(
        replay["composer_restarts"].as_u64().unwrap() >= 1,
        "{replay}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Restarts per process name in a run summary.
fn restarts_by_process(run: &Value) -> std::collections::BTreeMap<String, u64> {
    run["processes"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| p["restarts"].as_u64().unwrap() > 0)
        .map(|p| {
            (
                p["name"].as_str().unwrap().to_owned(),
                p["restarts"].as_u64().unwrap(),
            )
        })
        .collect()
}

#[test]
fn a_lockstep_record_through_avoid_and_composer_kills_has_every_tick_every_restart_and_the_goal() {
    let dir = std::env::temp_dir().join(format!("pfnav-record-kills-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let record = dir.join("run.pfrec");
    let record = record.to_str().unwrap();
    let run = run_json(&[
        "run",
        "small",
        "--lockstep",
        "--record",
        record,
        "--chaos",
        "kill:avoid:40",
        "--chaos",
        "kill:composer:70",
    ]);
    assert_eq!(run["reached_goal"], true, "{run}");
    let restarts = restarts_by_process(&run);
    assert!(restarts["avoid"] >= 3 && restarts["composer"] >= 2, "{run}");
    let output = pfnav(&["inspect", record, "--json"]).wait_with_timeout(Duration::from_secs(60));
    assert!(output.status.success());
    let inspection: Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(inspection["reached_goal"], true, "{inspection}");
    assert_eq!(inspection["complete"], true, "{inspection}");
    assert_eq!(inspection["gaps"], serde_json::json!([]), "{inspection}");
    assert!(
        inspection["ticks"].as_u64() >= run["steps"].as_u64(),
        "{inspection}"
    );
    let recorded: std::collections::BTreeMap<String, u64> =
        serde_json::from_value(inspection["restarts_by_process"].clone()).unwrap();
    assert_eq!(recorded, restarts, "{inspection}");
    assert_eq!(inspection["trajectory_hash"], run["trajectory_hash"]);
    // Every tick 0..steps is there (a tick a restarted composer composed again, twice).
    let record = record::Record::read(std::path::Path::new(record)).unwrap();
    let mut ticks: Vec<u64> = record.ticks().map(|t| t.tick).collect();
    ticks.dedup();
    assert_eq!(
        ticks,
        (0..run["steps"].as_u64().unwrap()).collect::<Vec<_>>()
    );
    assert!(
        record
            .ticks()
            .all(|t| t.sensors.is_some() && t.pose.is_some())
    );
    let events = record
        .entries
        .iter()
        .filter(|e| matches!(e, record::RecordEntry::Event(_)))
        .count();
    assert_eq!(events, run["events"].as_array().unwrap().len());
    let replay = record::replay(&record).unwrap();
    assert_eq!(replay.mismatches, 0, "{:?}", replay.first_mismatch);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_record_that_cannot_be_written_ends_the_run_with_a_message_and_exit_2() {
    for mode in ["--in-process", "--lockstep"] {
        let output = pfnav(&["run", "small", mode, "--record", "/dev/full"])
            .wait_with_timeout(Duration::from_secs(60));
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{mode}: {stderr}");
        assert!(
            stderr.contains("No space left on device"),
            "{mode}: {stderr}"
        );
    }
}

#[test]
fn export_refuses_to_write_over_its_record() {
    let dir = std::env::temp_dir().join(format!("pfnav-export-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let record = dir.join("run.pfrec");
    let record = record.to_str().unwrap();
    let output = pfnav(&["run", "small", "--in-process", "--record", record])
        .wait_with_timeout(Duration::from_secs(60));
    assert!(output.status.success());
    let before = std::fs::read(record).unwrap();
    let same = format!("{}/./run.pfrec", dir.display());
    let output =
        pfnav(&["export", record, "--mcap", &same]).wait_with_timeout(Duration::from_secs(60));
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("refusing to export"));
    assert_eq!(std::fs::read(record).unwrap(), before);
    std::fs::remove_dir_all(&dir).unwrap();
}
