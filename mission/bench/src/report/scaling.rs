//! The `scaling` section of the report: end to end and CPU per tick against the number of
//! module processes ([`crate::scaling`]), with the one-module point as the baseline of the
//! ratios, and against the tick rate with the three built-ins; its lines in the text form.

use crate::scaling::{
    COMPOSE, RATES_HZ, RatePoint, ScalingRun, TARGET_MISS_SHARE, TARGET_P99_US, TARGET_RATE_P99_US,
};
use crate::stats::LatencyStats;
use launch::node::DEFAULT_COMPOSE_DEADLINE_MS;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// The key of the total in [`ScalingPointSection::cpu_per_tick_us`].
pub const TOTAL: &str = "total";

/// One module count of the `scaling` section.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ScalingPointSection {
    /// Module processes (slots `0..modules`), all active.
    pub modules: usize,
    /// Sensor publish → command in hand, p50, µs.
    pub e2e_p50_us: f64,
    /// p99, µs.
    pub e2e_p99_us: f64,
    /// p99.9, µs.
    pub e2e_p999_us: f64,
    /// The slowest, µs.
    pub e2e_max_us: f64,
    /// Measured ticks with a command (the samples).
    pub ticks: u64,
    /// Measured ticks without a command within 45 ms.
    pub missing: u64,
    /// CPU time (user + system) per measured tick, µs: `total` (every process) and by process
    /// kind (`composer`, `avoid`, `compass`, `mapnavi`, `compass_copy`: all copies together).
    pub cpu_per_tick_us: BTreeMap<String, f64>,
    /// The composer's CPU per tick, µs.
    pub composer_cpu_per_tick_us: f64,
    /// The composer's deadline misses meanwhile (woke more than 5 ms late), from its status;
    /// null if its status did not cover the window.
    pub composer_misses: Option<u64>,
    /// Ticks on which the composer forbade forward motion for a stale Avoid, meanwhile.
    pub fail_safe_ticks: Option<u64>,
    /// e2e p99 over the one-module p99 of the same run.
    pub p99_over_one_module: Option<f64>,
    /// Total CPU per tick over the one-module total of the same run.
    pub cpu_over_one_module: Option<f64>,
    /// Steal reported meanwhile, in ms summed over CPUs.
    pub steal_ms: Option<f64>,
}

/// One tick rate of the `scaling` section, with the three built-in modules.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RatePointSection {
    /// Ticks per second.
    pub tick_hz: u64,
    /// Measured ticks.
    pub ticks: u64,
    /// Ticks the harness (the driver's part) skipped, held up past half a tick.
    pub skipped: u64,
    /// Sensor publish → command in hand, p50, µs, of the commands that came within the tick.
    pub e2e_p50_us: f64,
    /// p99, µs.
    pub e2e_p99_us: f64,
    /// p99.9, µs.
    pub e2e_p999_us: f64,
    /// The slowest, µs.
    pub e2e_max_us: f64,
    /// Ticks whose command did not come within the tick.
    pub missing: u64,
    /// Ticks whose command came later than the tick or not at all.
    pub late: u64,
    /// Of those, the ticks during a stall of the machine (the gap probe's, > 2 ms).
    pub late_in_stalls: u64,
    /// Ticks during such a stall; null without a real-time gap probe.
    pub stalled_ticks: Option<u64>,
    /// The composer's deadline misses (woke more than a tenth of the tick past its deadline),
    /// from its status; null if its status did not cover the window.
    pub composer_misses: Option<u64>,
    /// The composer's misses beyond the stalled ticks, over the ticks.
    pub composer_miss_share: Option<f64>,
    /// CPU time (user + system) per tick, µs: `total` and by process.
    pub cpu_per_tick_us: BTreeMap<String, f64>,
    /// Every process's CPU over the wall time, in CPUs (1.0: one CPU's whole time).
    pub cpu_share: f64,
    /// Ticks on which the composer forbade forward motion for a stale Avoid, meanwhile.
    pub fail_safe_ticks: Option<u64>,
    /// Steal reported meanwhile, in ms summed over CPUs.
    pub steal_ms: Option<f64>,
}

