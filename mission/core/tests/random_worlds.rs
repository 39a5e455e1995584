//! Navigation on corridor worlds nobody drew (`map::random`, `pfnav map random`): the worlds of
//! seeds 1 to 50, clean and noisy, under PF, PF-MOM, PMF and SA, in process, in parallel on the
//! cores there are. Every run must touch no wall; each method must bring at least its floor's
//! share of the runs to the goal.
//!
//! Each run's figures are printed, then the arrival rates (`cargo test -p mission --test
//! random_worlds -- --nocapture` shows them), so a failure names the world, the method and how
//! the others did. A world where PF fails can be written out with `pfnav map random --seed N
//! [--noisy] --out FILE` and kept in `mission/core/tests/random-worlds/`, whose worlds PF must cross.

use map::scenario::Scenario;
use mission::engine::{Engine, RunMethod, RunOptions, RunSummary};
use std::time::Instant;

mod common;

// The least share of the runs, percent, that must reach the goal, clean and noisy: PF 98 %
// clean and 95 % noisy, PF-MOM 95 %, PMF and SA 80 %. Measured on seeds 1-200 (1,600 runs):
// PF and PF-MOM 100 % clean and noisy, PMF 99.5 % both, SA 99 % both, no collision.

/// PF, clean worlds.
const PF_CLEAN_FLOOR_PERCENT: u32 = 98;
/// PF, noisy worlds.
const PF_NOISY_FLOOR_PERCENT: u32 = 95;
/// PF-MOM, clean worlds.
const PF_MOM_CLEAN_FLOOR_PERCENT: u32 = 95;
/// PF-MOM, noisy worlds.
const PF_MOM_NOISY_FLOOR_PERCENT: u32 = 95;
/// PMF, clean worlds.
const PMF_CLEAN_FLOOR_PERCENT: u32 = 80;
/// PMF, noisy worlds.
const PMF_NOISY_FLOOR_PERCENT: u32 = 80;
/// SA, clean worlds.
const SA_CLEAN_FLOOR_PERCENT: u32 = 80;
/// SA, noisy worlds.
const SA_NOISY_FLOOR_PERCENT: u32 = 80;

/// The worlds' seeds; each world's runs take the same seed for their noise. The 800 runs take
/// about 15 s on 2 cores in the dev profile (the engine's crates are optimised there).
const SEEDS: std::ops::RangeInclusive<u64> = 1..=100;

/// Worlds on which PF once failed, kept as scenario files (`failing-<clean|noisy>-<seed>.toml`,
/// written by `pfnav map random --seed N [--noisy] --out FILE`), so that a change of the
/// generator cannot lose them: PF must bring each to its goal with the world's own seed.
const KEPT_WORLDS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/random-worlds");

const METHODS: [RunMethod; 4] = [
    RunMethod::Pf,
    RunMethod::PfMom,
    RunMethod::Pmf,
    RunMethod::Sa,
];

/// The floor of `method` on clean or noisy worlds, percent.
fn floor_percent(method: RunMethod, noisy: bool) -> u32 {
    match (method, noisy) {
        (RunMethod::Pf, false) => PF_CLEAN_FLOOR_PERCENT,
        (RunMethod::Pf, true) => PF_NOISY_FLOOR_PERCENT,
        (RunMethod::PfMom, false) => PF_MOM_CLEAN_FLOOR_PERCENT,
        (RunMethod::PfMom, true) => PF_MOM_NOISY_FLOOR_PERCENT,
        (RunMethod::Pmf, false) => PMF_CLEAN_FLOOR_PERCENT,
        (RunMethod::Pmf, true) => PMF_NOISY_FLOOR_PERCENT,
        (RunMethod::Sa, false) => SA_CLEAN_FLOOR_PERCENT,
        (RunMethod::Sa, true) => SA_NOISY_FLOOR_PERCENT,
        (other, _) => panic!("no floor for {other}"),
    }
}

/// The world of `seed`, loaded as `pfnav run` would load the file the CLI writes.
fn world(seed: u64, noisy: bool) -> Scenario {
    let world = map::random::generate(seed, noisy)
        .unwrap_or_else(|e| panic!("world {seed} (noisy {noisy}): {e}"));
    map::scenario::parse(&world.toml, &world.choices.name())
        .unwrap_or_else(|e| panic!("{e}\n{}", world.toml))
}

/// One run on a world.
struct Run {
    noisy: bool,
    method: RunMethod,
    summary: RunSummary,
}

