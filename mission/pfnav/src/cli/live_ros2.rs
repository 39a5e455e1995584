//! `pfnav run --in-process --ros2`: an in-process run on ROS 2, as the bridge process of a
//! process run publishes one (`ros2_dds::Bridge`: the same topics, messages, QoS and domain).
//! The engine's loop hands each tick (its command, sensors, true pose and any mission event) to
//! a DDS thread over a bounded channel without waiting: a full channel drops the tick for ROS 2
//! only, and counts it. Like the Foxglove live view, the run then goes at the robot's pace,
//! 50 ms a tick, so that each tick's stamp (tick 0's wall clock plus k ticks, the time line of
//! the bridge process and of a record) is about when it is published, and DDS peers discover
//! the node while the run is young. The thread's writes never wait either: a reliable reader
//! that falls behind makes RustDDS refuse a write (`Counts::failed`) rather than hold it up.

use anyhow::Context;
use frames::{LandmarkId, MotorCommand, NoticeKind, PoseFrame, RunNoticeFrame, SensorFrame, Tick};
use mission::engine::{Engine, RunSummary};
use ros2::msg::Time;
use ros2_dds::{Bridge, Counts};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Ticks the channel to the DDS thread holds (3.2 s at the robot's pace).
const QUEUE: usize = 64;

/// How long the node stays once the run has ended, so that RustDDS sends the last messages
/// (and repairs any a reliable reader missed) before the node leaves the domain.
const LINGER: Duration = Duration::from_millis(500);

/// One tick as the engine had it, or the run's end.
#[derive(Clone, Copy)]
struct Snapshot {
    tick: Tick,
    /// The simulator's pose at the start of the tick (what the driver publishes for it).
    pose: PoseFrame,
    sensors: SensorFrame,
    command: MotorCommand,
    /// The supervisor's notice of this tick, if any: a mission event, or the end.
    notice: Option<RunNoticeFrame>,
}

/// What was published, once the thread is done.
#[derive(Clone, Copy, Debug, Default)]
pub struct Published {
    /// The bridge's counts.
    pub counts: Counts,
    /// Ticks the engine's loop dropped because the channel was full.
    pub dropped: u64,
    /// Ticks handed over (published or dropped).
    pub ticks: u64,
}

/// The ROS 2 side of an in-process run: the DDS thread and the engine's pace.
#[derive(Debug)]
pub struct LiveRos2 {
    sender: Option<SyncSender<Snapshot>>,
    thread: Option<JoinHandle<Counts>>,
    started: Instant,
    dropped: u64,
    ticks: u64,
}

impl LiveRos2 {
    /// Joins ROS 2 domain `domain` as the node `/pfnav/bridge` on a thread of its own; the
    /// sensors reach `max_range_cm`; tick 0 is at `start_unix_ns`, tick k `period` × k later.
    pub fn start(
        domain: u16,
        max_range_cm: f64,
        start_unix_ns: u64,
        period: frames::TickPeriod,
    ) -> anyhow::Result<Self> {
        let (sender, receiver) = sync_channel(QUEUE);
        let (opened, is_open) = sync_channel(1);
        let thread = std::thread::Builder::new()
            .name("pfnav-ros2".to_owned())
            .spawn(move || {
                let dds = match Bridge::open(domain, max_range_cm) {
                    Ok(dds) => {
                        let _ = opened.send(Ok(()));
                        dds
                    }
                    Err(error) => {
                        let _ = opened.send(Err(error));
                        return Counts::default();
                    }
                };
                publish(dds, start_unix_ns, period, &receiver)
            })
            .context("starting the ROS 2 thread")?;
        match is_open.recv() {
            Ok(Ok(())) => {}
            Ok(Err(error)) => {
                let _ = thread.join();
                return Err(error).with_context(|| format!("joining ROS 2 domain {domain}"));
            }
            Err(_) => anyhow::bail!("the ROS 2 thread ended before it joined domain {domain}"),
        }
        eprintln!("pfnav: publishing the run on ROS 2, domain {domain}");
        Ok(Self {
            sender: Some(sender),
            thread: Some(thread),
            started: Instant::now(),
            dropped: 0,
            ticks: 0,
        })
    }

    /// Runs one tick of `engine` at the robot's pace, and hands it to the DDS thread.
    pub fn step(&mut self, engine: &mut Engine, step: &mut dyn FnMut(&mut Engine) -> bool) -> bool {
        let tick = engine.tick();
        super::live::at_the_robots_pace(self.started, engine.plant().tick_period(), tick);
        let pose = engine.plant().pose_frame(tick);
        let from_state = engine.mission().state().code();
        if !step(engine) {
            return false;
        }
        let notice = engine.last_frames().iter().find_map(|f| {
            f.event().map(|_| {
                let mut n = RunNoticeFrame {
                    kind: NoticeKind::Event.code(),
                    event: f.event,
                    landmark: f.event_landmark,
                    from_state,
                    to_state: engine.mission().state().code(),
                    ..RunNoticeFrame::default()
                };
                n.header.tick = tick;
                set_path(&mut n, engine.mission().path());
                n
            })
        });
        self.hand_over(Snapshot {
            tick,
            pose,
            sensors: *engine.last_sensors(),
            command: *engine.last_command(),
            notice,
        });
        true
    }

    /// Sends the run's end (`/pfnav/events`, `/rosout`), lets the thread publish what it holds
    /// and stop, and says what was published.
    pub fn finish(mut self, summary: &RunSummary) -> Published {
        let mut end = RunNoticeFrame {
            kind: NoticeKind::End.code(),
            role: u8::from(summary.reached_goal),
            steps: summary.steps,
            collisions: summary.collisions,
            ..RunNoticeFrame::default()
        };
        end.header.tick = summary.steps;
        // The end is sent whatever the channel holds: the thread is about to drain it.
        if let Some(sender) = &self.sender {
            let _ = sender.send(Snapshot {
                tick: summary.steps,
                pose: PoseFrame::default(),
                sensors: SensorFrame::empty(frames::DirectionGrid::default(), 0.0),
                command: MotorCommand::default(),
                notice: Some(end),
            });
        }
        let counts = self.stop();
        Published {
            counts,
            dropped: self.dropped,
            ticks: self.ticks,
        }
    }

    fn hand_over(&mut self, snapshot: Snapshot) {
        self.ticks += 1;
        if let Some(sender) = &self.sender
            && let Err(TrySendError::Full(_)) = sender.try_send(snapshot)
        {
            self.dropped += 1;
        }
    }

    fn stop(&mut self) -> Counts {
        drop(self.sender.take());
        self.thread
            .take()
            .and_then(|thread| thread.join().ok())
            .unwrap_or_default()
    }
}

impl Drop for LiveRos2 {
    fn drop(&mut self) {
        self.stop();
    }
}

/// `path` as the notice's path (as much of it as a notice holds).
fn set_path(n: &mut RunNoticeFrame, path: &[LandmarkId]) {
    let len = path.len().min(n.path.len());
    n.path[..len].copy_from_slice(&path[..len]);
    n.path_len = len as u8;
}

/// The DDS thread: publishes every snapshot until the engine's side hangs up, then lingers.
fn publish(
    mut dds: Bridge,
    start_unix_ns: u64,
    period: frames::TickPeriod,
    receiver: &Receiver<Snapshot>,
) -> Counts {
    let stamp = |tick: Tick| Time::from_ns(start_unix_ns + period.stamp_ns(tick));
    while let Ok(s) = receiver.recv() {
        let at = stamp(s.tick);
        match s.notice {
            Some(n) if n.kind() == Some(NoticeKind::End) => {
                launch::node::publish_ros2_notice(&mut dds, &n, at);
                continue;
            }
            _ => {}
        }
        // The command before the pose of its tick, so that /odom's twist is the command in
        // force (as the bridge process does).
        dds.command(&s.command);
        dds.sensors(&s.sensors, at);
        dds.pose(&s.pose, at);
        if let Some(n) = &s.notice {
            launch::node::publish_ros2_notice(&mut dds, n, at);
        }
    }
    std::thread::sleep(LINGER);
    dds.counts()
}
