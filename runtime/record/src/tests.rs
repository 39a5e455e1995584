//! Tests of run records: a recorded run replays bit for bit, an altered command is found, a cut
//! record reads up to its last whole entry, foreign, newer and corrupt files are refused, the
//! recorder drops rather than blocks, and the MCAP export reads back with the mcap crate.

use super::*;
use composer::{ComposerConfig, TickComposer};
use frames::{
    ActiveSetFrame, DirectionGrid, MAX_MODULES, ModuleId, ModuleMask, PotentialFrame, TickPeriod,
};

/// The paper's period, ns: the built-in scenarios' tick.
const TICK_PERIOD_NS: u64 = TickPeriod::DEFAULT.ns();
use mission::engine::{Engine, RunMethod, RunOptions, RunSummary};
use proptest::prelude::*;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

/// A path in the temp dir unique to this process and `name`.
fn temp_path(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("pfnav-record-test-{}-{name}", std::process::id()))
}

/// The wall clock of tick 0 of the test records: 2026-01-01T00:00:00Z.
const START_UNIX_NS: u64 = 1_767_225_600_000_000_000;

/// The record of one in-process run of `small` (pf, seed 1), and its summary; made once.
fn small_run() -> &'static (Vec<u8>, RunSummary) {
    static RUN: OnceLock<(Vec<u8>, RunSummary)> = OnceLock::new();
    RUN.get_or_init(|| {
        let scenario = map::scenario::load("small").unwrap();
        recorded_run(&scenario, "small", u64::MAX)
    })
}

/// The record of an in-process run of `scenario` (as given by `spec`; pf, seed 1) to its end or
/// for `steps` steps, and its summary.
fn recorded_run(
    scenario: &map::scenario::Scenario,
    spec: &str,
    steps: u64,
) -> (Vec<u8>, RunSummary) {
    let options = RunOptions {
        method: RunMethod::Pf,
        seed: 1,
        keep_trajectory: false,
    };
    let path = temp_path(&format!("{spec}.pfrec"));
    let mut recording = EngineRecording::create(
        &path,
        scenario,
        spec,
        options.method,
        options.seed,
        START_UNIX_NS,
    )
    .unwrap();
    let mut engine = Engine::new(scenario, options).unwrap();
    for _ in 0..steps {
        if engine.is_done() {
            break;
        }
        recording.step(&mut engine).unwrap();
    }
    let (summary, _) = engine.finish();
    let stats = recording.finish(&summary).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    assert_eq!(stats.bytes, bytes.len() as u64);
    assert_eq!(stats.dropped, 0);
    (bytes, summary)
}

/// A record of a run with parameters replays with 0 mismatches: the header keeps the composer
/// configuration the scenario's `[composer]` section made (and the scenario's text, with its
/// `[modules.*]` sections); replayed with the default composer instead, it would not match.
#[test]
fn a_record_of_a_run_with_parameters_replays_with_them() {
    let dir = temp_path("params");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("tuned.toml");
    let extra = "[modules.avoid]\nreaction_cm = 40\n[composer]\nk_v = 0.6\nlambda = 12\n";
    let source = format!(
        "{}\n{extra}",
        map::scenario::find_builtin("small").unwrap().source
    );
    std::fs::write(&file, &source).unwrap();
    let spec = file.to_str().unwrap();
    let scenario = map::scenario::load(spec).unwrap();
    let options = RunOptions {
        method: RunMethod::Pf,
        seed: 1,
        keep_trajectory: false,
    };
    let path = dir.join("tuned.pfrec");
    let mut recording =
        EngineRecording::create(&path, &scenario, spec, options.method, 1, START_UNIX_NS).unwrap();
    let mut engine = Engine::new(&scenario, options).unwrap();
    while !engine.is_done() {
        recording.step(&mut engine).unwrap();
    }
    let (summary, _) = engine.finish();
    assert!(summary.reached_goal);
    assert_ne!(summary.trajectory_hash, small_run().1.trajectory_hash);
    recording.finish(&summary).unwrap();
    let mut record = Record::read(&path).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();

    let header = &record.header;
    assert_eq!(header.composer.k_v, 0.6);
    assert_eq!(header.composer.defuzz, DefuzzRecord::Badd { lambda: 12.0 });
    assert!(
        header.source.toml.ends_with(extra),
        "{}",
        header.source.toml
    );
    let report = replay(&record).unwrap();
    assert!(report.ticks > 100, "{report:?}");
    assert_eq!(report.mismatches, 0, "{report:?}");

    record.header.composer = ComposerRecord::from(
        &RunMethod::Pf.composer_config(&map::scenario::load("small").unwrap()),
    );
    assert!(replay(&record).unwrap().mismatches > 0);
}

fn small_record() -> Record {
    Record::from_bytes(&small_run().0).unwrap()
}

/// A short record with an entry of every kind the run has: the first ten ticks, the first
/// event and the end entry (for tests that read a record thousands of times).
fn short_record() -> &'static [u8] {
    static SHORT: OnceLock<Vec<u8>> = OnceLock::new();
    SHORT.get_or_init(|| {
        let mut record = small_record();
        let event = record
            .entries
            .iter()
            .find(|e| matches!(e, RecordEntry::Event(_)))
            .cloned()
            .unwrap();
        let end = record.entries.pop().unwrap();
        record.entries.truncate(10);
        record.entries.extend([event, end]);
        encode(&record)
    })
}

