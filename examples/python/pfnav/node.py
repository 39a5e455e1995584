"""The node protocol of a pfnav module process, for a behaviour written in Python.

`run_module(behaviour, slot)` does what a Rust module process does (runtime/launch/src/node/
module.rs and node/mod.rs): it reads the arguments the supervisor appends to a launch `command`,
joins the run's iceoryx2 services, reports its status (Starting, Ready, Running at least every
100 ms, Exiting or Failed), waits for the supervisor's module control, answers every sensor
frame once with `behaviour.step(sensors, control)` and ends on SIGTERM or SIGINT.

Joining the run, as the Rust processes do (runtime/ipc):

- the config: iceoryx2's defaults with the run's file prefix `pfnav.<run id>.` and the user's
  private root (`$XDG_RUNTIME_DIR/iceoryx2` when that directory is the user's own and not
  writable by others, else `/dev/shm/iceoryx2-<uid>`), which must exist, be this user's and be
  writable by nobody else (the supervisor made it before it started us);
- the service names `pfnav/<run id>/<topic>` and `.../notify`, and every service opened with
  the run's QoS (runtime/ipc/src/port.rs: QoS are requirements that must agree);
- the service variant: the Rust processes use `PrivateIpc`, iceoryx2's `ipc::Service` with one
  storage changed, the node-id counter's (the "global management segment": a file in the private
  root instead of a POSIX shared-memory object in /dev/shm). The Python package offers only
  `ServiceType.Ipc`, whose every other storage is the same, so its ports connect to the Rust
  ones; its own node-id counter is a shared-memory object `/dev/shm/pfnav.<run id>.*global_mgmt`
  (node ids also hold the pid and the time, so two counters give no clash). iceoryx2 makes that
  object 0666; this helper refuses one that is not the user's and makes it 0600 once the node
  exists, and the run's cleanup removes it with the run's other files.
"""

import argparse
import ctypes
import os
import signal
import stat
import sys
import time
import traceback
from pathlib import Path

import iceoryx2 as iox2

from . import frames as f
from .args import FLAGS, HEARTBEAT_NS, USER_MODULE_ROLE
from .scenario import module_parameters

# How long one wait lasts before the loop looks again (node/mod.rs: POLL).
POLL_MS = 20


def module_name(slot: int) -> str:
    """The name of the module of `slot` (frames: ModuleId::name)."""
    return f.MODULE_NAMES[slot] if 0 <= slot < len(f.MODULE_NAMES) else "module"


# The built-in modules' slots (ModuleId::AVOID, COMPASS, MAPNAVI) and names: a module in any
# other slot is named by the scenario entry that declares it.
BUILT_IN_NAMES = dict(enumerate(f.MODULE_NAMES[:3]))

# runtime/ipc/src/port.rs: the QoS every process requests (QoS given on open are requirements
# that must agree with the service's). QOS for most topics; RECORDED_QOS for the topics a
# recorder must not miss a frame of (a recorder may buffer 64 and the writer keeps 64 for a late
# subscriber; our subscribers still ask for the latest only); COMPOSED_QOS for the composed
# ticks. Event services: max_notifiers, max_listeners and max_nodes of QOS.
# PORTS_PER_TOPIC = 2 * MAX_MODULES (32).
QOS = dict(
    max_publishers=64,
    max_subscribers=64,
    max_nodes=128,
    subscriber_max_buffer_size=1,
    subscriber_max_borrowed_samples=2,
    history_size=1,
    safe_overflow=True,
    max_notifiers=64,
    max_listeners=64,
)
RECORDER_BUFFER = 64
RECORDED_QOS = dict(QOS, subscriber_max_buffer_size=RECORDER_BUFFER, history_size=RECORDER_BUFFER)
COMPOSED_QOS = dict(RECORDED_QOS, max_subscribers=8)
# names.rs: Topic::is_recorded, by topic path.
RECORDED_TOPICS = {"composed", "sensors", "pose", "notices"}

