//! The launch description: which processes a run starts, where they run, how the composer treats
//! their frames when they are late, what happens when one dies or falls silent. A built-in
//! default covers the five roles; a user may write their own (TOML) to pin CPUs, change
//! priorities or add a module process of their own.
//!
//! A description is safe by construction or refused: exactly one driver and one composer, the
//! fail-safe module (Avoid) present, failing safe and active in every mission state in which the
//! robot moves forward, restart and watchdog settings within stated bounds, every `command` an
//! executable program as the supervisor will run it, the file at most [`MAX_LAUNCH_BYTES`]. A
//! refusal names the file, the line and what is wrong ([`LaunchError`]). [`Launch::load`] is the
//! one check, made by `pfnav run --launch` before anything starts.

use crate::node::{
    AVOID_MAX_AGE_TICKS, Compose, DEADMAN_TICKS, HEARTBEAT_NS, Heading, ModulePolicyArg, NodeArgs,
    Robot, SCAN_MAX_AGE_LIMIT_TICKS,
};
use crate::role::Role;
use composer::{OnStale, StalenessPolicy};
use frames::{MAX_MODULES, ModuleId, ModuleMask, PROCESS_NAME_LEN};
use mission::mission::MissionState;
use serde::Deserialize;
use std::collections::BTreeSet;
use std::fmt;
use std::path::Path;

// `Launch::for_scenario`: the launch for a scenario's modules.
mod scenario;

/// The built-in launch description.
pub(crate) const DEFAULT_LAUNCH: &str = include_str!("../default.toml");

/// Where the built-in description comes from, as errors name it.
const BUILTIN_ORIGIN: &str = "runtime/launch/default.toml (built in)";

/// Longest wait before a restart, ms, whatever the doubling: a run that waits longer for a
/// process is better ended.
pub const MAX_BACKOFF_MS: u64 = 60_000;

/// The restart window's bounds, s: at least a second (a shorter one counts nothing), at most an
/// hour.
pub const WINDOW_S: std::ops::RangeInclusive<u64> = 1..=3_600;

/// Most restarts a window may allow.
pub const MAX_RESTARTS: u32 = 1_000;

/// The largest launch description read, bytes (64 KiB), checked before it is read: the built-in
/// one is 2.7 KiB for five processes with their comments, so every process a run can have (a
/// driver, a composer, 32 module slots each with a standby, the observers) is about 40 KiB.
pub const MAX_LAUNCH_BYTES: u64 = 64 << 10;

/// Most ticks a module's frame may be late before the composer treats it as stale (10 s).
pub const MAX_AGE_TICKS: u64 = 200;

/// The watchdog's default margin over a process's staleness limit, in ticks of 50 ms (1 s). It
/// must cover a status heartbeat ([`HEARTBEAT_NS`], 100 ms) plus the stalls of a loaded 2-vCPU VM
/// (the hypervisor takes the vCPU away for up to 90-170 ms, see IPC_NOTES), so that a healthy
/// process is never killed.
pub const WATCHDOG_MARGIN_TICKS: u64 = 20;

/// The tick of a launch's limits (`max_age_ticks` as the supervisor judges a silent process,
/// `watchdog_ticks`), ns: 50 ms of wall time, whatever the scenario's `[timing] tick_ms`. A
/// launch runs any scenario, and a process is watched in wall time: at a 1 ms tick, 20 of them
/// would be shorter than one stall of this VM.
pub const LIMIT_TICK_NS: u64 = frames::TickPeriod::DEFAULT.ns();

/// The watchdog's bounds, in ticks of 50 ms: at least two status heartbeats plus a tick, at most
/// a minute.
pub const WATCHDOG_TICKS: std::ops::RangeInclusive<u64> =
    (2 * HEARTBEAT_NS / LIMIT_TICK_NS + 1)..=1_200;

/// The mission states in which the robot moves forward, where Avoid must be active. In Arrival
/// MapNavi turns the robot on the spot (its TF is 0 there: `MapNaviConfig::arrival_tf_scale` is
/// 0) and in Goal it stops; in the others the robot drives down corridors.
pub const MOVING_STATES: [MissionState; 3] = [
    MissionState::NextLm,
    MissionState::Found,
    MissionState::Lost,
];

/// When a dead process is started again (`restart` of a launch entry).
pub use ::supervisor::RestartPolicy;

/// What the composer does with a stale frame, as written in the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OnStaleName {
    /// Compose without it.
    Drop,
    /// No forward motion.
    Stop,
}

/// One process of the launch.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProcessSpec {
    /// A unique name (used by `--chaos`, `pfnav restart` and in the summary).
    pub name: String,
    /// The role it plays.
    pub role: Role,
    /// Optional program and arguments replacing `pfnav node <role>`; the run's arguments
    /// (`--run-id`, `--scenario`, ...) are appended. For a module process of the user's own.
    /// The program (a path, or a name looked up in `PATH`) must be an executable file.
    #[serde(default)]
    pub command: Vec<String>,
    /// CPUs to pin it to (empty: any).
    #[serde(default)]
    pub cpus: Vec<usize>,
    /// SCHED_FIFO priority 1-99, 0 for the normal scheduler.
    #[serde(default)]
    pub priority: i32,
    /// Modules: how many ticks late its frame may be. The driver of a ROS 2 robot: how old the
    /// robot's newest /scan and /pfnav/landmark may be (1 to
    /// [`SCAN_MAX_AGE_LIMIT_TICKS`]; an older scan stops the robot).
    #[serde(default = "default_max_age")]
    pub max_age_ticks: u64,
    /// Modules: what the composer does past that; by default Avoid stops the robot and the
    /// others are dropped (see [`ProcessSpec::on_stale`]).
    #[serde(default, rename = "on_stale")]
    pub on_stale_name: Option<OnStaleName>,
    /// Modules that are not built in, or a module of the user's own in a built-in's place: the
    /// slot (1-31, [`USER_MODULE_SLOTS`]) its frames carry, which the scenario's
    /// `[[mission.modules]]` declares (Compass's 1 and MapNavi's 2 by default, in place of that
    /// built-in process); without a `command`, `pfnav node module --slot N` plays it, built by
    /// the program's registry.
    #[serde(default)]
    pub module: Option<u8>,
    /// When to restart it.
    #[serde(default)]
    pub restart: RestartPolicy,
    /// Wait before a restart, ms (doubled for each restart within the window, at most
    /// [`MAX_BACKOFF_MS`]).
    #[serde(default = "default_backoff")]
    pub backoff_ms: u64,
    /// At most this many restarts within `window_s`; one more ends the run.
    #[serde(default = "default_max_restarts")]
    pub max_restarts: u32,
    /// The restart window, s.
    #[serde(default = "default_window")]
    pub window_s: u64,
    /// Kill and restart the process when it has published nothing (no status, no frame) for
    /// this many ticks of 50 ms of wall time; by default its staleness limit plus
    /// [`WATCHDOG_MARGIN_TICKS`] (see [`ProcessSpec::watchdog_ticks`]).
    #[serde(default, rename = "watchdog_ticks")]
    pub watchdog_ticks_setting: Option<u64>,
    /// Composer, real time: `on-answers` (compose as soon as every active module has answered
    /// the sensor frame, at the latest at the deadline) or `fixed-offset` (at the deadline).
    #[serde(default)]
    pub compose: Option<Compose>,
    /// Composer, real time: the deadline after each sensor frame, ms.
    #[serde(default)]
    pub compose_deadline_ms: Option<u64>,
    /// Driver: the robot it drives, `sim` (the simulator, by default) or `ros2` (a ROS 2 robot:
    /// its `/scan` and `/odom`, `/cmd_vel` back; `node::driver_ros2`).
    #[serde(default)]
    pub robot: Option<Robot>,
    /// The driver of a ROS 2 robot: where its compass heading comes from, `odom` (its /odom,
    /// by default) or `imu` (its /imu).
    #[serde(default)]
    pub heading: Option<Heading>,
    /// Built-in modules (avoid, compass, mapnavi): run a hot standby beside it, a second process
    /// that steps the same module on the same inputs in shadow and takes over when it dies
    /// (`node::standby`).
    #[serde(default)]
    pub standby: bool,
    /// A launch over hosts (`[network]`): the host it runs on, one of `[[network.host]]`; the
    /// first host (the robot's) when not given.
    #[serde(default)]
    pub host: Option<String>,
}

/// A launch over hosts: `[network]`, the run's name on Zenoh and its hosts.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Network {
    /// The run's name on Zenoh, the same on every host: its keys are `pfnav/<run>/<topic>`.
    /// Two runs of one name on one network would mix: name each run.
    pub run: String,
    /// Whether the hosts also look for each other by Zenoh's multicast scouting on the local
    /// network [true]; with `false` they meet only at the endpoints.
    #[serde(default = "default_scouting")]
    pub scouting: bool,
    /// The hosts, `[[network.host]]`. The first is the robot's: the driver, the composer and
    /// the observers run there, and its supervisor alone decides the mission.
    #[serde(rename = "host")]
    pub hosts: Vec<HostSpec>,
}

/// One host of a launch over hosts, `[[network.host]]`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HostSpec {
    /// Its name, as processes' `host` and `pfnav run --host` give it.
    pub name: String,
    /// Zenoh endpoints its bridge listens on (`tcp/0.0.0.0:7447`).
    #[serde(default)]
    pub listen: Vec<String>,
    /// Zenoh endpoints its bridge connects to (`tcp/robot.local:7447`), retried until they
    /// answer.
    #[serde(default)]
    pub connect: Vec<String>,
}

fn default_scouting() -> bool {
    true
}

/// The longest run name on Zenoh, as a run id's.
pub const MAX_NETWORK_RUN_LEN: usize = 40;

/// The bridge's staleness limit, in ticks: it may spend up to 2 s opening its Zenoh session
/// (connecting to a host not up yet) before its first report as ready.
pub const BRIDGE_START_TICKS: u64 = 60;

