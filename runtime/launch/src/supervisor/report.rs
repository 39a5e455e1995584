//! What a supervised run reports: the run's summary ([`SupervisedRun`]), each process's
//! ([`ProcessReport`]), the active-set checks ([`ModeCheck`]), restart times
//! ([`RestartFigures`]), how the run ended ([`EndedBy`]), and a host's part ([`HostRun`]).

use super::remote::RemoteReport;
use mission::engine::RunSummary;
use std::time::Duration;

/// What the supervisor reports besides the common run summary.
#[derive(Debug, serde::Serialize)]
pub struct ProcessReport {
    /// Launch name.
    pub name: String,
    /// Role.
    pub role: String,
    /// Pid of the last generation.
    pub pid: u32,
    /// Restarts.
    pub restarts: u32,
    /// Restarts after the watchdog killed it (alive but silent past `watchdog_ticks`).
    pub watchdog_restarts: u32,
    /// Times its standby took over when it died (`standby = true`); not counted in `restarts`.
    pub failovers: u32,
    /// Whether it has a hot standby.
    pub standby: bool,
    /// Ticks it reported working, over all generations (a promoted standby's shadow ticks
    /// included).
    pub ticks: u64,
    /// Deadline misses it reported (real time), over all generations.
    pub deadline_misses: u64,
    /// Worst wake-up lateness it reported, ms, over all generations (each counts from its own
    /// start).
    pub max_lateness_ms: f64,
    /// Faults it reported (lockstep timeouts).
    pub faults: u64,
    /// Composer: ticks on which it forbade forward motion because Avoid was stale.
    pub fail_safe_ticks: u64,
    /// Loop iterations (ticks after each generation's first) whose allocations were counted.
    pub loop_ticks: u64,
    /// Heap allocations its loop made over those `loop_ticks`, counted inside the process by the
    /// binary's counting allocator; `None` when the process does not count.
    pub loop_allocations: Option<u64>,
    /// Times it went stale (silent past its staleness limit).
    pub stale_episodes: u32,
    /// The longest time it was silent, ms.
    pub longest_silence_ms: f64,
}

/// One check that the composer took the modules the mission asked for: at each event, the last
/// command (of the tick before the event's) against the active set of the state then in force.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct ModeCheck {
    /// The tick of the command checked.
    pub tick: u64,
    /// The mission state in force.
    pub state: &'static str,
    /// The modules of that state, as names.
    pub expected: Vec<&'static str>,
    /// The modules the command says were composed or stale (active), as names.
    pub commanded: Vec<&'static str>,
}

pub(super) fn module_names(mask: frames::ModuleMask) -> Vec<&'static str> {
    mask.iter().map(frames::ModuleId::name).collect()
}

/// A supervised run's result.
#[derive(Debug, serde::Serialize)]
pub struct SupervisedRun {
    /// Same fields as the in-process summary.
    #[serde(flatten)]
    pub summary: RunSummary,
    /// `lockstep` or `realtime`.
    pub mode: &'static str,
    /// The run id (its shared-memory prefix).
    pub run_id: String,
    /// Wall time of the run, s.
    pub wall_s: f64,
    /// The processes.
    pub processes: Vec<ProcessReport>,
    /// Lockstep: the active-set checks made at each event (see [`ModeCheck`]).
    pub mode_checks: Vec<ModeCheck>,
    /// Restarts of all processes.
    pub restarts: u32,
    /// Restarts after the watchdog killed a silent process.
    pub watchdog_restarts: u32,
    /// Ticks on which the composer forbade forward motion because Avoid was stale.
    pub fail_safe_ticks: u64,
    /// The processes that went stale at some point of the run.
    pub stale_processes: Vec<String>,
    /// Commands that asked for forward motion while Avoid's frame was missing or stale (judged
    /// by the driver).
    pub unsafe_commands: u32,
    /// Restart times.
    pub restart_ms: RestartFigures,
    /// Standby takeovers of all processes.
    pub failovers: u32,
    /// Failover times: the primary's kill (or death) to its standby's first frame, in ms.
    pub failover_ms: RestartFigures,
    /// How the run ended: at the goal, at the step limit, on SIGINT/SIGTERM or on a stop
    /// request (`pfnav stop`).
    pub ended_by: EndedBy,
    /// A launch over hosts: the modules of the other hosts, as their reports came through the
    /// bridges (their own host's summary has the rest).
    pub elsewhere: Vec<RemoteReport>,
}

/// How a supervised run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum EndedBy {
    /// The robot reached the goal.
    Goal,
    /// The scenario's step limit.
    StepLimit,
    /// SIGINT or SIGTERM (Ctrl-C).
    Interrupted,
    /// A stop request on the run's control topic (`pfnav stop`).
    Stopped,
}

impl EndedBy {
    /// How the summary says it.
    pub fn describe(self) -> &'static str {
        match self {
            Self::Goal => "the goal",
            Self::StepLimit => "the step limit",
            Self::Interrupted => "an interrupt (SIGINT/SIGTERM)",
            Self::Stopped => "a stop request (pfnav stop)",
        }
    }
}

/// How a host's part of a run over hosts ended (a host that is not the robot's).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum HostEnd {
    /// The robot's supervisor announced the run's end.
    RunEnded,
    /// Nothing came from the robot's host (no sensor frame) for [`ROBOT_SILENCE`], after it had
    /// been heard: it is gone.
    RobotSilent,
    /// SIGINT or SIGTERM.
    Interrupted,
}

/// A host that is not the robot's ends its part when the robot's host has sent nothing for this
/// long (it ended without a notice that reached us, or it is gone).
pub const ROBOT_SILENCE: Duration = Duration::from_secs(10);

/// What the supervisor of a host that is not the robot's reports: its processes, their
/// restarts, how its part ended.
#[derive(Debug, serde::Serialize)]
pub struct HostRun {
    /// The host.
    pub host: String,
    /// This host's run id (its shared-memory prefix; every host has its own).
    pub run_id: String,
    /// Wall time, s.
    pub wall_s: f64,
    /// How it ended.
    pub ended_by: HostEnd,
    /// Its processes.
    pub processes: Vec<ProcessReport>,
    /// Restarts of all its processes.
    pub restarts: u32,
    /// Restarts after the watchdog killed a silent process.
    pub watchdog_restarts: u32,
}

/// Restart times: kill (or death) of a process to its new generation's first frame composed
/// (lockstep: its first frame, which the waiting composer composes at once; real time: the first
/// command composed after that frame), in ms. A backoff, when the launch sets one, is included.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct RestartFigures {
    /// Restarts timed.
    pub samples: usize,
    /// Median, ms.
    pub p50: Option<f64>,
    /// Worst, ms.
    pub max: Option<f64>,
    /// Every restart, ms, in order.
    pub all: Vec<f64>,
}

impl RestartFigures {
    pub(super) fn of(times: &[f64]) -> Self {
        let mut sorted = times.to_vec();
        sorted.sort_by(f64::total_cmp);
        Self {
            samples: times.len(),
            p50: sorted.get(sorted.len().saturating_sub(1) / 2).copied(),
            max: sorted.last().copied(),
            all: times.to_vec(),
        }
    }
}
