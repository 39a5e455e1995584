//! Reports of an experiment in the layout of the paper's Table 5: per method the steps to goal
//! (Ave., SD, min, max) with reached k/n, collisions, wrong-corridor entries and path length, then
//! Welch's t-test of the first method (PF) against each other one, each beside the paper's own
//! figures. Rendered as terminal text ([`std::fmt::Display`]), Markdown, CSV, JSON and an SVG box
//! plot.
//!
//! Pure: a report is built from trial results and renders to strings; writing them out is the
//! caller's job. The same input gives byte-identical output (no clock, no hash-map order).
//! Unreached trials count as the step limit (see [`super::stats::counted_steps`]) and every
//! rendering says how many were censored.

use std::collections::BTreeMap;
use std::fmt::{self, Write as _};

use plotters::prelude::*;
use serde::Serialize;
use serde_json::{Value, json};
use thiserror::Error;

use super::stats::{
    BoxStats, SampleMoments, Summary, TrialResult, Welch, counted_steps, steps_sample, welch,
    welch_from_moments,
};

/// The two-sided significance level of the readings ("PF is faster than PMF, p = 0.003").
pub const SIGNIFICANCE_LEVEL: f64 = 0.05;

/// One row the paper published (Table 5 or 6), kept for side-by-side reading.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PaperFigures {
    /// The method's short name as our trials spell it ("pf", "pmf", "sa", "pf-mom").
    pub method: String,
    /// The paper's name for it ("PF", "PMF", "SA", "PF(MOM)").
    pub label: String,
    /// The paper's table number.
    pub table: u8,
    /// Trials behind the row.
    pub trials: u32,
    /// Mean steps to goal.
    pub mean: f64,
    /// Standard deviation of the steps.
    pub sd: f64,
    /// Fewest steps.
    pub min: u64,
    /// Most steps.
    pub max: u64,
}

impl PaperFigures {
    /// The row as moments for [`welch_from_moments`].
    pub fn moments(&self) -> SampleMoments {
        SampleMoments {
            n: self.trials,
            mean: self.mean,
            sd: self.sd,
        }
    }
}

/// The paper's Tables 5 and 6: 20 trials each of PF, PMF (algebraic sum), SA and PF with MOM
/// defuzzification, in steps of 50 ms.
pub fn paper_figures() -> Vec<PaperFigures> {
    let row = |method: &str, label: &str, table, mean, sd, min, max| PaperFigures {
        method: method.to_owned(),
        label: label.to_owned(),
        table,
        trials: 20,
        mean,
        sd,
        min,
        max,
    };
    vec![
        row("pf", "PF", 5, 1534.1, 103.0, 1431, 1726),
        row("pmf", "PMF", 5, 1758.4, 96.7, 1626, 1985),
        row("sa", "SA", 5, 1975.3, 534.5, 1623, 3679),
        row("pf-mom", "PF(MOM)", 6, 1542.3, 61.3, 1445, 1661),
    ]
}

/// Welch's t-test of the baseline (the first method) against one other method, ours and the one
/// the paper's figures imply.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Comparison {
    /// The baseline method, sample a.
    pub baseline: String,
    /// The other method, sample b.
    pub other: String,
    /// Our trials' test; `None` when undefined (fewer than 2 trials, or no variance in either).
    pub welch: Option<Welch>,
    /// The test on the paper's published mean, SD and n; `None` when the paper has no row for
    /// one of the two.
    pub paper_welch: Option<Welch>,
}

impl Comparison {
    /// The key in JSON: `"{baseline}_vs_{other}"`, names verbatim ("pf_vs_pmf").
    pub fn key(&self) -> String {
        format!("{}_vs_{}", self.baseline, self.other)
    }

    /// One line saying what our test shows at [`SIGNIFICANCE_LEVEL`].
    pub fn reading(&self) -> String {
        reading(&self.baseline, &self.other, self.welch.as_ref())
    }
}

/// Why trial results cannot make a report.
#[derive(Clone, Debug, Error, PartialEq, Eq)]
pub enum ReportError {
    /// The method order is empty.
    #[error("no methods to report")]
    NoMethods,
    /// A method appears twice in the method order.
    #[error("method {method} is listed twice")]
    DuplicateMethod {
        /// The repeated method.
        method: String,
    },
    /// A listed method has no trial results.
    #[error("method {method} has no trials")]
    NoTrials {
        /// The method without trials.
        method: String,
    },
    /// Two results of one method share a trial index.
    #[error("method {method} has trial {trial} twice")]
    DuplicateTrial {
        /// The method.
        method: String,
        /// The repeated trial index.
        trial: u32,
    },
    /// Trial i of two methods ran with different seeds, so they did not meet the same noise.
    #[error("trial {trial} of {method} has seed {seed}, but {first_method} used {first_seed}")]
    SeedMismatch {
        /// The trial index.
        trial: u32,
        /// The method with the differing seed.
        method: String,
        /// Its seed.
        seed: u64,
        /// The first method (in order) that ran this trial.
        first_method: String,
        /// That method's seed.
        first_seed: u64,
    },
}

/// Why the box plot could not be drawn.
#[derive(Clone, Debug, Error, PartialEq, Eq)]
pub enum PlotError {
    /// plotters refused to draw (it does not for in-memory SVG in practice).
    #[error("cannot draw the box plot: {0}")]
    Drawing(String),
}

