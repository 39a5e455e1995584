"""A ROS 2 robot played on Eclipse Cyclone DDS, independent of pfnav: publishes /scan
(sensor_msgs/LaserScan, 360 rays, best effort), /odom (nav_msgs/Odometry) and /pfnav/landmark
(pfnav_msgs/msg/Landmark, declared here from runtime/ros2/msg/Landmark.msg, best effort) and
/imu (sensor_msgs/msg/Imu, best effort: an IMU whose world frame is turned IMU_OFFSET from
odometry's, so that its yaw is odometry's plus IMU_OFFSET) at 20 Hz, drives a unicycle from the /cmd_vel (geometry_msgs/Twist) it receives, and goes through
phases:

    clear   nothing in reach, no landmark heard          (until the robot has moved forward,
                                                           at most 30 s)
    wall    a wall 15 cm ahead (the front rays);          (WALL_S)
            landmark LANDMARK heard by receiver SECTOR, then from above in its near zone
    silent  no /scan and no /pfnav/landmark, /odom still  (SILENT_S)

Each /cmd_vel it receives is printed as a JSON line {"phase", "since" (s into the phase),
"linear_x", "angular_z"}, each phase change as {"phase", "start": true}; at the end
{"done": true}. Usage: robot.py DOMAIN. Discovery follows CYCLONEDDS_URI.
"""

import json
import math
import sys
import time

from dataclasses import dataclass

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import uint8
from cyclonedds.internal import InvalidSample
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

from cyclonedds.idl.types import array, float64

from listen import (Header, LaserScan, Odometry, Point, Pose, PoseWithCovariance,
                    Quaternion, Time, Twist, TwistWithCovariance, Vector3)

TICK = 0.05
RAYS = 360
WALL_S = 2.0
SILENT_S = 1.5
FORWARD_NEEDED = 5  # forward commands before the wall comes
NONE = 255  # Landmark.NONE
ABOVE = 6  # Landmark.SECTOR_ABOVE
LANDMARK = 2  # the small scenario's second landmark, the next after the start
SECTOR = 1  # 60 degrees to the right
IMU_OFFSET = 0.1  # rad, counter-clockwise


@dataclass
class Imu(IdlStruct, typename="sensor_msgs::msg::dds_::Imu_"):
    header: Header
    orientation: Quaternion
    orientation_covariance: array[float64, 9]
    angular_velocity: Vector3
    angular_velocity_covariance: array[float64, 9]
    linear_acceleration: Vector3
    linear_acceleration_covariance: array[float64, 9]


@dataclass
class Landmark(IdlStruct, typename="pfnav_msgs::msg::dds_::Landmark_"):
    header: Header
    id: uint8
    sector: uint8
    near: bool


def stamp(now):
    return Time(int(now), int((now % 1) * 1e9))


def main():
    domain = int(sys.argv[1])
    dp = DomainParticipant(domain)
    reliable = Policy.Reliability.Reliable(duration(seconds=1))
    scan_w = DataWriter(dp, Topic(dp, "rt/scan", LaserScan),
                        qos=Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(5)))
    odom_w = DataWriter(dp, Topic(dp, "rt/odom", Odometry),
                        qos=Qos(reliable, Policy.History.KeepLast(10)))
    landmark_w = DataWriter(dp, Topic(dp, "rt/pfnav/landmark", Landmark),
                            qos=Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(5)))
    imu_w = DataWriter(dp, Topic(dp, "rt/imu", Imu),
                       qos=Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(5)))
    cmd_r = DataReader(dp, Topic(dp, "rt/cmd_vel", Twist),
                       qos=Qos(reliable, Policy.History.KeepLast(10)))
    x = y = yaw = 0.0
    v = w = 0.0
    phase, phase_start = "clear", time.monotonic()
    print(json.dumps({"phase": phase, "start": True}), flush=True)
    forward = 0
    give_up = phase_start + 30
    next_tick = time.monotonic()
    zero = [0.0] * 36
    while True:
        now = time.monotonic()
        since = now - phase_start
        if phase == "clear" and (forward >= FORWARD_NEEDED or now > give_up):
            phase, phase_start, since = "wall", now, 0.0
            print(json.dumps({"phase": phase, "start": True}), flush=True)
        elif phase == "wall" and since > WALL_S:
            phase, phase_start, since = "silent", now, 0.0
            print(json.dumps({"phase": phase, "start": True}), flush=True)
        elif phase == "silent" and since > SILENT_S:
            break
        for m in cmd_r.take(N=100):
            # A writer that goes away is told as a sample without data.
            if isinstance(m, InvalidSample):
                continue
            v, w = m.linear.x, m.angular.z
            forward += phase == "clear" and v > 0
            print(json.dumps({"phase": phase, "since": since, "linear_x": v,
                              "angular_z": w}), flush=True)
        # The unicycle, one tick.
        yaw += w * TICK
        x += v * math.cos(yaw) * TICK
        y += v * math.sin(yaw) * TICK
        wall_time = time.time()
        header = Header(stamp(wall_time), "odom")
        odom_w.write(Odometry(
            header, "base_link",
            PoseWithCovariance(Pose(Point(x, y, 0.0), Quaternion(
                0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))), zero),
            TwistWithCovariance(Twist(Vector3(v, 0.0, 0.0), Vector3(0.0, 0.0, w)), zero)))
        imu_yaw = yaw + IMU_OFFSET
        nine = [0.0] * 9
        imu_w.write(Imu(Header(stamp(wall_time), "imu_link"),
                        Quaternion(0.0, 0.0, math.sin(imu_yaw / 2), math.cos(imu_yaw / 2)), nine,
                        Vector3(0.0, 0.0, w), nine, Vector3(0.0, 0.0, 9.81), nine))
        if phase != "silent":
            ranges = [math.inf] * RAYS
            if phase == "wall":
                # The front: rays within ±20° of straight ahead (index RAYS/2, angle 0).
                for k in range(-20, 21):
                    ranges[RAYS // 2 + k] = 0.15 / math.cos(math.radians(k))
            # A bad ray or two, which the driver must take as no reading.
            ranges[10] = math.nan
            ranges[20] = -1.0
            if phase == "wall" and since > WALL_S / 2:
                landmark = Landmark(Header(stamp(wall_time), "base_link"), LANDMARK, ABOVE, True)
            elif phase == "wall":
                landmark = Landmark(Header(stamp(wall_time), "base_link"), LANDMARK, SECTOR, False)
            else:
                landmark = Landmark(Header(stamp(wall_time), "base_link"), NONE, 0, False)
            landmark_w.write(landmark)
            scan_w.write(LaserScan(
                Header(stamp(wall_time), "base_link"), -math.pi,
                -math.pi + 2 * math.pi * (RAYS - 1) / RAYS, 2 * math.pi / RAYS,
                0.0, TICK, 0.0, 4.0, ranges, []))
        next_tick += TICK
        time.sleep(max(0.0, next_tick - time.monotonic()))
    print(json.dumps({"done": True}), flush=True)


if __name__ == "__main__":
    main()
