//! The SVG plots of the `--out` report: a latency histogram per transport cell, the composer's
//! wake-up lateness over time with the machine's stalls (from the gap probe) marked, and end to
//! end and CPU per tick against the number of modules.
//!
//! Pure: samples in, SVG text out (plotters' SVG backend; text is laid out by the viewer).

use super::gap::CpuProbe;
use super::report::{RatePointSection, ScalingPointSection, ScalingSection};
use super::stats::log_histogram;
use super::tick::{ComposerTickRun, DEADLINE_BUDGET_NS, MissCause};
use plotters::prelude::*;

/// Bars of a latency histogram.
pub const HISTOGRAM_BINS: usize = 60;

/// Why a plot could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Nothing to plot.
    #[error("no samples to plot")]
    Empty,
    /// plotters refused to draw.
    #[error("cannot draw the plot: {0}")]
    Draw(String),
}

fn draw_error(error: impl std::fmt::Display) -> PlotError {
    PlotError::Draw(error.to_string())
}

/// A histogram of `samples_ns` on log axes (µs, and count), titled `title`.
pub fn histogram_svg(title: &str, samples_ns: &[u64]) -> Result<String, PlotError> {
    let bins = log_histogram(samples_ns, HISTOGRAM_BINS);
    let (Some(first), Some(last)) = (bins.first(), bins.last()) else {
        return Err(PlotError::Empty);
    };
    let low = first.low_us * 0.9;
    let high = (last.high_us * 1.1).max(low * 1.5);
    let peak = bins.iter().map(|b| b.count).max().unwrap_or(1) as f64;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (720, 400)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d((low..high).log_scale(), (0.8..peak * 1.5).log_scale())
            .map_err(draw_error)?;
        chart
            .configure_mesh()
            .x_desc("one-way latency (µs, log)")
            .y_desc("samples (log)")
            .draw()
            .map_err(draw_error)?;
        chart
            .draw_series(bins.iter().filter(|b| b.count > 0).map(|b| {
                Rectangle::new(
                    [(b.low_us, 0.8), (b.high_us, b.count as f64)],
                    BLUE.mix(0.6).filled(),
                )
            }))
            .map_err(draw_error)?;
        root.present().map_err(draw_error)?;
    }
    Ok(svg)
}

/// The composer's wake-up lateness per tick over time (log ms), misses coloured by whose they
/// are, the deadline budget as a line, and every stall of the gap probe as a shaded band (red:
/// the composer's CPU, grey: the others).
pub fn lateness_svg(run: &ComposerTickRun, composer_cpu: usize) -> Result<String, PlotError> {
    let records = &run.loop_run.records;
    let Some(first) = records.first() else {
        return Err(PlotError::Empty);
    };
    let origin_ns = first.scheduled_ns;
    let seconds = |ns: u64| ns.saturating_sub(origin_ns) as f64 / 1e9;
    let end_s = records.last().map_or(1.0, |r| seconds(r.done_ns)).max(0.1);
    let lateness_ms = |ns: u64| (ns as f64 / 1e6).max(0.001);
    let top = records
        .iter()
        .map(|r| lateness_ms(r.lateness_ns()))
        .fold(DEADLINE_BUDGET_NS as f64 / 1e6, f64::max)
        * 2.0;
    let (_, misses) = run.misses();
    let mut cause = vec![None; records.len()];
    for miss in &misses {
        cause[miss.record] = Some(miss.cause);
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "Composer wake-up lateness on the 50 ms grid (bands: machine stalls)",
                ("sans-serif", 18),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..end_s, (0.001..top).log_scale())
            .map_err(draw_error)?;
        chart
            .configure_mesh()
            .x_desc("time since the first grid point (s)")
            .y_desc("lateness (ms, log)")
            .draw()
            .map_err(draw_error)?;
        for probe in &run.probes {
            draw_stalls(&mut chart, probe, composer_cpu, &seconds, top)?;
        }
        let budget = DEADLINE_BUDGET_NS as f64 / 1e6;
        chart
            .draw_series(std::iter::once(PathElement::new(
                [(0.0, budget), (end_s, budget)],
                BLACK.stroke_width(1),
            )))
            .map_err(draw_error)?
            .label("5 ms budget")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], BLACK));
        let point = |i: usize, colour: RGBColor| {
            let r = &records[i];
            Circle::new(
                (seconds(r.scheduled_ns), lateness_ms(r.lateness_ns())),
                2,
                colour.filled(),
            )
        };
        let series = [
            (None, BLUE, "on time"),
            (
                Some(MissCause::Machine),
                RGBColor(230, 140, 0),
                "missed: machine",
            ),
            (Some(MissCause::Own), RED, "missed: own"),
        ];
        for (wanted, colour, label) in series {
            chart
                .draw_series(
                    (0..records.len())
                        .filter(|i| cause[*i] == wanted)
                        .map(|i| point(i, colour)),
                )
                .map_err(draw_error)?
                .label(label)
                .legend(move |(x, y)| Circle::new((x + 8, y), 3, colour.filled()));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(draw_error)?;
        root.present().map_err(draw_error)?;
    }
    Ok(svg)
}

