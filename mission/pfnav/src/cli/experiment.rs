//! `pfnav experiment`: the paper's section 6 experiment. Every method runs the same seeded trials
//! of a scenario in process, on all cores; the command prints Table 5 (our figures beside the
//! paper's, Welch's t-test of PF against each other method), the wall time and the simulation
//! speed, and with `--out` writes the tables, the per-trial CSV, a box plot and the worst run of
//! each method drawn like the paper's Figs. 12-14. `--noise` lays a noise level of one's own over
//! the scenario's for every trial; `--sweep noise` runs the same trials at 0, ¼, ½, ¾ and all of
//! that level and prints one row per level and method.

use anyhow::Context;
use experiment::noise::{DEFAULT_SWEEP_LEVEL, NoiseLevel, NoiseSpec, SWEEP_FRACTIONS};
use experiment::report::{Report, paper_figures};
use experiment::runner::{self, WorstRun};
use experiment::sweep::{SweepReport, fraction_label};
use frames::DirectionGrid;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use map::render::{self, Overlays, Trajectory};
use map::scenario::{self, Scenario};
use mission::engine::RunMethod;
use mission::registry::Registry;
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
                        scenario's step limit is kept and counts as the limit (censored).\n\n\
                  Examples:\n  \
                  pfnav experiment corridor --noise psd=4,compass=6,slip=0.12,rotation=12\n  \
                  pfnav experiment corridor --sweep noise --trials 20 --out DIR"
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
    /// Override the scenario's noise for every trial: comma-separated KEY=VALUE, each key
    /// optional, e.g. psd=4,compass=6,slip=0.12,rotation=12.
    ///
    /// psd: PSD range noise σ, cm (noise.psd_sd_cm, 0-50); compass: compass noise σ, degrees
    /// (noise.compass_sd_deg, 0-45); slip: wheel slip σ, a fraction of the wheel's speed
    /// (noise.wheel_slip_sd, 0-0.5); start: start position σ in cm and heading σ in degrees
    /// (noise.start_position_sd_cm 0-50, noise.start_heading_sd_deg 0-180); rotation: the map's
    /// error against the world, degrees (0-45): each trial's map is turned by an angle drawn
    /// uniformly within ±rotation from the trial's seed, the same for every method of the trial
    /// (not a fixed +rotation; a fixed one is the scenario's map_rotation_deg). A key not given
    /// keeps the scenario's value. The bounds are those a scenario's [noise] and map_rotation_deg
    /// accept.
    #[arg(long, value_name = "SPEC", value_parser = parse_noise)]
    pub noise: Option<NoiseSpec>,
    /// Run the same trials at 0, 1/4, 1/2, 3/4 and all of a noise level and print a table of
    /// arrivals, mean steps and collisions per level and method.
    ///
    /// The level is --noise laid over the scenario's noise (by default
    /// psd=4,compass=6,slip=0.12,rotation=12); every σ and the rotation are scaled by the
    /// fraction, so level 0 has no noise at all (σ 0 everywhere, the map unturned). Mean steps
    /// count a trial that does not arrive as the step limit. With --out, writes sweep.md,
    /// sweep.csv and sweep.svg (arrival rate and mean steps against the level) instead of the
    /// experiment's files; with --json, prints the sweep as JSON.
    #[arg(long, value_enum, value_name = "WHAT")]
    pub sweep: Option<Sweep>,
    /// Print the report as one JSON object instead of tables (no progress bar).
    #[arg(long)]
    pub json: bool,
}

/// What `--sweep` varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Sweep {
    /// The noise, from none to the --noise level.
    Noise,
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

/// Parses `--noise` ([`NoiseSpec`]): its errors name the key and the bound.
pub fn parse_noise(text: &str) -> Result<NoiseSpec, String> {
    text.parse().map_err(|error| format!("{error}"))
}

