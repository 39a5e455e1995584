//! Watching a running system from outside (`pfnav ps`, `pfnav topic`, `pfnav top`): which runs
//! are going, what each process says of itself, what a run's topics carry.
//!
//! Everything here only reads: runs are found by their live supervisor
//! ([`crate::runs::live_runs`]), processes by iceoryx2's list of the run's live nodes
//! ([`ipc::live_nodes`]) joined by pid with the status frames the processes publish
//! (`NodeStatusFrame`, at least every 100 ms), topics by iceoryx2's list of the run's services
//! ([`ipc::run_services`]). An observer's subscribers have the run's one QoS (latest frame only,
//! safe overflow): a slow or stopped observer loses frames, it never holds a publisher back,
//! and nothing in the run waits for it. No `/proc` command line is read.

use crate::control::{RestartError, choose_run};
use crate::role::{Role, USER_MODULE_ROLE};
use crate::runs::live_runs;
use frames::{
    ActiveSetFrame, ComposedFrame, DirectionGrid, FrameHeader, LandmarkId, LandmarkReading,
    MAX_MODULES, MissionEventFrame, MissionEventKind, ModuleControlFrame, ModuleId, ModuleMask,
    MotorCommand, NodeState, NodeStatusFrame, NoticeKind, PoseFrame, PotentialFrame,
    RecordProgressFrame, RestartReplyFrame, RestartRequestFrame, RunNoticeFrame, SensorFrame,
};
use ipc::{IpcNode, RunId, Subscriber, Topic, TypedTopic, WaitOutcome, topics};
use mission::mission::MissionState;
use serde::Serialize;
use serde_json::{Value, json};
use std::collections::HashMap;
use std::time::{Duration, Instant};

/// How long `pfnav ps` listens to a run's status topic: every live process reports at least
/// every 100 ms, so three heartbeats leave room for a loaded machine.
pub const STATUS_WINDOW: Duration = Duration::from_millis(300);

/// A process whose last report is older than this is shown as silent: ten heartbeats.
pub const SILENT_AFTER: Duration = Duration::from_secs(1);

/// Node names of the tools that join a run for a moment (this module's observers, the
/// restart and stop requests): they are not processes of the run.
const TOOL_NODES: [&str; 2] = ["observer", "control"];

/// The run to watch: `asked` if it is going, else the only run going; refuses when none is, or
/// several are and none was named (naming them).
pub fn choose(asked: Option<&str>) -> Result<RunId, RestartError> {
    choose_run(asked, live_runs())
}

/// One process of a run, as `pfnav ps` shows it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ProcessRow {
    /// Its name: the role it reports (`driver`, `avoid`, ..., `supervisor`).
    pub name: String,
    /// Its iceoryx2 node's name (role and generation, e.g. `avoid-1`).
    pub node: String,
    /// Its pid (from iceoryx2's node list, and the status frame's own).
    pub pid: u32,
    /// Its generation: 0 for the first start, +1 on every restart.
    pub generation: u32,
    /// Restarts so far: the generation (every restart starts the next one).
    pub restarts: u32,
    /// What it reports (`starting`, `ready`, `running`, `exiting`, `failed`), `silent` when it
    /// has not reported for [`SILENT_AFTER`], `alive` for the supervisor (it reports no status).
    pub state: String,
    /// Ticks it worked (this generation).
    pub ticks: u64,
    /// Deadline misses (this generation; composer and driver in real time).
    pub deadline_misses: u64,
    /// Worst wake-up lateness against the tick grid, ms (this generation).
    pub max_lateness_ms: f64,
    /// Faults (lockstep timeouts, refused frames).
    pub faults: u64,
    /// The last tick it worked on.
    pub tick: u64,
    /// Time since its last report, ms (`None`: it has not reported while we listened).
    pub last_report_ms: Option<f64>,
}

/// The mission as the run's frames tell it.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct MissionView {
    /// The mission state's name (`Arrival`, `Next LM`, ...), `None` before any frame.
    pub state: Option<&'static str>,
    /// The leg: the landmark the robot comes from and the one it heads for.
    pub leg: Option<(String, String)>,
    /// The last tick composed.
    pub tick: Option<u64>,
    /// Whether the run has ended (the goal).
    pub finished: bool,
    /// The modules of the active set.
    pub active: Vec<&'static str>,
}

/// One module's potential function as the composer last held it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModulePf {
    /// The module's name.
    pub name: &'static str,
    /// Whether it is in the active set.
    pub active: bool,
    /// f(θ_i), grid order (θ_i = -π + 2πi/N, clockwise-positive: negative is left).
    pub pf: Vec<f64>,
    /// The direction angles, degrees.
    pub directions_deg: Vec<f64>,
}

/// What one look at a run shows: its processes, its mission, its last command and PFs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunSnapshot {
    /// The run id.
    pub run: String,
    /// The supervisor's pid (the run id begins with it).
    pub supervisor_pid: Option<u32>,
    /// The processes, supervisor first, then in launch-role order.
    pub processes: Vec<ProcessRow>,
    /// The mission.
    pub mission: MissionView,
    /// The last command: forward speed, cm/s.
    pub v_cm_s: Option<f64>,
    /// The last command: turn rate, rad/s, clockwise-positive.
    pub omega_rad_s: Option<f64>,
    /// Composed ticks per second over the last seconds (`None` until two ticks were seen).
    pub tick_rate_hz: Option<f64>,
    /// Each module's PF the composer last held.
    pub modules: Vec<ModulePf>,
}

