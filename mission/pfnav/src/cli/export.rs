//! `pfnav export FILE --mcap OUT`: a run record as an MCAP file for robotics viewers
//! (Foxglove): sensors, each module's PF/TF, commands, the active set, mission events, pose.

use super::replay::read_record;
use anyhow::Context;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `pfnav export`.
#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// The record (written by `pfnav run --record FILE`).
    pub file: PathBuf,
    /// Write an MCAP file here (JSON messages on JSON-schema'd channels).
    #[arg(long, value_name = "OUT")]
    pub mcap: PathBuf,
}

/// Runs `pfnav export`.
pub fn run(args: ExportArgs) -> anyhow::Result<ExitCode> {
    let record = read_record(&args.file)?;
    let file = std::fs::File::create(&args.mcap)
        .with_context(|| format!("creating {}", args.mcap.display()))?;
    let stats = record::export_mcap(&record, std::io::BufWriter::new(file))
        .with_context(|| format!("exporting to {}", args.mcap.display()))?;
    println!(
        "wrote {} messages on {} channels to {}",
        stats.messages,
        stats.per_topic.len(),
        args.mcap.display()
    );
    for (topic, count) in &stats.per_topic {
        println!("  {topic:<20} {count}");
    }
    Ok(ExitCode::SUCCESS)
}
