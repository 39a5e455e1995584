//! System tests of the commands that watch and control a running system from outside (issue
//! 13): `pfnav ps`, `pfnav topic list|echo|hz`, `pfnav top` (under a real terminal, tmux),
//! `pfnav restart --run` and `pfnav stop`. Each test starts its own real-time runs (their own
//! run ids, hence their own shared memory) and names them: other runs of this user may be going
//! on the machine at the same time (other tests, other builds), so no test relies on being the
//! only run. A guard stops every run a test started, whatever happens.

use serde_json::Value;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

#[path = "state.rs"]
mod state;
use state::test_env;

const PFNAV: &str = env!("CARGO_BIN_EXE_pfnav-system");

/// How long a run may take to show all its processes running: starting six processes on a
/// loaded 2-vCPU machine that is building other crates can take seconds.
const START_TIMEOUT: Duration = Duration::from_secs(60);

/// A run started by a test: stopped with SIGTERM on drop (the supervisor then removes its
/// files), SIGKILL after 5 s.
struct Run(Option<Child>);

impl Run {
    /// Starts `pfnav run SCENARIO --realtime --json`.
    fn start(scenario: &str, seed: &str) -> Self {
        let child = Command::new(PFNAV)
            .envs(test_env())
            .args(["run", scenario, "--realtime", "--seed", seed, "--json"])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("starting pfnav run");
        Self(Some(child))
    }

    fn supervisor_pid(&self) -> u32 {
        self.0.as_ref().unwrap().id()
    }

    /// The run's id once its files exist: run ids begin with the supervisor's pid. (Found
    /// without `pfnav ps`, which would join every run of the user, other tests' included.)
    fn run_id(&self) -> Option<String> {
        let prefix = format!("{}-", self.supervisor_pid());
        ipc::runs_with_files()
            .into_iter()
            .map(|run| run.as_str().to_owned())
            .find(|run| run.starts_with(&prefix))
    }

