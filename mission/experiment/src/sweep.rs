//! The report of a noise sweep: the same trials at fractions of one noise level
//! ([`super::runner::run_sweep`]), one row per level and method with the arrivals, the mean steps
//! (a trial that does not arrive counts as the step limit, and every rendering says so), their SD,
//! collisions and wrong-corridor entries. Rendered as terminal text ([`std::fmt::Display`]),
//! Markdown, CSV, JSON and an SVG of the arrival rate and the mean steps against the level.
//!
//! Pure, like [`super::report`]: built from trial results, rendered to strings, the same input
//! giving byte-identical output.

use std::fmt::{self, Write as _};

use plotters::prelude::*;
use serde_json::{Value, json};

use super::noise::{NoiseLevel, short};
use super::report::{
    PlotError, Report, ReportError, aligned_table, csv_field, markdown_table, optional, plot_error,
    reached_cell,
};
use super::runner::SweepLevel;
use super::stats::Summary;

/// One level of the sweep: its fraction, its noise and one summary per method, in order.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepRow {
    /// The fraction of the full level.
    pub fraction: f64,
    /// The noise the trials ran at.
    pub noise: NoiseLevel,
    /// One summary per method, in the method order.
    pub summaries: Vec<Summary>,
}

/// A noise sweep's report.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepReport {
    step_limit: u64,
    full: NoiseLevel,
    methods: Vec<String>,
    rows: Vec<SweepRow>,
}

impl SweepReport {
    /// The report of `levels` (as [`super::runner::run_sweep`] returned them) for `methods` in
    /// this order, trials that did not arrive counted as `step_limit`; `full` is the level the
    /// fractions are of. Each level's trials are checked as [`Report::new`] checks an
    /// experiment's (every method present, no trial twice, trial i on one seed for all methods).
    pub fn new<S: AsRef<str>>(
        levels: &[SweepLevel],
        methods: &[S],
        step_limit: u64,
        full: &NoiseLevel,
    ) -> Result<Self, ReportError> {
        let rows = levels
            .iter()
            .map(|level| {
                let report = Report::new(&level.results, methods, step_limit, &[])?;
                Ok(SweepRow {
                    fraction: level.fraction,
                    noise: level.noise,
                    summaries: report.summaries().to_vec(),
                })
            })
            .collect::<Result<Vec<_>, ReportError>>()?;
        Ok(Self {
            step_limit,
            full: *full,
            methods: methods.iter().map(|m| m.as_ref().to_owned()).collect(),
            rows,
        })
    }

    /// The levels, in sweep order.
    pub fn rows(&self) -> &[SweepRow] {
        &self.rows
    }

    /// The level the fractions are of.
    pub fn full(&self) -> &NoiseLevel {
        &self.full
    }

    /// The step limit unreached trials count as.
    pub fn step_limit(&self) -> u64 {
        self.step_limit
    }

    fn title(&self) -> String {
        format!(
            "Noise sweep: steps to goal (1 step = 50 ms) at each fraction of the noise level, \
             step limit {}",
            self.step_limit
        )
    }

    fn level_note(&self) -> String {
        format!(
            "Level 1 is {}; level f scales every σ and the rotation by f, so level 0 has no \
             noise at all.",
            self.full
        )
    }

    fn censoring_note(&self) -> String {
        format!(
            "Mean steps count a trial that did not reach the goal as the step limit ({}): a \
             censored value, so where trials fail the mean under-states the cost.",
            self.step_limit
        )
    }

    /// The table's cells, one row per level and method; with `repeat_level` false the level's
    /// own cells are left blank after its first method.
    fn cells(&self, repeat_level: bool) -> Vec<Vec<String>> {
        let mut out = Vec::new();
        for row in &self.rows {
            let n = &row.noise.noise;
            let level = [
                fraction_label(row.fraction),
                short(n.psd_sd_cm),
                short(n.compass_sd_deg),
                short(n.wheel_slip_sd),
                format!(
                    "{} / {}",
                    short(n.start_position_sd_cm),
                    short(n.start_heading_sd_deg)
                ),
                row.noise.rotation_cell(),
            ];
            for (position, summary) in row.summaries.iter().enumerate() {
                let mut cells: Vec<String> = if position == 0 || repeat_level {
                    level.to_vec()
                } else {
                    vec![String::new(); level.len()]
                };
                cells.extend([
                    summary.method.clone(),
                    reached_cell(summary),
                    format!("{:.1}", summary.mean_steps),
                    summary
                        .sd_steps
                        .map_or_else(|| "-".to_owned(), |sd| format!("{sd:.1}")),
                    summary.collisions.to_string(),
                    summary.wrong_corridor_entries.to_string(),
                ]);
                out.push(cells);
            }
        }
        out
    }

