//! Service names: the one place that turns a run id and a topic into an iceoryx2 service name.
//!
//! Every topic has two services: the publish-subscribe service carrying the frames
//! (`pfnav/<run-id>/<topic>`) and the event service a writer notifies after each frame so that
//! readers can block instead of polling (`pfnav/<run-id>/<topic>/notify`).

use crate::run_id::RunId;
use frames::{MAX_MODULES, ModuleId};

/// First segment of every service name of pfnav.
pub const SERVICE_PREFIX: &str = "pfnav";

/// Last segment appended to a topic's path to name its event service.
pub const EVENT_SUFFIX: &str = "notify";

/// What flows on a service: the frames of one writer role.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Topic {
    /// `SensorFrame`s from the driver.
    Sensors,
    /// One behaviour module's `PotentialFrame`s.
    Potential(ModuleId),
    /// The composer's `MotorCommand`s.
    Command,
    /// The supervisor's `ActiveSetFrame`s.
    ActiveSet,
    /// The supervisor's `ModuleControlFrame`s.
    Control,
    /// `MissionEventFrame`s.
    Events,
    /// The simulated robot's true `PoseFrame`s (driver-sim only).
    Pose,
    /// Every process's `NodeStatusFrame`s, read by the supervisor.
    Status,
    /// `RestartRequestFrame`s to the supervisor (`pfnav restart`).
    RestartRequests,
    /// The supervisor's `RestartReplyFrame`s.
    RestartReplies,
    /// The composer's `ComposedFrame`s: what it composed each tick, for the recorder and viewers.
    Composed,
    /// The supervisor's `RunNoticeFrame`s: events handled, restarts, the end of the run.
    Notices,
    /// The recorder's `RecordProgressFrame`s.
    RecordProgress,
}

impl Topic {
    /// Every topic a run may have, in a fixed order: the run's own, then one potential topic
    /// per module slot.
    pub fn all() -> Vec<Topic> {
        let mut topics = vec![
            Self::Sensors,
            Self::Command,
            Self::ActiveSet,
            Self::Control,
            Self::Events,
            Self::Pose,
            Self::Status,
            Self::RestartRequests,
            Self::RestartReplies,
            Self::Composed,
            Self::Notices,
            Self::RecordProgress,
        ];
        topics.extend((0..MAX_MODULES as u8).map(|m| Self::Potential(ModuleId(m))));
        // A new topic must be listed above: without it this match does not compile.
        let _listed = |topic: Topic| match topic {
            Self::Sensors
            | Self::Command
            | Self::ActiveSet
            | Self::Control
            | Self::Events
            | Self::Pose
            | Self::Status
            | Self::RestartRequests
            | Self::RestartReplies
            | Self::Composed
            | Self::Notices
            | Self::RecordProgress
            | Self::Potential(_) => {}
        };
        topics
    }

    /// Whether a recorder records every frame of this topic (it then has
    /// [`crate::RECORDED_QOS`]).
    pub fn is_recorded(self) -> bool {
        matches!(
            self,
            Self::Composed | Self::Sensors | Self::Pose | Self::Notices
        )
    }

    /// The topic whose [`Topic::path`] is `path`, if any.
    pub fn from_path(path: &str) -> Option<Topic> {
        Self::all().into_iter().find(|topic| topic.path() == path)
    }

    /// The topic's path below the run, e.g. `sensors` or `module/avoid/potential`.
    pub fn path(self) -> String {
        match self {
            Self::Sensors => "sensors".to_owned(),
            Self::Potential(module) => match module.name() {
                // An id past the slots has no name of its own: its number tells it apart.
                "module" => format!("module/module{}/potential", module.0),
                name => format!("module/{name}/potential"),
            },
            Self::Command => "command".to_owned(),
            Self::ActiveSet => "active-set".to_owned(),
            Self::Control => "control".to_owned(),
            Self::Events => "events".to_owned(),
            Self::Pose => "pose".to_owned(),
            Self::Status => "status".to_owned(),
            Self::RestartRequests => "restart/request".to_owned(),
            Self::RestartReplies => "restart/reply".to_owned(),
            Self::Composed => "composed".to_owned(),
            Self::Notices => "notices".to_owned(),
            Self::RecordProgress => "record/progress".to_owned(),
        }
    }
}

