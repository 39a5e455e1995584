//! The Markdown report of `pfnav bench --out` ([`render_markdown`]): the latency table, the text
//! form's other figures, each missed deadline of the composer-tick section and the plots written
//! beside it.

use super::text::fmt_steal;
use super::{BenchData, BenchReport, TickBreakdown, render_text};
use crate::stats::{LatencyStats, ns_to_us};
use crate::tick::MissCause;
use std::fmt::Write as _;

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
        "On a VM whose hypervisor takes vCPUs away now and then (the gap probe lines below say \
         how much during the composer-tick section). Latencies are nearest-rank percentiles of \
         every sample; steal is the VM's own counter (`/proc/stat`), which under-reports, hence \
         the gap probe.\n"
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
    if let Some(section) = &report.module_reaction {
        for (name, m) in &section.modules {
            md_row(
                &format!("module reaction `{name}` published"),
                &m.published,
                section.steal_ms,
            );
            md_row(
                &format!("module reaction `{name}` received"),
                &m.received,
                section.steal_ms,
            );
            if let Some(work) = &m.work {
                md_row(&format!("module work `{name}` (step alone)"), work, None);
            }
        }
        if let Some(floor) = &section.paced_floor {
            let name = format!("iceoryx2 floor paced {:.0} ms", section.period_ms);
            md_row(&name, floor, section.steal_ms);
        }
    }
    if let Some(section) = &report.end_to_end {
        for (key, setting) in &section.settings {
            md_row(
                &format!("end to end `{key}` (CPU per tick: {})", setting.cpu_line()),
                &setting.latency.stats,
                setting.latency.steal_ms,
            );
        }
    }
    if let Some(section) = &report.scaling {
        for p in &section.modules {
            let stats = LatencyStats {
                samples: p.ticks,
                p50_us: p.e2e_p50_us,
                p99_us: p.e2e_p99_us,
                p999_us: p.e2e_p999_us,
                max_us: p.e2e_max_us,
            };
            md_row(
                &format!(
                    "scaling {} modules (CPU per tick: {}; {})",
                    p.modules,
                    p.cpu_line(),
                    p.misses_line()
                ),
                &stats,
                p.steal_ms,
            );
        }
        for rate in section.rate.iter().flatten() {
            md_row(
                &format!(
                    "{} (CPU per tick: {}; {})",
                    rate.name(),
                    super::scaling::cpu_line(&rate.cpu_per_tick_us),
                    rate.misses_line()
                ),
                &rate.stats(),
                rate.steal_ms,
            );
        }
    }
    if let Some(section) = &report.ros2
        && let Some(stats) = &section.latency
    {
        md_row(
            &format!(
                "ros2 /cmd_vel, command → DDS ({})",
                section.lines().join("; ")
            ),
            stats,
            section.steal_ms_with,
        );
    }
    if let Some(tick) = &report.composer_tick {
        md_row("composer tick work", &tick.work, tick.steal_ms);
        for (phase, stats) in tick.breakdown.iter().flat_map(TickBreakdown::named) {
            md_row(
                &format!("composer tick work, of which {phase}"),
                stats,
                tick.steal_ms,
            );
        }
        md_row("composer wake lateness", &tick.wake_lateness, tick.steal_ms);
    }
    if let Some(b) = &report.bridge {
        md_row("local hop (iceoryx2, paced)", &b.local_hop, b.steal_ms);
        md_row("bridge hop (Zenoh, loopback)", &b.bridge_hop, b.steal_ms);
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
