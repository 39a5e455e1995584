//! Zero allocations in the process roles' loops, counted inside the
//! real processes (the `pfnav-system` binary's counting global allocator) and reported in their
//! status frames, which the supervisor sums into its process reports (`loop_ticks`,
//! `loop_allocations`). A recorded lockstep run, so that every role of the built-in launch runs.
//!
//! The driver's, the modules', the composer's and the recorder's loops allocate nothing at all:
//! publish through `ipc::PooledRc`, waits in `ipc::Waiter`'s own epoll and `ipc::AnswerListener`,
//! the recorder's buffers (its queues, its event path, its tick record) at their full size
//! before its loop or kept from entry to entry. iceoryx2 allocates when a port connects to a peer
//! that appeared after it (about 44 allocations for one connection); every role connects its
//! ports before its first tick, after the go, which the supervisor sends once every process has
//! opened its ports, so no connection is made in a run without restarts (a restart's are, and
//! `pfnav bench --only allocations` reports them apart).
//!
//! Nor does the run's end: in lockstep the driver stops at the tick the mission finished (the
//! supervisor's last active set says which), so every process waits, its tick answered, before
//! any peer leaves. A peer that left while another still ticked made iceoryx2 0.10's ports of
//! the ticking one update their connections, a `Vec` each (0-4 a process, before).
//!
//! The run must be long, so that any allocation left in a loop shows: `corridor`'s drawing,
//! every mission state of its route, but the route driven out to its last landmark and back,
//! twice (about 12,000 ticks, a second or two in lockstep), with every mission event the route
//! has. Every process's count must cover most of the run's ticks (the recorder's: the ticks in
//! its record).

use super::run_json;
use serde_json::Value;

/// The processes of a recorded run of the built-in launch, each of which counts its loop's
/// allocations.
const ROLES: [&str; 6] = [
    "driver", "avoid", "compass", "mapnavi", "composer", "recorder",
];

/// `corridor` with its route driven there and back twice: 8 → 7 → 8 → 7 → 8.
fn long_corridor(dir: &std::path::Path) -> std::path::PathBuf {
    let builtin = include_str!("../mission/map/scenarios/corridor.toml");
    let route = r#"path = ["8", "9", "5", "2", "3", "6", "7"]"#;
    assert!(builtin.contains(route), "corridor's route is not {route}");
    let out = ["8", "9", "5", "2", "3", "6", "7"];
    let mut landmarks: Vec<&str> = vec!["8"];
    for _ in 0..2 {
        landmarks.extend(&out[1..]);
        landmarks.extend(out[..out.len() - 1].iter().rev());
    }
    let path: Vec<String> = landmarks.iter().map(|l| format!("\"{l}\"")).collect();
    let text = builtin
        .replace(route, &format!("path = [{}]", path.join(", ")))
        .replace("name = \"corridor\"", "name = \"corridor-there-and-back\"");
    let file = dir.join("corridor-there-and-back.toml");
    std::fs::write(&file, text).unwrap();
    file
}

#[test]
fn the_driver_modules_composer_and_recorder_loops_allocate_nothing_per_tick() {
    let dir = std::env::temp_dir().join(format!("pfnav-alloc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = long_corridor(&dir);
    let record = dir.join("run.pfrec");
    let run = run_json(&[
        "run",
        scenario.to_str().unwrap(),
        "--lockstep",
        "--record",
        record.to_str().unwrap(),
    ]);
    let processes = run["processes"].as_array().expect("a process list");
    let count = |p: &Value, key: &str| p[key].as_u64();
    for p in processes {
        eprintln!(
            "{}: {:?} allocations over {:?} counted ticks",
            p["name"],
            count(p, "loop_allocations"),
            count(p, "loop_ticks")
        );
    }
    // Every role is there to be checked.
    let names: Vec<&str> = processes
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ROLES, "{run}");
    let steps = run["steps"].as_u64().unwrap();
    let events = run["events"].as_array().expect("an event list").len() as u64;
    // The recorder's loop wakes for batches of frames, not once a tick: what its count covers is
    // the ticks it wrote.
    let recorded = record::Record::read(&record).unwrap();
    let mut written: Vec<u64> = recorded.ticks().map(|t| t.tick).collect();
    written.dedup();
    let written = written.len() as u64;
    assert!(events > 10, "the run raised only {events} mission events");
    for p in processes {
        let name = p["name"].as_str().unwrap();
        let allocations = count(p, "loop_allocations")
            .unwrap_or_else(|| panic!("{name} did not count its allocations: {p}"));
        let ticks = if name == "recorder" {
            written
        } else {
            // Every tick of the run but the first was counted, but the last report may lag a
            // heartbeat (100 ms) behind the end, up to about a thousand ticks of a lockstep
            // run.
            count(p, "loop_ticks").unwrap()
        };
        assert!(
            ticks > steps / 2,
            "{name}: only {ticks} of {steps} ticks counted"
        );
        assert_eq!(
            allocations, 0,
            "{name}: {allocations} allocations over {ticks} ticks"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
