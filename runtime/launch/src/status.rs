//! The status line of a process run (`pfnav run --lockstep|--realtime`, not with `--json`): the
//! tick, mission state and leg, the latest command's v and ω, the ETA, deadline misses,
//! fail-safe ticks, watchdog restarts and the processes stale now.
//!
//! On a terminal it is one line refreshed in place (indicatif); otherwise (stderr is a file or a
//! pipe) one line is printed every [`PLAIN_PERIOD_S`] seconds, so a 2-minute run writes about 24
//! lines instead of 500. The text, the ETA and the cadence are pure functions of their inputs
//! (elapsed time is an argument), so tests pin them.
//!
//! The ETA is the plan's remaining length (from the robot's true position to the next landmark,
//! then the remaining legs of the plan) over the robot's mean speed of the last
//! [`PACE_WINDOW_S`] seconds of wall time (so in lockstep it says when the run will end, not
//! the robot's time); `ETA --` until that speed is known, or while the robot stands.

use frames::LandmarkId;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use map::graph::GraphMap;
use std::collections::VecDeque;
use std::io::IsTerminal;
use std::time::Instant;

/// Without a terminal, one status line this often, s.
pub const PLAIN_PERIOD_S: f64 = 5.0;

/// The mean speed behind the ETA is taken over this much wall time, s.
pub const PACE_WINDOW_S: f64 = 10.0;

/// The least wall time the speed is measured over before there is an ETA, s.
const PACE_MIN_SPAN_S: f64 = 1.0;

/// Below this mean speed the robot counts as standing: no ETA, cm/s.
const STANDING_CM_S: f64 = 0.5;

/// What the status line shows.
#[derive(Clone, Debug, PartialEq)]
pub struct StatusFields {
    /// The latest pose's tick.
    pub tick: u64,
    /// The mission state's name.
    pub state: &'static str,
    /// The leg: from, to.
    pub leg: (LandmarkId, LandmarkId),
    /// The latest command's forward speed, cm/s.
    pub v_cm_s: f64,
    /// The latest command's turning rate, rad/s.
    pub omega_rad_s: f64,
    /// Wall time left, s (`None`: unknown).
    pub eta_s: Option<f64>,
    /// Deadline misses of every process, every generation.
    pub misses: u64,
    /// Ticks the composer held the robot because Avoid was stale.
    pub fail_safe: u64,
    /// Watchdog restarts.
    pub watchdog: u32,
    /// The processes stale now, each with how long it has been silent.
    pub stale: Vec<String>,
}

/// The status line's text.
pub fn status_text(f: &StatusFields) -> String {
    let (from, to) = f.leg;
    format!(
        "tick {:>6}  {:<8} leg {from}→{to}  v {:>5.1} cm/s  ω {:>5.2} rad/s  {}  misses {}  \
         fail-safe {}  watchdog {}  stale {}",
        f.tick,
        f.state,
        f.v_cm_s,
        f.omega_rad_s,
        eta_text(f.eta_s),
        f.misses,
        f.fail_safe,
        f.watchdog,
        if f.stale.is_empty() {
            "none".to_owned()
        } else {
            f.stale.join(", ")
        },
    )
}

/// `ETA m:ss` (`h:mm:ss` from an hour on), `ETA --` when unknown.
pub fn eta_text(eta_s: Option<f64>) -> String {
    match eta_s.filter(|s| s.is_finite() && *s >= 0.0) {
        None => "ETA --".to_owned(),
        Some(s) => {
            let total = s.round() as u64;
            let (h, m, s) = (total / 3600, total / 60 % 60, total % 60);
            if h > 0 {
                format!("ETA {h}:{m:02}:{s:02}")
            } else {
                format!("ETA {m}:{s:02}")
            }
        }
    }
}

/// What is left of the plan, cm: from (`x_cm`, `y_cm`) straight to the first landmark of
/// `remaining` (the one the robot heads for), then along the plan's arcs to its last. `None`
/// when a landmark is not on `graph` (the map with true positions) or `remaining` is empty.
pub fn remaining_cm(
    graph: &GraphMap,
    remaining: &[LandmarkId],
    x_cm: f64,
    y_cm: f64,
) -> Option<f64> {
    let next = graph.node(*remaining.first()?)?.position;
    let to_next = (next.x - x_cm).hypot(next.y - y_cm);
    let legs = if remaining.len() > 1 {
        graph.path_length(remaining)?
    } else {
        0.0
    };
    Some(to_next + legs)
}

/// The robot's recent mean speed over wall time: distance travelled over the last
/// [`PACE_WINDOW_S`] seconds.
#[derive(Clone, Debug, Default)]
pub struct Pace {
    /// (elapsed wall time s, distance travelled so far cm), oldest first.
    samples: VecDeque<(f64, f64)>,
}

