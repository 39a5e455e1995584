//! Replay: compose every recorded tick again with a fresh `TickComposer` built from the header,
//! from the frames and active set the composer held, and compare each command with the
//! recorded one bit for bit.
//!
//! Offering the recorded frames and the active set in force reproduces the composer's state
//! exactly: the frames are the latest it kept (each offer is accepted again), and the set in
//! force is put in force at once (its effective tick has come). The command's generation and
//! stamp are written by the process after composing, so they are taken from the record; every
//! other field, the composer's sequence number included, must match. Ticks the recorder dropped
//! are composed and discarded, so the sequence stays aligned. A composer restart starts a fresh
//! composer, as the restarted process did.

use super::entry::ProcessRole;
use super::format::RecordError;
use super::reader::Record;
use super::wire::{CommandRecord, RecordEntry, RecordHeader, TickRecord};
use composer::{ComposerConfig, StalenessPolicy, TickComposer};
use frames::{DirectionGrid, MAX_MODULES, MotorCommand, Tick, TickPeriod};
use serde::Serialize;

/// The longest run of dropped ticks replay steps over: a day of 50 ms ticks.
const MAX_GAP_TICKS: u64 = 24 * 3600 * 20;

/// The first tick whose replayed command differs from the recorded one.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Mismatch {
    /// The tick.
    pub tick: Tick,
    /// The fields that differ.
    pub fields: Vec<&'static str>,
    /// The command in the record.
    pub recorded: CommandRecord,
    /// The command composed again.
    pub replayed: CommandRecord,
}

/// What a replay found. The names of the serialised fields are an interface.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReplayReport {
    /// Ticks composed again.
    pub ticks: u64,
    /// Ticks whose command differs from the record.
    pub mismatches: u64,
    /// The first of them.
    pub first_mismatch: Option<Mismatch>,
    /// Ticks composed and discarded to step over entries the recorder dropped.
    pub skipped_ticks: u64,
    /// Composer restarts replayed.
    pub composer_restarts: u64,
}

/// What a composer is made of: its configuration, grid and staleness policies.
type ComposerParts = (
    ComposerConfig,
    DirectionGrid,
    [StalenessPolicy; MAX_MODULES],
);

/// The composer a record's header describes, as its parts (for [`TickComposer::new`]).
fn composer_for(header: &RecordHeader) -> Result<ComposerParts, RecordError> {
    let grid = DirectionGrid::new(header.directions as usize)
        .map_err(|error| RecordError::InvalidHeader(format!("directions: {error}")))?;
    let config = header.composer.to_config();
    config
        .validate()
        .map_err(|error| RecordError::InvalidHeader(format!("composer: {error}")))?;
    Ok((config, grid, header.policies()))
}

/// Composes every tick of `record` again and compares the commands.
pub fn replay(record: &Record) -> Result<ReplayReport, RecordError> {
    let mut replayer = Replayer::new(&record.header)?;
    for entry in &record.entries {
        replayer.entry(entry);
    }
    Ok(replayer.finish())
}

/// [`replay`] one entry at a time, for a record read as a stream: [`Self::entry`] for each, in
/// order, then [`Self::finish`]. Holds one composer and the report, whatever the record's length.
#[derive(Debug)]
pub struct Replayer {
    recomposer: Recomposer,
    report: ReplayReport,
}

impl Replayer {
    /// A replay of a record with `header`; refused when the header's composer cannot be built.
    pub fn new(header: &RecordHeader) -> Result<Self, RecordError> {
        Ok(Self {
            recomposer: Recomposer::new(header)?,
            report: ReplayReport {
                ticks: 0,
                mismatches: 0,
                first_mismatch: None,
                skipped_ticks: 0,
                composer_restarts: 0,
            },
        })
    }

