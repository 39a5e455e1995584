//! The experiment runner: every method on the same seeded trials of one scenario, run in process
//! on all cores, and the worst run of each method re-run with its trajectory for pictures (the
//! paper's Figs. 12-14).
//!
//! Trial i uses the seed `base_seed + i` for every method, so the methods meet the same noise
//! (sensors, compass, start pose, wheel slip) and differ only in how they decide.
//!
//! Pure apart from threads: no clock, no I/O. Jobs are handed out through an atomic counter to
//! `workers` scoped threads, and the results are put back in (method, trial) order, so the output
//! does not depend on the number of workers or on scheduling (each run is deterministic in its
//! scenario, method and seed).

use std::borrow::Cow;
use std::num::NonZeroUsize;
use std::sync::atomic::{AtomicUsize, Ordering};

use driver_sim::Pose;

use super::noise::{NoiseError, NoiseLevel};
use super::stats::{TrialResult, counted_steps};
use map::scenario::Scenario;
use mission::engine::{Engine, EngineError, RunMethod, RunOptions, RunSummary};
use mission::registry::Registry;

/// Why an experiment could not run.
#[derive(Debug, thiserror::Error)]
pub enum RunnerError {
    /// No method was given.
    #[error("no methods to run")]
    NoMethods,
    /// A method was given twice.
    #[error("method {method} is listed twice")]
    DuplicateMethod {
        /// The repeated method.
        method: RunMethod,
    },
    /// Zero trials were asked for.
    #[error("the number of trials must be at least 1")]
    NoTrials,
    /// The last trial's seed would not fit in a u64.
    #[error("seeds {base_seed} + 0..{trials} overflow a 64-bit seed")]
    SeedOverflow {
        /// The first trial's seed.
        base_seed: u64,
        /// The number of trials.
        trials: u32,
    },
    /// The engine refused the scenario.
    #[error("cannot run method {method}: {error}")]
    Engine {
        /// The method being started.
        method: RunMethod,
        /// Why it could not start.
        error: EngineError,
    },
    /// A noise level could not be laid over the scenario.
    #[error("cannot lay the noise over the scenario for seed {seed}: {error}")]
    Noise {
        /// The trial's seed.
        seed: u64,
        /// Why.
        error: NoiseError,
    },
    /// Re-running a trial gave a different result: the engine is not deterministic.
    #[error(
        "re-running {method} trial {trial} (seed {seed}) took {rerun_steps} steps, not \
         {recorded_steps}: the run is not deterministic"
    )]
    NotReproducible {
        /// The method.
        method: RunMethod,
        /// The trial index.
        trial: u32,
        /// Its seed.
        seed: u64,
        /// Steps the experiment recorded.
        recorded_steps: u64,
        /// Steps of the re-run.
        rerun_steps: u64,
    },
}

/// The seed of trial `trial` of an experiment whose first trial uses `base_seed`: the same for
/// every method. Wraps at 2^64 (the runner refuses experiments that would).
pub fn trial_seed(base_seed: u64, trial: u32) -> u64 {
    base_seed.wrapping_add(u64::from(trial))
}

/// The worker count for `jobs` jobs on this machine: the available parallelism, at most `jobs`,
/// at least 1.
pub fn default_workers(available: Option<NonZeroUsize>, jobs: usize) -> usize {
    available.map_or(1, NonZeroUsize::get).min(jobs).max(1)
}

