//! Logs and the status line: every process of a real run logs to its own file in the
//! run's directory, `pfnav logs` prints them, `-v` and `RUST_LOG` change what is logged, the run
//! id and its log directory are said at the start, and without a terminal the status line
//! shows the real command and an ETA every 5 s.
//!
//! Each test has a state directory of its own (`PFNAV_STATE_DIR`), removed on drop, so that no
//! run writes into the home directory and the tests see only their own runs.

use super::{ChildGuard, PFNAV};
use std::io::{BufRead, BufReader, Read};
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

/// The processes of the built-in launch, and the supervisor: each has a log.
const PROCESSES: [&str; 6] = [
    "supervisor",
    "driver",
    "avoid",
    "compass",
    "mapnavi",
    "composer",
];

/// A state directory of this test's own, removed on drop.
struct StateDir(tempfile::TempDir);

impl StateDir {
    fn new(name: &str) -> Self {
        Self(super::state::private_dir(
            &std::env::temp_dir(),
            &format!("pfnav-logs-{name}-"),
        ))
    }

    fn command(&self, args: &[&str], rust_log: Option<&str>) -> Command {
        let mut command = Command::new(PFNAV);
        command
            .args(args)
            .env("PFNAV_STATE_DIR", self.0.path())
            .env("XDG_RUNTIME_DIR", super::state::runtime_dir())
            .env_remove("RUST_LOG")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        if let Some(filter) = rust_log {
            command.env("RUST_LOG", filter);
        }
        command
    }

    /// Runs pfnav to its end.
    fn pfnav(&self, args: &[&str], rust_log: Option<&str>) -> Output {
        let child = self
            .command(args, rust_log)
            .spawn()
            .expect("starting pfnav");
        ChildGuard(Some(child)).wait_with_timeout(Duration::from_secs(240))
    }

    fn run_dir(&self, run_id: &str) -> PathBuf {
        self.0.path().join("runs").join(run_id)
    }
}

/// The run id and log directory of the line a run starts with:
/// `pfnav: run ID: logs in DIR`.
fn run_started(line: &str) -> Option<(String, PathBuf)> {
    let rest = line.strip_prefix("pfnav: run ")?;
    let (id, dir) = rest.split_once(": logs in ")?;
    Some((id.to_owned(), PathBuf::from(dir.trim_end())))
}

/// A lockstep run of `small` with `flags` before `run` and `RUST_LOG` = `rust_log`: its run id.
fn lockstep_run(state: &StateDir, flags: &[&str], rust_log: Option<&str>) -> String {
    let args = [flags, &["run", "small", "--lockstep", "--json"]].concat();
    let output = state.pfnav(&args, rust_log);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "pfnav {args:?}: {stderr}");
    let summary: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let run_id = summary["run_id"].as_str().unwrap().to_owned();
    let (said, dir) = stderr
        .lines()
        .find_map(run_started)
        .unwrap_or_else(|| panic!("the run did not say its id and log directory: {stderr}"));
    assert_eq!(said, run_id);
    assert_eq!(dir, state.run_dir(&run_id));
    run_id
}

fn log_of(state: &StateDir, run_id: &str, process: &str) -> String {
    let path = state.run_dir(run_id).join(format!("{process}.log"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The log lines of a level (`" DEBUG "`, `" INFO "`, ...) in every log of a run.
fn lines_at(state: &StateDir, run_id: &str, level: &str) -> usize {
    PROCESSES
        .iter()
        .map(|p| log_of(state, run_id, p).matches(level).count())
        .sum()
}

fn mode(path: &Path) -> u32 {
    std::fs::metadata(path).unwrap().permissions().mode() & 0o777
}

#[test]
fn every_process_of_a_lockstep_run_logs_to_its_own_private_file() {
    let state = StateDir::new("files");
    let run_id = lockstep_run(&state, &[], None);
    let dir = state.run_dir(&run_id);
    assert_eq!(mode(&dir), 0o700, "{}", dir.display());
    assert_eq!(mode(&state.0.path().join("runs")), 0o700);
    for process in PROCESSES {
        let path = dir.join(format!("{process}.log"));
        assert_eq!(mode(&path), 0o600, "{}", path.display());
        let log = log_of(&state, &run_id, process);
        assert!(log.contains(" INFO "), "{process}.log: {log}");
        assert!(log.contains("started"), "{process}.log: {log}");
    }
    assert!(
        log_of(&state, &run_id, "supervisor").contains("event=\"GOAL\""),
        "the supervisor logs the mission's events"
    );

    // pfnav logs RUN avoid prints avoid's log as it is.
    let output = state.pfnav(&["logs", &run_id, "avoid"], None);
    assert!(output.status.success(), "{output:?}");
    assert_eq!(
        String::from_utf8_lossy(&output.stdout),
        log_of(&state, &run_id, "avoid")
    );
    // Without RUN, the newest run; without PROCESS, every log merged, each line named.
    let output = state.pfnav(&["logs"], None);
    let merged = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "{output:?}");
    for process in PROCESSES {
        let lines = log_of(&state, &run_id, process).lines().count();
        let named = merged
            .lines()
            .filter(|l| l.split(" | ").next().map(str::trim) == Some(process))
            .count();
        assert_eq!(
            named, lines,
            "{process}'s lines in the merged logs: {merged}"
        );
    }
    // A run or a process that is not there is refused, naming what is.
    let output = state.pfnav(&["logs", "999-1", "avoid"], None);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("no run \"999-1\"") && stderr.contains(&run_id),
        "{stderr}"
    );
    let output = state.pfnav(&["logs", &run_id, "nobody"], None);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("\"nobody\"") && stderr.contains("avoid, compass"),
        "{stderr}"
    );
}

