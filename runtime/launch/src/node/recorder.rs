//! The recorder process (`--record FILE`): a subscriber like any other, which writes the run's
//! record from the topics, so that the composer records nothing and a killed composer loses no
//! tick. It buffers [`ipc::RECORDER_BUFFER`] frames per topic (composed ticks, sensors, pose,
//! the supervisor's notices), joins each composed tick with the sensors and pose of the same
//! tick, and writes every entry an in-process record has: ticks, events with their state
//! changes, every process's restarts, deadline misses, the end. It writes synchronously and
//! flushes after every batch (at least every 100 ms of a real-time run), so a killed recorder
//! loses at most what it had not flushed; a restarted one continues the file, and the
//! publishers' history gives it back the frames it missed. A write that fails (disk full,
//! file-size limit) ends it with the error, and the supervisor ends the run.
//!
//! In lockstep it publishes its progress, which the driver waits for (never more than half the
//! buffer ahead): the record of a lockstep run has every tick, kills or not.

use super::{NodeArgs, POLL, Status};
use crate::role::Role;
use anyhow::Context;
use frames::{
    ComposedFrame, MAX_MODULES, NodeState, NodeStatusFrame, NoticeKind, PoseFrame,
    RecordProgressFrame, RunNoticeFrame, SensorFrame, Tick,
};
use ipc::{IpcNode, Publisher, Subscriber, Topic, WaitOutcome, topics};
use map::scenario::Scenario;
use record::{
    DeadlineMissEntry, EndRecord, Entry, EventEntry, ProcessRole, RecordEntry, RecordMode,
    RecordWriter, RestartEntry, TickEntry, header_for,
};
use std::collections::{HashSet, VecDeque};
use std::fs::File;
use std::io::BufWriter;
use std::time::{Duration, Instant};

/// How many sensor and pose frames wait for their composed tick.
const JOIN_WINDOW: usize = 2 * ipc::RECORDER_BUFFER;

/// Events and restarts the recorder's sets hold without growing: its loop allocates for them
/// only past this many in one run.
const NOTED_CAPACITY: usize = 1024;

/// At the end, how long the recorder waits for the last ticks the supervisor names.
const END_WAIT: Duration = Duration::from_secs(3);

struct Inputs {
    composed: Subscriber<ComposedFrame>,
    sensors: Subscriber<SensorFrame>,
    pose: Subscriber<PoseFrame>,
    notices: Subscriber<RunNoticeFrame>,
    status: Subscriber<NodeStatusFrame>,
}

/// What is written, to skip what a predecessor wrote and to note composer restarts.
struct Written {
    /// (generation, sequence) of the newest composed tick written.
    newest_command: Option<(u32, u64)>,
    /// The newest tick written.
    newest_tick: Option<Tick>,
    ticks: u64,
    /// Events written: (tick, kind, landmark).
    events: HashSet<(Tick, u8, u8)>,
    /// Restarts written: (process, generation).
    restarts: HashSet<(ProcessRole, u32)>,
    /// Deadline misses counted per driver pid (from status reports): (pid, misses), in room
    /// made before the loop (a driver restart ends the run: one or two entries).
    misses: Vec<(u32, u64)>,
}

impl Written {
    fn new() -> Self {
        Self {
            newest_command: None,
            newest_tick: None,
            ticks: 0,
            events: HashSet::with_capacity(NOTED_CAPACITY),
            restarts: HashSet::with_capacity(NOTED_CAPACITY),
            misses: Vec::with_capacity(NOTED_CAPACITY),
        }
    }

    /// Notes an entry the record already holds.
    fn note(&mut self, entry: &RecordEntry) {
        match entry {
            RecordEntry::Tick(t) => {
                self.newest_command =
                    Some((t.command.header.generation, t.command.header.sequence));
                self.newest_tick = Some(self.newest_tick.map_or(t.tick, |n| n.max(t.tick)));
            }
            RecordEntry::Event(e) => {
                self.events.insert((e.tick, e.kind, e.landmark));
            }
            RecordEntry::Restart(r) => {
                self.restarts.insert((r.process, r.generation));
            }
            _ => {}
        }
    }
}