/// Runs `trials` trials of every method in `methods` on `scenario`, its modules built by
/// `registry` (the program's: the built-in modules and its own), trial i with the seed
/// `base_seed + i`, on `workers` threads (clamped to 1..=jobs). With a `noise` level, each trial
/// runs on the scenario with that level laid over it ([`NoiseLevel::apply`] with the trial's
/// seed, so every method of a trial meets the same map rotation); without, on the scenario as
/// loaded.
///
/// `progress(done, total)` is called from the worker threads after each run, `done` counting
/// finished runs of `total = methods.len() × trials`, in no particular order of runs but with
/// every value 1..=total exactly once.
///
/// The results come in method order, then trial order, whatever the workers. A trial that does
/// not reach the goal within `scenario.max_steps` is kept, with `reached_goal` false and the
/// limit as its steps.
#[allow(clippy::too_many_arguments)]
pub fn run_trials(
    registry: &Registry,
    scenario: &Scenario,
    noise: Option<&NoiseLevel>,
    methods: &[RunMethod],
    trials: u32,
    base_seed: u64,
    workers: usize,
    progress: impl Fn(usize, usize) + Sync,
) -> Result<Vec<TrialResult>, RunnerError> {
    check_plan(methods, trials, base_seed)?;
    check_start(registry, scenario, noise, methods, base_seed)?;
    let per_method = trials as usize;
    let total = methods.len() * per_method;
    run_jobs(
        total,
        workers,
        |index| {
            let method = methods[index / per_method];
            let trial = (index % per_method) as u32;
            run_one(registry, scenario, noise, method, trial, base_seed)
        },
        progress,
    )
}

/// The trials of one level of a noise sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepLevel {
    /// The fraction of the full level.
    pub fraction: f64,
    /// The noise the trials ran at: the full level scaled by `fraction`.
    pub noise: NoiseLevel,
    /// Its trials, in method order, then trial order.
    pub results: Vec<TrialResult>,
}

/// Runs the trials of [`run_trials`] at each of `fractions` of the noise level `full` (every
/// standard deviation and the map rotation scaled: [`NoiseLevel::scaled`]): the same seeds at
/// every level, so trial i meets the same draws, only smaller. All levels' runs share one pool
/// of `workers` threads; `progress` counts runs of `fractions.len() × methods.len() × trials`.
/// The levels come in the order of `fractions`.
#[allow(clippy::too_many_arguments)]
pub fn run_sweep(
    registry: &Registry,
    scenario: &Scenario,
    full: &NoiseLevel,
    fractions: &[f64],
    methods: &[RunMethod],
    trials: u32,
    base_seed: u64,
    workers: usize,
    progress: impl Fn(usize, usize) + Sync,
) -> Result<Vec<SweepLevel>, RunnerError> {
    check_plan(methods, trials, base_seed)?;
    let levels: Vec<NoiseLevel> = fractions.iter().map(|&f| full.scaled(f)).collect();
    for level in &levels {
        check_start(registry, scenario, Some(level), methods, base_seed)?;
    }
    let per_method = trials as usize;
    let per_level = methods.len() * per_method;
    let results = run_jobs(
        levels.len() * per_level,
        workers,
        |index| {
            let level = &levels[index / per_level];
            let index = index % per_level;
            let method = methods[index / per_method];
            let trial = (index % per_method) as u32;
            run_one(registry, scenario, Some(level), method, trial, base_seed)
        },
        progress,
    )?;
    let mut results = results.into_iter();
    Ok(fractions
        .iter()
        .zip(levels)
        .map(|(&fraction, noise)| SweepLevel {
            fraction,
            noise,
            results: results.by_ref().take(per_level).collect(),
        })
        .collect())
}

/// Starts every method once before the threads, on the first trial's scenario: a scenario (or
/// noise) the engine refuses is refused for every seed, so this reports it once, for the first
/// method, without running anything.
fn check_start(
    registry: &Registry,
    scenario: &Scenario,
    noise: Option<&NoiseLevel>,
    methods: &[RunMethod],
    base_seed: u64,
) -> Result<(), RunnerError> {
    let scenario = trial_scenario(scenario, noise, base_seed)?;
    for &method in methods {
        Engine::with_registry(&scenario, options(method, base_seed, false), registry)
            .map_err(|error| RunnerError::Engine { method, error })?;
    }
    Ok(())
}

/// The scenario trial `seed` runs on: `scenario` itself, or with `noise` laid over it.
fn trial_scenario<'a>(
    scenario: &'a Scenario,
    noise: Option<&NoiseLevel>,
    seed: u64,
) -> Result<Cow<'a, Scenario>, RunnerError> {
    match noise {
        None => Ok(Cow::Borrowed(scenario)),
        Some(level) => level
            .apply(scenario, seed)
            .map(Cow::Owned)
            .map_err(|error| RunnerError::Noise { seed, error }),
    }
}

