//! Typed ports over one topic: [`Publisher`] writes a frame and wakes the topic's readers,
//! [`Subscriber`] reads the newest frame; each opens on a [`TypedTopic`] of its frame type. Both sides open their services through
//! [`open_data_service`] and [`open_event_service`], the only place that states the QoS.
//!
//! QoS, "latest frame only": a subscriber buffers one frame per publisher and the publisher
//! overwrites it (safe overflow), so a slow or dead reader never blocks a writer; a history of one
//! frame lets a restarted reader get the last frame as soon as the writer sends or calls
//! [`Publisher::update_connections`].

use crate::error::{OpenError, PublishError};
use crate::frame::Frame;
use crate::names::{EVENT_SUFFIX, SERVICE_PREFIX, ServiceKind, Topic, service_name};
use crate::run_id::RunId;
use crate::service::PrivateIpc;
use crate::topics::TypedTopic;
use frames::ModuleId;
use iceoryx2::node::Node;
use iceoryx2::port::ReceiveError;
use iceoryx2::port::event_id::EventId;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::update_connections::{ConnectionFailure, UpdateConnections};
use iceoryx2::prelude::ServiceName;
use iceoryx2::service::port_factory::{event, publish_subscribe};
use std::cell::Cell;
use std::fmt::Debug;

/// Ports of one kind on one topic: two per module slot. A run with every slot taken has a
/// module process per slot on the sensors and control (readers) and on the status and events
/// (writers), beside the other roles, hot standbys, tools and dead ports not yet cleaned up.
pub const PORTS_PER_TOPIC: usize = 2 * frames::MAX_MODULES;

/// The QoS every process requests on every topic. Limits only grow the shared-memory segments
/// slightly; they are generous because dead ports count until cleaned up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Qos {
    /// Publishers per topic: shared topics (status, events) have one writer per process, and a
    /// restarted writer may open before its dead predecessor is cleaned.
    pub max_publishers: usize,
    /// Subscribers per topic (composer, modules, supervisor, recorder, tools, restarts).
    pub max_subscribers: usize,
    /// Nodes that may open one service at once.
    pub max_nodes: usize,
    /// Frames a subscriber buffers per publisher: only the latest.
    pub subscriber_max_buffer_size: usize,
    /// Frames a subscriber may hold at once (we copy out and release at once).
    pub subscriber_max_borrowed_samples: usize,
    /// Frames a publisher keeps for subscribers that connect later.
    pub history_size: usize,
    /// A full subscriber buffer is overwritten instead of blocking the publisher.
    pub safe_overflow: bool,
    /// Notifiers per event service (one per publisher).
    pub max_notifiers: usize,
    /// Listeners per event service (one per waiting reader).
    pub max_listeners: usize,
}

/// Frames a recorder's subscriber buffers per publisher on the recorded topics (see
/// [`RECORDED_QOS`]): 64 ticks, 3.2 s of a real-time run; a lockstep run never gets more than
/// half of that ahead of the record (the driver waits for the recorder's progress).
pub const RECORDER_BUFFER: usize = 64;

/// The QoS of the topics a recorder must not miss a frame of ([`Topic::is_recorded`]): the
/// sensors, the pose, the supervisor's notices (and, with fewer subscribers, the composed ticks:
/// [`COMPOSED_QOS`]). A subscriber may ask for up to [`RECORDER_BUFFER`] frames
/// ([`Subscriber::open_recording`]); the others ask for one, the latest, as on every topic. The
/// publisher keeps as many for a subscriber that connects later (a restarted recorder refills
/// what its predecessor had not written). Each subscriber's buffer is preallocated in the
/// publisher's segment: 64 × 66 + 64 frames (a sensor frame is 600 bytes: 2.6 MiB).
pub const RECORDED_QOS: Qos = Qos {
    subscriber_max_buffer_size: RECORDER_BUFFER,
    history_size: RECORDER_BUFFER,
    ..QOS
};

/// [`RECORDED_QOS`] for the composed ticks, with fewer subscribers (the recorder, the bridge,
/// tools, and their dead predecessors until cleaned): a composed frame holds a module frame per
/// slot, 35 KiB with 32 slots, so each composer's segment holds 8 × 66 + 64 of them, 20 MiB
/// (touched only as frames are written into it).
pub const COMPOSED_QOS: Qos = Qos {
    max_subscribers: 8,
    ..RECORDED_QOS
};

