//! Export of a record to MCAP, the log format of robotics viewers (Foxglove), with JSON messages
//! on JSON-schema'd channels:
//!
//! | topic | schema | one message per |
//! |---|---|---|
//! | `/sensors` | `pfnav.Sensors` | tick with sensors |
//! | `/modules/<name>` | `pfnav.ModuleFrame` | tick, for each module frame the composer held (PF, TF) |
//! | `/command` | `pfnav.MotorCommand` | tick |
//! | `/active_set` | `pfnav.ActiveSet` | tick (the set in force) |
//! | `/mission/events` | `pfnav.MissionEvent` | mission event |
//! | `/pose` | `foxglove.PoseInFrame` | tick with a pose (metres, x east, y north, yaw from east) |
//! | `/ground_truth` | `pfnav.GroundTruth` | tick with a pose (cm, compass heading, metrics) |
//! | `/restarts` | `pfnav.Restart` | restart |
//! | `/deadline_misses` | `pfnav.DeadlineMiss` | deadline miss |
//!
//! Every message's log and publish time is its tick's robot time, tick × 50 ms from the start
//! of the run. Chunks are uncompressed (the mcap crate is built without zstd and lz4).

use super::entry::module_name;
use super::reader::Record;
use super::wire::{FrameRecord, RecordEntry, TickRecord};
use frames::{
    DirectionGrid, LandmarkId, MAX_MODULES, MissionEventKind, ModuleId, ModuleMask, TICK_PERIOD_NS,
    Tick,
};
use mission::mission::MissionState;
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::io::{Seek, Write};

/// The topic prefix of the module channels: `/modules/avoid`, ...
pub const TOPIC_PREFIX_MODULES: &str = "/modules/";

const SENSORS: &str = "/sensors";
const COMMAND: &str = "/command";
const ACTIVE_SET: &str = "/active_set";
const EVENTS: &str = "/mission/events";
const POSE: &str = "/pose";
const GROUND_TRUTH: &str = "/ground_truth";
const RESTARTS: &str = "/restarts";
const MISSES: &str = "/deadline_misses";

/// Why an export failed.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The MCAP writer failed (it does the output's I/O).
    #[error("writing mcap: {0}")]
    Mcap(#[from] mcap::McapError),
    /// A message did not serialise.
    #[error("encoding a message as json: {0}")]
    Json(#[from] serde_json::Error),
}

/// What an export wrote.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ExportStats {
    /// Messages written.
    pub messages: u64,
    /// Messages per topic, every channel listed.
    pub per_topic: BTreeMap<String, u64>,
}

/// The topics an export of `record` has, in channel order: the fixed ones, then one per module
/// slot that has a frame in some tick.
pub fn topics_for(record: &Record) -> Vec<String> {
    let mut topics: Vec<String> = [
        SENSORS,
        COMMAND,
        ACTIVE_SET,
        EVENTS,
        POSE,
        GROUND_TRUTH,
        RESTARTS,
        MISSES,
    ]
    .map(str::to_owned)
    .to_vec();
    let mut seen = [false; 256];
    for tick in record.ticks() {
        for frame in &tick.frames {
            seen[usize::from(frame.module)] = true;
        }
    }
    for slot in (0..=u8::MAX).filter(|&slot| seen[usize::from(slot)]) {
        topics.push(module_topic(slot));
    }
    topics
}

fn module_topic(slot: u8) -> String {
    format!("{TOPIC_PREFIX_MODULES}{}", module_name(ModuleId(slot)))
}