    /// Waits until `pfnav ps --run` shows this run with every process of the default launch
    /// running; returns its id and its `ps` object.
    fn wait_running(&self) -> (String, Value) {
        let deadline = Instant::now() + START_TIMEOUT;
        loop {
            let mut shown = String::new();
            if let Some(id) = self.run_id() {
                let (code, stdout, stderr) = pfnav(&["ps", "--run", &id, "--json"]);
                shown = format!("{stdout}{stderr}");
                if code == Some(0) {
                    let runs: Value = serde_json::from_str(&stdout).expect("ps --json prints JSON");
                    let run = &runs[0];
                    assert_eq!(run["run"], id.as_str(), "{stdout}");
                    assert_eq!(run["supervisor_pid"], self.supervisor_pid(), "{stdout}");
                    let running = run["processes"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .filter(|p| p["state"] == "running")
                        .count();
                    if running == 5 && run["mission"]["tick"].as_u64().is_some_and(|t| t > 0) {
                        return (id, run.clone());
                    }
                }
            }
            assert!(
                Instant::now() < deadline,
                "run of supervisor {} not running within {START_TIMEOUT:?}: {shown}",
                self.supervisor_pid()
            );
            std::thread::sleep(Duration::from_millis(200));
        }
    }

    /// Waits for the run to end by itself (after `pfnav stop`) and returns its exit status and
    /// summary.
    fn finish(mut self, timeout: Duration) -> (Option<i32>, Value) {
        let mut child = self.0.take().unwrap();
        let deadline = Instant::now() + timeout;
        while child.try_wait().unwrap().is_none() {
            if Instant::now() > deadline {
                let _ = child.kill();
                let _ = child.wait();
                panic!("the run did not end within {timeout:?}");
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let output: Output = child.wait_with_output().unwrap();
        let stdout = String::from_utf8_lossy(&output.stdout);
        let summary = serde_json::from_str(&stdout).unwrap_or_else(|e| {
            panic!(
                "the run printed no JSON ({e}): {stdout}\n{}",
                String::from_utf8_lossy(&output.stderr)
            )
        });
        (output.status.code(), summary)
    }
}

impl Drop for Run {
    fn drop(&mut self) {
        if let Some(child) = &mut self.0 {
            // SAFETY: kill(2) on our own child, not reaped yet.
            unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) };
            let deadline = Instant::now() + Duration::from_secs(5);
            while matches!(child.try_wait(), Ok(None)) && Instant::now() < deadline {
                std::thread::sleep(Duration::from_millis(10));
            }
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// Runs `pfnav ARGS` to its end (at most 60 s): exit code, stdout, stderr.
fn pfnav(args: &[&str]) -> (Option<i32>, String, String) {
    let mut child = Command::new(PFNAV)
        .envs(test_env())
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting pfnav");
    let deadline = Instant::now() + Duration::from_secs(60);
    while child.try_wait().unwrap().is_none() {
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("pfnav {args:?} did not end within 60 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let output = child.wait_with_output().unwrap();
    (
        output.status.code(),
        String::from_utf8_lossy(&output.stdout).into_owned(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

/// The parent of process `pid`, from `/proc/<pid>/stat` (fields after the last `)`).
fn parent_of(pid: u64) -> Option<u64> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    text[text.rfind(')')? + 1..]
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()
}

fn process<'a>(run: &'a Value, name: &str) -> &'a Value {
    run["processes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == name)
        .unwrap_or_else(|| panic!("no process {name} in {run}"))
}

#[test]
fn ps_topic_top_restart_and_stop_watch_and_end_a_real_time_run_issue_13() {
    let guard = Run::start("corridor", "5");
    let (run_id, run) = guard.wait_running();
    let supervisor = u64::from(guard.supervisor_pid());

    // ps: every process with its own pid (a child of the run's supervisor), generation 0.
    assert_eq!(process(&run, "supervisor")["pid"], supervisor, "{run}");
    let mut pids = Vec::new();
    for name in ["driver", "avoid", "compass", "mapnavi", "composer"] {
        let p = process(&run, name);
        let pid = p["pid"].as_u64().unwrap();
        assert_eq!(parent_of(pid), Some(supervisor), "{name}: {p}");
        assert_eq!(p["generation"], 0, "{p}");
        assert!(p["ticks"].as_u64().unwrap() > 0, "{p}");
        pids.push(pid);
    }
    pids.sort_unstable();
    pids.dedup();
    assert_eq!(pids.len(), 5, "{run}");
    assert!(run["mission"]["state"].is_string(), "{run}");
    let (code, table, stderr) = pfnav(&["ps", "--run", &run_id]);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(table.starts_with(&format!("run {run_id}  ")), "{table}");
    assert!(table.contains("composer"), "{table}");

    // topic list: the run's topics with their frame types, from iceoryx2's service list.
    let (code, stdout, stderr) = pfnav(&["topic", "list", "--run", &run_id, "--json"]);
    assert_eq!(code, Some(0), "{stderr}");
    let topics: Value = serde_json::from_str(&stdout).unwrap();
    let type_of = |topic: &str| {
        topics
            .as_array()
            .unwrap()
            .iter()
            .find(|t| t["topic"] == topic)
            .map(|t| t["frame_type"].as_str().unwrap().to_owned())
    };
    assert_eq!(type_of("sensors").as_deref(), Some("pfnav.SensorFrame.v2"));
    assert_eq!(
        type_of("module/avoid/potential").as_deref(),
        Some("pfnav.PotentialFrame.v1")
    );
    assert_eq!(
        type_of("composed").as_deref(),
        Some("pfnav.ComposedFrame.v1")
    );

    // topic echo: decoded frames, one per line, consecutive ticks of a 20 Hz topic.
    let (code, stdout, stderr) =
        pfnav(&["topic", "echo", "command", "--run", &run_id, "--count", "5"]);
    assert_eq!(code, Some(0), "{stderr}");
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 5, "{stdout}");
    let ticks: Vec<u64> = lines
        .iter()
        .map(|l| {
            assert!(l.contains(" v ") && l.contains("cm/s"), "{l}");
            l.split_whitespace().nth(1).unwrap().parse().unwrap()
        })
        .collect();
    assert!(ticks.windows(2).all(|w| w[1] > w[0]), "{ticks:?}");
    let (code, stdout, stderr) = pfnav(&[
        "topic", "echo", "avoid", "--run", &run_id, "--count", "3", "--json",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    for line in stdout.lines() {
        let frame: Value = serde_json::from_str(line).unwrap();
        assert_eq!(frame["module"], "avoid", "{frame}");
        assert_eq!(frame["pf"].as_array().unwrap().len(), 8, "{frame}");
    }
    assert_eq!(stdout.lines().count(), 3);

    // topic hz: the composer ticks every 50 ms on an absolute grid, so near 20 Hz. The bound is
    // wide because this VM loses the CPU for up to 170 ms at a time (IPC_NOTES.md) and the
    // composer then skips periods, and the machine may be building meanwhile.
    let (code, stdout, stderr) = pfnav(&[
        "topic", "hz", "composed", "--run", &run_id, "--count", "3", "--json",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let last: Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    let rate = last["rate_hz"].as_f64().unwrap();
    assert!((10.0..30.0).contains(&rate), "{stdout}");
    assert!(last["min_s"].as_f64().unwrap() <= last["max_s"].as_f64().unwrap());
    assert!(last["std_dev_s"].as_f64().unwrap() >= 0.0);

    // top, under a real terminal, when tmux is here.
    top_under_tmux(&run_id);

    // restart through the supervisor, named with --run; ps then shows generation 1.
    let avoid = process(&run, "avoid")["pid"].as_u64().unwrap();
    let (code, stdout, stderr) = pfnav(&["restart", "avoid", "--run", &run_id]);
    assert_eq!(code, Some(0), "{stdout}{stderr}");
    assert!(
        stdout.contains(&format!(
            "restarted avoid of run {run_id}: pid {avoid} ended"
        )),
        "{stdout}"
    );
    let deadline = Instant::now() + START_TIMEOUT;
    loop {
        let (_, stdout, _) = pfnav(&["ps", "--run", &run_id, "--json"]);
        let runs: Value = serde_json::from_str(&stdout).unwrap();
        let row = process(&runs[0], "avoid");
        if row["generation"] == 1 && row["state"] == "running" {
            assert_ne!(row["pid"].as_u64(), Some(avoid), "{row}");
            assert_eq!(row["restarts"], 1, "{row}");
            break;
        }
        assert!(
            Instant::now() < deadline,
            "avoid never showed generation 1: {stdout}"
        );
        std::thread::sleep(Duration::from_millis(200));
    }

    // stop: the supervisor ends the run as on Ctrl-C and its summary says so.
    let (code, stdout, stderr) = pfnav(&["stop", &run_id]);
    assert_eq!(code, Some(0), "{stderr}");
    assert_eq!(
        stdout.trim(),
        format!("stopped run {run_id}: its supervisor stopped every process and left the run")
    );
    let (code, summary) = guard.finish(Duration::from_secs(30));
    assert_eq!(summary["ended_by"], "stopped", "{summary}");
    assert_eq!(summary["reached_goal"], false, "{summary}");
    let unsafe_run =
        summary["collisions"].as_u64() != Some(0) || summary["unsafe_commands"].as_u64() != Some(0);
    assert_eq!(code, Some(if unsafe_run { 3 } else { 1 }), "{summary}");
    let (code, _, stderr) = pfnav(&["ps", "--run", &run_id]);
    assert_eq!(code, Some(2), "the stopped run is still going: {stderr}");
    assert!(
        stderr.contains(&format!("run {run_id} is not going")),
        "{stderr}"
    );
    // It left nothing behind: no watching tool kept its files alive.
    assert!(
        state::run_files(&run_id).is_empty(),
        "files of the stopped run are left"
    );
}

/// Runs `pfnav top RUN` in a detached tmux session of its own server, checks what it drew, and
/// quits it with q. Without tmux it says so and checks nothing (the drawing itself is tested on
/// ratatui's TestBackend in the pfnav crate).
fn top_under_tmux(run_id: &str) {
    if Command::new("tmux").arg("-V").output().is_err() {
        eprintln!("tmux is not installed: pfnav top is not tried under a real terminal");
        return;
    }
    let socket = format!("pfnav-top-{}", std::process::id());
    let tmux = |args: &[&str]| {
        Command::new("tmux")
            .args(["-L", &socket])
            .args(args)
            .output()
            .expect("running tmux")
    };
    struct KillServer<'a>(&'a dyn Fn(&[&str]) -> Output);
    impl Drop for KillServer<'_> {
        fn drop(&mut self) {
            (self.0)(&["kill-server"]);
        }
    }
    let _server = KillServer(&tmux);
    let env: Vec<String> = test_env()
        .iter()
        .map(|(key, value)| format!("{key}={}", value.display()))
        .collect();
    let command = format!("env {} {PFNAV} top {run_id}; sleep 30", env.join(" "));
    let started = tmux(&[
        "new-session",
        "-d",
        "-s",
        "top",
        "-x",
        "120",
        "-y",
        "40",
        &command,
    ]);
    assert!(started.status.success(), "{started:?}");
    let deadline = Instant::now() + Duration::from_secs(30);
    let screen = loop {
        let captured = tmux(&["capture-pane", "-p", "-t", "top"]);
        let screen = String::from_utf8_lossy(&captured.stdout).into_owned();
        if screen.contains("composer") && screen.contains("avoid PF") && screen.contains("█") {
            break screen;
        }
        assert!(
            Instant::now() < deadline,
            "pfnav top drew no view:\n{screen}"
        );
        std::thread::sleep(Duration::from_millis(200));
    };
    assert!(
        screen.contains(&format!("pfnav top: run {run_id}")),
        "{screen}"
    );
    assert!(screen.contains("state "), "{screen}");
    assert!(screen.contains("ticks/s"), "{screen}");
    // q quits and gives the terminal back: the shell's `sleep` then owns the pane, and the
    // alternate screen is gone (the view is no longer on it).
    tmux(&["send-keys", "-t", "top", "q"]);
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        let captured = tmux(&["capture-pane", "-p", "-t", "top"]);
        let screen = String::from_utf8_lossy(&captured.stdout).into_owned();
        if !screen.contains("avoid PF") {
            break;
        }
        assert!(
            Instant::now() < deadline,
            "q did not end pfnav top:\n{screen}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

#[test]
fn commands_refuse_several_runs_unnamed_and_name_unknown_runs_topics_and_processes_issue_13() {
    let first = Run::start("corridor", "6");
    let second = Run::start("corridor", "7");
    let (one, _) = first.wait_running();
    let (two, _) = second.wait_running();

    // Several runs going, none named: refused, naming both (other runs may be going too).
    for args in [
        vec!["stop"],
        vec!["topic", "list"],
        vec!["topic", "hz", "composed"],
        vec!["top"],
        vec!["restart", "avoid"],
    ] {
        let (code, _, stderr) = pfnav(&args);
        assert_eq!(code, Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains("runs are going: name one (")
                && stderr.contains(&one)
                && stderr.contains(&two),
            "{args:?}: {stderr}"
        );
    }
    // A run that is not going, a topic and a process the run does not have.
    let (code, _, stderr) = pfnav(&["stop", "1-gone"]);
    assert_eq!(code, Some(2));
    assert!(
        stderr.contains("run 1-gone is not going; live runs: "),
        "{stderr}"
    );
    assert!(stderr.contains(&one), "{stderr}");
    let (code, _, stderr) = pfnav(&["topic", "echo", "nonsense", "--run", &one]);
    assert_eq!(code, Some(2));
    assert!(
        stderr.contains(&format!(
            "run {one} has no topic \"nonsense\"; its topics are "
        )) && stderr.contains("composed"),
        "{stderr}"
    );
    let (code, _, stderr) = pfnav(&["restart", "bogus", "--run", &one]);
    assert_eq!(code, Some(2));
    assert!(
        stderr.contains(
            "has no process \"bogus\"; its processes are driver, avoid, compass, mapnavi, composer"
        ),
        "{stderr}"
    );
    // The old spelling still works.
    let (code, _, stderr) = pfnav(&["restart", "bogus", "--run-id", &two]);
    assert_eq!(code, Some(2));
    assert!(stderr.contains("has no process \"bogus\""), "{stderr}");

    // Stopping one leaves the other going.
    let (code, _, stderr) = pfnav(&["stop", &one]);
    assert_eq!(code, Some(0), "{stderr}");
    let (_, summary) = first.finish(Duration::from_secs(30));
    assert_eq!(summary["ended_by"], "stopped", "{summary}");
    let (code, stdout, stderr) = pfnav(&["ps", "--run", &two, "--json"]);
    assert_eq!(code, Some(0), "{stderr}");
    let runs: Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(
        process(&runs[0], "composer")["state"],
        "running",
        "{stdout}"
    );
    // A tool still watching when the run ends leaves on the end notice, and the supervisor
    // removes every file of the run (a node of the tool would have kept them).
    let mut watcher = Command::new(PFNAV)
        .envs(test_env())
        .args(["topic", "hz", "composed", "--run", &two])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_secs(2));
    let (code, _, stderr) = pfnav(&["stop", &two]);
    assert_eq!(code, Some(0), "{stderr}");
    let (_, summary) = second.finish(Duration::from_secs(30));
    assert_eq!(summary["ended_by"], "stopped", "{summary}");
    let deadline = Instant::now() + Duration::from_secs(10);
    while watcher.try_wait().unwrap().is_none() {
        if Instant::now() > deadline {
            let _ = watcher.kill();
            let _ = watcher.wait();
            panic!("pfnav topic hz did not end with the run");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let output = watcher.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains("average rate: "), "{stdout}");
    assert!(
        String::from_utf8_lossy(&output.stderr).contains(&format!("run {two} has ended")),
        "{output:?}"
    );
    assert!(
        state::run_files(&two).is_empty(),
        "files of the stopped run are left"
    );
}