/// The QoS of `topic`: [`COMPOSED_QOS`] or [`RECORDED_QOS`] for the recorded topics, else
/// [`QOS`].
pub fn qos_of(topic: Topic) -> Qos {
    match topic {
        Topic::Composed => COMPOSED_QOS,
        t if t.is_recorded() => RECORDED_QOS,
        _ => QOS,
    }
}

/// The one QoS of pfnav's topics (but the recorded ones, see [`RECORDED_QOS`]).
pub const QOS: Qos = Qos {
    max_publishers: PORTS_PER_TOPIC,
    max_subscribers: PORTS_PER_TOPIC,
    max_nodes: 2 * PORTS_PER_TOPIC,
    subscriber_max_buffer_size: 1,
    subscriber_max_borrowed_samples: 2,
    history_size: 1,
    safe_overflow: true,
    max_notifiers: PORTS_PER_TOPIC,
    max_listeners: PORTS_PER_TOPIC,
};

fn checked_service_name(name: String) -> Result<ServiceName, OpenError> {
    ServiceName::new(&name).map_err(|_| OpenError::InvalidServiceName(name))
}

/// Opens (or creates) the publish-subscribe service of `topic` in run `run` for frames `T`, with
/// its QoS ([`qos_of`]).
pub fn open_data_service<T: Frame>(
    node: &Node<PrivateIpc>,
    run: &RunId,
    topic: Topic,
) -> Result<publish_subscribe::PortFactory<PrivateIpc, T, ()>, OpenError> {
    let name = service_name(run, topic, ServiceKind::Data);
    let service = checked_service_name(name.clone())?;
    let qos = qos_of(topic);
    node.service_builder(&service)
        .publish_subscribe::<T>()
        .max_publishers(qos.max_publishers)
        .max_subscribers(qos.max_subscribers)
        .max_nodes(qos.max_nodes)
        .subscriber_max_buffer_size(qos.subscriber_max_buffer_size)
        .subscriber_max_borrowed_samples(qos.subscriber_max_borrowed_samples)
        .history_size(qos.history_size)
        .enable_safe_overflow(qos.safe_overflow)
        .open_or_create()
        .map_err(|source| OpenError::PublishSubscribe {
            service: name,
            source,
        })
}

/// Opens (or creates) the event service of `topic` in run `run`, with [`QOS`].
pub fn open_event_service(
    node: &Node<PrivateIpc>,
    run: &RunId,
    topic: Topic,
) -> Result<event::PortFactory<PrivateIpc>, OpenError> {
    open_event_service_named(node, service_name(run, topic, ServiceKind::Event))
}

/// Opens (or creates) the event service `name`, with [`QOS`] (and iceoryx2's default largest
/// event id).
fn open_event_service_named(
    node: &Node<PrivateIpc>,
    name: String,
) -> Result<event::PortFactory<PrivateIpc>, OpenError> {
    open_event_service_with(node, name, None)
}

/// Opens (or creates) the event service `name`, with [`QOS`] and, when given, its largest event
/// id (a requirement on open: a service made with a larger one is compatible).
fn open_event_service_with(
    node: &Node<PrivateIpc>,
    name: String,
    event_id_max: Option<usize>,
) -> Result<event::PortFactory<PrivateIpc>, OpenError> {
    let service = checked_service_name(name.clone())?;
    let mut builder = node
        .service_builder(&service)
        .event()
        .max_notifiers(QOS.max_notifiers)
        .max_listeners(QOS.max_listeners)
        .max_nodes(QOS.max_nodes);
    if let Some(max) = event_id_max {
        builder = builder.event_id_max_value(max);
    }
    builder.open_or_create().map_err(|source| OpenError::Event {
        service: name,
        source,
    })
}