/// Writes `record` as MCAP to `out`.
pub fn export_mcap<W: Write + Seek>(record: &Record, out: W) -> Result<ExportStats, ExportError> {
    let mut writer = mcap::WriteOptions::new()
        .profile("")
        .library(format!("pfnav {}", env!("CARGO_PKG_VERSION")))
        .create(out)?;
    let mut channels = BTreeMap::new();
    for topic in topics_for(record) {
        let (name, schema) = schema_of(&topic);
        let schema_id = writer.add_schema(name, "jsonschema", &serde_json::to_vec(&schema)?)?;
        let channel = writer.add_channel(schema_id, &topic, "json", &BTreeMap::new())?;
        channels.insert(topic, channel);
    }
    let mut stats = ExportStats {
        messages: 0,
        per_topic: channels.keys().map(|t| (t.clone(), 0)).collect(),
    };
    let grid = DirectionGrid::new(record.header.directions as usize).unwrap_or_default();
    let mut sequence = 0u32;
    let mut emit = |writer: &mut mcap::Writer<W>, topic: &str, tick: Tick, message: Value| {
        let time_ns = tick.saturating_mul(TICK_PERIOD_NS);
        let header = mcap::records::MessageHeader {
            channel_id: channels[topic],
            sequence,
            log_time: time_ns,
            publish_time: time_ns,
        };
        sequence = sequence.wrapping_add(1);
        writer.write_to_known_channel(&header, &serde_json::to_vec(&message)?)?;
        stats.messages += 1;
        *stats.per_topic.entry(topic.to_owned()).or_default() += 1;
        Ok::<(), ExportError>(())
    };
    for entry in &record.entries {
        match entry {
            RecordEntry::Tick(t) => {
                for (topic, message) in tick_messages(t, grid) {
                    emit(&mut writer, &topic, t.tick, message)?;
                }
            }
            RecordEntry::Event(e) => {
                let message = json!({
                    "tick": e.tick,
                    "event": MissionEventKind::from_code(e.kind).map(|k| k.name()),
                    "landmark": LandmarkId(e.landmark).get().map(|id| id.to_string()),
                    "from": MissionState::from_code(e.from_state).map(|s| s.name()),
                    "to": MissionState::from_code(e.to_state).map(|s| s.name()),
                });
                emit(&mut writer, EVENTS, e.tick, message)?;
            }
            RecordEntry::Restart(r) => {
                let message = json!({
                    "tick": r.tick,
                    "process": r.process.name(),
                    "generation": r.generation,
                });
                emit(&mut writer, RESTARTS, r.tick, message)?;
            }
            RecordEntry::DeadlineMiss(m) => {
                let message = json!({
                    "tick": m.tick,
                    "process": m.process.name(),
                    "lateness_ns": m.lateness_ns,
                    "skipped_periods": m.skipped_periods,
                });
                emit(&mut writer, MISSES, m.tick, message)?;
            }
            RecordEntry::Dropped(_) | RecordEntry::End(_) => {}
        }
    }
    writer.finish()?;
    Ok(stats)
}