/// An experiment's report: a summary per method in the given order, and the first method
/// compared with each other one.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    step_limit: u64,
    summaries: Vec<Summary>,
    paper: Vec<Option<PaperFigures>>,
    comparisons: Vec<Comparison>,
    trials: Vec<TrialResult>,
}

impl Report {
    /// Builds the report of `methods` (in this order; the first is the baseline every other is
    /// tested against) from `trials`. Results of methods not listed are ignored. Trials that did
    /// not reach the goal count as `step_limit`. `paper` holds reference rows (usually
    /// [`paper_figures`]); a method without one shows none.
    pub fn new<S: AsRef<str>>(
        trials: &[TrialResult],
        methods: &[S],
        step_limit: u64,
        paper: &[PaperFigures],
    ) -> Result<Self, ReportError> {
        let methods: Vec<&str> = methods.iter().map(AsRef::as_ref).collect();
        let Some(&baseline) = methods.first() else {
            return Err(ReportError::NoMethods);
        };
        let mut reported = Vec::new();
        // The first method's seed for each trial index, to check every method used it too.
        let mut seeds: BTreeMap<u32, (&str, u64)> = BTreeMap::new();
        for (position, &method) in methods.iter().enumerate() {
            if methods[..position].contains(&method) {
                return Err(ReportError::DuplicateMethod {
                    method: method.to_owned(),
                });
            }
            let mut own: Vec<&TrialResult> = trials.iter().filter(|t| t.method == method).collect();
            if own.is_empty() {
                return Err(ReportError::NoTrials {
                    method: method.to_owned(),
                });
            }
            own.sort_by_key(|t| t.trial);
            for pair in own.windows(2) {
                if pair[0].trial == pair[1].trial {
                    return Err(ReportError::DuplicateTrial {
                        method: method.to_owned(),
                        trial: pair[0].trial,
                    });
                }
            }
            for trial in &own {
                let (first_method, first_seed) =
                    *seeds.entry(trial.trial).or_insert((method, trial.seed));
                if first_seed != trial.seed {
                    return Err(ReportError::SeedMismatch {
                        trial: trial.trial,
                        method: method.to_owned(),
                        seed: trial.seed,
                        first_method: first_method.to_owned(),
                        first_seed,
                    });
                }
            }
            reported.extend(own.into_iter().cloned());
        }
        let summaries = methods
            .iter()
            .filter_map(|method| Summary::of(&reported, method, step_limit))
            .collect();
        let paper_row = |method: &str| paper.iter().find(|row| row.method == method).cloned();
        let baseline_steps = steps_sample(&reported, baseline, step_limit);
        let comparisons = methods[1..]
            .iter()
            .map(|&other| Comparison {
                baseline: baseline.to_owned(),
                other: other.to_owned(),
                welch: welch(&baseline_steps, &steps_sample(&reported, other, step_limit)),
                paper_welch: match (paper_row(baseline), paper_row(other)) {
                    (Some(a), Some(b)) => welch_from_moments(a.moments(), b.moments()),
                    _ => None,
                },
            })
            .collect();
        Ok(Self {
            step_limit,
            summaries,
            paper: methods.iter().map(|method| paper_row(method)).collect(),
            comparisons,
            trials: reported,
        })
    }

    /// The step limit unreached trials count as.
    pub fn step_limit(&self) -> u64 {
        self.step_limit
    }

    /// One summary per method, in the method order.
    pub fn summaries(&self) -> &[Summary] {
        &self.summaries
    }

    /// The paper's row for each method (aligned with [`Self::summaries`]), where it has one.
    pub fn paper(&self) -> &[Option<PaperFigures>] {
        &self.paper
    }

    /// The baseline against each other method, in the method order.
    pub fn comparisons(&self) -> &[Comparison] {
        &self.comparisons
    }

    /// The reported trials, in method order, then trial order.
    pub fn trials(&self) -> &[TrialResult] {
        &self.trials
    }

    /// The first method, which every other is tested against.
    pub fn baseline(&self) -> &str {
        &self.summaries[0].method
    }

    fn rows(&self) -> impl Iterator<Item = (&Summary, Option<&PaperFigures>)> {
        self.summaries
            .iter()
            .zip(self.paper.iter().map(Option::as_ref))
    }

    fn any_censored(&self) -> bool {
        self.summaries.iter().any(|s| s.censored() > 0)
    }

    fn steps_cells(&self, summary: &Summary, paper: Option<&PaperFigures>) -> Vec<String> {
        vec![
            summary.method.clone(),
            format!("{:.1}", summary.mean_steps),
            summary
                .sd_steps
                .map_or_else(|| "-".to_owned(), |sd| format!("{sd:.1}")),
            summary.min_steps.to_string(),
            summary.max_steps.to_string(),
            reached_cell(summary),
            summary.collisions.to_string(),
            summary.wrong_corridor_entries.to_string(),
            format!("{:.2}", summary.mean_path_length_cm / 100.0),
            format!("{:.1}", summary.min_clearance_cm),
            format!(
                "{:.0} / {}",
                summary.mean_longest_stall_ticks, summary.max_longest_stall_ticks
            ),
            paper.map_or_else(
                || "-".to_owned(),
                |row| format!("{:.1} ± {:.1} ({}-{})", row.mean, row.sd, row.min, row.max),
            ),
        ]
    }

