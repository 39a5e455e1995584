//! `pfnav map` and `pfnav scenarios` (being built).

use std::process::ExitCode;

/// `pfnav map` subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum MapCommand {}

/// Arguments of `pfnav scenarios`.
#[derive(Debug, clap::Args)]
pub struct ScenariosArgs {}

/// Runs a `pfnav map` subcommand.
pub fn run(command: MapCommand) -> anyhow::Result<ExitCode> {
    match command {}
}

/// Runs `pfnav scenarios`.
pub fn scenarios(_args: ScenariosArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("pfnav scenarios is not built yet")
}