# The frame each topic carries, by topic name ("potential" for every module's): topics.rs, the
# typed topics (tests/python.rs compares the two). A port takes its frame type from here.
TOPIC_FRAMES = {
    "sensors": f.SensorFrame,
    "potential": f.PotentialFrame,
    "command": f.MotorCommand,
    "active-set": f.ActiveSetFrame,
    "control": f.ModuleControlFrame,
    "events": f.MissionEventFrame,
    "pose": f.PoseFrame,
    "status": f.NodeStatusFrame,
    "restart/request": f.RestartRequestFrame,
    "restart/reply": f.RestartReplyFrame,
    "composed": f.ComposedFrame,
    "notices": f.RunNoticeFrame,
    "record/progress": f.RecordProgressFrame,
}


def empty_frame(sensors: f.SensorFrame, slot: int) -> f.PotentialFrame:
    """A module's empty PotentialFrame for `sensors`, on their grid (a foreign direction count
    reads as the paper's 8, as SensorFrame::grid): PF 0 and TF 0 in every direction."""
    n = sensors.direction_count
    if not (4 <= n <= f.MAX_DIRECTIONS and n % 2 == 0):
        n = 8
    frame = f.PotentialFrame()
    frame.module = slot
    frame.event_landmark = f.LANDMARK_NONE
    frame.direction_count = n
    return frame


def qos_of(topic: str) -> dict:
    """The QoS of the topic with path `topic` (port.rs: qos_of)."""
    if topic == "composed":
        return COMPOSED_QOS
    return RECORDED_QOS if topic in RECORDED_TOPICS else QOS


ROOT_IN_RUNTIME_DIR = "iceoryx2"
# As runtime/ipc/src/root_dir.rs: a listener's socket path (root, run prefix, id) must fit sun_path.
MAX_ROOT_LEN = 30


class ProtocolError(Exception):
    """The module cannot join the run; the message says why."""


def describe(error: Exception) -> str:
    """An exception as one line: its type and, if it has one, its message."""
    text = str(error)
    return f"{type(error).__name__}: {text}" if text else type(error).__name__


# What a `Waiter.wait` saw.
READY, TIMED_OUT, TERMINATE = "ready", "timed out", "terminate"


def parse_args(argv):
    """The arguments the supervisor appends to a launch `command`: every flag of a pfnav
    process (`FLAGS`, generated from NodeArgs in runtime/launch/src/node/args.rs), as
    supervisor/process.rs: node_args sets them for a module. A flag of another role is taken
    and left unused. `--spin-us` too: this loop always blocks at once (a Python round costs more
    than the spin would save)."""
    parser = argparse.ArgumentParser(
        description="A pfnav behaviour module in Python: started by the supervisor of a run "
        "(a launch description's `command`), never by hand."
    )
    for flag in FLAGS:
        options = {"help": flag.help.replace("%", "%%")}
        if flag.kind == "switch":
            options["action"] = "store_true"
        else:
            options["type"] = int if flag.kind == "int" else str
            if flag.repeated:
                options["action"] = "append"
                options["default"] = []
            else:
                options["default"] = flag.default
            if flag.choices:
                options["choices"] = flag.choices
            if flag.required:
                options["required"] = True
        parser.add_argument(flag.name, **options)
    return parser.parse_args(argv)


def private_root() -> Path:
    """The user's private iceoryx2 root, chosen as runtime/ipc/src/root_dir.rs chooses it."""
    uid = os.geteuid()
    runtime_dir = os.environ.get("XDG_RUNTIME_DIR")
    if runtime_dir:
        directory = Path(runtime_dir)
        root = directory / ROOT_IN_RUNTIME_DIR
        try:
            meta = directory.stat()
            if (
                directory.is_absolute()
                and len(os.fsencode(root)) <= MAX_ROOT_LEN
                and stat.S_ISDIR(meta.st_mode)
                and meta.st_uid == uid
                and meta.st_mode & 0o022 == 0
            ):
                return root
        except OSError:
            pass
    return Path("/dev/shm") / f"iceoryx2-{uid}"


