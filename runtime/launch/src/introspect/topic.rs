//! One topic of a run, for `pfnav topic list|echo|hz`: the topics by path ([`topic_of`],
//! [`topics`]), every frame of one as it arrives ([`watch`]), and its receive rate over a
//! sliding window ([`RateWindow`]).

use super::describe::Describe;
use crate::runs::live_runs;
use frames::{FrameHeader, NoticeKind, RunNoticeFrame};
use ipc::{IpcNode, RunId, Subscriber, Topic, TypedTopic, WaitOutcome, topics};
use serde::Serialize;
use std::time::{Duration, Instant};

/// The topic of path `path` (`sensors`, `module/avoid/potential`, ...); a module's name alone
/// (`avoid`) names its potential topic.
pub fn topic_of(path: &str) -> Option<Topic> {
    let path = path.trim_matches('/');
    Topic::all().into_iter().find(|topic| {
        topic.path() == path
            || matches!(topic, Topic::Potential(_))
                && topic.path() == format!("module/{path}/potential")
    })
}

/// A topic of a run, as `pfnav topic list` shows it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct TopicRow {
    /// Its path below the run.
    pub topic: String,
    /// The frame type it carries (its versioned type name).
    pub frame_type: String,
    /// Frame size, bytes.
    pub size: usize,
    /// Processes that have it open now.
    pub nodes: usize,
}

/// The topics of `run`, from iceoryx2's list of its services.
pub fn topics(run: &RunId) -> anyhow::Result<Vec<TopicRow>> {
    Ok(ipc::run_services(run)?
        .into_iter()
        .map(|service| TopicRow {
            topic: service.path,
            frame_type: service.type_name,
            size: service.size,
            nodes: service.nodes,
        })
        .collect())
}

/// Why [`watch`] returned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WatchEnd {
    /// The callback asked to stop.
    Done,
    /// SIGINT or SIGTERM.
    Interrupted,
    /// The run is no longer going.
    RunEnded,
}

/// Calls `each` with every frame of `topic` in `run` as it arrives (with the time it was
/// taken), until `each` returns false, a signal, or the end of the run; `each` is also called
/// with `None` at least every `tick` (for a rate printed once a second). Frames are taken with
/// the run's one QoS (latest frame only, safe overflow): a frame that arrives while the
/// previous one has not been taken yet replaces it, and the run never waits for us.
pub fn watch(
    run: &RunId,
    topic: Topic,
    tick: Duration,
    mut each: impl FnMut(Option<(&dyn Describe, Instant)>) -> bool,
) -> anyhow::Result<WatchEnd> {
    // The typed topics pair each topic with its frame type: a wrong pair does not compile.
    match topic {
        Topic::Sensors => watch_typed(run, topics::SENSORS, tick, &mut each),
        Topic::Potential(module) => watch_typed(run, topics::potential(module), tick, &mut each),
        Topic::Command => watch_typed(run, topics::COMMAND, tick, &mut each),
        Topic::ActiveSet => watch_typed(run, topics::ACTIVE_SET, tick, &mut each),
        Topic::Control => watch_typed(run, topics::CONTROL, tick, &mut each),
        Topic::Events => watch_typed(run, topics::EVENTS, tick, &mut each),
        Topic::Pose => watch_typed(run, topics::POSE, tick, &mut each),
        Topic::Status => watch_typed(run, topics::STATUS, tick, &mut each),
        Topic::RestartRequests => watch_typed(run, topics::RESTART_REQUESTS, tick, &mut each),
        Topic::RestartReplies => watch_typed(run, topics::RESTART_REPLIES, tick, &mut each),
        Topic::Composed => watch_typed(run, topics::COMPOSED, tick, &mut each),
        Topic::Notices => watch_typed(run, topics::NOTICES, tick, &mut each),
        Topic::RecordProgress => watch_typed(run, topics::RECORD_PROGRESS, tick, &mut each),
    }
}

/// How often [`watch`] looks whether the run is still going (besides the end notice).
const LIVENESS_PERIOD: Duration = Duration::from_secs(1);

/// Whether `notices` brought the end of the run.
pub(super) fn ends_run(notices: &Subscriber<RunNoticeFrame>) -> bool {
    let mut ended = false;
    notices.drain(|notice| ended |= notice.kind() == Some(NoticeKind::End));
    ended
}

fn watch_typed<T: ipc::Frame + Describe>(
    run: &RunId,
    typed: TypedTopic<T>,
    tick: Duration,
    each: &mut impl FnMut(Option<(&dyn Describe, Instant)>) -> bool,
) -> anyhow::Result<WatchEnd> {
    let node = IpcNode::create(run, &format!("observer-{}", std::process::id()))?;
    let subscriber = node.subscriber(typed)?;
    let topic = typed.topic();
    // The end notice, to leave the run at once (the notices' own echo sees it as a frame).
    let notices = match topic {
        Topic::Notices => None,
        _ => Some(node.subscriber::<RunNoticeFrame>(topics::NOTICES)?),
    };
    let waiter = match topic {
        Topic::Notices => node.waiter(&[topic])?,
        _ => node.waiter(&[topic, Topic::Notices])?,
    };
    let mut last_liveness = Instant::now();
    let mut last_tick = Instant::now();
    loop {
        if let WaitOutcome::TerminationRequested = waiter.wait(tick)? {
            return Ok(WatchEnd::Interrupted);
        }
        let mut go_on = true;
        subscriber.drain(|frame| {
            if go_on {
                go_on = each(Some((frame, Instant::now())));
            }
        });
        if !go_on {
            return Ok(WatchEnd::Done);
        }
        if notices.as_ref().is_some_and(ends_run) {
            // A last call for what came since the last one (a rate's last report).
            each(None);
            return Ok(WatchEnd::RunEnded);
        }
        if last_tick.elapsed() >= tick {
            last_tick = Instant::now();
            if !each(None) {
                return Ok(WatchEnd::Done);
            }
        }
        if last_liveness.elapsed() >= LIVENESS_PERIOD {
            last_liveness = Instant::now();
            if !live_runs().contains(run) {
                each(None);
                return Ok(WatchEnd::RunEnded);
            }
        }
    }
}

