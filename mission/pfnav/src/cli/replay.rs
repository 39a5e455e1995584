//! `pfnav replay FILE`: compose every tick of a run record again from the frames the composer
//! read and, with `--verify`, check that each command comes out bit for bit the same; `--svg`
//! redraws the recorded trajectory.

use super::output;
use anyhow::Context;
use driver_sim::Pose;
use map::render::{self, Overlays, Trajectory};
use map::scenario::{self, Scenario};
use record::{Ending, Reader, RecordEntry, RecordHeader, Replayer};
use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `pfnav replay`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Example: pfnav replay run.pfrec --verify --svg run.svg\n\nExit status: 0 when replayed (and, with --verify, every command matched), 1 when \
                  --verify found a mismatch, 2 on an error."
)]
pub struct ReplayArgs {
    /// The record (written by `pfnav run --record FILE`).
    pub file: PathBuf,
    /// Compare every replayed command with the recorded one, bit for bit.
    #[arg(long)]
    pub verify: bool,
    /// Print one JSON object (ticks, mismatches, first_mismatch) instead of text.
    #[arg(long)]
    pub json: bool,
    /// Draw the recorded trajectory over the scenario's map to this SVG file.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
}

/// A record being read, entry by entry (see [`record::Reader::open`]: what is not a regular
/// file is refused before it is opened, and one frame at a time is held, whatever the file's
/// length).
pub type RecordReader = Reader<BufReader<File>>;

/// Opens the record at `path` and reads its header.
pub fn open_record(path: &Path) -> anyhow::Result<RecordReader> {
    Reader::open(path).with_context(|| format!("reading record {}", path.display()))
}

/// The next entry of the record at `path`; `None` at its end, whole or cut.
pub fn next_entry(reader: &mut RecordReader, path: &Path) -> anyhow::Result<Option<RecordEntry>> {
    reader
        .next_entry()
        .with_context(|| format!("reading record {}", path.display()))
}

/// How the record `reader` has read to its end ended; a note on stderr says when it was cut.
pub fn ending(reader: &RecordReader, path: &Path) -> Ending {
    let ending = reader
        .ending()
        .expect("the reader has read to the end of the record");
    if !ending.is_complete() {
        eprintln!("pfnav: note: {}: record {ending}", path.display());
    }
    ending
}

/// Runs `pfnav replay`.
pub fn run(args: ReplayArgs) -> anyhow::Result<ExitCode> {
    let mut reader = open_record(&args.file)?;
    let header = reader.header().clone();
    // The picture is drawn over the scenario the record names: it is read too.
    let scenario_files = if args.svg.is_some() {
        output::scenario_files(&header.scenario_spec)
    } else {
        Vec::new()
    };
    let mut inputs = vec![("the record", args.file.as_path())];
    inputs.extend(
        scenario_files
            .iter()
            .map(|file| ("the record's scenario file", file.as_path())),
    );
    let outputs: Vec<(&str, &Path)> = args.svg.iter().map(|p| ("--svg", p.as_path())).collect();
    output::refuse_inputs("replay", &inputs, &outputs)?;
    let scenario = match &args.svg {
        Some(_) => Some(scenario::load(&header.scenario_spec).with_context(|| {
            format!(
                "loading scenario {:?} of the record to draw it",
                header.scenario_spec
            )
        })?),
        None => None,
    };
    let mut replayer =
        Replayer::new(&header).with_context(|| format!("replaying {}", args.file.display()))?;
    let mut ticks = 0u64;
    let mut poses = Vec::new();
    while let Some(entry) = next_entry(&mut reader, &args.file)? {
        replayer.entry(&entry);
        if let RecordEntry::Tick(tick) = &entry {
            ticks += 1;
            if let (Some(_), Some(p)) = (&scenario, tick.pose) {
                poses.push(Pose::new(p.x_cm, p.y_cm, p.heading_rad));
            }
        }
    }
    let ending = ending(&reader, &args.file);
    let report = replayer.finish();
    if let (Some(path), Some(scenario)) = (&args.svg, &scenario) {
        write_svg(path, &header, scenario, poses, ticks)?;
    }
    if args.json {
        let mut value = serde_json::to_value(&report)?;
        if !args.verify {
            value["mismatches"] = serde_json::Value::Null;
            value["first_mismatch"] = serde_json::Value::Null;
        }
        value["verified"] = serde_json::Value::Bool(args.verify);
        value["complete"] = serde_json::Value::Bool(ending.is_complete());
        println!("{}", serde_json::to_string_pretty(&value)?);
    } else {
        println!("ticks               {}", report.ticks);
        if report.skipped_ticks > 0 {
            println!(
                "dropped ticks       {} (composed and skipped)",
                report.skipped_ticks
            );
        }
        if args.verify {
            println!("mismatches          {}", report.mismatches);
            if let Some(m) = &report.first_mismatch {
                println!(
                    "first mismatch      tick {}: {}",
                    m.tick,
                    m.fields.join(", ")
                );
                println!("  recorded          {:?}", m.recorded);
                println!("  replayed          {:?}", m.replayed);
            }
        }
    }
    Ok(if args.verify && report.mismatches > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// Draws the record's poses over its scenario's map.
fn write_svg(
    path: &Path,
    header: &RecordHeader,
    scenario: &Scenario,
    poses: Vec<Pose>,
    ticks: u64,
) -> anyhow::Result<()> {
    if poses.is_empty() {
        eprintln!("pfnav: note: the record holds no pose: the picture shows the map only");
    }
    let overlays = Overlays {
        title: Some(format!(
            "{} · {} · seed {} · replay of {ticks} ticks",
            header.scenario_name, header.method, header.seed,
        )),
        start: Some(scenario.start),
        path: scenario.path.clone(),
        trajectories: vec![Trajectory::new(header.method.clone(), poses)],
    };
    output::write(path, render::svg(&scenario.layout, &overlays).as_bytes())
}
