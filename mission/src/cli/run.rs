//! `pfnav run`: one run of a scenario, in one process (`--in-process`) or as the real process set
//! over shared memory (`--lockstep`, `--realtime`).

use crate::engine::{self, RunMethod, RunOptions, RunSummary};
use crate::render::{self, Overlays, Trajectory};
use crate::scenario::{self, Scenario};
use anyhow::Context;
use driver_sim::Pose;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `pfnav run`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Exit status: 0 when the robot reached the goal, 1 when it did not, 2 on an error."
)]
pub struct RunArgs {
    /// A built-in scenario name (see `pfnav scenarios`) or a scenario file (.toml).
    #[arg(default_value = "corridor")]
    pub scenario: String,
    /// Run every part in this one process, in lockstep, as fast as possible: the reference run.
    #[arg(long)]
    pub in_process: bool,
    /// Decision making: pf (potential functions, BADD), pf-mom (PF with mean of maxima), pmf
    /// (fuzzy algebraic sum), pmf-or, pmf-limit, or sa (subsumption).
    #[arg(long, default_value = "pf")]
    pub method: RunMethod,
    /// Seed of every noise source (sensors, compass, start pose, wheel slip).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Draw the world, the landmarks and the robot's pose every 5 steps to this SVG file.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// Print the summary as one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Runs `pfnav run`.
pub fn run(args: RunArgs) -> anyhow::Result<ExitCode> {
    let scenario = scenario::load(&args.scenario)
        .with_context(|| format!("loading scenario {:?}", args.scenario))?;
    let options = RunOptions {
        method: args.method,
        seed: args.seed,
        keep_trajectory: args.svg.is_some(),
    };
    let (summary, trajectory) = engine::run(&scenario, options)
        .with_context(|| format!("starting a run of scenario {:?}", scenario.name))?;
    if let Some(path) = &args.svg {
        write_svg(path, &scenario, &summary, trajectory)?;
    }
    print_summary(&summary, args.json, "in-process lockstep")?;
    Ok(if summary.reached_goal {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// Writes the run's picture: the world and the pose every 5 steps (the paper's Figs. 12-14).
pub fn write_svg(
    path: &PathBuf,
    scenario: &Scenario,
    summary: &RunSummary,
    trajectory: Vec<Pose>,
) -> anyhow::Result<()> {
    let overlays = Overlays {
        title: Some(format!(
            "{} · {} · seed {} · {} steps{}",
            scenario.name,
            summary.method,
            summary.seed,
            summary.steps,
            if summary.reached_goal {
                ""
            } else {
                " (goal not reached)"
            }
        )),
        start: Some(scenario.start),
        path: scenario.path.clone(),
        trajectories: vec![Trajectory::new(summary.method, trajectory)],
    };
    std::fs::write(path, render::svg(&scenario.layout, &overlays))
        .with_context(|| format!("writing {}", path.display()))
}

/// Prints a run summary as a table or as JSON.
pub fn print_summary(summary: &RunSummary, json: bool, mode: &str) -> anyhow::Result<()> {
    if json {
        println!("{}", serde_json::to_string_pretty(summary)?);
        return Ok(());
    }
    let s = summary;
    println!("scenario            {}", s.scenario);
    println!("mode                {mode}");
    println!("method              {}", s.method);
    println!("seed                {}", s.seed);
    println!(
        "reached goal        {}",
        if s.reached_goal { "yes" } else { "no" }
    );
    println!(
        "steps               {} ({:.1} s of robot time)",
        s.steps,
        s.steps as f64 * frames::TICK_SECONDS
    );
    println!("collisions          {}", s.collisions);
    println!("path length         {:.2} m", s.path_length_cm / 100.0);
    println!("wrong corridors     {}", s.wrong_corridor_entries);
    println!("min clearance       {:.1} cm", s.min_clearance_cm);
    println!("landmarks visited   {}", s.landmarks_visited.join(" → "));
    println!("re-plans            {}", s.replans);
    println!("trajectory hash     {}", s.trajectory_hash);
    Ok(())
}
