//! The benchmark's results: the JSON object of `pfnav bench --json` ([`BenchReport`], built from
//! the raw measurements in [`BenchData`]), the human table, and the Markdown report of `--out`.
//!
//! Sections this build does not measure yet (module reaction, lockstep throughput, restart, RSS
//! per process) are `None`: `null` in JSON, "not measured in this build" in text. Never a guess.
//! Pure: data in, strings out.

use super::gap::CpuProbe;
use super::stats::{LatencyStats, ns_to_us};
use super::tick::{ComposerTickRun, DEADLINE_BUDGET_NS, DeadlineMisses, MissCause};
use super::transport::{FRAME_BYTES, TransportCell};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// What the text says for a section this build leaves out.
pub const NOT_MEASURED: &str = "not measured in this build";

/// Allocations of one composer tick (read the latest frames, compose, publish), as measured by
/// `mission/tests/bench_alloc.rs` with a counting global allocator; that test asserts this
/// figure, so the two cannot drift apart. A library cannot install a global allocator in the
/// `pfnav` binary, so the benchmark reports the test's figure instead of counting at run time.
///
/// The one allocation is iceoryx2 0.10's: `Publisher::loan_uninit` creates a 48-byte shared-state
/// `Arc` per sample (`ChunkMutSharedState::new`), so every published frame allocates once. The
/// composition itself (`TickComposer::offer` and `compose`) and the reads allocate nothing; the
/// test checks that too.
pub const ALLOCATIONS_PER_TICK: u64 = 1;

/// How [`ALLOCATIONS_PER_TICK`] was measured, for the reports.
pub const ALLOCATIONS_METHOD: &str = "counted by a global allocator around TickWork::tick over \
     999 ticks in mission/tests/bench_alloc.rs; the one is iceoryx2 0.10's loan_uninit (a 48-byte \
     Arc per published sample), compose and the reads make none";

/// The raw measurements of one `pfnav bench` run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BenchData {
    /// Transport cells measured, in table order.
    pub transport: Vec<TransportCell>,
    /// The composer-tick section, if it ran.
    pub composer_tick: Option<ComposerTickRun>,
    /// In-process engine steps per second, if measured.
    pub in_process_steps_per_s: Option<f64>,
    /// Steal reported during the in-process throughput runs, in ms.
    pub in_process_steal_ms: Option<f64>,
    /// Module reaction per module process (sensor frame published → module frame published).
    /// Filled by the process-set build.
    pub module_reaction_ns: Option<BTreeMap<String, Vec<u64>>>,
    /// Lockstep ticks per second through the full process set. Filled by the process-set build.
    pub lockstep_ticks_per_s: Option<f64>,
    /// kill -9 of a module to its first frame composed again, per kill, in ns. Filled by the
    /// process-set build.
    pub restart_ns: Option<Vec<u64>>,
    /// Resident memory per process of a run, in KiB. Filled by the process-set build.
    pub rss_kib: Option<BTreeMap<String, u64>>,
}

/// A latency figure with the steal the VM reported while it was measured.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MeasuredLatency {
    /// The figures.
    #[serde(flatten)]
    pub stats: LatencyStats,
    /// Steal reported over the measurement, in ms summed over CPUs.
    pub steal_ms: Option<f64>,
}

/// The `transport` section: one cell per transport and placement.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TransportSection {
    /// Bytes moved each way per message.
    pub frame_bytes: usize,
    /// Cells keyed `<transport>_<placement>`, e.g. `iceoryx2_two_cores`.
    #[serde(flatten)]
    pub cells: BTreeMap<String, MeasuredLatency>,
}

/// What the gap probe saw on one CPU.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct StallSummary {
    /// Stalls longer than the probe's threshold.
    pub count: u64,
    /// Their summed length, in ms.
    pub stalled_ms: f64,
    /// That as a share of the probe's window.
    pub share: f64,
    /// The longest, in ms.
    pub longest_ms: f64,
    /// Whether the probe ran under SCHED_FIFO (otherwise a stall may be CFS scheduling).
    pub sched_fifo: bool,
}

impl StallSummary {
    fn of(probe: &CpuProbe) -> Self {
        Self {
            count: probe.stall_count,
            stalled_ms: probe.stalled_ns as f64 / 1e6,
            share: probe.stalled_share(),
            longest_ms: probe
                .stalls
                .iter()
                .map(|s| s.length_ns())
                .max()
                .unwrap_or(0) as f64
                / 1e6,
            sched_fifo: probe.fifo,
        }
    }
}