/// The iceoryx2 name of run `run`'s answers event service: every module's potential publisher
/// notifies it after each frame, besides its own topic's, with its slot's id
/// ([`answer_event_id`]), so that a real-time composer waits for its modules' answers on one
/// listener (no wait set: iceoryx2 0.10's `WaitSet` allocates on
/// every wake-up that finds a triggered descriptor).
pub fn answers_service_name(run: &RunId) -> String {
    format!("{SERVICE_PREFIX}/{run}/answers/{EVENT_SUFFIX}")
}

/// The event id a module's potential publisher notifies the answers service with: its slot
/// plus one (1 to [`frames::MAX_MODULES`]), so that the composer reads only the topics of the
/// modules that answered (see [`crate::Answers`]).
pub const fn answer_event_id(module: ModuleId) -> usize {
    module.0 as usize + 1
}

/// The answers event id that names no slot: "a module answered, which is not known". It is
/// iceoryx2's default event id, so a writer that notifies the answers service with a plain
/// `notify()` (an older module kit) still wakes the composer, which then reads every slot. The
/// listener takes any id above [`frames::MAX_MODULES`] the same way.
pub const ANSWER_ANY_SLOT: usize = 0;

/// The largest event id of the answers service: the last slot's ([`answer_event_id`]). A
/// listener's event state keeps a counter per id and each wait swaps every one of them, so
/// iceoryx2's default (255) would have every wake touch 256 counters for these 33 ids.
pub const ANSWER_EVENT_ID_MAX: usize = frames::MAX_MODULES;

/// Opens (or creates) run `run`'s answers event service (see [`answers_service_name`]).
fn open_answers_service(
    node: &Node<PrivateIpc>,
    run: &RunId,
) -> Result<event::PortFactory<PrivateIpc>, OpenError> {
    open_event_service_with(node, answers_service_name(run), Some(ANSWER_EVENT_ID_MAX))
}

/// Creates a listener on run `run`'s answers event service.
pub(crate) fn open_answers_listener(
    node: &Node<PrivateIpc>,
    run: &RunId,
) -> Result<Listener<PrivateIpc>, OpenError> {
    open_answers_service(node, run)?
        .listener_builder()
        .create()
        .map_err(|source| OpenError::Listener {
            service: answers_service_name(run),
            source,
        })
}

/// Creates a listener on `topic`'s event service: it is notified after every frame.
pub(crate) fn open_listener(
    node: &Node<PrivateIpc>,
    run: &RunId,
    topic: Topic,
) -> Result<Listener<PrivateIpc>, OpenError> {
    let events = open_event_service(node, run, topic)?;
    events
        .listener_builder()
        .create()
        .map_err(|source| OpenError::Listener {
            service: service_name(run, topic, ServiceKind::Event),
            source,
        })
}

/// A port whose connections to its peers can be brought up to date without sending or
/// receiving: [`Publisher`] and [`Subscriber`]. iceoryx2 connects a port to a peer that appeared
/// after it at the port's next send, receive or update, and that allocates (about 44 allocations
/// for one connection); a loop that must not allocate connects every port before its first
/// tick, once every peer is known to be there ([`connect_all`]).
pub trait Connect {
    /// Connects to the peers that appeared since the last update and lets go of those gone.
    fn update_connections(&self) -> Result<(), ConnectionFailure>;
}

impl<T: Frame> Connect for Publisher<T> {
    fn update_connections(&self) -> Result<(), ConnectionFailure> {
        Publisher::update_connections(self)
    }
}

impl<T: Frame> Connect for Subscriber<T> {
    fn update_connections(&self) -> Result<(), ConnectionFailure> {
        Subscriber::update_connections(self)
    }
}

/// Brings every port of `ports` up to date with its peers ([`Connect`]); how many failed (a
/// port that failed connects again at its next send or receive).
pub fn connect_all(ports: &[&dyn Connect]) -> usize {
    ports
        .iter()
        .filter(|port| port.update_connections().is_err())
        .count()
}

/// When each step of a [`Publisher::publish_stamped`] ended, CLOCK_MONOTONIC ns.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PublishStamps {
    /// The sample loaned and the frame written into it.
    pub loaned_ns: u64,
    /// The sample sent (delivered to every subscriber's queue).
    pub sent_ns: u64,
    /// The topic's listeners (and a module's answers listener) notified.
    pub notified_ns: u64,
}

