//! The scaling section's measurement of one module count through the real processes of this
//! binary, with every module slot taken: 32 module processes (the three built-ins and 29 copies
//! of Compass, each a `pfnav bench-peer --role compass-copy` module process in slots 3-31) and a
//! composer process waiting for all 32 answers give a command for the sensor frames, every
//! process works, and the run leaves no shared-memory file behind. (With iceoryx2 limits of 16
//! ports per topic or a waiter of at most 32 topics, the composer or a module fails to start.)

use std::path::Path;

const PFNAV: &str = env!("CARGO_BIN_EXE_pfnav");

#[test]
fn every_module_slot_answers_and_the_composer_commands() {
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
    let left: Vec<_> = ipc::runs_with_files()
        .into_iter()
        .filter(|run| !runs_before.contains(run))
        .collect();
    assert!(left.is_empty(), "runs left files: {left:?}");
}
