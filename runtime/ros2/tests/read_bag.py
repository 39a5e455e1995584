"""Reads a ROS 2 bag with rosbags, a reader that shares no code with pfnav, and prints what it
found as one JSON object: the bag's times and count, and per topic its type, its
metadata's type hash and the hash rosbags computes for the type, its count, whether each message
decodes alike with ROS 2 Jazzy's definitions and with the definitions stored in the bag, and a
few decoded fields of its first message; every event's text, every command's (linear.x,
angular.z) and every odometry's position (x, y), as the bits of each float64.

Usage: read_bag.py BAG_DIR
"""

import json
import struct
import sys
from pathlib import Path

from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore


def plain(value):
    """A decoded message as JSON-able data, field by field."""
    if hasattr(value, "__dataclass_fields__"):
        return {name: plain(getattr(value, name)) for name in value.__dataclass_fields__}
    if hasattr(value, "tolist"):
        return [plain(v) for v in value.tolist()]
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, float) and value != value:
        return "nan"
    if isinstance(value, float) and value in (float("inf"), float("-inf")):
        return "inf" if value > 0 else "-inf"
    return value


def bits(value):
    """A float64's IEEE 754 bits, so that JSON carries it exactly."""
    return struct.unpack("<Q", struct.pack("<d", value))[0]


def first_fields(topic, msg):
    """The fields of the first message of `topic` the test compares with the record."""
    if topic == "/cmd_vel":
        return {"linear_x": msg.linear.x, "angular_z": msg.angular.z}
    if topic == "/scan":
        return {
            "stamp": [msg.header.stamp.sec, msg.header.stamp.nanosec],
            "frame_id": msg.header.frame_id,
            "angle_min": msg.angle_min,
            "angle_increment": msg.angle_increment,
            "range_max": msg.range_max,
            "scan_time": msg.scan_time,
            "ranges": plain(msg.ranges),
        }
    if topic == "/odom":
        p = msg.pose.pose
        return {
            "frame_id": msg.header.frame_id,
            "child_frame_id": msg.child_frame_id,
            "x": p.position.x,
            "y": p.position.y,
            "qz": p.orientation.z,
            "qw": p.orientation.w,
            "twist_linear_x": msg.twist.twist.linear.x,
        }
    if topic == "/tf":
        t = msg.transforms[0]
        return {
            "count": len(msg.transforms),
            "frame_id": t.header.frame_id,
            "child_frame_id": t.child_frame_id,
            "x": t.transform.translation.x,
            "y": t.transform.translation.y,
        }
    return {}


def main():
    bag = Path(sys.argv[1])
    jazzy = get_typestore(Stores.ROS2_JAZZY)
    own = get_typestore(Stores.EMPTY)
    topics = {}
    with Reader(bag) as reader:
        for connection in reader.connections:
            own.register(get_types_from_msg(connection.msgdef.data, connection.msgtype))
        for connection in reader.connections:
            topics[connection.topic] = {
                "type": connection.msgtype,
                "metadata_count": connection.msgcount,
                "definition_format": connection.msgdef.format.name,
                "metadata_hash": connection.digest,
                "jazzy_hash": jazzy.hash_rihs01(connection.msgtype),
                "own_definition_hash": own.hash_rihs01(connection.msgtype),
                "qos": [q.reliability.name for q in connection.ext.offered_qos_profiles],
                "count": 0,
                "same_with_own_definitions": True,
                "times": [],
            }
        events = []
        for connection, timestamp, data in reader.messages():
            topic = topics[connection.topic]
            msg = jazzy.deserialize_cdr(data, connection.msgtype)
            again = own.deserialize_cdr(data, connection.msgtype)
            if json.dumps(plain(msg)) != json.dumps(plain(again)):
                topic["same_with_own_definitions"] = False
            if topic["count"] == 0:
                topic["first"] = first_fields(connection.topic, msg)
            if jazzy.serialize_cdr(msg, connection.msgtype) != bytes(data):
                topic.setdefault("reserialised_differently", topic["count"])
            topic["count"] += 1
            topic["times"].append(timestamp)
            if connection.topic == "/pfnav/events":
                events.append(msg.data)
            elif connection.topic == "/cmd_vel":
                topic.setdefault("series", []).append([bits(msg.linear.x), bits(msg.angular.z)])
            elif connection.topic == "/odom":
                p = msg.pose.pose.position
                topic.setdefault("series", []).append([bits(p.x), bits(p.y)])
        print(
            json.dumps(
                {
                    "start_time": reader.start_time,
                    "end_time": reader.end_time,
                    "duration": reader.duration,
                    "message_count": reader.message_count,
                    "ros_distro": reader.ros_distro,
                    "topics": topics,
                    "events": events,
                }
            )
        )


if __name__ == "__main__":
    main()
