//! Issue 14, item 2: zero allocations per tick in the process roles' loops, counted inside the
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
//! (248 once in CI, 25-40 usually). The bound is well under the run's ticks (`corridor`, 2,500),
//! so one allocation per tick fails the test.

use super::run_json;
use serde_json::Value;

/// Allocations a process may make in a whole run for its ports' connections to peers that come
/// later (the recorder here, or, for the recorder, the processes it hears the status of): a
/// bound that does not grow with the ticks, about eight connections.
const CONNECTION_ALLOCATIONS: u64 = 400;

#[test]
fn the_driver_modules_composer_and_recorder_loops_allocate_nothing_per_tick() {
    let dir = std::env::temp_dir().join(format!("pfnav-alloc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let record = dir.join("run.pfrec");
    let run = run_json(&[
        "run",
        "corridor",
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
    let steps = run["steps"].as_u64().unwrap();
    // Enough ticks that one allocation per tick would pass the bound.
    assert!(steps > 2 * CONNECTION_ALLOCATIONS, "{run}");
    for p in processes {
        let name = p["name"].as_str().unwrap();
        let ticks = count(p, "loop_ticks").unwrap();
        let allocations = count(p, "loop_allocations")
            .unwrap_or_else(|| panic!("{name} did not count its allocations: {p}"));
        assert!(
            allocations <= CONNECTION_ALLOCATIONS,
            "{name}: {allocations} allocations over {ticks} ticks"
        );
        if name != "recorder" {
            // Every tick of the run but the first was counted (the last report may lag a
            // heartbeat behind the end: at most 100 ms of a lockstep run, far fewer ticks than
            // a run has).
            assert!(
                ticks > steps / 2,
                "{name}: only {ticks} of {steps} ticks counted"
            );
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