/// The messages of one tick, topic first.
fn tick_messages(t: &TickRecord, grid: DirectionGrid) -> Vec<(String, Value)> {
    let directions = |count: usize| -> Vec<f64> {
        let grid = DirectionGrid::new(count).unwrap_or(grid);
        (0..grid.len()).map(|i| grid.angle(i)).collect()
    };
    let mut messages = Vec::new();
    if let Some(s) = &t.sensors {
        messages.push((
            SENSORS.to_owned(),
            json!({
                "tick": s.header.tick,
                "generation": s.header.generation,
                "sequence": s.header.sequence,
                "stamp_ns": s.header.stamp_ns,
                "directions_rad": directions(s.ranges_cm.len()),
                "ranges_cm": s.ranges_cm,
                "compass_rad": s.compass_rad,
                "landmark": {
                    "id": LandmarkId(s.landmark).get().map(|id| id.to_string()),
                    "sector": s.sector,
                    "near": s.near != 0,
                },
            }),
        ));
    }
    for frame in &t.frames {
        messages.push((
            module_topic(frame.module),
            module_message(t.tick, frame, &directions),
        ));
    }
    let c = &t.command;
    messages.push((
        COMMAND.to_owned(),
        json!({
            "tick": c.header.tick,
            "sequence": c.header.sequence,
            "generation": c.header.generation,
            "v_cm_s": c.v_cm_s,
            "omega_rad_s": c.omega_rad_s,
            "theta_rad": c.theta_rad,
            "phi": c.phi,
            "composed": mask_names(c.composed),
            "stale": mask_names(c.stale),
            "active_epoch": c.active_epoch,
            "admissible": c.admissible != 0,
            "fail_safe": c.fail_safe != 0,
        }),
    ));
    let a = &t.active;
    messages.push((
        ACTIVE_SET.to_owned(),
        json!({
            "tick": t.tick,
            "modules": mask_names(a.modules),
            "mission_state": MissionState::from_code(a.mission_state).map(|s| s.name()),
            "finished": a.finished != 0,
            "gains": a.gains,
            "effective_tick": a.effective_tick,
            "epoch": a.epoch,
            "events_handled": a.events_handled,
        }),
    ));
    if let Some(p) = &t.pose {
        let time_ns = t.tick.saturating_mul(TICK_PERIOD_NS);
        // Compass heading h (clockwise from north) is the yaw π/2 - h about z, from east.
        let yaw = std::f64::consts::FRAC_PI_2 - p.heading_rad;
        messages.push((
            POSE.to_owned(),
            json!({
                "timestamp": { "sec": time_ns / 1_000_000_000, "nsec": time_ns % 1_000_000_000 },
                "frame_id": "world",
                "pose": {
                    "position": { "x": p.x_cm / 100.0, "y": p.y_cm / 100.0, "z": 0.0 },
                    "orientation": {
                        "x": 0.0, "y": 0.0, "z": (yaw / 2.0).sin(), "w": (yaw / 2.0).cos()
                    },
                },
            }),
        ));
        messages.push((
            GROUND_TRUTH.to_owned(),
            json!({
                "tick": p.header.tick,
                "x_cm": p.x_cm,
                "y_cm": p.y_cm,
                "heading_rad": p.heading_rad,
                "collisions": p.collisions,
                "path_length_cm": p.path_length_cm,
                "min_clearance_cm": p.min_clearance_cm,
                "trajectory_hash": format!("{:016x}", p.trajectory_hash),
                "wrong_corridor_entries": p.wrong_corridor_entries,
            }),
        ));
    }
    messages
}

fn module_message(
    tick: Tick,
    frame: &FrameRecord,
    directions: &dyn Fn(usize) -> Vec<f64>,
) -> Value {
    json!({
        "tick": tick,
        "frame_tick": frame.header.tick,
        "generation": frame.header.generation,
        "sequence": frame.header.sequence,
        "age_ticks": frame.age_ticks,
        "state": frame.state,
        "event": MissionEventKind::from_code(frame.event).map(|k| k.name()),
        "event_landmark": LandmarkId(frame.event_landmark).get().map(|id| id.to_string()),
        "claims_control": frame.claims_control != 0,
        "directions_rad": directions(frame.pf.len()),
        "pf": frame.pf,
        "tf": frame.tf,
    })
}

fn mask_names(mask: u32) -> Vec<String> {
    ModuleMask(mask)
        .iter()
        .filter(|m| m.index() < MAX_MODULES)
        .map(module_name)
        .collect()
}