/// The `composer_tick` section.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ComposerTickSection {
    /// The work of one tick: read the latest frames, compose, publish.
    pub work: LatencyStats,
    /// Wake-up lateness against the absolute 50 ms grid.
    pub wake_lateness: LatencyStats,
    /// Whether the loop ran under SCHED_FIFO.
    pub sched_fifo: bool,
    /// Whether memory was locked.
    pub memory_locked: bool,
    /// Hog threads that loaded the CPUs.
    pub hog_threads: usize,
    /// The deadline budget of a tick, in ms.
    pub budget_ms: f64,
    /// Ticks composed with a stale module frame (a late feed), a sanity figure.
    pub stale_ticks: u64,
    /// Steal reported over the section, in ms summed over CPUs.
    pub steal_ms: Option<f64>,
    /// The machine's stalls per CPU (`cpu0`, `cpu1`, ...), from the gap probe.
    pub machine_stalls: BTreeMap<String, StallSummary>,
}

/// The `throughput` section.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ThroughputSection {
    /// Lockstep ticks per second through the full process set.
    pub lockstep_ticks_per_s: Option<f64>,
    /// The in-process engine's steps per second on the same scenario.
    pub in_process_steps_per_s: Option<f64>,
}

/// The `restart_ms` section.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RestartSection {
    /// Median, in ms.
    pub p50: f64,
    /// Longest, in ms.
    pub max: f64,
    /// Kills measured.
    pub samples: u64,
}

/// The object `pfnav bench --json` prints.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BenchReport {
    /// One-way latency of one frame between two processes.
    pub transport: Option<TransportSection>,
    /// Sensor frame published → module frame published, per module process.
    pub module_reaction: Option<BTreeMap<String, LatencyStats>>,
    /// The composer's tick under load.
    pub composer_tick: Option<ComposerTickSection>,
    /// Missed deadlines of the composer-tick section, and whose they are.
    pub deadline_misses: Option<DeadlineMisses>,
    /// Ticks and steps per second.
    pub throughput: ThroughputSection,
    /// Restart time after kill -9 of a module.
    pub restart_ms: Option<RestartSection>,
    /// Resident memory per process of a run, in KiB.
    pub rss_kib: Option<BTreeMap<String, u64>>,
    /// Allocations per composer tick ([`ALLOCATIONS_PER_TICK`]).
    pub allocations_per_tick: Option<u64>,
}

impl BenchReport {
    /// The report of `data`.
    pub fn from_data(data: &BenchData) -> Self {
        let transport = (!data.transport.is_empty()).then(|| TransportSection {
            frame_bytes: FRAME_BYTES,
            cells: data
                .transport
                .iter()
                .filter_map(|cell| {
                    Some((
                        cell_key(cell),
                        MeasuredLatency {
                            stats: LatencyStats::from_ns(&cell.one_way_ns)?,
                            steal_ms: cell.steal_ms,
                        },
                    ))
                })
                .collect(),
        });
        let composer_tick = data.composer_tick.as_ref().and_then(composer_section);
        let deadline_misses = data.composer_tick.as_ref().map(|run| run.misses().0);
        let restart_ms = data.restart_ns.as_ref().and_then(|samples| {
            let stats = LatencyStats::from_ns(samples)?;
            Some(RestartSection {
                p50: stats.p50_us / 1e3,
                max: stats.max_us / 1e3,
                samples: stats.samples,
            })
        });
        Self {
            transport,
            module_reaction: data.module_reaction_ns.as_ref().map(|modules| {
                modules
                    .iter()
                    .filter_map(|(name, samples)| {
                        Some((name.clone(), LatencyStats::from_ns(samples)?))
                    })
                    .collect()
            }),
            composer_tick,
            deadline_misses,
            throughput: ThroughputSection {
                lockstep_ticks_per_s: data.lockstep_ticks_per_s,
                in_process_steps_per_s: data.in_process_steps_per_s,
            },
            restart_ms,
            rss_kib: data.rss_kib.clone(),
            allocations_per_tick: Some(ALLOCATIONS_PER_TICK),
        }
    }
}

/// The key of a transport cell, `<transport>_<placement>`.
pub fn cell_key(cell: &TransportCell) -> String {
    format!("{}_{}", cell.transport.name(), cell.placement.name())
}