/// The module slots a module process of the user's own (`role = "module"`) may take: every
/// slot but Avoid's, so a user's module may replace Compass or MapNavi in their slot.
pub const USER_MODULE_SLOTS: std::ops::RangeInclusive<u8> = 1..=(MAX_MODULES as u8 - 1);

/// The composer's deadline after the sensor frame, ms: at least 1, and short of the 50 ms tick
/// with room for the composition and the driver's next sensor frame. A scenario with a shorter
/// tick cuts it to 9/10 of its tick (the composer logs the deadline it keeps).
pub const COMPOSE_DEADLINE_MS: std::ops::RangeInclusive<u64> = 1..=45;

fn default_max_age() -> u64 {
    2
}
fn default_backoff() -> u64 {
    0
}
fn default_max_restarts() -> u32 {
    100
}
fn default_window() -> u64 {
    60
}

impl ProcessSpec {
    /// A process `name` of `role` with every default setting.
    pub fn new(name: &str, role: Role) -> Self {
        Self {
            name: name.to_owned(),
            role,
            command: Vec::new(),
            cpus: Vec::new(),
            priority: 0,
            max_age_ticks: default_max_age(),
            on_stale_name: None,
            module: None,
            restart: RestartPolicy::OnFailure,
            backoff_ms: default_backoff(),
            max_restarts: default_max_restarts(),
            window_s: default_window(),
            watchdog_ticks_setting: None,
            compose: None,
            compose_deadline_ms: None,
            robot: None,
            heading: None,
            standby: false,
            host: None,
        }
    }

    /// What the composer does with its stale frame: as written, else `stop` for Avoid and
    /// `drop` for the others.
    pub fn on_stale(&self) -> OnStaleName {
        self.on_stale_name.unwrap_or(match self.role {
            Role::Avoid => OnStaleName::Stop,
            _ => OnStaleName::Drop,
        })
    }

    /// How long the rest of the run can do without this process's output before it notices, in
    /// ticks: a module's `max_age_ticks`; for the composer and the driver the driver's deadman
    /// (the robot stops when commands are older).
    pub fn staleness_limit_ticks(&self) -> u64 {
        if self.role == Role::Bridge {
            BRIDGE_START_TICKS
        } else if self.role.is_single() {
            DEADMAN_TICKS
        } else {
            self.max_age_ticks
        }
    }

    /// The watchdog's limit, in ticks of 50 ms: as written, else the staleness limit plus
    /// [`WATCHDOG_MARGIN_TICKS`].
    pub fn watchdog_ticks(&self) -> u64 {
        self.watchdog_ticks_setting
            .unwrap_or(self.staleness_limit_ticks() + WATCHDOG_MARGIN_TICKS)
    }
}

/// The whole description.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Launch {
    /// The processes, started in this order.
    pub process: Vec<ProcessSpec>,
    /// A launch over hosts: the run's name on Zenoh and its hosts.
    #[serde(default)]
    pub network: Option<Network>,
    /// Parameter sections written here by mistake, read only to be refused by name: the
    /// modules' and the composer's parameters belong to the scenario (`map::params`), which
    /// every mode and every process of a run reads, and which a record keeps.
    #[serde(default)]
    modules: Option<toml::Spanned<toml::Value>>,
    /// See `modules`.
    #[serde(default)]
    composer: Option<toml::Spanned<toml::Value>>,
    /// Where the description comes from, for the errors of [`Launch::for_scenario`].
    #[serde(skip)]
    origin: String,
    /// The line of each process entry, in `process` order.
    #[serde(skip)]
    lines: Vec<Option<usize>>,
}

/// Where in a launch description something is: the file and, when it is about one entry or
/// one setting, the line (from 1).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Location {
    /// The file, as given (or the built-in description's name).
    pub file: String,
    /// The line, when the problem has one.
    pub line: Option<usize>,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "{}:{line}", self.file),
            None => f.write_str(&self.file),
        }
    }
}

/// Why a launch description was refused. Every variant says where.
#[derive(Debug, thiserror::Error)]
pub enum LaunchError {
    /// The file could not be read. (The reason is shown in the message and not kept as the
    /// error's source, so that a chain of contexts prints it once.)
    #[error("reading {file}: {error}")]
    Read {
        /// The file.
        file: String,
        /// The operating system's reason.
        error: std::io::Error,
    },
    /// The file is larger than [`MAX_LAUNCH_BYTES`]; it is refused before it is read.
    #[error(
        "{file}: the file has {}: a launch description is at most {MAX_LAUNCH_BYTES} bytes \
         (64 KiB)",
        match .bytes { Some(bytes) => format!("{bytes} bytes"), None => "more".to_owned() }
    )]
    TooLarge {
        /// The file.
        file: String,
        /// Its size, when it was known before reading (not for a pipe or a device).
        bytes: Option<u64>,
    },
    /// Not valid TOML for a launch description (syntax, unknown field, wrong type).
    #[error("{location}: {message}")]
    Toml {
        /// Where.
        location: Location,
        /// The parser's message.
        message: String,
    },
    /// A rule about one process is broken.
    #[error("{location}: process {name:?}: {problem}")]
    Invalid {
        /// Where: the entry, or the setting concerned.
        location: Location,
        /// The process concerned.
        name: String,
        /// What is wrong.
        problem: String,
    },
    /// A rule about the whole set is broken (a role is missing).
    #[error("{location}: {problem}")]
    Missing {
        /// The file.
        location: Location,
        /// What is missing, and why it is needed.
        problem: String,
    },
}

/// A broken rule before it is located: which entry, which setting.
struct Problem {
    index: Option<usize>,
    field: Option<&'static str>,
    name: Option<String>,
    text: String,
    /// For a problem of no process entry: text whose first line in the file (its last, with
    /// `near_last`) is the problem's.
    near: Option<String>,
    near_last: bool,
}

impl Problem {
    fn at(index: usize, spec: &ProcessSpec, field: Option<&'static str>, text: String) -> Self {
        Self {
            index: Some(index),
            field,
            name: Some(spec.name.clone()),
            text,
            near: None,
            near_last: false,
        }
    }

    fn missing(text: String) -> Self {
        Self {
            index: None,
            field: None,
            name: None,
            text,
            near: None,
            near_last: false,
        }
    }

    /// A problem of the `[network]` section, on the first line holding `near`.
    fn network(near: &str, text: String) -> Self {
        Self {
            near: Some(near.to_owned()),
            ..Self::missing(text)
        }
    }
}

impl Launch {
    /// Parses and validates a description given as text (errors name it `<launch>`).
    pub fn parse(source: &str) -> Result<Self, LaunchError> {
        Self::parse_named(source, "<launch>")
    }

    /// Parses and validates a description read from `origin` (a file name, for the errors).
    pub fn parse_named(source: &str, origin: &str) -> Result<Self, LaunchError> {
        Self::parse_with(source, origin, MissionState::modules)
    }

    /// Reads, parses and validates the description in `path`: the one check of a launch
    /// description, which `pfnav run --launch` makes before anything starts. A file larger than
    /// [`MAX_LAUNCH_BYTES`] is refused before it is read, one that is not UTF-8 at its first bad
    /// byte's line.
    pub fn load(path: &Path) -> Result<Self, LaunchError> {
        use std::io::Read;
        let file = path.display().to_string();
        let failed = |error| LaunchError::Read {
            file: file.clone(),
            error,
        };
        let opened = std::fs::File::open(path).map_err(failed)?;
        let size = opened.metadata().map_err(failed)?.len();
        if size > MAX_LAUNCH_BYTES {
            return Err(LaunchError::TooLarge {
                file,
                bytes: Some(size),
            });
        }
        let mut bytes = Vec::with_capacity(size as usize);
        opened
            .take(MAX_LAUNCH_BYTES + 1)
            .read_to_end(&mut bytes)
            .map_err(failed)?;
        if bytes.len() as u64 > MAX_LAUNCH_BYTES {
            return Err(LaunchError::TooLarge { file, bytes: None });
        }
        let source = String::from_utf8(bytes).map_err(|error| {
            let valid = error.utf8_error().valid_up_to();
            LaunchError::Toml {
                location: Location {
                    file: file.clone(),
                    line: Some(line_of_bytes(error.as_bytes(), valid)),
                },
                message: format!(
                    "byte 0x{:02X} is not UTF-8 text: save the file as UTF-8",
                    error.as_bytes()[valid]
                ),
            }
        })?;
        Self::parse_named(&source, &file)
    }

    /// The built-in description.
    pub fn builtin() -> Self {
        Self::parse_named(DEFAULT_LAUNCH, BUILTIN_ORIGIN)
            .expect("the built-in launch description is valid")
    }

    /// Parses and validates against the active set of each mission state given by `active_set`
    /// (the mission's own, [`MissionState::modules`], outside tests).
    fn parse_with(
        source: &str,
        origin: &str,
        active_set: impl Fn(MissionState) -> ModuleMask,
    ) -> Result<Self, LaunchError> {
        let launch: Launch = toml::from_str(source).map_err(|error| LaunchError::Toml {
            location: Location {
                file: origin.to_owned(),
                line: error.span().map(|span| line_of(source, span.start)),
            },
            message: error.message().trim_end().to_owned(),
        })?;
        for (section, value) in [("modules", &launch.modules), ("composer", &launch.composer)] {
            if let Some(value) = value {
                return Err(LaunchError::Toml {
                    location: Location {
                        file: origin.to_owned(),
                        line: Some(line_of(source, value.span().start)),
                    },
                    message: format!(
                        "[{section}]: parameters are set in the scenario file ([modules.avoid], \
                         [modules.compass], [modules.mapnavi], [composer]), so that every mode \
                         and every process of a run uses the same values and a record keeps \
                         them; a launch description only describes processes"
                    ),
                });
            }
        }
        match launch.problem(&active_set) {
            None => {
                let mut launch = launch;
                launch.origin = origin.to_owned();
                launch.lines = (0..launch.process.len())
                    .map(|i| entry_offset(source, i, None).map(|offset| line_of(source, offset)))
                    .collect();
                Ok(launch)
            }
            Some(problem) => Err(locate(source, origin, problem)),
        }
    }

