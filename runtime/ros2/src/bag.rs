//! A run record as a ROS 2 bag: what `ros2 bag info`, `ros2 bag play` and the `rosbags` reader
//! take. A bag is a directory of `metadata.yaml` (rosbag2's `rosbag2_bagfile_information`,
//! version 9, as ROS 2 Jazzy writes it) and one MCAP file (profile `ros2`; each type's schema
//! its `.msg` text, encoding `ros2msg`; each message CDR, encoding `cdr`). [`BagExport`] writes
//! the MCAP file entry by entry to any `Write + Seek`, and its [`BagSummary`] gives the
//! `metadata.yaml` text; the caller makes the directory.
//!
//! Every tick of the record gives one message on each of [`CMD_VEL`] (the command), [`SCAN`]
//! (the PSDs), [`ODOM`] and [`TF`] (the simulator's pose; a tick without a pose has neither),
//! and every mission event one JSON object on [`EVENTS`]. A message's log and publish times and
//! its header stamp are its tick on the run's time line: the record header's wall clock of tick
//! 0 plus tick × 50 ms, as the MCAP export has it.

use crate::msg::{LaserScan, Odometry, RosMessage, StringMsg, TfMessage, Time, Twist, to_cdr};
use frames::{LandmarkId, MissionEventKind, Tick};
use mission::mission::MissionState;
use record::{MissionEventRecord, RecordEntry, RecordHeader, TickRecord};
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::{Seek, Write};

/// The command, `geometry_msgs/msg/Twist`.
pub const CMD_VEL: &str = "/cmd_vel";
/// The PSDs, `sensor_msgs/msg/LaserScan`.
pub const SCAN: &str = "/scan";
/// The simulator's pose, `nav_msgs/msg/Odometry`.
pub const ODOM: &str = "/odom";
/// `odom` → `base_link`, `tf2_msgs/msg/TFMessage`.
pub const TF: &str = "/tf";
/// The mission's events, `std_msgs/msg/String` of one JSON object each.
pub const EVENTS: &str = "/pfnav/events";

/// The rosbag2 metadata version written: Jazzy's (QoS profiles as a YAML list).
pub const METADATA_VERSION: u32 = 9;

/// The ROS 2 distribution whose message definitions and type hashes the bag has.
pub const ROS_DISTRO: &str = "jazzy";

/// MCAP chunks are compressed in pieces of this size before compression (1 MiB).
const CHUNK_BYTES: u64 = 1 << 20;

/// The QoS every topic was offered with, as rosbag2 (version 9) writes a profile: keep last 10,
/// reliable, volatile, no deadline, lifespan or lease (ROS 2's infinite duration).
const QOS_PROFILE: &str = "- history: keep_last
  depth: 10
  reliability: reliable
  durability: volatile
  deadline:
    sec: 9223372036
    nsec: 854775807
  lifespan:
    sec: 9223372036
    nsec: 854775807
  liveliness: automatic
  liveliness_lease_duration:
    sec: 9223372036
    nsec: 854775807
  avoid_ros_namespace_conventions: false";

/// Why a bag could not be written.
#[derive(Debug, thiserror::Error)]
pub enum BagError {
    /// The MCAP writer failed (it does the output's I/O).
    #[error("writing mcap: {0}")]
    Mcap(#[from] mcap::McapError),
}

/// The name of the MCAP file of a bag in a directory named `bag`: `bag_0.mcap`, as rosbag2 names
/// the first file of a bag.
pub fn mcap_file_name(bag: &str) -> String {
    format!("{bag}_0.mcap")
}

/// The time of `tick` on the run's time line, ns since the epoch.
pub fn time_ns(header: &RecordHeader, tick: Tick) -> u64 {
    header
        .start_unix_ns
        .saturating_add(header.tick_period().stamp_ns(tick))
}

/// A topic of a bag and how many messages it has.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TopicCount {
    /// `/cmd_vel`.
    pub name: &'static str,
    /// `geometry_msgs/msg/Twist`.
    pub type_name: &'static str,
    /// Its RIHS01 type hash.
    pub type_hash: &'static str,
    /// Messages on it.
    pub count: u64,
}