    /// The table as Markdown, with the notes on the level and on censoring.
    pub fn to_markdown(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "### {}\n", self.title());
        markdown_table(&mut out, &HEADER, &LEFT, &self.cells(false));
        let _ = writeln!(out, "\n{}\n\n{}", self.level_note(), self.censoring_note());
        out
    }

    /// One CSV row per level and method, with a header; numbers in full, an undefined SD empty.
    pub fn to_csv(&self) -> String {
        let mut out = CSV_HEADER.join(",");
        out.push('\n');
        for row in &self.rows {
            let n = &row.noise.noise;
            let (kind, rotation) = match row.noise.rotation {
                super::noise::Rotation::Drawn { max_deg } => ("drawn", max_deg),
                super::noise::Rotation::Fixed { deg } => ("fixed", deg),
            };
            for s in &row.summaries {
                let fields = [
                    row.fraction.to_string(),
                    n.psd_sd_cm.to_string(),
                    n.compass_sd_deg.to_string(),
                    n.wheel_slip_sd.to_string(),
                    n.start_position_sd_cm.to_string(),
                    n.start_heading_sd_deg.to_string(),
                    kind.to_owned(),
                    rotation.to_string(),
                    csv_field(&s.method),
                    s.trials.to_string(),
                    s.reached.to_string(),
                    s.censored().to_string(),
                    s.step_limit.to_string(),
                    s.mean_steps.to_string(),
                    optional(s.sd_steps),
                    s.collisions.to_string(),
                    s.wrong_corridor_entries.to_string(),
                    s.mean_path_length_cm.to_string(),
                    s.min_clearance_cm.to_string(),
                ];
                out.push_str(&fields.join(","));
                out.push('\n');
            }
        }
        out
    }

    /// The sweep as JSON: `{"step_limit", "method_order", "full_level", "levels": [{"fraction",
    /// "noise", "methods": {"pf": {"reached", "trials", "censored", "mean", "sd", "collisions",
    /// "wrong_corridor_entries", ...}}}]}`; `mean` counts unreached trials as the step limit,
    /// an undefined `sd` is `null`.
    pub fn to_json(&self) -> Value {
        let levels: Vec<Value> = self
            .rows
            .iter()
            .map(|row| {
                let methods: serde_json::Map<String, Value> = row
                    .summaries
                    .iter()
                    .map(|s| {
                        let value = json!({
                            "trials": s.trials,
                            "reached": s.reached,
                            "censored": s.censored(),
                            "mean": s.mean_steps,
                            "sd": s.sd_steps,
                            "min": s.min_steps,
                            "max": s.max_steps,
                            "collisions": s.collisions,
                            "wrong_corridor_entries": s.wrong_corridor_entries,
                            "mean_path_length_cm": s.mean_path_length_cm,
                            "min_clearance_cm": s.min_clearance_cm,
                        });
                        (s.method.clone(), value)
                    })
                    .collect();
                json!({
                    "fraction": row.fraction,
                    "noise": row.noise.to_json(),
                    "methods": methods,
                })
            })
            .collect();
        json!({
            "step_limit": self.step_limit,
            "method_order": self.methods,
            "full_level": self.full.to_json(),
            "levels": levels,
        })
    }

    /// Two plots side by side against the level, one line per method: the share of trials that
    /// reached the goal, and the mean steps (unreached trials at the step limit, which is drawn
    /// when some are). The levels are equally spaced slots labelled by their fraction; the full
    /// level and the censoring are stated beneath.
    pub fn svg(&self) -> Result<String, PlotError> {
        let labels: Vec<String> = self
            .rows
            .iter()
            .map(|row| fraction_label(row.fraction))
            .collect();
        let slots = labels.len().max(1);
        let label_at = |x: &f64| {
            let slot = x.round();
            if (x - slot).abs() < 1e-6 && slot >= 0.0 {
                labels.get(slot as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        };
        let x_range = -0.5..slots as f64 - 0.5;
        let lines: Vec<MethodLine> = self
            .methods
            .iter()
            .enumerate()
            .map(|(index, method)| {
                let own = |pick: fn(&Summary) -> f64| -> Vec<(f64, f64)> {
                    self.rows
                        .iter()
                        .enumerate()
                        .filter_map(|(slot, row)| {
                            row.summaries
                                .iter()
                                .find(|s| &s.method == method)
                                .map(|s| (slot as f64, pick(s)))
                        })
                        .collect()
                };
                MethodLine {
                    method,
                    colour: COLOURS[index % COLOURS.len()],
                    arrival: own(|s| 100.0 * f64::from(s.reached) / f64::from(s.trials.max(1))),
                    steps: own(|s| s.mean_steps),
                }
            })
            .collect();
        let any_censored = self
            .rows
            .iter()
            .flat_map(|row| &row.summaries)
            .any(|s| s.censored() > 0);
        let most_steps = lines
            .iter()
            .flat_map(|line| line.steps.iter().map(|(_, y)| *y))
            .fold(1.0, f64::max);
        let steps_top = if any_censored {
            self.step_limit as f64
        } else {
            most_steps
        } * 1.15;

        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, (1120, 540)).into_drawing_area();
            root.fill(&WHITE).map_err(plot_error)?;
            let (plots, footer) = root.split_vertically(480);
            let panels = plots.split_evenly((1, 2));
            let panel = |area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
                         caption: &str,
                         y_desc: &str,
                         y_top: f64,
                         legend_at: SeriesLabelPosition,
                         series: &[Series],
                         limit: Option<f64>|
             -> Result<(), PlotError> {
                let mut chart = ChartBuilder::on(area)
                    .caption(caption, ("sans-serif", 22))
                    .margin(12)
                    .x_label_area_size(48)
                    .y_label_area_size(72)
                    .build_cartesian_2d(x_range.clone(), 0.0..y_top)
                    .map_err(plot_error)?;
                chart
                    .configure_mesh()
                    .disable_x_mesh()
                    .x_labels(slots)
                    .x_label_formatter(&label_at)
                    .y_label_formatter(&|y| format!("{y:.0}"))
                    .x_desc("noise level (fraction of level 1)")
                    .y_desc(y_desc)
                    .label_style(("sans-serif", 15))
                    .axis_desc_style(("sans-serif", 16))
                    .draw()
                    .map_err(plot_error)?;
                if let Some(limit) = limit {
                    chart
                        .draw_series([PathElement::new(
                            vec![(x_range.start, limit), (x_range.end, limit)],
                            RED.mix(0.5).stroke_width(1),
                        )])
                        .map_err(plot_error)?
                        .label(format!("step limit {}", self.step_limit))
                        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], RED.mix(0.5)));
                }
                // Methods often lie on one another (all arriving at low noise): each is drawn
                // wider than the ones after it, so one hidden under another still shows its edge.
                for (position, &(method, colour, points)) in series.iter().enumerate() {
                    let behind = (series.len() - 1 - position) as u32;
                    let style = colour.stroke_width(2 + behind);
                    chart
                        .draw_series([PathElement::new(points.to_vec(), style)])
                        .map_err(plot_error)?
                        .label(method)
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], style));
                    chart
                        .draw_series(
                            points
                                .iter()
                                .map(|&point| Circle::new(point, 4 + 2 * behind, colour.filled())),
                        )
                        .map_err(plot_error)?;
                }
                chart
                    .configure_series_labels()
                    .position(legend_at)
                    .background_style(WHITE.mix(0.9))
                    .border_style(BLACK.mix(0.4))
                    .label_font(("sans-serif", 15))
                    .draw()
                    .map_err(plot_error)?;
                Ok(())
            };
            panel(
                &panels[0],
                "Trials that reached the goal",
                "reached the goal (% of trials)",
                105.0,
                // Arrivals fall as the noise grows, so the lower left is the emptiest corner.
                SeriesLabelPosition::LowerLeft,
                &lines
                    .iter()
                    .map(|line| (line.method, line.colour, line.arrival.as_slice()))
                    .collect::<Vec<_>>(),
                None,
            )?;
            panel(
                &panels[1],
                "Mean steps to goal",
                "mean steps (1 step = 50 ms)",
                steps_top.max(1.0) * (1.0 + 0.1 * self.methods.len() as f64),
                SeriesLabelPosition::UpperLeft,
                &lines
                    .iter()
                    .map(|line| (line.method, line.colour, line.steps.as_slice()))
                    .collect::<Vec<_>>(),
                any_censored.then_some(self.step_limit as f64),
            )?;
            let note = ("sans-serif", 14).into_font().color(&BLACK);
            footer
                .draw(&Text::new(self.level_note(), (16, 8), note.clone()))
                .map_err(plot_error)?;
            footer
                .draw(&Text::new(self.censoring_note(), (16, 30), note))
                .map_err(plot_error)?;
            root.present().map_err(plot_error)?;
        }
        Ok(svg)
    }
}

