//! Typed topics: each topic of a run with the frame type it carries, so that a port opened with
//! the wrong payload does not compile.
//!
//! iceoryx2 checks a service's payload type only when a port opens (a second type on one
//! service is refused then, at run time, in whichever process came second). A [`TypedTopic`]
//! moves the check to the compiler: [`crate::IpcNode::publisher`], [`crate::IpcNode::subscriber`]
//! and [`crate::IpcNode::recording_subscriber`] take one and open a port of its frame type. The
//! constants below are the one list of which frame flows on which topic; the untyped
//! [`Topic`] still names services, QoS, waiters and listings.
//!
//! A wrong payload is refused when the code is compiled:
//!
//! ```compile_fail
//! use frames::SensorFrame;
//! use ipc::{IpcNode, RunId, topics};
//!
//! let node = IpcNode::create(&RunId::fresh(), "wrong-payload").unwrap();
//! // The command topic carries MotorCommands, not sensor frames.
//! let _publisher = node.publisher::<SensorFrame>(topics::COMMAND);
//! ```
//!
//! while the topic's own frame type compiles:
//!
//! ```no_run
//! use frames::MotorCommand;
//! use ipc::{IpcNode, RunId, topics};
//!
//! let node = IpcNode::create(&RunId::fresh(), "right-payload").unwrap();
//! let _publisher = node.publisher::<MotorCommand>(topics::COMMAND);
//! ```

use crate::frame::Frame;
use crate::names::Topic;
use frames::{
    ActiveSetFrame, ComposedFrame, MissionEventFrame, ModuleControlFrame, ModuleId, MotorCommand,
    NodeStatusFrame, PoseFrame, PotentialFrame, RecordProgressFrame, RestartReplyFrame,
    RestartRequestFrame, RunNoticeFrame, SensorFrame,
};
use iceoryx2::prelude::ZeroCopySend;
use std::fmt;
use std::hash::{Hash, Hasher};
use std::marker::PhantomData;

/// A topic together with the frame type `T` it carries: a `Copy` wrapper of the untyped
/// [`Topic`]. Take one from the constants of this module (or [`potential`]); a port opened
/// through it has that frame type or does not compile.
///
/// `PhantomData<fn() -> T>` makes it `Copy`, `Send` and `Sync` whatever `T` is: it holds no `T`.
pub struct TypedTopic<T> {
    topic: Topic,
    frame: PhantomData<fn() -> T>,
}

impl<T> TypedTopic<T> {
    /// `topic`, declared to carry `T`. Only this module's constants pair a run's topics with
    /// their frames; elsewhere this is for a benchmark or a test that puts frames of its own
    /// choosing on a topic of a run of its own (the transport bench's pongs, ipc's test that a
    /// service refuses a second frame type). iceoryx2 still refuses, at run time, a port whose
    /// type differs from the service's.
    pub const fn carrying(topic: Topic) -> Self {
        Self {
            topic,
            frame: PhantomData,
        }
    }

    /// The untyped topic: its services' names, QoS, waiters.
    pub const fn topic(self) -> Topic {
        self.topic
    }
}

impl<T: Frame> TypedTopic<T> {
    /// The type name of the frames (`pfnav.SensorFrame.v2`), as iceoryx2 compares it when a
    /// port opens.
    pub fn frame_type_name(self) -> &'static str {
        type_name_of::<T>()
    }
}

impl<T> Clone for TypedTopic<T> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<T> Copy for TypedTopic<T> {}

impl<T> PartialEq for TypedTopic<T> {
    fn eq(&self, other: &Self) -> bool {
        self.topic == other.topic
    }
}

impl<T> Eq for TypedTopic<T> {}

impl<T> Hash for TypedTopic<T> {
    fn hash<H: Hasher>(&self, state: &mut H) {
        self.topic.hash(state);
    }
}

impl<T> fmt::Debug for TypedTopic<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}<{}>", self.topic, std::any::type_name::<T>())
    }
}

impl<T> From<TypedTopic<T>> for Topic {
    fn from(typed: TypedTopic<T>) -> Self {
        typed.topic
    }
}

/// The type name iceoryx2 knows `T` by.
fn type_name_of<T: ZeroCopySend>() -> &'static str {
    // SAFETY: `type_name` returns the static name the derive attached (every frame's
    // `#[type_name(...)]`); it reads nothing and has no precondition.
    unsafe { <T as ZeroCopySend>::type_name() }
}

/// Module `module`'s potential topic: its `PotentialFrame`s.
pub const fn potential(module: ModuleId) -> TypedTopic<PotentialFrame> {
    TypedTopic::carrying(Topic::Potential(module))
}

/// Code generic over a topic's frame type, handed the typed topic by [`Topic::visit`]: for a
/// process that handles topics it is told at run time (the bridge between hosts carries the
/// topics its command line names, each as its own frame type).
pub trait TopicVisitor {
    /// What the visit gives.
    type Output;
    /// Called with the typed topic.
    fn visit<T: Frame>(self, topic: TypedTopic<T>) -> Self::Output;
}