    /// The first rule the description breaks, if any.
    fn problem(&self, active_set: &impl Fn(MissionState) -> ModuleMask) -> Option<Problem> {
        if let Some(problem) = self.network_problem() {
            return Some(problem);
        }
        let mut names = BTreeSet::new();
        let mut bridges = BTreeSet::new();
        let mut slots = BTreeSet::new();
        // The CPUs this process may run on, which its children inherit: under a cpuset or
        // `taskset` not necessarily 0..n.
        let cpus = ipc::allowed_cpus().unwrap_or_else(|_| {
            (0..std::thread::available_parallelism().map_or(1, |n| n.get())).collect()
        });
        for (i, p) in self.process.iter().enumerate() {
            let at = |field, text: String| Some(Problem::at(i, p, field, text));
            if p.name.is_empty() {
                return at(Some("name"), "a name is letters, digits and '-'".into());
            }
            if let Some(c) = p
                .name
                .chars()
                .find(|&c| !(c.is_ascii_alphanumeric() || c == '-'))
            {
                return at(
                    Some("name"),
                    format!(
                        "a name is letters, digits and '-', not {}",
                        map::drawing::CharName(c)
                    ),
                );
            }
            if p.name.len() > PROCESS_NAME_LEN {
                return at(
                    Some("name"),
                    format!("a name is at most {PROCESS_NAME_LEN} characters"),
                );
            }
            if !names.insert(p.name.clone()) {
                return at(Some("name"), "the name is used twice".into());
            }
            if let Some(problem) = self.host_problem(p) {
                return at(Some("host"), problem);
            }
            if p.role == Role::Bridge && !bridges.insert(self.host_of(p)) {
                return at(
                    Some("role"),
                    format!(
                        "a second bridge on host {:?}: each host has one",
                        self.host_of(p).unwrap_or_default()
                    ),
                );
            }
            if let Some(first) = self.process[..i]
                .iter()
                .find(|q| q.role == p.role && p.role.is_single())
            {
                return at(
                    Some("role"),
                    format!(
                        "a second {role}: a run has exactly one {role} (the first is {:?})",
                        first.name,
                        role = p.role.as_str()
                    ),
                );
            }
            if !(0..=99).contains(&p.priority) {
                return at(
                    Some("priority"),
                    format!("priority {} is not 0-99", p.priority),
                );
            }
            if let Some(cpu) = p.cpus.iter().find(|c| !cpus.contains(c)) {
                let allowed: Vec<String> = cpus.iter().map(ToString::to_string).collect();
                return at(
                    Some("cpus"),
                    format!(
                        "cpu {cpu} is not one this run may use (allowed: {})",
                        allowed.join(",")
                    ),
                );
            }
            if p.role == Role::Module {
                // A built-in slot (Compass's 1, MapNavi's 2) is free for a module of the user's
                // own that replaces the built-in process there; Avoid's (0) never is: the
                // fail-safe rules below hold for pfnav's own Avoid only.
                match p.module {
                    Some(slot) if USER_MODULE_SLOTS.contains(&slot) => {}
                    _ => {
                        return at(
                            Some("module"),
                            format!(
                                "a user module needs `module` = {} to {} (slot 0 is Avoid's, \
                                 the fail-safe module, always pfnav's own)",
                                USER_MODULE_SLOTS.start(),
                                USER_MODULE_SLOTS.end()
                            ),
                        );
                    }
                }
            }
            if let Some(slot) = self.slot(p)
                && !slots.insert(slot)
            {
                return at(Some("role"), format!("module slot {slot} is used twice"));
            }
            if let Some(problem) = command_problem(&p.command) {
                return at(Some("command"), problem);
            }
            if p.max_age_ticks > MAX_AGE_TICKS {
                return at(
                    Some("max_age_ticks"),
                    format!(
                        "max_age_ticks = {} is more than {MAX_AGE_TICKS}",
                        p.max_age_ticks
                    ),
                );
            }
            if p.backoff_ms > MAX_BACKOFF_MS {
                return at(
                    Some("backoff_ms"),
                    format!(
                        "backoff_ms = {} is more than {MAX_BACKOFF_MS} (60 s): a run that waits \
                         longer for a process is better ended",
                        p.backoff_ms
                    ),
                );
            }
            if !WINDOW_S.contains(&p.window_s) {
                return at(
                    Some("window_s"),
                    format!(
                        "window_s = {} is not {} to {} s",
                        p.window_s,
                        WINDOW_S.start(),
                        WINDOW_S.end()
                    ),
                );
            }
            if p.max_restarts > MAX_RESTARTS {
                return at(
                    Some("max_restarts"),
                    format!(
                        "max_restarts = {} is more than {MAX_RESTARTS}",
                        p.max_restarts
                    ),
                );
            }
            if p.role != Role::Composer {
                if p.compose.is_some() {
                    return at(Some("compose"), "only the composer composes".into());
                }
                if p.compose_deadline_ms.is_some() {
                    return at(
                        Some("compose_deadline_ms"),
                        "only the composer has a compose deadline".into(),
                    );
                }
            }
            if p.robot.is_some() && p.role != Role::Driver {
                return at(Some("robot"), "only the driver drives a robot".into());
            }
            let ros2_robot = p.robot == Some(Robot::Ros2);
            if p.heading.is_some() && !ros2_robot {
                return at(
                    Some("heading"),
                    "only the driver of a ROS 2 robot (robot = \"ros2\") takes its heading from \
                     a topic"
                        .into(),
                );
            }
            if ros2_robot && !(1..=SCAN_MAX_AGE_LIMIT_TICKS).contains(&p.max_age_ticks) {
                return at(
                    Some("max_age_ticks"),
                    format!(
                        "max_age_ticks = {} is not 1 to {SCAN_MAX_AGE_LIMIT_TICKS}: a ROS 2 \
                         robot's driver stops it on a scan older than that, and driving on an \
                         older one is driving blind",
                        p.max_age_ticks
                    ),
                );
            }
            if p.standby && (p.role.builtin_module().is_none() || !p.command.is_empty()) {
                return at(
                    Some("standby"),
                    "only a built-in module (avoid, compass, mapnavi) has a standby".into(),
                );
            }
            if let Some(ms) = p.compose_deadline_ms
                && !COMPOSE_DEADLINE_MS.contains(&ms)
            {
                return at(
                    Some("compose_deadline_ms"),
                    format!(
                        "compose_deadline_ms = {ms} is not {} to {} ms (a tick is at most 50 ms)",
                        COMPOSE_DEADLINE_MS.start(),
                        COMPOSE_DEADLINE_MS.end()
                    ),
                );
            }
            let watchdog = p.watchdog_ticks();
            let limit = p.staleness_limit_ticks();
            if !WATCHDOG_TICKS.contains(&watchdog) || watchdog <= limit {
                return at(
                    Some("watchdog_ticks"),
                    format!(
                        "watchdog_ticks = {watchdog} is not {} to {} ticks, or not above its \
                         staleness limit of {limit} ticks",
                        WATCHDOG_TICKS.start(),
                        WATCHDOG_TICKS.end()
                    ),
                );
            }
            if p.role == Role::Avoid {
                if p.on_stale() != OnStaleName::Stop {
                    return at(
                        Some("on_stale"),
                        "Avoid is the fail-safe module: on_stale must be \"stop\" (no forward \
                         motion without its frame)"
                            .into(),
                    );
                }
                if p.max_age_ticks > AVOID_MAX_AGE_TICKS {
                    return at(
                        Some("max_age_ticks"),
                        format!(
                            "Avoid is the fail-safe module: max_age_ticks = {} is more than \
                             {AVOID_MAX_AGE_TICKS}, the age past which the driver counts forward \
                             motion as unsafe",
                            p.max_age_ticks
                        ),
                    );
                }
                for state in MOVING_STATES {
                    if !active_set(state).contains(ModuleId::AVOID) {
                        return at(
                            None,
                            format!(
                                "Avoid is the fail-safe module, but mission state {:?} (in \
                                 which the robot moves) does not take it",
                                state.name()
                            ),
                        );
                    }
                }
            }
        }
        // Avoid is the one module a launch must give itself: the fail-safe rules above are
        // about its entry. Every other module the scenario declares (MapNavi, which the scenario
        // loader requires, as much as Compass) that no entry plays gets a process from
        // `for_scenario`, so a launch without one is not refused here.
        for (role, why) in [
            (Role::Driver, "it is the robot"),
            (Role::Composer, "it commands the robot"),
            (
                Role::Avoid,
                "it is the fail-safe module: without it nothing stops the robot before a wall",
            ),
        ] {
            if !self.process.iter().any(|p| p.role == role) {
                return Some(Problem::missing(format!(
                    "no process has role {}: every run needs one ({why})",
                    role.as_str()
                )));
            }
        }
        None
    }

