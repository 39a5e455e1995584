//! [`Observer`]: a run watched from outside, for `pfnav ps` and `pfnav top`. It takes the
//! run's status, composed and control frames as they come and joins them with iceoryx2's list
//! of the run's live nodes into a [`RunSnapshot`].

use super::fields::{module_names, node_base, role_name};
use super::snapshot::{MissionView, ModulePf, ProcessRow, RunSnapshot};
use super::topic::ends_run;
use frames::{
    ComposedFrame, DirectionGrid, MAX_MODULES, ModuleControlFrame, NodeState, NodeStatusFrame,
    RunNoticeFrame,
};
use ipc::{IpcNode, RunId, Subscriber, topics};
use mission::mission::MissionState;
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