/// The name of the process that reports `status`.
fn role_name(status: &NodeStatusFrame) -> String {
    match Role::from_code(status.role) {
        Some(role) => role.as_str().to_owned(),
        None if status.role == USER_MODULE_ROLE || status.module != 0xFF => {
            ModuleId(status.module).name().to_owned()
        }
        None => format!("role{}", status.role),
    }
}

/// A node name without its `-<generation>` suffix.
fn node_base(name: &str) -> &str {
    match name.rsplit_once('-') {
        Some((base, digits))
            if !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit()) =>
        {
            base
        }
        _ => name,
    }
}

fn list_or_dash(names: Vec<&str>) -> String {
    if names.is_empty() {
        "-".to_owned()
    } else {
        names.join(",")
    }
}

fn module_names(mask: ModuleMask) -> Vec<&'static str> {
    mask.iter().map(ModuleId::name).collect()
}

/// A run watched from outside: subscribers to its status, composed ticks and module control,
/// and the latest of each. [`Observer::poll`] takes what arrived (it never blocks);
/// [`Observer::snapshot`] joins it with iceoryx2's node list.
#[derive(Debug)]
pub struct Observer {
    run: RunId,
    node: IpcNode,
    status: Subscriber<NodeStatusFrame>,
    composed: Subscriber<ComposedFrame>,
    control: Subscriber<ModuleControlFrame>,
    notices: Subscriber<RunNoticeFrame>,
    /// Whether the supervisor has announced the end of the run.
    ended: bool,
    /// Latest report per pid, and when it came.
    reports: HashMap<u32, (NodeStatusFrame, Instant)>,
    last_composed: Option<Box<ComposedFrame>>,
    last_control: Option<ModuleControlFrame>,
    /// (when, tick) of composed frames over the last seconds, for the tick rate.
    ticks_seen: Vec<(Instant, u64)>,
    scratch: Box<ComposedFrame>,
}

/// How far back the tick rate looks.
const RATE_WINDOW: Duration = Duration::from_secs(3);

impl Observer {
    /// Joins run `run` as an observer.
    pub fn open(run: &RunId) -> anyhow::Result<Self> {
        let node = IpcNode::create(run, &format!("observer-{}", std::process::id()))?;
        Ok(Self {
            status: node.subscriber(topics::STATUS)?,
            composed: node.subscriber(topics::COMPOSED)?,
            control: node.subscriber(topics::CONTROL)?,
            notices: node.subscriber(topics::NOTICES)?,
            ended: false,
            node,
            run: run.clone(),
            reports: HashMap::new(),
            last_composed: None,
            last_control: None,
            ticks_seen: Vec::new(),
            scratch: Box::new(ComposedFrame::empty(DirectionGrid::paper())),
        })
    }

    /// The run watched.
    pub fn run(&self) -> &RunId {
        &self.run
    }

    /// The observer's iceoryx2 node (for a waiter).
    pub fn node(&self) -> &IpcNode {
        &self.node
    }

    /// Takes every frame that arrived since the last call.
    pub fn poll(&mut self) {
        let now = Instant::now();
        let reports = &mut self.reports;
        self.status.drain(|status| {
            reports.insert(status.pid, (*status, now));
        });
        if self.composed.latest_into(&mut self.scratch) {
            self.ticks_seen.push((now, self.scratch.header.tick));
            self.ticks_seen
                .retain(|(at, _)| now.saturating_duration_since(*at) <= RATE_WINDOW);
            match &mut self.last_composed {
                Some(last) => **last = *self.scratch,
                None => self.last_composed = Some(self.scratch.clone()),
            }
        }
        if let Some(control) = self.control.latest() {
            self.last_control = Some(control);
        }
        self.ended |= ends_run(&self.notices);
    }

    /// Whether the supervisor has announced the end of the run: an observer then leaves at
    /// once, so that the supervisor can remove the run's files.
    pub fn ended(&self) -> bool {
        self.ended
    }

    /// Listens for `window`, taking what arrives, then returns what it saw.
    pub fn listen(&mut self, window: Duration) -> anyhow::Result<RunSnapshot> {
        let end = Instant::now() + window;
        loop {
            self.poll();
            let left = end.saturating_duration_since(Instant::now());
            if left.is_zero() || self.ended {
                return self.snapshot();
            }
            std::thread::sleep(left.min(Duration::from_millis(20)));
        }
    }