/// What a bag holds: its file, its topics and time span; [`Self::metadata_yaml`] is its
/// `metadata.yaml`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BagSummary {
    /// The MCAP file's name, relative to the bag's directory.
    pub file_name: String,
    /// Ticks bagged.
    pub ticks: u64,
    /// Mission events bagged.
    pub events: u64,
    /// The earliest message's time, ns since the epoch (`None` when the bag is empty).
    pub start_ns: Option<u64>,
    /// The latest message's time, ns since the epoch.
    pub end_ns: u64,
    /// Each topic, in a fixed order: /cmd_vel, /scan, /odom, /tf, /pfnav/events.
    pub topics: Vec<TopicCount>,
}

impl BagSummary {
    /// Messages in the bag.
    pub fn message_count(&self) -> u64 {
        self.topics.iter().map(|t| t.count).sum()
    }

    /// From the first message to the last, ns (0 for an empty bag).
    pub fn duration_ns(&self) -> u64 {
        self.start_ns.map_or(0, |start| self.end_ns - start)
    }

    /// The bag's `metadata.yaml`, as ROS 2 Jazzy's rosbag2 writes it (version 9).
    pub fn metadata_yaml(&self) -> String {
        let mut out = String::from("rosbag2_bagfile_information:\n");
        out.push_str(&self.information_yaml("  "));
        out
    }

    /// The `rosbag2_bagfile_information` map, each line after `indent`.
    fn information_yaml(&self, indent: &str) -> String {
        let start = self.start_ns.unwrap_or(0);
        let duration = self.duration_ns();
        let count = self.message_count();
        let file = yaml_string(&self.file_name);
        let mut lines = vec![
            format!("version: {METADATA_VERSION}"),
            "storage_identifier: mcap".to_owned(),
            "duration:".to_owned(),
            format!("  nanoseconds: {duration}"),
            "starting_time:".to_owned(),
            format!("  nanoseconds_since_epoch: {start}"),
            format!("message_count: {count}"),
            "topics_with_message_count:".to_owned(),
        ];
        for topic in &self.topics {
            lines.push("  - topic_metadata:".to_owned());
            lines.push(format!("      name: {}", yaml_string(topic.name)));
            lines.push(format!("      type: {}", topic.type_name));
            lines.push("      serialization_format: cdr".to_owned());
            lines.push("      offered_qos_profiles:".to_owned());
            for line in QOS_PROFILE.lines() {
                lines.push(format!("        {line}"));
            }
            lines.push(format!("      type_description_hash: {}", topic.type_hash));
            lines.push(format!("    message_count: {}", topic.count));
        }
        lines.extend([
            "compression_format: \"\"".to_owned(),
            "compression_mode: \"\"".to_owned(),
            "relative_file_paths:".to_owned(),
            format!("  - {file}"),
            "files:".to_owned(),
            format!("  - path: {file}"),
            "    starting_time:".to_owned(),
            format!("      nanoseconds_since_epoch: {start}"),
            "    duration:".to_owned(),
            format!("      nanoseconds: {duration}"),
            format!("    message_count: {count}"),
            "custom_data: ~".to_owned(),
            format!("ros_distro: {ROS_DISTRO}"),
        ]);
        lines
            .iter()
            .map(|line| format!("{indent}{line}\n"))
            .collect()
    }
}

/// `text` as a YAML double-quoted scalar.
fn yaml_string(text: &str) -> String {
    serde_json::to_string(text).expect("a string serialises")
}

