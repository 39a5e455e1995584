//! The ROS 2 messages pfnav publishes and reads, field for field as their `.msg` files declare
//! them (ROS 2 Jazzy), so that serde's CDR form of each is the bytes a ROS 2 node sends. Every
//! type names its ROS 2 type ([`RosMessage::TYPE`]) and carries its definition text
//! ([`RosMessage::DEFINITION`]), which a bag's `ros2msg` schema needs.

use byteorder::LittleEndian;
use frames::{LandmarkId, LandmarkReading, MotorCommand, PoseFrame, SensorFrame};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A ROS 2 message type: its name as `package/msg/Name` and its `.msg` text, with the text of
/// every type it uses appended (the `ros2msg` schema encoding of MCAP).
pub trait RosMessage: Serialize {
    /// `geometry_msgs/msg/Twist`.
    const TYPE: &'static str;
    /// The `.msg` definition, followed by each nested type's as `MSG: package/Name` sections.
    const DEFINITION: &'static str;
    /// Its type hash as ROS 2 Jazzy computes it (RIHS01, from the type's description), which a
    /// bag's metadata and Jazzy's discovery carry.
    const TYPE_HASH: &'static str;
}

/// The `.msg` text of each type nested in the messages here, as a `MSG:` section of a
/// definition (MCAP's `ros2msg` encoding): written once, for every message that uses it.
macro_rules! nested {
    ("builtin_interfaces/Time") => {
        concat!(
            "================================================================================\n",
            "MSG: builtin_interfaces/Time\n",
            "int32 sec\nuint32 nanosec\n"
        )
    };
    ("geometry_msgs/Point") => {
        concat!(
            "================================================================================\n",
            "MSG: geometry_msgs/Point\n",
            "float64 x\nfloat64 y\nfloat64 z\n"
        )
    };
    ("geometry_msgs/Pose") => {
        concat!(
            "================================================================================\n",
            "MSG: geometry_msgs/Pose\n",
            "Point position\nQuaternion orientation\n"
        )
    };
    ("geometry_msgs/PoseWithCovariance") => {
        concat!(
            "================================================================================\n",
            "MSG: geometry_msgs/PoseWithCovariance\n",
            "Pose pose\nfloat64[36] covariance\n"
        )
    };
    ("geometry_msgs/Quaternion") => {
        concat!(
            "================================================================================\n",
            "MSG: geometry_msgs/Quaternion\n",
            "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"
        )
    };
    ("geometry_msgs/Transform") => {
        concat!(
            "================================================================================\n",
            "MSG: geometry_msgs/Transform\n",
            "Vector3 translation\nQuaternion rotation\n"
        )
    };
    ("geometry_msgs/TransformStamped") => {
        concat!(
            "================================================================================\n",
            "MSG: geometry_msgs/TransformStamped\n",
            "std_msgs/Header header\nstring child_frame_id\nTransform transform\n"
        )
    };
    ("geometry_msgs/Twist") => {
        concat!(
            "================================================================================\n",
            "MSG: geometry_msgs/Twist\n",
            "Vector3  linear\nVector3  angular\n"
        )
    };
    ("geometry_msgs/TwistWithCovariance") => {
        concat!(
            "================================================================================\n",
            "MSG: geometry_msgs/TwistWithCovariance\n",
            "Twist twist\nfloat64[36] covariance\n"
        )
    };
    ("geometry_msgs/Vector3") => {
        concat!(
            "================================================================================\n",
            "MSG: geometry_msgs/Vector3\n",
            "float64 x\nfloat64 y\nfloat64 z\n"
        )
    };
    ("std_msgs/Header") => {
        concat!(
            "================================================================================\n",
            "MSG: std_msgs/Header\n",
            "builtin_interfaces/Time stamp\nstring frame_id\n"
        )
    };
}

/// The name of the robot's frame (REP 105).
pub const BASE_FRAME: &str = "base_link";
/// The name of the odometry frame (REP 105); the simulator's world.
pub const ODOM_FRAME: &str = "odom";

