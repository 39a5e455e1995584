//! The bytes of a record: the magic, the version, and sealed COBS frames (see the module doc of
//! [`super`]); the synchronous [`RecordWriter`] and the errors of reading and writing.

use super::entry::Entry;
use super::wire::{
    EndRecord, MissionEventRecord, RecordEntry, RecordHeader, TickRecord, TickSpares,
};
use serde::{Deserialize, Serialize};
use std::io::Write;

/// The first 8 bytes of every record.
pub const MAGIC: [u8; 8] = *b"PFNAVREC";

/// The format version this build writes and the only one it reads. Version 2 added the motor
/// velocities to the sensor record; version 3 the wall clock of tick 0, the scene (walls,
/// obstacles, landmarks) and the scenario's text to the header, the unsafe-command count to the
/// pose, the path after each event, and the recorder and bridge processes; version 4 the longest
/// stall to the pose; version 5 the bridge between hosts as a process (`ProcessRole::Bridge`,
/// the Foxglove bridge now `ProcessRole::Foxglove`); version 6 the ROS 2 bridge as a process
/// (`ProcessRole::Ros2`); version 7 the tick period to the header (`tick_ns`).
pub const FORMAT_VERSION: u16 = 7;

/// The largest entry frame a reader accepts and a writer writes, bytes (1 MiB). The largest
/// entry is a tick of [`frames::MAX_DIRECTIONS`] (64) directions and [`frames::MAX_MODULES`] (32)
/// module frames, each with its PF and TF: 34 KiB (34,537 bytes, `tests/streaming.rs`); every
/// other entry is smaller. Thirty times that is room for any entry this format has, and a
/// reader holds at most this much of a file at a time whatever the file holds: a frame without
/// its end within it is corruption, not an entry.
pub const MAX_FRAME_BYTES: usize = 1 << 20;

/// The largest header frame a reader accepts and a writer writes, bytes (16 MiB). The header
/// holds the scenario's text (a file of at most `map::bounds::MAX_FILE_BYTES`, 1 MiB), its
/// drawing as parsed (at most 1000 × 1000 cells: a few MiB at most) and the scene (the
/// corridors' walls, collinear pieces merged, at most 200 obstacles and 36 landmarks: 33 bytes
/// a wall, kilobytes for a drawing of corridors), so it can outgrow an entry's limit. 16 MiB is
/// room for the largest scenario file and drawing with a scene of a quarter of a million walls,
/// and still bounds what a reader holds; the writer refuses a larger header (a record it could
/// not read back) when the record is created.
pub const MAX_HEADER_BYTES: usize = 16 << 20;

/// Bytes before the header frame: the magic and the version.
pub(super) const PREAMBLE_BYTES: usize = MAGIC.len() + 2;

/// One frame's content before COBS: the postcard body and its checksum.
#[derive(Serialize, Deserialize)]
struct Sealed {
    body: Vec<u8>,
    crc32: u32,
}

/// [`Sealed`] with its body borrowed, for encoding without a copy: serde writes a slice of
/// bytes as it writes a `Vec<u8>` (a sequence), so the bytes are the same.
#[derive(Serialize)]
struct SealedRef<'a> {
    body: &'a [u8],
    crc32: u32,
}

/// The buffers a writer encodes its frames in, kept from frame to frame so that encoding
/// allocates only while they grow (to the largest frame written so far).
#[derive(Debug, Default)]
struct EncodeBuffers {
    body: Vec<u8>,
    frame: Vec<u8>,
}

/// The size a writer's encode buffers start at: more than the largest tick entry (every module
/// slot's frame at every direction, 8 × 2 × 64 values of 8 bytes, and the sensors), so that a
/// writer's first entries allocate nothing either.
const WRITER_BUFFER_BYTES: usize = 16 * 1024;

impl EncodeBuffers {
    /// Buffers of [`WRITER_BUFFER_BYTES`] each.
    fn for_writer() -> Self {
        Self {
            body: vec![0; WRITER_BUFFER_BYTES],
            frame: vec![0; WRITER_BUFFER_BYTES],
        }
    }

    /// The bytes of one frame holding `value` (see [`encode_frame`]). [`decode_frame`] refuses
    /// a frame that is not the canonical encoding of its `Sealed`, so a record written this way
    /// and read back checks that `SealedRef` encodes as `Sealed` does.
    fn encode<T: Serialize>(&mut self, value: &T) -> Result<&[u8], RecordError> {
        let body_len = encode_into(&mut self.body, |buf| postcard::to_slice(value, buf))?;
        let body = &self.body[..body_len];
        let sealed = SealedRef {
            body,
            crc32: crc32fast::hash(body),
        };
        let frame_len = encode_into(&mut self.frame, |buf| postcard::to_slice_cobs(&sealed, buf))?;
        Ok(&self.frame[..frame_len])
    }
}

