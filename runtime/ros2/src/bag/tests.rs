//! A small recorded run bagged and read back with the mcap crate: one message per tick on each
//! tick topic at the tick's time, one per event, the ROS 2 profile, schemas and encodings, and
//! messages that decode to the record's values in ROS units.

use super::*;
use crate::msg::{Twist, from_cdr};
use mission::engine::{Engine, RunMethod, RunOptions};
use record::{EngineRecording, Record};
use std::sync::OnceLock;

/// The paper's period, ns: the built-in scenarios' tick.
const TICK_PERIOD_NS: u64 = frames::TickPeriod::DEFAULT.ns();

/// The wall clock of tick 0 of the test record: 2026-01-01T00:00:00Z.
const START_UNIX_NS: u64 = 1_767_225_600_000_000_000;

/// The record of one in-process run of `small` (pf, seed 1); made once.
fn small_record() -> &'static Record {
    static RECORD: OnceLock<Record> = OnceLock::new();
    RECORD.get_or_init(|| {
        let scenario = map::scenario::load("small").unwrap();
        let options = RunOptions {
            method: RunMethod::Pf,
            seed: 1,
            keep_trajectory: false,
        };
        let path = std::env::temp_dir().join(format!(
            "pfnav-ros2-bag-test-{}-small.pfrec",
            std::process::id()
        ));
        let mut recording = EngineRecording::create(
            &path,
            &scenario,
            "small",
            options.method,
            options.seed,
            START_UNIX_NS,
        )
        .unwrap();
        let mut engine = Engine::new(&scenario, options).unwrap();
        while !engine.is_done() {
            recording.step(&mut engine).unwrap();
        }
        let (summary, _) = engine.finish();
        recording.finish(&summary).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        Record::from_bytes(&bytes).unwrap()
    })
}

/// `record` bagged: its summary and the MCAP file's bytes.
fn bagged(record: &Record) -> (BagSummary, Vec<u8>) {
    let mut export = BagExport::new(
        &record.header,
        "small_0.mcap",
        std::io::Cursor::new(Vec::new()),
    )
    .unwrap();
    for entry in &record.entries {
        export.entry(entry).unwrap();
    }
    let (summary, out) = export.finish().unwrap();
    (summary, out.into_inner())
}

fn ticks(record: &Record) -> Vec<&TickRecord> {
    record
        .entries
        .iter()
        .filter_map(|e| match e {
            RecordEntry::Tick(t) => Some(&**t),
            _ => None,
        })
        .collect()
}

fn events(record: &Record) -> Vec<&MissionEventRecord> {
    record
        .entries
        .iter()
        .filter_map(|e| match e {
            RecordEntry::Event(e) => Some(e),
            _ => None,
        })
        .collect()
}

/// The messages of `topic`: (log time, publish time, bytes).
fn messages(bytes: &[u8], topic: &str) -> Vec<(u64, u64, Vec<u8>)> {
    mcap::MessageStream::new(bytes)
        .unwrap()
        .map(Result::unwrap)
        .filter(|m| m.channel.topic == topic)
        .map(|m| (m.log_time, m.publish_time, m.data.into_owned()))
        .collect()
}

#[test]
fn every_tick_gives_one_message_per_tick_topic_at_its_time_and_every_event_one() {
    let record = small_record();
    let (summary, bytes) = bagged(record);
    let ticks = ticks(record);
    let events = events(record);
    assert!(ticks.len() > 100, "{} ticks", ticks.len());
    assert!(!events.is_empty());
    // small records every tick's sensors and pose.
    assert!(
        ticks
            .iter()
            .all(|t| t.sensors.is_some() && t.pose.is_some())
    );
    for topic in [CMD_VEL, SCAN, ODOM, TF] {
        let messages = messages(&bytes, topic);
        assert_eq!(messages.len(), ticks.len(), "{topic}");
        for ((log_time, publish_time, _), tick) in messages.iter().zip(&ticks) {
            let time = START_UNIX_NS + tick.tick * TICK_PERIOD_NS;
            assert_eq!((*log_time, *publish_time), (time, time), "{topic}");
        }
    }
    let bagged_events = messages(&bytes, EVENTS);
    assert_eq!(bagged_events.len(), events.len());
    for ((log_time, _, data), event) in bagged_events.iter().zip(&events) {
        assert_eq!(*log_time, START_UNIX_NS + event.tick * TICK_PERIOD_NS);
        let text = from_cdr::<StringMsg>(data).unwrap().data;
        let json: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(json["tick"], event.tick, "{text}");
        let kind = MissionEventKind::from_code(event.kind).unwrap().name();
        assert_eq!(json["kind"], kind, "{text}");
        assert_eq!(json["landmark"], LandmarkId(event.landmark).to_string());
        let state = MissionState::from_code(event.to_state).unwrap().name();
        assert_eq!(json["state"], state, "{text}");
    }
    // The summary says the same.
    let counts: Vec<(&str, u64)> = summary.topics.iter().map(|t| (t.name, t.count)).collect();
    let n = ticks.len() as u64;
    assert_eq!(
        counts,
        [
            (CMD_VEL, n),
            (SCAN, n),
            (ODOM, n),
            (TF, n),
            (EVENTS, events.len() as u64)
        ]
    );
    assert_eq!(summary.ticks, n);
    assert_eq!(
        summary.start_ns,
        Some(START_UNIX_NS + ticks[0].tick * TICK_PERIOD_NS)
    );
    let last = START_UNIX_NS + ticks[ticks.len() - 1].tick * TICK_PERIOD_NS;
    assert!(summary.end_ns >= last);
    let stats = mcap::Summary::read(&bytes).unwrap().unwrap().stats.unwrap();
    assert_eq!(stats.message_count, summary.message_count());
}

