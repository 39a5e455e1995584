//! `pfnav topic list | echo TOPIC | hz TOPIC`: a running system's topics, as `ros2 topic` shows
//! a ROS graph's. `list` reads iceoryx2's list of the run's services (each topic with its frame
//! type); `echo` prints decoded frames one per line (or JSON); `hz` prints the rate at which
//! frames arrive, once a second. The subscriber has the run's one QoS (latest frame only, safe
//! overflow): watching never slows the run; a frame replaced before it was taken is lost to us,
//! and `hz` counts those (`missed`, from the frames' sequence numbers).

use anyhow::bail;
use launch::introspect::{self, RateWindow, WatchEnd};
use std::process::ExitCode;
use std::time::Duration;

/// Arguments of `pfnav topic`.
#[derive(Debug, clap::Args)]
#[command(after_help = "Example: pfnav topic list, then pfnav topic echo avoid")]
pub struct TopicArgs {
    #[command(subcommand)]
    command: TopicCommand,
}

#[derive(Debug, clap::Subcommand)]
enum TopicCommand {
    /// The run's topics and the frame type each carries.
    List(ListArgs),
    /// Print the frames of TOPIC as they arrive, one per line.
    Echo(EchoArgs),
    /// Print the rate of TOPIC once a second: frames per second, min/max/mean period and jitter.
    Hz(HzArgs),
}

/// Which run.
#[derive(Debug, clap::Args)]
struct RunArg {
    /// The run (as printed by `pfnav run` and `pfnav ps`); default: the only run going.
    #[arg(long)]
    run: Option<String>,
}

#[derive(Debug, clap::Args)]
struct ListArgs {
    #[command(flatten)]
    run: RunArg,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, clap::Args)]
#[command(
    after_help = "Example: pfnav topic echo avoid --count 3\n\nTOPIC is a path of `pfnav topic list` (sensors, command, composed, \
                        module/avoid/potential, ...) or a module's name (avoid, compass, mapnavi)."
)]
struct EchoArgs {
    /// The topic.
    topic: String,
    #[command(flatten)]
    run: RunArg,
    /// Print each frame as one JSON object per line.
    #[arg(long)]
    json: bool,
    /// Stop after N frames (at least 1).
    #[arg(long, value_name = "N", value_parser = parse_frames)]
    count: Option<u64>,
}

#[derive(Debug, clap::Args)]
#[command(
    after_help = "Example: pfnav topic hz command\n\nTOPIC as for `pfnav topic echo`. Periods are measured between the times \
                        frames are taken here, as `ros2 topic hz` does."
)]
struct HzArgs {
    /// The topic.
    topic: String,
    #[command(flatten)]
    run: RunArg,
    /// Periods the statistics are taken over (the last N, at least 1).
    #[arg(long, value_name = "N", default_value_t = 100, value_parser = parse_window)]
    window: usize,
    /// Stop after N reports (one a second, at least 1).
    #[arg(long, value_name = "N", value_parser = parse_reports)]
    count: Option<u64>,
    /// Print each report as one JSON object per line.
    #[arg(long)]
    json: bool,
}

/// A count of at least 1 for an option counting `what`. 0 is refused rather than read as 1
/// (the watch takes a frame before it looks at the count, and a window holds at least one
/// period), so that what is printed is what was asked for.
fn positive(text: &str, what: &str) -> Result<u64, String> {
    match text.parse::<u64>() {
        Ok(0) => Err(format!("it must be at least 1 (a number of {what})")),
        Ok(count) => Ok(count),
        Err(error) => Err(format!("not a number of {what}: {error}")),
    }
}

/// Parses `topic echo --count`: frames to print, at least 1.
fn parse_frames(text: &str) -> Result<u64, String> {
    positive(text, "frames to print")
}

/// Parses `topic hz --count`: reports to print, at least 1.
fn parse_reports(text: &str) -> Result<u64, String> {
    positive(text, "reports to print")
}

/// Parses `topic hz --window`: periods the statistics are taken over, at least 1.
fn parse_window(text: &str) -> Result<usize, String> {
    let periods = positive(text, "periods")?;
    usize::try_from(periods).map_err(|error| format!("too many periods: {error}"))
}

/// Runs `pfnav topic ...`.
pub fn run(args: TopicArgs) -> anyhow::Result<ExitCode> {
    match args.command {
        TopicCommand::List(args) => list(args),
        TopicCommand::Echo(args) => echo(args),
        TopicCommand::Hz(args) => hz(args),
    }
}

