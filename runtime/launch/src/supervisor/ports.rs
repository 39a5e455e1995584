//! The supervisor's ports on the run ([`Ports`]): the subscribers and publishers it opens, how
//! it keeps their connections fresh, publishes notices and the mission (control, active set).

use super::remote::RemoteProcess;
use crate::node::Mode;
use frames::{
    ActiveSetFrame, MissionEventFrame, ModuleControlFrame, MotorCommand, NodeStatusFrame,
    PoseFrame, RestartReplyFrame, RestartRequestFrame, RunNoticeFrame,
};
use ipc::{IpcNode, Publisher, Subscriber, topics};
use map::scenario::Scenario;
use mission::mission::Mission;

pub(super) struct Ports {
    pub(super) events: Subscriber<MissionEventFrame>,
    pub(super) pose: Subscriber<PoseFrame>,
    pub(super) status: Subscriber<NodeStatusFrame>,
    pub(super) command: Subscriber<MotorCommand>,
    pub(super) control: Publisher<ModuleControlFrame>,
    pub(super) active: Publisher<ActiveSetFrame>,
    pub(super) potentials: Vec<(frames::ModuleId, Subscriber<frames::PotentialFrame>)>,
    pub(super) restart_requests: Subscriber<RestartRequestFrame>,
    pub(super) restart_replies: Publisher<RestartReplyFrame>,
    pub(super) notices: Publisher<RunNoticeFrame>,
    /// A launch over hosts, on the robot's host: the modules of the other hosts, whose status
    /// comes through the bridge.
    pub(super) elsewhere: std::cell::RefCell<Vec<RemoteProcess>>,
}

impl Ports {
    pub(super) fn open(node: &IpcNode, scenario: &Scenario) -> anyhow::Result<Self> {
        Ok(Self {
            events: node.subscriber(topics::EVENTS)?,
            pose: node.subscriber(topics::POSE)?,
            status: node.subscriber(topics::STATUS)?,
            command: node.subscriber(topics::COMMAND)?,
            control: node.publisher(topics::CONTROL)?,
            active: node.publisher(topics::ACTIVE_SET)?,
            potentials: scenario
                .module_sets
                .present()
                .iter()
                .map(|m| Ok((m, node.subscriber(topics::potential(m))?)))
                .collect::<anyhow::Result<_>>()?,
            restart_requests: node.subscriber(topics::RESTART_REQUESTS)?,
            restart_replies: node.publisher(topics::RESTART_REPLIES)?,
            notices: node.publisher(topics::NOTICES)?,
            elsewhere: std::cell::RefCell::new(Vec::new()),
        })
    }

    /// Brings every port's connections up to date: ports of processes that died are let go,
    /// those of their successors taken. A port does this by itself only when it sends or
    /// receives, and some of these do so seldom (control and the active set change with the
    /// mission's events): without this, each would hold the descriptors of dead peers until
    /// then. Allocates only when the set of peers changed. A failure (a peer still creating
    /// its port) is tried again on the next call.
    pub(super) fn refresh_connections(&self) {
        let _ = self.events.update_connections();
        let _ = self.pose.update_connections();
        let _ = self.status.update_connections();
        let _ = self.command.update_connections();
        let _ = self.control.update_connections();
        let _ = self.active.update_connections();
        for (_, potential) in &self.potentials {
            let _ = potential.update_connections();
        }
        let _ = self.restart_requests.update_connections();
        let _ = self.restart_replies.update_connections();
        let _ = self.notices.update_connections();
    }

    /// Publishes a notice for the observers (recorder, bridge), numbered in order. A lost one
    /// is the observers' loss only: never an error of the run.
    pub(super) fn notice(&self, mut notice: RunNoticeFrame, sequence: &mut u64) {
        notice.header.sequence = *sequence;
        notice.header.stamp_ns = ipc::monotonic_ns();
        *sequence += 1;
        let _ = self.notices.publish(&notice);
    }
}

/// Publishes module control, then the active set: the order lockstep relies on (a process that
/// sees the new set also sees the new control).
pub(super) fn publish_mission(
    ports: &Ports,
    mission: &Mission,
    mode: Mode,
    start_ns: u64,
) -> anyhow::Result<()> {
    ports.control.publish(mission.control())?;
    let mut set = *mission.active_set();
    set.header.stamp_ns = match mode {
        Mode::Realtime => start_ns,
        Mode::Lockstep => 0,
    };
    ports.active.publish(&set)?;
    Ok(())
}