    fn welch_cells(comparison: &Comparison) -> Vec<String> {
        let (t, df, p) = comparison.welch.map_or_else(
            || ("-".to_owned(), "-".to_owned(), "-".to_owned()),
            |w| (format!("{:.2}", w.t), format!("{:.1}", w.df), format_p(w.p)),
        );
        vec![
            format!("{} vs {}", comparison.baseline, comparison.other),
            t,
            df,
            p,
            comparison.reading(),
            comparison.paper_welch.map_or_else(
                || "-".to_owned(),
                |w| format!("t = {:.2}, df = {:.1}, p = {}", w.t, w.df, format_p(w.p)),
            ),
        ]
    }

    fn steps_title(&self) -> String {
        format!(
            "Steps to goal (1 step = 50 ms), step limit {}; the paper's Tables 5 and 6 alongside",
            self.step_limit
        )
    }

    fn censoring_note(&self) -> String {
        format!(
            "Censored: a trial that does not reach the goal counts as the step limit ({}), which \
             under-states its cost, so the mean, SD and t-test favour a failing method.",
            self.step_limit
        )
    }

    fn welch_title(&self) -> String {
        format!(
            "Welch's t-test, {} against each other method: t, df, p (two-sided)",
            self.baseline()
        )
    }

    /// The report as a Markdown section: the steps table, one row per method in order, then the
    /// Welch table.
    pub fn to_markdown(&self) -> String {
        let mut out = String::new();
        let steps_rows: Vec<Vec<String>> = self
            .rows()
            .map(|(summary, paper)| self.steps_cells(summary, paper))
            .collect();
        let _ = writeln!(out, "### {}\n", self.steps_title());
        markdown_table(&mut out, &STEPS_HEADER, &STEPS_LEFT, &steps_rows);
        if self.any_censored() {
            let _ = writeln!(out, "\n{}", self.censoring_note());
        }
        if !self.comparisons.is_empty() {
            let welch_rows: Vec<Vec<String>> =
                self.comparisons.iter().map(Self::welch_cells).collect();
            let _ = writeln!(out, "\n### {}\n", self.welch_title());
            markdown_table(&mut out, &WELCH_HEADER, &WELCH_LEFT, &welch_rows);
        }
        out
    }

    /// One CSV row per method, in order, with a header. Numbers are written in full (shortest
    /// round-trip form), undefined values as empty fields.
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        out.push_str(&METHOD_CSV_HEADER.join(","));
        out.push('\n');
        for (summary, paper) in self.rows() {
            let welch = self
                .comparisons
                .iter()
                .find(|c| c.other == summary.method)
                .and_then(|c| c.welch);
            let fields = [
                csv_field(&summary.method),
                summary.trials.to_string(),
                summary.reached.to_string(),
                summary.censored().to_string(),
                summary.step_limit.to_string(),
                summary.mean_steps.to_string(),
                optional(summary.sd_steps),
                summary.min_steps.to_string(),
                summary.max_steps.to_string(),
                summary.collisions.to_string(),
                summary.wrong_corridor_entries.to_string(),
                summary.mean_path_length_cm.to_string(),
                summary.min_clearance_cm.to_string(),
                summary.mean_longest_stall_ticks.to_string(),
                summary.max_longest_stall_ticks.to_string(),
                optional(paper.map(|p| p.mean)),
                optional(paper.map(|p| p.sd)),
                paper.map_or_else(String::new, |p| p.min.to_string()),
                paper.map_or_else(String::new, |p| p.max.to_string()),
                optional(welch.map(|w| w.t)),
                optional(welch.map(|w| w.df)),
                optional(welch.map(|w| w.p)),
            ];
            out.push_str(&fields.join(","));
            out.push('\n');
        }
        out
    }

    /// One CSV row per reported trial (method order, then trial order), with a header;
    /// `counted_steps` is what the statistics used.
    pub fn trials_csv(&self) -> String {
        let mut out = String::new();
        out.push_str(&TRIAL_CSV_HEADER.join(","));
        out.push('\n');
        for trial in &self.trials {
            let fields = [
                csv_field(&trial.method),
                trial.trial.to_string(),
                trial.seed.to_string(),
                trial.reached_goal.to_string(),
                trial.steps.to_string(),
                counted_steps(trial, self.step_limit).to_string(),
                trial.collisions.to_string(),
                trial.wrong_corridor_entries.to_string(),
                trial.path_length_cm.to_string(),
                trial.min_clearance_cm.to_string(),
                trial.longest_stall_ticks.to_string(),
            ];
            out.push_str(&fields.join(","));
            out.push('\n');
        }
        out
    }

    /// The report as JSON:
    /// `{"methods": {"pf": {"mean", "sd", "min", "max", "reached", "trials", "collisions",
    /// "wrong_corridor_entries", "mean_path_length_cm", ...}, ...}, "welch": {"pf_vs_pmf": {"t",
    /// "df", "p"}, ...}}`, plus `method_order`, `baseline`, `step_limit` and `paper_welch`.
    /// Undefined values (an SD of one trial, an undefined test) are `null`.
    pub fn to_json(&self) -> Value {
        let methods: serde_json::Map<String, Value> = self
            .rows()
            .map(|(s, paper)| {
                let value = json!({
                    "mean": s.mean_steps,
                    "sd": s.sd_steps,
                    "min": s.min_steps,
                    "max": s.max_steps,
                    "reached": s.reached,
                    "trials": s.trials,
                    "censored": s.censored(),
                    "collisions": s.collisions,
                    "wrong_corridor_entries": s.wrong_corridor_entries,
                    "mean_path_length_cm": s.mean_path_length_cm,
                    "min_clearance_cm": s.min_clearance_cm,
                    "mean_longest_stall_ticks": s.mean_longest_stall_ticks,
                    "max_longest_stall_ticks": s.max_longest_stall_ticks,
                    "paper": paper,
                });
                (s.method.clone(), value)
            })
            .collect();
        let tests = |pick: fn(&Comparison) -> Option<Welch>| -> serde_json::Map<String, Value> {
            self.comparisons
                .iter()
                .map(|c| (c.key(), json!(pick(c))))
                .collect()
        };
        json!({
            "step_limit": self.step_limit,
            "baseline": self.baseline(),
            "method_order": self.summaries.iter().map(|s| &s.method).collect::<Vec<_>>(),
            "methods": methods,
            "welch": tests(|c| c.welch),
            "paper_welch": tests(|c| c.paper_welch),
        })
    }

    /// [`box_plot_svg`] of the reported trials.
    pub fn box_plot_svg(&self) -> Result<String, PlotError> {
        let methods: Vec<&str> = self.summaries.iter().map(|s| s.method.as_str()).collect();
        box_plot_svg(&self.trials, &methods, self.step_limit)
    }
}