/// Runs `encode` on `buf` (grown, doubling, while it reports it full); the length written.
fn encode_into(
    buf: &mut Vec<u8>,
    mut encode: impl FnMut(&mut [u8]) -> postcard::Result<&mut [u8]>,
) -> Result<usize, RecordError> {
    if buf.is_empty() {
        buf.resize(4096, 0);
    }
    loop {
        match encode(buf) {
            Ok(written) => return Ok(written.len()),
            Err(postcard::Error::SerializeBufferFull) => {
                let len = buf.len() * 2;
                buf.resize(len, 0);
            }
            Err(error) => return Err(RecordError::Encode(error)),
        }
    }
}

/// Why a frame of a record is corrupt.
#[derive(Debug, thiserror::Error)]
pub enum CorruptReason {
    /// The COBS framing or the seal around the body does not decode.
    #[error("bad framing")]
    Framing,
    /// The body does not match its checksum.
    #[error("checksum mismatch (stored {stored:08x}, computed {computed:08x})")]
    Checksum {
        /// The checksum stored in the frame.
        stored: u32,
        /// The checksum of the body read.
        computed: u32,
    },
    /// The body passes its checksum but is not a valid entry of this format version.
    #[error("the entry does not decode: {0}")]
    Decode(postcard::Error),
    /// The body has bytes left after the entry.
    #[error("{0} bytes follow the entry inside its frame")]
    TrailingBytes(usize),
    /// No frame end within `limit` bytes ([`MAX_FRAME_BYTES`] for an entry,
    /// [`MAX_HEADER_BYTES`] for the header): the reader stops there rather than hold more.
    #[error("no frame end within {limit} bytes: a frame of this format is at most {limit} bytes")]
    TooLong {
        /// The limit, bytes.
        limit: usize,
    },
    /// The seal says its body is longer than the whole frame (its postcard length prefix):
    /// the length is corrupt.
    #[error("the frame claims a body of {claimed} bytes but is {frame_bytes} bytes long")]
    ClaimedTooLong {
        /// The body length the frame claims, bytes.
        claimed: u64,
        /// The frame's length, bytes, zero terminator included.
        frame_bytes: usize,
    },
    /// Bytes follow the end entry.
    #[error("data follows the end entry")]
    AfterEnd,
}

/// Why a record could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The bytes do not start with [`MAGIC`]: not a pfnav record.
    #[error("not a pfnav record (it does not start with the magic bytes \"PFNAVREC\")")]
    Foreign,
    /// The record ends before its header is whole: nothing in it can be read.
    #[error("the record is cut short inside its header ({bytes} bytes in all)")]
    CutHeader {
        /// The record's length, bytes.
        bytes: u64,
    },
    /// The record is of a format version newer than this build reads.
    #[error(
        "record format version {found} is newer than this pfnav reads (up to {FORMAT_VERSION}): \
         read it with a newer pfnav"
    )]
    NewerVersion {
        /// The version in the file.
        found: u16,
    },
    /// The record is of an older format version, whose entries this build cannot decode.
    #[error(
        "record format version {found} is older than this pfnav reads ({FORMAT_VERSION}): \
         record the run again, or read it with the pfnav that wrote it"
    )]
    OlderVersion {
        /// The version in the file.
        found: u16,
    },
    /// The record says it is of version 0, which never existed.
    #[error("record format version 0 does not exist: the file is corrupt")]
    VersionZero,
    /// The header frame is corrupt.
    #[error("corrupt record header: {reason}")]
    CorruptHeader {
        /// What is wrong.
        reason: CorruptReason,
    },
    /// An entry frame is corrupt: the record is refused.
    #[error("corrupt record: entry {index} at byte {offset}: {reason}")]
    Corrupt {
        /// The entry's index, 0 for the first after the header.
        index: usize,
        /// Where its frame starts, bytes from the start of the file.
        offset: u64,
        /// What is wrong.
        reason: CorruptReason,
    },
    /// The header names a composer that cannot be built.
    #[error("the record header is unusable: {0}")]
    InvalidHeader(String),
    /// An entry could not be encoded.
    #[error("cannot encode an entry: {0}")]
    Encode(postcard::Error),
    /// The path names something that is not a regular file (a FIFO, a device, a directory, a
    /// socket): refused before it is opened, so that nothing blocks on it or reads it for ever.
    #[error("{} is a {kind}, not a record file", path.display())]
    NotAFile {
        /// The path given.
        path: std::path::PathBuf,
        /// What it is: `FIFO`, `character device`, `block device`, `directory`, `socket`.
        kind: &'static str,
    },
    /// A frame to write is longer than a reader accepts ([`MAX_HEADER_BYTES`],
    /// [`MAX_FRAME_BYTES`]): it is not written, so that the record stays readable.
    #[error("cannot write a {what} of {bytes} bytes: a reader accepts at most {limit}")]
    TooLarge {
        /// `header` or `entry`.
        what: &'static str,
        /// The frame's length, bytes.
        bytes: usize,
        /// The limit, bytes.
        limit: usize,
    },
    /// Reading or writing failed (the operating system's reason, as it says it).
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// The recorder's writer thread died.
    #[error("the record writer thread panicked")]
    WriterPanicked,
    /// The recorder's writer thread failed to write; [`super::Recorder::abort`] gives the cause.
    #[error("the record writer failed to write")]
    WriterFailed,
}

