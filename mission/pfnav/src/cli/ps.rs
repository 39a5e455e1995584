//! `pfnav ps`: the runs of this user on this machine and, per process, its pid, generation,
//! state, restarts, ticks, deadline misses and worst lateness, as the processes themselves
//! report them (their status frames), joined by pid with iceoryx2's list of the run's live
//! nodes; and each run's mission state and tick. Nothing is read from `/proc`.

use launch::introspect::{self, Observer, RunSnapshot, STATUS_WINDOW};
use std::process::ExitCode;

/// Arguments of `pfnav ps`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Example: pfnav ps --json

Columns: gen is the process's generation (0 at the start, +1 on every restart, so it is also
its restart count); ticks, misses (deadline misses, real time) and worst late (its worst
wake-up lateness against the tick grid) count the current generation. A state of `silent`
means it has not reported for 1 s (every process reports at least every 100 ms).")]
pub struct PsArgs {
    /// Only this run (as printed by `pfnav run`); default: every run going.
    #[arg(long)]
    pub run: Option<String>,
    /// Print JSON: an array with one object per run.
    #[arg(long)]
    pub json: bool,
}

/// Runs `pfnav ps`.
pub fn run(args: PsArgs) -> anyhow::Result<ExitCode> {
    let runs = match &args.run {
        Some(_) => vec![introspect::choose(args.run.as_deref())?],
        None => launch::runs::live_runs(),
    };
    let mut snapshots = Vec::new();
    for run in &runs {
        let mut observer = Observer::open(run)?;
        snapshots.push(observer.listen(STATUS_WINDOW)?);
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&snapshots)?);
        return Ok(ExitCode::SUCCESS);
    }
    if snapshots.is_empty() {
        println!("no run is going (no live supervisor of yours)");
    }
    for (i, snapshot) in snapshots.iter().enumerate() {
        if i > 0 {
            println!();
        }
        print!("{}", table(snapshot));
    }
    Ok(ExitCode::SUCCESS)
}

/// One run as `pfnav ps` prints it: a line for the run, then a row per process.
pub fn table(s: &RunSnapshot) -> String {
    let mut out = format!(
        "run {}  {}  leg {}  tick {}{}\n",
        s.run,
        s.mission.state.unwrap_or("(no mission state yet)"),
        s.mission
            .leg
            .as_ref()
            .map_or("-".to_owned(), |(from, to)| format!("{from}→{to}")),
        s.mission.tick.map_or("-".to_owned(), |t| t.to_string()),
        if s.mission.finished { "  finished" } else { "" }
    );
    out.push_str(
        "process     pid       gen  state      ticks    misses   worst late   faults  last report\n",
    );
    for p in &s.processes {
        let reported = p.last_report_ms.is_some();
        let counter = |value: u64| {
            if reported {
                value.to_string()
            } else {
                "-".to_owned()
            }
        };
        out.push_str(&format!(
            "{:<10} {:>7} {:>6}  {:<8} {:>7} {:>9} {:>9}  {:>7}  {}\n",
            p.name,
            p.pid,
            p.generation,
            p.state,
            counter(p.ticks),
            counter(p.deadline_misses),
            if reported {
                format!("{:.2} ms", p.max_lateness_ms)
            } else {
                "-".to_owned()
            },
            counter(p.faults),
            p.last_report_ms
                .map_or("-".to_owned(), |ms| format!("{ms:.0} ms ago")),
        ));
    }
    out
}