fn composer_section(run: &ComposerTickRun) -> Option<ComposerTickSection> {
    let records = &run.loop_run.records;
    let work: Vec<u64> = records.iter().map(|r| r.work_ns()).collect();
    let lateness: Vec<u64> = records.iter().map(|r| r.lateness_ns()).collect();
    Some(ComposerTickSection {
        work: LatencyStats::from_ns(&work)?,
        wake_lateness: LatencyStats::from_ns(&lateness)?,
        sched_fifo: run.loop_run.fifo,
        memory_locked: run.memory_locked,
        hog_threads: run.hog.len(),
        budget_ms: DEADLINE_BUDGET_NS as f64 / 1e6,
        stale_ticks: run.loop_run.stale_ticks,
        steal_ms: run.steal_ms,
        machine_stalls: run
            .probes
            .iter()
            .map(|probe| (format!("cpu{}", probe.cpu), StallSummary::of(probe)))
            .collect(),
    })
}

fn fmt_steal(steal_ms: Option<f64>) -> String {
    steal_ms.map_or_else(|| "?".to_owned(), |ms| format!("{ms:.0}"))
}

fn row(out: &mut String, name: &str, stats: &LatencyStats, steal_ms: Option<f64>) {
    let _ = writeln!(
        out,
        "{name:<34} {:>9.1} {:>9.1} {:>10.1} {:>10.1} {:>8} {:>9}",
        stats.p50_us,
        stats.p99_us,
        stats.p999_us,
        stats.max_us,
        stats.samples,
        fmt_steal(steal_ms)
    );
}

/// The human table of `pfnav bench`: one row per latency measurement, then the other figures.
pub fn render_text(report: &BenchReport, data: &BenchData) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<34} {:>9} {:>9} {:>10} {:>10} {:>8} {:>9}",
        "measurement (µs)", "p50", "p99", "p99.9", "max", "samples", "steal ms"
    );
    match &report.transport {
        Some(section) => {
            for cell in &data.transport {
                if let Some(measured) = section.cells.get(&cell_key(cell)) {
                    let name = format!(
                        "transport {} {}",
                        cell.transport.name(),
                        cell.placement.name().replace('_', " ")
                    );
                    row(&mut out, &name, &measured.stats, measured.steal_ms);
                }
            }
        }
        None => {
            let _ = writeln!(out, "{:<34} {NOT_MEASURED}", "transport");
        }
    }
    match &report.module_reaction {
        Some(modules) => {
            for (name, stats) in modules {
                row(&mut out, &format!("module reaction {name}"), stats, None);
            }
        }
        None => {
            let _ = writeln!(out, "{:<34} {NOT_MEASURED}", "module reaction");
        }
    }
    match &report.composer_tick {
        Some(tick) => {
            row(&mut out, "composer tick work", &tick.work, tick.steal_ms);
            row(
                &mut out,
                "composer wake lateness",
                &tick.wake_lateness,
                tick.steal_ms,
            );
        }
        None => {
            let _ = writeln!(out, "{:<34} {NOT_MEASURED}", "composer tick");
        }
    }
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "one-way latency = round trip / 2 of a {FRAME_BYTES}-byte frame, blocking wake-up on both \
         sides, SCHED_OTHER, no load of ours (others may be running)"
    );
    if let Some(tick) = &report.composer_tick {
        let _ = writeln!(
            out,
            "composer tick: 50 ms absolute grid, SCHED_FIFO {}, mlockall {}, pinned to cpu0, {} \
             hog threads at nice 19",
            yes_no(tick.sched_fifo),
            yes_no(tick.memory_locked),
            tick.hog_threads
        );
        for (cpu, stalls) in &tick.machine_stalls {
            let _ = writeln!(
                out,
                "gap probe {cpu} (1 ms sleeper, SCHED_FIFO {}, run in this section only): {} \
                 stalls > 2 ms, {:.1} ms gone ({:.2} % of the window), longest {:.1} ms",
                yes_no(stalls.sched_fifo),
                stalls.count,
                stalls.stalled_ms,
                stalls.share * 100.0,
                stalls.longest_ms
            );
        }
    }
    match &report.deadline_misses {
        Some(m) => {
            let _ = writeln!(
                out,
                "deadline misses (command > {:.0} ms after its grid point, or skipped): {} of {} \
                 ticks: {} machine, {} own",
                DEADLINE_BUDGET_NS as f64 / 1e6,
                m.total,
                m.ticks,
                m.machine,
                m.own
            );
        }
        None => {
            let _ = writeln!(out, "deadline misses: {NOT_MEASURED}");
        }
    }
    let _ = writeln!(
        out,
        "throughput: lockstep ticks/s {}; in-process steps/s {} (steal {} ms)",
        report
            .throughput
            .lockstep_ticks_per_s
            .map_or_else(|| NOT_MEASURED.to_owned(), |v| format!("{v:.0}")),
        report
            .throughput
            .in_process_steps_per_s
            .map_or_else(|| NOT_MEASURED.to_owned(), |v| format!("{v:.0}")),
        fmt_steal(data.in_process_steal_ms)
    );
    let _ = writeln!(
        out,
        "restart (kill -9 → first frame composed): {}",
        report.restart_ms.map_or_else(
            || NOT_MEASURED.to_owned(),
            |r| format!(
                "p50 {:.1} ms, max {:.1} ms, {} kills",
                r.p50, r.max, r.samples
            )
        )
    );
    let _ = writeln!(
        out,
        "rss per process: {}",
        report.rss_kib.as_ref().map_or_else(
            || NOT_MEASURED.to_owned(),
            |rss| rss
                .iter()
                .map(|(name, kib)| format!("{name} {kib} KiB"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    );
    let _ = writeln!(
        out,
        "allocations per composer tick: {} ({ALLOCATIONS_METHOD})",
        report
            .allocations_per_tick
            .map_or_else(|| NOT_MEASURED.to_owned(), |a| a.to_string())
    );
    out
}

fn yes_no(value: bool) -> &'static str {
    if value { "yes" } else { "no (refused)" }
}

/// A plot written beside the Markdown report.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlotFile {
    /// What it shows.
    pub title: String,
    /// Its file name, relative to the report.
    pub file: String,
}

