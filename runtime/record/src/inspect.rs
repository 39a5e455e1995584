//! A record's summary: what was run, for how long, and what happened (restarts, active-set
//! switches, deadline misses, events, drops, whether the record is whole).

use super::format::RecordError;
use super::reader::{Ending, Reader, Record};
use super::wire::{MissionEventRecord, RecordEntry, RecordHeader};
use frames::{MissionEventKind, Tick, TickPeriod};
use mission::mission::MissionState;
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::BufRead;

/// The most events and gaps an inspection lists (each counted in full): a real run has tens of
/// events, and a crafted record of nothing but events or gaps must not make the summary grow
/// with the file.
pub const MAX_LISTED: usize = 10_000;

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
    /// The tick period, ms.
    pub tick_ms: f64,
    /// Tick entries recorded.
    pub ticks: u64,
    /// The first and last tick recorded.
    pub tick_range: Option<(Tick, Tick)>,
    /// Robot time covered, s: (last - first + 1) ticks of the tick period.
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
    /// Mission events, in order (the first [`MAX_LISTED`]).
    pub events: Vec<InspectedEvent>,
    /// Mission events in all, listed or not.
    pub event_count: u64,
    /// Whether the run reached its goal; `None` when the record has no end entry.
    pub reached_goal: Option<bool>,
    /// The run's trajectory hash from the end entry.
    pub trajectory_hash: Option<String>,
    /// Runs of ticks missing between the first and the last tick recorded, each as
    /// (first missing, last missing). A tick recorded again (a restarted composer composing the
    /// tick its predecessor had composed) is no gap. The first [`MAX_LISTED`].
    pub gaps: Vec<(Tick, Tick)>,
    /// Gaps in all, listed or not.
    pub gap_count: u64,
    /// Ticks missing in all.
    pub missing_ticks: u64,
    /// Whether the record is complete: the run closed it and its ticks are contiguous from 0.
    pub complete: bool,
    /// `complete`, or how the record was cut, and which ticks are missing.
    pub ending: String,
}

/// Summarises `record`.
pub fn inspect(record: &Record) -> Inspection {
    let mut inspector = Inspector::new(record.format_version, &record.header);
    for entry in &record.entries {
        inspector.entry(entry);
    }
    inspector.finish(record.ending)
}

/// Summarises the record `reader` reads, entry by entry: what it holds is the summary, not the
/// record.
pub fn inspect_reader<R: BufRead>(mut reader: Reader<R>) -> Result<Inspection, RecordError> {
    let mut inspector = Inspector::new(reader.format_version(), reader.header());
    while let Some(entry) = reader.next_entry()? {
        inspector.entry(&entry);
    }
    Ok(inspector.finish(reader.ending().expect("set when next_entry returns None")))
}

/// A record's summary made one entry at a time: [`Self::entry`] for each, in order, then
/// [`Self::finish`].
#[derive(Debug)]
pub struct Inspector {
    inspection: Inspection,
    period: TickPeriod,
    last_epoch: Option<u64>,
    newest: Option<Tick>,
}

impl Inspector {
    /// Starts the summary of a record of `format_version` with `header`.
    pub fn new(format_version: u16, header: &RecordHeader) -> Self {
        let h = header;
        let period = h.tick_period();
        Self {
            period,
            inspection: Inspection {
                format_version,
                pfnav_version: h.pfnav_version.clone(),
                scenario: h.scenario_name.clone(),
                scenario_spec: h.scenario_spec.clone(),
                method: h.method.clone(),
                seed: h.seed,
                mode: h.mode.name(),
                directions: h.directions,
                tick_ms: period.ms(),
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
                event_count: 0,
                reached_goal: None,
                trajectory_hash: None,
                gaps: Vec::new(),
                gap_count: 0,
                missing_ticks: 0,
                complete: false,
                ending: String::new(),
            },
            last_epoch: None,
            newest: None,
        }
    }

    /// Takes the next entry of the record.
    pub fn entry(&mut self, entry: &RecordEntry) {
        let inspection = &mut self.inspection;
        match entry {
            RecordEntry::Tick(t) => {
                inspection.ticks += 1;
                let expected = self.newest.map_or(0, |n| n + 1);
                if t.tick > expected {
                    inspection.gap_count += 1;
                    if inspection.gaps.len() < MAX_LISTED {
                        inspection.gaps.push((expected, t.tick - 1));
                    }
                    inspection.missing_ticks += t.tick - expected;
                }
                self.newest = Some(self.newest.map_or(t.tick, |n| n.max(t.tick)));
                inspection.tick_range = Some(match inspection.tick_range {
                    None => (t.tick, t.tick),
                    Some((first, last)) => (first.min(t.tick), last.max(t.tick)),
                });
                if self.last_epoch.is_some_and(|epoch| epoch != t.active.epoch) {
                    inspection.switches += 1;
                }
                self.last_epoch = Some(t.active.epoch);
                inspection.stale_ticks += u64::from(t.command.stale != 0);
                inspection.fail_safe_ticks += u64::from(t.command.fail_safe != 0);
            }
            RecordEntry::Event(e) => {
                inspection.event_count += 1;
                if inspection.events.len() < MAX_LISTED {
                    inspection.events.push(InspectedEvent::from(e));
                }
            }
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

    /// The summary, once every entry is taken and the record ended as `ending` says.
    pub fn finish(self, ending: Ending) -> Inspection {
        let mut inspection = self.inspection;
        if let Some((first, last)) = inspection.tick_range {
            inspection.duration_s = self.period.ticks_seconds(last - first + 1);
        }
        let closed = ending.is_complete();
        let no_gaps = inspection.gap_count == 0;
        inspection.complete = closed && no_gaps;
        let mut text = if closed && no_gaps {
            "complete".to_owned()
        } else if closed {
            "closed by its run, but ticks are missing".to_owned()
        } else {
            ending.to_string()
        };
        if !no_gaps {
            let mut gaps: Vec<String> = inspection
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
            let unlisted = inspection.gap_count - inspection.gaps.len() as u64;
            if unlisted > 0 {
                gaps.push(format!("and {unlisted} more gaps"));
            }
            text.push_str(&format!(
                "; {} ticks missing: {}",
                inspection.missing_ticks,
                gaps.join(", ")
            ));
        }
        inspection.ending = text;
        inspection
    }
}
