//! Failover against restart, through the real supervisor: supervised real-time runs of the
//! scenario with `--chaos` kills of Avoid, Compass and MapNavi, every CPU loaded by the hog, once
//! with a hot standby for each module (`standby = true`: the supervisor promotes the standby;
//! `failover_ms` is the primary's kill to the standby's first frame, by that frame's own
//! publication stamp) and once with the built-in launch (the supervisor restarts the module:
//! `restart_ms` is the kill to the first command composed after its successor's first frame).
//! The same kills, the same load, in the same bench run.
//!
//! A kill that finds the fresh standby not yet ready restarts the primary instead (it replays
//! the input log): it counts as a restart of the standby run, and is reported as such.

use super::hog::CpuHog;
use anyhow::Context as _;
use launch::launch::Launch;
use launch::node::Mode;
use launch::supervisor::{Chaos, SuperviseOptions, SupervisedRun, supervise};
use mission::engine::RunMethod;

/// Ticks between two kills of the same module (the three modules each on their own interval,
/// so that kills fall at different points of the tick): 0.6-0.7 s, time enough for a fresh
/// standby to start and catch up.
pub const KILL_EVERY_TICKS: [(&str, u64); 3] = [("avoid", 12), ("compass", 13), ("mapnavi", 14)];

/// What the failover section measured.
#[derive(Clone, Debug, PartialEq)]
pub struct FailoverRun {
    /// Kill → standby's first frame, ms, each takeover.
    pub failover_ms: Vec<f64>,
    /// The standby runs' restarts (kills that found no ready standby).
    pub standby_run_restarts: u32,
    /// Kill → first command after the successor's first frame, ms, each restart of the runs
    /// without standbys.
    pub restart_ms: Vec<f64>,
    /// Steal the VM reported meanwhile, in ms over all CPUs.
    pub steal_ms: Option<f64>,
}

/// Runs supervised real-time runs of `scenario_spec` (cut at the ticks `kills` need) with and
/// without standbys until each has at least `kills` samples (at most a few runs), every CPU
/// loaded.
pub fn measure(scenario_spec: &str, kills: usize) -> anyhow::Result<FailoverRun> {
    let mut scenario = map::scenario::load(scenario_spec)?;
    // About 3 kills per 13 ticks, and a lead of a few seconds.
    scenario.max_steps = scenario.max_steps.min(kills as u64 * 13 / 3 + 60);
    let builtin = Launch::builtin();
    let mut standby = builtin.clone();
    for p in &mut standby.process {
        p.standby = KILL_EVERY_TICKS.iter().any(|(name, _)| *name == p.name);
    }
    let chaos: Vec<Chaos> = KILL_EVERY_TICKS
        .iter()
        .map(|(name, every)| Chaos {
            name: (*name).to_owned(),
            every_ticks: *every,
        })
        .collect();
    let options = SuperviseOptions {
        scenario_spec: scenario_spec.to_owned(),
        method: RunMethod::Pf,
        seed: 1,
        mode: Mode::Realtime,
        progress: false,
        chaos,
        record: None,
        foxglove: None,
        ros2: false,
        lockstep_spin_us: launch::supervisor::DEFAULT_LOCKSTEP_SPIN_US,
        host: None,
    };
    let cpus = ipc::allowed_cpus().unwrap_or_else(|_| vec![0]);
    let hog = CpuHog::start(&cpus).context("starting the CPU hog")?;
    let window = super::steal::StealWindow::open();
    let run = |launch: &Launch| -> anyhow::Result<SupervisedRun> {
        supervise(&scenario, launch, &options).context("a supervised real-time run with kills")
    };
    let mut measured = FailoverRun {
        failover_ms: Vec::new(),
        standby_run_restarts: 0,
        restart_ms: Vec::new(),
        steal_ms: None,
    };
    let result = (|| -> anyhow::Result<()> {
        for _ in 0..4 {
            if measured.failover_ms.len() >= kills && measured.restart_ms.len() >= kills {
                break;
            }
            if measured.failover_ms.len() < kills {
                let done = run(&standby)?;
                measured.failover_ms.extend(&done.failover_ms.all);
                measured.standby_run_restarts += done.restarts;
            }
            if measured.restart_ms.len() < kills {
                let done = run(&builtin)?;
                measured.restart_ms.extend(&done.restart_ms.all);
            }
        }
        Ok(())
    })();
    hog.stop();
    result?;
    measured.failover_ms.truncate(kills);
    measured.restart_ms.truncate(kills);
    measured.steal_ms = window.steal_ms();
    Ok(measured)
}