/// The bytes of one frame holding `value`: sealed with its checksum and COBS-framed, ending
/// with its only zero byte.
pub fn encode_frame<T: Serialize>(value: &T) -> Result<Vec<u8>, RecordError> {
    EncodeBuffers::default().encode(value).map(<[u8]>::to_vec)
}

/// Decodes one whole frame (its bytes up to and including its zero) into `T`. `scratch` is
/// reused between calls.
pub(super) fn decode_frame<T: for<'de> Deserialize<'de>>(
    frame: &[u8],
    scratch: &mut Vec<u8>,
) -> Result<T, CorruptReason> {
    if let Some(claimed) = claimed_body_bytes(frame)
        && claimed > frame.len() as u64
    {
        return Err(CorruptReason::ClaimedTooLong {
            claimed,
            frame_bytes: frame.len(),
        });
    }
    scratch.clear();
    scratch.extend_from_slice(frame);
    let sealed: Sealed = postcard::from_bytes_cobs(scratch).map_err(|_| CorruptReason::Framing)?;
    // The frame must be exactly the encoding of what it decodes to: decoding stops after the
    // seal, so without this a frame whose terminator was changed would swallow the next one.
    let canonical = postcard::to_stdvec_cobs(&sealed).map_err(|_| CorruptReason::Framing)?;
    if canonical != frame {
        return Err(CorruptReason::Framing);
    }
    let computed = crc32fast::hash(&sealed.body);
    if computed != sealed.crc32 {
        return Err(CorruptReason::Checksum {
            stored: sealed.crc32,
            computed,
        });
    }
    let (value, rest) = postcard::take_from_bytes(&sealed.body).map_err(CorruptReason::Decode)?;
    if !rest.is_empty() {
        return Err(CorruptReason::TrailingBytes(rest.len()));
    }
    Ok(value)
}

/// The body length a frame's seal claims: the postcard varint (LEB128) in front of the body,
/// read straight from the COBS bytes. A varint of a length other than 0 holds no zero byte, so
/// it lies whole in the frame's first COBS block (the code byte, then that many bytes less one
/// of data); `None` when it does not (a length of 0, or a frame too broken to say).
fn claimed_body_bytes(frame: &[u8]) -> Option<u64> {
    let code = usize::from(*frame.first()?);
    let block = frame.get(1..code.min(frame.len()))?;
    let mut value = 0u64;
    for (i, &byte) in block.iter().take(10).enumerate() {
        value |= u64::from(byte & 0x7f) << (7 * i);
        if byte & 0x80 == 0 {
            return Some(value);
        }
    }
    None
}

/// Refuses a frame longer than a reader accepts.
fn check_length(what: &'static str, frame: &[u8], limit: usize) -> Result<(), RecordError> {
    if frame.len() > limit {
        return Err(RecordError::TooLarge {
            what,
            bytes: frame.len(),
            limit,
        });
    }
    Ok(())
}

/// The preamble: magic and version.
pub(super) fn preamble() -> [u8; PREAMBLE_BYTES] {
    let mut bytes = [0; PREAMBLE_BYTES];
    bytes[..MAGIC.len()].copy_from_slice(&MAGIC);
    bytes[MAGIC.len()..].copy_from_slice(&FORMAT_VERSION.to_le_bytes());
    bytes
}