/// The `scaling` section.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ScalingSection {
    /// Measured ticks per module count.
    pub frames: usize,
    /// The tick period, ms.
    pub period_ms: f64,
    /// How the composer composed (`on_answers_10ms`, as the built-in launch runs it).
    pub compose: String,
    /// Whether the CPU hog ran on every CPU meanwhile.
    pub loaded: bool,
    /// Per module count measured, in increasing order.
    pub modules: Vec<ScalingPointSection>,
    /// The target: e2e p99 at the largest count under this, µs.
    pub target_p99_us: f64,
    /// Whether the largest count measured is [`crate::scaling::MODULE_COUNTS`]'s last (every
    /// slot) and its p99 is under the target; null if it was not measured.
    pub meets_target: Option<bool>,
    /// Per tick rate measured with the three built-in modules, in increasing order; null if
    /// none was.
    pub rate: Option<Vec<RatePointSection>>,
    /// The targets at the fastest rate: e2e p99 under this, µs.
    pub target_rate_p99_us: f64,
    /// And the composer's misses beyond the stalled ticks at most this share of the ticks.
    pub target_miss_share: f64,
    /// Whether the fastest rate ([`RATES_HZ`]'s last) meets both; null if it was not measured.
    pub meets_rate_target: Option<bool>,
}

fn rate_section(r: &RatePoint) -> Option<RatePointSection> {
    let stats = LatencyStats::from_ns(&r.point.latency_ns)?;
    let ticks = r.ticks.max(1) as f64;
    let mut cpu: BTreeMap<String, f64> = (r.point.cpu_ns.iter())
        .map(|(kind, ns)| (kind.clone(), *ns as f64 / ticks / 1e3))
        .collect();
    let total_ns: u64 = r.point.cpu_ns.values().sum();
    cpu.insert(TOTAL.to_owned(), total_ns as f64 / ticks / 1e3);
    let wall_ns = ticks * 1e9 / r.tick_hz as f64;
    Some(RatePointSection {
        tick_hz: r.tick_hz,
        ticks: r.ticks,
        skipped: r.skipped,
        e2e_p50_us: stats.p50_us,
        e2e_p99_us: stats.p99_us,
        e2e_p999_us: stats.p999_us,
        e2e_max_us: stats.max_us,
        missing: r.point.missing,
        late: r.late,
        late_in_stalls: r.late_in_stalls,
        stalled_ticks: r.stalled_ticks,
        composer_misses: r.point.composer_misses,
        composer_miss_share: r
            .point
            .composer_misses
            .map(|misses| misses.saturating_sub(r.stalled_ticks.unwrap_or(0)) as f64 / ticks),
        cpu_per_tick_us: cpu,
        cpu_share: total_ns as f64 / wall_ns,
        fail_safe_ticks: r.point.fail_safe_ticks,
        steal_ms: r.point.steal_ms,
    })
}

pub(super) fn scaling_section(run: &ScalingRun) -> Option<ScalingSection> {
    let per_tick = |ns: u64| ns as f64 / run.frames.max(1) as f64 / 1e3;
    let mut modules: Vec<ScalingPointSection> = (run.points.iter())
        .filter_map(|p| {
            let stats = LatencyStats::from_ns(&p.latency_ns)?;
            let mut cpu: BTreeMap<String, f64> = (p.cpu_ns.iter())
                .map(|(kind, ns)| (kind.clone(), per_tick(*ns)))
                .collect();
            cpu.insert(TOTAL.to_owned(), per_tick(p.cpu_ns.values().sum()));
            Some(ScalingPointSection {
                modules: p.modules,
                e2e_p50_us: stats.p50_us,
                e2e_p99_us: stats.p99_us,
                e2e_p999_us: stats.p999_us,
                e2e_max_us: stats.max_us,
                ticks: stats.samples,
                missing: p.missing,
                composer_cpu_per_tick_us: cpu.get("composer").copied().unwrap_or(0.0),
                cpu_per_tick_us: cpu,
                composer_misses: p.composer_misses,
                fail_safe_ticks: p.fail_safe_ticks,
                p99_over_one_module: None,
                cpu_over_one_module: None,
                steal_ms: p.steal_ms,
            })
        })
        .collect();
    if modules.is_empty() {
        return None;
    }
    let base = modules
        .iter()
        .find(|p| p.modules == 1)
        .map(|p| (p.e2e_p99_us, p.cpu_per_tick_us[TOTAL]));
    if let Some((p99, cpu)) = base {
        for point in &mut modules {
            point.p99_over_one_module = (p99 > 0.0).then(|| point.e2e_p99_us / p99);
            point.cpu_over_one_module = (cpu > 0.0).then(|| point.cpu_per_tick_us[TOTAL] / cpu);
        }
    }
    let rates: Vec<RatePointSection> = run.rates.iter().filter_map(rate_section).collect();
    let fastest = RATES_HZ[RATES_HZ.len() - 1];
    let meets_rate_target = (rates.iter()).find(|r| r.tick_hz == fastest).map(|r| {
        r.e2e_p99_us < TARGET_RATE_P99_US
            && r.composer_miss_share
                .is_some_and(|share| share <= TARGET_MISS_SHARE)
    });
    if modules.is_empty() && rates.is_empty() {
        return None;
    }
    let every_slot = crate::scaling::MODULE_COUNTS[crate::scaling::MODULE_COUNTS.len() - 1];
    let meets_target = (modules.iter())
        .find(|p| p.modules == every_slot)
        .map(|p| p.e2e_p99_us < TARGET_P99_US);
    Some(ScalingSection {
        frames: run.frames,
        period_ms: frames::TickPeriod::DEFAULT.ms(),
        compose: format!(
            "{}_{DEFAULT_COMPOSE_DEADLINE_MS}ms",
            COMPOSE.replace('-', "_")
        ),
        loaded: run.loaded,
        modules,
        target_p99_us: TARGET_P99_US,
        meets_target,
        rate: (!rates.is_empty()).then_some(rates),
        target_rate_p99_us: TARGET_RATE_P99_US,
        target_miss_share: TARGET_MISS_SHARE,
        meets_rate_target,
    })
}

