//! `pfnav compose` (being built).

use std::process::ExitCode;

/// Arguments of `pfnav compose`.
#[derive(Debug, clap::Args)]
pub struct ComposeArgs {}

/// Runs `pfnav compose`.
pub fn run(_args: ComposeArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("pfnav compose is not built yet")
}
