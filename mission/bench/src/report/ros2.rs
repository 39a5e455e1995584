//! The `ros2` section of the report: the ROS 2 bridge's cost ([`crate::ros2`]), real-time runs
//! of `small` without and with `--ros2`, and its lines in the text form.

use crate::ros2::{Ros2Run, Ros2Setting, WARMUP_TICKS, WINDOW_END_TICK};
use crate::stats::LatencyStats;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// The key of the total in the CPU-per-tick maps.
pub const TOTAL: &str = "total";

/// The `ros2` section.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Ros2Section {
    /// The scenario run (`pfnav run small --realtime`, with and without `--ros2`).
    pub scenario: String,
    /// Runs per setting.
    pub runs: u32,
    /// The DDS domain of the bench's runs.
    pub domain: u16,
    /// Ticks measured without the bridge, over the runs.
    pub ticks_without: u64,
    /// With it.
    pub ticks_with: u64,
    /// The bridge process's CPU (user + system) per tick, µs.
    pub bridge_cpu_per_tick_us: Option<f64>,
    /// The bridge's loop allocations per tick, counted inside it (its status reports).
    pub bridge_allocations_per_tick: Option<f64>,
    /// DDS writes RustDDS refused the bridge, meanwhile.
    pub bridge_faults: Option<u64>,
    /// The composer's CPU per tick without the bridge, µs.
    pub composer_cpu_per_tick_us_without: Option<f64>,
    /// With it.
    pub composer_cpu_per_tick_us_with: Option<f64>,
    /// The composer's deadline misses without the bridge (woke more than 5 ms late).
    pub composer_misses_without: Option<u64>,
    /// With it.
    pub composer_misses_with: Option<u64>,
    /// CPU per tick of every process without the bridge, µs, by process, and `total`.
    pub cpu_per_tick_us_without: BTreeMap<String, f64>,
    /// With it.
    pub cpu_per_tick_us_with: BTreeMap<String, f64>,
    /// The composer's publish of a command → its Twist in a DDS subscriber's hands, p50, µs.
    pub cmd_vel_latency_p50_us: Option<f64>,
    /// p99, µs.
    pub cmd_vel_latency_p99_us: Option<f64>,
    /// The slowest, µs.
    pub cmd_vel_latency_max_us: Option<f64>,
    /// The part of it before DDS: command publish → the bridge's write (the sample's source
    /// timestamp), p50, µs.
    pub bridge_write_p50_us: Option<f64>,
    /// p99, µs.
    pub bridge_write_p99_us: Option<f64>,
    /// Commands of the measured ticks whose Twist was heard.
    pub heard: u64,
    /// Commands of the measured ticks.
    pub sent: u64,
    /// Twists heard that matched no command.
    pub unmatched: u64,
    /// Restarts over the runs, without the bridge.
    pub restarts_without: u64,
    /// With it.
    pub restarts_with: u64,
    /// Steal the VM reported over every measured window, ms summed over CPUs.
    pub steal_ms: Option<f64>,
    /// Over the windows without the bridge.
    pub steal_ms_without: Option<f64>,
    /// With it.
    pub steal_ms_with: Option<f64>,
    /// The `/cmd_vel` latency's figures, for the table row.
    #[serde(skip)]
    pub latency: Option<LatencyStats>,
}

/// CPU per tick by process, µs, and their `total`.
fn cpu_per_tick(setting: &Ros2Setting) -> BTreeMap<String, f64> {
    let per_tick = |ns: u64| ns as f64 / setting.ticks.max(1) as f64 / 1e3;
    let mut cpu: BTreeMap<String, f64> = (setting.cpu_ns.iter())
        .map(|(name, ns)| (name.clone(), per_tick(*ns)))
        .collect();
    if !cpu.is_empty() {
        cpu.insert(TOTAL.to_owned(), per_tick(setting.cpu_ns.values().sum()));
    }
    cpu
}