/// Writes frames of type `T` on one topic and notifies its readers after each.
#[derive(Debug)]
pub struct Publisher<T: Frame> {
    port: iceoryx2::port::publisher::Publisher<PrivateIpc, T, ()>,
    notifier: Notifier<PrivateIpc>,
    /// A module's potential publisher also notifies the run's answers service, with its slot's
    /// event id ([`answer_event_id`]).
    answers: Option<(Notifier<PrivateIpc>, EventId)>,
    topic: Topic,
}

impl<T: Frame> Publisher<T> {
    /// Opens `topic`'s services and creates the ports.
    pub fn open(
        node: &Node<PrivateIpc>,
        run: &RunId,
        topic: TypedTopic<T>,
    ) -> Result<Self, OpenError> {
        let topic = topic.topic();
        let data = open_data_service::<T>(node, run, topic)?;
        let port = data
            .publisher_builder()
            .create()
            .map_err(|source| OpenError::Publisher {
                service: service_name(run, topic, ServiceKind::Data),
                source,
            })?;
        let events = open_event_service(node, run, topic)?;
        let notifier =
            events
                .notifier_builder()
                .create()
                .map_err(|source| OpenError::Notifier {
                    service: service_name(run, topic, ServiceKind::Event),
                    source,
                })?;
        let answers = match topic {
            Topic::Potential(module) => Some((
                open_answers_service(node, run)?
                    .notifier_builder()
                    .create()
                    .map_err(|source| OpenError::Notifier {
                        service: answers_service_name(run),
                        source,
                    })?,
                EventId::new(answer_event_id(module)),
            )),
            _ => None,
        };
        Ok(Self {
            port,
            notifier,
            answers,
            topic,
        })
    }

    /// Copies `frame` into shared memory, delivers it to every subscriber (overwriting a frame a
    /// subscriber has not read yet) and wakes the topic's waiters. Allocates nothing once the
    /// thread has published before: the sample's shared state that iceoryx2 0.10 makes per loan
    /// takes a block reused by [`crate::PooledRc`] (`tests/publish_alloc.rs`).
    pub fn publish(&self, frame: &T) -> Result<(), PublishError> {
        let sample = self.port.loan_uninit().map_err(PublishError::Loan)?;
        sample
            .write_payload(*frame)
            .send()
            .map_err(PublishError::Send)?;
        self.notifier.notify().map_err(PublishError::Notify)?;
        self.notify_answers()?;
        Ok(())
    }

    /// [`Publisher::publish`], reading the clock after each step: for a benchmark's breakdown of
    /// a publish, never for a real-time loop (which calls `publish`, no clock read).
    pub fn publish_stamped(&self, frame: &T) -> Result<PublishStamps, PublishError> {
        let sample = self.port.loan_uninit().map_err(PublishError::Loan)?;
        let sample = sample.write_payload(*frame);
        let loaned_ns = crate::rt::monotonic_ns();
        sample.send().map_err(PublishError::Send)?;
        let sent_ns = crate::rt::monotonic_ns();
        self.notifier.notify().map_err(PublishError::Notify)?;
        self.notify_answers()?;
        Ok(PublishStamps {
            loaned_ns,
            sent_ns,
            notified_ns: crate::rt::monotonic_ns(),
        })
    }

    /// A module's potential publisher: tells the answers service which slot answered. After the
    /// send, never before: a composer that sees the id finds the frame on the slot's topic.
    fn notify_answers(&self) -> Result<(), PublishError> {
        if let Some((answers, id)) = &self.answers {
            answers
                .notify_with_custom_event_id(*id)
                .map_err(PublishError::Notify)?;
        }
        Ok(())
    }

    /// Connects subscribers and listeners that appeared since the last send (handing the
    /// subscribers the history frame) and lets go of those whose ports are gone, without sending
    /// a new frame. [`Publisher::publish`] does this implicitly; a port that publishes seldom
    /// calls this so that it holds no descriptor of a dead peer until its next frame.
    pub fn update_connections(&self) -> Result<(), ConnectionFailure> {
        self.notifier.update_connections()?;
        if let Some((answers, _)) = &self.answers {
            answers.update_connections()?;
        }
        self.port.update_connections()
    }

