//! What one look at a run shows ([`RunSnapshot`]): its processes, its mission, its last command
//! and each module's PF, as `pfnav ps` and `pfnav top` print them (and serialise them whole for
//! `--json`).

use serde::Serialize;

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
    /// has not reported for [`SILENT_AFTER`](super::SILENT_AFTER), `alive` for the supervisor (it
    /// reports no status).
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
