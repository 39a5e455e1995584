//! The bridge between hosts: a run whose processes live on several machines (a launch over
//! hosts, `pfnav run --host NAME`) has one bridge per host. It carries the topics another host
//! needs from this host's shared memory to Zenoh (`--export`), and the other hosts' frames from
//! Zenoh into this host's shared memory (`--import`), as local iceoryx2 frames that wake their
//! readers like any other (a module's potential also wakes the composer's answers listener).
//!
//! On the wire a frame is its own fixed `#[repr(C)]` bytes under the key `pfnav/<run>/<topic
//! path>`, with an attachment: the frame's versioned type name (`pfnav.SensorFrame.v2`) and the
//! sending bridge's CLOCK_MONOTONIC when it sent it (8 bytes, little-endian). A frame whose
//! type name or size is not the topic's here is refused, counted (the status's `faults`) and
//! logged, never published: hosts running different frame layouts do not mix frames. Nothing is
//! serialised; zero-copy stays zero-copy on each host, and only this process copies.
//!
//! Two threads, each with its own iceoryx2 node (a port belongs to the thread that opened it):
//! the export thread waits on the exported topics and puts each new frame, oldest first and in
//! the order of `--export`, having read them in the reverse order (so module control goes out
//! before the sensor frame that follows it, and a module's event before its frame: [`pass`]);
//! the main thread receives the Zenoh samples (one
//! channel fed by every subscriber's callback, in arrival order) and publishes them, and
//! reports the status. The state topics (module control, the active set) are put again every
//! [`RESEND_NS`] while nothing new comes, so a host that joins or reconnects late gets the
//! mission, as a late local reader gets it from iceoryx2's history.
//!
//! Time across hosts: in real time a frame's `stamp_ns` is its writer's CLOCK_MONOTONIC, which
//! means nothing on another machine. The importing bridge moves it onto its own clock: the
//! stamp keeps its age at the moment the sender's bridge sent it, and ages on this host from the
//! moment it arrived. The transit itself is not counted (the hosts share no clock); the
//! staleness rule by tick bounds it all the same. In lockstep stamps are the ticks' nominal
//! times and cross unchanged.

use super::{Mode, NodeArgs, Status};
use anyhow::{Context, anyhow};
use frames::{FrameHeader, NodeState};
use ipc::{Frame, IpcNode, Publisher, RunId, Subscriber, Topic, TopicVisitor, TypedTopic};
use std::sync::mpsc;
use std::time::Duration;
use zenoh::Wait;
use zenoh::qos::{CongestionControl, Priority};
use zenoh::sample::Locality;

/// First segment of every Zenoh key of pfnav: `pfnav/<run>/<topic path>`.
pub const KEY_PREFIX: &str = "pfnav";

/// How often the state topics (module control, the active set) are put again while they do
/// not change, ns: a host that joins late or reconnects has the mission within this.
pub const RESEND_NS: u64 = 100_000_000;

/// Samples waiting between Zenoh's callbacks and the main thread; past this they are dropped
/// (counted): every topic is "latest frame only" anyway.
const ARRIVALS: usize = 256;

/// At its end, after the export thread's last pass, the bridge waits this long before it closes
/// its Zenoh session: `put` queues a sample for Zenoh's writer task, and the bridge gives that
/// task time to send the last pass (the run's end notice, put as the supervisor stops every
/// process, is the frame that matters then) rather than rely on the close to flush it.
pub const LINGER: Duration = Duration::from_millis(200);

/// Bytes of the attachment after the type name: the sender's clock when it sent the frame.
const SENT_NS_BYTES: usize = 8;

