//! A fourth behaviour module from `examples/wall-follow`: a module of one file,
//! registered beside the built-in ones, named by a scenario (`examples/wall-follow/
//! wall-follow.toml`: active in Next LM and Lost), run in process, as a process set and in an
//! experiment (`pfnav-wall-follow`, this package's build of pfnav with it registered). Each process run
//! has its own run id (the supervisor makes one per run); a guard ends the supervisor if a test
//! fails midway.

use serde_json::Value;
use std::process::{Command, Output, Stdio};
use std::time::Duration;
mod child;
mod state;
use child::ChildGuard;
use state::test_env;

const WITH_MODULE: &str = env!("CARGO_BIN_EXE_pfnav-wall-follow");
const PLAIN: &str = env!("CARGO_BIN_EXE_pfnav-system");
const SCENARIO: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../examples/wall-follow/wall-follow.toml"
);

/// Runs `program` with `args` to its end (a generous 240 s: a lockstep run of this scenario
/// takes a few seconds, a loaded 2-vCPU machine may take many times that).
fn run(program: &str, args: &[&str]) -> Output {
    let child = Command::new(program)
        .args(args)
        .envs(test_env())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting pfnav");
    ChildGuard(Some(child)).wait_with_timeout(Duration::from_secs(240))
}

/// The JSON summary of a run that reached its goal safely (exit status 0).
fn summary(args: &[&str]) -> Value {
    let mut all = args.to_vec();
    all.push("--json");
    let output = run(WITH_MODULE, &all);
    let stdout = String::from_utf8_lossy(&output.stdout);
    let summary: Value = serde_json::from_str(&stdout).unwrap_or_else(|e| {
        panic!(
            "{args:?} printed no JSON ({e}); status {}, stderr:\n{}",
            output.status,
            String::from_utf8_lossy(&output.stderr)
        )
    });
    assert_eq!(
        output.status.code(),
        Some(0),
        "{args:?} did not reach the goal safely: {summary}"
    );
    summary
}

#[test]
fn the_fourth_module_runs_in_process_and_as_a_process_set_tick_for_tick() {
    for method in ["pf", "sa"] {
        let args = ["run", SCENARIO, "--method", method, "--seed", "2"];
        let reference = summary(&[&args[..], &["--in-process"]].concat());
        let processes = summary(&[&args[..], &["--lockstep"]].concat());
        for key in [
            "trajectory_hash",
            "steps",
            "collisions",
            "reached_goal",
            "landmarks_visited",
        ] {
            assert_eq!(
                processes[key], reference[key],
                "{method}: {key} differs between --lockstep and --in-process"
            );
        }
        assert_eq!(reference["reached_goal"], true, "{method}");
        assert_eq!(reference["collisions"], 0, "{method}");
        // The supervisor started a process for the module, which no launch description names.
        let module = processes["processes"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["name"] == "wall-follow")
            .unwrap_or_else(|| panic!("{method}: no wall-follow process: {processes}"));
        assert!(module["ticks"].as_u64().unwrap() > 0, "{module}");
        // The composer took it where the scenario says: in Next LM, beside the three others.
        let checks = processes["mode_checks"].as_array().unwrap();
        let next_lm: Vec<&Value> = checks.iter().filter(|c| c["state"] == "Next LM").collect();
        assert!(!next_lm.is_empty(), "{method}: no check in Next LM");
        for check in checks {
            assert_eq!(check["commanded"], check["expected"], "{method}: {check}");
        }
        for check in next_lm {
            assert_eq!(check["commanded"].as_array().unwrap().len(), 4, "{check}");
        }
        let run_id = processes["run_id"].as_str().unwrap();
        assert!(
            state::run_files(run_id).is_empty(),
            "{method}: the run left shared memory behind"
        );
    }
}