def check_private(path: Path) -> None:
    """Refuses `path` unless it is a directory of this user that nobody else can write."""
    try:
        meta = os.lstat(path)
    except OSError as error:
        raise ProtocolError(f"iceoryx2 root {path}: {error.strerror} (is the run's supervisor up?)")
    mode = stat.S_IMODE(meta.st_mode)
    if not stat.S_ISDIR(meta.st_mode):
        raise ProtocolError(f"iceoryx2 root {path} is not a directory (mode {mode:04o})")
    if meta.st_uid != os.geteuid():
        raise ProtocolError(
            f"iceoryx2 root {path} belongs to uid {meta.st_uid} (mode {mode:04o}), not to us"
        )
    if mode & 0o022:
        raise ProtocolError(f"iceoryx2 root {path} is writable by others (mode {mode:04o})")


def resource_prefix(run_id: str) -> str:
    """The iceoryx2 file prefix of a run (runtime/ipc/src/isolation.rs)."""
    return f"pfnav.{run_id}."


def run_config(run_id: str, root: Path):
    """The iceoryx2 config of every process of run `run_id` (isolation.rs: run_config)."""
    config = iox2.config.default()
    config.global_cfg.prefix = iox2.FileName.new(resource_prefix(run_id))
    config.global_cfg.root_path = iox2.Path.new(str(root))
    return config


def topic_path(topic: str, slot: int = 0) -> str:
    """A topic's path below the run (runtime/ipc/src/names.rs: Topic::path)."""
    if topic == "potential":
        return f"module/{module_name(slot)}/potential"
    return topic


def service_name(run_id: str, topic: str, slot: int = 0, event: bool = False) -> str:
    """`pfnav/<run id>/<topic>` or its event service `.../notify` (names.rs: service_name)."""
    name = f"pfnav/{run_id}/{topic_path(topic, slot)}"
    return f"{name}/notify" if event else name


def answers_service_name(run_id: str) -> str:
    """The event every module's potential publisher notifies (port.rs: answers_service_name)."""
    return f"pfnav/{run_id}/answers/notify"


# port.rs: ANSWER_ANY_SLOT, the answers event id that names no slot (iceoryx2's default, a plain
# notify()): the composer then reads every module's topic.
ANSWER_ANY_SLOT = 0
# port.rs: ANSWER_EVENT_ID_MAX, the answers service's largest event id (the last slot's): each
# wait of the composer's listener touches a counter per id.
ANSWER_EVENT_ID_MAX = 32


def answer_event_id(slot: int) -> int:
    """The event id a module's potential publisher notifies the answers service with, its slot
    plus one (port.rs: answer_event_id): the composer reads only the topics of the slots that
    answered."""
    return slot + 1


def shm_management_segments(run_id: str):
    """The POSIX shared-memory objects of the run's node-id counter that a Python node uses."""
    prefix = resource_prefix(run_id)
    try:
        names = os.listdir("/dev/shm")
    except OSError:
        return []
    return [
        Path("/dev/shm") / n for n in names if n.startswith(prefix) and n.endswith("global_mgmt")
    ]