fn list(args: ListArgs) -> anyhow::Result<ExitCode> {
    let run = introspect::choose(args.run.run.as_deref())?;
    let rows = introspect::topics(&run)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
        return Ok(ExitCode::SUCCESS);
    }
    println!("topics of run {run}");
    println!("{:<28} {:<32} {:>8}  nodes", "topic", "frame type", "bytes");
    for row in rows {
        println!(
            "{:<28} {:<32} {:>8}  {}",
            row.topic, row.frame_type, row.size, row.nodes
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// The topic named `name` in `run`, or an error naming the run's topics.
fn topic(run: &ipc::RunId, name: &str) -> anyhow::Result<ipc::Topic> {
    let known: Vec<String> = introspect::topics(run)?
        .into_iter()
        .map(|row| row.topic)
        .collect();
    match introspect::topic_of(name) {
        Some(topic) if known.contains(&topic.path()) => Ok(topic),
        _ => bail!(
            "run {run} has no topic {name:?}; its topics are {}",
            known.join(", ")
        ),
    }
}

fn say_end(end: WatchEnd, run: &ipc::RunId) {
    if end == WatchEnd::RunEnded {
        eprintln!("pfnav: run {run} has ended");
    }
}

fn echo(args: EchoArgs) -> anyhow::Result<ExitCode> {
    let run = introspect::choose(args.run.run.as_deref())?;
    let topic = topic(&run, &args.topic)?;
    let mut printed = 0u64;
    let end = introspect::watch(&run, topic, Duration::from_secs(1), |frame| {
        let Some((frame, _)) = frame else { return true };
        if args.json {
            println!("{}", frame.json());
        } else {
            println!("{}", frame.line());
        }
        printed += 1;
        args.count.is_none_or(|n| printed < n)
    })?;
    say_end(end, &run);
    Ok(ExitCode::SUCCESS)
}

fn hz(args: HzArgs) -> anyhow::Result<ExitCode> {
    let run = introspect::choose(args.run.run.as_deref())?;
    let topic = topic(&run, &args.topic)?;
    let mut window = RateWindow::new(args.window);
    let mut reports = 0u64;
    let mut fresh = 0u64;
    let end = introspect::watch(&run, topic, Duration::from_secs(1), |frame| {
        if let Some((frame, at)) = frame {
            window.push(at, frame.header());
            fresh += 1;
            return true;
        }
        match (fresh, window.stats()) {
            (0, _) | (_, None) => {
                if args.json {
                    println!(
                        "{}",
                        serde_json::json!({"rate_hz": null, "missed": window.missed})
                    );
                } else {
                    println!("no new frames");
                }
            }
            (_, Some(stats)) => {
                if args.json {
                    let mut value = serde_json::to_value(stats).unwrap_or_default();
                    value["missed"] = window.missed.into();
                    println!("{value}");
                } else {
                    println!(
                        "average rate: {:.3} Hz  min {:.4} s  max {:.4} s  mean {:.4} s  \
                         std dev {:.5} s  window {}  missed {}",
                        stats.rate_hz,
                        stats.min_s,
                        stats.max_s,
                        stats.mean_s,
                        stats.std_dev_s,
                        stats.window,
                        window.missed
                    );
                }
            }
        }
        fresh = 0;
        reports += 1;
        args.count.is_none_or(|n| reports < n)
    })?;
    say_end(end, &run);
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Debug, Parser)]
    struct TestCli {
        #[command(flatten)]
        args: TopicArgs,
    }

    /// The error clap gives for `argv`, its first line, or `ok` when it parses.
    fn refusal(argv: &[&str]) -> String {
        let argv = std::iter::once("topic").chain(argv.iter().copied());
        match TestCli::try_parse_from(argv) {
            Ok(_) => "ok".to_owned(),
            Err(error) => error.to_string().lines().next().unwrap_or("").to_owned(),
        }
    }

    /// A count or window of 0 is refused with the option and why, not taken as 1.
    #[test]
    fn a_count_or_window_of_zero_is_refused() {
        let cases: [(&[&str], &str); 7] = [
            (
                &["echo", "sensors", "--count", "0"],
                "error: invalid value '0' for '--count <N>': it must be at least 1 (a number of \
                 frames to print)",
            ),
            (
                &["hz", "sensors", "--window", "0"],
                "error: invalid value '0' for '--window <N>': it must be at least 1 (a number of \
                 periods)",
            ),
            (
                &["hz", "sensors", "--count", "0"],
                "error: invalid value '0' for '--count <N>': it must be at least 1 (a number of \
                 reports to print)",
            ),
            (
                &["hz", "sensors", "--window=-3"],
                "error: invalid value '-3' for '--window <N>': not a number of periods: invalid \
                 digit found in string",
            ),
            (&["echo", "sensors", "--count", "1"], "ok"),
            (&["hz", "sensors", "--window", "1", "--count", "2"], "ok"),
            (&["hz", "sensors"], "ok"),
        ];
        for (argv, expected) in cases {
            assert_eq!(refusal(argv), expected, "{argv:?}");
        }
    }
}
