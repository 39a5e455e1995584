//! Error types of the iceoryx2 layer, one small enum per operation.
//!
//! Errors of the hot path ([`PublishError`], [`WaitError`]) are `Copy` and never allocate, so a
//! periodic loop can count them without building strings.
//!
//! [`PrivateRootError`] is defined with the checks of the private root directory that raise it
//! (module `root_dir`, which must not depend on this one) and gathered here with the others.

use iceoryx2::node::{NodeCreationFailure, NodeListFailure};
use iceoryx2::port::listener::{ListenerCreateError, ListenerWaitError};
use iceoryx2::port::notifier::{NotifierCreateError, NotifierNotifyError};
use iceoryx2::port::publisher::PublisherCreateError;
use iceoryx2::port::subscriber::SubscriberCreateError;
use iceoryx2::port::{LoanError, SendError};
use iceoryx2::service::builder::event::EventOpenOrCreateError;
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenOrCreateError;

pub use crate::root_dir::PrivateRootError;

/// Why a node could not be created.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// The node name is not a valid iceoryx2 node name (empty or over 128 bytes).
    #[error("invalid node name {0:?}")]
    InvalidName(String),
    /// The user's private iceoryx2 root directory could not be made or is not private.
    #[error(transparent)]
    PrivateRoot(#[from] PrivateRootError),
    /// iceoryx2 refused to create the node.
    #[error("cannot create node {name:?}: {source:?}")]
    Create {
        /// The node's name.
        name: String,
        /// iceoryx2's reason.
        source: NodeCreationFailure,
    },
}

/// Why a service or one of its ports could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    /// The service name is not a valid iceoryx2 service name.
    #[error("invalid service name {0:?}")]
    InvalidServiceName(String),
    /// The publish-subscribe service could not be opened or created (for instance
    /// `IncompatibleTypes` when another process was built with another frame layout).
    #[error("cannot open publish-subscribe service {service:?}: {source:?}")]
    PublishSubscribe {
        /// The service name.
        service: String,
        /// iceoryx2's reason.
        source: PublishSubscribeOpenOrCreateError,
    },
    /// The event service could not be opened or created.
    #[error("cannot open event service {service:?}: {source:?}")]
    Event {
        /// The service name.
        service: String,
        /// iceoryx2's reason.
        source: EventOpenOrCreateError,
    },
    /// The publisher could not be created (for instance: the service's publisher limit is reached
    /// by ports of dead processes not yet cleaned up).
    #[error("cannot create a publisher on {service:?}: {source:?}")]
    Publisher {
        /// The service name.
        service: String,
        /// iceoryx2's reason.
        source: PublisherCreateError,
    },
    /// The subscriber could not be created.
    #[error("cannot create a subscriber on {service:?}: {source:?}")]
    Subscriber {
        /// The service name.
        service: String,
        /// iceoryx2's reason.
        source: SubscriberCreateError,
    },
    /// The notifier could not be created.
    #[error("cannot create a notifier on {service:?}: {source:?}")]
    Notifier {
        /// The service name.
        service: String,
        /// iceoryx2's reason.
        source: NotifierCreateError,
    },
    /// The listener could not be created.
    #[error("cannot create a listener on {service:?}: {source:?}")]
    Listener {
        /// The service name.
        service: String,
        /// iceoryx2's reason.
        source: ListenerCreateError,
    },
    /// A waiter's epoll instance could not be created, or a listener added to it (the OS error
    /// number).
    #[error("cannot set up a waiter's epoll: {}", std::io::Error::from_raw_os_error(*.0))]
    Epoll(i32),
    /// A waiter was asked to watch no topic, or more than [`crate::MAX_WAIT_TOPICS`].
    #[error("a waiter watches 1 to {max} topics, {requested} were given", max = crate::MAX_WAIT_TOPICS)]
    WaitTopicCount {
        /// How many topics were given.
        requested: usize,
    },
}

/// Why a frame could not be published.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PublishError {
    /// No sample could be loaned from the publisher's shared memory.
    #[error("cannot loan a sample: {0:?}")]
    Loan(LoanError),
    /// The sample could not be delivered.
    #[error("cannot send the sample: {0:?}")]
    Send(SendError),
    /// The frame was sent but the readers could not be notified: blocked readers do not wake
    /// until the next frame.
    #[error("frame sent, but notifying readers failed: {0:?}")]
    Notify(NotifierNotifyError),
}

/// Why a wait failed (a timeout or a termination request is not a failure, see
/// [`crate::WaitOutcome`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum WaitError {
    /// `epoll_wait` failed (the OS error number).
    #[error("waiting failed: {}", std::io::Error::from_raw_os_error(*.0))]
    Epoll(i32),
    /// Draining a listener's notifications failed.
    #[error("cannot drain a listener: {0:?}")]
    Drain(ListenerWaitError),
}

/// Why a run's resources could not be removed.
#[derive(Debug, thiserror::Error)]
pub enum CleanupError {
    /// iceoryx2 could not list the run's nodes.
    #[error("cannot list the nodes of the run: {0:?}")]
    ListNodes(NodeListFailure),
    /// Processes of the run are still alive: removing their files would break them.
    #[error("{alive} node(s) of the run are still alive")]
    RunStillAlive {
        /// How many live nodes were found.
        alive: usize,
    },
    /// A directory could not be read or a file could not be removed.
    #[error("cannot remove {path}: {source}")]
    Io {
        /// The file or directory.
        path: std::path::PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
}