/// One run of the experiment: `method` on trial `trial`.
fn run_one(
    registry: &Registry,
    scenario: &Scenario,
    noise: Option<&NoiseLevel>,
    method: RunMethod,
    trial: u32,
    base_seed: u64,
) -> Result<TrialResult, RunnerError> {
    let seed = trial_seed(base_seed, trial);
    let scenario = trial_scenario(scenario, noise, seed)?;
    let (summary, _) = Engine::with_registry(&scenario, options(method, seed, false), registry)
        .map_err(|error| RunnerError::Engine { method, error })?
        .run_to_end();
    Ok(trial_result(&summary, trial))
}

/// Runs `job(0..total)` on `workers` scoped threads (clamped to 1..=total), handing indices out
/// through an atomic counter, and returns the results in index order; the first error in that
/// order, if any. `progress(done, total)` after each job.
fn run_jobs<T: Send>(
    total: usize,
    workers: usize,
    job: impl Fn(usize) -> Result<T, RunnerError> + Sync,
    progress: impl Fn(usize, usize) + Sync,
) -> Result<Vec<T>, RunnerError> {
    let workers = workers.clamp(1, total.max(1));
    let next_job = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let mut slots: Vec<Option<Result<T, RunnerError>>> = (0..total).map(|_| None).collect();
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..workers)
            .map(|_| {
                scope.spawn(|| {
                    let mut finished = Vec::new();
                    loop {
                        let index = next_job.fetch_add(1, Ordering::Relaxed);
                        if index >= total {
                            break;
                        }
                        finished.push((index, job(index)));
                        progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
                    }
                    finished
                })
            })
            .collect();
        for handle in handles {
            let finished = match handle.join() {
                Ok(finished) => finished,
                Err(panic) => std::panic::resume_unwind(panic),
            };
            for (index, result) in finished {
                slots[index] = Some(result);
            }
        }
    });
    // Every index below `total` was taken by exactly one worker, so every slot is filled.
    slots
        .into_iter()
        .map(|slot| slot.expect("every job ran"))
        .collect()
}

/// The worst run of one method (the most counted steps; the first such trial on a tie), re-run
/// with its trajectory.
#[derive(Clone, Debug, PartialEq)]
pub struct WorstRun {
    /// The method.
    pub method: RunMethod,
    /// The trial as the experiment recorded it.
    pub trial: TrialResult,
    /// The re-run's summary (the same run: the engine is deterministic).
    pub summary: RunSummary,
    /// The robot's pose at every step of the re-run.
    pub trajectory: Vec<Pose>,
}

/// The worst run of each method among `results` (as [`run_trials`] returned them), re-run on
/// `scenario` (with the same `noise` and `registry`) with its trajectory kept. Methods without results are
/// skipped. Fails if a re-run does not take the recorded number of steps.
pub fn worst_runs(
    registry: &Registry,
    scenario: &Scenario,
    noise: Option<&NoiseLevel>,
    methods: &[RunMethod],
    results: &[TrialResult],
) -> Result<Vec<WorstRun>, RunnerError> {
    let step_limit = scenario.max_steps;
    let mut worst = Vec::new();
    for &method in methods {
        let Some(trial) = worst_trial(results, method.name(), step_limit) else {
            continue;
        };
        let trial_scenario = trial_scenario(scenario, noise, trial.seed)?;
        let (summary, trajectory) =
            Engine::with_registry(&trial_scenario, options(method, trial.seed, true), registry)
                .map_err(|error| RunnerError::Engine { method, error })?
                .run_to_end();
        if summary.steps != trial.steps || summary.reached_goal != trial.reached_goal {
            return Err(RunnerError::NotReproducible {
                method,
                trial: trial.trial,
                seed: trial.seed,
                recorded_steps: trial.steps,
                rerun_steps: summary.steps,
            });
        }
        worst.push(WorstRun {
            method,
            trial: trial.clone(),
            summary,
            trajectory,
        });
    }
    Ok(worst)
}