/// The schema name and JSON Schema of a topic's messages.
fn schema_of(topic: &str) -> (&'static str, Value) {
    let number = json!({ "type": "number" });
    let integer = json!({ "type": "integer" });
    let boolean = json!({ "type": "boolean" });
    let numbers = json!({ "type": "array", "items": { "type": "number" } });
    let names = json!({ "type": "array", "items": { "type": "string" } });
    let name_or_null = json!({ "type": ["string", "null"] });
    let object = |title: &str, properties: Value| {
        json!({
            "$schema": "https://json-schema.org/draft/2020-12/schema",
            "title": title,
            "type": "object",
            "properties": properties,
        })
    };
    match topic {
        SENSORS => (
            "pfnav.Sensors",
            object(
                "pfnav.Sensors",
                json!({
                    "tick": integer, "generation": integer, "sequence": integer,
                    "stamp_ns": integer, "directions_rad": numbers, "ranges_cm": numbers,
                    "compass_rad": number,
                    "landmark": {
                        "type": "object",
                        "properties": {
                            "id": name_or_null, "sector": integer, "near": boolean
                        }
                    },
                }),
            ),
        ),
        COMMAND => (
            "pfnav.MotorCommand",
            object(
                "pfnav.MotorCommand",
                json!({
                    "tick": integer, "sequence": integer, "generation": integer,
                    "v_cm_s": number, "omega_rad_s": number, "theta_rad": number, "phi": number,
                    "composed": names, "stale": names, "active_epoch": integer,
                    "admissible": boolean, "fail_safe": boolean,
                }),
            ),
        ),
        ACTIVE_SET => (
            "pfnav.ActiveSet",
            object(
                "pfnav.ActiveSet",
                json!({
                    "tick": integer, "modules": names, "mission_state": name_or_null,
                    "finished": boolean, "gains": numbers, "effective_tick": integer,
                    "epoch": integer, "events_handled": integer,
                }),
            ),
        ),
        EVENTS => (
            "pfnav.MissionEvent",
            object(
                "pfnav.MissionEvent",
                json!({
                    "tick": integer, "event": name_or_null, "landmark": name_or_null,
                    "from": name_or_null, "to": name_or_null,
                }),
            ),
        ),
        POSE => ("foxglove.PoseInFrame", pose_in_frame_schema()),
        GROUND_TRUTH => (
            "pfnav.GroundTruth",
            object(
                "pfnav.GroundTruth",
                json!({
                    "tick": integer, "x_cm": number, "y_cm": number, "heading_rad": number,
                    "collisions": integer, "path_length_cm": number,
                    "min_clearance_cm": { "type": ["number", "null"] },
                    "trajectory_hash": { "type": "string" },
                    "wrong_corridor_entries": integer,
                }),
            ),
        ),
        RESTARTS => (
            "pfnav.Restart",
            object(
                "pfnav.Restart",
                json!({ "tick": integer, "process": { "type": "string" }, "generation": integer }),
            ),
        ),
        MISSES => (
            "pfnav.DeadlineMiss",
            object(
                "pfnav.DeadlineMiss",
                json!({
                    "tick": integer, "process": { "type": "string" },
                    "lateness_ns": integer, "skipped_periods": integer,
                }),
            ),
        ),
        _ => (
            "pfnav.ModuleFrame",
            object(
                "pfnav.ModuleFrame",
                json!({
                    "tick": integer, "frame_tick": integer, "generation": integer,
                    "sequence": integer, "age_ticks": integer, "state": integer,
                    "event": name_or_null, "event_landmark": name_or_null,
                    "claims_control": boolean, "directions_rad": numbers,
                    "pf": numbers, "tf": numbers,
                }),
            ),
        ),
    }
}

/// Foxglove's `PoseInFrame`, as its JSON schema describes it.
fn pose_in_frame_schema() -> Value {
    let number = json!({ "type": "number" });
    let xyz = json!({
        "type": "object",
        "properties": { "x": number, "y": number, "z": number },
    });
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "foxglove.PoseInFrame",
        "description": "A timestamped pose for an object or reference frame in 3D space",
        "type": "object",
        "properties": {
            "timestamp": {
                "type": "object",
                "properties": {
                    "sec": { "type": "integer", "minimum": 0 },
                    "nsec": { "type": "integer", "minimum": 0, "maximum": 999_999_999 },
                },
            },
            "frame_id": { "type": "string" },
            "pose": {
                "type": "object",
                "properties": {
                    "position": xyz,
                    "orientation": {
                        "type": "object",
                        "properties": { "x": number, "y": number, "z": number, "w": number },
                    },
                },
            },
        },
    })
}
