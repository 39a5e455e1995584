"""pfnav's frames as ctypes structures: the same layout, field for field, as the Rust frames in
runtime/frames/src/frame.rs, and the same versioned type names (iceoryx2 connects a Python port
to a Rust one only when the payload's type name, size and alignment agree).

When a Rust frame changes, change its class here the same way (and its version in `TYPE_NAME`);
`cargo test -p system-tests --test python` compares every layout below with the Rust one and
names the first field that differs.

Only ctypes: this module imports nothing of iceoryx2, so `python3 -m pfnav.frames` prints the
layouts with any Python 3.
"""

import ctypes
import json
import sys

# runtime/frames/src/grid.rs and frame.rs.
MAX_DIRECTIONS = 64
MAX_MODULES = 8
MAX_PATH = 32
PROCESS_NAME_LEN = 32
PROCESS_NAMES_LEN = 256

u8 = ctypes.c_uint8
u32 = ctypes.c_uint32
u64 = ctypes.c_uint64
f64 = ctypes.c_double

# The Rust newtypes (`#[repr(C)]` over one integer) are their integer here.
ModuleId = u8
ModuleMask = u32
LandmarkId = u8
Tick = u64

LANDMARK_NONE = 0xFF
MODULE_NONE = 0xFF


class Frame(ctypes.Structure):
    """A frame: a ctypes structure with iceoryx2's type name (`type_name()`)."""

    TYPE_NAME = ""

    @classmethod
    def type_name(cls) -> str:
        """The name iceoryx2 compares (the Rust `#[type_name(...)]`)."""
        return cls.TYPE_NAME


class FrameHeader(ctypes.Structure):
    _fields_ = [
        ("tick", Tick),
        ("sequence", u64),
        ("stamp_ns", u64),
        ("generation", u32),
        ("reserved", u32),
    ]


class LandmarkReading(ctypes.Structure):
    _fields_ = [
        ("id", LandmarkId),
        ("sector", u8),
        ("near", u8),
        ("reserved", u8 * 5),
    ]


class SensorFrame(Frame):
    TYPE_NAME = "pfnav.SensorFrame.v2"
    _fields_ = [
        ("header", FrameHeader),
        ("direction_count", u32),
        ("reserved", u32),
        ("ranges_cm", f64 * MAX_DIRECTIONS),
        ("compass_rad", f64),
        ("landmark", LandmarkReading),
        ("motor_v_cm_s", f64),
        ("motor_omega_rad_s", f64),
    ]


class PotentialFrame(Frame):
    TYPE_NAME = "pfnav.PotentialFrame.v1"
    _fields_ = [
        ("header", FrameHeader),
        ("module", ModuleId),
        ("state", u8),
        ("event", u8),
        ("event_landmark", LandmarkId),
        ("claims_control", u8),
        ("reserved", u8 * 3),
        ("direction_count", u32),
        ("pf", f64 * MAX_DIRECTIONS),
        ("tf", f64 * MAX_DIRECTIONS),
    ]


class MotorCommand(Frame):
    TYPE_NAME = "pfnav.MotorCommand.v1"
    _fields_ = [
        ("header", FrameHeader),
        ("v_cm_s", f64),
        ("omega_rad_s", f64),
        ("theta_rad", f64),
        ("phi", f64),
        ("composed", ModuleMask),
        ("stale", ModuleMask),
        ("active_epoch", u64),
        ("admissible", u8),
        ("fail_safe", u8),
        ("reserved", u8 * 6),
    ]


class ActiveSetFrame(Frame):
    TYPE_NAME = "pfnav.ActiveSetFrame.v1"
    _fields_ = [
        ("header", FrameHeader),
        ("modules", ModuleMask),
        ("mission_state", u8),
        ("finished", u8),
        ("reserved", u8 * 2),
        ("gains", f64 * MAX_MODULES),
        ("effective_tick", Tick),
        ("epoch", u64),
        ("events_handled", u64),
    ]


class ModuleControlFrame(Frame):
    TYPE_NAME = "pfnav.ModuleControlFrame.v1"
    _fields_ = [
        ("header", FrameHeader),
        ("epoch", u64),
        ("desired_heading_rad", f64),
        ("next_landmark", LandmarkId),
        ("next_is_goal", u8),
        ("reset", u8),
        ("mission_state", u8),
        ("path_len", u8),
        ("path_index", u8),
        ("reserved", u8 * 2),
        ("path", LandmarkId * MAX_PATH),
    ]


class MissionEventFrame(Frame):
    TYPE_NAME = "pfnav.MissionEventFrame.v1"
    _fields_ = [
        ("header", FrameHeader),
        ("kind", u8),
        ("landmark", LandmarkId),
        ("new_state", u8),
        ("reserved", u8 * 5),
    ]


class PoseFrame(Frame):
    TYPE_NAME = "pfnav.PoseFrame.v2"
    _fields_ = [
        ("header", FrameHeader),
        ("x_cm", f64),
        ("y_cm", f64),
        ("heading_rad", f64),
        ("collisions", u64),
        ("path_length_cm", f64),
        ("min_clearance_cm", f64),
        ("trajectory_hash", u64),
        ("wrong_corridor_entries", u32),
        ("unsafe_commands", u32),
        ("longest_stall_ticks", u64),
    ]