    /// What the run shows now: its live nodes joined with their reports, the mission, the
    /// command and the PFs of the last composed tick.
    pub fn snapshot(&self) -> anyhow::Result<RunSnapshot> {
        let now = Instant::now();
        let own_pid = std::process::id();
        let mut processes: Vec<ProcessRow> = Vec::new();
        for node in ipc::live_nodes(&self.run)? {
            let base = node_base(&node.name);
            if TOOL_NODES.contains(&base) || (node.pid == own_pid && base != "supervisor") {
                continue;
            }
            // One row a process: the bridge has a second node, its export thread's.
            if processes.iter().any(|p| p.pid == node.pid) {
                continue;
            }
            let row = match self.reports.get(&node.pid) {
                Some((status, at)) => {
                    let since = now.saturating_duration_since(*at);
                    ProcessRow {
                        name: role_name(status),
                        node: node.name.clone(),
                        pid: node.pid,
                        generation: status.header.generation,
                        restarts: status.header.generation,
                        state: if since > SILENT_AFTER {
                            "silent".to_owned()
                        } else if status.standby != 0 && status.state == NodeState::Ready.code() {
                            // A module's hot standby, following its primary in shadow.
                            "standby".to_owned()
                        } else {
                            NodeState::name_of(status.state).to_owned()
                        },
                        ticks: status.ticks,
                        deadline_misses: status.deadline_misses,
                        max_lateness_ms: status.max_lateness_ns as f64 / 1e6,
                        faults: status.faults,
                        tick: status.header.tick,
                        last_report_ms: Some(since.as_secs_f64() * 1e3),
                    }
                }
                None => {
                    let generation = node
                        .name
                        .rsplit_once('-')
                        .and_then(|(_, g)| g.parse().ok())
                        .unwrap_or(0);
                    ProcessRow {
                        name: base.to_owned(),
                        node: node.name.clone(),
                        pid: node.pid,
                        generation,
                        restarts: generation,
                        state: if base == "supervisor" {
                            "alive".to_owned()
                        } else {
                            "silent".to_owned()
                        },
                        ticks: 0,
                        deadline_misses: 0,
                        max_lateness_ms: 0.0,
                        faults: 0,
                        tick: 0,
                        last_report_ms: None,
                    }
                }
            };
            processes.push(row);
        }
        let order = |row: &ProcessRow| -> u8 {
            if row.name == "supervisor" {
                return 0;
            }
            self.reports
                .get(&row.pid)
                .map_or(0xFF, |(status, _)| status.role.saturating_add(1))
        };
        processes.sort_by_key(|row| (order(row), row.generation));

        let mut mission = MissionView::default();
        let mut modules = Vec::new();
        let (mut v, mut omega) = (None, None);
        if let Some(composed) = &self.last_composed {
            mission.state =
                MissionState::from_code(composed.active.mission_state).map(|s| s.name());
            mission.tick = Some(composed.header.tick);
            mission.finished = composed.active.finished != 0;
            mission.active = module_names(composed.active.modules);
            v = Some(composed.command.v_cm_s);
            omega = Some(composed.command.omega_rad_s);
            for slot in 0..MAX_MODULES {
                if let Some(frame) = composed.frame(slot) {
                    let grid =
                        DirectionGrid::new(frame.direction_count as usize).unwrap_or_default();
                    modules.push(ModulePf {
                        name: frame.module.name(),
                        active: composed.active.modules.contains(frame.module),
                        pf: frame.pf().to_vec(),
                        directions_deg: grid.angles().map(f64::to_degrees).collect(),
                    });
                }
            }
        }
        if let Some(control) = &self.last_control {
            if mission.state.is_none() {
                mission.state = MissionState::from_code(control.mission_state).map(|s| s.name());
            }
            let path = control.path();
            let index = control.path_index as usize;
            if index >= 1 && index < path.len() {
                mission.leg = Some((path[index - 1].to_string(), path[index].to_string()));
            }
        }
        let tick_rate_hz = match (self.ticks_seen.first(), self.ticks_seen.last()) {
            (Some((t0, k0)), Some((t1, k1))) if k1 > k0 && t1 > t0 => {
                Some((k1 - k0) as f64 / t1.duration_since(*t0).as_secs_f64())
            }
            _ => None,
        };
        Ok(RunSnapshot {
            run: self.run.to_string(),
            supervisor_pid: crate::runs::supervisor_pid(&self.run).map(|pid| pid as u32),
            processes,
            mission,
            v_cm_s: v,
            omega_rad_s: omega,
            tick_rate_hz,
            modules,
        })
    }
}

/// A frame of some topic, as `pfnav topic echo` prints it.
pub trait Describe {
    /// Its header.
    fn header(&self) -> &FrameHeader;
    /// A readable one-line form.
    fn line(&self) -> String;
    /// Every field, as JSON.
    fn json(&self) -> Value;
}

// Every `json` below destructures its frame whole: a field added to a frame does not compile
// until its JSON shows it or says, with `_`, that it does not (reserved bytes, and the arrays
// past the count in use, which the accessors cut).

fn header_json(h: &FrameHeader) -> Value {
    let FrameHeader {
        tick,
        sequence,
        stamp_ns,
        generation,
        reserved: _,
    } = *h;
    json!({
        "tick": tick,
        "sequence": sequence,
        "stamp_ns": stamp_ns,
        "generation": generation,
    })
}

fn head(h: &FrameHeader) -> String {
    format!("tick {} gen {} seq {}", h.tick, h.generation, h.sequence)
}

fn landmark_name(id: LandmarkId) -> String {
    if id.get().is_some() {
        id.to_string()
    } else {
        "-".to_owned()
    }
}

fn event_name(code: u8) -> &'static str {
    MissionEventKind::from_code(code).map_or("none", MissionEventKind::name)
}

fn mission_state_name(code: u8) -> &'static str {
    MissionState::from_code(code).map_or("none", MissionState::name)
}

fn path_text(path: &[LandmarkId]) -> String {
    path.iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("→")
}

fn numbers(values: &[f64], digits: usize) -> String {
    let parts: Vec<String> = values.iter().map(|v| format!("{v:.digits$}")).collect();
    format!("[{}]", parts.join(" "))
}