/// In process, through the library: the module is composed in Next LM and Lost only, follows a
/// wall there, and moves the robot: the same scenario with the module never active is another
/// trajectory.
#[test]
fn the_fourth_module_is_composed_in_its_states_and_changes_the_trajectory() {
    use mission::engine::{Engine, RunMethod, RunOptions};
    let scenario = map::scenario::load(SCENARIO).unwrap();
    let options = RunOptions {
        method: RunMethod::Pf,
        seed: 2,
        keep_trajectory: false,
    };
    let registry = wall_follow::registry();
    let slot = frames::ModuleId(3);
    let mut engine = Engine::with_registry(&scenario, options, &registry).unwrap();
    let (mut composed, mut following) = (0, 0);
    while !engine.is_done() {
        let state = engine.mission().state();
        engine.step();
        let command = engine.last_command();
        if command.composed.contains(slot) {
            composed += 1;
            assert!(
                matches!(state.key(), "next_lm" | "lost"),
                "composed in {}",
                state.name()
            );
        }
        if engine.last_frame(slot).unwrap().state == 1 {
            following += 1;
        }
    }
    let (with, _) = engine.finish();
    assert!(with.reached_goal);
    assert!(composed > 100, "composed in {composed} ticks");
    assert!(following > 100, "following a wall in {following} ticks");

    let idle = std::fs::read_to_string(SCENARIO).unwrap().replace(
        "lost = [\"avoid\", \"compass\", \"mapnavi\", \"wall-follow\"]",
        "lost = [\"avoid\", \"compass\", \"mapnavi\"]",
    );
    let idle = idle.replace(
        "next_lm = [\"avoid\", \"compass\", \"mapnavi\", \"wall-follow\"]",
        "next_lm = [\"avoid\", \"compass\", \"mapnavi\"]",
    );
    let idle = map::scenario::parse(&idle, "idle.toml").unwrap();
    let (without, _) = Engine::with_registry(&idle, options, &registry)
        .unwrap()
        .run_to_end();
    assert!(without.reached_goal);
    assert_ne!(with.trajectory_hash, without.trajectory_hash);
}

/// `pfnav-wall-follow experiment` runs its trials with the program's own module: every method's
/// trials reach the goal, and pf's are the in-process runs of the same seeds (with the module).
#[test]
fn the_plug_in_program_runs_an_experiment_with_its_own_module() {
    let output = run(
        WITH_MODULE,
        &["experiment", SCENARIO, "--trials", "2", "--json"],
    );
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert_eq!(
        output.status.code(),
        Some(0),
        "the experiment failed: {stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let report: Value = serde_json::from_str(&stdout).expect("the experiment's JSON report");
    let methods = report["method_order"].as_array().unwrap();
    assert_eq!(methods.len(), 4, "{report}");
    for method in methods {
        let stats = &report["methods"][method.as_str().unwrap()];
        assert_eq!(stats["trials"], 2, "{method}: {stats}");
        assert_eq!(stats["reached"], 2, "{method}: {stats}");
        assert_eq!(stats["collisions"], 0, "{method}: {stats}");
    }
    let steps: Vec<u64> = ["1", "2"]
        .iter()
        .map(|seed| {
            let args = ["run", SCENARIO, "--in-process", "--seed", seed];
            summary(&args)["steps"].as_u64().unwrap()
        })
        .collect();
    let pf = &report["methods"]["pf"];
    assert_eq!(
        [pf["min"].as_u64().unwrap(), pf["max"].as_u64().unwrap()],
        [*steps.iter().min().unwrap(), *steps.iter().max().unwrap()],
        "pf's trials are not the in-process runs of seeds 1 and 2: {pf}"
    );
}

/// pfnav without the module refuses the scenario before anything starts, at the module's line,
/// in every mode and in an experiment.
#[test]
fn a_program_that_does_not_know_the_module_refuses_the_scenario_at_its_line() {
    let experiment = ["experiment", SCENARIO, "--trials", "1"];
    for mode in ["--in-process", "--lockstep", "--dry-run", "experiment"] {
        let output = match mode {
            "experiment" => run(PLAIN, &experiment),
            _ => run(PLAIN, &["run", SCENARIO, mode]),
        };
        assert_eq!(output.status.code(), Some(2), "{mode}");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(
            stderr.contains(
                "wall-follow.toml: line 26, column 8: unknown module \"wall-follow\": this \
                 program knows avoid, compass, mapnavi"
            ),
            "{mode}: {stderr}"
        );
    }
}
