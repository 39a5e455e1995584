//! Allocations counted inside the running processes: supervised runs of the full process set
//! (driver, three modules, composer, recorder: the built-in launch with `--record`), each
//! process counting its own allocations with the `pfnav` binary's global allocator
//! (`ipc::CountingAllocator`) from the end of its first tick and reporting them in its status
//! frames (`loop_ticks`, `loop_allocations`), which the supervisor sums over generations. The
//! bench reads them from the supervisor's process reports: nothing is estimated or assumed.

use anyhow::Context as _;
use launch::launch::Launch;
use launch::node::Mode;
use launch::supervisor::{SuperviseOptions, supervise};
use mission::engine::RunMethod;

/// The runs of the section: a lockstep run of the default scenario, and a real-time run of the
/// short one (251 ticks, 13 s), so that both kinds of loop are counted.
pub const RUNS: [(Mode, &str); 2] = [(Mode::Lockstep, super::SCENARIO), (Mode::Realtime, "small")];

/// One process's count.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ProcessAllocations {
    /// Its launch name.
    pub name: String,
    /// Its role.
    pub role: String,
    /// Ticks it reported.
    pub ticks: u64,
    /// Ticks counted (every tick after each generation's first).
    pub loop_ticks: u64,
    /// Allocations over those ticks; `None` when the process did not count.
    pub loop_allocations: Option<u64>,
}

impl ProcessAllocations {
    /// Allocations per counted tick.
    pub fn per_tick(&self) -> Option<f64> {
        let allocations = self.loop_allocations?;
        (self.loop_ticks > 0).then(|| allocations as f64 / self.loop_ticks as f64)
    }
}

/// One supervised run's counts.
#[derive(Clone, Debug, PartialEq)]
pub struct AllocationRun {
    /// `lockstep` or `realtime`.
    pub mode: &'static str,
    /// The scenario.
    pub scenario: String,
    /// Every process of the run, in launch order.
    pub processes: Vec<ProcessAllocations>,
}

/// Runs [`RUNS`], recorded, and returns each run's counts. Needs the running binary to be `pfnav`
/// (the supervisor starts `current_exe node ...`).
pub fn measure() -> anyhow::Result<Vec<AllocationRun>> {
    let launch = Launch::builtin();
    let dir = std::env::temp_dir().join(format!("pfnav-bench-alloc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut runs = Vec::new();
    let result = RUNS.iter().try_for_each(|&(mode, spec)| {
        let scenario = map::scenario::load(spec)?;
        let options = SuperviseOptions {
            scenario_spec: spec.to_owned(),
            method: RunMethod::Pf,
            seed: 1,
            mode,
            progress: false,
            chaos: Vec::new(),
            record: Some(dir.join(format!("{spec}-{mode:?}.pfrec"))),
            foxglove: None,
            ros2: false,
            lockstep_spin_us: launch::supervisor::DEFAULT_LOCKSTEP_SPIN_US,
            host: None,
        };
        let run = supervise(&scenario, &launch, &options)
            .with_context(|| format!("supervised {mode:?} run of {spec}"))?;
        runs.push(AllocationRun {
            mode: run.mode,
            scenario: spec.to_owned(),
            processes: run
                .processes
                .iter()
                .map(|p| ProcessAllocations {
                    name: p.name.clone(),
                    role: p.role.clone(),
                    ticks: p.ticks,
                    loop_ticks: p.loop_ticks,
                    loop_allocations: p.loop_allocations,
                })
                .collect(),
        });
        anyhow::Ok(())
    });
    let _ = std::fs::remove_dir_all(&dir);
    result.map(|()| runs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn per_tick_divides_by_the_counted_ticks_and_is_unknown_without_a_count() {
        let mut process = ProcessAllocations {
            name: "recorder".to_owned(),
            role: "recorder".to_owned(),
            ticks: 101,
            loop_ticks: 100,
            loop_allocations: Some(250),
        };
        assert_eq!(process.per_tick(), Some(2.5));
        process.loop_ticks = 0;
        assert_eq!(process.per_tick(), None);
        process.loop_ticks = 100;
        process.loop_allocations = None;
        assert_eq!(process.per_tick(), None);
    }
}
