//! Export of a record to MCAP, the log format of robotics viewers (Foxglove), through the
//! Foxglove SDK's MCAP writer: the channels of [`super::view`] (well-known `foxglove.*` schemas
//! for the scene, transforms, pose, scan and log; protobuf schemas derived from our structs for
//! the plottable PF, TF, F*, G* and command), zstd-compressed chunks, and the scenario as
//! metadata (`scenario`: name, spec, method, seed, mode, start time) and as two attachments (the
//! scenario's TOML and its drawing).
//!
//! Every message's log time is its tick on the run's real time line: the wall clock of tick 0
//! from the record header plus tick × the tick period. F* and G* are not in the record: the export
//! composes every tick again, as replay does, and takes them from the composer.

use super::entry::ProcessRole;
use super::reader::Record;
use super::replay::Recomposer;
use super::view::{self, DeadlineMiss, FoxgloveView, MissionEvent, Restart, TickView};
use super::wire::{RecordEntry, RecordHeader, TickRecord};
use foxglove::{Context, McapAttachment, McapCompression, McapWriteOptions};
use frames::{LandmarkId, MissionEventKind, PotentialFrame};
use mission::mission::MissionState;
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::io::{Seek, Write};

/// The topic prefix of the module channels: `/modules/avoid`, ...
pub const TOPIC_PREFIX_MODULES: &str = view::topics::MODULES_PREFIX;

/// MCAP chunks are compressed in pieces of this size before compression (1 MiB).
const CHUNK_BYTES: u64 = 1 << 20;

/// Why an export failed.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The Foxglove MCAP writer failed (it does the output's I/O).
    #[error("writing mcap: {0}")]
    Foxglove(#[from] foxglove::FoxgloveError),
    /// The record's header cannot rebuild the composer that recomputes F* and G*.
    #[error("composing the record again: {0}")]
    Record(#[from] super::format::RecordError),
}

/// What an export wrote.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ExportStats {
    /// Ticks exported.
    pub ticks: u64,
    /// Log lines (events, restarts, deadline misses, unsafe commands).
    pub log_lines: u64,
    /// The topics the export may have ([`topics_for`]).
    pub topics: Vec<String>,
}

/// The topics an export of `record` may have: the fixed ones, then one per module slot that has
/// a frame in some tick. A channel is written to the file with its first message, so a run
/// without restarts has no `/restarts` channel.
pub fn topics_for(record: &Record) -> Vec<String> {
    let mut seen = [false; 256];
    for tick in record.ticks() {
        note_modules(&mut seen, tick);
    }
    topics_with(&seen)
}

/// Notes the module slots of `tick`'s frames in `seen`.
fn note_modules(seen: &mut [bool; 256], tick: &TickRecord) {
    for frame in &tick.frames {
        seen[usize::from(frame.module)] = true;
    }
}

/// The fixed topics, then one per module slot `seen`.
fn topics_with(seen: &[bool; 256]) -> Vec<String> {
    use view::topics::*;
    let mut topics: Vec<String> = [
        SCENE,
        TF,
        POSE,
        SCAN,
        COMMAND_ARROW,
        LOG,
        COMPOSER,
        COMMAND,
        ACTIVE_SET,
        SENSORS,
        GROUND_TRUTH,
        EVENTS,
        RESTARTS,
        MISSES,
    ]
    .map(str::to_owned)
    .to_vec();
    for slot in (0..=u8::MAX).filter(|&slot| seen[usize::from(slot)]) {
        topics.push(view::module_topic(frames::ModuleId(slot)));
    }
    topics
}

/// Writes `record` as MCAP to `out`.
pub fn export_mcap<W: Write + Seek + Send + 'static>(
    record: &Record,
    out: W,
) -> Result<(ExportStats, W), ExportError> {
    let mut export = McapExport::new(record.format_version, &record.header, out)?;
    for entry in &record.entries {
        export.entry(entry)?;
    }
    export.finish()
}

/// [`export_mcap`] one entry at a time, for a record read as a stream: [`Self::new`] writes the
/// metadata, attachments and scene, [`Self::entry`] each entry in order (a tick composed again
/// for F* and G*), [`Self::finish`] closes the file. It holds a composer, the scene and the MCAP
/// writer's chunk, whatever the record's length.
pub struct McapExport<W: Write + Seek + Send + 'static> {
    context: std::sync::Arc<Context>,
    mcap: foxglove::McapWriterHandle<W>,
    view: FoxgloveView,
    recomposer: Recomposer,
    stats: ExportStats,
    /// The path in force (the scene's at the start, then each event's).
    path: Vec<u8>,
    /// The newest tick exported, where a note of drops belongs on the time line.
    last_tick: u64,
    /// The module slots with a frame in some tick.
    seen: [bool; 256],
}

impl<W: Write + Seek + Send + 'static> std::fmt::Debug for McapExport<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapExport")
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