    /// The topic written.
    pub fn topic(&self) -> Topic {
        self.topic
    }
}

/// Reads the newest frame of type `T` on one topic.
///
/// Receive failures are counted rather than returned, so that a periodic loop does not handle an
/// error value per tick: see [`Subscriber::error_count`] and [`Subscriber::last_error`].
#[derive(Debug)]
pub struct Subscriber<T: Frame> {
    port: iceoryx2::port::subscriber::Subscriber<PrivateIpc, T, ()>,
    topic: Topic,
    errors: Cell<u64>,
    last_error: Cell<Option<ReceiveError>>,
}

impl<T: Frame> Subscriber<T> {
    /// Opens `topic`'s data service and creates the port, buffering one frame per publisher:
    /// the latest.
    pub fn open(
        node: &Node<PrivateIpc>,
        run: &RunId,
        topic: TypedTopic<T>,
    ) -> Result<Self, OpenError> {
        Self::open_buffered(node, run, topic.topic(), 1)
    }

    /// Opens a recorder's subscriber: it buffers [`RECORDER_BUFFER`] frames per publisher on a
    /// recorded topic (one elsewhere), so that it misses none while it writes, and it receives
    /// the publisher's history when it connects (a restarted recorder). Safe overflow still
    /// holds: a recorder that falls that far behind loses the oldest frames, and never blocks
    /// the writer.
    pub fn open_recording(
        node: &Node<PrivateIpc>,
        run: &RunId,
        topic: TypedTopic<T>,
    ) -> Result<Self, OpenError> {
        let topic = topic.topic();
        Self::open_buffered(node, run, topic, qos_of(topic).subscriber_max_buffer_size)
    }

    fn open_buffered(
        node: &Node<PrivateIpc>,
        run: &RunId,
        topic: Topic,
        buffer: usize,
    ) -> Result<Self, OpenError> {
        let data = open_data_service::<T>(node, run, topic)?;
        let port = data
            .subscriber_builder()
            .buffer_size(buffer)
            .create()
            .map_err(|source| OpenError::Subscriber {
                service: service_name(run, topic, ServiceKind::Data),
                source,
            })?;
        Ok(Self {
            port,
            topic,
            errors: Cell::new(0),
            last_error: Cell::new(None),
        })
    }

    /// Connects to publishers that appeared since the last receive and lets go of those whose
    /// ports are gone, without receiving. Every receive does this implicitly; a port that is
    /// read seldom calls this so that it holds no data segment of a dead writer meanwhile.
    pub fn update_connections(&self) -> Result<(), ConnectionFailure> {
        self.port.update_connections()
    }

    /// Drains every frame received since the last call and returns a copy of the newest, or
    /// `None` when nothing new arrived. With several live publishers on one topic (a writer and
    /// its restarted successor) "newest" is the last one drained: frames carry their writer's
    /// generation and tick for the reader to judge.
    pub fn latest(&self) -> Option<T> {
        let mut newest = None;
        self.drain(|frame| newest = Some(*frame));
        newest
    }

    /// Like [`Subscriber::latest`], writing into `out`; returns whether a new frame arrived
    /// (`out` is untouched otherwise).
    pub fn latest_into(&self, out: &mut T) -> bool {
        let mut fresh = false;
        self.drain(|frame| {
            *out = *frame;
            fresh = true;
        });
        fresh
    }

    /// Calls `each` with every frame received since the last call, oldest first.
    pub fn drain(&self, mut each: impl FnMut(&T)) {
        loop {
            match self.port.receive() {
                Ok(Some(sample)) => each(sample.payload()),
                Ok(None) => return,
                Err(error) => {
                    self.errors.set(self.errors.get() + 1);
                    self.last_error.set(Some(error));
                    return;
                }
            }
        }
    }

    /// How many receive calls have failed so far.
    pub fn error_count(&self) -> u64 {
        self.errors.get()
    }

    /// The most recent receive failure.
    pub fn last_error(&self) -> Option<ReceiveError> {
        self.last_error.get()
    }

    /// The topic read.
    pub fn topic(&self) -> Topic {
        self.topic
    }
}
