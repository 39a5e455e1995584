//! Run records: every tick of a run, as the composer saw it, in an append-only file that
//! `pfnav replay` re-composes bit for bit, `pfnav inspect` summarises and `pfnav export` turns
//! into MCAP for Foxglove ([`view`]: the same channels the live bridge serves). The format,
//! reader, replay, inspection, view and export know no clock and no iceoryx2: a record replays
//! from its bytes alone. The recorder's writer thread is the only thread the crate starts, and
//! the loop's side of it ([`Recorder::push`]) never allocates, locks or blocks.
//!
//! # The file format (version 3)
//!
//! ```text
//! "PFNAVREC"              8 bytes of magic
//! format version          u16, little-endian (FORMAT_VERSION); read before anything else, so a
//!                         newer file is refused by version and never misread
//! header frame            a RecordHeader: scenario spec and name, method, seed, grid size, mode,
//!                         the composer configuration and staleness policies, the wall clock of
//!                         tick 0, the scene (walls, obstacles, landmarks) and the scenario's text
//! entry frame ...         one RecordEntry each: Tick, Event, Restart, DeadlineMiss, Dropped
//! end frame               RecordEntry::End, written when the run closes its record
//! ```
//!
//! Every frame is one `Sealed { body, crc32 }` value, COBS-encoded by postcard
//! (`to_stdvec_cobs`) and so terminated by the only zero byte it contains; `body` is the
//! postcard encoding of the header or entry and `crc32` its checksum (CRC-32/ISO-HDLC). A reader
//! therefore finds each frame's end without decoding it: a record cut at any byte (a crash, a
//! kill) is read up to its last whole entry, and the bytes of the cut one are reported, never
//! misread. A frame whose checksum or encoding is wrong is corruption: the record is refused.
//! A frame is at most [`MAX_HEADER_BYTES`] (the header) or [`MAX_FRAME_BYTES`] (an entry): the
//! writer refuses a longer one, and a reader, which holds one frame at a time ([`Reader`], over
//! any `BufRead`), calls a longer one corruption. [`Reader::open`] refuses what is not a regular
//! file (a FIFO, `/dev/zero`) before opening it.
//! A record without its end frame was cut short; one with data after its end frame is corrupt.
//!
//! Postcard's wire format is frozen (1.x), so a record of a given version means the same bytes forever.
//! Any change to [`RecordHeader`] or [`RecordEntry`] bumps [`FORMAT_VERSION`].
//!
//! # Where the work happens
//!
//! In process: [`EngineRecording`] copies each tick of the engine into the [`Recorder`]'s
//! preallocated lock-free queue ([`Recorder::push`] never allocates, locks or blocks; a full
//! queue counts a drop), and a writer thread converts entries to their serde form
//! ([`TickRecord`] and friends), encodes and writes them. In a process run the composer records
//! nothing: it publishes what it composed, and the launch crate's recorder process writes the
//! same entries with a [`RecordWriter`] (continuing a cut record with [`open_append`]).
//!
//! The [`view`] module turns a run into Foxglove's channels, for [`export_mcap`] and for the
//! live bridge.
//!
//! # Examples
//!
//! ```
//! use record::{EndRecord, Record, RecordEntry, RecordHeader, RecordWriter};
//!
//! let header = RecordHeader::example();
//! let mut writer = RecordWriter::new(Vec::new(), &header).unwrap();
//! let bytes = writer.finish(EndRecord::default()).unwrap();
//! let record = Record::from_bytes(&bytes).unwrap();
//! assert_eq!(record.header, header);
//! assert!(record.ending.is_complete());
//! assert!(matches!(record.entries.last(), Some(RecordEntry::End(_))));
//! ```

mod entry;
mod export;
mod format;
mod inspect;
mod reader;
mod recorder;
mod replay;
mod tap;
pub mod view;
mod wire;

#[cfg(test)]
mod tests;

pub use entry::{DeadlineMissEntry, Entry, EventEntry, ProcessRole, RestartEntry, TickEntry};
pub use export::{
    ExportError, ExportStats, McapExport, TOPIC_PREFIX_MODULES, export_mcap, topics_for,
};
pub use format::{
    CorruptReason, FORMAT_VERSION, MAGIC, MAX_FRAME_BYTES, MAX_HEADER_BYTES, RecordError,
    RecordWriter, encode_frame,
};
pub use inspect::{Inspection, Inspector, MAX_LISTED, inspect, inspect_reader};
pub use reader::{Ending, Reader, Record, open_file};
pub use recorder::{Recorder, RecorderStats, open_append};
pub use replay::{Mismatch, Recomposed, Recomposer, ReplayReport, Replayer, recompose, replay};
pub use tap::{EngineRecording, header_for, scene_of, source_of};
pub use wire::{
    ActiveSetRecord, CommandRecord, ComposerRecord, DeadlineMissRecord, DefuzzRecord, DropRecord,
    EndRecord, FrameRecord, LandmarkRecord, MeanRecord, MethodRecord, MissionEventRecord,
    ObstacleRecord, PolicyRecord, PoseRecord, RecordEntry, RecordHeader, RecordMode, RestartRecord,
    ScenarioSourceRecord, SceneRecord, SensorRecord, TickRecord, TickSpares, WallRecord,
};