    /// The `[network]` section's first broken rule.
    fn network_problem(&self) -> Option<Problem> {
        let network = self.network.as_ref()?;
        let run = &network.run;
        if run.is_empty()
            || run.len() > MAX_NETWORK_RUN_LEN
            || !run
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return Some(Problem::network(
                "run",
                format!(
                    "[network] run = {run:?}: a run's name on Zenoh is 1 to \
                     {MAX_NETWORK_RUN_LEN} letters, digits, '-' and '_'"
                ),
            ));
        }
        if network.hosts.is_empty() {
            return Some(Problem::network(
                "[network]",
                "[network] has no [[network.host]]: name at least the robot's host (the \
                 first one)"
                    .into(),
            ));
        }
        let mut names = BTreeSet::new();
        for host in &network.hosts {
            let near = format!("\"{}\"", host.name);
            let valid = !host.name.is_empty()
                && host.name.len() <= PROCESS_NAME_LEN
                && host
                    .name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '-');
            if !valid {
                return Some(Problem::network(
                    &near,
                    format!(
                        "host {:?}: a host's name is 1 to {PROCESS_NAME_LEN} letters, digits \
                         and '-'",
                        host.name
                    ),
                ));
            }
            if !names.insert(host.name.as_str()) {
                return Some(Problem {
                    near_last: true,
                    ..Problem::network(&near, format!("host {:?} is declared twice", host.name))
                });
            }
            for endpoint in host.listen.iter().chain(&host.connect) {
                if let Some(why) = endpoint_problem(endpoint) {
                    return Some(Problem::network(
                        &format!("\"{endpoint}\""),
                        format!("host {:?}: endpoint {endpoint:?}: {why}", host.name),
                    ));
                }
            }
        }
        None
    }

    /// What is wrong with `p`'s host, if anything.
    fn host_problem(&self, p: &ProcessSpec) -> Option<String> {
        let Some(network) = &self.network else {
            return match (&p.host, p.role) {
                (Some(host), _) => Some(format!(
                    "host = {host:?}, but the launch declares no hosts ([network] with \
                     [[network.host]] entries)"
                )),
                (None, Role::Bridge) => Some(
                    "a bridge carries a run between hosts: the launch needs [network] and its \
                     [[network.host]] entries"
                        .into(),
                ),
                _ => None,
            };
        };
        let robot = &network.hosts[0].name;
        let host = p.host.as_ref().unwrap_or(robot);
        if !network.hosts.iter().any(|h| &h.name == host) {
            let hosts: Vec<&str> = network.hosts.iter().map(|h| h.name.as_str()).collect();
            return Some(format!(
                "host {host:?} is not one of [[network.host]] ({})",
                hosts.join(", ")
            ));
        }
        let on_robot = matches!(
            p.role,
            Role::Driver | Role::Composer | Role::Recorder | Role::Foxglove | Role::Ros2
        );
        if on_robot && host != robot {
            return Some(format!(
                "the {} runs on the robot's host, {robot:?} (the first [[network.host]]), not \
                 {host:?}",
                p.role
            ));
        }
        if p.standby && host != robot {
            return Some(format!(
                "a hot standby takes over by the robot's supervisor's notice: standby = true \
                 only on {robot:?}"
            ));
        }
        None
    }

    /// The hosts of a launch over hosts, the robot's first; empty for a launch on one machine.
    pub fn hosts(&self) -> Vec<&str> {
        self.network
            .iter()
            .flat_map(|n| n.hosts.iter().map(|h| h.name.as_str()))
            .collect()
    }

    /// The robot's host, the first of a launch over hosts.
    pub fn robot_host(&self) -> Option<&str> {
        self.hosts().first().copied()
    }

    /// The host `p` runs on: its own, else the robot's; `None` on one machine.
    pub fn host_of<'a>(&'a self, p: &'a ProcessSpec) -> Option<&'a str> {
        p.host.as_deref().or_else(|| self.robot_host())
    }

    /// The processes of the launch on `host` (every one for `None`: a launch on one machine),
    /// with the host's bridge, added with the default settings unless the launch has one.
    pub fn processes_on(&self, host: Option<&str>) -> Vec<ProcessSpec> {
        let Some(host) = host else {
            return self.process.clone();
        };
        let mut local: Vec<ProcessSpec> = self
            .process
            .iter()
            .filter(|p| self.host_of(p) == Some(host))
            .cloned()
            .collect();
        if !local.iter().any(|p| p.role == Role::Bridge) {
            let mut bridge = ProcessSpec::new("bridge", Role::Bridge);
            bridge.host = Some(host.to_owned());
            // First: the other hosts' frames can come in as soon as the others are up.
            local.insert(0, bridge);
        }
        local
    }

    /// The processes of the launch on other hosts than `host`.
    pub fn processes_elsewhere(&self, host: &str) -> Vec<&ProcessSpec> {
        self.process
            .iter()
            .filter(|p| self.host_of(p) != Some(host))
            .collect()
    }

    /// The arguments of `host`'s bridge: the run's name, the topics it carries each way and its
    /// endpoints. The robot's host sends what the modules elsewhere need (their control, the
    /// active set, the notices, then the sensor frames: in that order, so a module never steps
    /// a sensor frame with control older than its own) and takes in their events, frames and
    /// status; every other host the reverse, for the modules it runs.
    pub fn bridge_args(&self, host: &str) -> crate::node::bridge::BridgeArgs {
        use crate::node::bridge::{BridgeArgs, TopicArg};
        use ipc::Topic;
        let Some(network) = &self.network else {
            return BridgeArgs::default();
        };
        let spec = network.hosts.iter().find(|h| h.name == host);
        let to_modules = [
            Topic::Control,
            Topic::ActiveSet,
            Topic::Notices,
            Topic::Sensors,
        ];
        let from_modules = |on_host: &dyn Fn(&ProcessSpec) -> bool| {
            let mut topics = vec![Topic::Events];
            topics.extend(
                self.process
                    .iter()
                    .filter(|p| on_host(p))
                    .filter_map(|p| self.slot(p))
                    .map(|slot| Topic::Potential(ModuleId(slot))),
            );
            topics.push(Topic::Status);
            topics
        };
        let (exports, imports) = if Some(host) == self.robot_host() {
            let elsewhere = |p: &ProcessSpec| self.host_of(p) != Some(host);
            (to_modules.to_vec(), from_modules(&elsewhere))
        } else {
            let here = |p: &ProcessSpec| self.host_of(p) == Some(host);
            (from_modules(&here), to_modules.to_vec())
        };
        BridgeArgs {
            bridge_run: Some(network.run.clone()),
            exports: exports.into_iter().map(TopicArg).collect(),
            imports: imports.into_iter().map(TopicArg).collect(),
            listen: spec.map(|h| h.listen.clone()).unwrap_or_default(),
            connect: spec.map(|h| h.connect.clone()).unwrap_or_default(),
            no_scouting: !network.scouting,
        }
    }

    /// The module slot of a module process.
    pub fn slot(&self, p: &ProcessSpec) -> Option<u8> {
        match p.role {
            Role::Module => p.module,
            role => role.builtin_module().map(|m| m.0),
        }
    }

    /// What this launch gives process `spec` in run `run` on `scenario_spec`, whatever the run's
    /// options: its role, SCHED_FIFO priority, CPUs, module slot and, for the composer, the
    /// module policies and how it composes. A supervisor adds the run's own (seed, method, mode,
    /// generation, start, files); a benchmark that measures the product starts its processes
    /// with these.
    pub fn process_args(&self, spec: &ProcessSpec, run: &str, scenario_spec: &str) -> NodeArgs {
        let mut args = NodeArgs::new(spec.role, run, scenario_spec);
        args.priority = spec.priority;
        args.cpus.clone_from(&spec.cpus);
        if spec.role == Role::Module {
            args.slot = spec.module;
        }
        if let Some(robot) = spec.robot {
            args.robot = robot;
        }
        if args.robot == Robot::Ros2 {
            args.sensor_max_age_ticks = spec.max_age_ticks;
            args.heading = spec.heading.unwrap_or_default();
        }
        if spec.role == Role::Composer {
            args.modules = self.module_policies();
            if let Some(compose) = spec.compose {
                args.compose = compose;
            }
            if let Some(ms) = spec.compose_deadline_ms {
                args.compose_deadline_ms = ms;
            }
        }
        args
    }

    /// The composer's `--module` arguments: every module process's slot and staleness policy.
    pub fn module_policies(&self) -> Vec<ModulePolicyArg> {
        self.process
            .iter()
            .filter_map(|p| {
                let slot = self.slot(p)?;
                Some(ModulePolicyArg {
                    module: ModuleId(slot),
                    policy: StalenessPolicy {
                        max_age_ticks: p.max_age_ticks,
                        on_stale: match p.on_stale() {
                            OnStaleName::Drop => OnStale::Drop,
                            OnStaleName::Stop => OnStale::Stop,
                        },
                    },
                })
            })
            .collect()
    }

    /// This launch with its observers for a run: a recorder when `record` (`--record`), a
    /// Foxglove bridge when `foxglove` (`--foxglove`), a ROS 2 bridge when `ros2` (`--ros2`),
    /// each added after the composer with the default settings unless the description has one
    /// (to pin it, say); one it has is left out when the run does not ask for it (it would have
    /// no file, or no address).
    pub fn with_observers(&self, record: bool, foxglove: bool, ros2: bool) -> Self {
        let mut launch = self.clone();
        for (role, wanted) in [
            (Role::Recorder, record),
            (Role::Foxglove, foxglove),
            (Role::Ros2, ros2),
        ] {
            let has = launch.process.iter().any(|p| p.role == role);
            if !wanted {
                launch.process.retain(|p| p.role != role);
            } else if !has {
                launch.process.push(ProcessSpec::new(role.as_str(), role));
            }
        }
        launch
    }

    /// The names of the processes, in launch order.
    pub fn names(&self) -> Vec<&str> {
        self.process.iter().map(|p| p.name.as_str()).collect()
    }
}

/// Why `endpoint` is not one a bridge can use, if it is not: a Zenoh endpoint over TCP, the one
/// transport pfnav builds Zenoh with (`tcp/ADDR:PORT`).
fn endpoint_problem(endpoint: &str) -> Option<String> {
    match endpoint.parse::<zenoh::config::EndPoint>() {
        Err(error) => Some(format!("not a Zenoh endpoint (tcp/ADDR:PORT): {error}")),
        Ok(parsed) if parsed.protocol().as_str() != "tcp" => Some(format!(
            "protocol {:?}: pfnav's Zenoh has TCP only (tcp/ADDR:PORT)",
            parsed.protocol().as_str()
        )),
        Ok(_) => None,
    }
}

