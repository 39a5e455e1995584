//! `pfnav inspect FILE`: a run record's summary (scenario, duration, restarts, switches,
//! deadline misses, events, whether it is whole).

use super::replay::{ending, next_entry, open_record};
use record::Inspector;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `pfnav inspect`.
#[derive(Debug, clap::Args)]
#[command(after_help = "Example: pfnav inspect run.pfrec --json")]
pub struct InspectArgs {
    /// The record (written by `pfnav run --record FILE`).
    pub file: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `pfnav inspect`.
pub fn run(args: InspectArgs) -> anyhow::Result<ExitCode> {
    // Entry by entry: what is held is the summary, not the record.
    let mut reader = open_record(&args.file)?;
    let mut inspector = Inspector::new(reader.format_version(), reader.header());
    while let Some(entry) = next_entry(&mut reader, &args.file)? {
        inspector.entry(&entry);
    }
    let s = inspector.finish(ending(&reader, &args.file));
    if args.json {
        println!("{}", serde_json::to_string_pretty(&s)?);
        return Ok(ExitCode::SUCCESS);
    }
    println!(
        "record              {} (format {}, pfnav {})",
        args.file.display(),
        s.format_version,
        s.pfnav_version
    );
    println!("scenario            {} ({})", s.scenario, s.scenario_spec);
    println!("mode                {}", s.mode);
    println!("method              {}", s.method);
    println!("seed                {}", s.seed);
    println!("directions          {}", s.directions);
    println!("tick                {} ms", s.tick_ms);
    match s.tick_range {
        Some((first, last)) => println!(
            "ticks               {} (ticks {first}..={last}, {:.2} s of robot time)",
            s.ticks, s.duration_s
        ),
        None => println!("ticks               0"),
    }
    let by_process: Vec<String> = s
        .restarts_by_process
        .iter()
        .map(|(name, n)| format!("{name} {n}"))
        .collect();
    if by_process.is_empty() {
        println!("restarts            {}", s.restarts);
    } else {
        println!(
            "restarts            {} ({})",
            s.restarts,
            by_process.join(", ")
        );
    }
    println!("switches            {}", s.switches);
    println!("deadline misses     {}", s.deadline_misses);
    println!("stale ticks         {}", s.stale_ticks);
    println!("fail-safe ticks     {}", s.fail_safe_ticks);
    println!("dropped entries     {}", s.dropped_entries);
    if let Some(goal) = s.reached_goal {
        println!("reached goal        {}", if goal { "yes" } else { "no" });
    }
    if let Some(hash) = &s.trajectory_hash {
        println!("trajectory hash     {hash}");
    }
    println!("record              {}", s.ending);
    if s.gap_count > 0 {
        println!(
            "missing ticks       {} in {} gap(s)",
            s.missing_ticks, s.gap_count
        );
    }
    println!("events              {}", s.event_count);
    for e in &s.events {
        println!(
            "  tick {:>6}  {:<8} landmark {}  {} → {}",
            e.tick, e.event, e.landmark, e.from, e.to
        );
    }
    let unlisted = s.event_count - s.events.len() as u64;
    if unlisted > 0 {
        println!("  and {unlisted} more events, not listed");
    }
    Ok(ExitCode::SUCCESS)
}