def set_parent_death_signal() -> None:
    """Dies with the supervisor (PR_SET_PDEATHSIG, as every Rust node)."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        pr_set_pdeathsig = 1
        libc.prctl(pr_set_pdeathsig, ctypes.c_ulong(signal.SIGKILL), ctypes.c_ulong(0),
                   ctypes.c_ulong(0), ctypes.c_ulong(0))
    except (OSError, AttributeError):
        pass


def apply_scheduling(args) -> None:
    """The launch's `cpus` and, in real time, its `priority` (SCHED_FIFO) with locked memory,
    as node/mod.rs applies them; lockstep keeps the normal scheduler, having no deadline. A
    refusal is reported and the module runs on without it."""
    cpus = ",".join(args.cpus)
    if cpus:
        try:
            os.sched_setaffinity(0, {int(c) for c in cpus.split(",")})
        except (OSError, ValueError) as error:
            print(f"CPU affinity {cpus} refused: {error}", file=sys.stderr)
    if args.priority > 0 and args.mode == "realtime":
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(args.priority))
        except OSError as error:
            print(f"SCHED_FIFO priority {args.priority} refused: {error}", file=sys.stderr)
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.mlockall(3) != 0:  # MCL_CURRENT | MCL_FUTURE
            print(f"mlockall refused: {os.strerror(ctypes.get_errno())}", file=sys.stderr)


def monotonic_ns() -> int:
    return time.clock_gettime_ns(time.CLOCK_MONOTONIC)


class Node:
    """This process's membership in a run: its iceoryx2 node and the run's services."""

    def __init__(self, run_id: str, name: str):
        root = private_root()
        check_private(root)
        for segment in shm_management_segments(run_id):
            meta = os.lstat(segment)
            if meta.st_uid != os.geteuid():
                raise ProtocolError(
                    f"{segment} belongs to uid {meta.st_uid}, not to us: another user made "
                    "this run's node counter; refusing to use it"
                )
        self.run_id = run_id
        self.config = run_config(run_id, root)
        self.node = (
            iox2.NodeBuilder.new()
            .name(iox2.NodeName.new(name))
            .config(self.config)
            .signal_handling_mode(iox2.SignalHandlingMode.HandleTerminationRequests)
            .create(iox2.ServiceType.Ipc)
        )
        # iceoryx2 made (or opened) the counter 0666: it must be ours, and then only ours.
        for segment in shm_management_segments(run_id):
            meta = os.lstat(segment)
            if meta.st_uid != os.geteuid():
                raise ProtocolError(
                    f"{segment} belongs to uid {meta.st_uid}, not to us: another user made "
                    "this run's node counter; refusing to use it"
                )
            os.chmod(segment, 0o600)

    def _data_service(self, topic: str, slot: int, frame_type):
        qos = qos_of(topic_path(topic, slot))
        name = service_name(self.run_id, topic, slot)
        return (
            self.node.service_builder(iox2.ServiceName.new(name))
            .publish_subscribe(frame_type)
            .max_publishers(qos["max_publishers"])
            .max_subscribers(qos["max_subscribers"])
            .max_nodes(qos["max_nodes"])
            .subscriber_max_buffer_size(qos["subscriber_max_buffer_size"])
            .subscriber_max_borrowed_samples(qos["subscriber_max_borrowed_samples"])
            .history_size(qos["history_size"])
            .enable_safe_overflow(qos["safe_overflow"])
            .open_or_create()
        )

    def _event_service(self, name: str, event_id_max: "int | None" = None):
        builder = (
            self.node.service_builder(iox2.ServiceName.new(name))
            .event()
            .max_notifiers(QOS["max_notifiers"])
            .max_listeners(QOS["max_listeners"])
            .max_nodes(QOS["max_nodes"])
        )
        if event_id_max is not None:
            builder = builder.event_id_max_value(event_id_max)
        return builder.open_or_create()

    def publisher(self, topic: str, slot: int = 0) -> "Publisher":
        """A publisher of the topic's frames (TOPIC_FRAMES)."""
        return Publisher(self, topic, TOPIC_FRAMES[topic], slot)

    def subscriber(self, topic: str, slot: int = 0) -> "Subscriber":
        """A subscriber to the topic's frames (TOPIC_FRAMES)."""
        return Subscriber(self, topic, TOPIC_FRAMES[topic], slot)

    def listener(self, topic: str, slot: int = 0):
        service = self._event_service(service_name(self.run_id, topic, slot, event=True))
        return service.listener_builder().create()