/// The Markdown report of `--out`: the text figures, each miss, and the plots.
pub fn render_markdown(report: &BenchReport, data: &BenchData, plots: &[PlotFile]) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "# pfnav bench\n");
    let _ = writeln!(
        out,
        "On a 2-vCPU VM whose hypervisor takes a vCPU away for up to 90 ms at a time. Latencies \
         are nearest-rank percentiles of every sample; steal is the VM's own counter \
         (`/proc/stat`), which under-reports, hence the gap probe.\n"
    );
    let _ = writeln!(
        out,
        "| measurement | p50 µs | p99 µs | p99.9 µs | max µs | samples | steal ms |"
    );
    let _ = writeln!(out, "|---|---:|---:|---:|---:|---:|---:|");
    let mut md_row = |name: &str, s: &LatencyStats, steal: Option<f64>| {
        let _ = writeln!(
            out,
            "| {name} | {:.1} | {:.1} | {:.1} | {:.1} | {} | {} |",
            s.p50_us,
            s.p99_us,
            s.p999_us,
            s.max_us,
            s.samples,
            fmt_steal(steal)
        );
    };
    if let Some(section) = &report.transport {
        for (key, cell) in &section.cells {
            md_row(&format!("transport `{key}`"), &cell.stats, cell.steal_ms);
        }
    }
    if let Some(modules) = &report.module_reaction {
        for (name, stats) in modules {
            md_row(&format!("module reaction `{name}`"), stats, None);
        }
    }
    if let Some(tick) = &report.composer_tick {
        md_row("composer tick work", &tick.work, tick.steal_ms);
        md_row("composer wake lateness", &tick.wake_lateness, tick.steal_ms);
    }
    let _ = writeln!(out, "\n## Everything else\n\n```text");
    // The text form's trailer (after the table) says the rest in the same words.
    let text = render_text(report, data);
    let trailer = text.split("\n\n").nth(1).unwrap_or("");
    let _ = write!(out, "{trailer}");
    let _ = writeln!(out, "```\n");
    if let Some(run) = &data.composer_tick {
        let (_, misses) = run.misses();
        if !misses.is_empty() {
            let _ = writeln!(out, "## Missed deadlines\n");
            let _ = writeln!(
                out,
                "| tick | ticks missed | lateness ms | work µs | stalled ms | whose |"
            );
            let _ = writeln!(out, "|---:|---:|---:|---:|---:|---|");
            for miss in &misses {
                let record = &run.loop_run.records[miss.record];
                let _ = writeln!(
                    out,
                    "| {} | {} | {:.1} | {:.1} | {:.1} | {} |",
                    record.index,
                    miss.ticks,
                    record.lateness_ns() as f64 / 1e6,
                    ns_to_us(record.work_ns()),
                    miss.stalled_ns as f64 / 1e6,
                    match miss.cause {
                        MissCause::Machine => "machine",
                        MissCause::Own => "own",
                    }
                );
            }
            let _ = writeln!(out);
        }
    }
    if !plots.is_empty() {
        let _ = writeln!(out, "## Plots\n");
        for plot in plots {
            let _ = writeln!(
                out,
                "### {}\n\n![{}]({})\n",
                plot.title, plot.title, plot.file
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::gap::Stall;
    use crate::bench::tick::{LoopRun, TickRecord};
    use crate::bench::transport::{Placement, Transport};

    fn data() -> BenchData {
        let records: Vec<TickRecord> = (0..10)
            .map(|i| TickRecord {
                index: i,
                skipped: 0,
                scheduled_ns: i * 50_000_000,
                woke_ns: i * 50_000_000 + if i == 4 { 30_000_000 } else { 100_000 },
                done_ns: i * 50_000_000 + if i == 4 { 30_050_000 } else { 150_000 },
            })
            .collect();
        BenchData {
            transport: vec![TransportCell {
                transport: Transport::Iceoryx2,
                placement: Placement::TwoCores,
                one_way_ns: vec![40_000, 41_000, 45_000],
                steal_ms: Some(0.0),
            }],
            composer_tick: Some(ComposerTickRun {
                loop_run: LoopRun {
                    records,
                    fifo: true,
                    pinned: true,
                    stale_ticks: 0,
                    fresh_frames: 30,
                    publish_errors: 0,
                },
                probes: vec![CpuProbe {
                    cpu: 0,
                    fifo: true,
                    pinned: true,
                    window_ns: (0, 500_000_000),
                    wakes: 500,
                    stall_count: 1,
                    stalls: vec![Stall {
                        cpu: 0,
                        from_ns: 200_000_000,
                        to_ns: 229_000_000,
                    }],
                    stalled_ns: 29_000_000,
                    max_lateness_ns: 29_000_000,
                }],
                hog: vec![],
                memory_locked: true,
                steal_ms: Some(10.0),
                feed_ok: true,
            }),
            in_process_steps_per_s: Some(12_345.0),
            ..BenchData::default()
        }
    }

    #[test]
    fn json_has_exactly_the_issue_sections_with_unmeasured_ones_null() {
        let json = serde_json::to_value(BenchReport::from_data(&data())).unwrap();
        let keys: Vec<&str> = json
            .as_object()
            .unwrap()
            .keys()
            .map(String::as_str)
            .collect();
        let mut expected = vec![
            "transport",
            "module_reaction",
            "composer_tick",
            "deadline_misses",
            "throughput",
            "restart_ms",
            "rss_kib",
            "allocations_per_tick",
        ];
        expected.sort_unstable();
        let mut keys = keys;
        keys.sort_unstable();
        assert_eq!(keys, expected);
        for unmeasured in ["module_reaction", "restart_ms", "rss_kib"] {
            assert!(json[unmeasured].is_null(), "{unmeasured}");
        }
        assert!(json["throughput"]["lockstep_ticks_per_s"].is_null());
        assert_eq!(json["throughput"]["in_process_steps_per_s"], 12_345.0);
        let cell = &json["transport"]["iceoryx2_two_cores"];
        for key in ["p50_us", "p99_us", "p999_us", "max_us", "samples"] {
            assert!(cell[key].is_number(), "{key}");
        }
        assert_eq!(cell["samples"], 3);
        assert_eq!(json["allocations_per_tick"], ALLOCATIONS_PER_TICK);
    }

    #[test]
    fn the_stalled_tick_is_a_machine_miss_in_every_rendering() {
        let data = data();
        let report = BenchReport::from_data(&data);
        assert_eq!(
            report.deadline_misses,
            Some(DeadlineMisses {
                ticks: 10,
                total: 1,
                machine: 1,
                own: 0
            })
        );
        let json = serde_json::to_value(&report).unwrap();
        for key in ["ticks", "total", "machine", "own"] {
            assert!(json["deadline_misses"][key].is_number(), "{key}");
        }
        let text = render_text(&report, &data);
        assert!(text.contains("1 of 10 ticks: 1 machine, 0 own"), "{text}");
        assert!(text.contains(&format!("module reaction{}", " ".repeat(19))));
        assert!(text.contains(NOT_MEASURED));
        let markdown = render_markdown(&report, &data, &[]);
        assert!(
            markdown.contains("| 4 | 1 | 30.0 | 50.0 | 29.0 | machine |"),
            "{markdown}"
        );
    }

    #[test]
    fn markdown_links_every_plot() {
        let data = data();
        let plots = [PlotFile {
            title: "Lateness".to_owned(),
            file: "lateness.svg".to_owned(),
        }];
        let markdown = render_markdown(&BenchReport::from_data(&data), &data, &plots);
        assert!(markdown.contains("![Lateness](lateness.svg)"));
    }
}