/// Runs `pfnav experiment`, the modules built by `registry` (the program's: `main_with`).
pub fn run(args: ExperimentArgs, registry: &Registry) -> anyhow::Result<ExitCode> {
    // Its errors name the file (or the built-in scenario) themselves.
    let mut scenario = scenario::load(&args.scenario)?;
    if let Some(directions) = args.directions {
        scenario.robot.directions = directions;
    }
    // Every module the scenario names must be this program's, before anything runs (an
    // external one cannot run in process: refused with its line).
    registry.build_all(&scenario)?;
    if let Some(dir) = &args.out {
        // Before any trial runs: an --out that cannot take the files fails now, not after them.
        check_out_dir(dir, &args.scenario)?;
    }
    if args.sweep == Some(Sweep::Noise) {
        return run_noise_sweep(&args, &scenario, registry);
    }
    let noise = args.noise.map(|spec| spec.over(&scenario));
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
        if let Some(level) = &noise {
            println!(
                "Noise: {level} (--noise {}).",
                args.noise.unwrap_or_default()
            );
        }
    }

    let bar = progress_bar(jobs, args.json);
    let started = Instant::now();
    let results = runner::run_trials(
        registry,
        &scenario,
        noise.as_ref(),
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
        let mut json = report.to_json();
        if let Some(level) = &noise {
            json["noise"] = level.to_json();
        }
        println!("{}", serde_json::to_string_pretty(&json)?);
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
        let worst = runner::worst_runs(registry, &scenario, noise.as_ref(), methods, &results)
            .context("re-running the worst trials for their pictures")?;
        let written = write_outputs(dir, &scenario, noise.as_ref(), &args, &report, &worst)?;
        print_written(&written, args.json);
    }
    Ok(ExitCode::SUCCESS)
}

/// Names the files written: on stdout, or with --json on stderr, so that stdout holds the JSON
/// document alone.
fn print_written(written: &[PathBuf], json: bool) {
    for path in written {
        if json {
            eprintln!("wrote {}", path.display());
        } else {
            println!("wrote {}", path.display());
        }
    }
}

/// Runs `pfnav experiment --sweep noise`: the trials at each of [`SWEEP_FRACTIONS`] of the
/// `--noise` level (or [`DEFAULT_SWEEP_LEVEL`]) laid over the scenario's noise.
fn run_noise_sweep(
    args: &ExperimentArgs,
    scenario: &Scenario,
    registry: &Registry,
) -> anyhow::Result<ExitCode> {
    let spec = match args.noise {
        Some(spec) => spec,
        None => parse_noise(DEFAULT_SWEEP_LEVEL).map_err(anyhow::Error::msg)?,
    };
    let full = spec.over(scenario);
    let methods = &args.methods.0;
    let names: Vec<&str> = methods.iter().map(|m| m.name()).collect();
    let jobs = SWEEP_FRACTIONS.len() * methods.len() * args.trials as usize;
    let workers = runner::default_workers(std::thread::available_parallelism().ok(), jobs);
    let levels: Vec<String> = SWEEP_FRACTIONS.iter().map(|&f| fraction_label(f)).collect();
    let heading = sweep_heading(args, scenario, &full, &spec);
    if !args.json {
        println!(
            "{heading}; {} workers, {} runs (levels {})",
            workers,
            jobs,
            levels.join(", ")
        );
    }

    let bar = progress_bar(jobs, args.json);
    let started = Instant::now();
    let swept = runner::run_sweep(
        registry,
        scenario,
        &full,
        &SWEEP_FRACTIONS,
        methods,
        args.trials,
        args.seed,
        workers,
        |_, _| bar.inc(1),
    )
    .with_context(|| format!("running the noise sweep on scenario {:?}", scenario.name))?;
    let wall_s = started.elapsed().as_secs_f64();
    bar.finish_and_clear();

    let report = SweepReport::new(&swept, &names, scenario.max_steps, &full)
        .context("summarising the sweep")?;
    let steps: u64 = swept
        .iter()
        .flat_map(|level| &level.results)
        .map(|t| t.steps)
        .sum();
    if args.json {
        let mut json = report.to_json();
        json["scenario"] = scenario.name.clone().into();
        json["trials"] = args.trials.into();
        json["seeds"] =
            serde_json::json!([args.seed, runner::trial_seed(args.seed, args.trials - 1)]);
        json["directions"] = scenario.robot.directions.into();
        println!("{}", serde_json::to_string_pretty(&json)?);
    } else {
        println!();
        print!("{report}");
        println!();
        println!(
            "Wall time {wall_s:.2} s for {jobs} runs on {workers} workers: {steps} steps, {:.0} \
             steps/s.",
            steps as f64 / wall_s.max(1e-9)
        );
    }

    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let mut written = Vec::new();
        let files = [
            (
                "sweep.md",
                format!("## {heading}\n\n{}", report.to_markdown()),
            ),
            ("sweep.csv", report.to_csv()),
            ("sweep.svg", report.svg().context("drawing the sweep plot")?),
        ];
        for (name, contents) in files {
            let path = dir.join(name);
            super::output::write(&path, contents.as_bytes())?;
            written.push(path);
        }
        print_written(&written, args.json);
    }
    Ok(ExitCode::SUCCESS)
}

