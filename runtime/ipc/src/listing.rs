//! What iceoryx2 itself knows of a run, for the tools that watch one (`pfnav ps`, `pfnav topic
//! list`): its live nodes (name and pid) and its services (name and payload type). Both are
//! read from the run's files under the user's private roots; nothing here opens a port, so
//! listing never touches the run's traffic.

use crate::cleanup::own_roots;
use crate::isolation::run_config_in;
use crate::names::{EVENT_SUFFIX, SERVICE_PREFIX};
use crate::run_id::RunId;
use crate::service::PrivateIpc;
use iceoryx2::node::{Node, NodeListFailure, NodeState, NodeView};
use iceoryx2::prelude::CallbackProgression;
use iceoryx2::service::Service;
use iceoryx2::service::ServiceListError;
use iceoryx2::service::static_config::messaging_pattern::MessagingPattern;

/// A live iceoryx2 node of a run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LiveNode {
    /// The node's name (a process role and its generation, e.g. `avoid-1`, or `supervisor`).
    pub name: String,
    /// The pid of the process that owns it.
    pub pid: u32,
}

/// A publish-subscribe service of a run: one topic.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RunService {
    /// The topic's path below the run, e.g. `sensors` or `module/avoid/potential`.
    pub path: String,
    /// The payload's type name, e.g. `pfnav.SensorFrame.v2`.
    pub type_name: String,
    /// The payload's size, bytes.
    pub size: usize,
    /// Nodes that have the service open now.
    pub nodes: usize,
}

/// Why a run's nodes or services could not be listed.
#[derive(Debug, thiserror::Error)]
pub enum ListError {
    /// iceoryx2 could not list the run's nodes.
    #[error("cannot list the nodes of run {run}: {source:?}")]
    Nodes {
        /// The run.
        run: RunId,
        /// iceoryx2's reason.
        source: NodeListFailure,
    },
    /// iceoryx2 could not list the run's services.
    #[error("cannot list the services of run {run}: {source:?}")]
    Services {
        /// The run.
        run: RunId,
        /// iceoryx2's reason.
        source: ServiceListError,
    },
}

/// The live nodes of run `run`, in every private root of the user, in name order. Dead nodes
/// (a killed generation not cleaned up yet) are left out.
pub fn live_nodes(run: &RunId) -> Result<Vec<LiveNode>, ListError> {
    let mut nodes = Vec::new();
    for root in own_roots() {
        let config = run_config_in(run, &root);
        Node::<PrivateIpc>::list(&config, |state| {
            if let NodeState::Alive(view) = &state
                && let Some(details) = view.details()
            {
                nodes.push(LiveNode {
                    name: details.name().to_string(),
                    pid: u32::try_from(details.process_id().value()).unwrap_or(0),
                });
            }
            CallbackProgression::Continue
        })
        .map_err(|source| ListError::Nodes {
            run: run.clone(),
            source,
        })?;
    }
    nodes.sort_by(|a, b| (&a.name, a.pid).cmp(&(&b.name, b.pid)));
    Ok(nodes)
}

/// The publish-subscribe services (topics) of run `run`, in path order; the event service
/// beside each is left out.
pub fn run_services(run: &RunId) -> Result<Vec<RunService>, ListError> {
    let prefix = format!("{SERVICE_PREFIX}/{run}/");
    let event_suffix = format!("/{EVENT_SUFFIX}");
    let mut services = Vec::new();
    for root in own_roots() {
        let config = run_config_in(run, &root);
        PrivateIpc::list(&config, |service| {
            let name = service.static_details.name().to_string();
            if let (Some(path), MessagingPattern::PublishSubscribe(pubsub)) = (
                name.strip_prefix(&prefix),
                service.static_details.messaging_pattern(),
            ) && !path.ends_with(&event_suffix)
            {
                let payload = &pubsub.message_type_details().payload;
                services.push(RunService {
                    path: path.to_owned(),
                    type_name: payload.type_name().to_string(),
                    size: payload.size(),
                    nodes: service
                        .dynamic_details
                        .as_ref()
                        .map_or(0, |details| details.nodes.len()),
                });
            }
            CallbackProgression::Continue
        })
        .map_err(|source| ListError::Services {
            run: run.clone(),
            source,
        })?;
    }
    services.sort_by(|a, b| a.path.cmp(&b.path));
    services.dedup_by(|a, b| a.path == b.path);
    Ok(services)
}