/// The terminal form: aligned plain-text tables.
impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut rows = vec![STEPS_HEADER.iter().map(|h| (*h).to_owned()).collect()];
        rows.extend(
            self.rows()
                .map(|(summary, paper)| self.steps_cells(summary, paper)),
        );
        writeln!(f, "{}", self.steps_title())?;
        write!(f, "{}", aligned_table(&rows, &STEPS_LEFT))?;
        if self.any_censored() {
            writeln!(f, "{}", self.censoring_note())?;
        }
        if !self.comparisons.is_empty() {
            let mut rows = vec![WELCH_HEADER.iter().map(|h| (*h).to_owned()).collect()];
            rows.extend(self.comparisons.iter().map(Self::welch_cells));
            writeln!(f, "\n{}", self.welch_title())?;
            write!(f, "{}", aligned_table(&rows, &WELCH_LEFT))?;
        }
        Ok(())
    }
}

const STEPS_HEADER: [&str; 12] = [
    "method",
    "Ave.",
    "SD",
    "min",
    "max",
    "reached",
    "collisions",
    "wrong corridors",
    "path (m)",
    "min clearance (cm)",
    "longest stall: mean / max",
    "paper: Ave. ± SD (min-max)",
];

/// Which steps columns hold text (left-aligned) rather than numbers.
const STEPS_LEFT: [bool; 12] = [
    true, false, false, false, false, true, false, false, false, false, false, true,
];

const WELCH_HEADER: [&str; 6] = ["comparison", "t", "df", "p", "reading", "paper: t, df, p"];

/// Which Welch columns hold text.
const WELCH_LEFT: [bool; 6] = [true, false, false, false, true, true];

const METHOD_CSV_HEADER: [&str; 22] = [
    "method",
    "trials",
    "reached",
    "censored",
    "step_limit",
    "mean",
    "sd",
    "min",
    "max",
    "collisions",
    "wrong_corridor_entries",
    "mean_path_length_cm",
    "min_clearance_cm",
    "mean_longest_stall_ticks",
    "max_longest_stall_ticks",
    "paper_mean",
    "paper_sd",
    "paper_min",
    "paper_max",
    "welch_t",
    "welch_df",
    "welch_p",
];

const TRIAL_CSV_HEADER: [&str; 11] = [
    "method",
    "trial",
    "seed",
    "reached_goal",
    "steps",
    "counted_steps",
    "collisions",
    "wrong_corridor_entries",
    "path_length_cm",
    "min_clearance_cm",
    "longest_stall_ticks",
];

/// "20/20", or "18/20, 2 censored at 6000".
pub(crate) fn reached_cell(summary: &Summary) -> String {
    let mut cell = format!("{}/{}", summary.reached, summary.trials);
    if summary.censored() > 0 {
        let _ = write!(
            cell,
            ", {} censored at {}",
            summary.censored(),
            summary.step_limit
        );
    }
    cell
}

/// What a test shows about `baseline` (sample a) against `other` (sample b).
fn reading(baseline: &str, other: &str, welch: Option<&Welch>) -> String {
    match welch {
        None => "undefined: too few trials or no variance".to_owned(),
        Some(w) if w.is_significant(SIGNIFICANCE_LEVEL) => {
            let (faster, slower) = if w.t < 0.0 {
                (baseline, other)
            } else {
                (other, baseline)
            };
            format!("{faster} is faster than {slower}, p = {}", format_p(w.p))
        }
        Some(w) => format!("no significant difference, p = {}", format_p(w.p)),
    }
}

