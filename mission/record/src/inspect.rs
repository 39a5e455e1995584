//! A record's summary: what was run, for how long, and what happened (restarts, active-set
//! switches, deadline misses, events, drops, whether the record is whole).

use super::reader::Record;
use super::wire::{MissionEventRecord, RecordEntry};
use frames::{MissionEventKind, TICK_SECONDS, Tick};
use mission::mission::MissionState;
use serde::Serialize;
use std::collections::BTreeMap;

/// One mission event, readable.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct InspectedEvent {
    /// The tick that raised it.
    pub tick: Tick,
    /// `ARRIVAL`, `NEXT`, ... (or the code for an unknown one).
    pub event: String,
    /// The landmark, hex.
    pub landmark: String,
    /// The mission state before.
    pub from: String,
    /// The mission state after.
    pub to: String,
}

impl From<&MissionEventRecord> for InspectedEvent {
    fn from(e: &MissionEventRecord) -> Self {
        let state = |code: u8| {
            MissionState::from_code(code)
                .map_or_else(|| format!("state {code}"), |s| s.name().to_owned())
        };
        Self {
            tick: e.tick,
            event: MissionEventKind::from_code(e.kind)
                .map_or_else(|| format!("event {}", e.kind), |k| k.name().to_owned()),
            landmark: frames::LandmarkId(e.landmark).to_string(),
            from: state(e.from_state),
            to: state(e.to_state),
        }
    }
}

/// A record's summary. The names of the serialised fields are an interface.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Inspection {
    /// The record format version read.
    pub format_version: u16,
    /// The pfnav that wrote it.
    pub pfnav_version: String,
    /// The scenario's name.
    pub scenario: String,
    /// The scenario as given when recording.
    pub scenario_spec: String,
    /// The method.
    pub method: String,
    /// The seed.
    pub seed: u64,
    /// `in-process`, `lockstep` or `realtime`.
    pub mode: &'static str,
    /// N, grid directions.
    pub directions: u32,
    /// Tick entries recorded.
    pub ticks: u64,
    /// The first and last tick recorded.
    pub tick_range: Option<(Tick, Tick)>,
    /// Robot time covered, s: (last - first + 1) ticks of 50 ms.
    pub duration_s: f64,
    /// Process restarts.
    pub restarts: u64,
    /// Restarts per process name.
    pub restarts_by_process: BTreeMap<String, u64>,
    /// Changes of the active set in force (epoch changes between consecutive ticks).
    pub switches: u64,
    /// Deadline misses.
    pub deadline_misses: u64,
    /// Ticks with some active module stale.
    pub stale_ticks: u64,
    /// Ticks where the fail-safe forbade forward motion.
    pub fail_safe_ticks: u64,
    /// Entries the recorder dropped.
    pub dropped_entries: u64,
    /// Mission events, in order.
    pub events: Vec<InspectedEvent>,
    /// Whether the run reached its goal; `None` when the record has no end entry.
    pub reached_goal: Option<bool>,
    /// The run's trajectory hash from the end entry.
    pub trajectory_hash: Option<String>,
    /// Runs of ticks missing between the first and the last tick recorded, each as
    /// (first missing, last missing). A tick recorded again (a restarted composer composing the
    /// tick its predecessor had composed) is no gap.
    pub gaps: Vec<(Tick, Tick)>,
    /// Ticks missing in all.
    pub missing_ticks: u64,
    /// Whether the record is complete: the run closed it and its ticks are contiguous from 0.
    pub complete: bool,
    /// `complete`, or how the record was cut, and which ticks are missing.
    pub ending: String,
}

/// Summarises `record`.
pub fn inspect(record: &Record) -> Inspection {
    let h = &record.header;
    let mut inspection = Inspection {
        format_version: record.format_version,
        pfnav_version: h.pfnav_version.clone(),
        scenario: h.scenario_name.clone(),
        scenario_spec: h.scenario_spec.clone(),
        method: h.method.clone(),
        seed: h.seed,
        mode: h.mode.name(),
        directions: h.directions,
        ticks: 0,
        tick_range: None,
        duration_s: 0.0,
        restarts: 0,
        restarts_by_process: BTreeMap::new(),
        switches: 0,
        deadline_misses: 0,
        stale_ticks: 0,
        fail_safe_ticks: 0,
        dropped_entries: 0,
        events: Vec::new(),
        reached_goal: None,
        trajectory_hash: None,
        gaps: Vec::new(),
        missing_ticks: 0,
        complete: false,
        ending: String::new(),
    };
    let mut last_epoch = None;
    let mut newest: Option<Tick> = None;
    for entry in &record.entries {
        match entry {
            RecordEntry::Tick(t) => {
                inspection.ticks += 1;
                let expected = newest.map_or(0, |n| n + 1);
                if t.tick > expected {
                    inspection.gaps.push((expected, t.tick - 1));
                    inspection.missing_ticks += t.tick - expected;
                }
                newest = Some(newest.map_or(t.tick, |n| n.max(t.tick)));
                inspection.tick_range = Some(match inspection.tick_range {
                    None => (t.tick, t.tick),
                    Some((first, last)) => (first.min(t.tick), last.max(t.tick)),
                });
                if last_epoch.is_some_and(|epoch| epoch != t.active.epoch) {
                    inspection.switches += 1;
                }
                last_epoch = Some(t.active.epoch);
                inspection.stale_ticks += u64::from(t.command.stale != 0);
                inspection.fail_safe_ticks += u64::from(t.command.fail_safe != 0);
            }
            RecordEntry::Event(e) => inspection.events.push(InspectedEvent::from(e)),
            RecordEntry::Restart(r) => {
                inspection.restarts += 1;
                *inspection
                    .restarts_by_process
                    .entry(r.process.name())
                    .or_default() += 1;
            }
            RecordEntry::DeadlineMiss(_) => inspection.deadline_misses += 1,
            RecordEntry::Dropped(d) => {
                inspection.dropped_entries = inspection.dropped_entries.max(d.total_dropped);
            }
            RecordEntry::End(end) => {
                inspection.reached_goal = Some(end.reached_goal);
                inspection.trajectory_hash = Some(end.trajectory_hash.clone());
                inspection.dropped_entries = inspection.dropped_entries.max(end.dropped_entries);
            }
        }
    }
    if let Some((first, last)) = inspection.tick_range {
        inspection.duration_s = (last - first + 1) as f64 * TICK_SECONDS;
    }
    let closed = record.ending.is_complete();
    inspection.complete = closed && inspection.gaps.is_empty();
    let mut ending = if closed && inspection.gaps.is_empty() {
        "complete".to_owned()
    } else if closed {
        "closed by its run, but ticks are missing".to_owned()
    } else {
        record.ending.to_string()
    };
    if !inspection.gaps.is_empty() {
        let gaps: Vec<String> = inspection
            .gaps
            .iter()
            .map(|&(a, b)| {
                if a == b {
                    a.to_string()
                } else {
                    format!("{a}..={b}")
                }
            })
            .collect();
        ending.push_str(&format!(
            "; {} ticks missing: {}",
            inspection.missing_ticks,
            gaps.join(", ")
        ));
    }
    inspection.ending = ending;
    inspection
}
