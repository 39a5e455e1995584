//! `pfnav experiment`: the paper's section 6 experiment. Every method runs the same seeded trials
//! of a scenario in process, on all cores; the command prints Table 5 (our figures beside the
//! paper's, Welch's t-test of PF against each other method), the wall time and the simulation
//! speed, and with `--out` writes the tables, the per-trial CSV, a box plot and the worst run of
//! each method drawn like the paper's Figs. 12-14.

use anyhow::Context;
use experiment::report::{Report, paper_figures};
use experiment::runner::{self, WorstRun};
use frames::DirectionGrid;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use map::render::{self, Overlays, Trajectory};
use map::scenario::{self, Scenario};
use mission::engine::RunMethod;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// The methods of the paper's Tables 5 and 6, PF first (the baseline of the t-tests).
pub const DEFAULT_METHODS: &str = "pf,pmf,sa,pf-mom";

/// Arguments of `pfnav experiment`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Trial i runs with the seed BASE + i for every method, so the methods meet \
                        the same noise. A trial that does not reach the goal within the \
                        scenario's step limit is kept and counts as the limit (censored)."
)]
pub struct ExperimentArgs {
    /// A built-in scenario name (see `pfnav scenarios`) or a scenario file (.toml).
    #[arg(default_value = "corridor")]
    pub scenario: String,
    /// Trials per method (the paper ran 20).
    #[arg(long, default_value = "20", value_name = "N", value_parser = parse_trials)]
    pub trials: u32,
    /// Comma-separated methods, the first being the baseline every other is tested against: pf,
    /// pmf, sa, pf-mom, pmf-or, pmf-limit.
    #[arg(long, default_value = DEFAULT_METHODS, value_name = "LIST", value_parser = parse_methods)]
    pub methods: MethodList,
    /// The seed of trial 0; trial i uses BASE + i.
    #[arg(long, default_value_t = 1, value_name = "BASE")]
    pub seed: u64,
    /// Override the scenario's direction count: N PSDs and an N-direction grid for every module
    /// and the composer (an even number from 4 to 64; the paper's robot has 8).
    #[arg(long, value_name = "N", value_parser = parse_directions)]
    pub directions: Option<usize>,
    /// Write table.md, table.csv, trials.csv, steps.svg and worst-<method>.svg to this directory
    /// (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print the report as one JSON object instead of tables (no progress bar).
    #[arg(long)]
    pub json: bool,
}

/// The methods of an experiment, in order, none twice.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MethodList(pub Vec<RunMethod>);

/// Parses `--methods`: comma-separated method names, at least one, none twice.
pub fn parse_methods(text: &str) -> Result<MethodList, String> {
    let mut methods: Vec<RunMethod> = Vec::new();
    for name in text.split(',').map(str::trim) {
        if name.is_empty() {
            return Err(format!(
                "empty method name in {text:?}: give a comma-separated list such as {DEFAULT_METHODS}"
            ));
        }
        let method: RunMethod = name.parse()?;
        if methods.contains(&method) {
            return Err(format!("method {method} is listed twice"));
        }
        methods.push(method);
    }
    Ok(MethodList(methods))
}

/// Parses `--trials`: a whole number of at least 1.
pub fn parse_trials(text: &str) -> Result<u32, String> {
    match text.parse::<u32>() {
        Ok(0) => Err("the number of trials must be at least 1".to_owned()),
        Ok(trials) => Ok(trials),
        Err(error) => Err(format!("not a number of trials: {error}")),
    }
}

/// Parses `--directions`: a count [`DirectionGrid`] accepts (even, 4..=64).
pub fn parse_directions(text: &str) -> Result<usize, String> {
    let count: usize = text
        .parse()
        .map_err(|error| format!("not a direction count: {error}"))?;
    DirectionGrid::new(count).map_err(|error| error.to_string())?;
    Ok(count)
}