/// The 1-based line of byte `offset` in `source`.
fn line_of(source: &str, offset: usize) -> usize {
    line_of_bytes(source.as_bytes(), offset)
}

/// The 1-based line of byte `offset` in `bytes`.
fn line_of_bytes(bytes: &[u8], offset: usize) -> usize {
    let end = offset.min(bytes.len());
    bytes[..end].iter().filter(|&&b| b == b'\n').count() + 1
}

/// What is wrong with a process's `command`, if anything: the supervisor runs its first word as
/// a program (a path, or a name looked up in `PATH`) with the rest as arguments, so the program
/// must be there and executable, and no word may hold a NUL byte (no process can receive one).
fn command_problem(command: &[String]) -> Option<String> {
    use std::os::unix::fs::PermissionsExt;
    let program = command.first()?;
    if command.iter().any(|word| word.contains('\0')) {
        return Some("command: a word holds a NUL byte, which no program can receive".into());
    }
    let executable = |path: &Path| {
        std::fs::metadata(path).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
    };
    let found = if program.contains('/') {
        executable(Path::new(program))
    } else {
        !program.is_empty()
            && std::env::var_os("PATH").is_some_and(|paths| {
                std::env::split_paths(&paths).any(|dir| executable(&dir.join(program)))
            })
    };
    (!found).then(|| {
        format!(
            "command: program {program:?} is not an executable file{}",
            if program.contains('/') {
                ""
            } else {
                " in any directory of PATH"
            }
        )
    })
}

/// Turns a problem into an error with its line: the setting's, else its entry's.
fn locate(source: &str, origin: &str, problem: Problem) -> LaunchError {
    let line = problem
        .index
        .and_then(|index| entry_offset(source, index, problem.field))
        .or_else(|| {
            let near = problem.near.as_deref()?;
            if problem.near_last {
                source.rfind(near)
            } else {
                source.find(near)
            }
        })
        .map(|offset| line_of(source, offset));
    let location = Location {
        file: origin.to_owned(),
        line,
    };
    match problem.name {
        Some(name) => LaunchError::Invalid {
            location,
            name,
            problem: problem.text,
        },
        None => LaunchError::Missing {
            location,
            problem: problem.text,
        },
    }
}

/// The byte offset of process entry `index` in `source`, or of its `field` when written there.
/// For an entry, the offset of its first setting (the `[[process]]` header's own span is not
/// kept by the parser).
fn entry_offset(source: &str, index: usize, field: Option<&str>) -> Option<usize> {
    let document = toml::de::DeTable::parse(source).ok()?;
    let (_, processes) = document
        .get_ref()
        .iter()
        .find(|(key, _)| key.get_ref().as_ref() == "process")?;
    let toml::de::DeValue::Array(processes) = processes.get_ref() else {
        return None;
    };
    let entry = processes.get(index)?;
    let toml::de::DeValue::Table(table) = entry.get_ref() else {
        return Some(entry.span().start);
    };
    let keyed = |name: &str| {
        table
            .iter()
            .find(|(key, _)| key.get_ref().as_ref() == name)
            .map(|(key, _)| key.span().start)
    };
    field
        .and_then(keyed)
        .or_else(|| table.iter().map(|(key, _)| key.span().start).min())
        .or(Some(entry.span().start))
}

#[cfg(test)]
mod tests {
    use super::*;
    use map::params::ModuleSets;
    use proptest::prelude::*;

    const BASE: &str = "\
[[process]]
name = \"driver\"
role = \"driver\"

[[process]]
name = \"avoid\"
role = \"avoid\"

[[process]]
name = \"mapnavi\"
role = \"mapnavi\"

[[process]]
name = \"composer\"
role = \"composer\"
";

    /// Asserts that `source` is refused with `expected` in the message.
    fn check_refused(source: &str, expected: &str) {
        let message = Launch::parse_named(source, "test.toml")
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(
            message.contains(expected),
            "expected {expected:?} in {message:?}"
        );
    }

    #[test]
    fn the_builtin_launch_has_the_five_roles_and_avoid_fails_safe() {
        let launch = Launch::builtin();
        assert_eq!(launch.process.len(), 5);
        let policies = launch.module_policies();
        assert_eq!(policies.len(), 3);
        let avoid = policies
            .iter()
            .find(|p| p.module == ModuleId::AVOID)
            .unwrap();
        assert_eq!(avoid.policy.on_stale, OnStale::Stop);
    }

    #[test]
    fn the_smallest_safe_launch_is_accepted_and_avoid_fails_safe_by_default() {
        let launch = Launch::parse(BASE).unwrap();
        let avoid = &launch.process[1];
        assert_eq!(avoid.on_stale(), OnStaleName::Stop);
        assert_eq!(avoid.watchdog_ticks(), 2 + WATCHDOG_MARGIN_TICKS);
        assert_eq!(
            launch.process[3].watchdog_ticks(),
            3 + WATCHDOG_MARGIN_TICKS
        );
    }

    #[test]
    fn bad_launch_descriptions_are_refused_with_the_file_the_line_and_the_process() {
        let cases = [
            (
                format!("{BASE}[[process]]\nname = \"driver\"\nrole = \"compass\"\n"),
                "test.toml:17: process \"driver\": the name is used twice",
            ),
            (
                format!("{BASE}[[process]]\nname = \"c\"\nrole = \"compass\"\npriority = 120\n"),
                "test.toml:19: process \"c\": priority 120 is not 0-99",
            ),
            (
                format!(
                    "{BASE}[[process]]\nname = \"c\"\nrole = \"compass\"\ncompose = \"on-answers\"\n"
                ),
                "test.toml:19: process \"c\": only the composer composes",
            ),
            (
                format!("{BASE}[[process]]\nname = \"c\"\nrole = \"compass\"\nrobot = \"ros2\"\n"),
                "test.toml:19: process \"c\": only the driver drives a robot",
            ),
            (
                BASE.replace(
                    "role = \"driver\"\n",
                    "role = \"driver\"\nheading = \"imu\"\n",
                ),
                "test.toml:4: process \"driver\": only the driver of a ROS 2 robot (robot = \
                 \"ros2\") takes its heading from a topic",
            ),
            (
                BASE.replace(
                    "role = \"driver\"\n",
                    "role = \"driver\"\nrobot = \"ros2\"\nmax_age_ticks = 11\n",
                ),
                "test.toml:5: process \"driver\": max_age_ticks = 11 is not 1 to 10",
            ),
            (
                BASE.replace(
                    "role = \"driver\"\n",
                    "role = \"driver\"\nrobot = \"ros2\"\nmax_age_ticks = 0\n",
                ),
                "test.toml:5: process \"driver\": max_age_ticks = 0 is not 1 to 10",
            ),
            (
                BASE.replace(
                    "role = \"composer\"\n",
                    "role = \"composer\"\ncompose_deadline_ms = 50\n",
                ),
                "test.toml:16: process \"composer\": compose_deadline_ms = 50 is not 1 to 45 ms",
            ),
            (
                BASE.replace(
                    "role = \"composer\"\n",
                    "role = \"composer\"\nstandby = true\n",
                ),
                "test.toml:16: process \"composer\": only a built-in module (avoid, compass, \
                 mapnavi) has a standby",
            ),
            (
                format!(
                    "{BASE}[[process]]\nname = \"x\"\nrole = \"module\"\nmodule = 0\ncommand = [\"x\"]\n"
                ),
                "test.toml:19: process \"x\": a user module needs `module` = 1 to 31 (slot 0 is \
                 Avoid's",
            ),
            (
                format!(
                    "{BASE}[[process]]\nname = \"x\"\nrole = \"module\"\nmodule = 2\ncommand = [\"x\"]\n"
                ),
                "test.toml:18: process \"x\": module slot 2 is used twice",
            ),
            (
                format!("{BASE}[[process]]\nname = \"c\"\nrole = \"compass\"\ncpus = [99]\n"),
                "test.toml:19: process \"c\": cpu 99 is not one this run may use",
            ),
            (
                "[[process]]\nname = \"driver\"\nrole = \"driver\"\n".to_owned(),
                "test.toml: no process has role composer",
            ),
            (
                format!("{BASE}[[process]]\nname = \"c\"\nrole = \"compass\"\nspeed = 3\n"),
                "test.toml:19: unknown field `speed`",
            ),
            (
                format!(
                    "{BASE}[[process]]\nname = \"{}\"\nrole = \"compass\"\n",
                    "x".repeat(33)
                ),
                "a name is at most 32 characters",
            ),
            (
                format!("{BASE}[modules.avoid]\nreaction_cm = 40\n"),
                "test.toml:16: [modules]: parameters are set in the scenario file",
            ),
            (
                format!("composer = {{ k_v = 0.6 }}\n{BASE}"),
                "test.toml:1: [composer]: parameters are set in the scenario file",
            ),
        ];
        for (source, expected) in cases {
            check_refused(&source, expected);
        }
    }

    #[test]
    fn a_launch_needs_exactly_one_driver_and_one_composer() {
        check_refused(
            &format!("{BASE}\n[[process]]\nname = \"driver2\"\nrole = \"driver\"\n"),
            "test.toml:19: process \"driver2\": a second driver: a run has exactly one driver \
             (the first is \"driver\")",
        );
        check_refused(
            &format!("{BASE}\n[[process]]\nname = \"c2\"\nrole = \"composer\"\n"),
            "test.toml:19: process \"c2\": a second composer",
        );
        check_refused(
            &BASE.replace("role = \"driver\"", "role = \"compass\""),
            "test.toml: no process has role driver: every run needs one",
        );
        check_refused(
            &BASE.replace("role = \"composer\"", "role = \"compass\""),
            "no process has role composer",
        );
    }

