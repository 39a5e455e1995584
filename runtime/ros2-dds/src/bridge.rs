//! [`Bridge`]: one ROS 2 node, `/pfnav/bridge`, publishing a run's frames as ROS 2 messages.
//!
//! | ROS 2 topic      | type                    | from                    | QoS                          |
//! |------------------|-------------------------|-------------------------|------------------------------|
//! | `/cmd_vel`       | `geometry_msgs/Twist`   | the composer's command  | reliable, volatile, last 10  |
//! | `/scan`          | `sensor_msgs/LaserScan` | the sensor frame        | sensor data: best effort, last 5 |
//! | `/odom`          | `nav_msgs/Odometry`     | the simulator's pose    | reliable, volatile, last 10  |
//! | `/tf`            | `tf2_msgs/TFMessage`    | the simulator's pose    | reliable, volatile, last 100 |
//! | `/pfnav/events`  | `std_msgs/String`       | the supervisor's notices (JSON) | reliable, transient local, last 100 |
//! | `/rosout`        | `rcl_interfaces/Log`    | the same notices, as text | ROS 2's rosout QoS           |
//!
//! The QoS are ROS 2's own profiles for such topics (`rmw_qos_profile_sensor_data`, the default,
//! tf2's): a ROS 2 subscriber with its defaults matches every one. Events are transient local
//! so a tool that joins late still gets the mission so far.
//!
//! What it costs: each message is built anew (a scan's ranges, the frame names: a few small
//! allocations), serialised by RustDDS into a buffer of its own and kept in its writer's
//! history (keep last: bounded); RustDDS sends from its own thread. That is this process's
//! work, never the composer's: the bridge only reads shared memory. Measured on a real-time run
//! of `small`: about 56 allocations a tick in the bridge's loop (its `loop_allocations`), none
//! in the composer's.

use crate::Error;
use frames::{MotorCommand, PoseFrame, SensorFrame};
use ros2::msg::{LaserScan, Log, Odometry, RosMessage, StringMsg, TfMessage, Time, Twist};
use ros2_client::dds::rustdds::Topic;
use ros2_client::dds::{Context, ContextOptions, Node, Publisher, Subscription};
use ros2_client::qos::{Durability, History, QosProfile, WhenFull};
use ros2_client::{MessageTypeName, Name, NodeName, NodeOptions};
use serde::Serialize;

/// ROS 2's default for publishers: reliable, volatile, keep last 10; a full send window refuses
/// the write at once.
pub(crate) const RELIABLE: QosProfile = QosProfile::publisher_default()
    .reliability_reliable(WhenFull::Fail)
    .history(History::KeepLast { depth: 10 });

/// ROS 2's sensor-data profile: best effort, volatile, keep last 5.
pub(crate) const SENSOR_DATA: QosProfile = QosProfile::subscription_default()
    .reliability_best_effort()
    .history(History::KeepLast { depth: 5 });

/// tf2's broadcaster: reliable, volatile, keep last 100.
const TF: QosProfile = RELIABLE.history(History::KeepLast { depth: 100 });

/// Events: reliable and kept for late joiners (transient local), the last 100.
const EVENTS: QosProfile = RELIABLE
    .durability(Durability::TransientLocal)
    .history(History::KeepLast { depth: 100 });

/// How many messages went out on each topic, and how many writes failed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    /// `/cmd_vel`.
    pub cmd_vel: u64,
    /// `/scan`.
    pub scan: u64,
    /// `/odom` (and as many on `/tf`).
    pub odom: u64,
    /// `/pfnav/events`.
    pub events: u64,
    /// `/rosout`.
    pub rosout: u64,
    /// Writes RustDDS refused: a reliable reader that stops acknowledging fills a writer's
    /// send window, and the write is then refused at once rather than waited for
    /// (`WhenFull::Fail`), so no reader can hold the bridge up.
    pub failed: u64,
}

/// The ROS 2 node of a run: its publishers, and what the messages need of the run.
pub struct Bridge {
    // The publishers first: they are dropped before the node and the context they live in.
    cmd_vel: Publisher<Twist>,
    scan: Publisher<LaserScan>,
    odom: Publisher<Odometry>,
    tf: Publisher<TfMessage>,
    events: Publisher<StringMsg>,
    rosout: Publisher<Log>,
    _node: Node,
    _context: Context,
    /// The sensors' reach, cm: a range at it is `inf` on `/scan`.
    max_range_cm: f64,
    /// The last command, which `/odom`'s twist carries.
    last_command: MotorCommand,
    counts: Counts,
}

impl std::fmt::Debug for Bridge {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Bridge")
            .field("max_range_cm", &self.max_range_cm)
            .field("counts", &self.counts)
            .finish_non_exhaustive()
    }
}

pub(crate) fn dds<E: std::fmt::Debug>(what: &str) -> impl FnOnce(E) -> Error + '_ {
    move |error| Error::Dds(format!("{what}: {error:?}"))
}

