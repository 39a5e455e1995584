//! The behaviour sweep: every built-in scenario, under PF, PF-MOM, PMF and SA, on a
//! few seeds, in process. Every run must touch no wall, keep a clearance and never stand still
//! for long (no deadlock). PF and PF-MOM must reach every goal; the baselines PMF and SA, whose
//! layered or saturated decisions the paper shows to be worse, must reach at least 90 % of them
//! (18 of 20 trials on `corridor`), and a miss is printed.
//!
//! The figures of every run are printed (`cargo test -p mission --test behaviour_sweep --
//! --nocapture` shows them), so a failure says which scenario, method and seed, and how the
//! others did.

use map::scenario::{self, Scenario};
use mission::engine::{Engine, RunMethod, RunOptions, RunSummary};

mod common;

const METHODS: [RunMethod; 4] = [
    RunMethod::Pf,
    RunMethod::PfMom,
    RunMethod::Pmf,
    RunMethod::Sa,
];
const SEEDS: [u64; 3] = [1, 2, 3];

/// The least clearance a run may keep, cm. The tightest built-in gaps (40 cm beside a block in
/// a 100 cm corridor, for a 24 cm robot) leave at most 8 cm either side.
const MIN_CLEARANCE_CM: f64 = 1.0;

/// The longest a run may go without 1 cm or 1° of motion, ticks (10 s). Rotate turns, passes
/// move; a stretch this long without motion is a deadlock.
const MAX_STALL_TICKS: u64 = 200;

fn run(scenario: &Scenario, method: RunMethod, seed: u64) -> RunSummary {
    let options = RunOptions {
        method,
        seed,
        keep_trajectory: false,
    };
    Engine::new(scenario, options)
        .unwrap_or_else(|e| panic!("{} {method:?} seed {seed}: {e}", scenario.name))
        .run_to_end()
        .0
}

/// The share of runs a method must bring to the goal.
fn required_arrivals(method: &str) -> f64 {
    match method {
        "pf" | "pf-mom" => 1.0,
        _ => 0.9,
    }
}

/// What is unsafe in a run, if anything (arrival is counted apart).
fn faults(summary: &RunSummary) -> Vec<String> {
    let mut faults = Vec::new();
    if summary.collisions > 0 {
        faults.push(format!("{} collisions", summary.collisions));
    }
    if summary.min_clearance_cm < MIN_CLEARANCE_CM {
        faults.push(format!(
            "clearance {:.1} cm < {MIN_CLEARANCE_CM} cm",
            summary.min_clearance_cm
        ));
    }
    if summary.longest_stall_ticks > MAX_STALL_TICKS {
        faults.push(format!(
            "stood still {} ticks > {MAX_STALL_TICKS}",
            summary.longest_stall_ticks
        ));
    }
    faults
}

#[test]
fn every_builtin_scenario_arrives_safely_under_every_method_without_a_stall() {
    let jobs: Vec<(Scenario, RunMethod, u64)> = scenario::builtin()
        .iter()
        .flat_map(|builtin| {
            let scenario = scenario::load(builtin.name).unwrap();
            METHODS.into_iter().flat_map(move |method| {
                let scenario = scenario.clone();
                SEEDS.map(move |seed| (scenario.clone(), method, seed))
            })
        })
        .collect();
    let results: Vec<(usize, RunSummary)> =
        common::in_parallel(&jobs, |(scenario, method, seed)| {
            run(scenario, *method, *seed)
        })
        .into_iter()
        .enumerate()
        .collect();

    let mut failures = Vec::new();
    println!(
        "{:<12} {:<7} {:>4} {:>6} {:>5} {:>9} {:>6}",
        "scenario", "method", "seed", "steps", "coll", "clear cm", "stall"
    );
    for (_, s) in &results {
        println!(
            "{:<12} {:<7} {:>4} {:>6} {:>5} {:>9.1} {:>6}",
            s.scenario,
            s.method,
            s.seed,
            s.steps,
            s.collisions,
            s.min_clearance_cm,
            s.longest_stall_ticks
        );
        for fault in faults(s) {
            failures.push(format!(
                "{} {} seed {}: {fault}",
                s.scenario, s.method, s.seed
            ));
        }
    }
    for method in METHODS {
        let own: Vec<&RunSummary> = results
            .iter()
            .map(|(_, s)| s)
            .filter(|s| s.method == method.name())
            .collect();
        let missed: Vec<String> = own
            .iter()
            .filter(|s| !s.reached_goal)
            .map(|s| format!("{} seed {}", s.scenario, s.seed))
            .collect();
        let arrived = (own.len() - missed.len()) as f64 / own.len() as f64;
        println!(
            "{}: {} of {} arrived; missed: {:?}",
            method.name(),
            own.len() - missed.len(),
            own.len(),
            missed
        );
        if arrived < required_arrivals(method.name()) {
            failures.push(format!(
                "{}: {:.0} % arrived, {:.0} % required; missed {}",
                method.name(),
                100.0 * arrived,
                100.0 * required_arrivals(method.name()),
                missed.join(", ")
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_sweep_checks_can_fail() {
    // A run against a wall, too close, standing still: every check speaks.
    let scenario = scenario::load("small").unwrap();
    let mut summary = run(&scenario, RunMethod::Pf, 1);
    assert!(summary.reached_goal);
    assert!(faults(&summary).is_empty(), "{:?}", faults(&summary));
    summary.collisions = 2;
    summary.min_clearance_cm = 0.0;
    summary.longest_stall_ticks = MAX_STALL_TICKS + 1;
    assert_eq!(faults(&summary).len(), 3);
    assert_eq!(required_arrivals("pf"), 1.0);
    assert!(required_arrivals("sa") < 1.0);
}