/// The CDR encapsulation header of a little-endian plain CDR payload (`CDR_LE`), which starts
/// every serialised ROS 2 message in a bag.
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// `message` serialised as ROS 2 does: the CDR_LE encapsulation header, then the little-endian
/// CDR body (what a bag stores and what `rosbags` deserialises).
pub fn to_cdr<M: Serialize>(message: &M) -> Vec<u8> {
    let body = cdr_encoding::to_vec::<M, LittleEndian>(message)
        .expect("CDR encodes every field type these messages use");
    let mut out = Vec::with_capacity(CDR_LE_HEADER.len() + body.len());
    out.extend_from_slice(&CDR_LE_HEADER);
    out.extend_from_slice(&body);
    out
}

/// A message read back from [`to_cdr`]'s form; `None` when the header is not CDR_LE or the body
/// does not decode.
pub fn from_cdr<M: for<'de> Deserialize<'de>>(bytes: &[u8]) -> Option<M> {
    let body = bytes.strip_prefix(&CDR_LE_HEADER)?;
    cdr_encoding::from_bytes::<M, LittleEndian>(body)
        .ok()
        .map(|(m, _)| m)
}

/// `builtin_interfaces/msg/Time`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Time {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds within the second.
    pub nanosec: u32,
}

impl Time {
    /// The time `ns` nanoseconds after the epoch (the run's time line).
    pub fn from_ns(ns: u64) -> Self {
        Self {
            sec: (ns / 1_000_000_000).min(i32::MAX as u64) as i32,
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }

    /// Nanoseconds since the epoch (0 for a negative time).
    pub fn as_ns(self) -> u64 {
        u64::try_from(self.sec).unwrap_or(0) * 1_000_000_000 + u64::from(self.nanosec)
    }
}

/// `std_msgs/msg/Header`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// When the data was taken.
    pub stamp: Time,
    /// The frame it is expressed in.
    pub frame_id: String,
}

/// `geometry_msgs/msg/Vector3`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// `geometry_msgs/msg/Point`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// `geometry_msgs/msg/Quaternion`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Self::yaw(0.0)
    }
}

impl Quaternion {
    /// The rotation by `yaw` radians about z, counter-clockwise seen from above.
    pub fn yaw(yaw: f64) -> Self {
        Self {
            x: 0.0,
            y: 0.0,
            z: (yaw / 2.0).sin(),
            w: (yaw / 2.0).cos(),
        }
    }

    /// The rotation about z this quaternion makes, in (-π, π] (its yaw).
    pub fn to_yaw(self) -> f64 {
        (2.0 * (self.w * self.z + self.x * self.y))
            .atan2(1.0 - 2.0 * (self.y * self.y + self.z * self.z))
    }
}

/// `geometry_msgs/msg/Twist`: what `/cmd_vel` carries.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Twist {
    /// m/s; x forward.
    pub linear: Vector3,
    /// rad/s; z up, counter-clockwise positive.
    pub angular: Vector3,
}

impl RosMessage for Twist {
    const TYPE_HASH: &'static str =
        "RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a";
    const TYPE: &'static str = "geometry_msgs/msg/Twist";
    const DEFINITION: &'static str = concat!(
        "Vector3  linear\n",
        "Vector3  angular\n",
        nested!("geometry_msgs/Vector3"),
    );
}

impl Twist {
    /// The composer's command: v in cm/s forward becomes `linear.x` in m/s; ω, clockwise
    /// positive, becomes `angular.z`, counter-clockwise positive.
    pub fn of_command(command: &MotorCommand) -> Self {
        Self {
            linear: Vector3 {
                x: command.v_cm_s / 100.0,
                ..Vector3::default()
            },
            angular: Vector3 {
                z: -command.omega_rad_s,
                ..Vector3::default()
            },
        }
    }

    /// Forward speed in cm/s and turn rate in rad/s clockwise-positive: the inverse of
    /// [`Twist::of_command`] (sideways and vertical parts a differential drive ignores).
    pub fn to_v_omega(&self) -> (f64, f64) {
        (self.linear.x * 100.0, -self.angular.z)
    }
}