impl Describe for SensorFrame {
    fn header(&self) -> &FrameHeader {
        &self.header
    }
    fn line(&self) -> String {
        format!(
            "{}  ranges cm {}  compass {:.1}°  landmark {}{}  motors v {:.1} cm/s ω {:.2} rad/s",
            head(&self.header),
            numbers(self.ranges(), 0),
            self.compass_rad.to_degrees(),
            landmark_name(self.landmark.id),
            if self.landmark.is_near() {
                " (near)"
            } else {
                ""
            },
            self.motor_v_cm_s,
            self.motor_omega_rad_s
        )
    }
    fn json(&self) -> Value {
        let Self {
            header,
            direction_count: _,
            reserved: _,
            ranges_cm: _,
            compass_rad,
            landmark,
            motor_v_cm_s,
            motor_omega_rad_s,
        } = self;
        let LandmarkReading {
            id,
            sector,
            near: _,
            reserved: _,
        } = landmark;
        json!({
            "header": header_json(header),
            "ranges_cm": self.ranges(),
            "compass_rad": compass_rad,
            "landmark": landmark_name(*id),
            "landmark_sector": sector,
            "landmark_near": landmark.is_near(),
            "motor_v_cm_s": motor_v_cm_s,
            "motor_omega_rad_s": motor_omega_rad_s,
        })
    }
}

fn potential_json(frame: &PotentialFrame) -> Value {
    let PotentialFrame {
        header,
        module,
        state,
        event: _,
        event_landmark,
        claims_control: _,
        reserved: _,
        direction_count: _,
        pf: _,
        tf: _,
    } = frame;
    json!({
        "header": header_json(header),
        "module": module.name(),
        "state": state,
        "event": frame.event().map(MissionEventKind::name),
        "event_landmark": landmark_name(*event_landmark),
        "claims_control": frame.claims(),
        "pf": frame.pf(),
        "tf_cm": frame.tf(),
    })
}

impl Describe for PotentialFrame {
    fn header(&self) -> &FrameHeader {
        &self.header
    }
    fn line(&self) -> String {
        format!(
            "{}  {} state {}{}{}  pf {}  tf cm {}",
            head(&self.header),
            self.module.name(),
            self.state,
            match self.event() {
                Some(kind) => format!(
                    "  event {} {}",
                    kind.name(),
                    landmark_name(self.event_landmark)
                ),
                None => String::new(),
            },
            if self.claims() { "  claims" } else { "" },
            numbers(self.pf(), 2),
            numbers(self.tf(), 0)
        )
    }
    fn json(&self) -> Value {
        potential_json(self)
    }
}

fn command_json(c: &MotorCommand) -> Value {
    let MotorCommand {
        header,
        v_cm_s,
        omega_rad_s,
        theta_rad,
        phi,
        composed,
        stale,
        active_epoch,
        admissible,
        fail_safe,
        reserved: _,
    } = c;
    json!({
        "header": header_json(header),
        "v_cm_s": v_cm_s,
        "omega_rad_s": omega_rad_s,
        "theta_rad": theta_rad,
        "phi": phi,
        "composed": module_names(*composed),
        "stale": module_names(*stale),
        "active_epoch": active_epoch,
        "admissible": *admissible != 0,
        "fail_safe": *fail_safe != 0,
    })
}

impl Describe for MotorCommand {
    fn header(&self) -> &FrameHeader {
        &self.header
    }
    fn line(&self) -> String {
        format!(
            "{}  v {:.1} cm/s  ω {:.2} rad/s  θ {:.1}°  φ {:.1}  composed {}  stale {}{}{}",
            head(&self.header),
            self.v_cm_s,
            self.omega_rad_s,
            self.theta_rad.to_degrees(),
            self.phi,
            list_or_dash(module_names(self.composed)),
            list_or_dash(module_names(self.stale)),
            if self.admissible == 0 {
                "  no admissible direction"
            } else {
                ""
            },
            if self.fail_safe != 0 {
                "  FAIL-SAFE"
            } else {
                ""
            }
        )
    }
    fn json(&self) -> Value {
        command_json(self)
    }
}

fn active_json(a: &ActiveSetFrame) -> Value {
    let ActiveSetFrame {
        header,
        modules,
        mission_state,
        finished,
        reserved: _,
        gains,
        effective_tick,
        epoch,
        events_handled,
    } = a;
    json!({
        "header": header_json(header),
        "modules": module_names(*modules),
        "mission_state": mission_state_name(*mission_state),
        "finished": *finished != 0,
        "gains": gains,
        "effective_tick": effective_tick,
        "epoch": epoch,
        "events_handled": events_handled,
    })
}

impl Describe for ActiveSetFrame {
    fn header(&self) -> &FrameHeader {
        &self.header
    }
    fn line(&self) -> String {
        format!(
            "{}  {}  modules {}  from tick {}  epoch {}  events handled {}{}",
            head(&self.header),
            mission_state_name(self.mission_state),
            module_names(self.modules).join(","),
            self.effective_tick,
            self.epoch,
            self.events_handled,
            if self.finished != 0 { "  finished" } else { "" }
        )
    }
    fn json(&self) -> Value {
        active_json(self)
    }
}