super::args::command_line! {
    /// The bridge's part of `pfnav node`'s arguments ([`NodeArgs::bridge`]).
    #[derive(Debug, Clone, Default, PartialEq, Eq, clap::Args)]
    pub struct BridgeArgs {
        /// Bridge only: the Zenoh name of the run over hosts, the same on every host (the launch's
        /// `[network] run`): its keys are `pfnav/<NAME>/<topic>`.
        #[arg(long, value_name = "NAME")]
        pub bridge_run: Option<String>,
        /// Bridge only: a topic to carry from this host's shared memory to Zenoh, by its path
        /// (`sensors`, `control`, `module/mapnavi/potential`, ...); in order.
        #[arg(long = "export", value_name = "TOPIC")]
        pub exports: Vec<TopicArg>,
        /// Bridge only: a topic to carry from Zenoh into this host's shared memory.
        #[arg(long = "import", value_name = "TOPIC")]
        pub imports: Vec<TopicArg>,
        /// Bridge only: a Zenoh endpoint to listen on (`tcp/0.0.0.0:7447`).
        #[arg(long = "listen", value_name = "ENDPOINT")]
        pub listen: Vec<String>,
        /// Bridge only: a Zenoh endpoint to connect to (`tcp/robot.local:7447`); retried until it
        /// answers.
        #[arg(long = "connect", value_name = "ENDPOINT")]
        pub connect: Vec<String>,
        /// Bridge only: no multicast scouting (find the other hosts by the endpoints only).
        #[arg(long)]
        pub no_scouting: bool,
    }
}

/// A topic named by its path on the command line (`module/mapnavi/potential`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TopicArg(pub Topic);

impl std::str::FromStr for TopicArg {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Topic::from_path(s).map(TopicArg).ok_or_else(|| {
            let paths: Vec<String> = Topic::all().iter().map(|t| t.path()).collect();
            format!("{s:?} is not a topic; the topics are {}", paths.join(", "))
        })
    }
}

impl std::fmt::Display for TopicArg {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0.path())
    }
}

/// The Zenoh key of `topic` in the run over hosts `run`: `pfnav/<run>/<topic path>`.
pub fn key_of(run: &str, topic: Topic) -> String {
    format!("{KEY_PREFIX}/{run}/{}", topic.path())
}

/// Whether a topic's latest frame is put again while it does not change (see [`RESEND_NS`]).
fn is_state(topic: Topic) -> bool {
    matches!(topic, Topic::Control | Topic::ActiveSet)
}

/// The attachment of a frame of type name `type_name` sent at `sent_ns`.
fn attachment(type_name: &str, sent_ns: u64) -> Vec<u8> {
    let mut bytes = Vec::with_capacity(type_name.len() + SENT_NS_BYTES);
    bytes.extend_from_slice(type_name.as_bytes());
    bytes.extend_from_slice(&sent_ns.to_le_bytes());
    bytes
}

/// Why a sample from Zenoh was not published here.
#[derive(Debug, PartialEq, Eq)]
pub enum Refused {
    /// No attachment, or one too short to hold a type name and a time.
    NoAttachment,
    /// The type name is not the one of the topic's frames here.
    TypeName {
        /// What the sample says.
        got: String,
        /// What this host's frames are.
        expected: &'static str,
    },
    /// The payload's size is not the frame's.
    Size {
        /// The payload's bytes.
        got: usize,
        /// The frame's.
        expected: usize,
    },
}

impl std::fmt::Display for Refused {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::NoAttachment => f.write_str("no type name attached"),
            Self::TypeName { got, expected } => write!(
                f,
                "its frames are {got:?}, this host's are {expected:?} (hosts running different \
                 pfnav versions?)"
            ),
            Self::Size { got, expected } => {
                write!(f, "{got} bytes, where a frame here is {expected}")
            }
        }
    }
}

