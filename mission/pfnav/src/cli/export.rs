//! `pfnav export FILE --mcap OUT`: a run record as an MCAP file for Foxglove: the scene (walls,
//! obstacles, landmarks, path, robot), the robot frame's transform, the PSD rays as a laser
//! scan, events and restarts as log lines, each module's PF and TF, F*, G* and the command, on
//! the run's real time line, zstd-compressed, with the scenario attached.
//!
//! `pfnav export FILE --rosbag2 DIR`: the record as a ROS 2 bag (`ros2::bag`): `/cmd_vel`,
//! `/scan`, `/odom`, `/tf` every tick and `/pfnav/events`, in `DIR/metadata.yaml` and
//! `DIR/<name>_0.mcap`. Both options may be given: the record is read once for both.

use super::output::{self, Output, OutputDir};
use super::replay::{ending, next_entry, open_record};
use anyhow::Context;
use record::{McapExport, RecordEntry, RecordHeader};
use ros2::bag::{BagExport, BagSummary};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `pfnav export`.
#[derive(Debug, clap::Args)]
#[command(
    group = clap::ArgGroup::new("output").required(true).multiple(true).args(["mcap", "rosbag2"]),
    after_help = "Examples:\n  pfnav export run.pfrec --mcap run.mcap (then open run.mcap in \
                  Foxglove)\n  pfnav export run.pfrec --rosbag2 run_bag (then ros2 bag info \
                  run_bag, or ros2 bag play run_bag)"
)]
pub struct ExportArgs {
    /// The record (written by `pfnav run --record FILE`).
    pub file: PathBuf,
    /// Write an MCAP file here (Foxglove's schemas; open it in Foxglove with "Open local
    /// file"). It is replaced if it exists, once the export is whole (a failed export leaves
    /// it as it was), but never when it is the record itself, by any name.
    #[arg(long, value_name = "OUT")]
    pub mcap: Option<PathBuf>,
    /// Write a ROS 2 bag here, for `ros2 bag info`/`play` (Jazzy) and the `rosbags` reader: a
    /// directory of `metadata.yaml` and `DIR_0.mcap` (rosbag2's MCAP storage, CDR messages)
    /// with `/cmd_vel`, `/scan`, `/odom` and `/tf` every tick and `/pfnav/events` (one JSON
    /// object per mission event), on the run's time line. DIR must be new or an empty
    /// directory; the bag appears there only once whole.
    #[arg(long, value_name = "DIR")]
    pub rosbag2: Option<PathBuf>,
}

/// The MCAP export under way.
struct McapOut {
    output: Output,
    export: McapExport<BufWriter<File>>,
}

/// The bag export under way.
struct BagOut {
    dir: OutputDir,
    file_name: String,
    export: BagExport<BufWriter<File>>,
}

impl BagOut {
    fn start(path: &Path, header: &RecordHeader) -> anyhow::Result<Self> {
        let dir = OutputDir::create("--rosbag2", path)?;
        let file_name = ros2::bag::mcap_file_name(&dir.name());
        let writing = || format!("writing {}", dir.final_path(&file_name).display());
        let file = File::create_new(dir.write_path(&file_name)).with_context(writing)?;
        let export =
            BagExport::new(header, &file_name, BufWriter::new(file)).with_context(writing)?;
        Ok(Self {
            dir,
            file_name,
            export,
        })
    }

    fn entry(&mut self, entry: &RecordEntry) -> anyhow::Result<()> {
        let file_name = &self.file_name;
        self.export
            .entry(entry)
            .with_context(|| format!("writing {}", self.dir.final_path(file_name).display()))
    }

    /// Closes the MCAP file, writes `metadata.yaml` and puts the bag in place.
    fn finish(self) -> anyhow::Result<BagSummary> {
        let Self {
            dir,
            file_name,
            export,
        } = self;
        let writing = |name: &str| format!("writing {}", dir.final_path(name).display());
        let (summary, out) = export.finish().with_context(|| writing(&file_name))?;
        out.into_inner()
            .map_err(|error| error.into_error())
            .with_context(|| writing(&file_name))?;
        std::fs::write(dir.write_path("metadata.yaml"), summary.metadata_yaml())
            .with_context(|| writing("metadata.yaml"))?;
        dir.commit()?;
        Ok(summary)
    }
}

/// Runs `pfnav export`.
pub fn run(args: ExportArgs) -> anyhow::Result<ExitCode> {
    let mut outputs = Vec::new();
    if let Some(mcap) = &args.mcap {
        outputs.push(("--mcap", mcap.as_path()));
    }
    if let Some(dir) = &args.rosbag2 {
        outputs.push(("--rosbag2", dir.as_path()));
    }
    output::refuse_inputs("export", &[("the record", &args.file)], &outputs)?;
    let exporting = |path: &Path| format!("exporting to {}", path.display());
    let mut reader = open_record(&args.file)?;
    let mut mcap = match &args.mcap {
        Some(path) => {
            let output = Output::create(path)?;
            let export = McapExport::new(
                reader.format_version(),
                reader.header(),
                BufWriter::new(output.file()?),
            )
            .with_context(|| exporting(path))?;
            Some(McapOut { output, export })
        }
        None => None,
    };
    let mut bag = match &args.rosbag2 {
        Some(dir) => Some(BagOut::start(dir, reader.header())?),
        None => None,
    };
    // Entry by entry: the record is never held whole (a failure leaves an old --mcap whole and
    // no --rosbag2 directory).
    while let Some(entry) = next_entry(&mut reader, &args.file)? {
        if let (Some(out), Some(path)) = (&mut mcap, &args.mcap) {
            out.export.entry(&entry).with_context(|| exporting(path))?;
        }
        if let Some(bag) = &mut bag {
            bag.entry(&entry)?;
        }
    }
    ending(&reader, &args.file);
    let record_bytes = std::fs::metadata(&args.file).map_or(0, |m| m.len());
    if let (Some(McapOut { output, export }), Some(path)) = (mcap, &args.mcap) {
        let (stats, out) = export.finish().with_context(|| exporting(path))?;
        out.into_inner()
            .map_err(|error| error.into_error())
            .with_context(|| format!("writing {}", path.display()))?;
        output.commit()?;
        let mcap_bytes = std::fs::metadata(path).map_or(0, |m| m.len());
        println!(
            "wrote {} ticks and {} log lines to {} ({:.1} MB, from a record of {:.1} MB)",
            stats.ticks,
            stats.log_lines,
            path.display(),
            mcap_bytes as f64 / 1e6,
            record_bytes as f64 / 1e6
        );
        for topic in &stats.topics {
            println!("  {topic}");
        }
    }
    if let (Some(bag), Some(dir)) = (bag, &args.rosbag2) {
        let summary = bag.finish()?;
        let mcap_bytes = std::fs::metadata(dir.join(&summary.file_name)).map_or(0, |m| m.len());
        println!(
            "wrote a ROS 2 bag of {} ticks and {} events to {} ({}, {:.1} MB; {} messages over \
             {:.2} s)",
            summary.ticks,
            summary.events,
            dir.display(),
            summary.file_name,
            mcap_bytes as f64 / 1e6,
            summary.message_count(),
            summary.duration_ns() as f64 / 1e9
        );
        for topic in &summary.topics {
            println!(
                "  {:<15} {:<26} {} messages",
                topic.name, topic.type_name, topic.count
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
