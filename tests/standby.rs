//! Hot standbys with the same state. A module with `standby = true` has a
//! second process that follows its primary's input log in shadow and takes over when the
//! primary dies, so a lockstep run whose Avoid, Compass and MapNavi are killed again and again
//! drives exactly the trajectory of the run without kills; without standbys it does not (a
//! restarted Avoid has lost its echo memory and its latched Rotate side).
//!
//! Each run has its own run id and leaves no file behind (checked); the launch file lives in a
//! directory of this test's own.

use super::{run_json, shm_files_of};
use serde_json::Value;
use std::path::PathBuf;

/// The built-in launch with a standby for each of the three modules, in a file of its own.
struct StandbyLaunch(PathBuf);

impl StandbyLaunch {
    fn new(name: &str) -> Self {
        let builtin = include_str!("../runtime/launch/default.toml");
        let mut text = String::new();
        for line in builtin.lines() {
            text.push_str(line);
            text.push('\n');
            if line.starts_with("on_stale = ") {
                // The three modules' entries, and only theirs, end with their staleness policy.
                text.push_str("standby = true\n");
            }
        }
        // (The file's comments mention the option too: count the settings only.)
        let settings = text.lines().filter(|l| *l == "standby = true").count();
        assert_eq!(settings, 3, "{text}");
        let dir = std::env::temp_dir().join(format!("pfnav-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("standby.toml");
        std::fs::write(&path, text).unwrap();
        Self(path)
    }

    fn path(&self) -> &str {
        self.0.to_str().unwrap()
    }
}

impl Drop for StandbyLaunch {
    fn drop(&mut self) {
        if let Some(dir) = self.0.parent() {
            let _ = std::fs::remove_dir_all(dir);
        }
    }
}

const KILLS: [&str; 6] = [
    "--chaos",
    "kill:avoid:40",
    "--chaos",
    "kill:compass:50",
    "--chaos",
    "kill:mapnavi:30",
];

fn process<'a>(run: &'a Value, name: &str) -> &'a Value {
    run["processes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == name)
        .unwrap_or_else(|| panic!("no process {name}: {run}"))
}

fn count(value: &Value) -> u64 {
    value
        .as_u64()
        .unwrap_or_else(|| panic!("not a count: {value}"))
}

#[test]
fn standbys_taking_over_from_killed_modules_keep_the_trajectory_of_the_run_without_kills() {
    let launch = StandbyLaunch::new("standby-lockstep");
    let base = ["run", "small", "--lockstep", "--seed", "2"];
    let reference = run_json(&base);
    assert_eq!(reference["reached_goal"], true, "{reference}");

    let mut args = base.to_vec();
    args.extend(["--launch", launch.path()]);
    args.extend(KILLS);
    let killed = run_json(&args);
    assert_eq!(
        killed["trajectory_hash"], reference["trajectory_hash"],
        "with standbys, the run with kills drives another trajectory: {killed}"
    );
    assert_eq!(killed["steps"], reference["steps"]);
    // MapNavi's events, neither lost nor doubled across its takeovers.
    assert_eq!(killed["events"], reference["events"], "{killed}");
    assert_eq!(killed["landmarks_visited"], reference["landmarks_visited"]);
    assert_eq!(killed["collisions"], 0);
    assert_eq!(killed["unsafe_commands"], 0);
    // The first kill of each module finds its standby ready (every process reports ready before
    // the go): at least one takeover each; a later kill may find the fresh standby still
    // starting, and then the primary restarts, replaying the log (same state, only slower).
    for name in ["avoid", "compass", "mapnavi"] {
        let p = process(&killed, name);
        assert_eq!(p["standby"], true);
        assert!(
            count(&p["failovers"]) >= 1,
            "{name} never failed over: {killed}"
        );
    }
    // Each timed to the standby's first frame (one still under way as the run ends is not).
    let timed = count(&killed["failover_ms"]["samples"]);
    assert!(
        timed >= 1 && timed <= count(&killed["failovers"]),
        "{killed}"
    );
    assert_eq!(process(&killed, "driver")["failovers"], 0);
    assert!(shm_files_of(killed["run_id"].as_str().unwrap()).is_empty());

    // The contrast: the same kills without standbys, each module restarted fresh (Avoid without
    // its echoes and latched side), drive another trajectory.
    let mut args = base.to_vec();
    args.extend(KILLS);
    let restarted = run_json(&args);
    assert_eq!(count(&restarted["failovers"]), 0);
    assert!(count(&process(&restarted, "avoid")["restarts"]) >= 1);
    assert_ne!(
        restarted["trajectory_hash"], reference["trajectory_hash"],
        "restarts without standbys kept the trajectory: this test no longer shows the contrast"
    );
}

#[test]
fn a_real_time_standby_takes_over_and_the_robot_stays_safe() {
    let launch = StandbyLaunch::new("standby-realtime");
    let run = run_json(&[
        "run",
        "small",
        "--seed",
        "2",
        "--launch",
        launch.path(),
        "--chaos",
        "kill:avoid:60",
    ]);
    assert_eq!(run["mode"], "realtime");
    assert_eq!(run["unsafe_commands"], 0, "{run}");
    let avoid = process(&run, "avoid");
    assert!(count(&avoid["failovers"]) >= 1, "{run}");
    // Timed to the standby's first frame (no bound on the time: the machine's load decides
    // it; the bench reports it).
    let timed = count(&run["failover_ms"]["samples"]);
    assert!(timed >= 1 && timed <= count(&run["failovers"]), "{run}");
    assert!(shm_files_of(run["run_id"].as_str().unwrap()).is_empty());
}