/// A plotted series: its label, its colour and its points.
type Series = (&'static str, RGBColor, Vec<(f64, f64)>);

/// End to end p50 and p99 and the total CPU per tick (µs, log) against the module count (log),
/// a marked point per count and series, with the p99 target as a line.
pub fn scaling_svg(section: &ScalingSection) -> Result<String, PlotError> {
    let points = (section.modules.iter()).map(|p: &ScalingPointSection| {
        (
            p.modules as f64,
            p.e2e_p50_us,
            p.e2e_p99_us,
            &p.cpu_per_tick_us,
        )
    });
    log_log_svg(
        &format!(
            "End to end and CPU per tick against the module count ({:.0} ms tick)",
            section.period_ms
        ),
        "module processes (log)",
        latency_and_cpu(points),
        section.target_p99_us,
    )
}

/// The same against the tick rate, three modules, with the fastest rate's p99 target.
pub fn scaling_rate_svg(section: &ScalingSection) -> Result<String, PlotError> {
    let points = (section.rate.iter().flatten()).map(|p: &RatePointSection| {
        (
            p.tick_hz as f64,
            p.e2e_p50_us,
            p.e2e_p99_us,
            &p.cpu_per_tick_us,
        )
    });
    log_log_svg(
        "End to end and CPU per tick against the tick rate (three modules)",
        "ticks per second (log)",
        latency_and_cpu(points),
        section.target_rate_p99_us,
    )
}

/// The series of the scaling plots from (x, e2e p50 µs, e2e p99 µs, CPU per tick by process)
/// per point: p50, p99 and every process's CPU per tick.
fn latency_and_cpu<'a>(
    points: impl Iterator<Item = (f64, f64, f64, &'a std::collections::BTreeMap<String, f64>)>,
) -> [Series; 3] {
    let (mut p50, mut p99, mut cpu) = (Vec::new(), Vec::new(), Vec::new());
    for (x, p50_us, p99_us, cpu_us) in points {
        p50.push((x, p50_us.max(1.0)));
        p99.push((x, p99_us.max(1.0)));
        cpu.push((x, cpu_us.get("total").copied().unwrap_or(0.0).max(1.0)));
    }
    [
        ("e2e p50", BLUE, p50),
        ("e2e p99", RED, p99),
        ("CPU per tick, every process", RGBColor(0, 140, 0), cpu),
    ]
}

/// Series of µs (log) against a count or rate (log), a marked point each, with a p99 target.
fn log_log_svg(
    caption: &str,
    x_desc: &str,
    series: [Series; 3],
    target: f64,
) -> Result<String, PlotError> {
    let xs = || {
        series
            .iter()
            .flat_map(|(_, _, xy)| xy.iter().map(|&(x, _)| x))
    };
    if xs().next().is_none() {
        return Err(PlotError::Empty);
    }
    let values = || {
        series
            .iter()
            .flat_map(|(_, _, xy)| xy.iter().map(|&(_, y)| y))
    };
    let top = values().fold(target, f64::max) * 2.0;
    let bottom = values().fold(f64::INFINITY, f64::min) / 2.0;
    let left = xs().fold(f64::INFINITY, f64::min) * 0.8;
    let right = xs().fold(1.0, f64::max) * 1.3;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (720, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(caption, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d((left..right).log_scale(), (bottom..top).log_scale())
            .map_err(draw_error)?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc("µs (log)")
            .draw()
            .map_err(draw_error)?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                [(left, target), (right, target)],
                BLACK.stroke_width(1),
            )))
            .map_err(draw_error)?
            .label(format!("p99 target {target:.0} µs"))
            .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], BLACK));
        for (label, colour, xy) in series {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    xy.clone(),
                    colour.stroke_width(2),
                )))
                .map_err(draw_error)?
                .label(label)
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], colour));
            chart
                .draw_series(xy.iter().map(|&p| Circle::new(p, 3, colour.filled())))
                .map_err(draw_error)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(draw_error)?;
        root.present().map_err(draw_error)?;
    }
    Ok(svg)
}

