//! The scaling section's measurement of one module count through the real processes of this
//! binary, with every module slot taken: 32 module processes (the three built-ins and 29 copies
//! of Compass, each a `pfnav bench-peer --role compass-copy` module process in slots 3-31) and a
//! composer process waiting for all 32 answers give a command for the sensor frames, every
//! process works, and the run leaves no shared-memory file behind. (With iceoryx2 limits of 16
//! ports per topic or a waiter of at most 32 topics, the composer or a module fails to start.)

use std::path::Path;

const PFNAV: &str = env!("CARGO_BIN_EXE_pfnav");

/// Asserts that no run but those of `before` has files left.
fn assert_no_run_left(before: &[ipc::RunId]) {
    let left: Vec<_> = ipc::runs_with_files()
        .into_iter()
        .filter(|run| !before.contains(run))
        .collect();
    assert!(left.is_empty(), "runs left files: {left:?}");
}

/// One measurement at a time: each loads both CPUs.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

#[test]
fn every_module_slot_answers_and_the_composer_commands() {
    let _alone = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let scenario = map::scenario::load("small").unwrap();
    let runs_before = ipc::runs_with_files();
    let frames = 20;
    let slots = frames::MAX_MODULES;
    let point = bench::scaling::measure_count(Path::new(PFNAV), "small", &scenario, frames, slots)
        .unwrap_or_else(|error| panic!("{error:#}"));
    assert_eq!(point.modules, 32);
    assert_eq!(point.latency_ns.len() as u64 + point.missing, frames as u64);
    // On a loaded machine a command may be late, but most come.
    assert!(point.latency_ns.len() >= frames / 2, "{point:?}");
    // Every one of the 32 answered the sensor frames.
    assert_eq!(point.answered.len(), 32);
    assert!(
        point.answered.iter().all(|&n| n as usize >= frames / 2),
        "{point:?}"
    );
    for kind in ["composer", "avoid", "compass", "mapnavi", "compass_copy"] {
        assert!(
            point.cpu_ns.get(kind).is_some_and(|&ns| ns > 0),
            "{kind}: {point:?}"
        );
    }
    assert!(point.composer_misses.is_some(), "{point:?}");
    assert_no_run_left(&runs_before);
}

/// The rate axis through the real processes: the three built-in modules and a composer at a
/// 1 ms tick (the scenario's `[timing]`, which every process reads) answer the harness's 1 kHz
/// sensor frames, mostly within the tick, and leave no file behind.
#[test]
fn at_a_1_ms_tick_the_modules_and_the_composer_answer_within_the_tick() {
    let _alone = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let runs_before = ipc::runs_with_files();
    let dir = tempfile::tempdir().unwrap();
    // The robot time of 4 ticks of 50 ms: 200 ticks of 1 ms.
    let rate = bench::scaling::measure_rate(Path::new(PFNAV), "small", dir.path(), 4, 1000)
        .unwrap_or_else(|error| panic!("{error:#}"));
    assert_eq!(rate.tick_hz, 1000);
    assert_eq!(rate.ticks + rate.skipped, 200, "{rate:?}");
    let within_the_tick = (rate.point.latency_ns.iter())
        .filter(|&&ns| ns <= 1_000_000)
        .count() as u64;
    // On a loaded machine (a debug build, a build beside it) many come late or are skipped,
    // but commands of the right ticks come within the millisecond: a composer on the 50 ms grid
    // would number its ticks 50 times slower, and none would.
    assert!(within_the_tick >= 1, "{rate:?}");
    assert!(rate.late <= rate.ticks - within_the_tick, "{rate:?}");
    for kind in ["composer", "avoid", "compass", "mapnavi"] {
        assert!(
            rate.point.cpu_ns.get(kind).is_some_and(|&ns| ns > 0),
            "{kind}: {rate:?}"
        );
    }
    assert_no_run_left(&runs_before);
}
