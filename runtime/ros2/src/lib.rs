//! ROS 2's side of pfnav. [`msg`] holds the standard ROS 2 messages pfnav speaks, as serde
//! types whose CDR form is ROS 2's, and makes them from the frames: the command as a
//! `geometry_msgs/msg/Twist`, the PSDs as a `sensor_msgs/msg/LaserScan`, the simulator's pose as
//! `nav_msgs/msg/Odometry` and `tf2_msgs/msg/TFMessage`. [`bag`] writes a run record as a ROS 2
//! bag (rosbag2's MCAP storage and `metadata.yaml`) of those messages. [`driver`] goes the other
//! way: a ROS 2 robot's scan and odometry (or IMU) as the PSD ranges and compass heading the
//! modules read; its landmark sensor speaks pfnav's own `pfnav_msgs/msg/Landmark`
//! (`msg/Landmark.msg`, [`msg::Landmark`]).
//!
//! Conventions (REP 103, REP 105): metres, radians, x forward, z up, angles counter-clockwise
//! positive; the frames' angles are clockwise-positive and their lengths in cm, and every
//! conversion here says which way it goes.

pub mod bag;
pub mod driver;
pub mod msg;
