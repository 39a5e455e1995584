//! Shared helpers of the ipc integration tests: a run of its own per test, removed afterwards
//! with a check that nothing of it is left in /dev/shm or the private root.

#![allow(dead_code)]

use frames::{DirectionGrid, ModuleId, PotentialFrame};
use ipc::RunId;

/// Runs `body` in a fresh run, then removes the run's resources and asserts none are left.
/// Every node of the run must be dropped by the end of `body`.
pub fn in_fresh_run(body: impl FnOnce(&RunId)) {
    let run = RunId::fresh();
    body(&run);
    remove_and_check(&run);
}

/// Removes `run`'s resources and asserts nothing of it remains.
pub fn remove_and_check(run: &RunId) {
    ipc::remove_run_resources(run).unwrap();
    let left = ipc::run_files(run);
    assert!(left.is_empty(), "files of run {run} left behind: {left:?}");
}

/// A potential frame of the Avoid module answering `tick`.
pub fn potential(tick: u64) -> PotentialFrame {
    let mut frame = PotentialFrame::empty(ModuleId::AVOID, DirectionGrid::paper());
    frame.header.tick = tick;
    frame.pf_mut()[4] = 0.5;
    frame
}