struct Recording {
    writer: RecordWriter<BufWriter<File>>,
    written: Written,
    /// Composed ticks waiting for their sensors and pose.
    pending: VecDeque<ComposedFrame>,
    sensors: VecDeque<SensorFrame>,
    poses: VecDeque<PoseFrame>,
    newest_sensors: Option<Tick>,
    latest_pose: PoseFrame,
    /// The notices and the driver's deadline misses of one drain, in memory kept from drain to
    /// drain.
    notices: Vec<RunNoticeFrame>,
    misses: Vec<(Tick, u64, u64)>,
    progress: Publisher<RecordProgressFrame>,
    /// The end, once the supervisor has told it: (reached goal, steps, collisions, hash).
    end: Option<RunNoticeFrame>,
    path: std::path::PathBuf,
    /// A real-time composer wake-up later than this is a deadline miss (the composer's own
    /// limit at the run's tick period).
    late_ns: u64,
}

pub(super) fn run(
    node: &IpcNode,
    args: &NodeArgs,
    scenario: &Scenario,
    status: &mut Status,
) -> anyhow::Result<()> {
    let path = args
        .record
        .clone()
        .context("the recorder needs --record FILE")?;
    // A write past the file-size limit then fails with EFBIG, which we report, instead of a
    // signal ending us without a word.
    let _ = ipc::ignore_file_size_signal();
    let inputs = Inputs {
        composed: node.recording_subscriber(topics::COMPOSED)?,
        sensors: node.recording_subscriber(topics::SENSORS)?,
        pose: node.recording_subscriber(topics::POSE)?,
        notices: node.recording_subscriber(topics::NOTICES)?,
        status: node.subscriber(topics::STATUS)?,
    };
    let active = node.subscriber::<frames::ActiveSetFrame>(topics::ACTIVE_SET)?;
    let waiter = node.waiter(&[Topic::Composed, Topic::Notices, Topic::ActiveSet])?;
    let progress = node.publisher::<RecordProgressFrame>(topics::RECORD_PROGRESS)?;
    // The first generation creates the record now, so that an unwritable file fails the run
    // before it starts; a restarted one continues the file.
    let mut written = Written::new();
    let writer = if args.generation == 0 {
        None
    } else {
        let (writer, _) = record::open_append(&path, |entry| written.note(entry))
            .with_context(|| format!("continuing the record {}", path.display()))?;
        Some(writer)
    };
    let mut writer = match writer {
        Some(writer) => writer,
        None => {
            // The header's start time is set when the go comes: create the file now (so an
            // unwritable path fails before the run starts), write it then.
            File::create(&path)
                .with_context(|| format!("creating the record {}", path.display()))?;
            status.publish(NodeState::Ready);
            let Some(go) = super::wait_for_go(&active, &waiter, status)? else {
                return Ok(());
            };
            let mode = match args.mode {
                super::Mode::Lockstep => RecordMode::Lockstep,
                super::Mode::Realtime => RecordMode::Realtime,
            };
            let header = header_for(
                scenario,
                &args.scenario,
                args.method,
                args.seed,
                mode,
                super::start_unix_ns(args, &go),
            );
            let file = File::create(&path)
                .with_context(|| format!("creating the record {}", path.display()))?;
            RecordWriter::new(BufWriter::new(file), &header)
                .and_then(|mut w| w.flush().map(|()| w))
                .with_context(|| format!("writing the record {}", path.display()))?
        }
    };
    if args.generation > 0 {
        writer
            .flush()
            .with_context(|| format!("writing the record {}", path.display()))?;
        status.publish(NodeState::Ready);
    }
    status.publish(NodeState::Running);
    super::connect_before_the_first_tick(
        status,
        &[
            &inputs.composed,
            &inputs.sensors,
            &inputs.pose,
            &inputs.notices,
            &inputs.status,
            &active,
            &progress,
        ],
    );
    let mut recording = Recording {
        writer,
        written,
        // Every buffer of the loop at its full size now: the loop allocates nothing per tick.
        pending: VecDeque::with_capacity(JOIN_WINDOW),
        sensors: VecDeque::with_capacity(JOIN_WINDOW),
        poses: VecDeque::with_capacity(JOIN_WINDOW),
        newest_sensors: None,
        latest_pose: PoseFrame::default(),
        notices: Vec::with_capacity(NOTED_CAPACITY),
        misses: Vec::with_capacity(NOTED_CAPACITY),
        progress,
        end: None,
        path,
        late_ns: super::composer::late_ns(scenario.tick_period),
    };
    let mut end_since: Option<Instant> = None;
    loop {
        let outcome = waiter.wait(POLL)?;
        recording.take(&inputs)?;
        recording.write_ready(false)?;
        status.tick(recording.written.newest_tick.unwrap_or(0));
        status.heartbeat();
        if let WaitOutcome::TerminationRequested = outcome {
            // Stopped before the supervisor told the end (Ctrl-C, or the run failed).
            recording.take(&inputs)?;
            recording.write_ready(true)?;
            return recording.finish(None);
        }
        if let Some(end) = recording.end {
            let since = *end_since.get_or_insert_with(Instant::now);
            let last = end.steps.saturating_sub(1);
            let done = recording.written.newest_tick.is_some_and(|t| t >= last);
            if done || since.elapsed() > END_WAIT {
                recording.write_ready(true)?;
                return recording.finish(Some(end));
            }
        }
    }
}