class Publisher:
    """Writes frames on one topic and wakes its readers (port.rs: Publisher::publish)."""

    def __init__(self, node: Node, topic: str, frame_type, slot: int):
        self.port = node._data_service(topic, slot, frame_type).publisher_builder().create()
        event = node._event_service(service_name(node.run_id, topic, slot, event=True))
        self.notifier = event.notifier_builder().create()
        self.answers = None
        if topic == "potential":
            answers = node._event_service(answers_service_name(node.run_id), ANSWER_EVENT_ID_MAX)
            self.answers = answers.notifier_builder().create()
            self.answer_id = iox2.EventId.new(answer_event_id(slot))

    def publish(self, frame) -> None:
        # The frame first, then its notifications: a composer woken by this slot's id finds it.
        self.port.send_copy(frame)
        self.notifier.notify()
        if self.answers is not None:
            self.answers.notify_with_custom_event_id(self.answer_id)

    def update_connections(self) -> None:
        self.port.update_connections()


class Subscriber:
    """Reads the newest frame on one topic (port.rs: Subscriber::latest_into)."""

    def __init__(self, node: Node, topic: str, frame_type, slot: int):
        service = node._data_service(topic, slot, frame_type)
        self.port = service.subscriber_builder().buffer_size(1).create()
        self.size = ctypes.sizeof(frame_type)

    def latest_into(self, out) -> bool:
        """Drains every frame received and copies the newest into `out`; whether one came."""
        fresh = False
        while True:
            sample = self.port.receive()
            if sample is None:
                return fresh
            ctypes.memmove(ctypes.addressof(out), sample.payload_ptr, self.size)
            fresh = True
            del sample


class Status:
    """This process's status reports to the supervisor (node/mod.rs: Status)."""

    def __init__(self, node: Node, slot: int, generation: int):
        self.publisher = node.publisher("status")
        self.frame = f.NodeStatusFrame()
        self.frame.header.generation = generation
        self.frame.role = USER_MODULE_ROLE
        self.frame.module = slot
        self.frame.pid = os.getpid()
        self.last_publish_ns = 0
        self.publish(f.NODE_STARTING)

    def publish(self, state: int) -> None:
        self.frame.state = state
        self.frame.header.stamp_ns = monotonic_ns()
        self.frame.header.sequence += 1
        self.last_publish_ns = self.frame.header.stamp_ns
        try:
            self.publisher.publish(self.frame)
        except Exception:  # A lost report is harmless: the next one says the same and more.
            pass

    def _due(self) -> bool:
        return monotonic_ns() - self.last_publish_ns > HEARTBEAT_NS

    def tick(self, tick: int) -> None:
        self.frame.header.tick = tick
        self.frame.ticks += 1
        if self._due():
            self.publish(f.NODE_RUNNING)

    def heartbeat(self) -> None:
        if self._due():
            self.publish(self.frame.state)


class Waiter:
    """Waits for a frame on the sensors or the control topic, or a termination request."""

    def __init__(self, node: Node, topics):
        self.listeners = [node.listener(t) for t in topics]
        self.waitset = (
            iox2.WaitSetBuilder.new()
            .signal_handling_mode(iox2.SignalHandlingMode.HandleTerminationRequests)
            .create(iox2.ServiceType.Ipc)
        )
        self.guards = [self.waitset.attach_notification(l) for l in self.listeners]

    def wait(self, timeout_ms: int):
        """`TERMINATE` when SIGTERM or SIGINT asked us to end, `TIMED_OUT` when nothing came
        within `timeout_ms`, else `READY`. Consumes every pending notification."""
        triggered, result = self.waitset.wait_and_process_with_timeout(
            iox2.Duration.from_millis(timeout_ms)
        )
        if result in (iox2.WaitSetRunResult.TerminationRequest, iox2.WaitSetRunResult.Interrupt):
            return TERMINATE
        woken = False
        for listener in self.listeners:
            woken = bool(listener.try_wait()) or woken
        return READY if triggered or woken else TIMED_OUT