class NodeStatusFrame(Frame):
    TYPE_NAME = "pfnav.NodeStatusFrame.v3"
    _fields_ = [
        ("header", FrameHeader),
        ("role", u8),
        ("state", u8),
        ("module", u8),
        ("standby", u8),
        ("pid", u32),
        ("ticks", u64),
        ("deadline_misses", u64),
        ("skipped_periods", u64),
        ("max_lateness_ns", u64),
        ("faults", u64),
        ("fail_safe_ticks", u64),
        ("loop_ticks", u64),
        ("loop_allocations", u64),
        ("allocations_counted", u8),
        ("reserved", u8 * 7),
    ]


class RestartRequestFrame(Frame):
    TYPE_NAME = "pfnav.RestartRequestFrame.v2"
    _fields_ = [
        ("header", FrameHeader),
        ("request_id", u64),
        ("action", u8),
        ("reserved", u8 * 7),
        ("name", u8 * PROCESS_NAME_LEN),
    ]


class RestartReplyFrame(Frame):
    TYPE_NAME = "pfnav.RestartReplyFrame.v2"
    _fields_ = [
        ("header", FrameHeader),
        ("request_id", u64),
        ("outcome", u8),
        ("reserved", u8 * 3),
        ("old_pid", u32),
        ("new_pid", u32),
        ("generation", u32),
        ("names", u8 * PROCESS_NAMES_LEN),
    ]


class ComposedFrame(Frame):
    TYPE_NAME = "pfnav.ComposedFrame.v1"
    _fields_ = [
        ("header", FrameHeader),
        ("now_ns", u64),
        ("has_now", u8),
        ("has_speed_cap", u8),
        ("reserved", u8 * 2),
        ("present", ModuleMask),
        ("lateness_ns", u64),
        ("skipped_periods", u64),
        ("active", ActiveSetFrame),
        ("command", MotorCommand),
        ("composed", f64 * MAX_DIRECTIONS),
        ("speed_cap", f64 * MAX_DIRECTIONS),
        ("frames", PotentialFrame * MAX_MODULES),
    ]


class RunNoticeFrame(Frame):
    TYPE_NAME = "pfnav.RunNoticeFrame.v1"
    _fields_ = [
        ("header", FrameHeader),
        ("kind", u8),
        ("event", u8),
        ("landmark", LandmarkId),
        ("from_state", u8),
        ("to_state", u8),
        ("path_len", u8),
        ("role", u8),
        ("module", u8),
        ("generation", u32),
        ("reserved", u32),
        ("path", LandmarkId * MAX_PATH),
        ("steps", u64),
        ("collisions", u64),
        ("trajectory_hash", u64),
        ("name", u8 * PROCESS_NAME_LEN),
    ]


class RecordProgressFrame(Frame):
    TYPE_NAME = "pfnav.RecordProgressFrame.v1"
    _fields_ = [
        ("header", FrameHeader),
        ("written", u64),
    ]


# Every frame, in frame.rs order.
FRAMES = [
    SensorFrame,
    PotentialFrame,
    MotorCommand,
    ActiveSetFrame,
    ModuleControlFrame,
    MissionEventFrame,
    PoseFrame,
    NodeStatusFrame,
    RestartRequestFrame,
    RestartReplyFrame,
    ComposedFrame,
    RunNoticeFrame,
    RecordProgressFrame,
]

# Codes stored in frames (frame.rs: NodeState, MissionEventKind).
NODE_STARTING, NODE_READY, NODE_RUNNING, NODE_EXITING, NODE_FAILED = range(5)
EVENT_ARRIVAL, EVENT_NEXT, EVENT_FOUND, EVENT_LOST, EVENT_GOAL = range(1, 6)

_SCALARS = {
    ctypes.c_uint8: "u8",
    ctypes.c_uint16: "u16",
    ctypes.c_uint32: "u32",
    ctypes.c_uint64: "u64",
    ctypes.c_int32: "i32",
    ctypes.c_int64: "i64",
    ctypes.c_double: "f64",
}


def kind_of(t) -> str:
    """A field type as Rust writes it: `u8`, `[f64; 64]`, or a structure's name."""
    if t in _SCALARS:
        return _SCALARS[t]
    if issubclass(t, ctypes.Array):
        return f"[{kind_of(t._type_)}; {t._length_}]"
    return t.__name__


def layout(t) -> dict:
    """A structure's layout: size, alignment and each field's offset, size and kind; nested
    structures' own layouts under `structs`."""
    fields = []
    structs = {}
    for name, field_type in t._fields_:
        descriptor = getattr(t, name)
        fields.append(
            {
                "name": name,
                "offset": descriptor.offset,
                "size": descriptor.size,
                "kind": kind_of(field_type),
            }
        )
        inner = field_type
        while issubclass(inner, ctypes.Array):
            inner = inner._type_
        if issubclass(inner, ctypes.Structure):
            structs[inner.__name__] = layout(inner)
            structs.update(structs[inner.__name__].pop("structs"))
    return {
        "size": ctypes.sizeof(t),
        "align": ctypes.alignment(t),
        "fields": fields,
        "structs": structs,
    }


def layouts() -> dict:
    """Every frame's layout by its type name."""
    return {frame.type_name(): layout(frame) for frame in FRAMES}


if __name__ == "__main__":
    json.dump(layouts(), sys.stdout, indent=1)
    sys.stdout.write("\n")