    /// Takes the next entry of the record: a tick is composed again and compared.
    pub fn entry(&mut self, entry: &RecordEntry) {
        let report = &mut self.report;
        self.recomposer.entry(entry, |tick, _, replayed| {
            let replayed = CommandRecord::from(replayed);
            let fields = tick.command.differing_fields(&replayed);
            report.ticks += 1;
            if !fields.is_empty() {
                report.mismatches += 1;
                report.first_mismatch.get_or_insert(Mismatch {
                    tick: tick.tick,
                    fields,
                    recorded: tick.command,
                    replayed,
                });
            }
        });
    }

    /// The report, once every entry is taken.
    pub fn finish(self) -> ReplayReport {
        let counts = self.recomposer.counts();
        ReplayReport {
            skipped_ticks: counts.skipped_ticks,
            composer_restarts: counts.composer_restarts,
            ..self.report
        }
    }
}

/// What [`recompose`] stepped over.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Recomposed {
    /// Ticks composed and discarded to step over dropped entries.
    pub skipped_ticks: u64,
    /// Composer restarts replayed.
    pub composer_restarts: u64,
}

/// Composes every tick of `record` again, calling `each` with the recorded tick, the composer
/// just after composing it (its `composition()` holds F* and G*) and the command it composed.
pub fn recompose(
    record: &Record,
    mut each: impl FnMut(&TickRecord, &TickComposer, &MotorCommand),
) -> Result<Recomposed, RecordError> {
    let mut recomposer = Recomposer::new(&record.header)?;
    for entry in &record.entries {
        recomposer.entry(entry, &mut each);
    }
    Ok(recomposer.counts())
}

/// The composer of `parts` at `period`, as a composer process starts.
fn fresh_composer((config, grid, policies): ComposerParts, period: TickPeriod) -> TickComposer {
    let mut composer = TickComposer::new(config, grid, policies);
    composer.set_tick_period(period);
    composer
}

/// [`recompose`] one entry at a time: [`Self::entry`] for each entry of the record, in order.
#[derive(Debug)]
pub struct Recomposer {
    /// What a restarted composer is made of (not the header: it may hold megabytes of text).
    parts: ComposerParts,
    period: TickPeriod,
    composer: TickComposer,
    counts: Recomposed,
}

impl Recomposer {
    /// Starts with the composer `header` describes; refused when it cannot be built.
    pub fn new(header: &RecordHeader) -> Result<Self, RecordError> {
        let parts = composer_for(header)?;
        let period = header.tick_period();
        Ok(Self {
            parts,
            period,
            composer: fresh_composer(parts, period),
            counts: Recomposed::default(),
        })
    }

    /// Takes the next entry: a tick is composed again and handed to `each` (see [`recompose`]);
    /// a composer restart starts a fresh composer.
    pub fn entry(
        &mut self,
        entry: &RecordEntry,
        mut each: impl FnMut(&TickRecord, &TickComposer, &MotorCommand),
    ) {
        let composer = &mut self.composer;
        match entry {
            RecordEntry::Tick(tick) => {
                let behind = tick
                    .command
                    .header
                    .sequence
                    .saturating_sub(composer.counters().ticks);
                // A gap beyond any run's length is not a drop: let the mismatch show it.
                for _ in 0..if behind <= MAX_GAP_TICKS { behind } else { 0 } {
                    composer.compose(tick.tick, tick.now_ns);
                    self.counts.skipped_ticks += 1;
                }
                for frame in &tick.frames {
                    composer.offer(&frame.to_frame());
                }
                composer.offer_active_set(&tick.active.to_frame());
                let mut command = composer.compose(tick.tick, tick.now_ns);
                command.header.generation = tick.command.header.generation;
                command.header.stamp_ns = tick.command.header.stamp_ns;
                each(tick, composer, &command);
            }
            RecordEntry::Restart(restart) if restart.process == ProcessRole::Composer => {
                *composer = fresh_composer(self.parts, self.period);
                self.counts.composer_restarts += 1;
            }
            _ => {}
        }
    }

    /// What it stepped over so far.
    pub fn counts(&self) -> Recomposed {
        self.counts
    }
}