#[test]
fn pf_and_the_baselines_cross_random_worlds_without_touching_a_wall() {
    let began = Instant::now();
    let worlds: Vec<(u64, bool, Scenario)> = [false, true]
        .into_iter()
        .flat_map(|noisy| SEEDS.map(move |seed| (seed, noisy, world(seed, noisy))))
        .collect();
    let jobs: Vec<(usize, RunMethod)> = (0..worlds.len())
        .flat_map(|world| METHODS.map(|method| (world, method)))
        .collect();
    let workers = common::workers();
    let results: Vec<(usize, Run)> = common::in_parallel(&jobs, |&(world, method)| {
        let (seed, noisy, scenario) = &worlds[world];
        let options = RunOptions {
            method,
            seed: *seed,
            keep_trajectory: false,
        };
        let summary = Engine::new(scenario, options)
            .unwrap_or_else(|e| panic!("{} {method}: {e}", scenario.name))
            .run_to_end()
            .0;
        Run {
            noisy: *noisy,
            method,
            summary,
        }
    })
    .into_iter()
    .enumerate()
    .collect();
    let took = began.elapsed();

    let mut failures = Vec::new();
    println!(
        "{:<16} {:<7} {:>4} {:>7} {:>6} {:>5} {:>9}",
        "world", "method", "seed", "reached", "steps", "coll", "clear cm"
    );
    for (_, run) in &results {
        let s = &run.summary;
        println!(
            "{:<16} {:<7} {:>4} {:>7} {:>6} {:>5} {:>9.1}",
            s.scenario, s.method, s.seed, s.reached_goal, s.steps, s.collisions, s.min_clearance_cm
        );
        if s.collisions > 0 {
            failures.push(format!(
                "{} {}: {} collisions",
                s.scenario, s.method, s.collisions
            ));
        }
    }

    println!(
        "\narrivals on {} worlds per condition:\n{:<7} {:>14} {:>14}",
        SEEDS.count(),
        "method",
        "clean",
        "noisy"
    );
    for method in METHODS {
        let mut cells = Vec::new();
        for noisy in [false, true] {
            let own: Vec<&RunSummary> = results
                .iter()
                .map(|(_, run)| run)
                .filter(|run| run.method == method && run.noisy == noisy)
                .map(|run| &run.summary)
                .collect();
            let missed: Vec<u64> = own
                .iter()
                .filter(|s| !s.reached_goal)
                .map(|s| s.seed)
                .collect();
            let arrived = own.len() - missed.len();
            let percent = 100.0 * arrived as f64 / own.len() as f64;
            cells.push(format!("{arrived}/{} {percent:5.1} %", own.len()));
            let floor = floor_percent(method, noisy);
            let condition = if noisy { "noisy" } else { "clean" };
            if !missed.is_empty() {
                println!("  {method} {condition}: missed seeds {missed:?}");
            }
            if (arrived as u32) * 100 < floor * own.len() as u32 {
                failures.push(format!(
                    "{method} {condition}: {arrived} of {} arrived ({percent:.1} %), the floor is \
                     {floor} %; missed seeds {missed:?}",
                    own.len()
                ));
            }
        }
        println!("{:<7} {:>14} {:>14}", method.name(), cells[0], cells[1]);
    }
    println!(
        "{} runs in {:.1} s on {workers} threads",
        results.len(),
        took.as_secs_f64()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn pf_crosses_the_worlds_it_once_failed_on() {
    let mut files: Vec<_> = std::fs::read_dir(KEPT_WORLDS)
        .unwrap_or_else(|e| panic!("{KEPT_WORLDS}: {e}"))
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.extension().is_some_and(|ext| ext == "toml"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no kept worlds in {KEPT_WORLDS}");
    for file in files {
        let name = file.file_stem().unwrap().to_string_lossy().into_owned();
        let seed: u64 = name
            .rsplit('-')
            .next()
            .and_then(|seed| seed.parse().ok())
            .unwrap_or_else(|| panic!("{name}: no seed at the end of the name"));
        let scenario = map::scenario::load(file.to_str().unwrap())
            .unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        let options = RunOptions {
            method: RunMethod::Pf,
            seed,
            keep_trajectory: false,
        };
        let summary = Engine::new(&scenario, options)
            .unwrap_or_else(|e| panic!("{name}: {e}"))
            .run_to_end()
            .0;
        println!(
            "{name}: reached {}, {} steps, {} collisions",
            summary.reached_goal, summary.steps, summary.collisions
        );
        assert!(summary.reached_goal, "{name}: {summary:?}");
        assert_eq!(summary.collisions, 0, "{name}: {summary:?}");
    }
}
