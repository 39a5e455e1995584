//! `pfnav export FILE --mcap OUT`: a run record as an MCAP file for Foxglove: the scene (walls,
//! obstacles, landmarks, path, robot), the robot frame's transform, the PSD rays as a laser
//! scan, events and restarts as log lines, each module's PF and TF, F*, G* and the command, on
//! the run's real time line, zstd-compressed, with the scenario attached.

use super::replay::read_record;
use anyhow::{Context, bail};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `pfnav export`.
#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// The record (written by `pfnav run --record FILE`).
    pub file: PathBuf,
    /// Write an MCAP file here (Foxglove's schemas; open it in Foxglove with "Open local
    /// file"). It is replaced if it exists, but never when it is the record itself.
    #[arg(long, value_name = "OUT")]
    pub mcap: PathBuf,
}

/// Runs `pfnav export`.
pub fn run(args: ExportArgs) -> anyhow::Result<ExitCode> {
    refuse_same_file(&args.file, &args.mcap)?;
    let record = read_record(&args.file)?;
    let file = std::fs::File::create(&args.mcap)
        .with_context(|| format!("creating {}", args.mcap.display()))?;
    let (stats, out) = record::export_mcap(&record, std::io::BufWriter::new(file))
        .with_context(|| format!("exporting to {}", args.mcap.display()))?;
    let file = out
        .into_inner()
        .map_err(|error| error.into_error())
        .with_context(|| format!("writing {}", args.mcap.display()))?;
    file.sync_all()
        .with_context(|| format!("writing {}", args.mcap.display()))?;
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
    for topic in record::topics_for(&record) {
        println!("  {topic}");
    }
    Ok(ExitCode::SUCCESS)
}

/// Refuses to write the export over the record it reads (the same file by any name).
fn refuse_same_file(input: &Path, output: &Path) -> anyhow::Result<()> {
    let same = match (std::fs::canonicalize(input), std::fs::canonicalize(output)) {
        (Ok(a), Ok(b)) => a == b,
        // The output does not exist yet: it cannot be the input.
        _ => false,
    };
    if same {
        bail!(
            "refusing to export {} over itself: give --mcap another file",
            input.display()
        );
    }
    Ok(())
}