impl Describe for ModuleControlFrame {
    fn header(&self) -> &FrameHeader {
        &self.header
    }
    fn line(&self) -> String {
        format!(
            "{}  {}  heading {:.1}°  next {}{}  path {} (at {})  epoch {}{}",
            head(&self.header),
            mission_state_name(self.mission_state),
            self.desired_heading_rad.to_degrees(),
            landmark_name(self.next_landmark),
            if self.next_is_goal != 0 {
                " (goal)"
            } else {
                ""
            },
            path_text(self.path()),
            self.path_index,
            self.epoch,
            if self.reset != 0 { "  reset" } else { "" }
        )
    }
    fn json(&self) -> Value {
        let Self {
            header,
            epoch,
            desired_heading_rad,
            next_landmark,
            next_is_goal,
            reset,
            mission_state,
            path_len: _,
            path_index,
            reserved: _,
            path: _,
        } = self;
        json!({
            "header": header_json(header),
            "epoch": epoch,
            "desired_heading_rad": desired_heading_rad,
            "next_landmark": landmark_name(*next_landmark),
            "next_is_goal": *next_is_goal != 0,
            "reset": *reset != 0,
            "mission_state": mission_state_name(*mission_state),
            "path": self.path().iter().map(ToString::to_string).collect::<Vec<_>>(),
            "path_index": path_index,
        })
    }
}

impl Describe for MissionEventFrame {
    fn header(&self) -> &FrameHeader {
        &self.header
    }
    fn line(&self) -> String {
        format!(
            "{}  {} {}  → {}",
            head(&self.header),
            event_name(self.kind),
            landmark_name(self.landmark),
            mission_state_name(self.new_state)
        )
    }
    fn json(&self) -> Value {
        let Self {
            header,
            kind,
            landmark,
            new_state,
            reserved: _,
        } = self;
        json!({
            "header": header_json(header),
            "kind": event_name(*kind),
            "landmark": landmark_name(*landmark),
            "new_state": mission_state_name(*new_state),
        })
    }
}

impl Describe for PoseFrame {
    fn header(&self) -> &FrameHeader {
        &self.header
    }
    fn line(&self) -> String {
        format!(
            "{}  x {:.1} cm  y {:.1} cm  heading {:.1}°  path {:.1} cm  collisions {}  clearance {:.1} cm  unsafe {}",
            head(&self.header),
            self.x_cm,
            self.y_cm,
            self.heading_rad.to_degrees(),
            self.path_length_cm,
            self.collisions,
            self.min_clearance_cm,
            self.unsafe_commands
        )
    }
    fn json(&self) -> Value {
        let Self {
            header,
            x_cm,
            y_cm,
            heading_rad,
            collisions,
            path_length_cm,
            min_clearance_cm,
            trajectory_hash,
            wrong_corridor_entries,
            unsafe_commands,
            longest_stall_ticks,
        } = self;
        json!({
            "header": header_json(header),
            "x_cm": x_cm,
            "y_cm": y_cm,
            "heading_rad": heading_rad,
            "collisions": collisions,
            "path_length_cm": path_length_cm,
            "min_clearance_cm": min_clearance_cm,
            "trajectory_hash": format!("{trajectory_hash:016x}"),
            "wrong_corridor_entries": wrong_corridor_entries,
            "unsafe_commands": unsafe_commands,
            "longest_stall_ticks": longest_stall_ticks,
        })
    }
}

impl Describe for NodeStatusFrame {
    fn header(&self) -> &FrameHeader {
        &self.header
    }
    fn line(&self) -> String {
        format!(
            "{}  {} pid {} {}  ticks {}  misses {}  worst late {:.2} ms  faults {}",
            head(&self.header),
            role_name(self),
            self.pid,
            NodeState::name_of(self.state),
            self.ticks,
            self.deadline_misses,
            self.max_lateness_ns as f64 / 1e6,
            self.faults
        )
    }
    fn json(&self) -> Value {
        let Self {
            header,
            role,
            state,
            module,
            standby,
            pid,
            ticks,
            deadline_misses,
            skipped_periods,
            max_lateness_ns,
            faults,
            fail_safe_ticks,
            loop_ticks,
            loop_allocations,
            allocations_counted,
            reserved: _,
        } = self;
        json!({
            "header": header_json(header),
            "name": role_name(self),
            "role": role,
            "module": module,
            "pid": pid,
            "state": NodeState::name_of(*state),
            "ticks": ticks,
            "deadline_misses": deadline_misses,
            "skipped_periods": skipped_periods,
            "max_lateness_ns": max_lateness_ns,
            "faults": faults,
            "fail_safe_ticks": fail_safe_ticks,
            "standby": *standby != 0,
            "loop_ticks": loop_ticks,
            // `null` when the process does not count (a program of one's own, say).
            "loop_allocations": (*allocations_counted != 0).then_some(loop_allocations),
        })
    }
}

impl Describe for RestartRequestFrame {
    fn header(&self) -> &FrameHeader {
        &self.header
    }
    fn line(&self) -> String {
        format!(
            "{}  request {:x}  {:?} {}",
            head(&self.header),
            self.request_id,
            self.action(),
            self.name()
        )
    }
    fn json(&self) -> Value {
        let Self {
            header,
            request_id,
            action: _,
            reserved: _,
            name: _,
        } = self;
        json!({
            "header": header_json(header),
            "request_id": request_id,
            "action": format!("{:?}", self.action()),
            "name": self.name(),
        })
    }
}