/// The constants, each a unit variant of [`Topic`] with its frame type, [`Topic::visit`] and
/// [`Topic::frame_type_name`] from the same table, so the two cannot disagree; the match there
/// lists every variant, so a new topic does not compile until it is in the table.
macro_rules! typed_topics {
    ($($(#[$doc:meta])* $name:ident = $variant:ident: $frame:ty;)*) => {
        $(
            $(#[$doc])*
            pub const $name: TypedTopic<$frame> = TypedTopic::carrying(Topic::$variant);
        )*

        impl Topic {
            /// Calls `visitor` with this topic as the typed topic of its frame type.
            pub fn visit<V: TopicVisitor>(self, visitor: V) -> V::Output {
                match self {
                    $(Topic::$variant => visitor.visit($name),)*
                    Topic::Potential(module) => visitor.visit(potential(module)),
                }
            }

            /// The type name of the frames this topic carries (`pfnav.SensorFrame.v2`): its
            /// typed topic's ([`TypedTopic::frame_type_name`]).
            pub fn frame_type_name(self) -> &'static str {
                match self {
                    $(Topic::$variant => $name.frame_type_name(),)*
                    Topic::Potential(module) => potential(module).frame_type_name(),
                }
            }
        }
    };
}

typed_topics! {
    /// The driver's `SensorFrame`s.
    SENSORS = Sensors: SensorFrame;
    /// The composer's `MotorCommand`s.
    COMMAND = Command: MotorCommand;
    /// The supervisor's `ActiveSetFrame`s.
    ACTIVE_SET = ActiveSet: ActiveSetFrame;
    /// The supervisor's `ModuleControlFrame`s.
    CONTROL = Control: ModuleControlFrame;
    /// The modules' `MissionEventFrame`s.
    EVENTS = Events: MissionEventFrame;
    /// The simulated robot's true `PoseFrame`s.
    POSE = Pose: PoseFrame;
    /// Every process's `NodeStatusFrame`s.
    STATUS = Status: NodeStatusFrame;
    /// `RestartRequestFrame`s to the supervisor.
    RESTART_REQUESTS = RestartRequests: RestartRequestFrame;
    /// The supervisor's `RestartReplyFrame`s.
    RESTART_REPLIES = RestartReplies: RestartReplyFrame;
    /// The composer's `ComposedFrame`s.
    COMPOSED = Composed: ComposedFrame;
    /// The supervisor's `RunNoticeFrame`s.
    NOTICES = Notices: RunNoticeFrame;
    /// The recorder's `RecordProgressFrame`s.
    RECORD_PROGRESS = RecordProgress: RecordProgressFrame;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_visit_hands_over_the_typed_topic_of_the_topics_frame_type() {
        struct Named;
        impl TopicVisitor for Named {
            type Output = (Topic, &'static str, usize);
            fn visit<T: Frame>(self, topic: TypedTopic<T>) -> Self::Output {
                (
                    topic.topic(),
                    topic.frame_type_name(),
                    std::mem::size_of::<T>(),
                )
            }
        }
        for topic in Topic::all() {
            let (visited, name, _) = topic.visit(Named);
            assert_eq!(visited, topic);
            assert_eq!(name, topic.frame_type_name());
        }
        assert_eq!(
            Topic::Sensors.visit(Named).2,
            std::mem::size_of::<SensorFrame>()
        );
        assert_eq!(
            Topic::Potential(ModuleId(3)).visit(Named).2,
            std::mem::size_of::<PotentialFrame>()
        );
    }

    #[test]
    fn every_topic_names_the_frame_type_of_its_typed_topic() {
        assert_eq!(SENSORS.topic(), Topic::Sensors);
        assert_eq!(Topic::from(COMMAND), Topic::Command);
        assert_eq!(Topic::Sensors.frame_type_name(), "pfnav.SensorFrame.v2");
        assert_eq!(Topic::Command.frame_type_name(), "pfnav.MotorCommand.v1");
        assert_eq!(
            Topic::Potential(ModuleId(5)).frame_type_name(),
            potential(ModuleId(5)).frame_type_name()
        );
        assert_eq!(
            potential(ModuleId::AVOID).topic(),
            Topic::Potential(ModuleId::AVOID)
        );
        // Each frame type is on one topic (or on every module's potential topic).
        let mut by_type = std::collections::HashMap::new();
        for topic in Topic::all() {
            let name = topic.frame_type_name();
            assert!(name.starts_with("pfnav."), "{topic:?}: {name}");
            by_type.entry(name).or_insert_with(Vec::new).push(topic);
        }
        for (name, topics) in by_type {
            assert!(
                topics.len() == 1 || topics.iter().all(|t| matches!(t, Topic::Potential(_))),
                "{name} is on {topics:?}"
            );
        }
    }
}