/// Joins DDS domain `domain` as the ROS 2 node `/pfnav/<name>`, with no rosout publisher of
/// ros2-client's (the bridge has its own, of `ros2::msg::Log`) and no parameter services (nothing
/// here is a parameter, and they would need a spinner thread).
pub(crate) fn join(domain: u16, name: &str) -> Result<(Context, Node), Error> {
    if domain > crate::MAX_DOMAIN_ID {
        return Err(Error::BadDomain(domain.to_string()));
    }
    let context = Context::with_options(ContextOptions::new().domain_id(domain))
        .map_err(dds("joining the DDS domain"))?;
    let name = NodeName::new("/pfnav", name).map_err(dds("the node name"))?;
    let options = NodeOptions::new()
        .enable_rosout(false)
        .start_parameter_services(false);
    let node = context
        .new_node(name, options)
        .map_err(dds("creating the ROS 2 node"))?;
    Ok((context, node))
}

/// The ros2-client name of `M`'s type (`geometry_msgs/msg/Twist` → package and name).
fn type_name<M: RosMessage>() -> MessageTypeName {
    let (package, name) = M::TYPE
        .split_once("/msg/")
        .expect("every RosMessage::TYPE is package/msg/Name");
    MessageTypeName::new(package, name)
}

/// The topic `namespace`/`name` of `M`'s type with `qos`.
pub(crate) fn topic<M: RosMessage>(
    node: &mut Node,
    namespace: &str,
    name: &str,
    qos: &QosProfile,
) -> Result<Topic, Error> {
    let topic_name = Name::new(namespace, name).map_err(dds("a topic name"))?;
    node.create_topic(&topic_name, type_name::<M>(), qos)
        .map_err(dds("creating a topic"))
}

fn publisher<M: RosMessage + Serialize>(
    node: &mut Node,
    namespace: &str,
    name: &str,
    qos: &QosProfile,
) -> Result<Publisher<M>, Error> {
    let topic = topic::<M>(node, namespace, name, qos)?;
    node.create_publisher(&topic, None)
        .map_err(dds("creating a publisher"))
}

/// A subscription to `/name` of `M`'s type with `qos`.
pub(crate) fn subscription_to<M: RosMessage + 'static>(
    node: &mut Node,
    name: &str,
    qos: &QosProfile,
) -> Result<Subscription<M>, Error> {
    let topic = topic::<M>(node, "/", name, qos)?;
    node.create_subscription(&topic, None)
        .map_err(dds("creating a subscription"))
}

impl Bridge {
    /// Joins DDS domain `domain` as the ROS 2 node `/pfnav/bridge` and makes its publishers;
    /// `max_range_cm` is the sensors' reach.
    pub fn open(domain: u16, max_range_cm: f64) -> Result<Self, Error> {
        let (context, mut node) = join(domain, "bridge")?;
        let rosout_topic = context.get_rosout_topic();
        Ok(Self {
            cmd_vel: publisher(&mut node, "/", "cmd_vel", &RELIABLE)?,
            scan: publisher(&mut node, "/", "scan", &SENSOR_DATA)?,
            odom: publisher(&mut node, "/", "odom", &RELIABLE)?,
            tf: publisher(&mut node, "/", "tf", &TF)?,
            events: publisher(&mut node, "/pfnav", "events", &EVENTS)?,
            rosout: node
                .create_publisher(&rosout_topic, None)
                .map_err(dds("creating the rosout publisher"))?,
            _node: node,
            _context: context,
            max_range_cm,
            last_command: MotorCommand::default(),
            counts: Counts::default(),
        })
    }

    /// How many messages went out so far.
    pub fn counts(&self) -> Counts {
        self.counts
    }

    /// The composer's command on `/cmd_vel`.
    pub fn command(&mut self, command: &MotorCommand) {
        self.last_command = *command;
        let ok = self.cmd_vel.publish(Twist::of_command(command)).is_ok();
        self.count(ok, |c| c.cmd_vel += 1);
    }

    /// The sensor frame on `/scan`, stamped `stamp`.
    pub fn sensors(&mut self, sensors: &SensorFrame, stamp: Time) {
        let scan = LaserScan::of_sensors(
            sensors,
            stamp,
            sensors.tick_period().seconds() as f32,
            self.max_range_cm,
        );
        let ok = self.scan.publish(scan).is_ok();
        self.count(ok, |c| c.scan += 1);
    }

    /// The simulator's pose on `/odom` (moving as the last command asks) and `/tf`.
    pub fn pose(&mut self, pose: &PoseFrame, stamp: Time) {
        let odom = Odometry::of_pose(pose, &self.last_command, stamp);
        let ok = self.odom.publish(odom).is_ok()
            && self.tf.publish(TfMessage::of_pose(pose, stamp)).is_ok();
        self.count(ok, |c| c.odom += 1);
    }

    /// One mission event, a JSON object, on `/pfnav/events`.
    pub fn event(&mut self, json: String) {
        let ok = self.events.publish(StringMsg { data: json }).is_ok();
        self.count(ok, |c| c.events += 1);
    }

    /// A line for `/rosout`.
    pub fn log(&mut self, log: Log) {
        let ok = self.rosout.publish(log).is_ok();
        self.count(ok, |c| c.rosout += 1);
    }

    fn count(&mut self, ok: bool, sent: impl FnOnce(&mut Counts)) {
        if ok {
            sent(&mut self.counts);
        } else {
            self.counts.failed += 1;
        }
    }
}
