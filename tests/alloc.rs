//! Zero allocations per tick in the process roles' loops, counted inside the
//! real processes (the `pfnav-system` binary's counting global allocator) and reported in their
//! status frames, which the supervisor sums into its process reports (`loop_ticks`,
//! `loop_allocations`). A recorded lockstep run, so that every role of the built-in launch runs.
//!
//! The driver's, the modules' and the composer's ticks allocate nothing (publish: `ipc::PooledRc`;
//! waits: `ipc::Waiter`'s own epoll, `ipc::AnswerListener`). Each is allowed a bounded number of
//! allocations in a whole run, not per tick: an iceoryx2 port connects to a peer that appeared
//! after it (the recorder, which starts after the modules and subscribes to their status) at its
//! next send or receive, which allocates (about 44 for one connection, 0-4 for a port's
//! bookkeeping as peers come and go: measured over runs of `small`). The recorder too: it makes
//! every tick into the same record and encodes it in buffers it keeps
//! (`RecordWriter::write_entry`); it allocates for a mission event's path and while its buffers
//! grow, and it hears the status of every process, so on a loaded machine, where its loop may
//! begin before some of them have first reported, it pays several connections in its loop
//! (248 once in CI, 25-65 usually), and two for each mission event it writes.
//!
//! The bound does not grow with the ticks, so the run must be long beside it: `corridor`'s
//! drawing, every mission state of its route, but the route driven out to its last landmark and
//! back, twice (about 12,000 ticks, a second or two in lockstep). Every process's count must
//! cover most of them (the recorder's: the ticks in its record), so that an allocation every
//! [`TICKS_PER_ALLOCATION`] ticks, or more often, in any of the loops fails the test.

use super::run_json;
use serde_json::Value;

/// Allocations a process may make in a whole run for its ports' connections to peers that come
/// later (the recorder here, or, for the recorder, the processes it hears the status of): a
/// bound that does not grow with the ticks, about eight connections.
const CONNECTION_ALLOCATIONS: u64 = 400;

/// Allocations the recorder may make for each mission event it writes (its path, its entry):
/// 2 measured, counted twice.
const EVENT_ALLOCATIONS: u64 = 4;

/// The sparsest allocation in a loop that the test must still see: the ticks each count covers
/// are at least this many times the allocations the process is allowed.
const TICKS_PER_ALLOCATION: u64 = 10;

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
    for p in processes {
        let name = p["name"].as_str().unwrap();
        let allocations = count(p, "loop_allocations")
            .unwrap_or_else(|| panic!("{name} did not count its allocations: {p}"));
        let (ticks, allowed) = if name == "recorder" {
            (written, CONNECTION_ALLOCATIONS + EVENT_ALLOCATIONS * events)
        } else {
            // Every tick of the run but the first was counted, but the last report may lag a
            // heartbeat (100 ms) behind the end, up to about a thousand ticks of a lockstep
            // run.
            (count(p, "loop_ticks").unwrap(), CONNECTION_ALLOCATIONS)
        };
        assert!(
            ticks > steps / 2,
            "{name}: only {ticks} of {steps} ticks counted"
        );
        assert!(
            ticks >= TICKS_PER_ALLOCATION * allowed,
            "{name}: {ticks} counted ticks are too few to tell an allocation every \
             {TICKS_PER_ALLOCATION} ticks from the {allowed} allowed"
        );
        assert!(
            allocations <= allowed,
            "{name}: {allocations} allocations over {ticks} ticks (at most {allowed} allowed)"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
