//! `pfnav run` (being built).

use std::process::ExitCode;

/// Arguments of `pfnav run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {}

/// Runs `pfnav run`.
pub fn run(_args: RunArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("pfnav run is not built yet")
}