impl Describe for RestartReplyFrame {
    fn header(&self) -> &FrameHeader {
        &self.header
    }
    fn line(&self) -> String {
        format!(
            "{}  request {:x}  {:?}  pid {} → {}  generation {}",
            head(&self.header),
            self.request_id,
            self.outcome(),
            self.old_pid,
            self.new_pid,
            self.generation
        )
    }
    fn json(&self) -> Value {
        let Self {
            header,
            request_id,
            outcome: _,
            reserved: _,
            old_pid,
            new_pid,
            generation,
            names: _,
        } = self;
        json!({
            "header": header_json(header),
            "request_id": request_id,
            "outcome": format!("{:?}", self.outcome()),
            "old_pid": old_pid,
            "new_pid": new_pid,
            "generation": generation,
            "names": self.names(),
        })
    }
}

impl Describe for ComposedFrame {
    fn header(&self) -> &FrameHeader {
        &self.header
    }
    fn line(&self) -> String {
        format!(
            "{}  {}  active {}  held {}  v {:.1} cm/s  ω {:.2} rad/s  θ {:.1}°  F* {}  late {:.2} ms",
            head(&self.header),
            mission_state_name(self.active.mission_state),
            module_names(self.active.modules).join(","),
            module_names(self.present).join(","),
            self.command.v_cm_s,
            self.command.omega_rad_s,
            self.command.theta_rad.to_degrees(),
            numbers(self.composed(), 2),
            self.lateness_ns as f64 / 1e6
        )
    }
    fn json(&self) -> Value {
        let frames: Vec<Value> = (0..MAX_MODULES)
            .filter_map(|slot| self.frame(slot).map(potential_json))
            .collect();
        let Self {
            header,
            now_ns: _,
            has_now: _,
            has_speed_cap: _,
            reserved: _,
            present: _,
            lateness_ns,
            skipped_periods,
            active,
            command,
            composed: _,
            speed_cap: _,
            frames: _,
        } = self;
        json!({
            "header": header_json(header),
            "now_ns": self.now(),
            "lateness_ns": lateness_ns,
            "skipped_periods": skipped_periods,
            "active": active_json(active),
            "command": command_json(command),
            "composed": self.composed(),
            "speed_cap_cm": self.speed_cap(),
            "frames": frames,
        })
    }
}

impl Describe for RunNoticeFrame {
    fn header(&self) -> &FrameHeader {
        &self.header
    }
    fn line(&self) -> String {
        let what = match self.kind() {
            Some(NoticeKind::Event) => format!(
                "event {} {}  {} → {}  path {}",
                event_name(self.event),
                landmark_name(self.landmark),
                mission_state_name(self.from_state),
                mission_state_name(self.to_state),
                path_text(self.path())
            ),
            Some(NoticeKind::Restart) => {
                format!("restart {} generation {}", self.name(), self.generation)
            }
            Some(NoticeKind::End) => format!(
                "end  goal {}  steps {}  collisions {}  hash {:016x}",
                self.role != 0,
                self.steps,
                self.collisions,
                self.trajectory_hash
            ),
            None => format!("kind {}", self.kind),
        };
        format!("{}  {what}", head(&self.header))
    }
    fn json(&self) -> Value {
        // `role` and `module` are the restarted process's (its `name` says it) or, in the end
        // notice, whether the goal was reached: that is `line`'s "goal".
        let Self {
            header,
            kind: _,
            event,
            landmark,
            from_state,
            to_state,
            path_len: _,
            role,
            module: _,
            generation,
            reserved: _,
            path: _,
            steps,
            collisions,
            trajectory_hash,
            name: _,
        } = self;
        json!({
            "header": header_json(header),
            "kind": format!("{:?}", self.kind()),
            "event": event_name(*event),
            "landmark": landmark_name(*landmark),
            "from_state": mission_state_name(*from_state),
            "to_state": mission_state_name(*to_state),
            "path": self.path().iter().map(ToString::to_string).collect::<Vec<_>>(),
            "name": self.name(),
            "generation": generation,
            "reached_goal": matches!(self.kind(), Some(NoticeKind::End)) && *role != 0,
            "steps": steps,
            "collisions": collisions,
            "trajectory_hash": format!("{trajectory_hash:016x}"),
        })
    }
}

impl Describe for RecordProgressFrame {
    fn header(&self) -> &FrameHeader {
        &self.header
    }
    fn line(&self) -> String {
        format!("{}  written {}", head(&self.header), self.written)
    }
    fn json(&self) -> Value {
        let Self { header, written } = self;
        json!({"header": header_json(header), "written": written})
    }
}

/// The topic of path `path` (`sensors`, `module/avoid/potential`, ...); a module's name alone
/// (`avoid`) names its potential topic.
pub fn topic_of(path: &str) -> Option<Topic> {
    let path = path.trim_matches('/');
    Topic::all().into_iter().find(|topic| {
        topic.path() == path
            || matches!(topic, Topic::Potential(_))
                && topic.path() == format!("module/{path}/potential")
    })
}

/// A topic of a run, as `pfnav topic list` shows it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct TopicRow {
    /// Its path below the run.
    pub topic: String,
    /// The frame type it carries (its versioned type name).
    pub frame_type: String,
    /// Frame size, bytes.
    pub size: usize,
    /// Processes that have it open now.
    pub nodes: usize,
}