/// Runs `pfnav experiment`.
pub fn run(args: ExperimentArgs) -> anyhow::Result<ExitCode> {
    // Its errors name the file (or the built-in scenario) themselves.
    let mut scenario = scenario::load(&args.scenario)?;
    if let Some(directions) = args.directions {
        scenario.robot.directions = directions;
    }
    let methods = &args.methods.0;
    let names: Vec<&str> = methods.iter().map(|m| m.name()).collect();
    let jobs = methods.len() * args.trials as usize;
    let workers = runner::default_workers(std::thread::available_parallelism().ok(), jobs);
    let last_seed = runner::trial_seed(args.seed, args.trials - 1);
    if !args.json {
        println!(
            "Experiment: scenario {} ({}), {} × {} trials (seeds {}..={}, the same for every \
             method), {} directions, step limit {}, {} workers",
            scenario.name,
            scenario.origin,
            names.join(", "),
            args.trials,
            args.seed,
            last_seed,
            scenario.robot.directions,
            scenario.max_steps,
            workers
        );
    }

    let bar = progress_bar(jobs, args.json);
    let started = Instant::now();
    let results = runner::run_trials(
        &scenario,
        methods,
        args.trials,
        args.seed,
        workers,
        |_, _| bar.inc(1),
    )
    .with_context(|| format!("running the experiment on scenario {:?}", scenario.name))?;
    let wall_s = started.elapsed().as_secs_f64();
    bar.finish_and_clear();

    let report = Report::new(&results, &names, scenario.max_steps, &paper_figures())
        .context("summarising the trials")?;
    let steps: u64 = results.iter().map(|t| t.steps).sum();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report.to_json())?);
    } else {
        println!();
        print!("{report}");
        println!();
        println!(
            "Trials that do not reach the goal within {} steps are kept and counted as not reached, \
             at the step limit (censored); none is dropped.",
            scenario.max_steps
        );
        println!(
            "Wall time {wall_s:.2} s for {jobs} runs on {workers} workers: {steps} steps, {:.0} \
             steps/s.",
            steps as f64 / wall_s.max(1e-9)
        );
    }

    if let Some(dir) = &args.out {
        let worst = runner::worst_runs(&scenario, methods, &results)
            .context("re-running the worst trials for their pictures")?;
        let written = write_outputs(dir, &scenario, &args, &report, &worst)?;
        // With --json, stdout holds the JSON document alone.
        for path in written {
            if args.json {
                eprintln!("wrote {}", path.display());
            } else {
                println!("wrote {}", path.display());
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// A bar over the runs on stderr; hidden with `--json` or when stderr is not a terminal.
fn progress_bar(jobs: usize, json: bool) -> ProgressBar {
    let target = if json || !std::io::stderr().is_terminal() {
        ProgressDrawTarget::hidden()
    } else {
        ProgressDrawTarget::stderr()
    };
    let bar = ProgressBar::with_draw_target(Some(jobs as u64), target);
    if let Ok(style) = ProgressStyle::with_template(
        "{elapsed_precise} [{bar:40}] {pos}/{len} runs ({per_sec}, {eta} left)",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// Writes every output file into `dir` and returns their paths, in writing order.
fn write_outputs(
    dir: &Path,
    scenario: &Scenario,
    args: &ExperimentArgs,
    report: &Report,
    worst: &[WorstRun],
) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut written = Vec::new();
    let mut write = |name: &str, contents: String| -> anyhow::Result<()> {
        let path = dir.join(name);
        std::fs::write(&path, contents).with_context(|| format!("writing {}", path.display()))?;
        written.push(path);
        Ok(())
    };
    let heading = format!(
        "## Experiment: scenario {}, {} trials per method, seeds {}..={}, {} directions\n\n",
        scenario.name,
        args.trials,
        args.seed,
        runner::trial_seed(args.seed, args.trials - 1),
        scenario.robot.directions
    );
    write("table.md", heading + &report.to_markdown())?;
    write("table.csv", report.to_csv())?;
    write("trials.csv", report.trials_csv())?;
    write(
        "steps.svg",
        report.box_plot_svg().context("drawing the box plot")?,
    )?;
    for run in worst {
        write(
            &format!("worst-{}.svg", run.method.name()),
            worst_svg(scenario, args.trials, run),
        )?;
    }
    Ok(written)
}

/// The worst run of a method as the paper draws it (Figs. 12-14): the world, the route and the
/// pose every 5 steps.
fn worst_svg(scenario: &Scenario, trials: u32, run: &WorstRun) -> String {
    let trial = &run.trial;
    let overlays = Overlays {
        title: Some(format!(
            "{} · {} · worst of {trials} trials: trial {} (seed {}), {} steps{}",
            scenario.name,
            run.method,
            trial.trial,
            trial.seed,
            trial.steps,
            if trial.reached_goal {
                ""
            } else {
                " (goal not reached)"
            }
        )),
        start: Some(scenario.start),
        path: scenario.path.clone(),
        trajectories: vec![Trajectory::new(run.method.name(), run.trajectory.clone())],
    };
    render::svg(&scenario.layout, &overlays)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Debug, Parser)]
    struct TestCli {
        #[command(flatten)]
        args: ExperimentArgs,
    }

    fn parse(arguments: &[&str]) -> Result<ExperimentArgs, String> {
        TestCli::try_parse_from(std::iter::once("experiment").chain(arguments.iter().copied()))
            .map(|cli| cli.args)
            .map_err(|error| error.to_string())
    }

    #[test]
    fn defaults_are_the_papers_experiment() {
        let args = parse(&[]).unwrap();
        assert_eq!(args.scenario, "corridor");
        assert_eq!(args.trials, 20);
        assert_eq!(
            args.methods.0,
            [
                RunMethod::Pf,
                RunMethod::Pmf,
                RunMethod::Sa,
                RunMethod::PfMom
            ]
        );
        assert_eq!(args.seed, 1);
        assert_eq!(args.directions, None);
        assert!(args.out.is_none());
        assert!(!args.json);
    }

    #[test]
    fn every_option_is_read() {
        let args = parse(&[
            "small",
            "--trials",
            "5",
            "--methods",
            "sa, pmf-or",
            "--seed",
            "99",
            "--directions",
            "16",
            "--out",
            "/tmp/x",
            "--json",
        ])
        .unwrap();
        assert_eq!(args.scenario, "small");
        assert_eq!(args.trials, 5);
        assert_eq!(args.methods.0, [RunMethod::Sa, RunMethod::PmfOr]);
        assert_eq!(args.seed, 99);
        assert_eq!(args.directions, Some(16));
        assert_eq!(args.out, Some(PathBuf::from("/tmp/x")));
        assert!(args.json);
    }

    #[test]
    fn method_lists_keep_their_order_and_refuse_unknown_duplicate_and_empty_names() {
        let cases: [(&str, Result<Vec<RunMethod>, &str>); 6] = [
            ("pf", Ok(vec![RunMethod::Pf])),
            (
                "pmf-limit,pf-mom,pf",
                Ok(vec![RunMethod::PmfLimit, RunMethod::PfMom, RunMethod::Pf]),
            ),
            (
                "pf,fuzzy",
                Err(
                    "unknown method \"fuzzy\": expected one of pf, pmf, sa, pf-mom, pmf-or, \
                     pmf-limit",
                ),
            ),
            ("pf,sa,pf", Err("method pf is listed twice")),
            ("pf,,sa", Err("empty method name")),
            ("", Err("empty method name")),
        ];
        for (text, expected) in cases {
            match (parse_methods(text), expected) {
                (Ok(list), Ok(methods)) => assert_eq!(list.0, methods, "{text:?}"),
                (Err(error), Err(message)) => {
                    assert!(error.starts_with(message), "{text:?}: {error}")
                }
                (got, want) => panic!("{text:?}: got {got:?}, want {want:?}"),
            }
        }
    }

    #[test]
    fn directions_must_be_even_and_from_4_to_64() {
        for (text, accepted) in [
            ("4", true),
            ("8", true),
            ("16", true),
            ("64", true),
            ("2", false),
            ("3", false),
            ("9", false),
            ("66", false),
            ("0", false),
            ("-8", false),
            ("eight", false),
        ] {
            assert_eq!(parse_directions(text).is_ok(), accepted, "{text}");
        }
    }

    #[test]
    fn bad_values_are_errors_naming_the_flag() {
        let cases = [
            (vec!["--directions", "7"], "--directions"),
            (vec!["--directions", "128"], "--directions"),
            (vec!["--trials", "0"], "--trials"),
            (vec!["--trials", "many"], "--trials"),
            (vec!["--methods", "pf,bogus"], "--methods"),
            (vec!["--methods", "sa,sa"], "--methods"),
        ];
        for (arguments, flag) in cases {
            let error = parse(&arguments).unwrap_err();
            assert!(error.contains(flag), "{arguments:?}: {error}");
        }
        let error = parse(&["--trials", "0"]).unwrap_err();
        assert!(error.contains("at least 1"), "{error}");
        let error = parse(&["--directions", "7"]).unwrap_err();
        assert!(error.contains("even count from 4 to 64"), "{error}");
    }
}