impl Pace {
    /// Notes that the robot had travelled `path_cm` at `elapsed_s`.
    pub fn add(&mut self, elapsed_s: f64, path_cm: f64) {
        self.samples.push_back((elapsed_s, path_cm));
        while self
            .samples
            .get(1)
            .is_some_and(|&(t, _)| elapsed_s - t >= PACE_WINDOW_S)
        {
            self.samples.pop_front();
        }
    }

    /// The mean speed, cm per wall second; `None` over less than a second.
    pub fn mean_cm_s(&self) -> Option<f64> {
        let (&(t0, d0), &(t1, d1)) = (self.samples.front()?, self.samples.back()?);
        (t1 - t0 >= PACE_MIN_SPAN_S).then(|| (d1 - d0) / (t1 - t0))
    }

    /// The time to cover `remaining_cm` at the mean speed, s; `None` when either is unknown or
    /// the robot stands.
    pub fn eta_s(&self, remaining_cm: Option<f64>) -> Option<f64> {
        let speed = self.mean_cm_s().filter(|&v| v >= STANDING_CM_S)?;
        Some(remaining_cm? / speed)
    }
}

/// When a line is due without a terminal: every `period_s` of elapsed time, the first one
/// period after the start.
#[derive(Clone, Debug)]
pub struct Cadence {
    period_s: f64,
    next_s: f64,
}

impl Cadence {
    /// A line every `period_s`.
    pub fn every(period_s: f64) -> Self {
        Self {
            period_s,
            next_s: period_s,
        }
    }

    /// Whether a line is due at `elapsed_s`; the next one is then due a period later (after a
    /// stall, one line, not one per period missed).
    pub fn due(&mut self, elapsed_s: f64) -> bool {
        if elapsed_s < self.next_s {
            return false;
        }
        while self.next_s <= elapsed_s {
            self.next_s += self.period_s;
        }
        true
    }
}

/// The status line on stderr: refreshed in place on a terminal, else a line every
/// [`PLAIN_PERIOD_S`]; nothing when not shown.
#[derive(Debug)]
pub struct StatusLine {
    shown: bool,
    bar: Option<ProgressBar>,
    cadence: Cadence,
    pace: Pace,
    started: Instant,
}

impl StatusLine {
    /// A status line, shown when `shown` (not with `--json`).
    pub fn new(shown: bool) -> Self {
        let bar = (shown && std::io::stderr().is_terminal()).then(|| {
            let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
            if let Ok(style) = ProgressStyle::with_template("{msg}") {
                bar.set_style(style);
            }
            bar
        });
        Self {
            shown,
            bar,
            cadence: Cadence::every(PLAIN_PERIOD_S),
            pace: Pace::default(),
            started: Instant::now(),
        }
    }

    /// Notes the distance travelled now, for the ETA.
    pub fn travelled(&mut self, now: Instant, path_cm: f64) {
        let elapsed = now.saturating_duration_since(self.started).as_secs_f64();
        self.pace.add(elapsed, path_cm);
    }

    /// The ETA for `remaining_cm`.
    pub fn eta_s(&self, remaining_cm: Option<f64>) -> Option<f64> {
        self.pace.eta_s(remaining_cm)
    }

    /// Shows `fields` (on a terminal now; else if a line is due).
    pub fn show(&mut self, now: Instant, fields: &StatusFields) {
        if !self.shown {
            return;
        }
        match &self.bar {
            Some(bar) => bar.set_message(status_text(fields)),
            None => {
                let elapsed = now.saturating_duration_since(self.started).as_secs_f64();
                if self.cadence.due(elapsed) {
                    eprintln!("{}", status_text(fields));
                }
            }
        }
    }

    /// Prints `message` on its own line, above the status line.
    pub fn println(&self, message: &str) {
        match &self.bar {
            Some(bar) => bar.suspend(|| eprintln!("{message}")),
            None => eprintln!("{message}"),
        }
    }
}