#[test]
fn the_file_has_the_ros2_profile_ros2msg_schemas_named_by_type_and_cdr_channels() {
    let (summary, bytes) = bagged(small_record());
    let header = mcap::read::LinearReader::new(&bytes)
        .unwrap()
        .find_map(|r| match r.unwrap() {
            mcap::records::Record::Header(h) => Some(h),
            _ => None,
        })
        .unwrap();
    assert_eq!(header.profile, "ros2");
    let file = mcap::Summary::read(&bytes).unwrap().unwrap();
    let mut channels: Vec<(String, String, String, String)> = file
        .channels
        .values()
        .map(|c| {
            let schema = c.schema.as_ref().unwrap();
            let (definition, hash) = match schema.name.as_str() {
                Twist::TYPE => (Twist::DEFINITION, Twist::TYPE_HASH),
                LaserScan::TYPE => (LaserScan::DEFINITION, LaserScan::TYPE_HASH),
                Odometry::TYPE => (Odometry::DEFINITION, Odometry::TYPE_HASH),
                TfMessage::TYPE => (TfMessage::DEFINITION, TfMessage::TYPE_HASH),
                StringMsg::TYPE => (StringMsg::DEFINITION, StringMsg::TYPE_HASH),
                other => panic!("schema {other}"),
            };
            assert_eq!(String::from_utf8(schema.data.to_vec()).unwrap(), definition);
            assert!(c.metadata["offered_qos_profiles"].contains("reliability: reliable"));
            assert_eq!(c.metadata["topic_type_hash"], hash);
            (
                c.topic.clone(),
                schema.name.clone(),
                schema.encoding.clone(),
                c.message_encoding.clone(),
            )
        })
        .collect();
    channels.sort();
    let row = |topic: &str, type_name: &str| {
        (
            topic.to_owned(),
            type_name.to_owned(),
            "ros2msg".to_owned(),
            "cdr".to_owned(),
        )
    };
    assert_eq!(
        channels,
        [
            row(CMD_VEL, "geometry_msgs/msg/Twist"),
            row(ODOM, "nav_msgs/msg/Odometry"),
            row(EVENTS, "std_msgs/msg/String"),
            row(SCAN, "sensor_msgs/msg/LaserScan"),
            row(TF, "tf2_msgs/msg/TFMessage"),
        ]
    );
    assert!(
        summary
            .topics
            .iter()
            .all(|t| t.type_hash.starts_with("RIHS01_"))
    );
    // rosbag2's own copy of the metadata, inside the file.
    let metadata = mcap::read::LinearReader::new(&bytes)
        .unwrap()
        .find_map(|r| match r.unwrap() {
            mcap::records::Record::Metadata(m) if m.name == "rosbag2" => Some(m),
            _ => None,
        })
        .unwrap();
    assert_eq!(metadata.metadata["ros_distro"], "jazzy");
    assert!(
        metadata.metadata["serialized_metadata"]
            .contains(&format!("message_count: {}", summary.message_count()))
    );
}