/// The frame carried in `payload`, checked against the attachment: the type name must be
/// `T`'s, the payload exactly one `T`. In real time (`clock`: this host's clock at arrival) the
/// stamp moves onto this host's clock (see the module's documentation).
pub fn frame_of<T: Frame>(
    topic: TypedTopic<T>,
    payload: &[u8],
    attached: Option<&[u8]>,
    clock: Option<u64>,
) -> Result<T, Refused> {
    let expected = topic.frame_type_name();
    let attached = attached
        .filter(|a| a.len() >= SENT_NS_BYTES)
        .ok_or(Refused::NoAttachment)?;
    let (name, sent) = attached.split_at(attached.len() - SENT_NS_BYTES);
    if name != expected.as_bytes() {
        return Err(Refused::TypeName {
            got: String::from_utf8_lossy(name).into_owned(),
            expected,
        });
    }
    if payload.len() != size_of::<T>() {
        return Err(Refused::Size {
            got: payload.len(),
            expected: size_of::<T>(),
        });
    }
    // SAFETY: `payload` holds exactly `size_of::<T>()` bytes (checked above), read unaligned.
    // Every frame is plain data: integers, floats and arrays of them, enumerations stored as
    // integers, no bool, no pointer (frames' architecture invariant), so any bytes are a valid
    // frame; what they mean was checked by the type name, which changes with every layout.
    let mut frame: T = unsafe { std::ptr::read_unaligned(payload.as_ptr().cast::<T>()) };
    if let Some(now) = clock {
        let sent = u64::from_le_bytes(sent.try_into().expect("8 bytes, split off above"));
        // SAFETY: every frame is `#[repr(C)]` with its `FrameHeader` first (a test checks the
        // offset of every topic's frame type), so the frame begins with a header.
        let header = unsafe { &mut *(&raw mut frame).cast::<FrameHeader>() };
        if header.stamp_ns != 0 {
            let age = sent.saturating_sub(header.stamp_ns);
            header.stamp_ns = now.saturating_sub(age);
        }
    }
    Ok(frame)
}

/// The bytes of `frame`, for the wire.
fn bytes_of<T: Frame>(frame: &T) -> &[u8] {
    // SAFETY: `frame` is a live `T` of `size_of::<T>()` bytes; frames are `#[repr(C)]` plain
    // data whose padding is explicit reserved fields, so every byte is initialised.
    unsafe { std::slice::from_raw_parts((frame as *const T).cast::<u8>(), size_of::<T>()) }
}

/// One exported topic: its local subscriber and its Zenoh publisher.
trait Export {
    /// Takes every frame received since the last call, for [`Export::put_taken`].
    fn take(&mut self);
    /// Puts the frames taken; how many. With `resend`, puts the last frame again when none was
    /// taken.
    fn put_taken(&mut self, resend: bool) -> anyhow::Result<u64>;
}

/// One pass over the exported topics: takes their new frames in the reverse of their order,
/// then puts them in their order. So a frame is never put before one of an earlier topic that
/// was published before it (module control before the sensor frame that follows it, an event
/// before its module's frame), however long the pass is held up: whatever a pass takes of a
/// topic, everything published earlier on the topics before it is there when it reads those.
/// Taking in their order would not do: a pass that read the control topic just before the
/// supervisor's new control, and the sensor topic after the next sensor frame, would send the
/// sensor frame first, and the module across would step it with the old control.
fn pass(links: &mut [(Box<dyn Export>, bool)], resend: bool) -> anyhow::Result<u64> {
    for (link, _) in links.iter_mut().rev() {
        link.take();
    }
    let mut sent = 0;
    for (link, state) in links.iter_mut() {
        sent += link.put_taken(resend && *state)?;
    }
    Ok(sent)
}

struct ExportLink<T: Frame> {
    subscriber: Subscriber<T>,
    publisher: zenoh::pubsub::Publisher<'static>,
    type_name: &'static str,
    /// Taken and not put yet, oldest first.
    taken: Vec<T>,
    last: Option<T>,
}

impl<T: Frame> ExportLink<T> {
    fn put(&self, frame: &T) -> anyhow::Result<()> {
        self.publisher
            .put(bytes_of(frame).to_vec())
            .attachment(attachment(self.type_name, ipc::monotonic_ns()))
            .wait()
            .map_err(|error| anyhow!("putting a frame: {error}"))
    }
}

impl<T: Frame> Export for ExportLink<T> {
    fn take(&mut self) {
        let taken = &mut self.taken;
        self.subscriber.drain(|frame| taken.push(*frame));
    }

