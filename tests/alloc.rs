//! Issue 14, item 2: zero allocations per tick in the process roles' loops, counted inside the
//! real processes (the `pfnav-system` binary's counting global allocator) and reported in their
//! status frames, which the supervisor sums into its process reports (`loop_ticks`,
//! `loop_allocations`). A recorded lockstep run, so that every role of the built-in launch runs.
//!
//! The driver's, the modules' and the composer's ticks allocate nothing (publish: `ipc::PooledRc`;
//! waits: `ipc::Waiter`'s own epoll, `ipc::AnswerListener`). The composer is allowed a handful of
//! allocations in a whole run, not per tick: iceoryx2's publisher allocates once when an observer
//! (the recorder) connects or leaves while the run goes on (0-2 measured). The recorder
//! allocates per tick (the record crate's wire types and encoding): its count is printed, not
//! asserted.

use super::run_json;
use serde_json::Value;

/// Allocations the composer may make in a whole run for the observers' connections coming and
/// going (one recorder here): a bound that does not grow with the ticks.
const COMPOSER_CONNECTION_ALLOCATIONS: u64 = 4;

#[test]
fn the_driver_modules_and_composer_loops_allocate_nothing_per_tick() {
    let dir = std::env::temp_dir().join(format!("pfnav-alloc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let record = dir.join("run.pfrec");
    let run = run_json(&[
        "run",
        "small",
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
    assert!(steps > 100, "{run}");
    for p in processes {
        let name = p["name"].as_str().unwrap();
        let ticks = count(p, "loop_ticks").unwrap();
        let allocations = count(p, "loop_allocations")
            .unwrap_or_else(|| panic!("{name} did not count its allocations: {p}"));
        match name {
            "recorder" => {}
            "composer" => assert!(
                allocations <= COMPOSER_CONNECTION_ALLOCATIONS,
                "composer: {allocations} allocations over {ticks} ticks"
            ),
            _ => assert_eq!(allocations, 0, "{name}: {allocations} over {ticks} ticks"),
        }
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
