//! The janitor of a run: a small process the supervisor starts first, which removes the run's
//! shared memory and iceoryx2 files when the supervisor dies without doing so (kill -9, a crash),
//! so that nothing of the run is left behind until the next run of the user happens to clean it.
//!
//! It holds no iceoryx2 node and no descriptor of the run (its standard streams are null): it
//! only waits for its parent, the supervisor, to go (its parent pid changes), then for the run's
//! processes, which die of their parent-death signal, and removes the run's files by name
//! ([`ipc::remove_run_resources`]), giving up after [`JANITOR_PATIENCE`]. When the supervisor
//! ends normally it has removed the files itself, and the janitor finds nothing to do.

use ipc::{CleanupError, RunId};
use std::process::{Command, ExitCode, Stdio};
use std::time::{Duration, Instant};

/// How long the janitor waits for the run's processes to end once the supervisor is gone.
pub const JANITOR_PATIENCE: Duration = Duration::from_secs(2);

/// How often the janitor looks whether its parent is still the supervisor.
const PARENT_POLL: Duration = Duration::from_millis(50);

/// `pfnav janitor`: arguments of the internal command.
#[derive(Debug, clap::Args)]
pub struct JanitorArgs {
    /// The run whose files to remove.
    #[arg(long)]
    pub run: String,
    /// The supervisor's pid: the janitor acts once its parent is no longer this process.
    #[arg(long)]
    pub supervisor: i32,
}

/// Starts the janitor of `run`, a child of this process (the supervisor), before the run has
/// any file or descriptor to inherit. A janitor that cannot start is said and the run goes on:
/// the next run of the user cleans up after a crash as before.
pub fn start(run: &RunId) {
    let started = std::env::current_exe().and_then(|exe| {
        Command::new(exe)
            .arg("janitor")
            .arg("--run")
            .arg(run.as_str())
            .arg("--supervisor")
            .arg(std::process::id().to_string())
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
    });
    if let Err(error) = started {
        tracing::warn!(%error, "cannot start the run's janitor: a crash leaves its files until the next run");
    }
}

/// The janitor's life: wait for the supervisor to go, then remove what is left of the run.
pub fn main(args: JanitorArgs) -> anyhow::Result<ExitCode> {
    let run = RunId::new(&args.run).map_err(|e| anyhow::anyhow!("--run {}: {e}", args.run))?;
    // SAFETY: getppid has no preconditions and cannot fail.
    while unsafe { libc::getppid() } == args.supervisor {
        std::thread::sleep(PARENT_POLL);
    }
    let deadline = Instant::now() + JANITOR_PATIENCE;
    loop {
        match ipc::remove_run_resources(&run) {
            Err(CleanupError::RunStillAlive { .. }) if Instant::now() < deadline => {
                std::thread::sleep(Duration::from_millis(20));
            }
            Ok(_) => return Ok(ExitCode::SUCCESS),
            Err(_) => return Ok(ExitCode::from(1)),
        }
    }
}