/// The terminal form: the aligned table and its notes.
impl fmt::Display for SweepReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut rows = vec![HEADER.iter().map(|h| (*h).to_owned()).collect()];
        rows.extend(self.cells(false));
        writeln!(f, "{}", self.title())?;
        write!(f, "{}", aligned_table(&rows, &LEFT))?;
        writeln!(f, "{}", self.level_note())?;
        writeln!(f, "{}", self.censoring_note())
    }
}

/// `0`, `1/4`, `1/2`, `3/4`, `1`; other fractions as decimals.
pub fn fraction_label(fraction: f64) -> String {
    match fraction {
        0.25 => "1/4".to_owned(),
        0.5 => "1/2".to_owned(),
        0.75 => "3/4".to_owned(),
        other => short(other),
    }
}

/// One method's lines: (slot, value) points of the arrival rate (%) and of the mean steps.
struct MethodLine<'a> {
    method: &'a str,
    colour: RGBColor,
    arrival: Vec<(f64, f64)>,
    steps: Vec<(f64, f64)>,
}

/// A line as one plot draws it: the method, its colour and its points.
type Series<'a> = (&'a str, RGBColor, &'a [(f64, f64)]);

/// A line colour per method, in method order (repeating past six).
const COLOURS: [RGBColor; 6] = [
    RGBColor(70, 110, 170),
    RGBColor(220, 120, 40),
    RGBColor(60, 150, 80),
    RGBColor(190, 50, 60),
    RGBColor(130, 90, 170),
    RGBColor(140, 100, 60),
];