/// The trial of `method` with the most counted steps; on a tie the one with the lowest index.
pub(crate) fn worst_trial<'a>(
    results: &'a [TrialResult],
    method: &str,
    step_limit: u64,
) -> Option<&'a TrialResult> {
    results
        .iter()
        .filter(|t| t.method == method)
        .max_by(|a, b| {
            counted_steps(a, step_limit)
                .cmp(&counted_steps(b, step_limit))
                .then(b.trial.cmp(&a.trial))
        })
}

fn check_plan(methods: &[RunMethod], trials: u32, base_seed: u64) -> Result<(), RunnerError> {
    if methods.is_empty() {
        return Err(RunnerError::NoMethods);
    }
    for (position, &method) in methods.iter().enumerate() {
        if methods[..position].contains(&method) {
            return Err(RunnerError::DuplicateMethod { method });
        }
    }
    if trials == 0 {
        return Err(RunnerError::NoTrials);
    }
    if base_seed.checked_add(u64::from(trials - 1)).is_none() {
        return Err(RunnerError::SeedOverflow { base_seed, trials });
    }
    Ok(())
}

fn options(method: RunMethod, seed: u64, keep_trajectory: bool) -> RunOptions {
    RunOptions {
        method,
        seed,
        keep_trajectory,
    }
}