/// The sweep's one-line description: scenario, methods, trials, seeds, the level and its origin.
fn sweep_heading(
    args: &ExperimentArgs,
    scenario: &Scenario,
    full: &NoiseLevel,
    spec: &NoiseSpec,
) -> String {
    let names: Vec<&str> = args.methods.0.iter().map(|m| m.name()).collect();
    format!(
        "Noise sweep: scenario {} ({}), {} × {} trials (seeds {}..={}, the same at every level \
         and for every method), {} directions, step limit {}; level 1: {} (--noise {spec}, the \
         rest the scenario's)",
        scenario.name,
        scenario.origin,
        names.join(", "),
        args.trials,
        args.seed,
        runner::trial_seed(args.seed, args.trials - 1),
        scenario.robot.directions,
        scenario.max_steps,
        full
    )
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

/// The files `--out` writes, by name inside its directory.
const OUT_FILES: [&str; 13] = [
    "table.md",
    "table.csv",
    "trials.csv",
    "steps.svg",
    "worst-pf.svg",
    "worst-pmf.svg",
    "worst-sa.svg",
    "worst-pf-mom.svg",
    "worst-pmf-or.svg",
    "worst-pmf-limit.svg",
    "sweep.md",
    "sweep.csv",
    "sweep.svg",
];

/// Makes `--out` a directory (or finds it one) and refuses it when it is something else or when
/// a file it would write is the scenario the experiment reads.
fn check_out_dir(dir: &Path, scenario_spec: &str) -> anyhow::Result<()> {
    match std::fs::metadata(dir) {
        Ok(meta) if !meta.is_dir() => anyhow::bail!(
            "--out {} exists and is not a directory: give a directory (made if missing) for the \
             tables and pictures",
            dir.display()
        ),
        Ok(_) => {}
        Err(_) => std::fs::create_dir_all(dir)
            .with_context(|| format!("creating the --out directory {}", dir.display()))?,
    }
    let inputs = super::output::scenario_files(scenario_spec);
    let inputs: Vec<(&str, &Path)> = inputs
        .iter()
        .map(|p| ("the scenario", p.as_path()))
        .collect();
    let outputs: Vec<PathBuf> = OUT_FILES.iter().map(|name| dir.join(name)).collect();
    let outputs: Vec<(&str, &Path)> = outputs.iter().map(|p| ("--out", p.as_path())).collect();
    super::output::refuse_inputs("run the experiment", &inputs, &outputs)
}

/// Writes every output file into `dir` and returns their paths, in writing order.
fn write_outputs(
    dir: &Path,
    scenario: &Scenario,
    noise: Option<&NoiseLevel>,
    args: &ExperimentArgs,
    report: &Report,
    worst: &[WorstRun],
) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut written = Vec::new();
    let mut write = |name: &str, contents: String| -> anyhow::Result<()> {
        let path = dir.join(name);
        super::output::write(&path, contents.as_bytes())?;
        written.push(path);
        Ok(())
    };
    let noise = noise.map_or_else(String::new, |level| format!(", noise: {level}"));
    let heading = format!(
        "## Experiment: scenario {}, {} trials per method, seeds {}..={}, {} directions{noise}\n\n",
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

    #[test]
    fn an_out_that_is_no_directory_or_holds_the_scenario_is_refused_before_any_trial() {
        let error = check_out_dir(Path::new("/dev/null"), "small").unwrap_err();
        assert_eq!(
            error.to_string(),
            "--out /dev/null exists and is not a directory: give a directory (made if missing) \
             for the tables and pictures"
        );
        let dir = std::env::temp_dir().join(format!("pfnav-exp-out-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let scenario = dir.join("table.md");
        let source = map::scenario::find_builtin("small").unwrap().source;
        std::fs::write(&scenario, source).unwrap();
        let error = check_out_dir(&dir, scenario.to_str().unwrap()).unwrap_err();
        assert!(
            error
                .to_string()
                .contains("is the same file as the scenario"),
            "{error}"
        );
        assert_eq!(std::fs::read_to_string(&scenario).unwrap(), source);
        let fresh = dir.join("new");
        check_out_dir(&fresh, "small").unwrap();
        assert!(fresh.is_dir());
        std::fs::remove_dir_all(&dir).unwrap();
    }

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
        assert!(args.noise.is_none());
        assert!(args.sweep.is_none());
        assert!(!args.json);
    }

    #[test]
    fn noise_and_sweep_are_read() {
        let args = parse(&[
            "small",
            "--noise",
            "psd=4,compass=6,slip=0.12,rotation=12,start=5",
            "--sweep",
            "noise",
        ])
        .unwrap();
        assert_eq!(
            args.noise,
            Some(NoiseSpec {
                psd_sd_cm: Some(4.0),
                compass_sd_deg: Some(6.0),
                wheel_slip_sd: Some(0.12),
                rotation_max_deg: Some(12.0),
                start_sd: Some(5.0),
            })
        );
        assert_eq!(args.sweep, Some(Sweep::Noise));
        let default_level = parse_noise(DEFAULT_SWEEP_LEVEL).unwrap();
        assert_eq!(default_level.start_sd, None);
        assert_eq!(default_level.rotation_max_deg, Some(12.0));
    }

    #[test]
    fn bad_noise_is_an_error_naming_the_flag_and_the_key() {
        let cases = [
            (
                "psd=51",
                "psd: noise.psd_sd_cm is 51: it must be at most 50 cm",
            ),
            (
                "compass=46",
                "compass: noise.compass_sd_deg is 46: it must be at most 45°",
            ),
            (
                "slip=1",
                "slip: noise.wheel_slip_sd is 1: it must be at most 0.5",
            ),
            (
                "start=-2",
                "start: noise.start_position_sd_cm is -2: it must be at least 0 cm",
            ),
            (
                "rotation=90",
                "rotation: map_rotation_deg is 90: it must be at most 45°",
            ),
            ("rotation=-1", "rotation: the largest rotation is -1°"),
            ("psd=four", "psd=four: \"four\" is not a number"),
            ("psd=1,psd=2", "psd is given twice"),
            ("lidar=3", "unknown key \"lidar\""),
            ("psd:3", "\"psd:3\" has no value"),
            ("psd=1,,slip=0", "empty item"),
        ];
        for (text, message) in cases {
            let error = parse(&["--noise", text]).unwrap_err();
            assert!(error.contains("--noise"), "{text}: {error}");
            assert!(error.contains(message), "{text}: {error}");
        }
        let error = parse(&["--sweep", "speed"]).unwrap_err();
        assert!(
            error.contains("--sweep") && error.contains("noise"),
            "{error}"
        );
    }

    #[test]
    fn a_sweep_writes_its_table_csv_and_plot() {
        let dir =
            std::env::temp_dir().join(format!("pfnav-experiment-sweep-{}", std::process::id()));
        let out = dir.to_str().unwrap().to_owned();
        let args = parse(&[
            "small",
            "--sweep",
            "noise",
            "--trials",
            "2",
            "--methods",
            "pf,sa",
            "--out",
            &out,
            "--json",
        ])
        .unwrap();
        assert_eq!(run(args, &Registry::builtin()).unwrap(), ExitCode::SUCCESS);
        let markdown = std::fs::read_to_string(dir.join("sweep.md")).unwrap();
        let rows = markdown.lines().filter(|l| l.starts_with("| ")).count();
        assert_eq!(rows, 1 + SWEEP_FRACTIONS.len() * 2, "{markdown}");
        assert!(markdown.contains("level 1: PSD σ 4 cm, compass σ 6°, wheel slip σ 0.12"));
        let csv = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
        assert_eq!(csv.lines().count(), 1 + SWEEP_FRACTIONS.len() * 2);
        let svg = std::fs::read_to_string(dir.join("sweep.svg")).unwrap();
        assert!(svg.starts_with("<svg"));
        std::fs::remove_dir_all(&dir).unwrap();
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
