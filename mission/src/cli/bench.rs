//! `pfnav bench` (being built).

use std::process::ExitCode;

/// Arguments of `pfnav bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {}

/// Arguments of the hidden peer process.
#[derive(Debug, clap::Args)]
pub struct BenchPeerArgs {}

/// Runs `pfnav bench`.
pub fn run(_args: BenchArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("pfnav bench is not built yet")
}

/// Runs the peer side of a measurement.
pub fn peer(_args: BenchPeerArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("pfnav bench peer is not built yet")
}