type LatenessChart<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<
        plotters::coord::types::RangedCoordf64,
        plotters::coord::combinators::LogCoord<f64>,
    >,
>;

fn draw_stalls(
    chart: &mut LatenessChart<'_, '_>,
    probe: &CpuProbe,
    composer_cpu: usize,
    seconds: &impl Fn(u64) -> f64,
    top: f64,
) -> Result<(), PlotError> {
    let colour = if probe.cpu == composer_cpu {
        RED.mix(0.25)
    } else {
        BLACK.mix(0.2)
    };
    chart
        .draw_series(probe.stalls.iter().map(|stall| {
            // At least 1 ms wide, so that short stalls stay visible on a long run.
            let from = seconds(stall.from_ns);
            let to = seconds(stall.to_ns).max(from + 0.001);
            Rectangle::new([(from, 0.001), (to, top)], colour.filled())
        }))
        .map_err(draw_error)?
        .label(format!("stall cpu{}", probe.cpu))
        .legend(move |(x, y)| Rectangle::new([(x, y - 4), (x + 16, y + 4)], colour.filled()));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gap::Stall;
    use crate::tick::{LoopRun, TickRecord};

    #[test]
    fn the_scaling_plot_has_a_point_per_module_count_and_series() {
        let data = crate::report::BenchData {
            scaling: Some(crate::report::scaling_tests::run(1_500)),
            ..Default::default()
        };
        let report = crate::report::BenchReport::from_data(&data);
        let section = report.scaling.as_ref().unwrap();
        let svg = scaling_svg(section).unwrap();
        // Three measured counts (1, 8, 32), three series (p50, p99, CPU).
        assert_eq!(svg.matches("<circle").count(), 3 * 3, "{svg}");
        for label in ["e2e p50", "e2e p99", "CPU per tick", "p99 target 2000"] {
            assert!(svg.contains(label), "{label}");
        }
        let mut empty = section.clone();
        empty.modules.clear();
        assert!(matches!(scaling_svg(&empty), Err(PlotError::Empty)));

        let svg = scaling_rate_svg(section).unwrap();
        // Two measured rates (20, 1000 Hz), three series.
        assert_eq!(svg.matches("<circle").count(), 2 * 3, "{svg}");
        assert!(svg.contains("p99 target 300"), "{svg}");
        empty.rate = None;
        assert!(matches!(scaling_rate_svg(&empty), Err(PlotError::Empty)));
    }

    #[test]
    fn a_histogram_is_an_svg_with_its_title() {
        let samples: Vec<u64> = (1..500).map(|i| 3_000 + i * 97).collect();
        let svg = histogram_svg("iceoryx2 one core", &samples).unwrap();
        assert!(svg.contains("<svg"));
        assert!(svg.contains("iceoryx2 one core"));
        assert!(matches!(histogram_svg("x", &[]), Err(PlotError::Empty)));
    }

    #[test]
    fn the_lateness_plot_marks_stalls_and_misses() {
        let records: Vec<TickRecord> = (0..20)
            .map(|i| TickRecord {
                index: i,
                skipped: 0,
                scheduled_ns: 1_000_000_000 + i * 50_000_000,
                woke_ns: 1_000_000_000 + i * 50_000_000 + if i == 7 { 20_000_000 } else { 80_000 },
                done_ns: 1_000_000_000 + i * 50_000_000 + if i == 7 { 20_100_000 } else { 120_000 },
            })
            .collect();
        let run = ComposerTickRun {
            loop_run: LoopRun {
                records,
                fifo: true,
                pinned: true,
                stale_ticks: 0,
                fresh_frames: 60,
                publish_errors: 0,
                phases: Vec::new(),
            },
            probes: vec![CpuProbe {
                cpu: 0,
                fifo: true,
                pinned: true,
                window_ns: (1_000_000_000, 2_000_000_000),
                wakes: 1000,
                stall_count: 1,
                stalls: vec![Stall {
                    cpu: 0,
                    from_ns: 1_350_000_000,
                    to_ns: 1_370_000_000,
                }],
                stalled_ns: 20_000_000,
                max_lateness_ns: 20_000_000,
            }],
            hog: vec![],
            memory_locked: true,
            steal_ms: None,
            feed_ok: true,
        };
        let svg = lateness_svg(&run, 0).unwrap();
        assert!(svg.contains("stall cpu0"));
        assert!(svg.contains("missed: machine"));
        assert!(svg.contains("5 ms budget"));
    }
}