/// The statistics' record of one run.
fn trial_result(summary: &RunSummary, trial: u32) -> TrialResult {
    TrialResult {
        method: summary.method.to_owned(),
        trial,
        seed: summary.seed,
        reached_goal: summary.reached_goal,
        steps: summary.steps,
        collisions: summary.collisions,
        wrong_corridor_entries: summary.wrong_corridor_entries,
        path_length_cm: summary.path_length_cm,
        min_clearance_cm: summary.min_clearance_cm,
        longest_stall_ticks: summary.longest_stall_ticks,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::noise::{NoiseSpec, SWEEP_FRACTIONS};
    use map::scenario;
    use mission::engine;
    use std::sync::Mutex;

    fn builtin() -> Registry {
        Registry::builtin()
    }

    /// The short built-in scenario, so a test runs in well under a second.
    fn small() -> Scenario {
        scenario::load("small").unwrap()
    }

    const METHODS: [RunMethod; 3] = [RunMethod::Pf, RunMethod::Pmf, RunMethod::Sa];

    #[test]
    fn one_and_two_workers_give_identical_results_in_method_then_trial_order() {
        let scenario = small();
        let one = run_trials(&builtin(), &scenario, None, &METHODS, 3, 40, 1, |_, _| {}).unwrap();
        let two = run_trials(&builtin(), &scenario, None, &METHODS, 3, 40, 2, |_, _| {}).unwrap();
        assert_eq!(one, two);
        let order: Vec<(&str, u32)> = one.iter().map(|t| (t.method.as_str(), t.trial)).collect();
        assert_eq!(
            order,
            [
                ("pf", 0),
                ("pf", 1),
                ("pf", 2),
                ("pmf", 0),
                ("pmf", 1),
                ("pmf", 2),
                ("sa", 0),
                ("sa", 1),
                ("sa", 2),
            ]
        );
    }

    #[test]
    fn trial_i_uses_seed_base_plus_i_for_every_method() {
        let results =
            run_trials(&builtin(), &small(), None, &METHODS, 4, 100, 2, |_, _| {}).unwrap();
        for trial in &results {
            assert_eq!(trial.seed, 100 + u64::from(trial.trial), "{trial:?}");
        }
        assert_eq!(results.len(), METHODS.len() * 4);
    }

    #[test]
    fn each_result_is_the_engines_own_run_of_that_method_and_seed() {
        let scenario = small();
        let results =
            run_trials(&builtin(), &scenario, None, &METHODS, 2, 7, 2, |_, _| {}).unwrap();
        for trial in &results {
            let method: RunMethod = trial.method.parse().unwrap();
            let (summary, _) = engine::run(&scenario, options(method, trial.seed, false)).unwrap();
            assert_eq!(*trial, trial_result(&summary, trial.trial));
        }
    }

    #[test]
    fn trials_run_with_the_scenarios_parameters() {
        let source = format!(
            "{}\n[modules.avoid]\nreaction_cm = 40\n[composer]\nk_v = 0.6\n",
            scenario::find_builtin("small").unwrap().source
        );
        let tuned = scenario::parse(&source, "tuned.toml").unwrap();
        let plain = run_trials(
            &builtin(),
            &small(),
            None,
            &[RunMethod::Pf],
            2,
            1,
            1,
            |_, _| {},
        )
        .unwrap();
        let trials = run_trials(
            &builtin(),
            &tuned,
            None,
            &[RunMethod::Pf],
            2,
            1,
            1,
            |_, _| {},
        )
        .unwrap();
        for (plain, tuned_trial) in plain.iter().zip(&trials) {
            // Another trajectory: its length differs (its steps may not, on so short a route).
            assert_ne!(plain.path_length_cm, tuned_trial.path_length_cm);
            let (engine, _) =
                engine::run(&tuned, options(RunMethod::Pf, tuned_trial.seed, false)).unwrap();
            assert_eq!(tuned_trial.steps, engine.steps);
        }
    }

    #[test]
    fn different_seeds_give_different_runs() {
        let results = run_trials(
            &builtin(),
            &small(),
            None,
            &[RunMethod::Pf],
            3,
            1,
            1,
            |_, _| {},
        )
        .unwrap();
        let lengths: Vec<f64> = results.iter().map(|t| t.path_length_cm).collect();
        assert!(
            lengths.windows(2).any(|w| w[0] != w[1]),
            "three seeds drove the same path: {lengths:?}"
        );
    }

    #[test]
    fn progress_reports_every_count_once_and_ends_at_the_total() {
        let seen = Mutex::new(Vec::new());
        run_trials(
            &builtin(),
            &small(),
            None,
            &METHODS,
            3,
            1,
            2,
            |done, total| {
                seen.lock().unwrap().push((done, total));
            },
        )
        .unwrap();
        let mut seen = seen.into_inner().unwrap();
        seen.sort_unstable();
        let expected: Vec<(usize, usize)> = (1..=9).map(|done| (done, 9)).collect();
        assert_eq!(seen, expected);
    }

    #[test]
    fn more_workers_than_jobs_still_run_each_job_once() {
        let results = run_trials(
            &builtin(),
            &small(),
            None,
            &[RunMethod::Pf],
            2,
            5,
            16,
            |_, _| {},
        )
        .unwrap();
        assert_eq!(results.len(), 2);
        assert_eq!(results[0].seed, 5);
        assert_eq!(results[1].seed, 6);
    }

    #[test]
    fn bad_plans_are_refused_before_anything_runs() {
        let scenario = small();
        let cases: [(&[RunMethod], u32, u64, &str); 4] = [
            (&[], 3, 1, "no methods to run"),
            (
                &[RunMethod::Pf, RunMethod::Sa, RunMethod::Pf],
                3,
                1,
                "method pf is listed twice",
            ),
            (
                &[RunMethod::Pf],
                0,
                1,
                "the number of trials must be at least 1",
            ),
            (
                &[RunMethod::Pf],
                3,
                u64::MAX - 1,
                "seeds 18446744073709551614 + 0..3 overflow a 64-bit seed",
            ),
        ];
        for (methods, trials, base_seed, message) in cases {
            let called = AtomicUsize::new(0);
            let result = run_trials(
                &builtin(),
                &scenario,
                None,
                methods,
                trials,
                base_seed,
                2,
                |_, _| {
                    called.fetch_add(1, Ordering::Relaxed);
                },
            );
            assert_eq!(result.unwrap_err().to_string(), message);
            assert_eq!(called.load(Ordering::Relaxed), 0, "{message}");
        }
    }

    #[test]
    fn a_scenario_the_engine_refuses_is_an_error_naming_the_method() {
        let mut scenario = small();
        scenario.robot.directions = 5;
        let error =
            run_trials(&builtin(), &scenario, None, &METHODS, 2, 1, 2, |_, _| {}).unwrap_err();
        assert!(
            matches!(
                error,
                RunnerError::Engine {
                    method: RunMethod::Pf,
                    ..
                }
            ),
            "{error}"
        );
        assert!(error.to_string().contains("robot.directions"), "{error}");
    }

    #[test]
    fn worst_trial_takes_the_most_counted_steps_and_the_first_on_a_tie() {
        let trial = |index: u32, reached_goal: bool, steps: u64| TrialResult {
            method: "pf".into(),
            trial: index,
            seed: u64::from(index),
            reached_goal,
            steps,
            collisions: 0,
            wrong_corridor_entries: 0,
            path_length_cm: 0.0,
            min_clearance_cm: 0.0,
            longest_stall_ticks: 0,
        };
        let results = [
            trial(0, true, 900),
            trial(1, false, 500),
            trial(2, true, 1000),
            trial(3, false, 800),
        ];
        // Unreached trials count as the limit (1000), tying with trial 2: the first is taken.
        assert_eq!(worst_trial(&results, "pf", 1000).unwrap().trial, 1);
        // Above every reached trial's steps, an unreached one is worst whatever its own steps.
        assert_eq!(worst_trial(&results, "pf", 2000).unwrap().trial, 1);
        let reached = [results[0].clone(), results[2].clone()];
        assert_eq!(worst_trial(&reached, "pf", 2000).unwrap().trial, 2);
        assert!(worst_trial(&results, "sa", 1000).is_none());
    }

    #[test]
    fn worst_runs_re_run_the_worst_trial_with_its_whole_trajectory() {
        let scenario = small();
        let methods = [RunMethod::Pf, RunMethod::Sa];
        let results =
            run_trials(&builtin(), &scenario, None, &methods, 3, 11, 2, |_, _| {}).unwrap();
        let worst = worst_runs(&builtin(), &scenario, None, &methods, &results).unwrap();
        assert_eq!(worst.len(), 2);
        for run in &worst {
            let recorded = worst_trial(&results, run.method.name(), scenario.max_steps).unwrap();
            assert_eq!(&run.trial, recorded);
            assert_eq!(run.summary.seed, recorded.seed);
            assert_eq!(run.trajectory.len() as u64, recorded.steps);
        }
    }

    fn level(text: &str) -> NoiseLevel {
        text.parse::<NoiseSpec>().unwrap().over(&small())
    }

    #[test]
    fn without_noise_every_seed_drives_the_same_run_and_with_it_they_differ() {
        let scenario = small();
        let quiet = run_trials(
            &builtin(),
            &scenario,
            Some(&NoiseLevel::NONE),
            &METHODS,
            3,
            1,
            2,
            |_, _| {},
        )
        .unwrap();
        for method in METHODS {
            let own: Vec<&TrialResult> =
                quiet.iter().filter(|t| t.method == method.name()).collect();
            for trial in &own[1..] {
                assert_eq!(trial.steps, own[0].steps, "{method}");
                assert_eq!(trial.path_length_cm, own[0].path_length_cm, "{method}");
            }
        }
        let psd = run_trials(
            &builtin(),
            &scenario,
            Some(&level("psd=4")),
            &[RunMethod::Pf],
            3,
            1,
            1,
            |_, _| {},
        )
        .unwrap();
        let lengths: Vec<f64> = psd.iter().map(|t| t.path_length_cm).collect();
        assert!(lengths.windows(2).any(|w| w[0] != w[1]), "{lengths:?}");
    }

    #[test]
    fn the_override_changes_the_runs() {
        let scenario = small();
        // Only the key under test is noisy: every other key at 0.
        let run = |text: &str| {
            let key = text.split('=').next().unwrap();
            let mut pairs: Vec<String> = crate::noise::KEYS
                .iter()
                .filter(|&&other| other != key)
                .map(|other| format!("{other}=0"))
                .collect();
            pairs.push(text.to_owned());
            let level = level(&pairs.join(","));
            run_trials(
                &builtin(),
                &scenario,
                Some(&level),
                &[RunMethod::Pf],
                2,
                1,
                1,
                |_, _| {},
            )
            .unwrap()
        };
        let quiet = run("psd=0");
        for text in ["psd=4", "compass=6", "slip=0.12", "start=5", "rotation=12"] {
            let noisy = run(text);
            for (quiet, noisy) in quiet.iter().zip(&noisy) {
                assert_ne!(
                    (quiet.steps, quiet.path_length_cm),
                    (noisy.steps, noisy.path_length_cm),
                    "{text}: trial {}",
                    noisy.trial
                );
            }
        }
        // The plain run is the scenario's own noise, which is not none.
        let plain = run_trials(
            &builtin(),
            &scenario,
            None,
            &[RunMethod::Pf],
            2,
            1,
            1,
            |_, _| {},
        )
        .unwrap();
        let own = run_trials(
            &builtin(),
            &scenario,
            Some(&level("start=3")),
            &[RunMethod::Pf],
            2,
            1,
            1,
            |_, _| {},
        )
        .unwrap();
        assert_eq!(plain, own, "start=3 is the scenario's own start noise");
        assert_ne!(plain, quiet);
    }

    #[test]
    fn a_noisy_trial_is_the_engines_run_of_the_noisy_scenario() {
        let scenario = small();
        let level = level("psd=3,rotation=10");
        let results = run_trials(
            &builtin(),
            &scenario,
            Some(&level),
            &METHODS,
            2,
            3,
            2,
            |_, _| {},
        )
        .unwrap();
        for trial in &results {
            let method: RunMethod = trial.method.parse().unwrap();
            let noisy = level.apply(&scenario, trial.seed).unwrap();
            let (summary, _) = engine::run(&noisy, options(method, trial.seed, false)).unwrap();
            assert_eq!(*trial, trial_result(&summary, trial.trial));
        }
        let worst = worst_runs(&builtin(), &scenario, Some(&level), &METHODS, &results).unwrap();
        assert_eq!(worst.len(), METHODS.len());
    }

    #[test]
    fn a_sweep_runs_every_level_and_its_full_level_is_the_plain_noisy_run() {
        let scenario = small();
        let full = level("psd=4,compass=6,slip=0.12,rotation=12");
        let methods = [RunMethod::Pf, RunMethod::Sa];
        let seen = Mutex::new(Vec::new());
        let levels = run_sweep(
            &builtin(),
            &scenario,
            &full,
            &SWEEP_FRACTIONS,
            &methods,
            2,
            1,
            2,
            |done, total| seen.lock().unwrap().push((done, total)),
        )
        .unwrap();
        let mut seen = seen.into_inner().unwrap();
        seen.sort_unstable();
        let total = SWEEP_FRACTIONS.len() * methods.len() * 2;
        assert_eq!(
            seen,
            (1..=total).map(|done| (done, total)).collect::<Vec<_>>()
        );
        assert_eq!(levels.len(), SWEEP_FRACTIONS.len());
        for (level, &fraction) in levels.iter().zip(&SWEEP_FRACTIONS) {
            assert_eq!(level.fraction, fraction);
            assert_eq!(level.noise, full.scaled(fraction));
            assert_eq!(level.results.len(), methods.len() * 2);
            let alone = run_trials(
                &builtin(),
                &scenario,
                Some(&level.noise),
                &methods,
                2,
                1,
                1,
                |_, _| {},
            )
            .unwrap();
            assert_eq!(level.results, alone, "level {fraction}");
        }
        assert_eq!(levels[0].noise.noise, NoiseLevel::NONE.noise);
        assert_ne!(levels[0].results, levels[4].results);
    }

    #[test]
    fn default_workers_are_the_cores_but_never_more_than_the_jobs() {
        let cores = NonZeroUsize::new(2);
        assert_eq!(default_workers(cores, 80), 2);
        assert_eq!(default_workers(cores, 1), 1);
        assert_eq!(default_workers(None, 80), 1);
        assert_eq!(default_workers(cores, 0), 1);
    }
}