    fn put_taken(&mut self, resend: bool) -> anyhow::Result<u64> {
        let sent = self.taken.len() as u64;
        if let Some(&last) = self.taken.last() {
            self.last = Some(last);
        }
        let result = self.taken.iter().try_for_each(|frame| self.put(frame));
        self.taken.clear();
        result?;
        if sent == 0
            && resend
            && let Some(frame) = &self.last
        {
            self.put(frame)?;
            return Ok(1);
        }
        Ok(sent)
    }
}

/// Opens a topic's export: the visitor that knows its frame type.
struct OpenExport<'a> {
    node: &'a IpcNode,
    session: &'a zenoh::Session,
    run: &'a str,
}

impl TopicVisitor for OpenExport<'_> {
    type Output = anyhow::Result<(Box<dyn Export>, bool)>;

    fn visit<T: Frame>(self, topic: TypedTopic<T>) -> Self::Output {
        let subscriber = self.node.subscriber(topic)?;
        let publisher = self
            .session
            .declare_publisher(key_of(self.run, topic.topic()))
            .allowed_destination(Locality::Remote)
            // Block, not Drop: with Drop, Zenoh drops an express sample that finds its queue
            // busy, which a burst of puts does (an event's notice, control and active set go out
            // together): a lost notice or event is lost for good. Blocking waits for room; what
            // the bridge has not taken meanwhile, iceoryx2 keeps as the latest frame.
            .congestion_control(CongestionControl::Block)
            .priority(Priority::RealTime)
            .express(true)
            .wait()
            .map_err(|error| anyhow!("declaring the Zenoh publisher of {topic:?}: {error}"))?;
        let link = ExportLink {
            subscriber,
            publisher,
            type_name: topic.frame_type_name(),
            taken: Vec::new(),
            last: None,
        };
        Ok((Box::new(link), is_state(topic.topic())))
    }
}

/// One imported topic: its local publisher.
trait Import {
    /// Publishes the frame in `payload` here and returns its tick, or says why not.
    fn publish(
        &self,
        payload: &[u8],
        attached: Option<&[u8]>,
        clock: Option<u64>,
    ) -> anyhow::Result<Result<frames::Tick, Refused>>;
}

struct ImportLink<T: Frame> {
    topic: TypedTopic<T>,
    publisher: Publisher<T>,
}

impl<T: Frame> Import for ImportLink<T> {
    fn publish(
        &self,
        payload: &[u8],
        attached: Option<&[u8]>,
        clock: Option<u64>,
    ) -> anyhow::Result<Result<frames::Tick, Refused>> {
        match frame_of(self.topic, payload, attached, clock) {
            Ok(frame) => {
                self.publisher
                    .publish(&frame)
                    .context("publishing a frame")?;
                // SAFETY: as in `frame_of`: every frame begins with its header.
                let header = unsafe { &*(&raw const frame).cast::<FrameHeader>() };
                Ok(Ok(header.tick))
            }
            Err(refused) => Ok(Err(refused)),
        }
    }
}

struct OpenImport<'a> {
    node: &'a IpcNode,
}

impl TopicVisitor for OpenImport<'_> {
    type Output = anyhow::Result<Box<dyn Import>>;

    fn visit<T: Frame>(self, topic: TypedTopic<T>) -> Self::Output {
        Ok(Box::new(ImportLink {
            topic,
            publisher: self.node.publisher(topic)?,
        }))
    }
}

/// A sample from Zenoh, on its way to the main thread.
struct Arrival {
    /// Which of `--import`.
    index: usize,
    payload: Vec<u8>,
    attachment: Option<Vec<u8>>,
}