impl<W: Write + Seek + Send + 'static> McapExport<W> {
    /// Starts the export of a record of `format_version` with `header` to `out`: refused
    /// before anything is written when the header's composer cannot be built.
    pub fn new(format_version: u16, header: &RecordHeader, out: W) -> Result<Self, ExportError> {
        let recomposer = Recomposer::new(header)?;
        let context = Context::new();
        let options = McapWriteOptions::new()
            .compression(Some(McapCompression::Zstd))
            .chunk_size(Some(CHUNK_BYTES))
            .library(format!("pfnav {}", env!("CARGO_PKG_VERSION")));
        let mcap = context.mcap_writer_with_options(options).create(out)?;
        let start = header.start_unix_ns;
        let metadata: BTreeMap<String, String> = [
            ("scenario", header.scenario_name.clone()),
            ("scenario_spec", header.scenario_spec.clone()),
            ("method", header.method.clone()),
            ("seed", header.seed.to_string()),
            ("mode", header.mode.name().to_owned()),
            ("directions", header.directions.to_string()),
            ("start_unix_ns", start.to_string()),
            ("pfnav_version", header.pfnav_version.clone()),
            ("record_format", format_version.to_string()),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_owned(), v))
        .collect();
        mcap.write_metadata("scenario", metadata)?;
        for (name, media_type, text) in [
            ("scenario.toml", "application/toml", &header.source.toml),
            ("drawing.txt", "text/plain", &header.source.drawing),
        ] {
            mcap.attach(&McapAttachment {
                log_time: start,
                create_time: start,
                name: name.to_owned(),
                media_type: media_type.to_owned(),
                data: Cow::Borrowed(text.as_bytes()),
            })?;
        }
        let mut view = FoxgloveView::new(&context, start, header.tick_period());
        view.scene(&header.scene, 0);
        Ok(Self {
            context,
            mcap,
            view,
            recomposer,
            stats: ExportStats::default(),
            path: header.scene.path.clone(),
            last_tick: 0,
            seen: [false; 256],
        })
    }

    /// Exports the next entry of the record.
    pub fn entry(&mut self, entry: &RecordEntry) -> Result<(), ExportError> {
        let view = &mut self.view;
        let stats = &mut self.stats;
        match entry {
            RecordEntry::Tick(t) => {
                // F* and G* come from composing the tick again, as replay does.
                self.recomposer.entry(entry, |tick, composer, _| {
                    let composition = composer.composition();
                    export_tick(
                        view,
                        tick,
                        Some(composition.composed()),
                        composition.speed_cap(),
                    );
                });
                note_modules(&mut self.seen, t);
                self.last_tick = t.tick;
                stats.ticks += 1;
            }
            RecordEntry::Event(e) => {
                let state = |code: u8| {
                    MissionState::from_code(code)
                        .map_or_else(|| format!("state {code}"), |s| s.name().to_owned())
                };
                let changed = e.path != self.path;
                self.path.clone_from(&e.path);
                view.event(
                    &MissionEvent {
                        tick: e.tick,
                        event: MissionEventKind::from_code(e.kind)
                            .map_or_else(|| format!("event {}", e.kind), |k| k.name().to_owned()),
                        landmark: LandmarkId(e.landmark).to_string(),
                        from: state(e.from_state),
                        to: state(e.to_state),
                        path: e
                            .path
                            .iter()
                            .map(|&id| LandmarkId(id).to_string())
                            .collect::<Vec<_>>()
                            .join(" "),
                    },
                    &e.path,
                    changed,
                );
                stats.log_lines += 1;
            }
            RecordEntry::Restart(r) => {
                // A composer restart starts a fresh composer for the ticks after it.
                self.recomposer.entry(entry, |_, _, _| {});
                view.restart(&Restart {
                    tick: r.tick,
                    process: r.process.name(),
                    generation: r.generation,
                });
                stats.log_lines += 1;
            }
            RecordEntry::DeadlineMiss(m) => {
                view.deadline_miss(&DeadlineMiss {
                    tick: m.tick,
                    process: m.process.name(),
                    lateness_ms: m.lateness_ns as f64 / 1e6,
                    skipped_periods: m.skipped_periods,
                });
                stats.log_lines += 1;
            }
            RecordEntry::Dropped(d) => {
                view.log(
                    foxglove::messages::log::Level::Warning,
                    ProcessRole::Recorder.name().as_str(),
                    &format!("the recorder dropped entries: {} so far", d.total_dropped),
                    self.last_tick,
                );
            }
            RecordEntry::End(end) => {
                let tick = end.steps.saturating_sub(1);
                view.log(
                    foxglove::messages::log::Level::Info,
                    "mission",
                    &format!(
                        "end of the run: goal {}, {} steps ({:.1} s), {} collisions",
                        if end.reached_goal {
                            "reached"
                        } else {
                            "not reached"
                        },
                        end.steps,
                        view.tick_period().ticks_seconds(end.steps),
                        end.collisions
                    ),
                    tick,
                );
            }
        }
        Ok(())
    }

    /// Closes the MCAP file (its summary and indexes) and hands back the writer.
    pub fn finish(self) -> Result<(ExportStats, W), ExportError> {
        let Self {
            context,
            mcap,
            view,
            mut stats,
            seen,
            ..
        } = self;
        drop(view);
        let out = mcap.close()?;
        drop(context);
        stats.topics = topics_with(&seen);
        Ok((stats, out))
    }
}

fn export_tick(view: &mut FoxgloveView, t: &TickRecord, f_star: Option<&[f64]>, g: Option<&[f64]>) {
    let frames: Vec<PotentialFrame> = t.frames.iter().map(|f| f.to_frame()).collect();
    let sensors = t.sensors.as_ref().map(|s| s.to_frame());
    let pose = t.pose.as_ref().map(|p| p.to_frame());
    let command = t.command.to_frame();
    let active = t.active.to_frame();
    view.tick(&TickView {
        tick: t.tick,
        pose: pose.as_ref(),
        sensors: sensors.as_ref(),
        frames: &frames,
        composed: f_star,
        speed_cap: g,
        command: &command,
        active: &active,
    });
}