def run_module(behaviour, slot: int, argv=None) -> int:
    """Runs `behaviour` as the module process of `slot` (the launch's `module = N`) until the
    run ends; returns the exit status. `behaviour.step(sensors, control)` gets the latest
    `SensorFrame` and `ModuleControlFrame` and returns a `PotentialFrame`; this function writes
    its header (tick, sequence, generation, stamp) and its module slot, publishes it, and
    publishes its event (a `MissionEventKind` code in `frame.event`) on the events topic."""
    args = parse_args(sys.argv[1:] if argv is None else argv)
    if args.slot is not None and args.slot != slot:
        print(f"pfnav module: --slot {args.slot} is not this module's slot {slot}",
              file=sys.stderr)
        return 2
    # iceoryx2's own messages at warn and above, as the Rust processes keep them (its info
    # messages, such as each dead node it cleans up, stay out of the log); IOX2_LOG_LEVEL may
    # say otherwise.
    iox2.set_log_level_from_env_or(iox2.LogLevel.Warn)
    set_parent_death_signal()
    apply_scheduling(args)
    name = module_name(slot)
    if args.slot is not None and args.slot != slot:
        print(f"pfnav module {name}: the launch gives it slot {args.slot}, but it is the module "
              f"of slot {slot}", file=sys.stderr)
        return 2
    try:
        node = Node(args.run_id, f"{name}-py-{args.generation}")
        status = Status(node, slot, args.generation)
    except Exception as error:  # noqa: BLE001 - any failure to join is reported and ends us
        print(f"pfnav module {name}: cannot join run {args.run_id}: {describe(error)}",
              file=sys.stderr)
        return 2
    try:
        declared, params = module_parameters(args.scenario, slot, BUILT_IN_NAMES)
        # The scenario's name from here on (the topics keep the slot's name).
        name = declared
        if hasattr(behaviour, "configure"):
            behaviour.configure(params)
        loop(node, args, behaviour, slot, status)
    except Exception as error:  # noqa: BLE001 - the supervisor learns of it, the log shows it
        status.publish(f.NODE_FAILED)
        traceback.print_exc()
        print(f"pfnav module {name}: failed: {describe(error)}", file=sys.stderr)
        return 1
    status.publish(f.NODE_EXITING)
    print(f"pfnav module {name}: ended after {status.frame.ticks} ticks", file=sys.stderr)
    return 0


def loop(node: Node, args, behaviour, slot: int, status: Status) -> None:
    """The module loop of runtime/launch/src/node/module.rs, line for line."""
    sensors = node.subscriber("sensors")
    control_sub = node.subscriber("control")
    potential = node.publisher("potential", slot)
    events = node.publisher("events")
    waiter = Waiter(node, ["sensors", "control"])
    status.publish(f.NODE_READY)

    control = f.ModuleControlFrame()
    sensor = f.SensorFrame()
    answered = None
    sequence = 0
    while True:
        outcome = waiter.wait(POLL_MS)
        if outcome == TERMINATE:
            return
        if outcome == TIMED_OUT:
            # A restarted composer gets our last frame only once we send again or update our
            # connections; in lockstep nothing is sent while the run waits for it. Then read
            # anyway: a history frame delivered to us (after our own restart) comes without a
            # notification.
            potential.update_connections()
        # Whether or not there is work: a module waiting for control is not a hung one.
        status.heartbeat()
        control_sub.latest_into(control)
        if control.epoch == 0 or not sensors.latest_into(sensor):
            continue
        tick = sensor.header.tick
        if answered is not None and answered >= tick:
            continue
        frame = behaviour.step(sensor, control)
        frame.module = slot
        frame.header.tick = tick
        frame.header.sequence = sequence
        frame.header.generation = args.generation
        # The clock in real time; in lockstep the sensor's nominal time, so that records of a
        # lockstep run are reproducible.
        if args.mode == "realtime":
            frame.header.stamp_ns = monotonic_ns()
        else:
            frame.header.stamp_ns = sensor.header.stamp_ns
        if frame.event != 0:
            event = f.MissionEventFrame()
            event.header = frame.header
            event.kind = frame.event
            event.landmark = frame.event_landmark
            events.publish(event)
        potential.publish(frame)
        sequence += 1
        answered = tick
        status.tick(tick)