/// `sensor_msgs/msg/LaserScan`: what `/scan` carries.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LaserScan {
    /// Stamp of the first ray; `frame_id` is the sensor's frame.
    pub header: Header,
    /// Angle of the first ray, rad, counter-clockwise from the front.
    pub angle_min: f32,
    /// Angle of the last ray, rad.
    pub angle_max: f32,
    /// Between rays, rad.
    pub angle_increment: f32,
    /// Between measurements, s.
    pub time_increment: f32,
    /// Between scans, s.
    pub scan_time: f32,
    /// Least valid range, m.
    pub range_min: f32,
    /// Greatest valid range, m.
    pub range_max: f32,
    /// m; `inf` when nothing is within range.
    pub ranges: Vec<f32>,
    /// Empty: PSDs give no intensity.
    pub intensities: Vec<f32>,
}

impl RosMessage for LaserScan {
    const TYPE_HASH: &'static str =
        "RIHS01_64c191398013af96509d518dac71d5164f9382553fce5c1f8cca5be7924bd828";
    const TYPE: &'static str = "sensor_msgs/msg/LaserScan";
    const DEFINITION: &'static str = concat!(
        "std_msgs/Header header\n",
        "float32 angle_min\n",
        "float32 angle_max\n",
        "float32 angle_increment\n",
        "float32 time_increment\n",
        "float32 scan_time\n",
        "float32 range_min\n",
        "float32 range_max\n",
        "float32[] ranges\n",
        "float32[] intensities\n",
        nested!("std_msgs/Header"),
        nested!("builtin_interfaces/Time"),
    );
}

impl LaserScan {
    /// The PSDs of `sensors` as a scan of `base_link`, metres.
    ///
    /// PSD i points toward θ_i = -π + 2πi/N clockwise from the front, which is the angle -θ_i
    /// counter-clockwise. The scan starts behind (angle_min -π) and goes round counter-clockwise
    /// by 2π/N, so entry j is PSD (N - j) mod N: entry 0 is the PSD behind, entry N/2 the front.
    /// A range at or beyond `max_range_cm` (nothing in reach) is `inf`, as REP 117 asks.
    pub fn of_sensors(
        sensors: &SensorFrame,
        stamp: Time,
        period_s: f32,
        max_range_cm: f64,
    ) -> Self {
        let ranges = sensors.ranges();
        let n = ranges.len();
        let increment = if n == 0 { 0.0 } else { 2.0 * PI / n as f64 };
        Self {
            header: Header {
                stamp,
                frame_id: BASE_FRAME.to_owned(),
            },
            angle_min: -PI as f32,
            angle_max: (-PI + increment * n.saturating_sub(1) as f64) as f32,
            angle_increment: increment as f32,
            time_increment: 0.0,
            scan_time: period_s,
            range_min: 0.0,
            range_max: (max_range_cm / 100.0) as f32,
            ranges: (0..n)
                .map(|j| {
                    let cm = ranges[(n - j) % n];
                    if cm >= max_range_cm {
                        f32::INFINITY
                    } else {
                        (cm / 100.0) as f32
                    }
                })
                .collect(),
            intensities: Vec::new(),
        }
    }
}

/// `geometry_msgs/msg/Pose`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// m.
    pub position: Point,
    /// The heading as a rotation about z.
    pub orientation: Quaternion,
}

/// A row-major 6×6 covariance (`float64[36]`): a fixed array, which CDR writes without a
/// length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Covariance(pub [f64; 36]);

impl Default for Covariance {
    fn default() -> Self {
        Self([0.0; 36])
    }
}

impl Serialize for Covariance {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeTuple;
        let mut tuple = serializer.serialize_tuple(36)?;
        for value in &self.0 {
            tuple.serialize_element(value)?;
        }
        tuple.end()
    }
}

impl<'de> Deserialize<'de> for Covariance {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = Covariance;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("36 float64")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<Covariance, A::Error> {
                let mut out = [0.0; 36];
                for (i, slot) in out.iter_mut().enumerate() {
                    *slot = seq
                        .next_element()?
                        .ok_or_else(|| serde::de::Error::invalid_length(i, &self))?;
                }
                Ok(Covariance(out))
            }
        }
        deserializer.deserialize_tuple(36, Visitor)
    }
}

/// `geometry_msgs/msg/PoseWithCovariance`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    /// The pose.
    pub pose: Pose,
    /// Its uncertainty (zero: the simulator's pose is exact).
    pub covariance: Covariance,
}