pub(super) fn ros2_section(run: &Ros2Run) -> Option<Ros2Section> {
    if run.without.runs == 0 && run.with.runs == 0 {
        return None;
    }
    let without = cpu_per_tick(&run.without);
    let with = cpu_per_tick(&run.with);
    let latency = LatencyStats::from_ns(&run.with.cmd_vel_latency_ns);
    let write = LatencyStats::from_ns(&run.with.bridge_write_ns);
    let allocations = run.with.bridge_loop_allocations.and_then(|allocations| {
        (run.with.bridge_loop_ticks > 0)
            .then(|| allocations as f64 / run.with.bridge_loop_ticks as f64)
    });
    let steal_ms = match (run.without.steal_ms, run.with.steal_ms) {
        (Some(a), Some(b)) => Some(a + b),
        _ => None,
    };
    Some(Ros2Section {
        scenario: run.scenario.clone(),
        runs: run.without.runs.max(run.with.runs),
        domain: run.domain,
        ticks_without: run.without.ticks,
        ticks_with: run.with.ticks,
        bridge_cpu_per_tick_us: with.get("ros2").copied(),
        bridge_allocations_per_tick: allocations,
        bridge_faults: run.with.bridge_faults,
        composer_cpu_per_tick_us_without: without.get("composer").copied(),
        composer_cpu_per_tick_us_with: with.get("composer").copied(),
        composer_misses_without: run.without.composer_misses,
        composer_misses_with: run.with.composer_misses,
        cpu_per_tick_us_without: without,
        cpu_per_tick_us_with: with,
        cmd_vel_latency_p50_us: latency.map(|s| s.p50_us),
        cmd_vel_latency_p99_us: latency.map(|s| s.p99_us),
        cmd_vel_latency_max_us: latency.map(|s| s.max_us),
        bridge_write_p50_us: write.map(|s| s.p50_us),
        bridge_write_p99_us: write.map(|s| s.p99_us),
        heard: run.with.heard,
        sent: run.with.sent,
        unmatched: run.with.unmatched,
        restarts_without: run.without.restarts,
        restarts_with: run.with.restarts,
        steal_ms,
        steal_ms_without: run.without.steal_ms,
        steal_ms_with: run.with.steal_ms,
        latency,
    })
}

impl Ros2Section {
    /// The lines under the `/cmd_vel` row of the text form (and the Markdown rows' names).
    pub(super) fn lines(&self) -> Vec<String> {
        let us = |v: Option<f64>| v.map_or_else(|| "?".to_owned(), |v| format!("{v:.1} µs"));
        let count = |n: Option<u64>| n.map_or_else(|| "?".to_owned(), |n| n.to_string());
        let steal = |ms: Option<f64>| ms.map_or_else(|| "?".to_owned(), |ms| format!("{ms:.0}"));
        let cpu = |map: &BTreeMap<String, f64>| {
            let mut parts: Vec<String> = (map.iter())
                .filter(|(name, _)| *name != TOTAL)
                .map(|(name, us)| format!("{name} {us:.1}"))
                .collect();
            if let Some(total) = map.get(TOTAL) {
                parts.insert(0, format!("total {total:.1} µs:"));
            }
            parts.join(" ")
        };
        vec![
            format!(
                "bridge: CPU per tick {}, {} allocations per tick, {} faults; /cmd_vel heard {} of \
                 {} commands ({} unmatched); command → bridge's write p50 {}, p99 {}",
                us(self.bridge_cpu_per_tick_us),
                self.bridge_allocations_per_tick
                    .map_or_else(|| "?".to_owned(), |a| format!("{a:.1}")),
                count(self.bridge_faults),
                self.heard,
                self.sent,
                self.unmatched,
                us(self.bridge_write_p50_us),
                us(self.bridge_write_p99_us),
            ),
            format!(
                "composer without / with the bridge: CPU per tick {} / {}, deadline misses {} / {}",
                us(self.composer_cpu_per_tick_us_without),
                us(self.composer_cpu_per_tick_us_with),
                count(self.composer_misses_without),
                count(self.composer_misses_with),
            ),
            format!(
                "CPU per tick without the bridge ({} ticks, steal {} ms): {}",
                self.ticks_without,
                steal(self.steal_ms_without),
                cpu(&self.cpu_per_tick_us_without)
            ),
            format!(
                "CPU per tick with the bridge ({} ticks, steal {} ms): {}",
                self.ticks_with,
                steal(self.steal_ms_with),
                cpu(&self.cpu_per_tick_us_with)
            ),
        ]
    }
}

