//! The driver of a ROS 2 robot (`robot = "ros2"` on a launch's driver entry), in the simulator's
//! place: every 50 ms tick it turns the robot's newest `/scan` into the PSD ranges of the
//! direction grid (the nearest obstacle per sector, any ray count: `ros2::driver::resample`),
//! its `/odom` (or, with `heading = "imu"`, its `/imu`) into the compass heading and its newest
//! `/pfnav/landmark` (`pfnav_msgs/msg/Landmark`) into the landmark sensor's reading, publishes
//! them as the tick's sensor frame (and the odometry as the pose), and sends the composer's
//! newest command on `/cmd_vel` (`ros2_dds::RobotLink`).
//!
//! It fails safe: a scan older than the entry's `max_age_ticks` ([`SCAN_MAX_AGE_TICKS`] by
//! default, at most [`SCAN_MAX_AGE_LIMIT_TICKS`]), or a command older than the deadman
//! ([`super::DEADMAN_TICKS`]), sends a zero command; a landmark reading that old is no landmark;
//! a bad ray (NaN, negative, under `range_min`) is no reading, never free space, and counted
//! (the process's faults, with messages that did not decode and landmark readings of no
//! receiver); a scan of bad rays only is as none. Real time
//! only: the robot's scans come at its own pace, not the run's. The world is the robot's: no
//! collision or ground truth is known here, so the pose frame carries the odometry alone (its
//! heading too, when the compass is the IMU's).

use super::{DEADMAN_TICKS, Mode, NodeArgs, Status};
use crate::node::composer::late_ns;
use crate::node::driver::AVOID_MAX_AGE_TICKS;
use anyhow::{Context, bail};
use frames::{
    ActiveSetFrame, DirectionGrid, FrameHeader, LandmarkReading, ModuleId, MotorCommand, NodeState,
    PoseFrame, PotentialFrame, SensorFrame, Tick,
};
use ipc::{IpcNode, PeriodicTimer, Topic, topics};
use map::scenario::Scenario;
use ros2::driver::{heading_of, heading_of_imu, resample};
use ros2_dds::RobotLink;

/// By default, a scan older than this many ticks stops the robot (the sensors went silent), and
/// a landmark reading that old is none.
pub const SCAN_MAX_AGE_TICKS: u64 = 2;

/// The most a launch may set that age to (0.5 s): driving on an older scan is driving blind.
pub const SCAN_MAX_AGE_LIMIT_TICKS: u64 = 10;

/// Where a ROS 2 robot's compass heading comes from: a launch entry's `heading`, `pfnav node
/// driver --heading`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Heading {
    /// `/odom`'s orientation (`nav_msgs/msg/Odometry`).
    #[default]
    Odom,
    /// `/imu`'s orientation (`sensor_msgs/msg/Imu`).
    Imu,
}

/// The robot a driver drives: a launch entry's `robot`, `pfnav node driver --robot`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Robot {
    /// The simulator (driver-sim), on the scenario's world.
    #[default]
    Sim,
    /// A ROS 2 robot: its `/scan` and `/odom` in the domain of `ROS_DOMAIN_ID`, `/cmd_vel`
    /// back.
    Ros2,
}