/// The topics of `run`, from iceoryx2's list of its services.
pub fn topics(run: &RunId) -> anyhow::Result<Vec<TopicRow>> {
    Ok(ipc::run_services(run)?
        .into_iter()
        .map(|service| TopicRow {
            topic: service.path,
            frame_type: service.type_name,
            size: service.size,
            nodes: service.nodes,
        })
        .collect())
}

/// Why [`watch`] returned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WatchEnd {
    /// The callback asked to stop.
    Done,
    /// SIGINT or SIGTERM.
    Interrupted,
    /// The run is no longer going.
    RunEnded,
}

/// Calls `each` with every frame of `topic` in `run` as it arrives (with the time it was
/// taken), until `each` returns false, a signal, or the end of the run; `each` is also called
/// with `None` at least every `tick` (for a rate printed once a second). Frames are taken with
/// the run's one QoS (latest frame only, safe overflow): a frame that arrives while the
/// previous one has not been taken yet replaces it, and the run never waits for us.
pub fn watch(
    run: &RunId,
    topic: Topic,
    tick: Duration,
    mut each: impl FnMut(Option<(&dyn Describe, Instant)>) -> bool,
) -> anyhow::Result<WatchEnd> {
    // The typed topics pair each topic with its frame type: a wrong pair does not compile.
    match topic {
        Topic::Sensors => watch_typed(run, topics::SENSORS, tick, &mut each),
        Topic::Potential(module) => watch_typed(run, topics::potential(module), tick, &mut each),
        Topic::Command => watch_typed(run, topics::COMMAND, tick, &mut each),
        Topic::ActiveSet => watch_typed(run, topics::ACTIVE_SET, tick, &mut each),
        Topic::Control => watch_typed(run, topics::CONTROL, tick, &mut each),
        Topic::Events => watch_typed(run, topics::EVENTS, tick, &mut each),
        Topic::Pose => watch_typed(run, topics::POSE, tick, &mut each),
        Topic::Status => watch_typed(run, topics::STATUS, tick, &mut each),
        Topic::RestartRequests => watch_typed(run, topics::RESTART_REQUESTS, tick, &mut each),
        Topic::RestartReplies => watch_typed(run, topics::RESTART_REPLIES, tick, &mut each),
        Topic::Composed => watch_typed(run, topics::COMPOSED, tick, &mut each),
        Topic::Notices => watch_typed(run, topics::NOTICES, tick, &mut each),
        Topic::RecordProgress => watch_typed(run, topics::RECORD_PROGRESS, tick, &mut each),
    }
}

/// How often [`watch`] looks whether the run is still going (besides the end notice).
const LIVENESS_PERIOD: Duration = Duration::from_secs(1);

/// Whether `notices` brought the end of the run.
fn ends_run(notices: &Subscriber<RunNoticeFrame>) -> bool {
    let mut ended = false;
    notices.drain(|notice| ended |= notice.kind() == Some(NoticeKind::End));
    ended
}

fn watch_typed<T: ipc::Frame + Describe>(
    run: &RunId,
    typed: TypedTopic<T>,
    tick: Duration,
    each: &mut impl FnMut(Option<(&dyn Describe, Instant)>) -> bool,
) -> anyhow::Result<WatchEnd> {
    let node = IpcNode::create(run, &format!("observer-{}", std::process::id()))?;
    let subscriber = node.subscriber(typed)?;
    let topic = typed.topic();
    // The end notice, to leave the run at once (the notices' own echo sees it as a frame).
    let notices = match topic {
        Topic::Notices => None,
        _ => Some(node.subscriber::<RunNoticeFrame>(topics::NOTICES)?),
    };
    let waiter = match topic {
        Topic::Notices => node.waiter(&[topic])?,
        _ => node.waiter(&[topic, Topic::Notices])?,
    };
    let mut last_liveness = Instant::now();
    let mut last_tick = Instant::now();
    loop {
        if let WaitOutcome::TerminationRequested = waiter.wait(tick)? {
            return Ok(WatchEnd::Interrupted);
        }
        let mut go_on = true;
        subscriber.drain(|frame| {
            if go_on {
                go_on = each(Some((frame, Instant::now())));
            }
        });
        if !go_on {
            return Ok(WatchEnd::Done);
        }
        if notices.as_ref().is_some_and(ends_run) {
            // A last call for what came since the last one (a rate's last report).
            each(None);
            return Ok(WatchEnd::RunEnded);
        }
        if last_tick.elapsed() >= tick {
            last_tick = Instant::now();
            if !each(None) {
                return Ok(WatchEnd::Done);
            }
        }
        if last_liveness.elapsed() >= LIVENESS_PERIOD {
            last_liveness = Instant::now();
            if !live_runs().contains(run) {
                each(None);
                return Ok(WatchEnd::RunEnded);
            }
        }
    }
}

/// Receive-time statistics of a topic over a sliding window, like `ros2 topic hz`.
#[derive(Clone, Debug, Default)]
pub struct RateWindow {
    window: usize,
    last: Option<Instant>,
    periods_s: std::collections::VecDeque<f64>,
    /// Frames whose sequence number shows that frames before them were not taken (replaced
    /// while we were not looking), per the same writer generation.
    pub missed: u64,
    last_seq: Option<(u32, u64)>,
}

/// What a [`RateWindow`] says.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RateStats {
    /// Frames per second: 1 / the mean period.
    pub rate_hz: f64,
    /// Shortest period, s.
    pub min_s: f64,
    /// Longest period, s.
    pub max_s: f64,
    /// Mean period, s.
    pub mean_s: f64,
    /// Standard deviation of the period (jitter), s.
    pub std_dev_s: f64,
    /// Periods in the window.
    pub window: usize,
}

