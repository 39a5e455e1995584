"""A ROS 2 listener on Eclipse Cyclone DDS, independent of pfnav: subscribes to the topics
`pfnav run --ros2` publishes, as any ROS 2 node would see them (DDS topic `rt/<name>`, type
`<package>::msg::dds_::<Type>_`, the types declared here from their .msg files), and prints each
message it receives as one JSON line: {"topic": "cmd_vel", "rx": <monotonic s>, ...fields}.

    listen.py DOMAIN SECONDS [--until-end]

It listens for SECONDS after the first message arrives (or gives up after 60 s without one),
then prints {"done": true, "counts": {...}} and exits; with --until-end, it stops sooner, half a
second after the run's end (the "end" event on /pfnav/events). The domain is DOMAIN; discovery follows
CYCLONEDDS_URI (the test sets unicast localhost, see tests/ros2.rs).
"""

import json
import math
import sys
import time
from dataclasses import dataclass

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import array, float32, float64, int32, sequence, uint8, uint32
from cyclonedds.internal import InvalidSample
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64
    y: float64
    z: float64


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3
    angular: Vector3


@dataclass
class LaserScan(IdlStruct, typename="sensor_msgs::msg::dds_::LaserScan_"):
    header: Header
    angle_min: float32
    angle_max: float32
    angle_increment: float32
    time_increment: float32
    scan_time: float32
    range_min: float32
    range_max: float32
    ranges: sequence[float32]
    intensities: sequence[float32]


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64
    y: float64
    z: float64


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64
    y: float64
    z: float64
    w: float64


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point
    orientation: Quaternion


@dataclass
class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    pose: Pose
    covariance: array[float64, 36]


@dataclass
class TwistWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    twist: Twist
    covariance: array[float64, 36]


@dataclass
class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    header: Header
    child_frame_id: str
    pose: PoseWithCovariance
    twist: TwistWithCovariance


@dataclass
class Transform(IdlStruct, typename="geometry_msgs::msg::dds_::Transform_"):
    translation: Vector3
    rotation: Quaternion


@dataclass
class TransformStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TransformStamped_"):
    header: Header
    child_frame_id: str
    transform: Transform


@dataclass
class TFMessage(IdlStruct, typename="tf2_msgs::msg::dds_::TFMessage_"):
    transforms: sequence[TransformStamped]


@dataclass
class String(IdlStruct, typename="std_msgs::msg::dds_::String_"):
    data: str


@dataclass
class Log(IdlStruct, typename="rcl_interfaces::msg::dds_::Log_"):
    stamp: Time
    level: uint8
    name: str
    msg: str
    file: str
    function: str
    line: uint32


def finite(x):
    """JSON has no inf: a range beyond reach is written "inf"."""
    return x if math.isfinite(x) else str(x)


def stamp(h):
    return h.stamp.sec + h.stamp.nanosec * 1e-9


def vec(v):
    return {"x": v.x, "y": v.y, "z": v.z}


def as_json(topic, m):
    if topic == "cmd_vel":
        return {"linear": vec(m.linear), "angular": vec(m.angular)}
    if topic == "scan":
        return {
            "frame_id": m.header.frame_id,
            "stamp": stamp(m.header),
            "angle_min": m.angle_min,
            "angle_max": m.angle_max,
            "angle_increment": m.angle_increment,
            "scan_time": m.scan_time,
            "range_min": m.range_min,
            "range_max": m.range_max,
            "ranges": [finite(r) for r in m.ranges],
            "intensities": len(m.intensities),
        }
    if topic == "odom":
        p = m.pose.pose
        return {
            "frame_id": m.header.frame_id,
            "child_frame_id": m.child_frame_id,
            "stamp": stamp(m.header),
            "position": vec(p.position),
            "orientation": {"x": p.orientation.x, "y": p.orientation.y,
                            "z": p.orientation.z, "w": p.orientation.w},
            "linear": vec(m.twist.twist.linear),
            "angular": vec(m.twist.twist.angular),
        }
    if topic == "tf":
        return {"transforms": [
            {"frame_id": t.header.frame_id, "child_frame_id": t.child_frame_id,
             "translation": vec(t.transform.translation)}
            for t in m.transforms]}
    if topic == "pfnav/events":
        return {"data": m.data}
    if topic == "rosout":
        return {"level": m.level, "name": m.name, "msg": m.msg}
    raise ValueError(topic)


def main():
    domain, seconds = int(sys.argv[1]), float(sys.argv[2])
    until_end = "--until-end" in sys.argv[3:]
    ended = None
    dp = DomainParticipant(domain)
    reliable = Policy.Reliability.Reliable(duration(seconds=1))
    qos = {
        # Sensor data: best effort, as ROS 2 subscribes to scans.
        "scan": Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(10)),
        "cmd_vel": Qos(reliable, Policy.History.KeepLast(10)),
        "odom": Qos(reliable, Policy.History.KeepLast(10)),
        "tf": Qos(reliable, Policy.History.KeepLast(100)),
        # Events are kept for late joiners: ask for them.
        "pfnav/events": Qos(reliable, Policy.Durability.TransientLocal,
                            Policy.History.KeepLast(100)),
        "rosout": Qos(reliable, Policy.Durability.TransientLocal, Policy.History.KeepLast(100)),
    }
    types = {"cmd_vel": Twist, "scan": LaserScan, "odom": Odometry, "tf": TFMessage,
             "pfnav/events": String, "rosout": Log}
    readers = {name: DataReader(dp, Topic(dp, "rt/" + name, t), qos=qos[name])
               for name, t in types.items()}
    counts = {name: 0 for name in types}
    first = None
    give_up = time.monotonic() + 60
    while True:
        now = time.monotonic()
        if first is None and now > give_up:
            break
        if first is not None and now > first + seconds:
            break
        if ended is not None and now > ended + 0.5:
            break
        for name, reader in readers.items():
            for m in reader.take(N=100):
                # A writer that goes away (the run's end) is told as a sample without data.
                if isinstance(m, InvalidSample):
                    continue
                rx = time.monotonic()
                if first is None:
                    first = rx
                counts[name] += 1
                line = {"topic": name, "rx": rx}
                line.update(as_json(name, m))
                if (until_end and name == "pfnav/events" and ended is None
                        and json.loads(m.data).get("kind") == "end"):
                    ended = rx
                print(json.dumps(line), flush=True)
        time.sleep(0.002)
    print(json.dumps({"done": True, "counts": counts}), flush=True)


if __name__ == "__main__":
    main()