impl Recording {
    /// Drains every topic into the pending queues; writes notices at once.
    fn take(&mut self, inputs: &Inputs) -> anyhow::Result<()> {
        let mut notices = std::mem::take(&mut self.notices);
        inputs.notices.drain(|n| notices.push(*n));
        let written = notices.iter().try_for_each(|notice| self.notice(notice));
        notices.clear();
        self.notices = notices;
        written?;
        // The newest JOIN_WINDOW frames of each, in queues that never grow past it.
        inputs.sensors.drain(|s| {
            self.newest_sensors = Some(s.header.tick);
            if self.sensors.len() == JOIN_WINDOW {
                self.sensors.pop_front();
            }
            self.sensors.push_back(*s);
        });
        inputs.pose.drain(|p| {
            self.latest_pose = *p;
            if self.poses.len() == JOIN_WINDOW {
                self.poses.pop_front();
            }
            self.poses.push_back(*p);
        });
        let newest = self.written.newest_command;
        inputs.composed.drain(|c| {
            let id = (c.command.header.generation, c.command.header.sequence);
            // What a predecessor wrote comes again through the publisher's history.
            if newest.is_none_or(|n| id > n) && self.pending.iter().all(|p| p.header != c.header) {
                self.pending.push_back(*c);
            }
        });
        let mut misses = std::mem::take(&mut self.misses);
        inputs.status.drain(|s| {
            // The driver's real-time misses (the composer's come with its ticks, exactly).
            if s.role == Role::Driver.code() {
                let misses_of = &mut self.written.misses;
                let index = match misses_of.iter().position(|&(pid, _)| pid == s.pid) {
                    Some(index) => index,
                    None => {
                        misses_of.push((s.pid, 0));
                        misses_of.len() - 1
                    }
                };
                let seen = &mut misses_of[index].1;
                if s.deadline_misses > *seen {
                    misses.push((s.header.tick, s.deadline_misses - *seen, s.max_lateness_ns));
                    *seen = s.deadline_misses;
                }
            }
        });
        let written = misses.iter().try_for_each(|&(tick, count, lateness_ns)| {
            (0..count).try_for_each(|_| {
                self.write(&Entry::DeadlineMiss(DeadlineMissEntry {
                    tick,
                    process: ProcessRole::Driver,
                    lateness_ns,
                    skipped_periods: 0,
                }))
            })
        });
        misses.clear();
        self.misses = misses;
        written
    }