#[test]
fn the_first_messages_decode_to_the_records_first_tick_in_metres_and_counter_clockwise_radians() {
    let record = small_record();
    let (_, bytes) = bagged(record);
    let first = ticks(record)[0];
    // Pick the first tick that moves and turns, so that a unit or sign slip shows.
    let moving = ticks(record)
        .into_iter()
        .position(|t| t.command.v_cm_s > 1.0 && t.command.omega_rad_s.abs() > 1e-3)
        .expect("the robot moves and turns");
    let cmd_vel = messages(&bytes, CMD_VEL);
    let twist: Twist = from_cdr(&cmd_vel[0].2).unwrap();
    assert_eq!(twist.linear.x, first.command.v_cm_s / 100.0);
    assert_eq!(twist.angular.z, -first.command.omega_rad_s);
    let twist: Twist = from_cdr(&cmd_vel[moving].2).unwrap();
    let command = &ticks(record)[moving].command;
    assert_eq!(twist.linear.x, command.v_cm_s / 100.0);
    assert_eq!(twist.angular.z, -command.omega_rad_s);
    assert_eq!(twist.to_v_omega(), (command.v_cm_s, command.omega_rad_s));

    let scan: LaserScan = from_cdr(&messages(&bytes, SCAN)[0].2).unwrap();
    let sensors = first.sensors.as_ref().unwrap();
    assert_eq!(scan.ranges.len(), sensors.ranges_cm.len());
    assert_eq!(
        scan.range_max,
        (record.header.scene.max_range_cm / 100.0) as f32
    );
    assert_eq!(scan.scan_time, frames::TickPeriod::DEFAULT.seconds() as f32);
    assert_eq!(scan.header.stamp, Time::from_ns(START_UNIX_NS));
    // Entry N/2 is the PSD straight ahead (the grid's direction 0 is behind).
    let n = sensors.ranges_cm.len();
    let ahead = sensors.ranges_cm[n / 2];
    let expected = if ahead >= record.header.scene.max_range_cm {
        f32::INFINITY
    } else {
        (ahead / 100.0) as f32
    };
    assert_eq!(scan.ranges[n / 2], expected);

    let odom: Odometry = from_cdr(&messages(&bytes, ODOM)[0].2).unwrap();
    let pose = first.pose.as_ref().unwrap();
    assert_eq!(odom.pose.pose.position.x, pose.x_cm / 100.0);
    assert_eq!(odom.pose.pose.position.y, pose.y_cm / 100.0);
    assert_eq!(odom.header.frame_id, "odom");
    assert_eq!(odom.child_frame_id, "base_link");
    let tf: TfMessage = from_cdr(&messages(&bytes, TF)[0].2).unwrap();
    assert_eq!(tf.transforms.len(), 1);
    assert_eq!(tf.transforms[0].transform.translation.x, pose.x_cm / 100.0);
    let yaw = tf.transforms[0].transform.rotation.to_yaw();
    assert!((yaw - crate::msg::yaw_of_heading(pose.heading_rad)).abs() < 1e-9);
}

#[test]
fn a_tick_without_a_pose_has_no_odom_and_no_tf() {
    let mut record = small_record().clone();
    let mut without = 0;
    for entry in &mut record.entries {
        if let RecordEntry::Tick(t) = entry
            && t.tick % 2 == 1
        {
            t.pose = None;
            without += 1;
        }
    }
    let (summary, bytes) = bagged(&record);
    let n = ticks(&record).len();
    assert_eq!(messages(&bytes, CMD_VEL).len(), n);
    assert_eq!(messages(&bytes, ODOM).len(), n - without);
    assert_eq!(messages(&bytes, TF).len(), n - without);
    assert_eq!(summary.topics[2].count, (n - without) as u64);
}

#[test]
fn the_metadata_names_the_file_the_counts_and_the_time_span() {
    let (summary, _) = bagged(small_record());
    let yaml = summary.metadata_yaml();
    assert!(yaml.starts_with("rosbag2_bagfile_information:\n  version: 9\n"));
    for line in [
        "  storage_identifier: mcap\n".to_owned(),
        "  relative_file_paths:\n    - \"small_0.mcap\"\n".to_owned(),
        format!("  message_count: {}\n", summary.message_count()),
        format!(
            "  starting_time:\n    nanoseconds_since_epoch: {}\n",
            summary.start_ns.unwrap()
        ),
        format!("  duration:\n    nanoseconds: {}\n", summary.duration_ns()),
        "        name: \"/cmd_vel\"\n        type: geometry_msgs/msg/Twist\n        \
         serialization_format: cdr\n"
            .to_owned(),
        format!("      message_count: {}\n", summary.ticks),
    ] {
        assert!(yaml.contains(&line), "{line:?} not in\n{yaml}");
    }
    assert_eq!(yaml.matches("topic_metadata:").count(), 5);
}
