//! A scenario's parameters (`[modules.avoid]`, `[modules.compass]`,
//! `[modules.mapnavi]`, `[composer]`) reach every process of a lockstep run as they reach the
//! in-process engine, a record keeps them for replay, `map check` and `run --dry-run` show
//! them, and a bad one is refused with its file and line before anything starts.
//!
//! Each run has its own run id (so its own service names and shared-memory files); the scenario
//! files live in a directory of the test's own, removed at the end.

use super::{pfnav, run_json, shm_files_of};
use serde_json::Value;
use std::path::PathBuf;
use std::time::Duration;

/// The built-in `small` scenario with the parameter sections `extra`, in `dir/name`.
fn small_with(dir: &std::path::Path, name: &str, extra: &str) -> String {
    let small = include_str!("../mission/map/scenarios/small.toml");
    let path = dir.join(name);
    std::fs::write(&path, format!("{small}\n{extra}")).unwrap();
    path.to_str().unwrap().to_owned()
}

/// A directory of this test's own.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pfnav-params-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const TUNED: &str = "[modules.avoid]\nreaction_cm = 40\n[modules.mapnavi]\n\
                     tf_cm = [60, 45, 3, 0, 0]\n[composer]\nk_v = 0.6\n";

#[test]
fn parameters_reach_every_process_of_a_lockstep_run_as_they_reach_the_engine_and_replay() {
    let dir = temp_dir("lockstep");
    let tuned = small_with(&dir, "tuned.toml", TUNED);
    let record = dir.join("tuned.pfrec");
    let record = record.to_str().unwrap();
    let default = run_json(&["run", "small", "--in-process", "--seed", "2"]);
    let in_process = run_json(&["run", &tuned, "--in-process", "--seed", "2"]);
    assert_ne!(
        in_process["trajectory_hash"], default["trajectory_hash"],
        "the parameters changed nothing in process"
    );
    let lockstep = run_json(&[
        "run",
        &tuned,
        "--lockstep",
        "--seed",
        "2",
        "--record",
        record,
    ]);
    for key in ["trajectory_hash", "steps", "reached_goal", "collisions"] {
        assert_eq!(
            lockstep[key], in_process[key],
            "{key} differs between --lockstep and --in-process with parameters"
        );
    }
    let run_id = lockstep["run_id"].as_str().unwrap();
    assert!(
        shm_files_of(run_id).is_empty(),
        "{:?}",
        shm_files_of(run_id)
    );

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
    let header = record::Record::read(std::path::Path::new(record))
        .unwrap()
        .header;
    assert_eq!(header.composer.k_v, 0.6);
    assert!(header.source.toml.contains("reaction_cm = 40"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn map_check_and_a_dry_run_show_the_parameters_and_a_bad_one_is_refused_at_its_line() {
    let dir = temp_dir("show");
    let tuned = small_with(&dir, "tuned.toml", TUNED);
    let output = pfnav(&["map", "check", &tuned]).wait_with_timeout(Duration::from_secs(30));
    let text = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "{text}");
    assert!(text.contains("parameters (3 not the default"), "{text}");
    assert!(
        text.contains("  * reaction_cm = 40  # default 60\n"),
        "{text}"
    );
    assert!(text.contains("  * k_v = 0.6  # default 0.5\n"), "{text}");

    // A dry run checks the launch too, lists the processes and starts nothing.
    let output = pfnav(&["run", &tuned, "--lockstep", "--dry-run"])
        .wait_with_timeout(Duration::from_secs(30));
    let text = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "{text}");
    assert!(text.starts_with("dry run: nothing is started\n"), "{text}");
    assert!(text.contains("mode                lockstep\n"), "{text}");
    assert!(text.contains("avoid (avoid)"), "{text}");
    assert!(
        text.contains("  * tf_cm = [60, 45, 3, 0, 0]  # default [70, 53, 3, 0, 0]\n"),
        "{text}"
    );
    let output = pfnav(&["run", &tuned, "--in-process", "--dry-run", "--json"])
        .wait_with_timeout(Duration::from_secs(30));
    let json: Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(json["dry_run"], true);
    assert_eq!(
        json["parameters"]["modules.avoid"]["reaction_cm"],
        serde_json::json!({"value": 40.0, "default": 60.0})
    );

    // small.toml has 11 lines; the blank line after it is 12, the section 13, the key 14.
    let bad = small_with(
        &dir,
        "bad.toml",
        "[modules.avoid]\nrotate_enter_front_cm = 3\n",
    );
    for args in [
        vec!["map", "check", &bad],
        vec!["run", &bad, "--lockstep"],
        vec!["run", &bad, "--in-process", "--dry-run"],
    ] {
        let output = pfnav(&args).wait_with_timeout(Duration::from_secs(30));
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "{args:?}");
        assert!(
            stderr.contains(&format!(
                "{bad}: line 14, column 25: modules.avoid: stop_margin_cm (5) must be less than \
                 rotate_enter_front_cm (3)"
            )),
            "{args:?}: {stderr}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
