//! `pfnav restart PROCESS`: hot-restarts one process of a running system, for example after
//! rebuilding it. It asks the run's supervisor over the run's restart topic; the supervisor ends
//! its own child (one it has not reaped, so the pid cannot belong to anyone else), cleans its
//! shared-memory ports and starts the next generation, which gets the mission back from it. The
//! robot stays safe meanwhile (Avoid gone: no forward motion). This command signals no process.

use std::process::ExitCode;

/// Arguments of `pfnav restart`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Example: pfnav restart avoid (the only run going), pfnav restart composer --run ID"
)]
pub struct RestartArgs {
    /// The process to restart, by its launch name (built in: avoid, compass, mapnavi, composer).
    pub process: String,
    /// The run it belongs to (as printed by `pfnav run` and `pfnav ps`); needed when several
    /// runs are going. `--run-id` is the same.
    #[arg(long = "run", visible_alias = "run-id")]
    pub run: Option<String>,
}

/// Runs `pfnav restart`.
pub fn run(args: RestartArgs) -> anyhow::Result<ExitCode> {
    let done = launch::control::request_restart(args.run.as_deref(), &args.process)?;
    println!(
        "restarted {} of run {}: pid {} ended, pid {} started (generation {})",
        done.name, done.run, done.old_pid, done.new_pid, done.generation
    );
    Ok(ExitCode::SUCCESS)
}