/// Which of a topic's two services.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ServiceKind {
    /// The publish-subscribe service carrying the frames.
    Data,
    /// The event service notified after every frame.
    Event,
}

/// The iceoryx2 service name of `topic`'s `kind` service in run `run`:
/// `pfnav/<run-id>/<topic>` or `pfnav/<run-id>/<topic>/notify`.
pub fn service_name(run: &RunId, topic: Topic, kind: ServiceKind) -> String {
    let data = format!("{SERVICE_PREFIX}/{run}/{}", topic.path());
    match kind {
        ServiceKind::Data => data,
        ServiceKind::Event => format!("{data}/{EVENT_SUFFIX}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_topic_is_found_by_its_path_and_nothing_else_is() {
        for topic in Topic::all() {
            assert_eq!(Topic::from_path(&topic.path()), Some(topic));
        }
        assert_eq!(Topic::from_path("module/module32/potential"), None);
        assert_eq!(Topic::from_path("sensors/"), None);
        assert_eq!(Topic::from_path(""), None);
    }

    #[test]
    fn service_names_follow_prefix_run_topic() {
        let run = RunId::new("r42").unwrap();
        let cases = [
            (Topic::Sensors, ServiceKind::Data, "pfnav/r42/sensors"),
            (
                Topic::Sensors,
                ServiceKind::Event,
                "pfnav/r42/sensors/notify",
            ),
            (
                Topic::Potential(ModuleId::AVOID),
                ServiceKind::Data,
                "pfnav/r42/module/avoid/potential",
            ),
            (
                Topic::Potential(ModuleId::MAPNAVI),
                ServiceKind::Event,
                "pfnav/r42/module/mapnavi/potential/notify",
            ),
            (
                Topic::Potential(ModuleId(5)),
                ServiceKind::Data,
                "pfnav/r42/module/module5/potential",
            ),
            (Topic::Command, ServiceKind::Data, "pfnav/r42/command"),
            (Topic::ActiveSet, ServiceKind::Data, "pfnav/r42/active-set"),
            (Topic::Control, ServiceKind::Data, "pfnav/r42/control"),
            (Topic::Events, ServiceKind::Data, "pfnav/r42/events"),
            (Topic::Pose, ServiceKind::Event, "pfnav/r42/pose/notify"),
            (
                Topic::RestartRequests,
                ServiceKind::Data,
                "pfnav/r42/restart/request",
            ),
            (
                Topic::RestartReplies,
                ServiceKind::Event,
                "pfnav/r42/restart/reply/notify",
            ),
        ];
        for (topic, kind, expected) in cases {
            assert_eq!(service_name(&run, topic, kind), expected);
        }
    }

    #[test]
    fn every_topic_and_kind_has_its_own_name() {
        let run = RunId::new("r").unwrap();
        let mut names = std::collections::HashSet::new();
        for topic in Topic::all() {
            for kind in [ServiceKind::Data, ServiceKind::Event] {
                assert!(names.insert(service_name(&run, topic, kind)));
            }
        }
        assert_eq!(names.len(), 2 * Topic::all().len());
    }

    #[test]
    fn the_longest_run_id_still_gives_a_valid_iceoryx2_service_name() {
        let run = RunId::new(&"x".repeat(crate::run_id::MAX_RUN_ID_LEN)).unwrap();
        for topic in Topic::all() {
            let name = service_name(&run, topic, ServiceKind::Event);
            assert!(iceoryx2::prelude::ServiceName::new(&name).is_ok(), "{name}");
        }
    }
}
