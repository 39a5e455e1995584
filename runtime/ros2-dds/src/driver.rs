//! [`RobotLink`]: pfnav as the brain of a ROS 2 robot: the ROS 2 node `/pfnav/driver` reads the
//! robot's `/scan`, `/imu` and `/pfnav/landmark` (sensor-data QoS, best effort, which a reliable
//! publisher matches too) and `/odom` (reliable), and publishes `/cmd_vel` (reliable), in place
//! of the simulator. What the messages mean to the modules is
//! the pure `ros2::driver`'s; this only carries them.

use crate::Error;
use crate::bridge::{RELIABLE, SENSOR_DATA, dds, join, subscription_to, topic};
use frames::MotorCommand;
use ros2::msg::{Imu, Landmark, LaserScan, Odometry, Twist};
use ros2_client::dds::{Context, Node, Publisher, Subscription};

/// The ROS 2 node of a driver playing a ROS 2 robot.
pub struct RobotLink {
    // The endpoints first: they are dropped before the node and the context they live in.
    scan: Subscription<LaserScan>,
    odom: Subscription<Odometry>,
    imu: Subscription<Imu>,
    landmark: Subscription<Landmark>,
    cmd_vel: Publisher<Twist>,
    _node: Node,
    _context: Context,
    /// Messages that came but did not decode.
    undecoded: u64,
}

impl std::fmt::Debug for RobotLink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RobotLink")
            .field("undecoded", &self.undecoded)
            .finish_non_exhaustive()
    }
}

impl RobotLink {
    /// Joins DDS domain `domain` as the ROS 2 node `/pfnav/driver`.
    pub fn open(domain: u16) -> Result<Self, Error> {
        let (context, mut node) = join(domain, "driver")?;
        let scan = subscription_to::<LaserScan>(&mut node, "scan", &SENSOR_DATA)?;
        let odom = subscription_to::<Odometry>(&mut node, "odom", &RELIABLE)?;
        let imu = subscription_to::<Imu>(&mut node, "imu", &SENSOR_DATA)?;
        let landmark_topic = topic::<Landmark>(&mut node, "/pfnav", "landmark", &SENSOR_DATA)?;
        let landmark = node
            .create_subscription(&landmark_topic, None)
            .map_err(dds("creating a subscription"))?;
        let cmd_vel_topic = topic::<Twist>(&mut node, "/", "cmd_vel", &RELIABLE)?;
        let cmd_vel = node
            .create_publisher(&cmd_vel_topic, None)
            .map_err(dds("creating a publisher"))?;
        Ok(Self {
            scan,
            odom,
            imu,
            landmark,
            cmd_vel,
            _node: node,
            _context: context,
            undecoded: 0,
        })
    }

    /// The newest scan that came since the last call, if any.
    pub fn latest_scan(&mut self) -> Option<LaserScan> {
        latest(&self.scan, &mut self.undecoded)
    }

    /// The newest odometry that came since the last call, if any.
    pub fn latest_odom(&mut self) -> Option<Odometry> {
        latest(&self.odom, &mut self.undecoded)
    }

    /// The newest IMU reading that came since the last call, if any.
    pub fn latest_imu(&mut self) -> Option<Imu> {
        latest(&self.imu, &mut self.undecoded)
    }

    /// The newest landmark reading that came since the last call, if any.
    pub fn latest_landmark(&mut self) -> Option<Landmark> {
        latest(&self.landmark, &mut self.undecoded)
    }

    /// Messages that came but did not decode, so far.
    pub fn undecoded(&self) -> u64 {
        self.undecoded
    }

    /// Sends `command` on `/cmd_vel`; false when RustDDS refused it.
    pub fn command(&self, command: &MotorCommand) -> bool {
        self.cmd_vel.publish(Twist::of_command(command)).is_ok()
    }
}

/// Takes everything `subscription` holds and keeps the newest.
fn latest<M: serde::de::DeserializeOwned + 'static>(
    subscription: &Subscription<M>,
    undecoded: &mut u64,
) -> Option<M> {
    let mut newest = None;
    loop {
        match subscription.take() {
            Ok(Some((message, _))) => newest = Some(message),
            Ok(None) => return newest,
            Err(_) => *undecoded += 1,
        }
    }
}
