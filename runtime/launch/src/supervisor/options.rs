//! The options of a supervised run: [`SuperviseOptions`], and the faults `--chaos` injects
//! ([`Chaos`]).

use crate::node::Mode;
use mission::engine::RunMethod;

/// Options of a supervised run.
#[derive(Clone, Debug)]
pub struct SuperviseOptions {
    /// The scenario spec as given (every process loads it).
    pub scenario_spec: String,
    /// Method.
    pub method: RunMethod,
    /// Seed.
    pub seed: u64,
    /// Timing.
    pub mode: Mode,
    /// Show progress on stderr.
    pub progress: bool,
    /// Faults to inject.
    pub chaos: Vec<Chaos>,
    /// Record every tick to this file: a recorder process of the launch writes it.
    pub record: Option<std::path::PathBuf>,
    /// Serve the run over Foxglove's WebSocket protocol on this HOST:PORT: a bridge process
    /// of the launch does.
    pub foxglove: Option<String>,
    /// Publish the run on ROS 2 topics over DDS (in the domain of `ROS_DOMAIN_ID`): a ROS 2
    /// bridge process of the launch does.
    pub ros2: bool,
    /// Lockstep: how long each process re-checks its input before blocking, µs
    /// (`pfnav node --spin-us`; 0 blocks at once; [`DEFAULT_LOCKSTEP_SPIN_US`] by default).
    pub lockstep_spin_us: u64,
    /// A launch over hosts: the host this supervisor runs the part of (`pfnav run --host`).
    pub host: Option<String>,
}

/// Lockstep: the default spin before blocking of every process's wait, µs (`ipc::Spin`; see
/// BENCHMARKS.md, throughput).
pub const DEFAULT_LOCKSTEP_SPIN_US: u64 = 200;

/// A fault to inject: `kill:NAME:EVERY_TICKS` kills process NAME with SIGKILL every EVERY_TICKS
/// ticks of the run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Chaos {
    /// The launch name of the process to kill.
    pub name: String,
    /// Ticks between kills.
    pub every_ticks: u64,
}

impl std::str::FromStr for Chaos {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let parts: Vec<&str> = s.split(':').collect();
        match parts[..] {
            ["kill", name, every] if !name.is_empty() => {
                let every_ticks = every
                    .parse::<u64>()
                    .ok()
                    .filter(|&n| n > 0)
                    .ok_or_else(|| format!("{s:?}: {every:?} is not a positive tick count"))?;
                Ok(Self {
                    name: name.to_owned(),
                    every_ticks,
                })
            }
            _ => Err(format!(
                "{s:?}: expected kill:PROCESS:EVERY_TICKS, e.g. kill:avoid:100"
            )),
        }
    }
}
