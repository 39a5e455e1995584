//! Lockstep throughput through the full process set: supervised lockstep runs
//! ([`launch::supervisor::supervise`], the built-in launch) of the default scenario, ticks per
//! second of wall time.
//!
//! A run's wall time includes starting the six processes and stopping them (about 0.1-0.2 s),
//! which a run of a few thousand ticks does not amortise. So short runs of a second scenario are
//! interleaved with the long ones and `wall_s = start-up + steps / rate` is fitted over all of them
//! by least squares ([`fit_wall`]): the slope is the start-up-free rate, the intercept the fixed
//! cost of a run.

use anyhow::Context as _;
use launch::launch::Launch;
use launch::node::Mode;
use launch::supervisor::{SuperviseOptions, supervise};
use mission::engine::RunMethod;

/// The short scenario whose runs separate the fixed cost from the per-tick one.
pub const SHORT_SCENARIO: &str = "small";

/// One supervised run.
#[derive(Clone, Debug, PartialEq)]
pub struct LockstepRun {
    /// The scenario.
    pub scenario: String,
    /// Ticks run.
    pub steps: u64,
    /// Wall time of the whole supervised run (start, ticks, stop), in s.
    pub wall_s: f64,
    /// Whether the robot reached the goal (a run that did not is still a valid timing).
    pub reached_goal: bool,
}

/// The least-squares line `wall_s = startup_s + steps / ticks_per_s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallFit {
    /// Fixed cost of a run (start and stop of the process set), in s.
    pub startup_s: f64,
    /// Ticks per second once running.
    pub ticks_per_s: f64,
}

/// Fits `wall = a + b · steps` to `(steps, wall_s)` points by least squares; `None` with fewer
/// than two distinct step counts or a slope that is not positive (no rate to speak of).
pub fn fit_wall(points: &[(u64, f64)]) -> Option<WallFit> {
    let n = points.len() as f64;
    if points.len() < 2 {
        return None;
    }
    let mean_x = points.iter().map(|p| p.0 as f64).sum::<f64>() / n;
    let mean_y = points.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = points.iter().map(|p| (p.0 as f64 - mean_x).powi(2)).sum();
    let sxy: f64 = points
        .iter()
        .map(|p| (p.0 as f64 - mean_x) * (p.1 - mean_y))
        .sum();
    if sxx == 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    if slope <= 0.0 {
        return None;
    }
    Some(WallFit {
        startup_s: mean_y - slope * mean_x,
        ticks_per_s: 1.0 / slope,
    })
}

/// What the lockstep section measured.
#[derive(Clone, Debug, PartialEq)]
pub struct LockstepThroughput {
    /// The main scenario.
    pub scenario: String,
    /// Every run, in order.
    pub runs: Vec<LockstepRun>,
    /// Steal the VM reported meanwhile, in ms over all CPUs.
    pub steal_ms: Option<f64>,
}

impl LockstepThroughput {
    /// Steps over wall time of the main scenario's runs, start-up included.
    pub fn ticks_per_s(&self) -> Option<f64> {
        let (steps, wall) = self
            .runs
            .iter()
            .filter(|r| r.scenario == self.scenario)
            .fold((0, 0.0), |(s, w), r| (s + r.steps, w + r.wall_s));
        (wall > 0.0).then(|| steps as f64 / wall)
    }

    /// The fit over every run ([`fit_wall`]).
    pub fn fit(&self) -> Option<WallFit> {
        let points: Vec<(u64, f64)> = self.runs.iter().map(|r| (r.steps, r.wall_s)).collect();
        fit_wall(&points)
    }

    /// Runs of the main scenario.
    pub fn main_runs(&self) -> usize {
        self.runs
            .iter()
            .filter(|r| r.scenario == self.scenario)
            .count()
    }
}

/// Runs `runs` supervised lockstep runs of `scenario_spec` and as many of [`SHORT_SCENARIO`],
/// interleaved (seeds 1..=runs). Needs the running binary to be `pfnav` (the supervisor starts
/// `current_exe node ...`).
pub fn measure(scenario_spec: &str, runs: u32) -> anyhow::Result<LockstepThroughput> {
    let launch = Launch::builtin();
    let window = super::steal::StealWindow::open();
    let mut measured = Vec::new();
    for seed in 1..=u64::from(runs) {
        for spec in [scenario_spec, SHORT_SCENARIO] {
            let scenario = map::scenario::load(spec)?;
            let options = SuperviseOptions {
                scenario_spec: spec.to_owned(),
                method: RunMethod::Pf,
                seed,
                mode: Mode::Lockstep,
                progress: false,
                chaos: Vec::new(),
                record: None,
                foxglove: None,
            };
            let run = supervise(&scenario, &launch, &options)
                .with_context(|| format!("supervised lockstep run of {spec}, seed {seed}"))?;
            measured.push(LockstepRun {
                scenario: spec.to_owned(),
                steps: run.summary.steps,
                wall_s: run.wall_s,
                reached_goal: run.summary.reached_goal,
            });
        }
    }
    Ok(LockstepThroughput {
        scenario: scenario_spec.to_owned(),
        runs: measured,
        steal_ms: window.steal_ms(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fixed_start_up_and_a_constant_rate_are_recovered_exactly() {
        // 0.15 s of start-up, 6,000 ticks/s.
        let wall = |steps: u64| 0.15 + steps as f64 / 6_000.0;
        let points = [(2_600, wall(2_600)), (250, wall(250)), (2_700, wall(2_700))];
        let fit = fit_wall(&points).unwrap();
        assert!((fit.startup_s - 0.15).abs() < 1e-9, "{fit:?}");
        assert!((fit.ticks_per_s - 6_000.0).abs() < 1e-6, "{fit:?}");
    }

    #[test]
    fn no_fit_without_two_step_counts_or_with_time_going_down() {
        assert_eq!(fit_wall(&[]), None);
        assert_eq!(fit_wall(&[(100, 1.0)]), None);
        assert_eq!(fit_wall(&[(100, 1.0), (100, 1.2)]), None);
        assert_eq!(fit_wall(&[(100, 1.0), (200, 0.5)]), None);
    }

    #[test]
    fn the_plain_rate_counts_only_the_main_scenario_start_up_included() {
        let run = |scenario: &str, steps, wall_s| LockstepRun {
            scenario: scenario.to_owned(),
            steps,
            wall_s,
            reached_goal: true,
        };
        let figures = LockstepThroughput {
            scenario: "corridor".to_owned(),
            runs: vec![
                run("corridor", 3_000, 0.6),
                run("small", 250, 0.15),
                run("corridor", 3_000, 0.4),
            ],
            steal_ms: None,
        };
        assert_eq!(figures.ticks_per_s(), Some(6_000.0));
        assert_eq!(figures.main_runs(), 2);
        assert!(figures.fit().is_some());
    }
}