/// A mission event as `/pfnav/events` carries it: one JSON object.
#[derive(Serialize)]
struct EventJson {
    /// The tick it happened at.
    tick: Tick,
    /// `ARRIVAL`, `NEXT`, ...
    kind: String,
    /// The landmark it is about.
    landmark: String,
    /// The mission state before it.
    from: String,
    /// The mission state after it.
    state: String,
    /// The path in force after it, as landmark names.
    path: Vec<String>,
}

impl EventJson {
    fn of(event: &MissionEventRecord) -> Self {
        let state = |code: u8| {
            MissionState::from_code(code)
                .map_or_else(|| format!("state {code}"), |s| s.name().to_owned())
        };
        Self {
            tick: event.tick,
            kind: MissionEventKind::from_code(event.kind)
                .map_or_else(|| format!("event {}", event.kind), |k| k.name().to_owned()),
            landmark: LandmarkId(event.landmark).to_string(),
            from: state(event.from_state),
            state: state(event.to_state),
            path: event
                .path
                .iter()
                .map(|&id| LandmarkId(id).to_string())
                .collect(),
        }
    }
}

/// A topic being written: its MCAP channel and count.
#[derive(Debug)]
struct Channel {
    name: &'static str,
    type_name: &'static str,
    type_hash: &'static str,
    id: u16,
    count: u64,
}

impl Channel {
    /// Adds topic `name` of message type `M` to `mcap`: its schema (the `.msg` text) and its
    /// channel (CDR, with the QoS offered and the type hash, as rosbag2 writes them).
    fn add<M: RosMessage, W: Write + Seek>(
        mcap: &mut mcap::Writer<W>,
        name: &'static str,
    ) -> Result<Self, BagError> {
        let schema = mcap.add_schema(M::TYPE, "ros2msg", M::DEFINITION.as_bytes())?;
        let metadata: BTreeMap<String, String> = [
            ("offered_qos_profiles", QOS_PROFILE),
            ("topic_type_hash", M::TYPE_HASH),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_owned(), v.to_owned()))
        .collect();
        let id = mcap.add_channel(schema, name, "cdr", &metadata)?;
        Ok(Self {
            name,
            type_name: M::TYPE,
            type_hash: M::TYPE_HASH,
            id,
            count: 0,
        })
    }
}

/// Writes a record's entries as a bag's MCAP file: [`Self::new`] with the record's header,
/// [`Self::entry`] for each entry in order, [`Self::finish`] for the summary (and so the
/// `metadata.yaml`). It holds one MCAP chunk, whatever the record's length.
pub struct BagExport<W: Write + Seek> {
    mcap: mcap::Writer<W>,
    header: RecordHeader,
    file_name: String,
    /// /cmd_vel, /scan, /odom, /tf, /pfnav/events.
    channels: [Channel; 5],
    ticks: u64,
    events: u64,
    start_ns: Option<u64>,
    end_ns: u64,
}

impl<W: Write + Seek> std::fmt::Debug for BagExport<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BagExport")
            .field("file_name", &self.file_name)
            .field("channels", &self.channels)
            .finish_non_exhaustive()
    }
}

impl<W: Write + Seek> BagExport<W> {
    /// Starts the MCAP file `file_name` of a bag of the record with `header`, writing to `out`:
    /// its header, schemas and channels.
    pub fn new(header: &RecordHeader, file_name: &str, out: W) -> Result<Self, BagError> {
        let options = mcap::WriteOptions::new()
            .profile("ros2")
            .library(format!("pfnav {}", env!("CARGO_PKG_VERSION")))
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(Some(CHUNK_BYTES));
        let mut mcap = options.create(out)?;
        let channels = [
            Channel::add::<Twist, W>(&mut mcap, CMD_VEL)?,
            Channel::add::<LaserScan, W>(&mut mcap, SCAN)?,
            Channel::add::<Odometry, W>(&mut mcap, ODOM)?,
            Channel::add::<TfMessage, W>(&mut mcap, TF)?,
            Channel::add::<StringMsg, W>(&mut mcap, EVENTS)?,
        ];
        Ok(Self {
            mcap,
            header: header.clone(),
            file_name: file_name.to_owned(),
            channels,
            ticks: 0,
            events: 0,
            start_ns: None,
            end_ns: 0,
        })
    }