/// Rewrites `record` (header and entries, the end entry included) as bytes.
fn encode(record: &Record) -> Vec<u8> {
    let mut writer = RecordWriter::new(Vec::new(), &record.header).unwrap();
    for entry in &record.entries {
        writer.write(entry).unwrap();
    }
    writer.flush().unwrap();
    writer.into_inner()
}

/// A writer whose bytes the test can read while the recorder owns it.
#[derive(Clone, Default)]
struct SharedBuffer(Arc<Mutex<Vec<u8>>>);

impl Write for SharedBuffer {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.lock().unwrap().extend_from_slice(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// Where each frame ends (one past its zero byte), header frame first.
fn frame_ends(bytes: &[u8]) -> Vec<usize> {
    bytes
        .iter()
        .enumerate()
        .skip(MAGIC.len() + 2)
        .filter(|(_, b)| **b == 0)
        .map(|(i, _)| i + 1)
        .collect()
}

#[test]
fn a_recorded_small_run_replays_with_no_mismatch() {
    let (_, summary) = small_run();
    let record = small_record();
    assert!(record.ending.is_complete());
    assert_eq!(record.header.scenario_name, "small");
    assert_eq!(record.header.mode, RecordMode::InProcess);
    assert_eq!(record.ticks().count() as u64, summary.steps);
    let report = replay(&record).unwrap();
    assert_eq!(report.ticks, summary.steps);
    assert_eq!(report.mismatches, 0, "{:?}", report.first_mismatch);
    assert_eq!(report.first_mismatch, None);
    assert_eq!(report.skipped_ticks, 0);
    let Some(RecordEntry::End(end)) = record.entries.last() else {
        panic!("no end entry");
    };
    assert_eq!(end.reached_goal, summary.reached_goal);
    assert_eq!(end.trajectory_hash, summary.trajectory_hash);
}

#[test]
fn every_recorded_tick_holds_three_fresh_frames_the_sensors_and_the_pose() {
    let record = small_record();
    for (k, tick) in record.ticks().enumerate() {
        assert_eq!(tick.tick, k as u64);
        let modules: Vec<u8> = tick.frames.iter().map(|f| f.module).collect();
        assert_eq!(modules, [0, 1, 2]);
        assert!(
            tick.frames
                .iter()
                .all(|f| f.age_ticks == 0 && f.pf.len() == 8)
        );
        assert_eq!(tick.active.epoch, tick.command.active_epoch);
        assert_eq!(tick.sensors.as_ref().unwrap().header.tick, tick.tick);
        assert_eq!(tick.pose.unwrap().header.tick, tick.tick);
    }
}

#[test]
fn the_recorded_events_are_the_runs_events_with_their_state_changes() {
    let (_, summary) = small_run();
    let record = small_record();
    let events: Vec<_> = record
        .entries
        .iter()
        .filter_map(|e| match e {
            RecordEntry::Event(e) => Some(inspect::InspectedEvent::from(e)),
            _ => None,
        })
        .collect();
    assert_eq!(events.len(), summary.events.len());
    for (recorded, run) in events.iter().zip(&summary.events) {
        assert_eq!(recorded.tick, run.tick);
        assert_eq!(recorded.event, run.event);
        assert_eq!(recorded.to, run.state);
    }
    assert_eq!(events.last().map(|e| e.event.as_str()), Some("GOAL"));
}

#[test]
fn an_altered_command_is_reported_as_the_first_mismatch_with_its_tick() {
    let mut record = small_record();
    let altered_tick = 40;
    for entry in &mut record.entries {
        if let RecordEntry::Tick(tick) = entry
            && tick.tick >= altered_tick
            && tick.tick < altered_tick + 3
        {
            tick.command.v_cm_s = f64::from_bits(tick.command.v_cm_s.to_bits() ^ 1);
        }
    }
    let reread = Record::from_bytes(&encode(&record)).unwrap();
    let report = replay(&reread).unwrap();
    assert_eq!(report.mismatches, 3);
    let first = report.first_mismatch.unwrap();
    assert_eq!(first.tick, altered_tick);
    assert_eq!(first.fields, ["v_cm_s"]);
    assert_ne!(
        first.recorded.v_cm_s.to_bits(),
        first.replayed.v_cm_s.to_bits()
    );
}

#[test]
fn an_altered_frame_changes_the_replayed_command() {
    let mut record = small_record();
    for entry in &mut record.entries {
        if let RecordEntry::Tick(tick) = entry
            && tick.tick == 60
        {
            let avoid = &mut tick.frames[0];
            avoid.tf.iter_mut().for_each(|g| *g = 0.0);
        }
    }
    let report = replay(&record).unwrap();
    assert_eq!(report.first_mismatch.map(|m| m.tick), Some(60));
}

#[test]
fn a_record_cut_at_every_byte_of_its_last_entries_reads_up_to_the_last_whole_one() {
    let bytes = short_record();
    let ends = frame_ends(bytes);
    assert_eq!(*ends.last().unwrap(), bytes.len());
    assert_eq!(ends.len(), 12 + 1, "one frame per entry plus the header");
    // The last five entries: the end entry, an event and three ticks.
    let from = ends[ends.len() - 6];
    for cut in from..bytes.len() {
        let record = Record::from_bytes(&bytes[..cut]).unwrap();
        let entries_whole = ends.iter().filter(|&&end| end <= cut).count() - 1;
        let last_end = ends[entries_whole];
        assert_eq!(record.entries.len(), entries_whole, "cut at {cut}");
        assert_eq!(
            record.ending,
            Ending::Cut {
                whole_entries: entries_whole,
                valid_bytes: last_end as u64,
                trailing_bytes: (cut - last_end) as u64,
            }
        );
        assert!(record.ending.to_string().starts_with("cut short"));
        assert_eq!(replay(&record).unwrap().mismatches, 0);
    }
    assert!(Record::from_bytes(bytes).unwrap().ending.is_complete());
}

#[test]
fn a_cut_record_says_how_much_it_read() {
    let bytes = &small_run().0;
    let ends = frame_ends(bytes);
    let record = Record::from_bytes(&bytes[..ends[3] + 5]).unwrap();
    assert_eq!(
        record.ending.to_string(),
        format!(
            "cut short: read up to the last whole entry (3 entries, {} bytes); ignored 5 bytes \
             of a cut entry",
            ends[3]
        )
    );
}

#[test]
fn a_record_cut_inside_its_header_is_refused_as_cut() {
    let bytes = &small_run().0;
    let header_end = frame_ends(bytes)[0];
    for cut in [0, 3, 8, 10, header_end - 1] {
        let error = Record::from_bytes(&bytes[..cut]).unwrap_err();
        assert!(
            matches!(error, RecordError::CutHeader { bytes } if bytes == cut as u64),
            "cut at {cut}: {error}"
        );
    }
}

#[test]
fn foreign_newer_and_impossible_files_are_refused_with_clear_messages() {
    let bytes = &small_run().0;
    let with_version = |version: u16| {
        let mut b = bytes.clone();
        b[8..10].copy_from_slice(&version.to_le_bytes());
        b
    };
    let cases: [(&str, Vec<u8>, &str); 5] = [
        (
            "a png",
            b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR".to_vec(),
            "not a pfnav record (it does not start with the magic bytes \"PFNAVREC\")",
        ),
        (
            "a newer version",
            with_version(FORMAT_VERSION + 1),
            "record format version 8 is newer than this pfnav reads (up to 7): read it with a \
             newer pfnav",
        ),
        (
            "older",
            with_version(FORMAT_VERSION - 1),
            "record format version 6 is older than this pfnav reads (7): record the run again, \
             or read it with the pfnav that wrote it",
        ),
        (
            "version zero",
            with_version(0),
            "record format version 0 does not exist: the file is corrupt",
        ),
        (
            "text",
            b"tick,x_cm,y_cm\n0,1,2\n".to_vec(),
            "not a pfnav record (it does not start with the magic bytes \"PFNAVREC\")",
        ),
    ];
    for (what, file, message) in cases {
        let error = Record::from_bytes(&file).unwrap_err();
        assert_eq!(error.to_string(), message, "{what}");
    }
}

#[test]
fn a_flipped_byte_inside_an_entry_is_refused_as_corrupt_with_its_place() {
    let bytes = &small_run().0;
    let ends = frame_ends(bytes);
    let mut corrupt = bytes.clone();
    // A byte in the middle of entry 10 (frame 11).
    let at = (ends[10] + ends[11]) / 2;
    corrupt[at] = corrupt[at].wrapping_add(1).max(1);
    let error = Record::from_bytes(&corrupt).unwrap_err();
    match &error {
        RecordError::Corrupt { index, offset, .. } => {
            assert_eq!((*index, *offset), (10, ends[10] as u64));
        }
        other => panic!("expected a corrupt entry, got {other}"),
    }
    assert!(
        error
            .to_string()
            .starts_with("corrupt record: entry 10 at byte")
    );
}

#[test]
fn a_changed_frame_terminator_is_refused_rather_than_merging_two_entries() {
    // Found by the changed-byte property: COBS decodes a terminator turned into 1 as a zero
    // inside a longer frame, and the seal decoded from its front passed its checksum.
    let bytes = short_record();
    let ends = frame_ends(bytes);
    for (index, &end) in ends[1..ends.len() - 1].iter().enumerate() {
        let mut changed = bytes.to_vec();
        changed[end - 1] = 1;
        let error = Record::from_bytes(&changed).unwrap_err();
        assert!(
            matches!(error, RecordError::Corrupt { index: i, reason: CorruptReason::Framing, .. } if i == index),
            "terminator of entry {index}: {error}"
        );
    }
}

#[test]
fn data_after_the_end_entry_is_refused() {
    let mut bytes = small_run().0.clone();
    let tail = encode_frame(&RecordEntry::Dropped(DropRecord { total_dropped: 1 })).unwrap();
    bytes.extend_from_slice(&tail);
    let error = Record::from_bytes(&bytes).unwrap_err();
    assert!(
        matches!(
            error,
            RecordError::Corrupt {
                reason: CorruptReason::AfterEnd,
                ..
            }
        ),
        "{error}"
    );
}

#[test]
fn the_preamble_is_the_magic_and_the_little_endian_version() {
    let bytes = &small_run().0;
    assert_eq!(&bytes[..10], b"PFNAVREC\x07\x00");
}

#[test]
fn inspect_summarises_the_run() {
    let (_, summary) = small_run();
    let s = inspect(&small_record());
    assert_eq!(s.scenario, "small");
    assert_eq!(s.method, "pf");
    assert_eq!(s.mode, "in-process");
    assert_eq!(s.ticks, summary.steps);
    assert_eq!(s.tick_range, Some((0, summary.steps - 1)));
    assert!((s.duration_s - summary.steps as f64 * 0.05).abs() < 1e-9);
    assert_eq!(s.restarts, 0);
    assert_eq!(s.deadline_misses, 0);
    // Every event but GOAL's own switches the set (the last is seen only once more ticks run).
    assert!(s.switches >= 1 && s.switches < summary.events.len() as u64);
    assert_eq!(s.events.len(), summary.events.len());
    assert_eq!(s.reached_goal, Some(summary.reached_goal));
    assert!(s.complete);
    assert_eq!(s.ending, "complete");
}

/// The export of `record` as bytes.
fn exported(record: &Record) -> Vec<u8> {
    export_mcap(record, std::io::Cursor::new(Vec::new()))
        .unwrap()
        .1
        .into_inner()
}

/// The decoded messages of `topic` in an export, with their log times.
fn messages_of<T: foxglove::Decode>(bytes: &[u8], topic: &str) -> Vec<(u64, T)> {
    mcap::MessageStream::new(bytes)
        .unwrap()
        .map(Result::unwrap)
        .filter(|m| m.channel.topic == topic)
        .map(|m| (m.log_time, T::decode(&m.data[..]).unwrap()))
        .collect()
}

/// Messages per topic in an export.
fn counts_of(bytes: &[u8]) -> BTreeMap<String, u64> {
    let mut per_topic = BTreeMap::new();
    for message in mcap::MessageStream::new(bytes).unwrap() {
        *per_topic
            .entry(message.unwrap().channel.topic.clone())
            .or_default() += 1;
    }
    per_topic
}

#[test]
fn the_mcap_export_has_foxglove_schemas_and_one_scene_entity_per_wall_obstacle_and_landmark() {
    let scenario = map::scenario::load("corridor").unwrap();
    let record = small_record();
    let ticks = record.ticks().count() as u64;
    let events = record
        .entries
        .iter()
        .filter(|e| matches!(e, RecordEntry::Event(_)))
        .count() as u64;
    let bytes = exported(&record);

    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let schema_of = |topic: &str| {
        let channel = summary.channels.values().find(|c| c.topic == topic);
        let channel = channel.unwrap_or_else(|| panic!("no channel {topic}"));
        (
            channel.schema.as_ref().unwrap().name.clone(),
            channel.message_encoding.clone(),
        )
    };
    for (topic, schema) in [
        ("/scene", "foxglove.SceneUpdate"),
        ("/tf", "foxglove.FrameTransform"),
        ("/pose", "foxglove.PoseInFrame"),
        ("/scan", "foxglove.LaserScan"),
        ("/log", "foxglove.Log"),
        ("/command/arrow", "foxglove.SceneUpdate"),
        ("/modules/avoid", "potentials.Potentials"),
        ("/modules/compass", "potentials.Potentials"),
        ("/modules/mapnavi", "potentials.Potentials"),
        ("/composer", "composed.Composed"),
        ("/command", "command.Command"),
    ] {
        assert_eq!(schema_of(topic), (schema.to_owned(), "protobuf".to_owned()));
    }
    // A channel is in the file once it has a message: this run has no restart and no miss.
    let mut topics: Vec<String> = summary.channels.values().map(|c| c.topic.clone()).collect();
    topics.sort_unstable();
    let mut expected = topics_for(&record);
    expected.retain(|t| t != "/restarts" && t != "/deadline_misses");
    expected.sort_unstable();
    assert_eq!(topics, expected);

    // The scene: one entity per wall, obstacle and landmark, the path and the robot.
    let scene: Vec<(u64, foxglove::messages::SceneUpdate)> = messages_of(&bytes, "/scene");
    let (time, first) = &scene[0];
    assert_eq!(*time, START_UNIX_NS);
    let count = |update: &foxglove::messages::SceneUpdate, prefix: &str| {
        update
            .entities
            .iter()
            .filter(|e| e.id.starts_with(prefix))
            .count()
    };
    let small = map::scenario::load("small").unwrap();
    assert_eq!(count(first, "wall/"), small.layout.world.walls.len());
    assert_eq!(count(first, "obstacle/"), 0);
    assert_eq!(count(first, "landmark/"), 3);
    assert_eq!(count(first, "path"), 1);
    assert_eq!(count(first, "robot"), 1);
    let landmark = first
        .entities
        .iter()
        .find(|e| e.id == "landmark/2")
        .unwrap();
    assert_eq!(landmark.texts[0].text, "2");
    assert_eq!(landmark.cylinders.len(), 2, "observable and near radii");
    // A scenario with obstacles: its obstacle edges are obstacles, not walls.
    let corridor = view::scene_update(&scene_of(&scenario), view::stamp(0));
    let obstacles = scenario.layout.obstacles.len();
    assert!(obstacles > 0);
    assert_eq!(count(&corridor, "obstacle/"), obstacles);
    assert_eq!(
        count(&corridor, "wall/"),
        scenario.layout.world.walls.len() - 4 * obstacles
    );
    assert_eq!(
        count(&corridor, "landmark/"),
        scenario.layout.world.landmarks.len()
    );

    // One message per tick on the tick channels, on the run's real time line.
    let per_topic = counts_of(&bytes);
    for topic in [
        "/tf",
        "/pose",
        "/scan",
        "/composer",
        "/command",
        "/command/arrow",
        "/active_set",
        "/sensors",
        "/ground_truth",
        "/modules/avoid",
        "/modules/compass",
        "/modules/mapnavi",
    ] {
        assert_eq!(per_topic[topic], ticks, "{topic}");
    }
    let times: Vec<u64> = messages_of::<foxglove::messages::PoseInFrame>(&bytes, "/pose")
        .into_iter()
        .map(|(t, _)| t)
        .collect();
    assert_eq!(times[0], START_UNIX_NS);
    assert_eq!(times[1] - times[0], TICK_PERIOD_NS);
    assert_eq!(per_topic["/mission/events"], events);
    let logs: Vec<(u64, foxglove::messages::Log)> = messages_of(&bytes, "/log");
    // Each event, and the end of the run.
    assert_eq!(logs.len() as u64, events + 1);
    assert!(logs.iter().any(|(_, l)| l.message.contains("GOAL")));

    // F* comes from composing again: it has the grid's directions and wants somewhere.
    let mut f_stars = Vec::new();
    recompose(&record, |_, composer, _| {
        f_stars.push(composer.composition().composed().to_vec());
    })
    .unwrap();
    assert_eq!(f_stars.len() as u64, ticks);
    assert!(f_stars.iter().all(|f| f.len() == 8));
    assert!(f_stars.iter().any(|f| f.iter().any(|&v| v > 0.0)));

    // Compressed chunks, the scenario as metadata and attachments.
    assert!(!summary.chunk_indexes.is_empty());
    assert!(
        summary
            .chunk_indexes
            .iter()
            .all(|c| c.compression == "zstd")
    );
    let attachments: Vec<String> = summary
        .attachment_indexes
        .iter()
        .map(|a| a.name.clone())
        .collect();
    assert_eq!(attachments, ["scenario.toml", "drawing.txt"]);
    let toml = mcap::read::attachment(&bytes, &summary.attachment_indexes[0]).unwrap();
    assert!(String::from_utf8_lossy(&toml.data).contains("name = \"small\""));
    let metadata = mcap::read::metadata(&bytes, &summary.metadata_indexes[0]).unwrap();
    assert_eq!(metadata.name, "scenario");
    assert_eq!(metadata.metadata["scenario"], "small");
}

#[test]
fn the_exported_pose_and_transform_are_in_metres_with_yaw_from_east() {
    let record = small_record();
    let bytes = exported(&record);
    let first_pose = record.ticks().next().unwrap().pose.unwrap();
    let poses: Vec<(u64, foxglove::messages::PoseInFrame)> = messages_of(&bytes, "/pose");
    let pose = poses[0].1.pose.unwrap();
    let position = pose.position.unwrap();
    assert_eq!(position.x, first_pose.x_cm / 100.0);
    assert_eq!(position.y, first_pose.y_cm / 100.0);
    let q = pose.orientation.unwrap();
    let yaw = 2.0 * q.z.atan2(q.w);
    let expected = std::f64::consts::FRAC_PI_2 - first_pose.heading_rad;
    assert!(frames::angle_difference(yaw, expected).abs() < 1e-9);
    let tf: Vec<(u64, foxglove::messages::FrameTransform)> = messages_of(&bytes, "/tf");
    assert_eq!(tf[0].1.parent_frame_id, "world");
    assert_eq!(tf[0].1.child_frame_id, "robot");
    assert_eq!(tf[0].1.translation, pose.position);
}

#[test]
fn the_scan_turns_clockwise_directions_into_counter_clockwise_angles_in_metres() {
    use std::f64::consts::{FRAC_PI_2, PI};
    // (directions, the ray, the angle Foxglove must draw it at, counter-clockwise)
    let cases = [
        (8, 4, 0.0),             // the front
        (8, 6, -FRAC_PI_2),      // θ = +90°: the right (clockwise)
        (8, 2, FRAC_PI_2),       // θ = -90°: the left
        (8, 0, PI),              // behind
        (8, 5, -PI / 4.0),       // front right
        (16, 8, 0.0),            // the front of 16
        (16, 12, -FRAC_PI_2),    // the right of 16
        (16, 3, 5.0 * PI / 8.0), // θ = -112.5°: left and behind
    ];
    for (n, ray, angle) in cases {
        let grid = DirectionGrid::new(n).unwrap();
        let mut sensors = frames::SensorFrame::empty(grid, 80.0);
        sensors.ranges_mut()[ray] = 12.5;
        let scan = view::scan_of(&sensors, view::stamp(0));
        assert_eq!(scan.frame_id, "robot");
        assert_eq!(scan.ranges.len(), n);
        let j = scan.ranges.iter().position(|&r| r == 0.125).unwrap();
        assert_eq!(scan.ranges.iter().filter(|&&r| r == 0.8).count(), n - 1);
        let drawn = view::scan_angle(&scan, j);
        assert!(
            frames::angle_difference(drawn, angle).abs() < 1e-12,
            "{n} directions, ray {ray}: drawn at {drawn}, expected {angle}"
        );
        // It is the grid's own angle, negated.
        assert!(frames::angle_difference(drawn, -grid.angle(ray)).abs() < 1e-12);
    }
}

#[test]
fn the_record_header_holds_the_scene_the_start_time_and_the_scenario_text() {
    let record = small_record();
    let h = &record.header;
    assert_eq!(h.start_unix_ns, START_UNIX_NS);
    assert_eq!(h.scene.landmarks.len(), 3);
    assert_eq!(h.scene.path, [1, 2, 3]);
    assert!(h.source.toml.contains("drawing = '''"));
    assert!(h.source.drawing.starts_with("1>---2"));
}

/// A frame that wants straight ahead.
fn ahead(module: ModuleId, tick: u64, generation: u32, grid: DirectionGrid) -> PotentialFrame {
    let mut frame = PotentialFrame::empty(module, grid);
    frame.header.tick = tick;
    frame.header.generation = generation;
    frame.header.stamp_ns = tick * TICK_PERIOD_NS;
    frame.pf_mut()[grid.front()] = 1.0;
    frame.pf_mut()[grid.front() + 1] = 0.4;
    frame.tf_mut().fill(60.0);
    frame
}

#[test]
fn a_composer_loop_recorded_with_push_composed_replays_through_restarts_and_drops() {
    let grid = DirectionGrid::paper();
    let header = RecordHeader::example();
    let new_composer =
        || TickComposer::new(ComposerConfig::DEFAULT, grid, composer::DEFAULT_POLICIES);
    let mut composer = new_composer();
    let buffer = SharedBuffer::default();
    let recorder = Recorder::spawn(buffer.clone(), &header, 64).unwrap();
    let set = ActiveSetFrame {
        modules: ModuleMask::of(&[ModuleId::AVOID, ModuleId::COMPASS]),
        gains: [1.0; MAX_MODULES],
        epoch: 1,
        ..ActiveSetFrame::default()
    };
    let mut generation = 0;
    for tick in 0..40u64 {
        if tick == 20 {
            // The composer process restarts: a fresh composer, a new generation.
            composer = new_composer();
            generation += 1;
            recorder.push_entry(&Entry::Restart(RestartEntry {
                tick,
                process: ProcessRole::Composer,
                generation,
            }));
        }
        composer.offer_active_set(&set);
        // Compass answers only every fourth tick: its frame is too old every fourth tick.
        composer.offer(&ahead(ModuleId::AVOID, tick, 0, grid));
        if tick % 4 == 0 {
            composer.offer(&ahead(ModuleId::COMPASS, tick, 0, grid));
        }
        let now_ns = Some(tick * TICK_PERIOD_NS + 3_000_000);
        let mut command = composer.compose(tick, now_ns);
        command.header.generation = generation;
        command.header.stamp_ns = tick * TICK_PERIOD_NS + 4_000_000;
        // Ticks 10 and 11 never reach the queue (as when the writer falls behind).
        if tick != 10 && tick != 11 {
            assert!(recorder.push_composed(tick, now_ns, &composer, &command));
        }
    }
    assert_eq!(recorder.dropped(), 0);
    let stats = recorder.finish(EndRecord::default()).unwrap();
    assert_eq!(stats.entries, 38 + 1 + 1);
    let record = Record::from_bytes(&buffer.0.lock().unwrap()).unwrap();
    assert_eq!(stats.bytes, buffer.0.lock().unwrap().len() as u64);
    let report = replay(&record).unwrap();
    assert_eq!(report.ticks, 38);
    assert_eq!(report.mismatches, 0, "{:?}", report.first_mismatch);
    assert_eq!(report.skipped_ticks, 2);
    assert_eq!(report.composer_restarts, 1);
    let stale_ticks = record.ticks().filter(|t| t.command.stale != 0).count();
    assert!(stale_ticks > 0, "compass goes stale between its frames");
    let summary = inspect(&record);
    assert_eq!(summary.restarts, 1);
    assert_eq!(
        summary.restarts_by_process,
        BTreeMap::from([("composer".to_owned(), 1)])
    );
    assert_eq!(summary.stale_ticks, stale_ticks as u64);
    let per_topic = counts_of(&exported(&record));
    assert_eq!(per_topic["/restarts"], 1);
    assert_eq!(per_topic["/modules/avoid"], 38);
    assert_eq!(per_topic["/modules/compass"], 38);
    assert!(!per_topic.contains_key("/modules/mapnavi"));
    assert!(
        !per_topic.contains_key("/sensors"),
        "the composer has no sensors to record"
    );
}

#[test]
fn a_queued_entry_is_a_fixed_size_that_the_default_queue_holds_in_under_5_mib() {
    let entry = std::mem::size_of::<Entry>();
    // A frame per module slot (1.1 KiB each) and the sensors.
    assert!(entry < 40 * 1024, "{entry} bytes");
    assert!(entry * Recorder::DEFAULT_CAPACITY < 5 << 20);
}

/// A writer that holds every write while it is closed: a writer thread stuck on a slow disk.
#[derive(Clone)]
struct Gate {
    open: Arc<AtomicBool>,
    bytes: Arc<Mutex<Vec<u8>>>,
}

impl Write for Gate {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        while !self.open.load(Ordering::SeqCst) {
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        self.bytes.lock().unwrap().extend_from_slice(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn a_full_queue_drops_and_counts_without_blocking_and_the_record_says_so() {
    let gate = Gate {
        open: Arc::new(AtomicBool::new(true)),
        bytes: Arc::new(Mutex::new(Vec::new())),
    };
    let recorder = Recorder::spawn(gate.clone(), &RecordHeader::example(), 4).unwrap();
    // The header is written; from now on the disk is stuck.
    gate.open.store(false, Ordering::SeqCst);
    let grid = DirectionGrid::paper();
    let mut composer = TickComposer::new(ComposerConfig::DEFAULT, grid, composer::DEFAULT_POLICIES);
    let mut accepted = 0;
    for tick in 0..50 {
        composer.offer(&ahead(ModuleId::AVOID, tick, 0, grid));
        let command = composer.compose(tick, None);
        accepted += u64::from(recorder.push_composed(tick, None, &composer, &command));
    }
    // The writer holds at most one entry outside the queue while it is stuck.
    assert!(accepted <= 5, "{accepted} accepted");
    assert_eq!(recorder.dropped(), 50 - accepted);
    gate.open.store(true, Ordering::SeqCst);
    let stats = recorder.finish(EndRecord::default()).unwrap();
    assert_eq!(stats.dropped, 50 - accepted);
    let bytes = gate.bytes.lock().unwrap().clone();
    let record = Record::from_bytes(&bytes).unwrap();
    assert!(record.ending.is_complete());
    assert_eq!(record.ticks().count() as u64, accepted);
    assert!(
        record
            .entries
            .iter()
            .any(|e| matches!(e, RecordEntry::Dropped(_)))
    );
    let Some(RecordEntry::End(end)) = record.entries.last() else {
        panic!("no end entry");
    };
    assert_eq!(end.dropped_entries, 50 - accepted);
    assert_eq!(inspect(&record).dropped_entries, 50 - accepted);
}

#[test]
fn a_recorder_dropped_without_finish_leaves_a_record_that_reads_as_cut() {
    let path = temp_path("unfinished.pfrec");
    {
        let recorder = Recorder::create(&path, &RecordHeader::example(), 8).unwrap();
        let grid = DirectionGrid::paper();
        let mut composer =
            TickComposer::new(ComposerConfig::DEFAULT, grid, composer::DEFAULT_POLICIES);
        for tick in 0..3 {
            let command = composer.compose(tick, None);
            recorder.push_waiting(&Entry::Tick(TickEntry::from_composer(
                tick, None, &composer, &command,
            )));
        }
    }
    let bytes = std::fs::read(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    let record = Record::from_bytes(&bytes).unwrap();
    assert_eq!(record.ticks().count(), 3);
    assert_eq!(
        record.ending,
        Ending::Cut {
            whole_entries: 3,
            valid_bytes: bytes.len() as u64,
            trailing_bytes: 0,
        }
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn random_bytes_are_refused(bytes in proptest::collection::vec(any::<u8>(), 0..4096)) {
        prop_assume!(!bytes.starts_with(&MAGIC[..bytes.len().min(8)]));
        prop_assert!(matches!(Record::from_bytes(&bytes), Err(RecordError::Foreign)));
    }

    #[test]
    fn random_bytes_after_a_valid_preamble_never_panic(
        tail in proptest::collection::vec(any::<u8>(), 0..4096),
    ) {
        // The current preamble, so that the reader gets past it and reads the tail as a header
        // frame (and, when that decodes, entries).
        let mut bytes = format::preamble().to_vec();
        bytes.extend_from_slice(&tail);
        // Any answer but a panic; a random header is almost always refused, but never for its
        // preamble.
        let answer = Record::from_bytes(&bytes);
        prop_assert!(
            !matches!(
                answer,
                Err(RecordError::Foreign
                    | RecordError::VersionZero
                    | RecordError::NewerVersion { .. }
                    | RecordError::OlderVersion { .. })
            ),
            "refused for its preamble: {:?}",
            answer.err()
        );
    }

    #[test]
    fn random_entries_after_a_valid_header_never_panic(
        tail in proptest::collection::vec(any::<u8>(), 0..4096),
    ) {
        let mut bytes = short_record()[..frame_ends(short_record())[2]].to_vec();
        bytes.extend_from_slice(&tail);
        if let Ok(record) = Record::from_bytes(&bytes) {
            let _ = replay(&record);
            let _ = inspect(&record);
        }
    }

    #[test]
    fn a_changed_byte_never_reads_as_a_whole_record(at in 0usize..1_000_000, value in 1u8..) {
        let bytes = short_record();
        let at = at % bytes.len();
        let mut changed = bytes.to_vec();
        changed[at] = changed[at].wrapping_add(value);
        match Record::from_bytes(&changed) {
            Err(_) => {}
            // Changing the last zero merely cuts the end entry off.
            Ok(record) => {
                prop_assert_eq!(at, bytes.len() - 1);
                prop_assert!(!record.ending.is_complete());
            }
        }
    }

    #[test]
    fn a_record_cut_anywhere_past_its_header_reads_without_error(cut in 0usize..1_000_000) {
        let bytes = short_record();
        let header_end = frame_ends(bytes)[0];
        let cut = header_end + cut % (bytes.len() - header_end);
        let record = Record::from_bytes(&bytes[..cut]).unwrap();
        prop_assert!(!record.ending.is_complete());
        prop_assert!(record.ending.to_string().starts_with("cut short"));
    }

    #[test]
    fn a_frame_record_converts_back_to_the_same_frame(
        pf in proptest::collection::vec(-1.0f64..=1.0, 8),
        tf in proptest::collection::vec(0.0f64..100.0, 8),
        tick in 0u64..1000,
        age in 0u64..5,
        generation in 0u32..4,
        event in 0u8..6,
    ) {
        let grid = DirectionGrid::paper();
        let mut frame = PotentialFrame::empty(ModuleId::MAPNAVI, grid);
        frame.header.tick = tick;
        frame.header.generation = generation;
        frame.event = event;
        frame.pf_mut().copy_from_slice(&pf);
        frame.tf_mut().copy_from_slice(&tf);
        let record = FrameRecord::from_frame(&frame, tick + age);
        prop_assert_eq!(record.age_ticks, age);
        prop_assert_eq!(record.to_frame(), frame);
    }
}

#[test]
fn a_recorder_can_be_shared_by_the_threads_of_a_process() {
    fn shared<T: Send + Sync>() {}
    shared::<Recorder>();
    shared::<Recorder<SharedBuffer>>();
}

#[test]
fn inspect_calls_a_record_with_missing_ticks_incomplete_and_names_the_gaps() {
    let mut record = small_record();
    record.entries.retain(
        |e| !matches!(e, RecordEntry::Tick(t) if (5..=7).contains(&t.tick) || t.tick == 20),
    );
    let s = inspect(&record);
    assert_eq!(s.gaps, [(5, 7), (20, 20)]);
    assert_eq!(s.missing_ticks, 4);
    assert!(!s.complete);
    assert_eq!(
        s.ending,
        "closed by its run, but ticks are missing; 4 ticks missing: 5..=7, 20"
    );
    // A tick composed again by a restarted composer is no gap.
    let mut record = small_record();
    let again = record.entries[3].clone();
    record.entries.insert(4, again);
    let s = inspect(&record);
    assert!(s.gaps.is_empty());
    assert!(s.complete);
}

/// A tick entry with `modules` frames on an `n`-direction grid (values that differ per tick),
/// with sensors or without.
fn synthetic_tick(tick: frames::Tick, modules: usize, n: usize, sensors: bool) -> TickEntry {
    let grid = frames::DirectionGrid::new(n).unwrap();
    let mut frames = [None; frames::MAX_MODULES];
    for (slot, frame) in frames.iter_mut().enumerate().take(modules) {
        let mut potential = PotentialFrame::empty(frames::ModuleId(slot as u8), grid);
        potential.header.tick = tick;
        potential.pf[0] = tick as f64 + slot as f64;
        potential.tf[n - 1] = 0.5 * tick as f64;
        *frame = Some(potential);
    }
    let mut sensor = frames::SensorFrame::empty(grid, 80.0);
    sensor.ranges_cm[0] = tick as f64;
    TickEntry {
        tick,
        now_ns: Some(tick * 1_000),
        frames,
        active: Default::default(),
        command: Default::default(),
        sensors: sensors.then_some(sensor),
        pose: None,
    }
}

#[test]
fn a_refilled_tick_record_is_the_record_made_afresh() {
    // Grids, frame counts and sensors that change from tick to tick, so that every vector kept
    // from the tick before grows, shrinks or goes.
    let ticks = [
        synthetic_tick(1, 3, 16, true),
        synthetic_tick(2, 1, 32, false),
        synthetic_tick(3, 4, 8, true),
        synthetic_tick(4, 0, 8, true),
        synthetic_tick(5, 3, 16, true),
    ];
    let mut record = TickRecord::from(&ticks[0]);
    for tick in &ticks {
        record.refill(tick);
        assert_eq!(record, TickRecord::from(tick), "tick {}", tick.tick);
    }
    // So is one refilled with spares, from empty: what a tick does not use waits for the next.
    let mut record = TickRecord::empty();
    let mut spares = TickSpares::full();
    for tick in ticks.iter().chain(&ticks) {
        record.refill_keeping(tick, &mut spares);
        assert_eq!(record, TickRecord::from(tick), "tick {}", tick.tick);
    }
}

#[test]
fn a_writer_writes_each_entry_as_encode_frame_encodes_it_whatever_its_size() {
    // The writer's buffers are reused and grow: no byte of an earlier, larger entry may stay
    // in a later one, and the bytes read back as the entries written.
    let record = small_record();
    let mut entries: Vec<RecordEntry> = record.entries.iter().take(20).cloned().collect();
    // One entry several times the writer's first buffer (16 KiB), and a small one after it.
    let mut big = TickRecord::from(&synthetic_tick(7, 3, 32, true));
    for frame in &mut big.frames {
        frame.pf = (0..2_000).map(f64::from).collect();
    }
    entries.push(RecordEntry::Tick(Box::new(big)));
    entries.push(record.entries[0].clone());
    let mut writer = RecordWriter::new(Vec::new(), &record.header).unwrap();
    let start = writer.bytes() as usize;
    let mut expected = Vec::new();
    for entry in &entries {
        writer.write(entry).unwrap();
        expected.extend(encode_frame(entry).unwrap());
    }
    writer.flush().unwrap();
    let bytes = writer.into_inner();
    assert_eq!(&bytes[start..], &expected[..]);
    // Each frame ends at its only zero byte.
    let mut scratch = Vec::new();
    let mut frames = bytes[start..].split_inclusive(|b| *b == 0);
    for entry in &entries {
        let frame = frames.next().expect("a frame per entry");
        let read: RecordEntry = format::decode_frame(frame, &mut scratch).unwrap();
        assert_eq!(&read, entry);
    }
    assert_eq!(frames.next(), None);
}

#[test]
fn a_record_of_a_shorter_tick_carries_its_period_and_replays_bit_for_bit() {
    let builtin = map::scenario::find_builtin("small").unwrap();
    let text = format!("{}\n[timing]\ntick_ms = 10\n", builtin.source);
    let scenario = map::scenario::parse(&text, "small-10ms.toml").unwrap();
    let (bytes, _) = recorded_run(&scenario, "small-10ms.toml", 200);
    let record = Record::from_bytes(&bytes).unwrap();
    let ten_ms = TickPeriod::from_ms(10).unwrap();
    assert_eq!(record.header.tick_period(), ten_ms);
    let ticks: Vec<&TickRecord> = (record.entries.iter())
        .filter_map(|entry| match entry {
            RecordEntry::Tick(tick) => Some(&**tick),
            _ => None,
        })
        .collect();
    assert_eq!(ticks.len(), 200);
    for tick in &ticks {
        let sensors = tick.sensors.as_ref().unwrap().to_frame();
        assert_eq!(sensors.tick_period(), ten_ms, "tick {}", tick.tick);
        assert_eq!(sensors.header.stamp_ns, tick.tick * 10_000_000);
    }
    let report = crate::replay(&record).unwrap();
    assert_eq!((report.ticks, report.mismatches), (200, 0));
    let inspection = crate::inspect(&record);
    assert_eq!(inspection.tick_ms, 10.0);
    assert!(
        (inspection.duration_s - 2.0).abs() < 1e-9,
        "{}",
        inspection.duration_s
    );
}
