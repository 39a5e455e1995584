//! `pfnav stop [RUN]`: ends a running system as Ctrl-C would. It asks the run's supervisor over
//! the run's control topic (a stop request); the supervisor stops its own processes, removes the
//! run's shared memory and prints its summary, which says the run was stopped. This command
//! signals no process; it returns once the supervisor has stopped every process and left the
//! run.

use std::process::ExitCode;

/// Arguments of `pfnav stop`.
#[derive(Debug, clap::Args)]
#[command(after_help = "Example: pfnav stop (the only run going), pfnav stop ID")]
pub struct StopArgs {
    /// The run to stop (as printed by `pfnav run` and `pfnav ps`); needed when several runs are
    /// going.
    pub run: Option<String>,
}

/// Runs `pfnav stop`.
pub fn run(args: StopArgs) -> anyhow::Result<ExitCode> {
    let run = launch::control::request_stop(args.run.as_deref())?;
    println!("stopped run {run}: its supervisor stopped every process and left the run");
    Ok(ExitCode::SUCCESS)
}