impl Drop for StatusLine {
    /// Leaves the last status line on the terminal.
    fn drop(&mut self) {
        if let Some(bar) = &self.bar {
            bar.abandon();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use map::graph::{GraphArc, Node};
    use nalgebra::Point2;

    fn fields(v_cm_s: f64, omega_rad_s: f64, eta_s: Option<f64>) -> StatusFields {
        StatusFields {
            tick: 1234,
            state: "Next LM",
            leg: (LandmarkId(2), LandmarkId(3)),
            v_cm_s,
            omega_rad_s,
            eta_s,
            misses: 4,
            fail_safe: 0,
            watchdog: 1,
            stale: vec!["avoid 0.4 s".to_owned()],
        }
    }

    #[test]
    fn the_status_line_shows_the_command_and_the_eta() {
        let cases = [
            (
                fields(27.5, -0.31, Some(83.4)),
                "tick   1234  Next LM  leg 2→3  v  27.5 cm/s  ω -0.31 rad/s  ETA 1:23  misses 4  \
                 fail-safe 0  watchdog 1  stale avoid 0.4 s",
            ),
            (
                fields(0.0, 0.0, None),
                "tick   1234  Next LM  leg 2→3  v   0.0 cm/s  ω  0.00 rad/s  ETA --  misses 4  \
                 fail-safe 0  watchdog 1  stale avoid 0.4 s",
            ),
        ];
        for (f, expected) in cases {
            assert_eq!(status_text(&f), expected);
        }
    }

    #[test]
    fn the_eta_reads_minutes_and_seconds_and_dashes_when_unknown() {
        let cases = [
            (None, "ETA --"),
            (Some(f64::NAN), "ETA --"),
            (Some(f64::INFINITY), "ETA --"),
            (Some(-1.0), "ETA --"),
            (Some(0.2), "ETA 0:00"),
            (Some(59.6), "ETA 1:00"),
            (Some(125.0), "ETA 2:05"),
            (Some(3725.0), "ETA 1:02:05"),
        ];
        for (eta, expected) in cases {
            assert_eq!(eta_text(eta), expected, "{eta:?}");
        }
    }

    #[test]
    fn the_remaining_length_runs_to_the_next_landmark_then_along_the_plan() {
        let node = |id: u8, x: f64, y: f64| Node {
            id: LandmarkId(id),
            position: Point2::new(x, y),
        };
        let arc = |from: u8, to: u8, length_cm: f64| GraphArc {
            from: LandmarkId(from),
            to: LandmarkId(to),
            heading_rad: 0.0,
            length_cm,
        };
        let graph = GraphMap::new(
            vec![
                node(1, 0.0, 0.0),
                node(2, 300.0, 0.0),
                node(3, 300.0, 400.0),
            ],
            vec![arc(1, 2, 300.0), arc(2, 3, 400.0)],
        )
        .unwrap();
        let ids = |ids: &[u8]| ids.iter().map(|&i| LandmarkId(i)).collect::<Vec<_>>();
        // 3 m 40 cm to 2 (along x, 40 cm off the line: hypot(200, 40) ≈ 204), then 4 m.
        let left = remaining_cm(&graph, &ids(&[2, 3]), 100.0, 40.0).unwrap();
        assert!((left - (200f64.hypot(40.0) + 400.0)).abs() < 1e-9, "{left}");
        assert_eq!(remaining_cm(&graph, &ids(&[3]), 300.0, 100.0), Some(300.0));
        assert_eq!(remaining_cm(&graph, &ids(&[9]), 0.0, 0.0), None);
        assert_eq!(remaining_cm(&graph, &[], 0.0, 0.0), None);
    }

    #[test]
    fn the_eta_is_the_remaining_length_over_the_recent_mean_speed() {
        let mut pace = Pace::default();
        assert_eq!(pace.eta_s(Some(600.0)), None, "no speed yet");
        pace.add(0.0, 0.0);
        pace.add(0.5, 10.0);
        assert_eq!(pace.eta_s(Some(600.0)), None, "half a second is too short");
        // 30 cm/s for 20 s: the mean over the last 10 s only.
        for i in 1..=20 {
            pace.add(f64::from(i), 30.0 * f64::from(i));
        }
        assert_eq!(pace.mean_cm_s(), Some(30.0));
        assert_eq!(pace.eta_s(Some(600.0)), Some(20.0));
        assert_eq!(pace.eta_s(None), None);
        // It stops: after 10 s standing the mean is 0 and there is no ETA.
        for i in 21..=31 {
            pace.add(f64::from(i), 600.0);
        }
        assert_eq!(pace.mean_cm_s(), Some(0.0));
        assert_eq!(pace.eta_s(Some(600.0)), None);
    }

    #[test]
    fn without_a_terminal_a_line_is_due_every_five_seconds() {
        let mut cadence = Cadence::every(PLAIN_PERIOD_S);
        // The supervisor looks every 250 ms: over 2 minutes, 24 lines, at 5, 10, ... 120 s.
        let due: Vec<f64> = (0..=480)
            .map(|i| f64::from(i) * 0.25)
            .filter(|&t| cadence.due(t))
            .collect();
        let expected: Vec<f64> = (1..=24).map(|i| f64::from(i) * 5.0).collect();
        assert_eq!(due, expected);
        // After a stall of 12 s, one line, and the next 5 s on the grid.
        let mut cadence = Cadence::every(5.0);
        assert!(cadence.due(12.0));
        assert!(!cadence.due(14.9));
        assert!(cadence.due(15.0));
    }
}