/// The Zenoh configuration of `args`: a peer, listening and connecting where told, with or
/// without multicast scouting. A connect endpoint that does not answer yet is retried every
/// 100 ms to 1 s, in the background after the first 2 s.
pub fn zenoh_config(args: &BridgeArgs) -> anyhow::Result<zenoh::Config> {
    let mut config = zenoh::Config::default();
    let mut set = |key: &str, value: String| {
        config
            .insert_json5(key, &value)
            .map_err(|error| anyhow!("Zenoh configuration {key} = {value}: {error}"))
    };
    set("mode", "\"peer\"".into())?;
    if !args.listen.is_empty() {
        set("listen/endpoints", serde_json::to_string(&args.listen)?)?;
    }
    if !args.connect.is_empty() {
        set("connect/endpoints", serde_json::to_string(&args.connect)?)?;
        set("connect/timeout_ms", "2000".into())?;
        set(
            "connect/retry",
            "{period_init_ms: 100, period_max_ms: 1000, period_increase_factor: 2}".into(),
        )?;
    }
    set(
        "scouting/multicast/enabled",
        (!args.no_scouting).to_string(),
    )?;
    Ok(config)
}

/// Serves the bridge until the run ends (SIGTERM).
pub(super) fn run(node: &IpcNode, args: &NodeArgs, status: &mut Status) -> anyhow::Result<()> {
    let bridge = &args.bridge;
    let net_run = bridge
        .bridge_run
        .clone()
        .context("the bridge needs --bridge-run")?;
    let config = zenoh_config(bridge)?;
    let session = zenoh::open(config)
        .wait()
        .map_err(|error| anyhow!("opening the Zenoh session: {error}"))?;
    tracing::info!(
        zid = %session.zid(),
        run = %net_run,
        exports = ?bridge.exports.iter().map(ToString::to_string).collect::<Vec<_>>(),
        imports = ?bridge.imports.iter().map(ToString::to_string).collect::<Vec<_>>(),
        "Zenoh session open"
    );

    let imports = bridge
        .imports
        .iter()
        .map(|topic| topic.0.visit(OpenImport { node }))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let (arrivals, arrived) = mpsc::sync_channel::<Arrival>(ARRIVALS);
    let dropped = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(0));
    let mut subscribers = Vec::new();
    for (index, topic) in bridge.imports.iter().enumerate() {
        let arrivals = arrivals.clone();
        let dropped = dropped.clone();
        let subscriber = session
            .declare_subscriber(key_of(&net_run, topic.0))
            .allowed_origin(Locality::Remote)
            .callback(move |sample| {
                let arrival = Arrival {
                    index,
                    payload: sample.payload().to_bytes().into_owned(),
                    attachment: sample.attachment().map(|a| a.to_bytes().into_owned()),
                };
                if arrivals.try_send(arrival).is_err() {
                    dropped.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                }
            })
            .wait()
            .map_err(|error| anyhow!("declaring the Zenoh subscriber of {topic}: {error}"))?;
        subscribers.push(subscriber);
    }
    drop(arrivals);

    let exporter = if bridge.exports.is_empty() {
        None
    } else {
        let session = session.clone();
        let run = node.run().clone();
        let exports: Vec<Topic> = bridge.exports.iter().map(|t| t.0).collect();
        let (net_run, generation) = (net_run.clone(), args.generation);
        let (ready, opened) = mpsc::sync_channel(1);
        let thread = std::thread::Builder::new()
            .name("export".into())
            .spawn(move || export(&run, generation, &session, &net_run, &exports, &ready))
            .context("starting the export thread")?;
        // Ready only once its ports are open (or its failure, which ends the bridge).
        match opened.recv() {
            Ok(Ok(())) => {}
            Ok(Err(error)) => return Err(error),
            Err(_) => {}
        }
        Some(thread)
    };
    status.publish(NodeState::Ready);

    let clock = args.mode == Mode::Realtime;
    let mut refused = 0u64;
    let mut imported = 0u64;
    loop {
        if node.termination_requested() || exporter.as_ref().is_some_and(|t| t.is_finished()) {
            break;
        }
        match arrived.recv_timeout(Duration::from_millis(20)) {
            Ok(arrival) => {
                let now = clock.then(ipc::monotonic_ns);
                let outcome = imports[arrival.index].publish(
                    &arrival.payload,
                    arrival.attachment.as_deref(),
                    now,
                )?;
                match outcome {
                    Ok(tick) => {
                        // Its status counts the frames it carried in, and the last one's tick.
                        imported += 1;
                        status.tick(tick);
                    }
                    Err(why) => {
                        refused += 1;
                        status.counters().faults = refused;
                        // The first of each run, then every 1000th: a host of another version
                        // would otherwise write a line per frame.
                        if refused == 1 || refused.is_multiple_of(1000) {
                            tracing::warn!(
                                topic = %bridge.imports[arrival.index],
                                refused,
                                "a frame from another host refused: {why}"
                            );
                        }
                    }
                }
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {}
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        }
        status.heartbeat();
    }
    drop(subscribers);
    let exported = match exporter {
        Some(thread) => thread
            .join()
            .map_err(|_| anyhow!("the export thread panicked"))??,
        None => 0,
    };
    if exported > 0 {
        std::thread::sleep(LINGER);
    }
    tracing::info!(
        imported,
        exported,
        refused,
        dropped = dropped.load(std::sync::atomic::Ordering::Relaxed),
        "bridge ended"
    );
    session
        .close()
        .wait()
        .map_err(|error| anyhow!("closing the Zenoh session: {error}"))?;
    Ok(())
}