    #[test]
    fn a_launch_without_a_fail_safe_avoid_is_refused() {
        check_refused(
            &BASE.replace("role = \"avoid\"", "role = \"compass\""),
            "test.toml: no process has role avoid: every run needs one (it is the fail-safe \
             module",
        );
        check_refused(
            &BASE.replace(
                "role = \"avoid\"\n",
                "role = \"avoid\"\non_stale = \"drop\"\n",
            ),
            "test.toml:8: process \"avoid\": Avoid is the fail-safe module: on_stale must be \
             \"stop\"",
        );
        check_refused(
            &BASE.replace(
                "role = \"avoid\"\n",
                "role = \"avoid\"\nmax_age_ticks = 5\n",
            ),
            "test.toml:8: process \"avoid\": Avoid is the fail-safe module: max_age_ticks = 5 is \
             more than 2",
        );
    }

    #[test]
    fn avoid_must_be_active_in_every_state_in_which_the_robot_moves() {
        // Today's sets pass.
        for state in MOVING_STATES {
            assert!(state.modules().contains(ModuleId::AVOID), "{state:?}");
        }
        // A set without Avoid in Found is refused, at Avoid's entry.
        let without_avoid_in_found = |state: MissionState| match state {
            MissionState::Found => ModuleMask::of(&[ModuleId::MAPNAVI]),
            other => other.modules(),
        };
        let message = Launch::parse_with(BASE, "test.toml", without_avoid_in_found)
            .unwrap_err()
            .to_string();
        assert_eq!(
            message,
            "test.toml:6: process \"avoid\": Avoid is the fail-safe module, but mission state \
             \"Found\" (in which the robot moves) does not take it"
        );
    }

    #[test]
    fn the_states_left_out_of_the_moving_ones_do_not_drive_forward() {
        // Arrival turns on the spot only because MapNavi's TF is 0 there; Goal stops.
        assert_eq!(modules::MapNaviConfig::DEFAULT.arrival_tf_scale, 0.0);
        let still: Vec<MissionState> = MissionState::ALL
            .into_iter()
            .filter(|s| !MOVING_STATES.contains(s))
            .collect();
        assert_eq!(still, [MissionState::Arrival, MissionState::Goal]);
    }

    #[test]
    fn restart_and_watchdog_settings_are_bounded_with_the_bound_in_the_message() {
        let with = |setting: &str| {
            BASE.replace(
                "role = \"mapnavi\"\n",
                &format!("role = \"mapnavi\"\n{setting}\n"),
            )
        };
        let cases = [
            (
                with("backoff_ms = 9223372036854775807"),
                "test.toml:12: process \"mapnavi\": backoff_ms = 9223372036854775807 is more than 60000",
            ),
            (with("backoff_ms = 18446744073709551615"), "test.toml:12: "),
            (with("window_s = 0"), "window_s = 0 is not 1 to 3600 s"),
            (
                with("window_s = 100000"),
                "window_s = 100000 is not 1 to 3600 s",
            ),
            (
                with("max_restarts = 4000000000"),
                "max_restarts = 4000000000 is more than 1000",
            ),
            (
                with("max_age_ticks = 1000"),
                "max_age_ticks = 1000 is more than 200",
            ),
            (
                with("watchdog_ticks = 2"),
                "test.toml:12: process \"mapnavi\": watchdog_ticks = 2 is not 5 to 1200 ticks",
            ),
            (
                with("watchdog_ticks = 100000"),
                "watchdog_ticks = 100000 is not 5 to 1200",
            ),
            (
                with("max_age_ticks = 50\nwatchdog_ticks = 40"),
                "or not above its staleness limit of 50 ticks",
            ),
            (with("backoff_ms = -1"), "test.toml:12: invalid value"),
        ];
        for (source, expected) in cases {
            check_refused(&source, expected);
        }
        let bounds =
            with("backoff_ms = 60000\nwindow_s = 3600\nmax_restarts = 1000\nwatchdog_ticks = 1200");
        Launch::parse(&bounds).unwrap();
    }

    /// The message for `source`, or `accepted`.
    fn refusal(source: &str) -> String {
        match Launch::parse_named(source, "test.toml") {
            Ok(_) => "accepted".to_owned(),
            Err(error) => error.to_string(),
        }
    }

    /// A user module's command and a process's name, and the exact message for each: the
    /// program must be found as the supervisor will run it, and a character that is not allowed
    /// is named by its code point when it does not print as itself.
    #[test]
    fn commands_and_names_are_checked_as_the_supervisor_will_use_them() {
        let module = |command: &str| {
            format!(
                "{BASE}[[process]]\nname = \"x\"\nrole = \"module\"\nmodule = 4\ncommand = {command}\n"
            )
        };
        let cases = [
            (module("[\"/bin/sh\", \"-c\", \"true\"]"), "accepted"),
            (module("[\"sh\"]"), "accepted"),
            (
                module("[\"no-such-program-for-pfnav\"]"),
                "test.toml:20: process \"x\": command: program \"no-such-program-for-pfnav\" is \
                 not an executable file in any directory of PATH",
            ),
            (
                module("[\"/etc/passwd\"]"),
                "test.toml:20: process \"x\": command: program \"/etc/passwd\" is not an \
                 executable file",
            ),
            (
                module("[\"\"]"),
                "test.toml:20: process \"x\": command: program \"\" is not an executable file in \
                 any directory of PATH",
            ),
            (
                module("[\"/bin/sh\", \"a\\u0000b\"]"),
                "test.toml:20: process \"x\": command: a word holds a NUL byte, which no program \
                 can receive",
            ),
            (
                BASE.replace("name = \"avoid\"", "name = \"avoid\\u00a0\""),
                "test.toml:6: process \"avoid\\u{a0}\": a name is letters, digits and '-', not \
                 U+00A0 (no-break space)",
            ),
            (
                BASE.replace("name = \"avoid\"", "name = \"avoïd\""),
                "test.toml:6: process \"avoïd\": a name is letters, digits and '-', not 'ï' \
                 (U+00EF)",
            ),
        ];
        for (source, expected) in cases {
            assert_eq!(refusal(&source), expected, "{source}");
        }
    }

    #[test]
    fn a_user_module_may_take_compass_or_mapnavi_slot_in_place_of_the_built_in_process() {
        // BASE has no compass: a module of the user's own takes slot 1, and the composer is
        // told its staleness policy there (dropped when stale, as the built-in Compass).
        let source = format!(
            "{BASE}[[process]]\nname = \"compass\"\nrole = \"module\"\nmodule = 1\n\
             command = [\"sh\"]\n"
        );
        let launch = Launch::parse_named(&source, "test.toml").expect("accepted");
        let compass = launch.process.iter().find(|p| p.name == "compass").unwrap();
        assert_eq!(launch.slot(compass), Some(ModuleId::COMPASS.0));
        let policies = launch.module_policies();
        let policy = policies
            .iter()
            .find(|m| m.module == ModuleId::COMPASS)
            .expect("the composer gets slot 1's policy");
        assert_eq!(compass.on_stale(), OnStaleName::Drop);
        assert_eq!(policy.to_string(), "1:2:drop");
        // Beside the built-in MapNavi, slot 2 is taken.
        let twice = format!(
            "{BASE}[[process]]\nname = \"m\"\nrole = \"module\"\nmodule = 2\ncommand = [\"sh\"]\n"
        );
        assert_eq!(
            refusal(&twice),
            "test.toml:18: process \"m\": module slot 2 is used twice"
        );
    }

