//! The human table of `pfnav bench` ([`render_text`]): one row per latency measurement with its
//! percentiles, sample count and steal, then every other figure in a line of its own, and "not
//! measured in this run" for a section that was not.

use super::{BenchData, BenchReport, NOT_MEASURED, TickBreakdown, cell_key, size_cell_key};
use crate::stats::LatencyStats;
use crate::tick::DEADLINE_BUDGET_NS;
use crate::transport::FRAME_BYTES;
use std::fmt::Write as _;

pub(super) fn fmt_steal(steal_ms: Option<f64>) -> String {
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
    if let Some(section) = &report.transport_by_size {
        for cell in &data.transport_size {
            if let Some(c) = section.cells.get(&size_cell_key(cell)) {
                let name = format!(
                    "size {} {} B {}",
                    cell.transport.name(),
                    cell.size,
                    cell.placement.name().replace('_', " ")
                );
                row(&mut out, &name, &c.one_way, c.steal_ms);
            }
        }
        for cell in &data.transport_size {
            if let Some(c) = section.cells.get(&size_cell_key(cell)) {
                let _ = writeln!(
                    out,
                    "size {} {} B {}: {:.0} MB/s (both ways, payload bytes)",
                    cell.transport.name(),
                    cell.size,
                    cell.placement.name().replace('_', " "),
                    c.throughput_mb_s
                );
            }
        }
        for (key, ratio) in &section.p50_ratio_iceoryx2_over_socket {
            let throughput = section
                .throughput_ratio_iceoryx2_over_socket
                .get(key)
                .map_or_else(|| "?".to_owned(), |t| format!("{t:.2}"));
            let _ = writeln!(
                out,
                "size {key}: iceoryx2 / unix socket p50 latency {ratio:.2}, throughput {throughput}"
            );
        }
    }
    match &report.module_reaction {
        Some(section) => {
            for (name, m) in &section.modules {
                let published = format!("module reaction {name} published");
                row(&mut out, &published, &m.published, section.steal_ms);
                let received = format!("module reaction {name} received");
                row(&mut out, &received, &m.received, section.steal_ms);
                if let Some(work) = &m.work {
                    row(
                        &mut out,
                        &format!("module work {name} (step alone)"),
                        work,
                        None,
                    );
                }
            }
            if let Some(floor) = &section.paced_floor {
                let name = format!("iceoryx2 floor paced {:.0} ms", section.period_ms);
                row(&mut out, &name, floor, section.steal_ms);
            }
        }
        None => {
            let _ = writeln!(out, "{:<34} {NOT_MEASURED}", "module reaction");
        }
    }
    match &report.end_to_end {
        Some(section) => {
            for (key, setting) in &section.settings {
                let name = format!("end to end {}", key.replace('_', " "));
                row(
                    &mut out,
                    &name,
                    &setting.latency.stats,
                    setting.latency.steal_ms,
                );
                let _ = writeln!(out, "  CPU per tick: {}", setting.cpu_line());
            }
        }
        None => {
            let _ = writeln!(out, "{:<34} {NOT_MEASURED}", "end to end");
        }
    }
    match &report.scaling {
        Some(section) => {
            for point in &section.modules {
                let name = format!("scaling {} modules", point.modules);
                let stats = LatencyStats {
                    samples: point.ticks,
                    p50_us: point.e2e_p50_us,
                    p99_us: point.e2e_p99_us,
                    p999_us: point.e2e_p999_us,
                    max_us: point.e2e_max_us,
                };
                row(&mut out, &name, &stats, point.steal_ms);
                let _ = writeln!(out, "  CPU per tick: {}", point.cpu_line());
                let _ = writeln!(out, "  {}", point.misses_line());
            }
            for rate in section.rate.iter().flatten() {
                row(&mut out, &rate.name(), &rate.stats(), rate.steal_ms);
                let cpu = super::scaling::cpu_line(&rate.cpu_per_tick_us);
                let _ = writeln!(out, "  CPU per tick: {cpu}");
                let _ = writeln!(out, "  {}", rate.misses_line());
            }
        }
        None => {
            let _ = writeln!(out, "{:<34} {NOT_MEASURED}", "scaling");
        }
    }
    match &report.ros2 {
        Some(section) => {
            if let Some(stats) = &section.latency {
                row(
                    &mut out,
                    "ros2 /cmd_vel (command → DDS)",
                    stats,
                    section.steal_ms_with,
                );
            }
            for line in section.lines() {
                let _ = writeln!(out, "  {line}");
            }
        }
        None => {
            let _ = writeln!(out, "{:<34} {NOT_MEASURED}", "ros2 bridge");
        }
    }
    match &report.composer_tick {
        Some(tick) => {
            row(&mut out, "composer tick work", &tick.work, tick.steal_ms);
            for (phase, stats) in tick.breakdown.iter().flat_map(TickBreakdown::named) {
                row(
                    &mut out,
                    &format!("  of which {phase}"),
                    stats,
                    tick.steal_ms,
                );
            }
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
    match &report.bridge {
        Some(b) => {
            row(
                &mut out,
                "local hop (iceoryx2, paced)",
                &b.local_hop,
                b.steal_ms,
            );
            row(
                &mut out,
                "bridge hop (Zenoh, loopback)",
                &b.bridge_hop,
                b.steal_ms,
            );
        }
        None => {
            let _ = writeln!(out, "{:<34} {NOT_MEASURED}", "bridge hop");
        }
    }
    let _ = writeln!(out);
    if let Some(m) = &report.machine {
        let load = |l: Option<[f64; 3]>| {
            l.map_or_else(
                || "?".to_owned(),
                |[one, five, _]| format!("{one:.2} (5 min {five:.2})"),
            )
        };
        let _ = writeln!(
            out,
            "machine: {} CPUs, {}, kernel {}; load average at start {}, at end {}",
            m.cpus,
            m.model.as_deref().unwrap_or("unknown model"),
            m.kernel.as_deref().unwrap_or("?"),
            load(m.load_at_start),
            load(m.load_at_end)
        );
    }
    let _ = writeln!(
        out,
        "one-way latency = round trip / 2 of a {FRAME_BYTES}-byte frame, blocking wake-up on both \
         sides, SCHED_OTHER, no load of ours (others may be running)"
    );
    if let Some(section) = &report.end_to_end {
        let missing: Vec<String> = section
            .settings
            .iter()
            .map(|(key, s)| format!("{key} {}", s.missing))
            .collect();
        let _ = writeln!(
            out,
            "end to end: {} real sensor frames every 50 ms per composer setting, sensor publish → \
             the command for it in the driver's hands, through the three module processes and a \
             composer process (SCHED_FIFO 80 where allowed), {}; p99 on answers with the modules at \
             SCHED_FIFO 70 (the built-in launch) / fixed offset with them under the normal \
             scheduler (the former launch) = \
             {}; without a command in 45 ms: {}",
            section.frames,
            if section.loaded {
                "every CPU loaded by the nice-19 hog"
            } else {
                "the hog did not run on every CPU"
            },
            section
                .p99_ratio
                .map_or_else(|| "?".to_owned(), |r| format!("{r:.3}")),
            missing.join(", ")
        );
    }
    if let Some(section) = &report.scaling {
        super::scaling::scaling_trailer(&mut out, section);
    }
    if let Some(section) = &report.ros2 {
        super::ros2::ros2_trailer(&mut out, section);
    }
    if let Some(section) = &report.module_reaction {
        let missed: Vec<String> = section
            .modules
            .iter()
            .filter(|(_, m)| m.missed > 0)
            .map(|(name, m)| format!("{name} {}", m.missed))
            .collect();
        let _ = writeln!(
            out,
            "module reaction: {} real sensor frames of {} every {:.0} ms to the three module \
             processes (SCHED_OTHER, unpinned); published = sensor publish → module's stamp at its \
             publish, received = → frame in the harness's hands; unanswered: {}",
            section.frames,
            report.throughput.scenario,
            section.period_ms,
            if missed.is_empty() {
                "none".to_owned()
            } else {
                missed.join(", ")
            }
        );
        for (what, comparison) in [
            ("back to back", &section.floor),
            ("paced", &section.paced_comparison),
        ] {
            match comparison {
                Some(floor) => {
                    let _ = writeln!(
                        out,
                        "module reaction against the iceoryx2 floor, {what} ({}: one-way p50 \
                         {:.1} µs, round trip p50 {:.1} µs): slowest published p50 {:.2}x the \
                         one-way, slowest received p50 {:.2}x the round trip",
                        floor.cell,
                        floor.one_way_p50_us,
                        floor.round_trip_p50_us,
                        floor.published_p50_ratio,
                        floor.received_p50_ratio
                    );
                }
                None => {
                    let _ = writeln!(
                        out,
                        "module reaction against the iceoryx2 floor, {what}: {NOT_MEASURED}"
                    );
                }
            }
        }
    }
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
    let t = &report.throughput;
    let per_s = |v: Option<f64>| v.map_or_else(|| NOT_MEASURED.to_owned(), |v| format!("{v:.0}"));
    let _ = writeln!(
        out,
        "throughput on {}: lockstep process set {} ticks/s over {} supervised runs, start and \
         stop included (steal {} ms); start-up-free {} ticks/s with {} of start and stop per run \
         (least squares of wall time over steps, runs of {} and {} interleaved); in-process {} \
         steps/s (steal {} ms)",
        t.scenario,
        per_s(t.lockstep_ticks_per_s),
        t.lockstep_runs.unwrap_or(0),
        fmt_steal(data.lockstep.as_ref().and_then(|l| l.steal_ms)),
        per_s(t.lockstep_startup_free_ticks_per_s),
        t.lockstep_startup_s
            .map_or_else(|| "?".to_owned(), |s| format!("{:.0} ms", s * 1e3)),
        t.scenario,
        crate::lockstep::SHORT_SCENARIO,
        per_s(t.in_process_steps_per_s),
        fmt_steal(data.in_process_steal_ms)
    );
    for (name, l) in &t.lockstep_settings {
        let _ = writeln!(
            out,
            "lockstep {name} (spin {} µs before blocking): whole run {:.0} ticks/s over {} runs, \
             start-up-free {} ticks/s, start and stop {}; per tick {:.2} voluntary + {:.2} \
             involuntary context switches and {:.1} µs of CPU over the six processes",
            l.spin_us,
            l.ticks_per_s,
            l.runs,
            per_s(l.startup_free_ticks_per_s),
            l.startup_s
                .map_or_else(|| "?".to_owned(), |s| format!("{:.0} ms", s * 1e3)),
            l.voluntary_switches_per_tick,
            l.involuntary_switches_per_tick,
            l.cpu_us_per_tick
        );
    }
    if let Some(ratio) = t.lockstep_spin_over_block {
        let _ = writeln!(
            out,
            "lockstep spin / block, whole run: {ratio:.2}x; same trajectory hash in every run: {}",
            match t.lockstep_same_hash {
                Some(true) => "yes",
                Some(false) => "NO",
                None => "?",
            }
        );
    }
    for (label, section, run) in [
        ("", report.restart_ms, data.restart.as_ref()),
        (
            ", every CPU loaded",
            report.restart_loaded_ms,
            data.restart_loaded.as_ref(),
        ),
    ] {
        let _ = writeln!(
        out,
        "restart (kill -9, reap, cleanup_dead_nodes, start generation g+1 → its first frame \
         received{label}): {}",
        section.map_or_else(
            || NOT_MEASURED.to_owned(),
            |r| format!(
                "p50 {:.1} ms, max {:.1} ms, {} kills; kill → reaped p50 {:.2} ms, → cleaned p50 \
                 {:.2} ms (max {:.2}), → spawned p50 {:.2} ms, → successor ready p50 {} ms (max \
                 {} ms); sensors every {:.0} ms; steal {} ms",
                r.p50,
                r.max,
                r.samples,
                r.reaped_p50,
                r.cleaned_p50,
                r.cleaned_max,
                r.spawned_p50,
                r.ready_p50.map_or_else(|| "?".to_owned(), |v| format!("{v:.1}")),
                r.ready_max.map_or_else(|| "?".to_owned(), |v| format!("{v:.1}")),
                r.period_ms,
                fmt_steal(run.and_then(|r| r.steal_ms))
            )
        )
    );
    }
    let _ =
        writeln!(
        out,
        "failover (supervised real-time runs, kills of avoid, compass, mapnavi, every CPU loaded; \
         kill → the standby's first frame published): {}",
        report.failover_ms.map_or_else(
            || NOT_MEASURED.to_owned(),
            |f| format!(
                "p50 {:.2} ms, max {:.2} ms, {} takeovers ({} kills found the fresh standby not \
                 ready: restarts); the same kills without standbys, kill → first command after \
                 the successor's frame: p50 {} ms, max {} ms, {} restarts; steal {} ms",
                f.p50,
                f.max,
                f.samples,
                f.standby_run_restarts,
                f.restart_p50.map_or_else(|| "?".to_owned(), |v| format!("{v:.1}")),
                f.restart_max.map_or_else(|| "?".to_owned(), |v| format!("{v:.1}")),
                f.restart_samples,
                fmt_steal(f.steal_ms)
            )
        )
    );
    let _ = writeln!(
        out,
        "bridge between hosts (a sensor frame published on one host's iceoryx2, through its \
         bridge, Zenoh over 127.0.0.1 and the other host's bridge, received there): {}",
        report.bridge.as_ref().map_or_else(
            || NOT_MEASURED.to_owned(),
            |b| format!(
                "p50 {:.1} µs, {:.1} times the local hop's {:.1} µs; {} of {} paced frames lost \
                 ({} on the local hop); frames/s offered → delivered: {}; sustained (99 % \
                 delivered) up to {} frames/s; steal {} ms",
                b.bridge_hop.p50_us,
                b.p50_ratio,
                b.local_hop.p50_us,
                b.bridge_lost,
                b.bridge_hop.samples + b.bridge_lost,
                b.local_lost,
                b.rates
                    .iter()
                    .map(|r| format!("{:.0} → {:.0}", r.offered_per_s, r.delivered_per_s))
                    .collect::<Vec<_>>()
                    .join(", "),
                b.sustained_per_s
                    .map_or_else(|| "none of the rates".to_owned(), |r| format!("{r:.0}")),
                fmt_steal(b.steal_ms)
            )
        )
    );
    let _ = writeln!(
        out,
        "rss per process (largest VmRSS sampled during a lockstep run of {}; anon = RssAnon): {}",
        t.scenario,
        data.rss.as_ref().map_or_else(
            || NOT_MEASURED.to_owned(),
            |rss| rss
                .processes
                .iter()
                .map(|p| format!(
                    "{} {} KiB (anon {})",
                    p.name, p.peak.vm_rss_kib, p.peak.rss_anon_kib
                ))
                .collect::<Vec<_>>()
                .join(", ")
        )
    );
    match &report.allocations {
        None => {
            let _ = writeln!(out, "allocations per tick: {NOT_MEASURED}");
        }
        Some(section) => {
            let _ = writeln!(out, "allocations per tick ({}):", section.method);
            for (run, processes) in &section.runs {
                let counts: Vec<String> = processes
                    .iter()
                    .map(|(name, p)| match (p.loop_allocations, p.per_tick) {
                        (Some(n), Some(per_tick)) => {
                            format!(
                                "{name} {n} over {} ticks ({per_tick:.3}/tick)",
                                p.loop_ticks
                            )
                        }
                        _ => format!("{name} not counted"),
                    })
                    .collect();
                let _ = writeln!(out, "  {run}: {}", counts.join(", "));
            }
            let _ = writeln!(out, "  publish path: {}", section.publish_path);
        }
    }
    out
}

fn yes_no(value: bool) -> &'static str {
    if value { "yes" } else { "no (refused)" }
}