impl RatePointSection {
    /// The latencies as a row's figures: the commands that came within the tick.
    pub(super) fn stats(&self) -> LatencyStats {
        LatencyStats {
            samples: self.ticks - self.missing,
            p50_us: self.e2e_p50_us,
            p99_us: self.e2e_p99_us,
            p999_us: self.e2e_p999_us,
            max_us: self.e2e_max_us,
        }
    }

    /// The row's name.
    pub(super) fn name(&self) -> String {
        format!("scaling {} Hz, 3 modules", self.tick_hz)
    }

    /// `late 3 (1 in stalls), stalled ticks 12, composer misses 4 (0.04 % beyond the stalls),
    /// CPU 0.31 of a CPU`.
    pub(super) fn misses_line(&self) -> String {
        let count = |n: Option<u64>| n.map_or_else(|| "?".to_owned(), |n| n.to_string());
        format!(
            "late {} ({} in stalls), stalled ticks {}, composer misses {} ({} beyond the \
             stalls), skipped by the harness {}, every process {:.2} of a CPU",
            self.late,
            self.late_in_stalls,
            count(self.stalled_ticks),
            count(self.composer_misses),
            self.composer_miss_share
                .map_or_else(|| "?".to_owned(), |s| format!("{:.3} %", s * 100.0)),
            self.skipped,
            self.cpu_share
        )
    }
}

impl ScalingPointSection {
    /// `total 80.1 µs (composer 12.0, avoid 30.1, ...)`.
    pub(super) fn cpu_line(&self) -> String {
        cpu_line(&self.cpu_per_tick_us)
    }

    /// `composer misses 0, missing 0, fail-safe ticks 0, p99 ×1.40 and CPU ×9.8 of 1 module`.
    pub(super) fn misses_line(&self) -> String {
        let count = |n: Option<u64>| n.map_or_else(|| "?".to_owned(), |n| n.to_string());
        let ratio = |r: Option<f64>| r.map_or_else(|| "?".to_owned(), |r| format!("×{r:.2}"));
        format!(
            "composer misses {}, missing {}, fail-safe ticks {}; p99 {} and CPU {} of 1 module",
            count(self.composer_misses),
            self.missing,
            count(self.fail_safe_ticks),
            ratio(self.p99_over_one_module),
            ratio(self.cpu_over_one_module)
        )
    }
}

/// The trailer line of the text form.
pub(super) fn scaling_trailer(out: &mut String, section: &ScalingSection) {
    let _ = writeln!(
        out,
        "scaling: {} real sensor frames every {:.0} ms per module count (1 Avoid alone, 3 the \
         built-ins, more the built-ins and copies of Compass in slots 3..), every module active, \
         a composer process composing {}, {}; target p99 < {:.0} µs with 32 modules: {}; by \
         rate, the three built-ins for the same robot time; target at {} Hz p99 < {:.0} µs and \
         composer misses beyond the machine's stalls <= {:.1} % of ticks: {}",
        section.frames,
        section.period_ms,
        section.compose,
        if section.loaded {
            "every CPU loaded by the nice-19 hog"
        } else {
            "the hog did not run on every CPU"
        },
        section.target_p99_us,
        verdict(section.meets_target),
        RATES_HZ[RATES_HZ.len() - 1],
        section.target_rate_p99_us,
        section.target_miss_share * 100.0,
        verdict(section.meets_rate_target),
    );
}