/// p with three decimals, or two significant digits below 0.001.
fn format_p(p: f64) -> String {
    if p >= 0.001 {
        format!("{p:.3}")
    } else if p > 0.0 {
        format!("{p:.1e}")
    } else {
        "< 1e-300".to_owned()
    }
}

pub(crate) fn optional(value: Option<f64>) -> String {
    value.map_or_else(String::new, |v| v.to_string())
}

/// A CSV field, quoted only when it holds a comma, quote or line break (RFC 4180).
pub(crate) fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_owned()
    }
}

/// Plain-text columns two spaces apart, text columns (`left`) left-aligned, numbers right-aligned.
pub(crate) fn aligned_table(rows: &[Vec<String>], left: &[bool]) -> String {
    let columns = rows.iter().map(Vec::len).max().unwrap_or(0);
    let widths: Vec<usize> = (0..columns)
        .map(|c| {
            rows.iter()
                .filter_map(|row| row.get(c))
                .map(|cell| cell.chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    let mut out = String::new();
    for row in rows {
        let mut line = String::new();
        for (c, cell) in row.iter().enumerate() {
            let pad = " ".repeat(widths[c] - cell.chars().count());
            if c > 0 {
                line.push_str("  ");
            }
            if left.get(c).copied().unwrap_or(false) {
                line.push_str(cell);
                line.push_str(&pad);
            } else {
                line.push_str(&pad);
                line.push_str(cell);
            }
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

/// A Markdown table, text columns (`left`) left-aligned, numbers right-aligned; `|` in cells is
/// escaped.
pub(crate) fn markdown_table(
    out: &mut String,
    header: &[&str],
    left: &[bool],
    rows: &[Vec<String>],
) {
    let _ = writeln!(out, "| {} |", header.join(" | "));
    let rule: Vec<&str> = (0..header.len())
        .map(|c| {
            if left.get(c).copied().unwrap_or(false) {
                "---"
            } else {
                "---:"
            }
        })
        .collect();
    let _ = writeln!(out, "|{}|", rule.join("|"));
    for row in rows {
        let cells: Vec<String> = row.iter().map(|cell| cell.replace('|', "\\|")).collect();
        let _ = writeln!(out, "| {} |", cells.join(" | "));
    }
}

/// A box plot of steps to goal per method, as SVG text: Tukey boxes (quartiles, median, whiskers
/// to the last trial within 1.5 IQR), the mean as a triangle, and every trial as a point, blue
/// dots for trials that reached the goal and red crosses for censored ones (drawn at the step
/// limit, with the limit as a red line). Methods are drawn in the given order; one without trials
/// keeps its label and an empty slot. Deterministic: points are spread by trial index, not at
/// random.
pub fn box_plot_svg<S: AsRef<str>>(
    trials: &[TrialResult],
    methods: &[S],
    step_limit: u64,
) -> Result<String, PlotError> {
    let methods: Vec<&str> = methods.iter().map(AsRef::as_ref).collect();
    // (slot, trial, counted steps as f64) for every trial of a listed method.
    let points: Vec<(usize, &TrialResult, f64)> = methods
        .iter()
        .enumerate()
        .flat_map(|(slot, &method)| {
            trials
                .iter()
                .filter(move |t| t.method == method)
                .map(move |t| (slot, t, counted_steps(t, step_limit) as f64))
        })
        .collect();
    let any_censored = points.iter().any(|(_, t, _)| !t.reached_goal);
    let boxes: Vec<(usize, BoxStats, f64)> = (0..methods.len())
        .filter_map(|slot| {
            let sample: Vec<f64> = points
                .iter()
                .filter(|(s, _, _)| *s == slot)
                .map(|(_, _, steps)| *steps)
                .collect();
            let mean = sample.iter().sum::<f64>() / sample.len() as f64;
            BoxStats::of(&sample).map(|b| (slot, b, mean))
        })
        .collect();
    let (low, high) = points
        .iter()
        .map(|(_, _, steps)| *steps)
        .fold(None, |range: Option<(f64, f64)>, steps| {
            Some(range.map_or((steps, steps), |(lo, hi)| (lo.min(steps), hi.max(steps))))
        })
        .unwrap_or((0.0, 1.0));
    let span = (high - low).max(1.0);
    // Room above the data for the legend.
    let y_range = (low - 0.08 * span).max(0.0)..high + 0.5 * span;
    let x_range = -0.5..methods.len().max(1) as f64 - 0.5;
    let label_at = |x: &f64| {
        let slot = x.round();
        if (x - slot).abs() < 1e-6 && slot >= 0.0 {
            methods
                .get(slot as usize)
                .map_or_else(String::new, |m| (*m).to_owned())
        } else {
            String::new()
        }
    };
    let jitter = |trial: &TrialResult| (f64::from(trial.trial % 9) - 4.0) * 0.035;

    let width = (140 * methods.len() as u32 + 260).max(560);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let mut chart = ChartBuilder::on(&root)
            .caption("Steps to goal per method", ("sans-serif", 24))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(72)
            .build_cartesian_2d(x_range, y_range)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(methods.len().max(1))
            .x_label_formatter(&label_at)
            .y_label_formatter(&|steps| format!("{steps:.0}"))
            .x_desc("method")
            .y_desc("steps to goal (1 step = 50 ms)")
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 16))
            .draw()
            .map_err(plot_error)?;

        let box_colour = RGBColor(70, 110, 170);
        chart
            .draw_series(boxes.iter().map(|(slot, b, _)| {
                let x = *slot as f64;
                Rectangle::new(
                    [(x - 0.25, b.q1), (x + 0.25, b.q3)],
                    box_colour.mix(0.15).filled(),
                )
            }))
            .map_err(plot_error)?;
        chart
            .draw_series(boxes.iter().flat_map(|(slot, b, _)| {
                let x = *slot as f64;
                let style = box_colour.stroke_width(1);
                [
                    PathElement::new(
                        vec![
                            (x - 0.25, b.q1),
                            (x + 0.25, b.q1),
                            (x + 0.25, b.q3),
                            (x - 0.25, b.q3),
                            (x - 0.25, b.q1),
                        ],
                        style,
                    ),
                    PathElement::new(vec![(x, b.q1), (x, b.whisker_low)], style),
                    PathElement::new(vec![(x, b.q3), (x, b.whisker_high)], style),
                    PathElement::new(
                        vec![(x - 0.1, b.whisker_low), (x + 0.1, b.whisker_low)],
                        style,
                    ),
                    PathElement::new(
                        vec![(x - 0.1, b.whisker_high), (x + 0.1, b.whisker_high)],
                        style,
                    ),
                    PathElement::new(
                        vec![(x - 0.25, b.median), (x + 0.25, b.median)],
                        box_colour.stroke_width(3),
                    ),
                ]
            }))
            .map_err(plot_error)?
            .label("quartiles, median, whiskers to 1.5 IQR")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], box_colour.stroke_width(3))
            });
        chart
            .draw_series(
                boxes
                    .iter()
                    .map(|(slot, _, mean)| TriangleMarker::new((*slot as f64, *mean), 6, BLACK)),
            )
            .map_err(plot_error)?
            .label("mean")
            .legend(|(x, y)| TriangleMarker::new((x + 8, y), 6, BLACK));
        chart
            .draw_series(points.iter().filter(|(_, t, _)| t.reached_goal).map(
                |(slot, t, steps)| {
                    Circle::new(
                        (*slot as f64 + jitter(t), *steps),
                        3,
                        box_colour.mix(0.8).filled(),
                    )
                },
            ))
            .map_err(plot_error)?
            .label("trial, reached the goal")
            .legend(move |(x, y)| Circle::new((x + 8, y), 3, box_colour.mix(0.8).filled()));
        if any_censored {
            let limit = step_limit as f64;
            chart
                .draw_series([PathElement::new(
                    vec![(-0.5, limit), (methods.len() as f64 - 0.5, limit)],
                    RED.mix(0.5).stroke_width(1),
                )])
                .map_err(plot_error)?;
            chart
                .draw_series(points.iter().filter(|(_, t, _)| !t.reached_goal).map(
                    |(slot, t, steps)| {
                        Cross::new((*slot as f64 + jitter(t), *steps), 5, RED.stroke_width(2))
                    },
                ))
                .map_err(plot_error)?
                .label(format!("trial, censored at the step limit {step_limit}"))
                .legend(|(x, y)| Cross::new((x + 8, y), 5, RED.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK.mix(0.4))
            .label_font(("sans-serif", 15))
            .draw()
            .map_err(plot_error)?;
        root.present().map_err(plot_error)?;
    }
    Ok(svg)
}

pub(crate) fn plot_error(error: impl fmt::Display) -> PlotError {
    PlotError::Drawing(error.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    const STEP_LIMIT: u64 = 6000;

    /// Steps of each trial of a method; 0 marks a trial that did not reach the goal.
    fn trials_of(method: &str, steps: &[u64]) -> Vec<TrialResult> {
        steps
            .iter()
            .enumerate()
            .map(|(index, &steps)| TrialResult {
                method: method.to_owned(),
                trial: index as u32,
                seed: 42 + index as u64,
                reached_goal: steps != 0,
                steps: if steps == 0 { STEP_LIMIT } else { steps },
                collisions: index as u64 % 2,
                wrong_corridor_entries: u32::from(method == "sa"),
                path_length_cm: 4000.0 + 10.0 * index as f64,
                min_clearance_cm: 12.5,
                longest_stall_ticks: 3 * index as u64,
            })
            .collect()
    }

    /// PF clearly faster than PMF, SA slow and failing twice, PF(MOM) like PF.
    fn experiment() -> Vec<TrialResult> {
        let mut trials = trials_of("pf", &[1431, 1500, 1520, 1550, 1600, 1726]);
        trials.extend(trials_of("pmf", &[1626, 1700, 1760, 1790, 1850, 1985]));
        trials.extend(trials_of("sa", &[1623, 1900, 0, 2100, 3679, 0]));
        trials.extend(trials_of("pf-mom", &[1445, 1500, 1540, 1560, 1600, 1661]));
        trials
    }

    const METHODS: [&str; 4] = ["pf", "pmf", "sa", "pf-mom"];

    fn report() -> Report {
        Report::new(&experiment(), &METHODS, STEP_LIMIT, &paper_figures()).unwrap()
    }

    fn keys(value: &Value) -> Vec<&str> {
        value
            .as_object()
            .unwrap()
            .keys()
            .map(String::as_str)
            .collect()
    }

    #[test]
    fn json_has_the_keys_scripts_depend_on() {
        let json = report().to_json();
        let mut methods = keys(&json["methods"]);
        methods.sort_unstable();
        assert_eq!(methods, ["pf", "pf-mom", "pmf", "sa"]);
        for method in METHODS {
            let row = &json["methods"][method];
            for key in [
                "mean",
                "sd",
                "min",
                "max",
                "reached",
                "trials",
                "collisions",
                "wrong_corridor_entries",
                "mean_path_length_cm",
            ] {
                assert!(row[key].is_number(), "{method}.{key} is {}", row[key]);
            }
        }
        let mut tests = keys(&json["welch"]);
        tests.sort_unstable();
        assert_eq!(tests, ["pf_vs_pf-mom", "pf_vs_pmf", "pf_vs_sa"]);
        for test in tests {
            let mut fields = keys(&json["welch"][test]);
            fields.sort_unstable();
            assert_eq!(fields, ["df", "p", "t"]);
        }
        assert_eq!(json["methods"]["sa"]["reached"], 4);
        assert_eq!(json["methods"]["sa"]["trials"], 6);
        assert_eq!(json["methods"]["sa"]["max"], STEP_LIMIT);
    }

    #[test]
    fn json_writes_null_for_an_undefined_test_and_a_single_trials_sd() {
        let mut trials = trials_of("pf", &[1500, 1600]);
        trials.extend(trials_of("pmf", &[1700]));
        let json = Report::new(&trials, &["pf", "pmf"], STEP_LIMIT, &[])
            .unwrap()
            .to_json();
        assert!(json["welch"]["pf_vs_pmf"].is_null());
        assert!(json["methods"]["pmf"]["sd"].is_null());
        assert!(json["methods"]["pf"]["sd"].is_number());
        assert!(json["paper_welch"]["pf_vs_pmf"].is_null());
    }

    #[test]
    fn pf_is_read_as_faster_than_pmf_and_no_different_from_mom() {
        let report = report();
        let readings: Vec<String> = report
            .comparisons()
            .iter()
            .map(Comparison::reading)
            .collect();
        assert!(
            readings[0].starts_with("pf is faster than pmf, p = "),
            "{}",
            readings[0]
        );
        assert!(
            readings[2].starts_with("no significant difference"),
            "{}",
            readings[2]
        );
        let paper = report.comparisons()[0].paper_welch.unwrap();
        assert!((paper.t - -7.100_112).abs() < 1e-5);
    }

    #[test]
    fn markdown_steps_table_has_one_row_per_method_in_order() {
        let markdown = report().to_markdown();
        let first_table: Vec<&str> = markdown
            .lines()
            .skip_while(|line| !line.starts_with('|'))
            .take_while(|line| line.starts_with('|'))
            .collect();
        assert_eq!(first_table.len(), 2 + METHODS.len());
        for (line, method) in first_table[2..].iter().zip(METHODS) {
            assert!(line.starts_with(&format!("| {method} |")), "{line}");
        }
        assert!(markdown.contains("| sa | "));
        assert!(markdown.contains("4/6, 2 censored at 6000"));
        assert!(markdown.contains("1534.1 ± 103.0 (1431-1726)"));
        assert!(markdown.contains("| pf vs pmf |"));
    }

    #[test]
    fn terminal_table_lists_methods_in_order_and_flags_censoring() {
        let text = report().to_string();
        let positions: Vec<usize> = ["\npf ", "\npmf ", "\nsa ", "\npf-mom "]
            .iter()
            .map(|row| text.find(row).unwrap())
            .collect();
        assert!(positions.windows(2).all(|w| w[0] < w[1]), "{text}");
        assert!(text.contains("Welch's t-test, pf against each other method"));
        assert!(text.contains("Censored:"));
        assert!(text.contains("pf is faster than pmf"));
    }

    #[test]
    fn method_csv_parses_back_to_the_summary_numbers() {
        let report = report();
        let csv = report.to_csv();
        let lines: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
        assert_eq!(lines[0], METHOD_CSV_HEADER);
        assert_eq!(lines.len(), 1 + METHODS.len());
        let column = |name: &str| METHOD_CSV_HEADER.iter().position(|h| *h == name).unwrap();
        for (fields, summary) in lines[1..].iter().zip(report.summaries()) {
            assert_eq!(fields.len(), METHOD_CSV_HEADER.len());
            assert_eq!(fields[column("method")], summary.method);
            let number = |name: &str| fields[column(name)].parse::<f64>().unwrap();
            assert_eq!(number("mean"), summary.mean_steps);
            assert_eq!(number("sd"), summary.sd_steps.unwrap());
            assert_eq!(number("min"), summary.min_steps as f64);
            assert_eq!(number("max"), summary.max_steps as f64);
            assert_eq!(number("reached"), f64::from(summary.reached));
            assert_eq!(number("mean_path_length_cm"), summary.mean_path_length_cm);
        }
        let pmf_t: f64 = lines[2][column("welch_t")].parse().unwrap();
        assert_eq!(pmf_t, report.comparisons()[0].welch.unwrap().t);
        assert_eq!(
            lines[1][column("welch_t")],
            "",
            "the baseline has no test against itself"
        );
    }

    #[test]
    fn trials_csv_has_one_row_per_trial_with_censored_steps_counted_at_the_limit() {
        let csv = report().trials_csv();
        let lines: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
        assert_eq!(lines[0], TRIAL_CSV_HEADER);
        assert_eq!(lines.len(), 1 + experiment().len());
        let censored: Vec<&Vec<&str>> = lines[1..].iter().filter(|f| f[3] == "false").collect();
        assert_eq!(censored.len(), 2);
        assert!(censored.iter().all(|f| f[0] == "sa" && f[5] == "6000"));
        for (fields, trial) in lines[1..].iter().zip(report().trials()) {
            assert_eq!(fields[1].parse::<u32>().unwrap(), trial.trial);
            assert_eq!(fields[2].parse::<u64>().unwrap(), trial.seed);
            assert_eq!(fields[8].parse::<f64>().unwrap(), trial.path_length_cm);
        }
    }

    /// Whether the SVG has a text element reading exactly `text` (plotters puts the text on a
    /// line of its own).
    fn has_text(svg: &str, text: &str) -> bool {
        svg.contains(&format!(">\n{text}\n</text>"))
    }

    #[test]
    fn box_plot_is_svg_with_every_method_label() {
        let svg = report().box_plot_svg().unwrap();
        assert!(svg.contains("<svg"));
        assert!(svg.trim_end().ends_with("</svg>"));
        for method in METHODS {
            assert!(has_text(&svg, method), "no label {method}");
        }
        assert!(svg.contains("censored at the step limit 6000"));
        assert!(svg.contains("steps to goal"));
    }

    #[test]
    fn box_plot_labels_every_method_for_any_method_count() {
        let names = ["a", "b", "c", "d", "e", "f", "g"];
        for count in 1..=names.len() {
            let mut trials = Vec::new();
            for name in &names[..count] {
                trials.extend(trials_of(name, &[100, 120, 130]));
            }
            let svg = box_plot_svg(&trials, &names[..count], STEP_LIMIT).unwrap();
            for name in &names[..count] {
                assert!(has_text(&svg, name), "{count}: no label {name}");
            }
            assert!(!svg.contains("censored"));
        }
    }

    #[test]
    fn box_plot_of_a_method_without_trials_still_draws() {
        let svg = box_plot_svg(&trials_of("pf", &[100]), &["pf", "pmf"], STEP_LIMIT).unwrap();
        assert!(has_text(&svg, "pmf"));
        let empty = box_plot_svg(&[], &["pf"], STEP_LIMIT).unwrap();
        assert!(has_text(&empty, "pf"));
    }

    #[test]
    fn the_same_input_renders_byte_identical_output() {
        let (a, b) = (report(), report());
        assert_eq!(a.to_string(), b.to_string());
        assert_eq!(a.to_markdown(), b.to_markdown());
        assert_eq!(a.to_csv(), b.to_csv());
        assert_eq!(a.trials_csv(), b.trials_csv());
        assert_eq!(a.to_json().to_string(), b.to_json().to_string());
        assert_eq!(a.box_plot_svg().unwrap(), b.box_plot_svg().unwrap());
    }

    #[test]
    fn trial_input_order_does_not_change_the_report() {
        let mut shuffled = experiment();
        shuffled.reverse();
        let other = Report::new(&shuffled, &METHODS, STEP_LIMIT, &paper_figures()).unwrap();
        assert_eq!(other.to_csv(), report().to_csv());
        assert_eq!(other.trials_csv(), report().trials_csv());
    }

    #[test]
    fn inconsistent_trials_are_rejected() {
        let good = experiment();
        let mut duplicate = good.clone();
        duplicate.push(good[0].clone());
        let mut reseeded = good.clone();
        reseeded[7].seed = 9;
        let cases: [(&[TrialResult], &[&str], ReportError); 5] = [
            (&good, &[], ReportError::NoMethods),
            (
                &good,
                &["pf", "pf"],
                ReportError::DuplicateMethod {
                    method: "pf".into(),
                },
            ),
            (
                &good,
                &["pf", "ppf"],
                ReportError::NoTrials {
                    method: "ppf".into(),
                },
            ),
            (
                &duplicate,
                &["pf"],
                ReportError::DuplicateTrial {
                    method: "pf".into(),
                    trial: 0,
                },
            ),
            (
                &reseeded,
                &["pf", "pmf"],
                ReportError::SeedMismatch {
                    trial: 1,
                    method: "pmf".into(),
                    seed: 9,
                    first_method: "pf".into(),
                    first_seed: 43,
                },
            ),
        ];
        for (trials, methods, expected) in cases {
            assert_eq!(
                Report::new(trials, methods, STEP_LIMIT, &[]),
                Err(expected),
                "methods {methods:?}"
            );
        }
    }

    #[test]
    fn p_values_are_formatted_readably_at_every_scale() {
        let cases = [
            (0.5, "0.500"),
            (0.003_14, "0.003"),
            (1.84e-8, "1.8e-8"),
            (0.0, "< 1e-300"),
        ];
        for (p, expected) in cases {
            assert_eq!(format_p(p), expected);
        }
    }
}
