//! `pfnav export FILE --mcap OUT`: a run record as an MCAP file for Foxglove: the scene (walls,
//! obstacles, landmarks, path, robot), the robot frame's transform, the PSD rays as a laser
//! scan, events and restarts as log lines, each module's PF and TF, F*, G* and the command, on
//! the run's real time line, zstd-compressed, with the scenario attached.

use super::output::{self, Output};
use super::replay::{ending, next_entry, open_record};
use anyhow::Context;
use record::McapExport;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `pfnav export`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Example: pfnav export run.pfrec --mcap run.mcap (then open run.mcap in Foxglove)"
)]
pub struct ExportArgs {
    /// The record (written by `pfnav run --record FILE`).
    pub file: PathBuf,
    /// Write an MCAP file here (Foxglove's schemas; open it in Foxglove with "Open local
    /// file"). It is replaced if it exists, once the export is whole (a failed export leaves
    /// it as it was), but never when it is the record itself, by any name.
    #[arg(long, value_name = "OUT")]
    pub mcap: PathBuf,
}

/// Runs `pfnav export`.
pub fn run(args: ExportArgs) -> anyhow::Result<ExitCode> {
    output::refuse_inputs(
        "export",
        &[("the record", &args.file)],
        &[("--mcap", &args.mcap)],
    )?;
    let exporting = || format!("exporting to {}", args.mcap.display());
    let mut reader = open_record(&args.file)?;
    let output = Output::create(&args.mcap)?;
    let mut export = McapExport::new(
        reader.format_version(),
        reader.header(),
        std::io::BufWriter::new(output.file()?),
    )
    .with_context(exporting)?;
    // Entry by entry: the record is never held whole (a failure leaves an old --mcap whole).
    while let Some(entry) = next_entry(&mut reader, &args.file)? {
        export.entry(&entry).with_context(exporting)?;
    }
    ending(&reader, &args.file);
    let (stats, out) = export.finish().with_context(exporting)?;
    out.into_inner()
        .map_err(|error| error.into_error())
        .with_context(|| format!("writing {}", args.mcap.display()))?;
    output.commit()?;
    let record_bytes = std::fs::metadata(&args.file).map_or(0, |m| m.len());
    let mcap_bytes = std::fs::metadata(&args.mcap).map_or(0, |m| m.len());
    println!(
        "wrote {} ticks and {} log lines to {} ({:.1} MB, from a record of {:.1} MB)",
        stats.ticks,
        stats.log_lines,
        args.mcap.display(),
        mcap_bytes as f64 / 1e6,
        record_bytes as f64 / 1e6
    );
    for topic in &stats.topics {
        println!("  {topic}");
    }
    Ok(ExitCode::SUCCESS)
}
