//! A process's iceoryx2 node inside one run, and the factory of its ports.

use crate::error::{NodeError, OpenError};
use crate::frame::Frame;
use crate::names::Topic;
use crate::port::{Publisher, Subscriber};
use crate::run_id::RunId;
use crate::service::PrivateIpc;
use crate::topics::TypedTopic;
use crate::waiter::{AnswerListener, Waiter, note_termination, termination_requested};
use iceoryx2::node::{Node, NodeBuilder};
use iceoryx2::prelude::{NodeName, SignalHandlingMode};
use std::time::Duration;

/// One process's membership in a run: an iceoryx2 node created with the run's config
/// ([`crate::run_config`]), which every port of the process is opened from.
///
/// Creating or dropping a node removes no dead node's resources (the run's config turns
/// iceoryx2's own cleanup off, see [`crate::run_config`]): the supervisor removes a dead
/// process's with [`IpcNode::cleanup_dead_nodes`] once it has started the next generation.
///
/// Every file the node makes is its user's alone: the node is a [`PrivateIpc`] node in the
/// user's private root directory, which [`IpcNode::create`] makes (0700) and checks first.
#[derive(Debug)]
pub struct IpcNode {
    node: Node<PrivateIpc>,
    run: RunId,
}

impl IpcNode {
    /// Creates the node `name` (for example the process role, `composer`) in run `run`.
    ///
    /// First makes the user's private root directory (see [`crate::private_root`]) and refuses
    /// with [`NodeError::PrivateRoot`] (naming the directory, its owner and its mode) when it is
    /// another user's or others can write it. After iceoryx2 has made the node, takes the group
    /// and other bits off the two things iceoryx2 makes with them: the run's management
    /// segment and the node's directory (both already unreachable inside the private root).
    pub fn create(run: &RunId, name: &str) -> Result<Self, NodeError> {
        Self::create_in(run, name, &crate::private_root())
    }

    /// [`IpcNode::create`] under the iceoryx2 root `root` instead of this process's
    /// [`crate::private_root`]: for a process that joins a run started with another
    /// `XDG_RUNTIME_DIR` (a test watching the runs it started in a root of their own). `root`
    /// is made and checked as the private root is.
    pub fn create_in(run: &RunId, name: &str, root: &std::path::Path) -> Result<Self, NodeError> {
        let node_name = NodeName::new(name).map_err(|_| NodeError::InvalidName(name.to_owned()))?;
        let config = crate::isolation::run_config_in(run, root);
        crate::root_dir::prepare(&config)?;
        let node = NodeBuilder::new()
            .name(&node_name)
            .config(&config)
            .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
            .create::<PrivateIpc>()
            .map_err(|source| NodeError::Create {
                name: name.to_owned(),
                source,
            })?;
        crate::root_dir::tighten_after_node_creation(&config, node.id().value());
        Ok(Self {
            node,
            run: run.clone(),
        })
    }

    /// The run this node belongs to.
    pub fn run(&self) -> &RunId {
        &self.run
    }

    /// The iceoryx2 node, for what this layer does not wrap.
    pub fn node(&self) -> &Node<PrivateIpc> {
        &self.node
    }

    /// A publisher of `T` frames on `topic`: the topic's own frame type, or it does not compile
    /// (see [`crate::topics`]).
    pub fn publisher<T: Frame>(&self, topic: TypedTopic<T>) -> Result<Publisher<T>, OpenError> {
        Publisher::open(&self.node, &self.run, topic)
    }

    /// A subscriber to `T` frames on `topic`, the topic's own frame type.
    pub fn subscriber<T: Frame>(&self, topic: TypedTopic<T>) -> Result<Subscriber<T>, OpenError> {
        Subscriber::open(&self.node, &self.run, topic)
    }

    /// A recorder's subscriber to `T` frames on `topic` (see [`Subscriber::open_recording`]),
    /// the topic's own frame type.
    pub fn recording_subscriber<T: Frame>(
        &self,
        topic: TypedTopic<T>,
    ) -> Result<Subscriber<T>, OpenError> {
        Subscriber::open_recording(&self.node, &self.run, topic)
    }

    /// A waiter that blocks until a frame arrives on any of `topics`.
    pub fn waiter(&self, topics: &[Topic]) -> Result<Waiter, OpenError> {
        Waiter::open(&self.node, &self.run, topics)
    }

    /// A listener woken by every module's potential frame (see [`AnswerListener`]).
    pub fn answer_listener(&self) -> Result<AnswerListener, OpenError> {
        AnswerListener::open(&self.node, &self.run)
    }

    /// Removes the resources of the run's dead nodes; returns how many nodes were removed.
    pub fn cleanup_dead_nodes(&self) -> usize {
        crate::cleanup::cleanup_dead_nodes(self.node.config())
    }

    /// Whether SIGTERM or SIGINT was received, for loops that never block in a [`Waiter`] (such
    /// as a [`crate::PeriodicTimer`] loop).
    ///
    /// The first call installs iceoryx2's handler for those signals: from then on they no longer
    /// end the process, so the loop must call this every cycle and end when it returns true.
    pub fn termination_requested(&self) -> bool {
        if termination_requested() {
            return true;
        }
        // A zero-length wait only checks iceoryx2's record of a termination signal.
        match self.node.wait(Duration::ZERO) {
            Ok(()) => false,
            Err(_) => {
                note_termination();
                true
            }
        }
    }
}