/// Flags before `run`, `RUST_LOG`, and whether the supervisor logs at debug, avoid at debug,
/// avoid at info.
type LevelCase = (
    &'static [&'static str],
    Option<&'static str>,
    bool,
    bool,
    bool,
);

#[test]
fn the_verbosity_flags_and_rust_log_change_what_is_logged() {
    let state = StateDir::new("levels");
    // (flags, RUST_LOG, whether the supervisor logs at debug, avoid at debug, avoid at info):
    // a level on the command line wins over RUST_LOG's, whose targets are kept.
    let cases: [LevelCase; 5] = [
        (&[], None, false, false, true),
        (&["-v"], None, true, true, true),
        (&[], Some("warn"), false, false, false),
        (&["-v"], Some("warn"), true, true, true),
        (
            &[],
            Some("warn,launch::supervisor=debug"),
            true,
            false,
            false,
        ),
    ];
    for (flags, rust_log, supervisor_debug, avoid_debug, avoid_info) in cases {
        let run_id = lockstep_run(&state, flags, rust_log);
        let what = format!("{flags:?} RUST_LOG={rust_log:?}");
        let supervisor = log_of(&state, &run_id, "supervisor");
        let avoid = log_of(&state, &run_id, "avoid");
        assert_eq!(
            supervisor.contains(" DEBUG "),
            supervisor_debug,
            "{what}: {supervisor}"
        );
        assert_eq!(avoid.contains(" DEBUG "), avoid_debug, "{what}: {avoid}");
        assert_eq!(avoid.contains(" INFO "), avoid_info, "{what}: {avoid}");
        if !avoid_debug {
            assert_eq!(lines_at(&state, &run_id, " TRACE "), 0, "{what}");
        }
    }
}

#[test]
fn a_real_time_run_says_its_id_at_the_start_and_shows_the_real_command_every_five_seconds() {
    let state = StateDir::new("realtime");
    let child = state
        .command(&["run", "small", "--realtime"], None)
        .spawn()
        .expect("starting pfnav");
    let mut guard = ChildGuard(Some(child));
    let child = guard.0.as_mut().unwrap();
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    // The run's first lines (one may say that the shared memory of a crashed run was removed).
    let mut first = String::new();
    let mut started = None;
    for _ in 0..3 {
        let mut line = String::new();
        stderr.read_line(&mut line).unwrap();
        first.push_str(&line);
        started = run_started(&line);
        if started.is_some() {
            break;
        }
    }
    let (run_id, dir) =
        started.unwrap_or_else(|| panic!("the run's first lines do not say its id: {first}"));
    // Said at the start: the run (about 13 s of 50 ms ticks) is still going.
    assert!(
        child.try_wait().unwrap().is_none(),
        "the run id came only at the end"
    );
    assert!(dir.is_dir(), "{}", dir.display());
    // Follow the supervisor's log from now on: it ends by itself when the run does.
    let follow = state
        .command(&["logs", &run_id, "supervisor", "--follow"], None)
        .spawn()
        .expect("starting pfnav logs --follow");
    let follow = ChildGuard(Some(follow));
    let mut rest = String::new();
    stderr.read_to_string(&mut rest).unwrap();
    let output = guard.wait_with_timeout(Duration::from_secs(120));
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "{stdout}{rest}");
    assert!(stdout.contains(&run_id), "{stdout}");
    let wall_s: f64 = stdout
        .lines()
        .find_map(|l| l.strip_prefix("wall time"))
        .and_then(|l| l.trim().trim_end_matches(" s").parse().ok())
        .unwrap_or_else(|| panic!("no wall time in {stdout}"));
    let lines: Vec<&str> = rest.lines().filter(|l| l.starts_with("tick ")).collect();
    // One line per 5 s of the run (the supervisor's loop runs every 50 ms at most, so none is
    // skipped): the run lasts at least its 13 s of ticks, so two lines or more.
    assert!(lines.len() >= 2, "{rest}");
    assert!(
        lines.len() as f64 <= wall_s / 5.0,
        "{} lines in {wall_s} s: {rest}",
        lines.len()
    );
    // The robot drives at 5 s and 10 s: the latest command and an ETA, not zeros and dashes.
    let moving = lines.iter().any(|l| {
        let v: f64 = l
            .split("  v ")
            .nth(1)
            .and_then(|v| v.split_whitespace().next())
            .and_then(|v| v.parse().ok())
            .unwrap_or(0.0);
        v > 0.0 && !l.contains("ETA --") && l.contains("ETA ")
    });
    assert!(
        moving,
        "no line shows the robot driving with an ETA: {rest}"
    );
    // It polls every 200 ms; 30 s leaves room for this loaded VM.
    let followed = follow.wait_with_timeout(Duration::from_secs(30));
    let followed_text = String::from_utf8_lossy(&followed.stdout);
    assert!(followed.status.success(), "{followed:?}");
    assert!(
        followed_text.contains("run started") && followed_text.contains("run ended"),
        "{followed_text}"
    );
    let supervisor_log = state.run_dir(&run_id).join("supervisor.log");
    assert!(
        supervisor_log.metadata().unwrap().len() > 0,
        "{} is empty",
        supervisor_log.display()
    );
}
