//! Watching a running system from outside (`pfnav ps`, `pfnav topic`, `pfnav top`): which runs
//! are going, what each process says of itself, what a run's topics carry.
//!
//! Everything here only reads: runs are found by their live supervisor
//! ([`crate::runs::live_runs`]), processes by iceoryx2's list of the run's live nodes
//! ([`ipc::live_nodes`]) joined by pid with the status frames the processes publish
//! (`NodeStatusFrame`, at least every 100 ms), topics by iceoryx2's list of the run's services
//! ([`ipc::run_services`]). An observer's subscribers have the run's one QoS (latest frame only,
//! safe overflow): a slow or stopped observer loses frames, it never holds a publisher back,
//! and nothing in the run waits for it. No `/proc` command line is read.
//!
//! The pieces: [`Observer`] (`observer.rs`) joins a run and takes a [`RunSnapshot`] of it (the
//! snapshot's types, serialised as they are for `--json`, in `snapshot.rs`); [`Describe`]
//! (`describe.rs`) renders every frame type on one line and as JSON; [`watch`] and
//! [`RateWindow`] (`topic.rs`) follow one topic for `pfnav topic echo|hz`; `fields.rs` shows
//! the fields that several of them share (names of processes and modules, the frame header).

mod describe;
mod fields;
mod observer;
mod snapshot;
mod topic;

pub use describe::Describe;
pub use observer::{Observer, SILENT_AFTER, STATUS_WINDOW};
pub use snapshot::{MissionView, ModulePf, ProcessRow, RunSnapshot};
pub use topic::{RateStats, RateWindow, TopicRow, WatchEnd, topic_of, topics, watch};

use crate::control::{RestartError, choose_run};
use crate::runs::live_runs;
use ipc::RunId;

/// The run to watch: `asked` if it is going, else the only run going; refuses when none is, or
/// several are and none was named (naming them).
pub fn choose(asked: Option<&str>) -> Result<RunId, RestartError> {
    choose_run(asked, live_runs())
}