/// `geometry_msgs/msg/TwistWithCovariance`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    /// The velocity, in the child frame.
    pub twist: Twist,
    /// Its uncertainty.
    pub covariance: Covariance,
}

/// `nav_msgs/msg/Odometry`: what `/odom` carries.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Odometry {
    /// `frame_id` is `odom`.
    pub header: Header,
    /// `base_link`.
    pub child_frame_id: String,
    /// The robot in `odom`.
    pub pose: PoseWithCovariance,
    /// Its velocity in `base_link`.
    pub twist: TwistWithCovariance,
}

impl RosMessage for Odometry {
    const TYPE_HASH: &'static str =
        "RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0";
    const TYPE: &'static str = "nav_msgs/msg/Odometry";
    const DEFINITION: &'static str = concat!(
        "std_msgs/Header header\n",
        "string child_frame_id\n",
        "geometry_msgs/PoseWithCovariance pose\n",
        "geometry_msgs/TwistWithCovariance twist\n",
        nested!("std_msgs/Header"),
        nested!("builtin_interfaces/Time"),
        nested!("geometry_msgs/PoseWithCovariance"),
        nested!("geometry_msgs/Pose"),
        nested!("geometry_msgs/Point"),
        nested!("geometry_msgs/Quaternion"),
        nested!("geometry_msgs/TwistWithCovariance"),
        nested!("geometry_msgs/Twist"),
        nested!("geometry_msgs/Vector3"),
    );
}

/// The robot's pose in the world as REP 103 has it: metres, x east, y north, yaw counter-clockwise
/// from east. The frames' heading is clockwise from north, so yaw = π/2 - heading.
pub fn pose_of(pose: &PoseFrame) -> Pose {
    Pose {
        position: Point {
            x: pose.x_cm / 100.0,
            y: pose.y_cm / 100.0,
            z: 0.0,
        },
        orientation: Quaternion::yaw(yaw_of_heading(pose.heading_rad)),
    }
}

/// A compass heading (clockwise from north) as a yaw (counter-clockwise from east), in (-π, π].
pub fn yaw_of_heading(heading_rad: f64) -> f64 {
    let yaw = PI / 2.0 - heading_rad;
    (yaw + PI).rem_euclid(2.0 * PI) - PI
}

impl Odometry {
    /// The simulator's pose as odometry of `base_link` in `odom`, moving as `command` asks.
    pub fn of_pose(pose: &PoseFrame, command: &MotorCommand, stamp: Time) -> Self {
        Self {
            header: Header {
                stamp,
                frame_id: ODOM_FRAME.to_owned(),
            },
            child_frame_id: BASE_FRAME.to_owned(),
            pose: PoseWithCovariance {
                pose: pose_of(pose),
                covariance: Covariance::default(),
            },
            twist: TwistWithCovariance {
                twist: Twist::of_command(command),
                covariance: Covariance::default(),
            },
        }
    }
}

/// `geometry_msgs/msg/Transform`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Transform {
    /// m.
    pub translation: Vector3,
    /// The rotation.
    pub rotation: Quaternion,
}

/// `geometry_msgs/msg/TransformStamped`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TransformStamped {
    /// `frame_id` is the parent.
    pub header: Header,
    /// The child frame.
    pub child_frame_id: String,
    /// The child in the parent.
    pub transform: Transform,
}

/// `tf2_msgs/msg/TFMessage`: what `/tf` carries.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TfMessage {
    /// The transforms.
    pub transforms: Vec<TransformStamped>,
}

impl RosMessage for TfMessage {
    const TYPE_HASH: &'static str =
        "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087";
    const TYPE: &'static str = "tf2_msgs/msg/TFMessage";
    const DEFINITION: &'static str = concat!(
        "geometry_msgs/TransformStamped[] transforms\n",
        nested!("geometry_msgs/TransformStamped"),
        nested!("std_msgs/Header"),
        nested!("builtin_interfaces/Time"),
        nested!("geometry_msgs/Transform"),
        nested!("geometry_msgs/Vector3"),
        nested!("geometry_msgs/Quaternion"),
    );
}