/// The trailer line of the text form.
pub(super) fn ros2_trailer(out: &mut String, section: &Ros2Section) {
    let _ = writeln!(
        out,
        "ros2: {} real-time run(s) each of `pfnav run {} --realtime` without and with --ros2 (the \
         built-in launch, alternating, no hog), ticks {WARMUP_TICKS}-{WINDOW_END_TICK} of each \
         measured; /cmd_vel latency = the composer's publish of a command (its stamp) → the \
         Twist in the hands of the bench's RustDDS subscriber (reliable, domain {}, localhost), \
         each Twist told by its writer's sequence number and checked by its value; restarts \
         without / with: {} / {}",
        section.runs,
        section.scenario,
        section.domain,
        section.restarts_without,
        section.restarts_with,
    );
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::report::{BenchData, BenchReport, render_text};

    pub(crate) fn run() -> Ros2Run {
        let setting = |bridge: bool| Ros2Setting {
            bridge,
            runs: 1,
            ticks: 100,
            cpu_ns: if bridge {
                BTreeMap::from([
                    ("composer".to_owned(), 2_000_000),
                    ("ros2".to_owned(), 30_000_000),
                ])
            } else {
                BTreeMap::from([("composer".to_owned(), 1_900_000)])
            },
            composer_misses: Some(u64::from(bridge)),
            bridge_loop_ticks: if bridge { 99 } else { 0 },
            bridge_loop_allocations: bridge.then_some(5_544),
            bridge_faults: bridge.then_some(0),
            restarts: 0,
            sent: if bridge { 100 } else { 0 },
            heard: if bridge { 98 } else { 0 },
            unmatched: 0,
            cmd_vel_latency_ns: if bridge {
                (1..=98).map(|i| i * 10_000).collect()
            } else {
                Vec::new()
            },
            bridge_write_ns: if bridge { vec![50_000; 98] } else { Vec::new() },
            steal_ms: Some(2.0),
        };
        Ros2Run {
            scenario: "small".to_owned(),
            domain: 7,
            run_ids: vec!["1-a".to_owned(), "1-b".to_owned()],
            without: setting(false),
            with: setting(true),
        }
    }

    #[test]
    fn the_json_has_the_bridge_s_cost_and_the_composer_without_and_with() {
        let data = BenchData {
            ros2: Some(run()),
            ..BenchData::default()
        };
        let json = serde_json::to_value(BenchReport::from_data(&data)).unwrap();
        let section = &json["ros2"];
        assert_eq!(section["bridge_cpu_per_tick_us"], 300.0);
        assert_eq!(section["bridge_allocations_per_tick"], 56.0);
        assert_eq!(section["composer_cpu_per_tick_us_without"], 19.0);
        assert_eq!(section["composer_cpu_per_tick_us_with"], 20.0);
        assert_eq!(section["composer_misses_without"], 0);
        assert_eq!(section["composer_misses_with"], 1);
        assert_eq!(section["cpu_per_tick_us_with"]["total"], 320.0);
        assert_eq!(section["cmd_vel_latency_p50_us"], 490.0);
        assert_eq!(section["cmd_vel_latency_p99_us"], 980.0);
        assert_eq!(section["cmd_vel_latency_max_us"], 980.0);
        assert_eq!(section["bridge_write_p50_us"], 50.0);
        assert_eq!(
            (section["heard"].as_u64(), section["sent"].as_u64()),
            (Some(98), Some(100))
        );
        assert_eq!(section["steal_ms"], 4.0);
        let text = render_text(&BenchReport::from_data(&data), &data);
        for expected in [
            "ros2 /cmd_vel",
            "bridge: CPU per tick 300.0 µs, 56.0 allocations per tick, 0 faults; /cmd_vel heard \
             98 of 100 commands",
            "composer without / with the bridge: CPU per tick 19.0 µs / 20.0 µs, deadline misses \
             0 / 1",
            "CPU per tick with the bridge (100 ticks, steal 2 ms): total 320.0 µs: composer 20.0 \
             ros2 300.0",
            "ros2: 1 real-time run(s) each of `pfnav run small --realtime`",
        ] {
            assert!(text.contains(expected), "{expected:?} missing from\n{text}");
        }
        let empty = BenchData::default();
        let text = render_text(&BenchReport::from_data(&empty), &empty);
        let unmeasured = format!("{:<34} {}", "ros2 bridge", crate::report::NOT_MEASURED);
        assert!(text.contains(&unmeasured), "{text}");
    }
}
