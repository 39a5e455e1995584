//! The `scaling` section of the report: end to end and CPU per tick against the number of
//! module processes ([`crate::scaling`]), with the one-module point as the baseline of the
//! ratios, and its lines in the text form.

use crate::scaling::{COMPOSE, ScalingRun, TARGET_P99_US};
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
    /// The tick rate axis (100-1000 Hz): null, not measured (a run has no tick period setting).
    pub rate: Option<Vec<ScalingPointSection>>,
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
    let every_slot = crate::scaling::MODULE_COUNTS[crate::scaling::MODULE_COUNTS.len() - 1];
    let meets_target = (modules.iter())
        .find(|p| p.modules == every_slot)
        .map(|p| p.e2e_p99_us < TARGET_P99_US);
    Some(ScalingSection {
        frames: run.frames,
        period_ms: frames::TickPeriod::DEFAULT.ns() as f64 / 1e6,
        compose: format!(
            "{}_{DEFAULT_COMPOSE_DEADLINE_MS}ms",
            COMPOSE.replace('-', "_")
        ),
        loaded: run.loaded,
        modules,
        target_p99_us: TARGET_P99_US,
        meets_target,
        rate: None,
    })
}

impl ScalingPointSection {
    /// `total 80.1 µs (composer 12.0, avoid 30.1, ...)`.
    pub(super) fn cpu_line(&self) -> String {
        let kinds: Vec<String> = (self.cpu_per_tick_us.iter())
            .filter(|(kind, _)| *kind != TOTAL)
            .map(|(kind, us)| format!("{kind} {us:.1}"))
            .collect();
        format!(
            "total {:.1} µs ({})",
            self.cpu_per_tick_us.get(TOTAL).copied().unwrap_or(0.0),
            kinds.join(", ")
        )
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
         a composer process composing {}, {}; target p99 < {:.0} µs with 32 modules: {}; the \
         rate axis (100-1000 Hz) is not measured (a run has no tick period setting)",
        section.frames,
        section.period_ms,
        section.compose,
        if section.loaded {
            "every CPU loaded by the nice-19 hog"
        } else {
            "the hog did not run on every CPU"
        },
        section.target_p99_us,
        match section.meets_target {
            Some(true) => "met",
            Some(false) => "missed",
            None => "not measured",
        }
    );
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::report::{BenchData, BenchReport, render_text};
    use crate::scaling::ScalingPoint;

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
        assert!(section["rate"].is_null());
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
        assert!(json(nothing)["scaling"].is_null());
    }

    #[test]
    fn the_text_has_a_row_per_module_count_and_says_the_rate_is_not_measured() {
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
        assert!(
            text.contains("the rate axis (100-1000 Hz) is not measured"),
            "{text}"
        );
        let empty = BenchData::default();
        let text = render_text(&BenchReport::from_data(&empty), &empty);
        assert!(text.contains("scaling                            not measured in this run"));
    }
}