impl TfMessage {
    /// `odom` → `base_link` at the simulator's pose.
    pub fn of_pose(pose: &PoseFrame, stamp: Time) -> Self {
        let p = pose_of(pose);
        Self {
            transforms: vec![TransformStamped {
                header: Header {
                    stamp,
                    frame_id: ODOM_FRAME.to_owned(),
                },
                child_frame_id: BASE_FRAME.to_owned(),
                transform: Transform {
                    translation: Vector3 {
                        x: p.position.x,
                        y: p.position.y,
                        z: p.position.z,
                    },
                    rotation: p.orientation,
                },
            }],
        }
    }
}

/// `sensor_msgs/msg/Imu`'s hash, as rosbags 0.11.9's Jazzy store has it
/// (`get_typestore(Stores.ROS2_JAZZY).hash_rihs01("sensor_msgs/msg/Imu")`).
const IMU_HASH: &str = "RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b";

/// `pfnav_msgs/msg/Landmark`'s hash: RIHS01 of its type description (fields and types; not
/// its comments or constants), computed by rosbags 0.11.9 from `runtime/ros2/msg/Landmark.msg`
/// registered in its Jazzy store (checked by `tests/ros2.rs`).
const LANDMARK_HASH: &str =
    "RIHS01_027300e3fc684ffd890555428be2a2343df7e4b5c5eeafd6573264aa162f9b33";

/// `sensor_msgs/msg/Imu`: what a robot's `/imu` carries; its orientation can be the driver's
/// compass (`heading = "imu"`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Imu {
    /// `frame_id` is the IMU's frame.
    pub header: Header,
    /// The IMU's orientation (REP 103: yaw counter-clockwise from x).
    pub orientation: Quaternion,
    /// Row-major, about x, y, z; -1 in its first element when there is no orientation.
    pub orientation_covariance: [f64; 9],
    /// rad/s.
    pub angular_velocity: Vector3,
    /// Row-major.
    pub angular_velocity_covariance: [f64; 9],
    /// m/s².
    pub linear_acceleration: Vector3,
    /// Row-major.
    pub linear_acceleration_covariance: [f64; 9],
}

impl RosMessage for Imu {
    const TYPE_HASH: &'static str = IMU_HASH;
    const TYPE: &'static str = "sensor_msgs/msg/Imu";
    const DEFINITION: &'static str = concat!(
        "std_msgs/Header header\n",
        "geometry_msgs/Quaternion orientation\n",
        "float64[9] orientation_covariance\n",
        "geometry_msgs/Vector3 angular_velocity\n",
        "float64[9] angular_velocity_covariance\n",
        "geometry_msgs/Vector3 linear_acceleration\n",
        "float64[9] linear_acceleration_covariance\n",
        nested!("std_msgs/Header"),
        nested!("builtin_interfaces/Time"),
        nested!("geometry_msgs/Quaternion"),
        nested!("geometry_msgs/Vector3"),
    );
}

/// `pfnav_msgs/msg/Landmark`, pfnav's own message (`runtime/ros2/msg/Landmark.msg`): what the
/// landmark sensor reports, as [`LandmarkReading`] has it, on `/pfnav/landmark`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Landmark {
    /// When it was heard; `frame_id` is `base_link`.
    pub header: Header,
    /// The landmark heard (0-35: `0`-`9`, `A`-`Z`), [`Landmark::NONE`] when none is.
    pub id: u8,
    /// The receiver that heard it: 0-5 horizontal, receiver k facing k·60° clockwise from the
    /// front; [`Landmark::SECTOR_ABOVE`] the upward one.
    pub sector: u8,
    /// In the landmark's near zone.
    pub near: bool,
}

impl Landmark {
    /// `id` when no landmark is heard ([`LandmarkId::NONE`]).
    pub const NONE: u8 = LandmarkId::NONE.0;
    /// The upward receiver's sector ([`LandmarkReading::SECTOR_ABOVE`]).
    pub const SECTOR_ABOVE: u8 = LandmarkReading::SECTOR_ABOVE;

    /// The landmark sensor's `reading` as a message stamped `stamp`, of `base_link`.
    pub fn of_reading(reading: &LandmarkReading, stamp: Time) -> Self {
        Self {
            header: Header {
                stamp,
                frame_id: BASE_FRAME.to_owned(),
            },
            id: reading.id.0,
            sector: reading.sector,
            near: reading.near != 0,
        }
    }