    fn notice(&mut self, n: &RunNoticeFrame) -> anyhow::Result<()> {
        match n.kind() {
            Some(NoticeKind::Event) => {
                if !self
                    .written
                    .events
                    .insert((n.header.tick, n.event, n.landmark.0))
                {
                    return Ok(());
                }
                let mut event = EventEntry {
                    tick: n.header.tick,
                    kind: n.event,
                    landmark: n.landmark,
                    from_state: n.from_state,
                    to_state: n.to_state,
                    path: [frames::LandmarkId::NONE; frames::MAX_PATH],
                    path_len: 0,
                };
                event.set_path(n.path());
                self.write(&Entry::Event(event))
            }
            Some(NoticeKind::Restart) => {
                let Some(process) = process_role(n.role, n.module) else {
                    return Ok(());
                };
                // A composer's restart is written where its ticks change generation, which
                // replay needs; the others when told.
                if process == ProcessRole::Composer
                    || !self.written.restarts.insert((process, n.generation))
                {
                    return Ok(());
                }
                self.write(&Entry::Restart(RestartEntry {
                    tick: n.header.tick,
                    process,
                    generation: n.generation,
                }))
            }
            Some(NoticeKind::End) => {
                self.end = Some(*n);
                Ok(())
            }
            None => Ok(()),
        }
    }

    /// Writes the pending ticks whose sensors and pose have come (or can no longer come: a newer
    /// tick's have, or `all`), then flushes and publishes the progress.
    fn write_ready(&mut self, all: bool) -> anyhow::Result<()> {
        let last = self.end.map(|e| e.steps.saturating_sub(1));
        while let Some(front) = self.pending.front() {
            let tick = front.header.tick;
            let sensors = self.sensors.iter().find(|s| s.header.tick == tick).copied();
            let pose = self.poses.iter().find(|p| p.header.tick == tick).copied();
            let passed = self.newest_sensors.is_some_and(|n| n > tick);
            if !(all || passed || (sensors.is_some() && pose.is_some())) {
                break;
            }
            let composed = self.pending.pop_front().expect("front exists");
            if last.is_some_and(|l| tick > l) {
                // After the run's end as the supervisor counts it: not part of the run.
                continue;
            }
            self.tick(&composed, sensors, pose)?;
        }
        self.writer
            .flush()
            .with_context(|| format!("writing the record {}", self.path.display()))?;
        if let Some(tick) = self.written.newest_tick {
            let mut progress = RecordProgressFrame {
                written: self.written.ticks,
                ..RecordProgressFrame::default()
            };
            progress.header.tick = tick;
            let _ = self.progress.publish(&progress);
        }
        Ok(())
    }

    fn tick(
        &mut self,
        c: &ComposedFrame,
        sensors: Option<SensorFrame>,
        pose: Option<PoseFrame>,
    ) -> anyhow::Result<()> {
        let generation = c.command.header.generation;
        let previous = self.written.newest_command.map(|(g, _)| g);
        if generation > 0
            && previous != Some(generation)
            && self
                .written
                .restarts
                .insert((ProcessRole::Composer, generation))
        {
            self.write(&Entry::Restart(RestartEntry {
                tick: c.header.tick,
                process: ProcessRole::Composer,
                generation,
            }))?;
        }
        let mut frames = [None; MAX_MODULES];
        for (slot, out) in frames.iter_mut().enumerate() {
            *out = c.frame(slot).copied();
        }
        self.write(&Entry::Tick(TickEntry {
            tick: c.header.tick,
            now_ns: c.now(),
            frames,
            active: c.active,
            command: c.command,
            sensors,
            pose,
        }))?;
        if c.lateness_ns > self.late_ns {
            self.write(&Entry::DeadlineMiss(DeadlineMissEntry {
                tick: c.header.tick,
                process: ProcessRole::Composer,
                lateness_ns: c.lateness_ns,
                skipped_periods: c.skipped_periods,
            }))?;
        }
        self.written.newest_command = Some((generation, c.command.header.sequence));
        self.written.newest_tick = Some(
            self.written
                .newest_tick
                .map_or(c.header.tick, |n| n.max(c.header.tick)),
        );
        self.written.ticks += 1;
        Ok(())
    }

