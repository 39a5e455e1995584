//! pfnav's iceoryx2 layer and real-time helpers: every process of a run talks through this crate.
//!
//! It names services (`pfnav/<run-id>/<topic>`, one function: [`service_name`]), isolates each
//! run's shared-memory files under its own iceoryx2 prefix ([`run_config`]) and each user's in a
//! private root directory (0700, [`private_root`]) with every file 0600 or 0400 ([`PrivateIpc`]:
//! no world-writable management segment in `/dev/shm`), opens every service with one "latest
//! frame only" QoS for both sides ([`QOS`]), pairs each topic with the frame type it carries
//! ([`topics`]: a port of the wrong frame type does not compile), and wraps the ports in typed
//! helpers: [`Publisher::publish`] writes a frame and wakes readers, [`Subscriber::latest`] copies
//! out the newest frame, [`Waiter`] blocks on new frames of several topics and ends on SIGTERM. It
//! also cleans up after dead processes ([`cleanup_dead_nodes`], [`remove_run_resources`]) and sets
//! up real-time execution ([`set_fifo_priority`], [`lock_memory`], [`set_affinity`],
//! [`PeriodicTimer`]).
//!
//! This crate knows frames only as `Copy` payloads and topics by their names and frame types: it
//! knows nothing of behaviours, composition or the mission.
//!
//! # Examples
//!
//! A publisher and a subscriber in one process, under a run of their own:
//!
//! ```
//! use frames::{DirectionGrid, ModuleId, PotentialFrame};
//! use ipc::{IpcNode, RunId, WaitOutcome, topics};
//! use std::time::Duration;
//!
//! let run = RunId::fresh();
//! {
//!     let node = IpcNode::create(&run, "doc-example").unwrap();
//!     let topic = topics::potential(ModuleId::AVOID);
//!     let publisher = node.publisher::<PotentialFrame>(topic).unwrap();
//!     let subscriber = node.subscriber(topic).unwrap();
//!     let waiter = node.waiter(&[topic.topic()]).unwrap();
//!
//!     let mut frame = PotentialFrame::empty(ModuleId::AVOID, DirectionGrid::paper());
//!     frame.header.tick = 7;
//!     publisher.publish(&frame).unwrap();
//!
//!     assert!(matches!(waiter.wait(Duration::from_secs(5)).unwrap(), WaitOutcome::Ready(_)));
//!     assert_eq!(subscriber.latest().map(|f| f.header.tick), Some(7));
//!     assert_eq!(subscriber.latest(), None);
//! }
//! // Every process of the run has ended: remove what is left of it.
//! ipc::remove_run_resources(&run).unwrap();
//! assert!(ipc::run_files(&run).is_empty());
//! ```

mod alloc_count;
mod bytes;
mod cleanup;
mod error;
mod frame;
mod isolation;
mod listing;
mod log;
mod names;
mod node;
mod pooled_rc;
mod port;
mod root_dir;
mod rt;
mod run_id;
mod service;
mod spin;
mod timer;
pub mod topics;
mod waiter;

pub use alloc_count::{CountingAllocator, allocation_count};
pub use bytes::{BytePublisher, ByteSubscriber};
pub use cleanup::{
    DEAD_NODE_CLEANUP_DEADLINE, RemovedResources, SHM_DIR, STALE_EMPTY_AGE, cleanup_dead_nodes,
    remove_run_resources, run_files, runs_with_files,
};
pub use error::{CleanupError, NodeError, OpenError, PrivateRootError, PublishError, WaitError};
pub use frame::Frame;
pub use isolation::{resource_prefix, run_config};
pub use listing::{ListError, LiveNode, RunService, live_nodes, run_services};
pub use log::set_iceoryx2_log_level;
pub use names::{EVENT_SUFFIX, SERVICE_PREFIX, ServiceKind, Topic, service_name};
pub use node::IpcNode;
pub use pooled_rc::PooledRc;
pub use port::{
    ANSWER_ANY_SLOT, ANSWER_EVENT_ID_MAX, COMPOSED_QOS, Connect, PublishStamps, Publisher, QOS,
    Qos, RECORDED_QOS, RECORDER_BUFFER, Subscriber, answer_event_id, answers_service_name,
    connect_all, open_data_service, open_event_service, qos_of,
};
pub use root_dir::{
    FALLBACK_PARENT, LEGACY_FALLBACK_PARENT, ROOT_IN_RUNTIME_DIR, effective_uid,
    ensure_private_dir, fallback_root, legacy_fallback_root, private_root, private_roots, root_for,
};
pub use rt::{
    MIN_SLICE_NS, RtError, allowed_cpus, ignore_file_size_signal, lock_memory, monotonic_ns,
    normal_slice_ns, realtime_ns, set_affinity, set_fifo_priority, set_normal_slice,
    set_parent_death_signal,
};
pub use run_id::{MAX_RUN_ID_LEN, RunId, RunIdError};
pub use service::PrivateIpc;
pub use spin::Spin;
pub use timer::{PeriodicTimer, Wake, first_index_from, grid_step, sleep_until_ns};
pub use topics::{TopicVisitor, TypedTopic};
pub use waiter::{
    AnswerListener, Answers, MAX_WAIT_TOPICS, ReadySet, WaitOutcome, Waiter, termination_requested,
};

/// The iceoryx2 config type, for callers of [`cleanup_dead_nodes`].
pub use iceoryx2::config::Config;