pub(super) fn run(
    node: &IpcNode,
    args: &NodeArgs,
    scenario: &Scenario,
    status: &mut Status,
) -> anyhow::Result<()> {
    if args.mode != Mode::Realtime {
        bail!(
            "a ROS 2 robot (robot = \"ros2\") runs in real time only: its scans come at its own \
             pace (run without --lockstep)"
        );
    }
    let domain = ros2_dds::domain_id_from_env()?;
    let mut link =
        RobotLink::open(domain).with_context(|| format!("joining ROS 2 domain {domain}"))?;
    let robot = scenario.robot;
    let grid = DirectionGrid::new(robot.directions).unwrap_or_default();
    let sensors_out = node.publisher::<SensorFrame>(topics::SENSORS)?;
    let pose_out = node.publisher::<PoseFrame>(topics::POSE)?;
    let commands = node.subscriber::<MotorCommand>(topics::COMMAND)?;
    let avoid = node.subscriber::<PotentialFrame>(topics::potential(ModuleId::AVOID))?;
    let active = node.subscriber::<ActiveSetFrame>(topics::ACTIVE_SET)?;
    let waiter = node.waiter(&[Topic::ActiveSet])?;
    tracing::info!(
        domain,
        heading = ?args.heading,
        max_age_ticks = args.sensor_max_age_ticks,
        "driving a ROS 2 robot: /scan, /odom, /imu, /pfnav/landmark in, /cmd_vel out"
    );
    status.publish(NodeState::Ready);
    let Some(go) = super::wait_for_go(&active, &waiter, status)? else {
        return Ok(());
    };
    status.publish(NodeState::Running);
    super::connect_before_the_first_tick(
        status,
        &[&active, &sensors_out, &pose_out, &commands, &avoid],
    );
    let period = scenario.tick_period;
    let mut timer = PeriodicTimer::starting_at(super::start_ns(args, &go), period.ns());
    let mut sensors = SensorFrame::empty(grid, robot.psd_max_range_cm);
    sensors.tick_us = period.us();
    let mut resampled = [0.0; frames::MAX_DIRECTIONS];
    let mut pose = PoseFrame::default();
    let mut command = MotorCommand::default();
    let mut have_command = false;
    let mut avoid_frame = PotentialFrame::empty(ModuleId::AVOID, grid);
    let mut avoid_tick: Option<Tick> = None;
    let mut scan_tick: Option<Tick> = None;
    // The compass, from /odom or /imu; the pose is the odometry's whatever the compass reads.
    let mut compass = 0.0;
    let mut landmark = LandmarkReading::NOTHING;
    let mut landmark_tick: Option<Tick> = None;
    let max_age = args.sensor_max_age_ticks;
    let (mut scans, mut bad_rays, mut silent_ticks, mut unsafe_commands) = (0u64, 0u64, 0u64, 0u32);
    let (mut landmarks_heard, mut bad_landmarks) = (0u64, 0u64);
    let mut sequence = 0;
    loop {
        let wake = timer.wait();
        if node.termination_requested() {
            break;
        }
        let tick = wake.index;
        // What the robot said since the last tick: its newest scan and odometry.
        if let Some(scan) = link.latest_scan() {
            let ranges = &mut resampled[..sensors.ranges().len()];
            let found = resample(
                &scan,
                robot.psd_min_range_cm,
                robot.psd_max_range_cm,
                ranges,
            );
            bad_rays += u64::from(found.bad);
            scans += 1;
            // A scan of failed rays only says nothing: the modules keep the last ranges, and
            // as for a silent robot the scan goes stale and stops it.
            if found.has_reading() {
                sensors.ranges_mut().copy_from_slice(ranges);
                scan_tick = Some(tick);
            }
        }
        if let Some(odom) = link.latest_odom() {
            pose.heading_rad = heading_of(&odom);
            pose.x_cm = odom.pose.pose.position.x * 100.0;
            pose.y_cm = odom.pose.pose.position.y * 100.0;
            if args.heading == Heading::Odom {
                compass = pose.heading_rad;
            }
        }
        if let Some(imu) = link.latest_imu()
            && args.heading == Heading::Imu
        {
            compass = heading_of_imu(&imu);
        }
        if let Some(message) = link.latest_landmark() {
            match message.to_reading() {
                Some(reading) => {
                    landmark = reading;
                    landmark_tick = Some(tick);
                    landmarks_heard += u64::from(reading.landmark().is_some());
                }
                None => bad_landmarks += 1,
            }
        }
        let scan_fresh = scan_tick.is_some_and(|t| t + max_age >= tick);
        let landmark_fresh = landmark_tick.is_some_and(|t| t + max_age >= tick);
        silent_ticks += u64::from(!scan_fresh);
        // The composer's newest command, unless it or the scan is too old: then stop.
        have_command |= commands.latest_into(&mut command);
        let command_fresh = have_command && command.header.tick + DEADMAN_TICKS >= tick;
        let applied = if command_fresh && scan_fresh {
            command
        } else {
            MotorCommand::default()
        };
        if avoid.latest_into(&mut avoid_frame) {
            avoid_tick = Some(avoid_frame.header.tick);
        }
        // Forward motion without a fresh Avoid frame, judged as the simulator's driver does.
        let avoid_fresh =
            avoid_tick.is_some_and(|t| t + AVOID_MAX_AGE_TICKS >= applied.header.tick);
        if applied.v_cm_s > 0.0 && !avoid_fresh {
            unsafe_commands += 1;
        }
        if !link.command(&applied) {
            status.counters().faults += 1;
        }
        let header = FrameHeader {
            tick,
            sequence,
            generation: args.generation,
            stamp_ns: ipc::monotonic_ns(),
            ..FrameHeader::default()
        };
        sequence += 1;
        sensors.header = header;
        sensors.compass_rad = compass;
        sensors.landmark = if landmark_fresh {
            landmark
        } else {
            LandmarkReading::NOTHING
        };
        sensors.motor_v_cm_s = applied.v_cm_s;
        sensors.motor_omega_rad_s = applied.omega_rad_s;
        pose.header = header;
        pose.unsafe_commands = unsafe_commands;
        pose_out.publish(&pose).context("publishing the pose")?;
        sensors_out
            .publish(&sensors)
            .context("publishing the sensors")?;
        let counters = status.counters();
        counters.faults = bad_rays + bad_landmarks + link.undecoded();
        counters.skipped_periods += wake.skipped;
        counters.max_lateness_ns = counters.max_lateness_ns.max(wake.lateness_ns);
        if wake.lateness_ns > late_ns(period) {
            counters.deadline_misses += 1;
        }
        status.tick(tick);
    }
    tracing::info!(
        scans,
        bad_rays,
        silent_ticks,
        landmarks_heard,
        bad_landmarks,
        undecoded = link.undecoded(),
        unsafe_commands,
        "the ROS 2 robot's run ended"
    );
    // Leave the robot standing.
    link.command(&MotorCommand::default());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::launch::Launch;
    use crate::role::Role;

    #[test]
    fn the_ros2_example_launch_gives_its_driver_the_ros2_robot_and_is_safe() {
        let launch = Launch::parse_named(
            include_str!("../../../../examples/ros2/launch.toml"),
            "examples/ros2/launch.toml",
        )
        .unwrap();
        for p in &launch.process {
            let args = launch.process_args(p, "r1", "small");
            let expected = if p.role == Role::Driver {
                Robot::Ros2
            } else {
                Robot::Sim
            };
            assert_eq!(args.robot, expected, "{}", p.name);
            if p.role == Role::Driver {
                assert_eq!(args.heading, Heading::Odom);
                assert_eq!(args.sensor_max_age_ticks, SCAN_MAX_AGE_TICKS);
            }
        }
        // An entry's heading and max_age_ticks reach the driver of a ROS 2 robot.
        let text = include_str!("../../../../examples/ros2/launch.toml")
            .replace("heading = \"odom\"", "heading = \"imu\"")
            .replace("max_age_ticks = 2        #", "max_age_ticks = 6        #");
        let launch = Launch::parse_named(&text, "launch.toml").unwrap();
        let driver = launch.process.iter().find(|p| p.role == Role::Driver);
        let args = launch.process_args(driver.unwrap(), "r1", "small");
        assert_eq!((args.heading, args.sensor_max_age_ticks), (Heading::Imu, 6));
        // The simulator by default.
        let builtin = Launch::builtin();
        let driver = builtin.process.iter().find(|p| p.role == Role::Driver);
        assert_eq!(
            builtin.process_args(driver.unwrap(), "r1", "small").robot,
            Robot::Sim
        );
    }
}
