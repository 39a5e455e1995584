//! `pfnav replay FILE`: compose every tick of a run record again from the frames the composer
//! read and, with `--verify`, check that each command comes out bit for bit the same; `--svg`
//! redraws the recorded trajectory.

use anyhow::Context;
use driver_sim::Pose;
use map::render::{self, Overlays, Trajectory};
use map::scenario;
use record::Record;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `pfnav replay`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Exit status: 0 when replayed (and, with --verify, every command matched), 1 when \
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

/// Reads the record at `path`; a record cut short is read up to its last whole entry, and a
/// note on stderr says so.
pub fn read_record(path: &Path) -> anyhow::Result<Record> {
    let record =
        Record::read(path).with_context(|| format!("reading record {}", path.display()))?;
    if !record.ending.is_complete() {
        eprintln!("pfnav: note: {}: record {}", path.display(), record.ending);
    }
    Ok(record)
}

/// Runs `pfnav replay`.
pub fn run(args: ReplayArgs) -> anyhow::Result<ExitCode> {
    let record = read_record(&args.file)?;
    let report =
        record::replay(&record).with_context(|| format!("replaying {}", args.file.display()))?;
    if let Some(path) = &args.svg {
        write_svg(path, &record)?;
    }
    if args.json {
        let mut value = serde_json::to_value(&report)?;
        if !args.verify {
            value["mismatches"] = serde_json::Value::Null;
            value["first_mismatch"] = serde_json::Value::Null;
        }
        value["verified"] = serde_json::Value::Bool(args.verify);
        value["complete"] = serde_json::Value::Bool(record.ending.is_complete());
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
fn write_svg(path: &Path, record: &Record) -> anyhow::Result<()> {
    let header = &record.header;
    let scenario = scenario::load(&header.scenario_spec).with_context(|| {
        format!(
            "loading scenario {:?} of the record to draw it",
            header.scenario_spec
        )
    })?;
    let poses: Vec<Pose> = record
        .ticks()
        .filter_map(|tick| tick.pose)
        .map(|p| Pose::new(p.x_cm, p.y_cm, p.heading_rad))
        .collect();
    if poses.is_empty() {
        eprintln!("pfnav: note: the record holds no pose: the picture shows the map only");
    }
    let overlays = Overlays {
        title: Some(format!(
            "{} · {} · seed {} · replay of {} ticks",
            header.scenario_name,
            header.method,
            header.seed,
            record.ticks().count()
        )),
        start: Some(scenario.start),
        path: scenario.path.clone(),
        trajectories: vec![Trajectory::new(header.method.clone(), poses)],
    };
    std::fs::write(path, render::svg(&scenario.layout, &overlays))
        .with_context(|| format!("writing {}", path.display()))
}