impl RateWindow {
    /// A window of the last `window` periods (at least 1).
    pub fn new(window: usize) -> Self {
        Self {
            window: window.max(1),
            ..Self::default()
        }
    }

    /// Takes a frame received at `at` with `header`.
    pub fn push(&mut self, at: Instant, header: &FrameHeader) {
        if let Some(last) = self.last {
            self.periods_s
                .push_back(at.saturating_duration_since(last).as_secs_f64());
            while self.periods_s.len() > self.window {
                self.periods_s.pop_front();
            }
        }
        self.last = Some(at);
        if let Some((generation, sequence)) = self.last_seq
            && generation == header.generation
            && header.sequence > sequence + 1
        {
            self.missed += header.sequence - sequence - 1;
        }
        self.last_seq = Some((header.generation, header.sequence));
    }

    /// The statistics over the window, `None` before two frames.
    pub fn stats(&self) -> Option<RateStats> {
        let n = self.periods_s.len();
        if n == 0 {
            return None;
        }
        let mean = self.periods_s.iter().sum::<f64>() / n as f64;
        let variance = self
            .periods_s
            .iter()
            .map(|p| (p - mean) * (p - mean))
            .sum::<f64>()
            / n as f64;
        Some(RateStats {
            rate_hz: if mean > 0.0 {
                1.0 / mean
            } else {
                f64::INFINITY
            },
            min_s: self.periods_s.iter().copied().fold(f64::INFINITY, f64::min),
            max_s: self.periods_s.iter().copied().fold(0.0, f64::max),
            mean_s: mean,
            std_dev_s: variance.sqrt(),
            window: n,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topics_are_found_by_path_or_by_module_name() {
        let cases = [
            ("sensors", Some(Topic::Sensors)),
            ("/composed/", Some(Topic::Composed)),
            (
                "module/avoid/potential",
                Some(Topic::Potential(ModuleId::AVOID)),
            ),
            ("mapnavi", Some(Topic::Potential(ModuleId::MAPNAVI))),
            (
                "module/module5/potential",
                Some(Topic::Potential(ModuleId(5))),
            ),
            ("restart/request", Some(Topic::RestartRequests)),
            ("nonsense", None),
        ];
        for (path, expected) in cases {
            assert_eq!(topic_of(path), expected, "{path}");
        }
    }

    #[test]
    fn the_rate_window_gives_mean_extremes_and_jitter_of_the_periods_and_counts_missed_frames() {
        let mut window = RateWindow::new(3);
        let start = Instant::now();
        let mut header = FrameHeader::default();
        // Periods 40, 60, 50, 50 ms; the window keeps the last three.
        for (ms, sequence) in [(0, 0), (40, 1), (100, 2), (150, 5), (200, 6)] {
            header.sequence = sequence;
            window.push(start + Duration::from_millis(ms), &header);
        }
        let stats = window.stats().unwrap();
        assert_eq!(stats.window, 3);
        assert!((stats.mean_s - 0.160 / 3.0).abs() < 1e-9, "{stats:?}");
        assert!((stats.min_s - 0.050).abs() < 1e-9 && (stats.max_s - 0.060).abs() < 1e-9);
        let mean: f64 = 0.160 / 3.0;
        let var = ((0.06_f64 - mean).powi(2) + 2.0 * (0.05_f64 - mean).powi(2)) / 3.0;
        assert!((stats.std_dev_s - var.sqrt()).abs() < 1e-9);
        assert_eq!(window.missed, 2);
        assert!(RateWindow::new(5).stats().is_none());
    }

    #[test]
    fn node_names_lose_their_generation_and_roles_name_the_process() {
        assert_eq!(node_base("avoid-3"), "avoid");
        assert_eq!(node_base("supervisor"), "supervisor");
        assert_eq!(node_base("observer-1234"), "observer");
        assert_eq!(node_base("odd-name-x"), "odd-name-x");
        let mut status = NodeStatusFrame {
            role: Role::Composer.code(),
            module: 0xFF,
            ..NodeStatusFrame::default()
        };
        assert_eq!(role_name(&status), "composer");
        status.role = USER_MODULE_ROLE;
        status.module = 5;
        assert_eq!(role_name(&status), "module");
    }

    #[test]
    fn a_frame_reads_on_one_line_and_as_json() {
        let mut command = MotorCommand {
            v_cm_s: 12.5,
            omega_rad_s: -0.25,
            composed: ModuleMask::of(&[ModuleId::AVOID, ModuleId::COMPASS]),
            admissible: 1,
            ..MotorCommand::default()
        };
        command.header.tick = 42;
        let line = command.line();
        assert!(!line.contains('\n'));
        assert!(
            line.starts_with("tick 42 gen 0 seq 0  v 12.5 cm/s  ω -0.25 rad/s"),
            "{line}"
        );
        assert!(line.contains("composed avoid,compass"), "{line}");
        let value = command.json();
        assert_eq!(value["header"]["tick"], 42);
        assert_eq!(value["composed"], json!(["avoid", "compass"]));
        let composed = ComposedFrame::empty(DirectionGrid::paper());
        assert!(!composed.line().contains('\n'));
        assert_eq!(composed.json()["frames"], json!([]));
    }
}