const HEADER: [&str; 12] = [
    "level",
    "PSD σ (cm)",
    "compass σ (°)",
    "slip σ",
    "start σ (cm / °)",
    "map rotation (°)",
    "method",
    "reached",
    "mean steps",
    "SD",
    "collisions",
    "wrong corridors",
];

/// Which columns hold text (left-aligned) rather than numbers.
const LEFT: [bool; 12] = [
    true, false, false, false, false, false, true, true, false, false, false, false,
];

const CSV_HEADER: [&str; 19] = [
    "fraction",
    "psd_sd_cm",
    "compass_sd_deg",
    "wheel_slip_sd",
    "start_position_sd_cm",
    "start_heading_sd_deg",
    "map_rotation",
    "map_rotation_deg",
    "method",
    "trials",
    "reached",
    "censored",
    "step_limit",
    "mean",
    "sd",
    "collisions",
    "wrong_corridor_entries",
    "mean_path_length_cm",
    "min_clearance_cm",
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::noise::{NoiseSpec, Rotation, SWEEP_FRACTIONS};
    use crate::stats::TrialResult;

    const STEP_LIMIT: u64 = 1500;
    const METHODS: [&str; 2] = ["pf", "sa"];

    fn full() -> NoiseLevel {
        NoiseLevel {
            noise: driver_sim::NoiseConfig {
                psd_sd_cm: 4.0,
                compass_sd_deg: 6.0,
                start_position_sd_cm: 3.0,
                start_heading_sd_deg: 3.0,
                wheel_slip_sd: 0.12,
            },
            rotation: Rotation::Drawn { max_deg: 12.0 },
        }
    }

    /// Three trials per method at each level; at level f, SA fails the first ⌊4f⌋ - 1 trials.
    fn levels() -> Vec<SweepLevel> {
        SWEEP_FRACTIONS
            .iter()
            .map(|&fraction| {
                let failing = ((4.0 * fraction) as u32).saturating_sub(1);
                let results = METHODS
                    .iter()
                    .flat_map(|&method| {
                        (0..3).map(move |trial| {
                            let reached = method == "pf" || trial >= failing;
                            TrialResult {
                                method: method.to_owned(),
                                trial,
                                seed: 1 + u64::from(trial),
                                reached_goal: reached,
                                steps: if reached {
                                    500 + u64::from(trial) * 10
                                } else {
                                    STEP_LIMIT
                                },
                                collisions: 0,
                                wrong_corridor_entries: 1,
                                path_length_cm: 400.0,
                                min_clearance_cm: 4.0,
                                longest_stall_ticks: 2,
                            }
                        })
                    })
                    .collect();
                SweepLevel {
                    fraction,
                    noise: full().scaled(fraction),
                    results,
                }
            })
            .collect()
    }

    fn report() -> SweepReport {
        SweepReport::new(&levels(), &METHODS, STEP_LIMIT, &full()).unwrap()
    }

    #[test]
    fn the_table_has_a_row_per_level_and_method() {
        let markdown = report().to_markdown();
        let table: Vec<&str> = markdown.lines().filter(|l| l.starts_with("| ")).collect();
        assert_eq!(table.len(), 1 + SWEEP_FRACTIONS.len() * METHODS.len());
        assert!(table[1].starts_with("| 0 | 0 | 0 | 0 | 0 / 0 | ±0 | pf | 3/3 | 510.0 |"));
        assert!(
            table[7].starts_with("| 3/4 | 3 | 4.5 | 0.09 | 2.25 / 2.25 | ±9 | pf |"),
            "{}",
            table[7]
        );
        assert!(table[8].starts_with("|  |  |  |  |  |  | sa | 1/3, 2 censored at 1500 |"));
        assert!(markdown.contains("as the step limit (1500)"));
        let text = report().to_string();
        assert_eq!(
            text.lines().filter(|l| l.contains(" pf ")).count(),
            SWEEP_FRACTIONS.len()
        );
    }

    #[test]
    fn the_csv_scales_every_value_by_the_fraction() {
        let csv = report().to_csv();
        let lines: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
        assert_eq!(lines[0], CSV_HEADER);
        assert_eq!(lines.len(), 1 + SWEEP_FRACTIONS.len() * METHODS.len());
        let full = full();
        for fields in &lines[1..] {
            let number = |i: usize| fields[i].parse::<f64>().unwrap();
            let f = number(0);
            assert!(SWEEP_FRACTIONS.contains(&f));
            assert_eq!(number(1), full.noise.psd_sd_cm * f);
            assert_eq!(number(2), full.noise.compass_sd_deg * f);
            assert_eq!(number(3), full.noise.wheel_slip_sd * f);
            assert_eq!(number(4), full.noise.start_position_sd_cm * f);
            assert_eq!(number(5), full.noise.start_heading_sd_deg * f);
            assert_eq!(fields[6], "drawn");
            assert_eq!(number(7), 12.0 * f);
        }
    }

    #[test]
    fn json_and_svg_hold_every_level_and_method() {
        let json = report().to_json();
        let levels = json["levels"].as_array().unwrap();
        assert_eq!(levels.len(), SWEEP_FRACTIONS.len());
        assert_eq!(levels[2]["fraction"], 0.5);
        assert_eq!(levels[2]["noise"]["psd_sd_cm"], 2.0);
        assert_eq!(levels[2]["noise"]["map_rotation"]["drawn_within_deg"], 6.0);
        assert_eq!(levels[3]["methods"]["sa"]["reached"], 1);
        assert_eq!(levels[4]["methods"]["sa"]["censored"], 3);
        assert_eq!(json["full_level"]["wheel_slip_sd"], 0.12);
        let svg = report().svg().unwrap();
        assert!(svg.contains("<svg") && svg.trim_end().ends_with("</svg>"));
        for label in ["0", "1/4", "1/2", "3/4", "1", "pf", "sa", "step limit 1500"] {
            assert!(svg.contains(&format!(">\n{label}\n</text>")), "no {label}");
        }
        assert_eq!(report().svg().unwrap(), svg);
    }

    #[test]
    fn a_level_missing_a_method_is_refused() {
        let mut levels = levels();
        levels[3].results.retain(|t| t.method == "pf");
        assert_eq!(
            SweepReport::new(&levels, &METHODS, STEP_LIMIT, &full()),
            Err(ReportError::NoTrials {
                method: "sa".into()
            })
        );
    }

    #[test]
    fn a_fixed_rotation_says_so() {
        let level = NoiseSpec::default().over(&map::scenario::load("small").unwrap());
        assert_eq!(level.rotation_cell(), "0 fixed");
        assert_eq!(fraction_label(0.1), "0.1");
    }
}
