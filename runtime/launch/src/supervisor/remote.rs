//! The modules of other hosts, as the robot's supervisor hears of them through the bridges:
//! their status reports, and what its summary says of each ([`RemoteReport`]).

use crate::launch::{Launch, ProcessSpec};
use frames::{NodeState, NodeStatusFrame};
use std::time::{Duration, Instant};

/// A module of another host, as the robot's supervisor hears of it: its status reports,
/// through the bridges.
#[derive(Debug)]
pub(super) struct RemoteProcess {
    pub(super) name: String,
    pub(super) host: String,
    role: u8,
    module: u8,
    status: Option<NodeStatusFrame>,
    last_heard: Option<Instant>,
    longest_silence: Duration,
    reports: u64,
}

impl RemoteProcess {
    pub(super) fn of(launch: &Launch, spec: &ProcessSpec) -> Option<Self> {
        Some(Self {
            name: spec.name.clone(),
            host: launch.host_of(spec).unwrap_or_default().to_owned(),
            role: spec.role.code(),
            module: launch.slot(spec)?,
            status: None,
            last_heard: None,
            longest_silence: Duration::ZERO,
            reports: 0,
        })
    }

    /// Whether `status` is this module's report (not its standby's: none runs elsewhere).
    pub(super) fn reports(&self, status: &NodeStatusFrame) -> bool {
        status.role == self.role && status.module == self.module && status.standby == 0
    }

    pub(super) fn take(&mut self, status: &NodeStatusFrame, now: Instant) {
        if let Some(last) = self.last_heard {
            self.longest_silence = self
                .longest_silence
                .max(now.saturating_duration_since(last));
        }
        self.status = Some(*status);
        self.last_heard = Some(now);
        self.reports += 1;
    }

    pub(super) fn is_ready(&self) -> bool {
        self.status.is_some_and(|s| {
            s.state == NodeState::Ready.code() || s.state == NodeState::Running.code()
        })
    }

    pub(super) fn report(&self) -> RemoteReport {
        let status = self.status.unwrap_or_default();
        RemoteReport {
            name: self.name.clone(),
            host: self.host.clone(),
            generation: status.header.generation,
            state: match self.status {
                Some(status) => frames::NodeState::name_of(status.state).to_owned(),
                None => "never heard".to_owned(),
            },
            ticks: status.ticks,
            faults: status.faults,
            reports: self.reports,
            longest_silence_ms: self.longest_silence.as_secs_f64() * 1e3,
        }
    }
}

/// A module of another host in the robot's summary: its last status report (through the
/// bridges) and the longest gap between two of them, where a lost link shows.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RemoteReport {
    /// Its launch name.
    pub name: String,
    /// Its host.
    pub host: String,
    /// Its generation in the last report (its host's supervisor restarts it).
    pub generation: u32,
    /// Its state in the last report.
    pub state: String,
    /// Ticks it had worked in the last report.
    pub ticks: u64,
    /// Its faults in the last report.
    pub faults: u64,
    /// Reports heard.
    pub reports: u64,
    /// The longest gap between two reports heard, ms (a report comes at least every 100 ms).
    pub longest_silence_ms: f64,
}
