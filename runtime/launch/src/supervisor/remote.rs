//! The modules of other hosts, as the robot's supervisor hears of them through the bridges:
//! their status reports, and what its summary says of each ([`RemoteReport`]).

use super::process::reported;
use crate::launch::{Launch, ProcessSpec};
use ::supervisor::remote::RemoteHeard;
use frames::NodeStatusFrame;
use std::time::Instant;

/// A module of another host, as the robot's supervisor hears of it: its status reports,
/// through the bridges.
#[derive(Debug)]
pub(super) struct RemoteProcess {
    pub(super) name: String,
    pub(super) host: String,
    role: u8,
    module: u8,
    status: Option<NodeStatusFrame>,
    heard: RemoteHeard,
}

impl RemoteProcess {
    pub(super) fn of(launch: &Launch, spec: &ProcessSpec) -> Option<Self> {
        Some(Self {
            name: spec.name.clone(),
            host: launch.host_of(spec).unwrap_or_default().to_owned(),
            role: spec.role.code(),
            module: launch.slot(spec)?,
            status: None,
            heard: RemoteHeard::default(),
        })
    }

    /// Whether `status` is this module's report (not its standby's: none runs elsewhere).
    pub(super) fn reports(&self, status: &NodeStatusFrame) -> bool {
        status.role == self.role && status.module == self.module && status.standby == 0
    }

    pub(super) fn take(&mut self, status: &NodeStatusFrame, now: Instant) {
        self.status = Some(*status);
        self.heard.heard(now, reported(status.state));
    }

    pub(super) fn is_ready(&self) -> bool {
        self.heard.is_ready()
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
            reports: self.heard.reports(),
            longest_silence_ms: self.heard.longest_silence().as_secs_f64() * 1e3,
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
