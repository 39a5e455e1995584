//! The `pfnav` command line: one module per subcommand.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod bench;
mod clean;
mod compose;
mod experiment;
mod export;
mod generate;
mod inspect;
mod live;
mod live_ros2;
mod logs;
mod map;
mod output;
mod ps;
mod replay;
pub mod restart;
mod run;
mod soak;
mod stop;
mod top;
mod topic;

/// pfnav: a multi-process robot runtime that composes behaviour modules as potential functions
/// (Oikawa et al., 2007).
#[derive(Debug, Parser)]
#[command(
    name = "pfnav",
    version,
    about = "pfnav drives a mobile robot through corridors. Each behaviour (Avoid, Compass, \
             MapNavi) is a process of its own; a real-time composer combines their wishes as \
             potential functions (Oikawa et al., 2007) into one motor command every 50 ms. Draw \
             a corridor map as plain text and run the robot in it, record and replay a run, \
             watch it live, compare the decision methods, measure the runtime.",
    long_about = None,
    after_help = "\
Examples:
  pfnav run                                the default scenario, as the real process set
  pfnav run corridor --in-process --svg r.svg   the same in one process, and its picture
  pfnav map check my-world.toml            check a map you drew (README: Drawing a map)
  pfnav experiment corridor --trials 20    the paper's comparison of the methods
  pfnav ps / pfnav top                     watch a run going, from another terminal
  pfnav gen python > examples/python/pfnav/frames.py   regenerate the Python kit's frames"
)]
struct Cli {
    /// More log: -v debug, -vv trace (default info). A process run logs to its own directory,
    /// one file per process: see `pfnav logs`. RUST_LOG's directives apply too.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
    /// Less log: errors only.
    #[arg(short, long, action = clap::ArgAction::Count, global = true, conflicts_with = "verbose")]
    quiet: u8,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Compose module PFs and TFs by hand and show every stage (F, F̄, F*, G*, θ, φ).
    Compose(compose::ComposeArgs),
    /// Check or render a map drawing or scenario, or make a random one.
    #[command(
        subcommand,
        after_help = "Example: pfnav map check my-world.toml; pfnav map render corridor --svg m.svg"
    )]
    Map(map::MapCommand),
    /// List the built-in scenarios.
    Scenarios(map::ScenariosArgs),
    /// Run a scenario (in one process with --in-process).
    Run(run::RunArgs),
    /// Run the paper's experiment: every method on the same seeded trials, Table 5 and t-tests.
    Experiment(experiment::ExperimentArgs),
    /// Measure latency, jitter, throughput and restart time against baselines in the same run.
    Bench(bench::BenchArgs),
    /// Compose a run record again; with --verify, check every command bit for bit.
    Replay(replay::ReplayArgs),
    /// Summarise a run record: scenario, duration, restarts, switches, deadline misses.
    Inspect(inspect::InspectArgs),
    /// Export a run record for robotics viewers (MCAP for Foxglove) or as a ROS 2 bag.
    Export(export::ExportArgs),
    /// Hot-restart one process (avoid, compass, mapnavi, composer) of a running system, through
    /// its supervisor.
    Restart(restart::RestartArgs),
    /// Show the logs of a process run (one file per process), merged or one, or follow them.
    Logs(logs::LogsArgs),
    /// End a running system as Ctrl-C would, through its supervisor.
    Stop(stop::StopArgs),
    /// Real-time missions back to back under random kills: restarts, safety, goals, growth.
    Soak(soak::SoakArgs),
    /// Remove what runs of yours left in shared memory after a crash (runs going are kept).
    Clean(clean::CleanArgs),
    /// The runs going and their processes: pid, generation, state, ticks, misses, lateness.
    Ps(ps::PsArgs),
    /// A running system's topics: list them, echo their frames, measure their rate.
    Topic(topic::TopicArgs),
    /// A live terminal view of a run: processes, mission, command, each module's PF.
    Top(top::TopArgs),
    /// Print a file generated from the Rust declarations (the Python kit's frames and flags).
    Gen(generate::GenArgs),
    /// Internal: one process of a run, started by the supervisor.
    #[command(hide = true)]
    Node(launch::node::NodeArgs),
    /// Internal: the peer process of a `pfnav bench` measurement.
    #[command(hide = true)]
    BenchPeer(bench::BenchPeerArgs),
    /// Internal: removes a run's files when its supervisor dies without doing so.
    #[command(hide = true)]
    Janitor(launch::janitor::JanitorArgs),
}