/// Writes a record synchronously: the preamble and header on creation, then entries, then the
/// end entry. Each entry is written whole with one `write_all`; wrap files in a `BufWriter`.
#[derive(Debug)]
pub struct RecordWriter<W: Write> {
    out: W,
    entries: u64,
    bytes: u64,
    buffers: EncodeBuffers,
    /// The record every tick entry is made into ([`RecordWriter::write_entry`]), its vectors'
    /// memory kept from tick to tick.
    tick_record: Option<Box<TickRecord>>,
    /// The vectors the tick record has no use for at a tick, kept for a later one.
    tick_spares: TickSpares,
    /// The path every event entry is made into, its memory kept from event to event.
    event_path: Vec<u8>,
}

impl<W: Write> RecordWriter<W> {
    /// Starts a record on `out` with `header`.
    pub fn new(mut out: W, header: &RecordHeader) -> Result<Self, RecordError> {
        let header_frame = encode_frame(header)?;
        check_length("header", &header_frame, MAX_HEADER_BYTES)?;
        out.write_all(&preamble())?;
        out.write_all(&header_frame)?;
        Ok(Self {
            out,
            entries: 0,
            bytes: (PREAMBLE_BYTES + header_frame.len()) as u64,
            buffers: EncodeBuffers::for_writer(),
            // Made now, at its full size: the first tick written allocates nothing either.
            tick_record: Some(Box::new(TickRecord::empty())),
            tick_spares: TickSpares::full(),
            event_path: Vec::with_capacity(frames::MAX_PATH),
        })
    }

    /// Continues a record whose first `bytes` bytes (preamble, header and whole entries) are
    /// already in `out`, positioned at their end: for a restarted writer.
    pub fn resume(out: W, bytes: u64) -> Self {
        Self {
            out,
            entries: 0,
            bytes,
            buffers: EncodeBuffers::for_writer(),
            // Made now, at its full size: the first tick written allocates nothing either.
            tick_record: Some(Box::new(TickRecord::empty())),
            tick_spares: TickSpares::full(),
            event_path: Vec::with_capacity(frames::MAX_PATH),
        }
    }

    /// Appends `entry`.
    pub fn write(&mut self, entry: &RecordEntry) -> Result<(), RecordError> {
        // In buffers kept from entry to entry: a writer's loop allocates nothing per entry.
        let frame = self.buffers.encode(entry)?;
        check_length("entry", frame, MAX_FRAME_BYTES)?;
        self.out.write_all(frame)?;
        self.entries += 1;
        self.bytes += frame.len() as u64;
        Ok(())
    }

    /// Appends the record of `entry`: [`RecordEntry::from_entry`] and [`RecordWriter::write`]
    /// in one, but a tick is made into the record the last tick was made into (its vectors'
    /// memory kept), so that a recording loop allocates nothing per tick once its buffers have
    /// grown to the largest tick.
    pub fn write_entry(&mut self, entry: &Entry) -> Result<(), RecordError> {
        let tick = match entry {
            Entry::Tick(tick) => tick,
            Entry::Event(event) => {
                let mut path = std::mem::take(&mut self.event_path);
                path.clear();
                path.extend(event.path().iter().map(|id| id.0));
                let record = RecordEntry::Event(MissionEventRecord::of(event, path));
                let written = self.write(&record);
                if let RecordEntry::Event(record) = record {
                    self.event_path = record.path;
                }
                return written;
            }
            _ => return self.write(&RecordEntry::from_entry(entry)),
        };
        let mut record = self
            .tick_record
            .take()
            .unwrap_or_else(|| Box::new(TickRecord::empty()));
        record.refill_keeping(tick, &mut self.tick_spares);
        let record = RecordEntry::Tick(record);
        let written = self.write(&record);
        if let RecordEntry::Tick(record) = record {
            self.tick_record = Some(record);
        }
        written
    }

    /// Flushes what was written to the underlying writer.
    pub fn flush(&mut self) -> Result<(), RecordError> {
        Ok(self.out.flush()?)
    }

    /// Entries written so far (the end entry included once written).
    pub fn entries(&self) -> u64 {
        self.entries
    }

    /// Bytes written so far, preamble and header included.
    pub fn bytes(&self) -> u64 {
        self.bytes
    }

    /// Hands back the writer without writing an end entry (the record then reads as cut short
    /// unless an end entry was written with [`Self::write`]).
    pub fn into_inner(self) -> W {
        self.out
    }

    /// Writes the end entry, flushes, and hands back the writer.
    pub fn finish(mut self, end: EndRecord) -> Result<W, RecordError> {
        self.write(&RecordEntry::End(end))?;
        self.flush()?;
        Ok(self.out)
    }
}