    /// A file too large is refused before it is read; a missing file's reason is printed once
    /// (it is the message, not also the source); one that is not UTF-8 names its line.
    #[test]
    fn a_launch_file_too_large_missing_or_not_utf8_is_refused_with_its_name() {
        let dir = std::env::temp_dir().join(format!("pfnav-launch-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let message = |path: &Path| Launch::load(path).map(|_| ()).unwrap_err().to_string();
        let big = dir.join("big.toml");
        std::fs::write(&big, format!("{BASE}{}", "#\n".repeat(40_000))).unwrap();
        assert_eq!(
            message(&big),
            format!(
                "{}: the file has 80183 bytes: a launch description is at most 65536 bytes (64 KiB)",
                big.display()
            )
        );
        assert_eq!(
            message(Path::new("/dev/zero")),
            "/dev/zero: the file has more: a launch description is at most 65536 bytes (64 KiB)"
        );
        let latin1 = dir.join("latin1.toml");
        std::fs::write(&latin1, [BASE.as_bytes(), b"# caf\xe9\n"].concat()).unwrap();
        assert_eq!(
            message(&latin1),
            format!(
                "{}:16: byte 0xE9 is not UTF-8 text: save the file as UTF-8",
                latin1.display()
            )
        );
        let missing = dir.join("missing.toml");
        let error = Launch::load(&missing).unwrap_err();
        assert_eq!(
            error.to_string(),
            format!(
                "reading {}: No such file or directory (os error 2)",
                missing.display()
            )
        );
        assert!(std::error::Error::source(&error).is_none());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// One `[[process]]` entry of `role` named `name` (each sometimes replaced by another, right
    /// or wrong) with random settings, right or wrong.
    fn process_entry(role: &'static str, name: &'static str) -> impl Strategy<Value = String> {
        let role = prop_oneof![
            9 => Just(role),
            1 => prop::sample::select(vec![
                "driver", "avoid", "compass", "mapnavi", "composer", "module", "camera",
            ]),
        ];
        let name = prop_oneof![
            9 => Just(name),
            1 => prop::sample::select(vec!["driver", "avoid", "mine", "a b", "", "\u{a0}"]),
        ];
        let setting = |key: &'static str, values: Vec<&'static str>| {
            prop::option::weighted(0.04, prop::sample::select(values))
                .prop_map(move |value| value.map_or(String::new(), |v| format!("{key} = {v}\n")))
        };
        (
            role,
            name,
            (
                setting("priority", vec!["0", "50", "99", "100", "-1"]),
                setting("max_age_ticks", vec!["0", "2", "3", "200", "201"]),
                setting("on_stale", vec!["\"stop\"", "\"drop\"", "\"wait\""]),
                setting("module", vec!["2", "3", "7", "8", "255"]),
                setting(
                    "command",
                    vec!["[\"sh\"]", "[]", "[\"/no/such/program\"]", "[\"\"]", "\"sh\""],
                ),
            ),
            (
                setting("restart", vec!["\"never\"", "\"always\"", "\"on-failure\"", "\"x\""]),
                setting("backoff_ms", vec!["0", "60000", "60001", "18446744073709551615"]),
                setting("max_restarts", vec!["0", "1000", "1001"]),
                setting("window_s", vec!["0", "1", "3600", "3601"]),
                setting("watchdog_ticks", vec!["4", "5", "22", "1200", "1201"]),
                setting("cpus", vec!["[]", "[0]", "[1]", "[0, 1]", "[4096]"]),
            ),
        )
            .prop_map(|(role, name, (a, b, c, d, e), (f, g, h, i, j, k))| {
                format!("[[process]]\nname = \"{name}\"\nrole = \"{role}\"\n{a}{b}{c}{d}{e}{f}{g}{h}{i}{j}{k}\n")
            })
    }

    /// A description: the roles a run needs and a few more, in any order, each entry perhaps
    /// broken.
    fn launch_text() -> impl Strategy<Value = String> {
        let needed = vec![
            process_entry("driver", "driver").boxed(),
            process_entry("avoid", "avoid").boxed(),
            process_entry("mapnavi", "mapnavi").boxed(),
            process_entry("composer", "composer").boxed(),
        ];
        let more = prop::collection::vec(
            prop_oneof![
                6 => process_entry("compass", "compass"),
                1 => process_entry("module", "mine"),
                1 => process_entry("driver", "driver2"),
            ],
            0..2,
        );
        (needed, more)
            .prop_flat_map(|(needed, more)| Just([needed, more].concat()).prop_shuffle())
            .prop_map(|entries| entries.concat())
    }

    /// What every accepted description is: the rules of the module doc, as a reader checks them.
    fn check_accepted(launch: &Launch) -> Result<(), TestCaseError> {
        let count = |role| launch.process.iter().filter(|p| p.role == role).count();
        prop_assert_eq!(count(Role::Driver), 1);
        prop_assert_eq!(count(Role::Composer), 1);
        // MapNavi, like Compass, need not be there: `for_scenario` gives it a process.
        prop_assert!(count(Role::Avoid) >= 1);
        let names: BTreeSet<&str> = launch.names().into_iter().collect();
        prop_assert_eq!(names.len(), launch.process.len());
        for p in &launch.process {
            if p.role == Role::Avoid {
                prop_assert_eq!(p.on_stale(), OnStaleName::Stop);
                prop_assert!(p.max_age_ticks <= AVOID_MAX_AGE_TICKS);
            }
            prop_assert!(p.backoff_ms <= MAX_BACKOFF_MS && WINDOW_S.contains(&p.window_s));
            prop_assert!(p.max_restarts <= MAX_RESTARTS && p.max_age_ticks <= MAX_AGE_TICKS);
            prop_assert!(WATCHDOG_TICKS.contains(&p.watchdog_ticks()));
            prop_assert!((0..=99).contains(&p.priority));
        }
        prop_assert!(
            launch
                .module_policies()
                .iter()
                .any(|m| m.module == ModuleId::AVOID)
        );
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]

        /// Fuzzing: any list of processes with any settings is a description that
        /// keeps every rule, or a refusal that names the file; never a panic.
        #[test]
        fn any_process_list_is_a_safe_launch_or_a_refusal_naming_the_file(
            source in launch_text(),
        ) {
            match Launch::parse_named(&source, "test.toml") {
                Ok(launch) => check_accepted(&launch)?,
                Err(error) => prop_assert!(error.to_string().starts_with("test.toml"), "{}", error),
            }
        }

        /// Fuzzing: the built-in description with characters inserted, deleted or replaced.
        #[test]
        fn the_builtin_launch_with_characters_changed_is_safe_or_refused(
            edits in prop::collection::vec((any::<prop::sample::Index>(), 0u8..3, any::<char>()), 1..8),
        ) {
            let mut text: Vec<char> = DEFAULT_LAUNCH.chars().collect();
            for (at, kind, c) in edits {
                let at = at.index(text.len());
                match kind {
                    0 => text.insert(at, c),
                    1 => { text.remove(at); }
                    _ => text[at] = c,
                }
            }
            let source: String = text.into_iter().collect();
            match Launch::parse_named(&source, "test.toml") {
                Ok(launch) => check_accepted(&launch)?,
                Err(error) => prop_assert!(error.to_string().starts_with("test.toml"), "{}", error),
            }
        }
    }

    /// The process-list generator reaches both sides, so the property is not vacuous.
    #[test]
    fn the_generated_process_lists_are_both_accepted_and_refused() {
        use proptest::strategy::ValueTree;
        let mut runner = proptest::test_runner::TestRunner::deterministic();
        let strategy = launch_text();
        let (mut accepted, mut refused) = (0, 0);
        for _ in 0..500 {
            let source = strategy.new_tree(&mut runner).unwrap().current();
            match Launch::parse(&source) {
                Ok(_) => accepted += 1,
                Err(_) => refused += 1,
            }
        }
        assert!(
            accepted >= 50 && refused >= 50,
            "{accepted} accepted, {refused} refused"
        );
    }

    /// A scenario's module sets: the paper's, with `extra` declared in slot 3 and taken in
    /// Next LM.
    fn sets_with(extra: Option<&str>) -> ModuleSets {
        let mut sets = ModuleSets::paper();
        if let Some(name) = extra {
            sets.modules.push(map::params::ModuleDecl {
                name: name.to_owned(),
                slot: ModuleId(3),
                params: toml::Table::new(),
                external: false,
                at: None,
            });
            sets.active[MissionState::NextLm.index()] =
                sets.active[MissionState::NextLm.index()].with(ModuleId(3));
        }
        sets
    }

    #[test]
    fn the_launch_follows_the_scenarios_modules() {
        let names = |l: &Launch| l.names().iter().map(|n| n.to_string()).collect::<Vec<_>>();
        let builtin = Launch::builtin();
        // The paper's sets: the built-in launch as it is.
        assert_eq!(builtin.for_scenario(&ModuleSets::paper()).unwrap(), builtin);
        // A fourth module gets a process before the composer, at the modules' priority, and
        // the composer its policy.
        let four = builtin.for_scenario(&sets_with(Some("wall"))).unwrap();
        assert_eq!(
            names(&four),
            ["driver", "avoid", "compass", "mapnavi", "wall", "composer"]
        );
        let wall = &four.process[4];
        assert_eq!(
            (wall.role, wall.module, wall.priority),
            (Role::Module, Some(3), 70)
        );
        assert!(wall.command.is_empty());
        let slots: Vec<u8> = four.module_policies().iter().map(|p| p.module.0).collect();
        assert_eq!(slots, [0, 1, 2, 3]);
        // Compass not declared: its process is left out.
        let mut without_compass = ModuleSets::paper();
        without_compass.modules.retain(|m| m.name != "compass");
        let three = builtin.for_scenario(&without_compass).unwrap();
        assert_eq!(names(&three), ["driver", "avoid", "mapnavi", "composer"]);
        // A launch entry for the module is kept as written (here: pinned, its own staleness).
        let source = format!(
            "{BASE}[[process]]\nname = \"w\"\nrole = \"module\"\nmodule = 3\nmax_age_ticks = 4\n"
        );
        let own = Launch::parse_named(&source, "test.toml").unwrap();
        // (Compass, which this launch lacks and the scenario declares, gets one.)
        let kept = own.for_scenario(&sets_with(Some("wall"))).unwrap();
        assert_eq!(
            names(&kept),
            ["driver", "avoid", "mapnavi", "compass", "composer", "w"]
        );
        assert_eq!(kept.process[5].max_age_ticks, 4);
        // ... and refused, at its line, when the scenario declares no module in its slot.
        let refused = own
            .for_scenario(&ModuleSets::paper())
            .unwrap_err()
            .to_string();
        assert_eq!(
            refused,
            "test.toml:17: process \"w\": module slot 3: the scenario declares no module in it \
             ([[mission.modules]]), so no mission state would ever take it"
        );
        // A process of another part under the module's name.
        let taken = Launch::parse_named(
            &BASE.replace("name = \"mapnavi\"", "name = \"wall\""),
            "test.toml",
        )
        .unwrap();
        let error = taken
            .for_scenario(&sets_with(Some("wall")))
            .unwrap_err()
            .to_string();
        assert!(
            error.starts_with("test.toml:10: process \"wall\": the scenario's module \"wall\""),
            "{error}"
        );
        // An external module: played by a launch process with its command, refused without.
        let mut external = sets_with(Some("fifth"));
        external.modules[3].external = true;
        assert_eq!(
            builtin.for_scenario(&external).unwrap_err().to_string(),
            "runtime/launch/default.toml (built in): process \"fifth\": the scenario's module \
             \"fifth\" (slot 3) is external, a program of its own: it needs a process with its \
             `command` (role = \"module\", module = 3, command = [...]) in a launch description \
             (--launch)"
        );
        assert_eq!(
            own.for_scenario(&external).unwrap_err().to_string(),
            "test.toml:17: process \"w\": the scenario's module \"fifth\" (slot 3) is external, \
             a program of its own: it needs a process with its `command` (role = \"module\", \
             module = 3, command = [...]) in a launch description (--launch)"
        );
        let with_command =
            Launch::parse_named(&format!("{source}command = [\"sh\"]\n"), "test.toml").unwrap();
        let played = with_command.for_scenario(&external).unwrap();
        assert_eq!(played.process[5].command, ["sh"]);
        // Sets without Avoid in a moving state (the scenario loader refuses them first).
        let mut unsafe_sets = ModuleSets::paper();
        unsafe_sets.active[MissionState::Lost.index()] = ModuleMask::of(&[ModuleId::MAPNAVI]);
        let error = builtin.for_scenario(&unsafe_sets).unwrap_err().to_string();
        assert!(error.contains("mission state \"Lost\""), "{error}");
    }

    /// Every module the scenario declares that the launch lacks is filled in, MapNavi as much
    /// as Compass, each as `pfnav node module --slot N` before the composer; only Avoid, whose
    /// entry the fail-safe rules are about, must be the launch's own.
    #[test]
    fn a_launch_without_mapnavi_or_compass_gets_them_from_the_scenario() {
        let without = |role: &str| {
            let source = BASE.replace(
                &format!("name = \"{role}\"\nrole = \"{role}\"\n"),
                "name = \"camera\"\nrole = \"module\"\nmodule = 5\n",
            );
            Launch::parse_named(&source, "test.toml").unwrap()
        };
        let mut sets = ModuleSets::paper();
        sets.modules.push(map::params::ModuleDecl {
            name: "camera".to_owned(),
            slot: ModuleId(5),
            params: toml::Table::new(),
            external: false,
            at: None,
        });
        // BASE has no Compass; this one has no MapNavi either.
        let no_mapnavi = without("mapnavi").for_scenario(&sets).unwrap();
        assert_eq!(
            no_mapnavi.names(),
            [
                "driver", "avoid", "camera", "compass", "mapnavi", "composer"
            ]
        );
        let filled: Vec<(Role, Option<u8>, bool)> = no_mapnavi.process[3..5]
            .iter()
            .map(|p| (p.role, p.module, p.command.is_empty()))
            .collect();
        assert_eq!(
            filled,
            [(Role::Module, Some(1), true), (Role::Module, Some(2), true)]
        );
        let slots: Vec<u8> = no_mapnavi
            .module_policies()
            .iter()
            .map(|p| p.module.0)
            .collect();
        assert_eq!(slots, [0, 5, 1, 2]);
        // BASE itself (no Compass) is filled in the same way.
        let base = Launch::parse_named(BASE, "test.toml").unwrap();
        assert_eq!(
            base.for_scenario(&ModuleSets::paper()).unwrap().names(),
            ["driver", "avoid", "mapnavi", "compass", "composer"]
        );
        // Avoid is not filled in: a launch without it is refused before any scenario.
        check_refused(
            &BASE.replace("role = \"avoid\"", "role = \"compass\""),
            "test.toml: no process has role avoid",
        );
    }

    #[test]
    fn the_moving_states_are_the_scenario_loaders_moving_states() {
        let keys: Vec<&str> = MOVING_STATES.iter().map(|s| s.key()).collect();
        assert_eq!(keys, map::params::MOVING_STATE_KEYS);
    }

    /// BASE over two hosts, MapNavi on `gpu` (the `[network]` section is lines 1-12; BASE
    /// follows, MapNavi's `host` on line 24).
    fn hosts() -> String {
        let network = "\
[network]
run = \"demo\"
scouting = false

[[network.host]]
name = \"robot\"
listen = [\"tcp/0.0.0.0:7447\"]

[[network.host]]
name = \"gpu\"
connect = [\"tcp/10.0.0.1:7447\"]

";
        let processes = BASE.replace(
            "role = \"mapnavi\"\n",
            "role = \"mapnavi\"\nhost = \"gpu\"\n",
        );
        format!("{network}{processes}")
    }

    #[test]
    fn a_launch_over_hosts_gives_each_host_its_processes_and_its_bridges_topics() {
        use crate::node::bridge::TopicArg;
        let launch = Launch::parse_named(&hosts(), "hosts.toml").unwrap();
        assert_eq!(launch.hosts(), ["robot", "gpu"]);
        assert_eq!(launch.robot_host(), Some("robot"));
        let names = |host| {
            launch
                .processes_on(Some(host))
                .iter()
                .map(|p| p.name.clone())
                .collect::<Vec<_>>()
        };
        assert_eq!(names("robot"), ["bridge", "driver", "avoid", "composer"]);
        assert_eq!(names("gpu"), ["bridge", "mapnavi"]);
        let elsewhere: Vec<&str> = launch
            .processes_elsewhere("robot")
            .iter()
            .map(|p| p.name.as_str())
            .collect();
        assert_eq!(elsewhere, ["mapnavi"]);
        // The composer hears every module of every host.
        assert_eq!(launch.module_policies().len(), 2);
        let paths =
            |topics: &[TopicArg]| topics.iter().map(ToString::to_string).collect::<Vec<_>>();
        let robot = launch.bridge_args("robot");
        assert_eq!(
            paths(&robot.exports),
            ["control", "active-set", "notices", "sensors"]
        );
        assert_eq!(
            paths(&robot.imports),
            ["events", "module/mapnavi/potential", "status"]
        );
        assert_eq!(robot.listen, ["tcp/0.0.0.0:7447"]);
        assert!(robot.connect.is_empty());
        assert_eq!(robot.bridge_run.as_deref(), Some("demo"));
        assert!(robot.no_scouting);
        let gpu = launch.bridge_args("gpu");
        assert_eq!(paths(&gpu.exports), paths(&robot.imports));
        assert_eq!(paths(&gpu.imports), paths(&robot.exports));
        assert_eq!(gpu.connect, ["tcp/10.0.0.1:7447"]);
        // The example of the README.
        let example = Launch::parse_named(
            include_str!("../../../examples/hosts/launch.toml"),
            "examples/hosts/launch.toml",
        )
        .unwrap();
        assert_eq!(example.hosts(), ["robot", "gpu"]);
        let gpu: Vec<String> = example
            .processes_on(Some("gpu"))
            .into_iter()
            .map(|p| p.name)
            .collect();
        assert_eq!(gpu, ["bridge", "mapnavi"]);
        // On one machine there is no bridge.
        let one = Launch::builtin();
        assert!(one.hosts().is_empty());
        assert_eq!(one.processes_on(None).len(), one.process.len());
        assert!(
            !one.processes_on(None)
                .iter()
                .any(|p| p.role == Role::Bridge)
        );
    }

    #[test]
    fn a_launch_over_hosts_is_refused_at_the_line_that_breaks_a_rule() {
        let hosts = hosts();
        let cases = [
            (
                hosts.replace("run = \"demo\"", "run = \"de mo\""),
                "hosts.toml:2: [network] run = \"de mo\": a run's name on Zenoh is 1 to 40",
            ),
            (
                hosts.replace("name = \"gpu\"", "name = \"robot\""),
                "hosts.toml:10: host \"robot\" is declared twice",
            ),
            (
                hosts.replace("tcp/10.0.0.1:7447", "quic/10.0.0.1:7447"),
                "hosts.toml:11: host \"gpu\": endpoint \"quic/10.0.0.1:7447\": protocol \"quic\": \
                 pfnav's Zenoh has TCP only",
            ),
            (
                hosts.replace("tcp/10.0.0.1:7447", "10.0.0.1"),
                "hosts.toml:11: host \"gpu\": endpoint \"10.0.0.1\": not a Zenoh endpoint",
            ),
            (
                hosts.replace("host = \"gpu\"", "host = \"cpu\""),
                "hosts.toml:24: process \"mapnavi\": host \"cpu\" is not one of \
                 [[network.host]] (robot, gpu)",
            ),
            (
                hosts.replace("role = \"driver\"", "role = \"driver\"\nhost = \"gpu\""),
                "hosts.toml:16: process \"driver\": the driver runs on the robot's host, \
                 \"robot\"",
            ),
            (
                hosts.replace("host = \"gpu\"", "host = \"gpu\"\nstandby = true"),
                "hosts.toml:24: process \"mapnavi\": a hot standby takes over",
            ),
            (
                format!(
                    "{hosts}\n[[process]]\nname = \"b1\"\nrole = \"bridge\"\nhost = \"gpu\"\n\
                     \n[[process]]\nname = \"b2\"\nrole = \"bridge\"\nhost = \"gpu\"\n"
                ),
                "process \"b2\": a second bridge on host \"gpu\"",
            ),
            (
                BASE.replace("role = \"mapnavi\"", "role = \"mapnavi\"\nhost = \"gpu\""),
                "test.toml:12: process \"mapnavi\": host = \"gpu\", but the launch declares no \
                 hosts",
            ),
            (
                format!("{BASE}\n[[process]]\nname = \"b\"\nrole = \"bridge\"\n"),
                "process \"b\": a bridge carries a run between hosts",
            ),
        ];
        for (source, expected) in cases {
            let origin = if source.contains("[network]") {
                "hosts.toml"
            } else {
                "test.toml"
            };
            let message = Launch::parse_named(&source, origin)
                .unwrap_err()
                .to_string();
            assert!(
                message.starts_with(expected)
                    || (!expected.contains(".toml:") && message.contains(expected)),
                "expected {expected:?} in {message:?}"
            );
        }
        // One bridge per host may be given, to pin it.
        let pinned = format!(
            "{hosts}\n[[process]]\nname = \"link\"\nrole = \"bridge\"\nhost = \"gpu\"\ncpus = [0]\n"
        );
        let launch = Launch::parse_named(&pinned, "hosts.toml").unwrap();
        let gpu = launch.processes_on(Some("gpu"));
        assert_eq!(gpu.iter().filter(|p| p.role == Role::Bridge).count(), 1);
        assert!(gpu.iter().any(|p| p.name == "link"));
    }
}