/// Receive-time statistics of a topic over a sliding window, like `ros2 topic hz`.
#[derive(Clone, Debug, Default)]
pub struct RateWindow {
    window: usize,
    last: Option<Instant>,
    periods_s: std::collections::VecDeque<f64>,
    /// Frames whose sequence number shows that frames before them were not taken (replaced
    /// while we were not looking), per the same writer generation.
    pub missed: u64,
    last_seq: Option<(u32, u64)>,
}

/// What a [`RateWindow`] says.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RateStats {
    /// Frames per second: 1 / the mean period.
    pub rate_hz: f64,
    /// Shortest period, s.
    pub min_s: f64,
    /// Longest period, s.
    pub max_s: f64,
    /// Mean period, s.
    pub mean_s: f64,
    /// Standard deviation of the period (jitter), s.
    pub std_dev_s: f64,
    /// Periods in the window.
    pub window: usize,
}

impl RateWindow {
    /// A window of the last `window` periods (at least 1).
    pub fn new(window: usize) -> Self {
        Self {
            window: window.max(1),
            ..Self::default()
        }
    }

    /// Takes a frame received at `at` with `header`.
    pub fn push(&mut self, at: Instant, header: &FrameHeader) {
        if let Some(last) = self.last {
            self.periods_s
                .push_back(at.saturating_duration_since(last).as_secs_f64());
            while self.periods_s.len() > self.window {
                self.periods_s.pop_front();
            }
        }
        self.last = Some(at);
        if let Some((generation, sequence)) = self.last_seq
            && generation == header.generation
            && header.sequence > sequence + 1
        {
            self.missed += header.sequence - sequence - 1;
        }
        self.last_seq = Some((header.generation, header.sequence));
    }

    /// The statistics over the window, `None` before two frames.
    pub fn stats(&self) -> Option<RateStats> {
        let n = self.periods_s.len();
        if n == 0 {
            return None;
        }
        let mean = self.periods_s.iter().sum::<f64>() / n as f64;
        let variance = self
            .periods_s
            .iter()
            .map(|p| (p - mean) * (p - mean))
            .sum::<f64>()
            / n as f64;
        Some(RateStats {
            rate_hz: if mean > 0.0 {
                1.0 / mean
            } else {
                f64::INFINITY
            },
            min_s: self.periods_s.iter().copied().fold(f64::INFINITY, f64::min),
            max_s: self.periods_s.iter().copied().fold(0.0, f64::max),
            mean_s: mean,
            std_dev_s: variance.sqrt(),
            window: n,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use frames::ModuleId;

    #[test]
    fn topics_are_found_by_path_or_by_module_name() {
        let cases = [
            ("sensors", Some(Topic::Sensors)),
            ("/composed/", Some(Topic::Composed)),
            (
                "module/avoid/potential",
                Some(Topic::Potential(ModuleId::AVOID)),
            ),
            ("mapnavi", Some(Topic::Potential(ModuleId::MAPNAVI))),
            (
                "module/module5/potential",
                Some(Topic::Potential(ModuleId(5))),
            ),
            ("restart/request", Some(Topic::RestartRequests)),
            ("nonsense", None),
        ];
        for (path, expected) in cases {
            assert_eq!(topic_of(path), expected, "{path}");
        }
    }

    #[test]
    fn the_rate_window_gives_mean_extremes_and_jitter_of_the_periods_and_counts_missed_frames() {
        let mut window = RateWindow::new(3);
        let start = Instant::now();
        let mut header = FrameHeader::default();
        // Periods 40, 60, 50, 50 ms; the window keeps the last three.
        for (ms, sequence) in [(0, 0), (40, 1), (100, 2), (150, 5), (200, 6)] {
            header.sequence = sequence;
            window.push(start + Duration::from_millis(ms), &header);
        }
        let stats = window.stats().unwrap();
        assert_eq!(stats.window, 3);
        assert!((stats.mean_s - 0.160 / 3.0).abs() < 1e-9, "{stats:?}");
        assert!((stats.min_s - 0.050).abs() < 1e-9 && (stats.max_s - 0.060).abs() < 1e-9);
        let mean: f64 = 0.160 / 3.0;
        let var = ((0.06_f64 - mean).powi(2) + 2.0 * (0.05_f64 - mean).powi(2)) / 3.0;
        assert!((stats.std_dev_s - var.sqrt()).abs() < 1e-9);
        assert_eq!(window.missed, 2);
        assert!(RateWindow::new(5).stats().is_none());
    }
}