/// The export thread: waits on the exported topics and puts every new frame, in the order of
/// `topics`; the state topics again every [`RESEND_NS`]. Says on `ready` when its ports are
/// open. Ends on SIGTERM, after a last pass (the run's end notice goes out). Returns how many
/// frames it put.
fn export(
    run: &RunId,
    generation: u32,
    session: &zenoh::Session,
    net_run: &str,
    topics: &[Topic],
    ready: &mpsc::SyncSender<anyhow::Result<()>>,
) -> anyhow::Result<u64> {
    let opened = (|| {
        let node = IpcNode::create(run, &format!("bridge-export-{generation}"))
            .context("creating the export thread's iceoryx2 node")?;
        let links = topics
            .iter()
            .map(|topic| {
                topic.visit(OpenExport {
                    node: &node,
                    session,
                    run: net_run,
                })
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        let waiter = node.waiter(topics)?;
        anyhow::Ok((node, links, waiter))
    })();
    let (_node, mut links, waiter) = match opened {
        Ok(opened) => {
            let _ = ready.send(Ok(()));
            opened
        }
        Err(error) => {
            let _ = ready.send(Err(anyhow!("{error:#}")));
            return Err(error);
        }
    };
    let mut sent = 0;
    let mut last_resend = ipc::monotonic_ns();
    loop {
        let outcome = waiter
            .wait(Duration::from_nanos(RESEND_NS))
            .context("waiting for frames to export")?;
        let now = ipc::monotonic_ns();
        let resend = now.saturating_sub(last_resend) >= RESEND_NS;
        if resend {
            last_resend = now;
        }
        sent += pass(&mut links, resend)?;
        if let ipc::WaitOutcome::TerminationRequested = outcome {
            return Ok(sent);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use frames::{ModuleControlFrame, PotentialFrame, SensorFrame};

    fn sensor(stamp_ns: u64) -> SensorFrame {
        let mut frame = SensorFrame::empty(frames::DirectionGrid::paper(), 0.0);
        frame.header.tick = 42;
        frame.header.stamp_ns = stamp_ns;
        frame.ranges_cm[3] = 17.5;
        frame
    }

    /// A topic of a made-up timeline: frame `id` is published at `at`; each `take` of any
    /// topic is one step of the shared clock, and frames published by then are taken.
    struct Timed {
        frames: Vec<(f64, usize)>,
        clock: std::rc::Rc<std::cell::Cell<u64>>,
        taken: Vec<usize>,
        put: std::rc::Rc<std::cell::RefCell<Vec<usize>>>,
    }

    impl Export for Timed {
        fn take(&mut self) {
            let now = self.clock.get() as f64;
            self.clock.set(self.clock.get() + 1);
            let due = self.frames.iter().take_while(|(at, _)| *at < now).count();
            self.taken
                .extend(self.frames.drain(..due).map(|(_, id)| id));
        }

        fn put_taken(&mut self, _resend: bool) -> anyhow::Result<u64> {
            let n = self.taken.len() as u64;
            self.put.borrow_mut().extend(self.taken.drain(..));
            Ok(n)
        }
    }

    proptest::proptest! {
        /// Whenever passes read the topics, a frame of an earlier topic published before a
        /// later topic's frame is put before it.
        #[test]
        fn a_frame_is_never_put_before_an_earlier_topics_frame_published_before_it(
            times in proptest::collection::vec(
                proptest::collection::vec(0.0f64..40.0, 0..6), 2..5),
        ) {
            let clock = std::rc::Rc::new(std::cell::Cell::new(0));
            let put = std::rc::Rc::new(std::cell::RefCell::new(Vec::new()));
            // Frame ids: (topic, time) by index into `all`.
            let mut all = Vec::new();
            let mut links: Vec<(Box<dyn Export>, bool)> = Vec::new();
            for (topic, at) in times.iter().enumerate() {
                let mut at = at.clone();
                at.sort_by(f64::total_cmp);
                let frames = at
                    .iter()
                    .map(|&t| {
                        all.push((topic, t));
                        (t, all.len() - 1)
                    })
                    .collect();
                let link = Timed {
                    frames,
                    clock: clock.clone(),
                    taken: Vec::new(),
                    put: put.clone(),
                };
                links.push((Box::new(link), false));
            }
            while clock.get() < 60 {
                pass(&mut links, false).unwrap();
            }
            let put = put.borrow();
            proptest::prop_assert_eq!(put.len(), all.len());
            let position = |id: usize| put.iter().position(|&p| p == id).unwrap();
            for (a, &(topic_a, at_a)) in all.iter().enumerate() {
                for (b, &(topic_b, at_b)) in all.iter().enumerate() {
                    if topic_a < topic_b && at_a < at_b {
                        proptest::prop_assert!(
                            position(a) < position(b),
                            "{:?} (topic {}) put after {:?} (topic {}): {:?}",
                            at_a, topic_a, at_b, topic_b, put
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn a_frame_crosses_as_its_bytes_and_comes_back_equal() {
        let frame = sensor(1_000);
        let wire = bytes_of(&frame).to_vec();
        let attached = attachment("pfnav.SensorFrame.v2", 5_000);
        let back: SensorFrame =
            frame_of(ipc::topics::SENSORS, &wire, Some(&attached), None).unwrap();
        assert_eq!(bytes_of(&back), bytes_of(&frame));
    }

    #[test]
    fn a_frame_of_another_type_name_or_size_is_refused() {
        let frame = sensor(1_000);
        let wire = bytes_of(&frame).to_vec();
        let other = attachment("pfnav.SensorFrame.v1", 0);
        assert_eq!(
            frame_of(ipc::topics::SENSORS, &wire, Some(&other), None).unwrap_err(),
            Refused::TypeName {
                got: "pfnav.SensorFrame.v1".into(),
                expected: "pfnav.SensorFrame.v2"
            }
        );
        // The right name on a payload of another frame's size.
        let right = attachment("pfnav.PotentialFrame.v1", 0);
        assert_eq!(
            frame_of(
                ipc::topics::potential(frames::ModuleId::AVOID),
                &wire,
                Some(&right),
                None
            )
            .unwrap_err(),
            Refused::Size {
                got: size_of::<SensorFrame>(),
                expected: size_of::<PotentialFrame>()
            }
        );
        assert_eq!(
            frame_of(ipc::topics::SENSORS, &wire, None, None).unwrap_err(),
            Refused::NoAttachment
        );
        assert_eq!(
            frame_of(ipc::topics::SENSORS, &wire, Some(b"short"), None).unwrap_err(),
            Refused::NoAttachment
        );
    }

    #[test]
    fn in_real_time_a_stamp_keeps_its_age_at_sending_on_the_receivers_clock() {
        // Stamped at 1000 on the sender's clock, sent at 1300: 300 ns old when sent. Here it
        // arrives at 90_000, so it is stamped 89_700.
        let wire = bytes_of(&sensor(1_000)).to_vec();
        let attached = attachment("pfnav.SensorFrame.v2", 1_300);
        let back: SensorFrame =
            frame_of(ipc::topics::SENSORS, &wire, Some(&attached), Some(90_000)).unwrap();
        assert_eq!(back.header.stamp_ns, 89_700);
        assert_eq!(back.header.tick, 42);
        // Lockstep: unchanged. A frame with no stamp keeps none.
        let back: SensorFrame =
            frame_of(ipc::topics::SENSORS, &wire, Some(&attached), None).unwrap();
        assert_eq!(back.header.stamp_ns, 1_000);
        let unstamped = bytes_of(&sensor(0)).to_vec();
        let back: SensorFrame = frame_of(
            ipc::topics::SENSORS,
            &unstamped,
            Some(&attached),
            Some(90_000),
        )
        .unwrap();
        assert_eq!(back.header.stamp_ns, 0);
    }

    #[test]
    fn every_topics_frame_begins_with_its_header() {
        // `frame_of` moves the stamp through the header at the frame's start: every frame
        // type of the topics' table.
        assert_eq!(std::mem::offset_of!(SensorFrame, header), 0);
        assert_eq!(std::mem::offset_of!(PotentialFrame, header), 0);
        assert_eq!(std::mem::offset_of!(ModuleControlFrame, header), 0);
        assert_eq!(std::mem::offset_of!(frames::ActiveSetFrame, header), 0);
        assert_eq!(std::mem::offset_of!(frames::MissionEventFrame, header), 0);
        assert_eq!(std::mem::offset_of!(frames::NodeStatusFrame, header), 0);
        assert_eq!(std::mem::offset_of!(frames::RunNoticeFrame, header), 0);
        assert_eq!(std::mem::offset_of!(frames::MotorCommand, header), 0);
        assert_eq!(std::mem::offset_of!(frames::PoseFrame, header), 0);
        assert_eq!(std::mem::offset_of!(frames::ComposedFrame, header), 0);
        assert_eq!(std::mem::offset_of!(frames::RestartRequestFrame, header), 0);
        assert_eq!(std::mem::offset_of!(frames::RestartReplyFrame, header), 0);
        assert_eq!(std::mem::offset_of!(frames::RecordProgressFrame, header), 0);
    }

    #[test]
    fn the_zenoh_configuration_takes_every_setting_of_the_arguments() {
        let args = BridgeArgs {
            bridge_run: Some("demo".into()),
            listen: vec!["tcp/127.0.0.1:7447".into()],
            connect: vec!["tcp/127.0.0.1:7448".into()],
            no_scouting: true,
            ..BridgeArgs::default()
        };
        let config = zenoh_config(&args).unwrap();
        let json = format!("{config}");
        assert!(json.contains("tcp/127.0.0.1:7447"), "{json}");
        assert!(json.contains("tcp/127.0.0.1:7448"), "{json}");
        assert!(json.contains("period_init_ms\":100"), "{json}");
        zenoh_config(&BridgeArgs::default()).unwrap();
    }

    #[test]
    fn topics_are_named_by_their_paths_and_keys_carry_the_run() {
        let arg: TopicArg = "module/mapnavi/potential".parse().unwrap();
        assert_eq!(arg.0, Topic::Potential(frames::ModuleId::MAPNAVI));
        assert_eq!(arg.to_string(), "module/mapnavi/potential");
        assert!(
            "sensor"
                .parse::<TopicArg>()
                .unwrap_err()
                .contains("sensors")
        );
        assert_eq!(
            key_of("demo", Topic::Sensors),
            "pfnav/demo/sensors".to_owned()
        );
    }
}