/// Parses the command line, runs the subcommand, and turns an error into a message and exit 2.
pub fn main() -> ExitCode {
    main_with(mission::registry::Registry::builtin())
}

/// [`main`] for a program that knows more modules than the built-in ones: `registry` builds the
/// modules a scenario names (`[[mission.modules]]`) in every subcommand that builds modules: an
/// in-process run (`run --in-process`), `experiment`, and the module processes of a process run
/// (every process of a run is this same program). A new Rust module is one file and one line
/// here (a plug-in reaches it as `pfnav_sdk::main_with`): see `examples/wall-follow`.
pub fn main_with(registry: mission::registry::Registry) -> ExitCode {
    let cli = Cli::parse();
    launch::logs::init(cli.verbose, cli.quiet);
    let result = match cli.command {
        Command::Compose(args) => compose::run(args),
        Command::Map(command) => map::run(command),
        Command::Scenarios(args) => map::scenarios(args),
        Command::Run(args) => run::run(args, &registry),
        Command::Experiment(args) => experiment::run(args, &registry),
        Command::Node(args) => launch::node::main_with(args, &registry),
        Command::Restart(args) => restart::run(args),
        Command::Logs(args) => logs::run(args),
        Command::Stop(args) => stop::run(args),
        Command::Clean(args) => clean::run(args),
        Command::Soak(args) => soak::run(args),
        Command::Ps(args) => ps::run(args),
        Command::Topic(args) => topic::run(args),
        Command::Top(args) => top::run(args),
        Command::Gen(args) => generate::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Replay(args) => replay::run(args),
        Command::Inspect(args) => inspect::run(args),
        Command::Export(args) => export::run(args),
        Command::BenchPeer(args) => bench::peer(args),
        Command::Janitor(args) => launch::janitor::main(args),
    };
    match result {
        Ok(code) => code,
        Err(error) => {
            eprintln!("pfnav: error: {}", error_text(&error));
            ExitCode::from(2)
        }
    }
}

/// An error and its causes on one line, each said once: what was being done, then why. A
/// cause whose text the line already holds is left out: a library error that shows its cause
/// in its own message and also returns it as its `source()` (thiserror's `{0}` beside
/// `#[from]`) would otherwise print it two or three times.
pub fn error_text(error: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in error.chain() {
        let cause = cause.to_string();
        if text.contains(&cause) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&cause);
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, thiserror::Error)]
    #[error("7 directions is not supported")]
    struct Grid;

    /// Shows its cause and returns it as its source, as `#[from]` with `{0}` does.
    #[derive(Debug, thiserror::Error)]
    #[error("robot.directions: {0}")]
    struct Plant(#[from] Grid);

    #[derive(Debug, thiserror::Error)]
    #[error("the simulator refused the scenario: {0}")]
    struct Engine(#[from] Plant);

    /// Each error chain and the one line it prints.
    #[test]
    fn every_cause_of_an_error_is_printed_once() {
        let nested = anyhow::Error::new(Engine(Plant(Grid))).context("starting a run of small");
        let cases = [
            (
                nested,
                "starting a run of small: the simulator refused the scenario: robot.directions: \
                 7 directions is not supported",
            ),
            (
                anyhow::Error::new(Grid).context("loading x.toml"),
                "loading x.toml: 7 directions is not supported",
            ),
            (
                anyhow::anyhow!("x.toml: path: is empty"),
                "x.toml: path: is empty",
            ),
        ];
        for (error, expected) in cases {
            assert_eq!(error_text(&error), expected);
        }
    }
}
