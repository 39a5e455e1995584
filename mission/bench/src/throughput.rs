//! In-process throughput: how many lockstep steps per second the in-process engine runs on one
//! scenario (the ceiling the multi-process lockstep run is compared against).

use map::scenario::Scenario;
use mission::engine::{RunMethod, RunOptions};
use std::time::Instant;

/// Steps and wall time of a few in-process runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InProcessThroughput {
    /// Runs done.
    pub runs: u32,
    /// Steps over all runs.
    pub steps: u64,
    /// Wall time over all runs, in s.
    pub seconds: f64,
}

impl InProcessThroughput {
    /// Steps per second over all runs; 0 when no time passed.
    pub fn steps_per_s(&self) -> f64 {
        if self.seconds > 0.0 {
            self.steps as f64 / self.seconds
        } else {
            0.0
        }
    }
}

/// Runs `scenario` in process `runs` times with the PF method (seeds 1..=runs, no trajectory
/// kept) and times the runs together.
pub fn in_process(scenario: &Scenario, runs: u32) -> anyhow::Result<InProcessThroughput> {
    let mut steps = 0;
    let started = Instant::now();
    for seed in 1..=u64::from(runs) {
        let options = RunOptions {
            method: RunMethod::Pf,
            seed,
            keep_trajectory: false,
        };
        let (summary, _) = mission::engine::run(scenario, options)?;
        steps += summary.steps;
    }
    Ok(InProcessThroughput {
        runs,
        steps,
        seconds: started.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_per_second_divides_steps_by_time() {
        let figures = InProcessThroughput {
            runs: 2,
            steps: 3_000,
            seconds: 1.5,
        };
        assert_eq!(figures.steps_per_s(), 2_000.0);
        assert_eq!(
            InProcessThroughput {
                seconds: 0.0,
                ..figures
            }
            .steps_per_s(),
            0.0
        );
    }

    #[test]
    fn the_corridor_scenario_runs_in_process_and_counts_its_steps() {
        let scenario = map::scenario::load("corridor").unwrap();
        let figures = in_process(&scenario, 1).unwrap();
        assert_eq!(figures.runs, 1);
        assert!(figures.steps > 0);
        assert!(figures.steps_per_s() > 0.0);
    }
}