    fn write(&mut self, entry: &Entry) -> anyhow::Result<()> {
        self.writer
            .write_entry(entry)
            .with_context(|| format!("writing the record {}", self.path.display()))
    }

    /// Writes the end entry: the supervisor's account, else what the recorder saw.
    fn finish(mut self, end: Option<RunNoticeFrame>) -> anyhow::Result<()> {
        let pose = self.latest_pose;
        let end = match end {
            Some(n) => EndRecord {
                reached_goal: n.role != 0,
                steps: n.steps,
                collisions: n.collisions,
                trajectory_hash: frames::TrajectoryHash::from(n.trajectory_hash).to_string(),
                dropped_entries: 0,
            },
            None => EndRecord {
                reached_goal: false,
                steps: self.written.newest_tick.map_or(0, |t| t + 1),
                collisions: pose.collisions,
                trajectory_hash: frames::TrajectoryHash::from(pose.trajectory_hash).to_string(),
                dropped_entries: 0,
            },
        };
        self.writer
            .write(&RecordEntry::End(end))
            .and_then(|()| self.writer.flush())
            .with_context(|| format!("finishing the record {}", self.path.display()))
    }
}

/// The record's name of the process with role code `role` and module slot `module` in a
/// notice (see [`Role::process_role`]).
fn process_role(role: u8, module: u8) -> Option<ProcessRole> {
    Some(Role::from_code(role)?.process_role(module))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::launch::{Launch, RestartPolicy};

    #[test]
    fn record_foxglove_and_ros2_add_their_observers_after_the_composer_and_only_then() {
        let launch = Launch::builtin();
        let roles = |l: &Launch| l.process.iter().map(|p| p.role).collect::<Vec<_>>();
        assert_eq!(
            roles(&launch.with_observers(false, false, false)),
            roles(&launch)
        );
        let both = launch.with_observers(true, true, true);
        assert_eq!(
            roles(&both)[roles(&launch).len()..],
            [Role::Recorder, Role::Foxglove, Role::Ros2]
        );
        assert!(
            both.process[roles(&launch).len()..]
                .iter()
                .all(|p| p.restart == RestartPolicy::OnFailure && launch.slot(p).is_none())
        );
        // Asked for once, they are not added twice; not asked for, they are left out.
        assert_eq!(both.with_observers(true, true, true), both);
        assert_eq!(
            roles(&both.with_observers(false, false, false)),
            roles(&launch)
        );
    }

    #[test]
    fn notices_name_every_process_the_record_knows() {
        let cases = [
            (Role::Driver.code(), 0xFF, Some(ProcessRole::Driver)),
            (Role::Avoid.code(), 0, Some(ProcessRole::Module(0))),
            (Role::Mapnavi.code(), 2, Some(ProcessRole::Module(2))),
            (Role::Composer.code(), 0xFF, Some(ProcessRole::Composer)),
            (Role::Recorder.code(), 0xFF, Some(ProcessRole::Recorder)),
            (Role::Foxglove.code(), 0xFF, Some(ProcessRole::Foxglove)),
            (Role::Ros2.code(), 0xFF, Some(ProcessRole::Ros2)),
            (
                crate::role::USER_MODULE_ROLE,
                5,
                Some(ProcessRole::Module(5)),
            ),
            (99, 0xFF, None),
        ];
        for (role, module, expected) in cases {
            assert_eq!(process_role(role, module), expected, "role {role}");
        }
    }
}