    /// Bags the next entry of the record: a tick's messages or an event's; the other entries
    /// (restarts, deadline misses, drops, the end) have no topic in a bag.
    pub fn entry(&mut self, entry: &RecordEntry) -> Result<(), BagError> {
        match entry {
            RecordEntry::Tick(tick) => self.tick(tick),
            RecordEntry::Event(event) => {
                let time = time_ns(&self.header, event.tick);
                let text = serde_json::to_string(&EventJson::of(event))
                    .expect("an event serialises as JSON");
                self.write(4, time, &to_cdr(&StringMsg { data: text }))?;
                self.events += 1;
                Ok(())
            }
            _ => Ok(()),
        }
    }

    fn tick(&mut self, tick: &TickRecord) -> Result<(), BagError> {
        let time = time_ns(&self.header, tick.tick);
        let stamp = Time::from_ns(time);
        let command = tick.command.to_frame();
        self.write(0, time, &to_cdr(&Twist::of_command(&command)))?;
        if let Some(sensors) = &tick.sensors {
            let scan = LaserScan::of_sensors(
                &sensors.to_frame(),
                stamp,
                self.header.tick_period().seconds() as f32,
                self.header.scene.max_range_cm,
            );
            self.write(1, time, &to_cdr(&scan))?;
        }
        if let Some(pose) = &tick.pose {
            let pose = pose.to_frame();
            self.write(2, time, &to_cdr(&Odometry::of_pose(&pose, &command, stamp)))?;
            self.write(3, time, &to_cdr(&TfMessage::of_pose(&pose, stamp)))?;
        }
        self.ticks += 1;
        Ok(())
    }

    /// Writes `data` on channel `index` at `time` (log and publish time).
    fn write(&mut self, index: usize, time: u64, data: &[u8]) -> Result<(), BagError> {
        let channel = &mut self.channels[index];
        self.mcap.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: channel.id,
                // rosbag2 numbers a channel's messages from 1.
                sequence: u32::try_from(channel.count + 1).unwrap_or(u32::MAX),
                log_time: time,
                publish_time: time,
            },
            data,
        )?;
        channel.count += 1;
        self.start_ns = Some(self.start_ns.map_or(time, |start| start.min(time)));
        self.end_ns = self.end_ns.max(time);
        Ok(())
    }

    /// The summary of what is bagged so far.
    pub fn summary(&self) -> BagSummary {
        BagSummary {
            file_name: self.file_name.clone(),
            ticks: self.ticks,
            events: self.events,
            start_ns: self.start_ns,
            end_ns: self.end_ns,
            topics: self
                .channels
                .iter()
                .map(|c| TopicCount {
                    name: c.name,
                    type_name: c.type_name,
                    type_hash: c.type_hash,
                    count: c.count,
                })
                .collect(),
        }
    }

    /// Closes the MCAP file, with the bag's metadata as rosbag2 keeps it inside (a `rosbag2`
    /// metadata record, from which `ros2 bag reindex` could rebuild `metadata.yaml`), and hands
    /// back the summary and the writer.
    pub fn finish(mut self) -> Result<(BagSummary, W), BagError> {
        let summary = self.summary();
        let metadata: BTreeMap<String, String> = [
            ("serialized_metadata", summary.information_yaml("")),
            ("ros_distro", ROS_DISTRO.to_owned()),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_owned(), v))
        .collect();
        self.mcap.write_metadata(&mcap::records::Metadata {
            name: "rosbag2".to_owned(),
            metadata,
        })?;
        self.mcap.finish()?;
        Ok((summary, self.mcap.into_inner()))
    }
}

#[cfg(test)]
mod tests;