/// `total 80.1 µs (composer 12.0, avoid 30.1, ...)` of CPU per tick by process kind.
pub(super) fn cpu_line(cpu_per_tick_us: &BTreeMap<String, f64>) -> String {
    let kinds: Vec<String> = (cpu_per_tick_us.iter())
        .filter(|(kind, _)| *kind != TOTAL)
        .map(|(kind, us)| format!("{kind} {us:.1}"))
        .collect();
    format!(
        "total {:.1} µs ({})",
        cpu_per_tick_us.get(TOTAL).copied().unwrap_or(0.0),
        kinds.join(", ")
    )
}

fn verdict(met: Option<bool>) -> &'static str {
    match met {
        Some(true) => "met",
        Some(false) => "missed",
        None => "not measured",
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::report::{BenchData, BenchReport, render_text};
    use crate::scaling::{RatePoint, ScalingPoint};

    /// A tick rate's 100 ticks, 99 of `us` and one of `top_us`, `misses` composer misses of
    /// which `stalled` fell in the machine's stalls.
    fn rate(tick_hz: u64, us: u64, top_us: u64, misses: u64, stalled: u64) -> RatePoint {
        RatePoint {
            tick_hz,
            point: ScalingPoint {
                modules: 3,
                latency_ns: (0..99)
                    .map(|_| us * 1_000)
                    .chain([top_us * 1_000])
                    .collect(),
                cpu_ns: BTreeMap::from([("composer".to_owned(), 2_000_000)]),
                composer_misses: Some(misses),
                ..ScalingPoint::default()
            },
            ticks: 100,
            skipped: 0,
            late: 1,
            late_in_stalls: 1,
            stalled_ticks: Some(stalled),
        }
    }

    /// A run of 1, 8 and 32 modules over 10 frames: latencies of `base_us` and ten times that
    /// at the top, CPU by kind.
    pub(crate) fn run(p99_32_us: u64) -> ScalingRun {
        let point = |modules: usize, us: u64, top_us: u64| {
            let mut cpu_ns = BTreeMap::from([
                ("composer".to_owned(), 10_000 * modules as u64),
                ("avoid".to_owned(), 50_000),
            ]);
            if modules > 3 {
                cpu_ns.insert("compass_copy".to_owned(), 20_000 * (modules as u64 - 3));
            }
            ScalingPoint {
                modules,
                latency_ns: (0..99)
                    .map(|_| us * 1_000)
                    .chain([top_us * 1_000])
                    .collect(),
                cpu_ns,
                missing: 1,
                answered: vec![10; modules],
                composer_misses: Some(2),
                fail_safe_ticks: Some(0),
                steal_ms: Some(3.0),
            }
        };
        ScalingRun {
            frames: 10,
            loaded: true,
            points: vec![
                point(1, 400, 800),
                point(8, 600, 1_200),
                point(32, 900, p99_32_us),
                // No sample: left out.
                ScalingPoint {
                    modules: 16,
                    ..ScalingPoint::default()
                },
            ],
            rates: vec![rate(20, 300, 600, 0, 0), rate(1000, 150, 250, 3, 3)],
        }
    }

    fn json(run: ScalingRun) -> serde_json::Value {
        let data = BenchData {
            scaling: Some(run),
            ..BenchData::default()
        };
        serde_json::to_value(BenchReport::from_data(&data)).unwrap()
    }

    #[test]
    fn the_json_has_a_point_per_measured_module_count_with_its_figures() {
        let json = json(run(1_500));
        let section = &json["scaling"];
        assert_eq!(section["frames"], 10);
        assert_eq!(section["compose"], "on_answers_10ms");
        assert_eq!(section["meets_target"], true);
        let points = section["modules"].as_array().unwrap();
        let counts: Vec<u64> = points
            .iter()
            .map(|p| p["modules"].as_u64().unwrap())
            .collect();
        assert_eq!(counts, [1, 8, 32]);
        let top = &points[2];
        for key in [
            "e2e_p50_us",
            "e2e_p99_us",
            "e2e_p999_us",
            "e2e_max_us",
            "composer_cpu_per_tick_us",
            "p99_over_one_module",
            "cpu_over_one_module",
        ] {
            assert!(top[key].is_number(), "{key}");
        }
        assert_eq!(top["ticks"], 100);
        assert_eq!(top["missing"], 1);
        assert_eq!(top["composer_misses"], 2);
        assert_eq!(top["e2e_p50_us"], 900.0);
        // 99 samples of 900 µs and one of 1,500: p99 is 900, p99.9 the slowest.
        assert_eq!(top["e2e_p999_us"], 1_500.0);
        // Per tick over the 10 measured frames: the composer's 320 µs of 32 modules, 32 µs per tick.
        assert_eq!(top["composer_cpu_per_tick_us"], 32.0);
        let cpu = &top["cpu_per_tick_us"];
        assert_eq!(cpu["compass_copy"], 58.0);
        assert_eq!(cpu["avoid"], 5.0);
        assert_eq!(cpu["total"], 32.0 + 5.0 + 58.0);
        assert_eq!(
            top["cpu_over_one_module"],
            (32.0 + 5.0 + 58.0) / (1.0 + 5.0)
        );
        assert_eq!(top["p99_over_one_module"], 900.0 / 400.0);
        assert_eq!(points[0]["p99_over_one_module"], 1.0);
    }

    #[test]
    fn the_json_has_a_point_per_rate_and_the_fastest_judged_on_p99_and_misses_beyond_stalls() {
        let report = json(run(1_500));
        let section = &report["scaling"];
        let rates = section["rate"].as_array().unwrap();
        let hz: Vec<u64> = rates
            .iter()
            .map(|r| r["tick_hz"].as_u64().unwrap())
            .collect();
        assert_eq!(hz, [20, 1000]);
        let fastest = &rates[1];
        assert_eq!(fastest["ticks"], 100);
        assert_eq!(fastest["e2e_p50_us"], 150.0);
        assert_eq!(fastest["e2e_max_us"], 250.0);
        assert_eq!(fastest["composer_misses"], 3);
        assert_eq!(fastest["composer_miss_share"], 0.0);
        // 2 ms of CPU over 100 ticks: 20 µs a tick, and over 0.1 s of wall time 2 % of a CPU.
        assert_eq!(fastest["cpu_per_tick_us"]["total"], 20.0);
        assert!((fastest["cpu_share"].as_f64().unwrap() - 0.02).abs() < 1e-12);
        assert_eq!(section["meets_rate_target"], true);

        let judged = |rate: RatePoint| {
            let mut run = run(1_500);
            run.rates = vec![rate];
            json(run)["scaling"]["meets_rate_target"].clone()
        };
        // p99 over 300 µs, or misses beyond the stalls over 0.1 % of the ticks: missed.
        assert_eq!(judged(rate(1000, 350, 400, 0, 0)), false);
        assert_eq!(judged(rate(1000, 150, 250, 5, 3)), false);
        // The fastest rate not measured: unknown.
        assert!(judged(rate(500, 150, 250, 0, 0)).is_null());
    }

    #[test]
    fn the_target_is_missed_above_2_ms_and_unknown_without_32_modules() {
        let mut slow = run(1_500);
        for sample in slow.points[2].latency_ns.iter_mut().skip(90) {
            *sample = 2_500_000;
        }
        assert_eq!(json(slow)["scaling"]["meets_target"], false);
        let mut without = run(1_500);
        without.points.retain(|p| p.modules != 32);
        assert!(json(without)["scaling"]["meets_target"].is_null());
        let mut nothing = run(1_500);
        nothing.points.retain(|p| p.modules == 16);
        nothing.rates.clear();
        assert!(json(nothing)["scaling"].is_null());
    }

    #[test]
    fn the_text_has_a_row_per_module_count_and_per_rate() {
        let data = BenchData {
            scaling: Some(run(1_500)),
            ..BenchData::default()
        };
        let text = render_text(&BenchReport::from_data(&data), &data);
        for n in [1, 8, 32] {
            assert!(text.contains(&format!("scaling {n} modules ")), "{text}");
        }
        assert!(!text.contains("scaling 16 modules"), "{text}");
        assert!(text.contains("compass_copy 58.0"), "{text}");
        assert!(text.contains("composer misses 2, missing 1"), "{text}");
        assert!(text.contains("scaling 1000 Hz, 3 modules"), "{text}");
        assert!(
            text.contains("composer misses 3 (0.000 % beyond the stalls)"),
            "{text}"
        );
        assert!(text.contains("target at 1000 Hz p99 < 300 µs"), "{text}");
        let empty = BenchData::default();
        let text = render_text(&BenchReport::from_data(&empty), &empty);
        assert!(text.contains("scaling                            not measured in this run"));
    }
}