    /// The reading this message reports; `None` when it cannot be one (a sector beyond
    /// [`Landmark::SECTOR_ABOVE`] with a landmark heard). No landmark heard is
    /// [`LandmarkReading::NOTHING`], whatever its sector and near zone say.
    pub fn to_reading(&self) -> Option<LandmarkReading> {
        if self.id == Self::NONE {
            return Some(LandmarkReading::NOTHING);
        }
        (self.sector <= Self::SECTOR_ABOVE).then_some(LandmarkReading {
            id: LandmarkId(self.id),
            sector: self.sector,
            near: u8::from(self.near),
            ..LandmarkReading::NOTHING
        })
    }
}

impl RosMessage for Landmark {
    const TYPE_HASH: &'static str = LANDMARK_HASH;
    const TYPE: &'static str = "pfnav_msgs/msg/Landmark";
    /// `runtime/ros2/msg/Landmark.msg`, then the types it uses.
    const DEFINITION: &'static str = concat!(
        "# pfnav_msgs/msg/Landmark: what pfnav's landmark sensor reports, on /pfnav/landmark. An\n",
        "# infrared beacon on the ceiling sends its id; the robot hears it with six horizontal receivers\n",
        "# and one facing up (only the upward one hears a beacon the robot is under).\n",
        "\n",
        "# The id when no landmark is heard.\n",
        "uint8 NONE=255\n",
        "# The sector of the upward receiver.\n",
        "uint8 SECTOR_ABOVE=6\n",
        "\n",
        "# When the reading was taken; frame_id is the robot's (base_link).\n",
        "std_msgs/Header header\n",
        "# The landmark heard: 0-35 are the map's landmarks 0-9, A-Z; NONE when nothing is heard.\n",
        "uint8 id\n",
        "# The receiver that heard it: 0-5 are the horizontal ones, receiver k facing k x 60 degrees\n",
        "# clockwise from the front (seen from above; 1 is 60 degrees to the right, -60 degrees in\n",
        "# REP 103's counter-clockwise angles) and covering 30 degrees either side; SECTOR_ABOVE is the\n",
        "# upward one. Ignored when id is NONE.\n",
        "uint8 sector\n",
        "# True when the robot is in the landmark's near zone (under it).\n",
        "bool near\n",
        nested!("std_msgs/Header"),
        nested!("builtin_interfaces/Time"),
    );
}

/// `std_msgs/msg/String`: what `/pfnav/events` carries, one JSON object per message.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct StringMsg {
    /// The text.
    pub data: String,
}

impl RosMessage for StringMsg {
    const TYPE_HASH: &'static str =
        "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18";
    const TYPE: &'static str = "std_msgs/msg/String";
    const DEFINITION: &'static str = "string data\n";
}

/// `rcl_interfaces/msg/Log`: what `/rosout` carries.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Log {
    /// When it was logged.
    pub stamp: Time,
    /// [`Log::INFO`] and the like.
    pub level: u8,
    /// The logger's name.
    pub name: String,
    /// The message.
    pub msg: String,
    /// Source file.
    pub file: String,
    /// Source function.
    pub function: String,
    /// Source line.
    pub line: u32,
}

impl Log {
    /// Debug level.
    pub const DEBUG: u8 = 10;
    /// Info level.
    pub const INFO: u8 = 20;
    /// Warning level.
    pub const WARN: u8 = 30;
    /// Error level.
    pub const ERROR: u8 = 40;
    /// Fatal level.
    pub const FATAL: u8 = 50;
}

impl RosMessage for Log {
    const TYPE_HASH: &'static str =
        "RIHS01_e28ce254ca8abc06abf92773b74602cdbf116ed34fbaf294fb9f81da9f318eac";
    const TYPE: &'static str = "rcl_interfaces/msg/Log";
    const DEFINITION: &'static str = concat!(
        "byte DEBUG=10\n",
        "byte INFO=20\n",
        "byte WARN=30\n",
        "byte ERROR=40\n",
        "byte FATAL=50\n",
        "builtin_interfaces/Time stamp\n",
        "uint8 level\n",
        "string name\n",
        "string msg\n",
        "string file\n",
        "string function\n",
        "uint32 line\n",
        nested!("builtin_interfaces/Time"),
    );
}

#[cfg(test)]
mod tests;
