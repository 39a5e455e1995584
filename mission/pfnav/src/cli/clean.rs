//! `pfnav clean`: removes what runs of this user left in shared memory when they could not
//! remove it themselves (the whole run killed at once, the machine's crash). Every run start does
//! the same; this is for when no run is to be started. Runs whose supervisor is alive are left
//! alone, and so is every other user's.

use std::process::ExitCode;

/// Arguments of `pfnav clean`.
#[derive(Debug, clap::Args)]
#[command(after_help = "Example: pfnav clean --dry-run")]
pub struct CleanArgs {
    /// List the dead runs and their files without removing anything.
    #[arg(long)]
    pub dry_run: bool,
}

/// Runs `pfnav clean`.
pub fn run(args: CleanArgs) -> anyhow::Result<ExitCode> {
    let dead = launch::runs::dead_runs();
    let live = launch::runs::live_runs();
    if dead.is_empty() {
        println!("nothing to clean: no run of yours left files behind");
    }
    let mut failed = false;
    for run in &dead {
        let files = ipc::run_files(run).len();
        if args.dry_run {
            println!("would remove run {run}: {files} files");
            continue;
        }
        match ipc::remove_run_resources(run) {
            Ok(removed) => println!("removed run {run}: {} files", removed.files),
            Err(error) => {
                eprintln!("pfnav: cannot remove run {run}: {error}");
                failed = true;
            }
        }
    }
    for run in &live {
        println!("kept run {run}: its supervisor is running (pfnav stop {run} ends it)");
    }
    Ok(if failed {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}
