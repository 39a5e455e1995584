//! Reading a record: the header, then the entries one frame at a time from a stream, stopping
//! cleanly at a cut entry and refusing a corrupt one, holding one frame at a time.

use super::format::{
    CorruptReason, FORMAT_VERSION, MAGIC, MAX_FRAME_BYTES, MAX_HEADER_BYTES, PREAMBLE_BYTES,
    RecordError, decode_frame,
};
use super::wire::{RecordEntry, RecordHeader};
use std::fmt;
use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
use std::path::Path;

/// How a record ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ending {
    /// The end entry was read: the run closed its record.
    Complete,
    /// No end entry: the record stops after `whole_entries` whole entries (a crash, a kill, or
    /// a run still writing), followed by `trailing_bytes` of a cut entry, which are ignored.
    Cut {
        /// Entries read whole.
        whole_entries: usize,
        /// Bytes up to the end of the last whole entry.
        valid_bytes: u64,
        /// Bytes of the cut entry after them.
        trailing_bytes: u64,
    },
}

impl Ending {
    /// Whether the record was closed by its run.
    pub fn is_complete(&self) -> bool {
        matches!(self, Self::Complete)
    }
}

impl fmt::Display for Ending {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::Complete => f.write_str("complete"),
            Self::Cut {
                whole_entries,
                valid_bytes,
                trailing_bytes: 0,
            } => write!(
                f,
                "cut short: {whole_entries} whole entries ({valid_bytes} bytes) and no end entry"
            ),
            Self::Cut {
                whole_entries,
                valid_bytes,
                trailing_bytes,
            } => write!(
                f,
                "cut short: read up to the last whole entry ({whole_entries} entries, \
                 {valid_bytes} bytes); ignored {trailing_bytes} bytes of a cut entry"
            ),
        }
    }
}

/// Reads the entries of a record one at a time from a stream: memory for one frame (at most
/// [`MAX_FRAME_BYTES`], the header's [`MAX_HEADER_BYTES`]) and the stream's buffer, whatever the
/// length of the file. After an error the reader is spent: every later call returns `Ok(None)`.
#[derive(Debug)]
pub struct Reader<R> {
    input: R,
    /// Bytes of the file read whole: the end of the last whole frame.
    position: u64,
    index: usize,
    version: u16,
    header: RecordHeader,
    ending: Option<Ending>,
    failed: bool,
    /// The frame being read, kept from frame to frame.
    frame: Vec<u8>,
    scratch: Vec<u8>,
}

impl Reader<BufReader<File>> {
    /// Opens the record file at `path` (see [`open_file`]) and reads its header.
    pub fn open(path: &Path) -> Result<Self, RecordError> {
        Self::new(BufReader::new(open_file(path)?))
    }
}

impl<R: BufRead> Reader<R> {
    /// Checks the magic and version and reads the header. Refuses a foreign file, a newer
    /// format and a corrupt or cut header.
    pub fn new(mut input: R) -> Result<Self, RecordError> {
        let mut preamble = [0u8; PREAMBLE_BYTES];
        let read = read_up_to(&mut input, &mut preamble)?;
        let magic_len = MAGIC.len().min(read);
        if preamble[..magic_len] != MAGIC[..magic_len] {
            return Err(RecordError::Foreign);
        }
        if read < PREAMBLE_BYTES {
            return Err(RecordError::CutHeader { bytes: read as u64 });
        }
        let version = u16::from_le_bytes([preamble[MAGIC.len()], preamble[MAGIC.len() + 1]]);
        if version == 0 {
            return Err(RecordError::VersionZero);
        }
        if version > FORMAT_VERSION {
            return Err(RecordError::NewerVersion { found: version });
        }
        if version < FORMAT_VERSION {
            return Err(RecordError::OlderVersion { found: version });
        }
        // The header's buffers, which may be far larger than any entry's, are let go after it.
        let mut frame = Vec::new();
        match read_frame(&mut input, MAX_HEADER_BYTES, &mut frame)? {
            Frame::Whole => {}
            Frame::TooLong => {
                return Err(RecordError::CorruptHeader {
                    reason: CorruptReason::TooLong {
                        limit: MAX_HEADER_BYTES,
                    },
                });
            }
            Frame::Cut => {
                return Err(RecordError::CutHeader {
                    bytes: (PREAMBLE_BYTES + frame.len()) as u64,
                });
            }
        }
        let header = decode_frame(&frame, &mut Vec::new())
            .map_err(|reason| RecordError::CorruptHeader { reason })?;
        Ok(Self {
            input,
            position: (PREAMBLE_BYTES + frame.len()) as u64,
            index: 0,
            version,
            header,
            ending: None,
            failed: false,
            frame: Vec::new(),
            scratch: Vec::new(),
        })
    }

    /// The record's header.
    pub fn header(&self) -> &RecordHeader {
        &self.header
    }

    /// The record's format version.
    pub fn format_version(&self) -> u16 {
        self.version
    }

    /// The next entry; `Ok(None)` at the end of the record, whole or cut (see [`Self::ending`]).
    pub fn next_entry(&mut self) -> Result<Option<RecordEntry>, RecordError> {
        if self.failed {
            return Ok(None);
        }
        let result = self.read_entry();
        self.failed = result.is_err();
        result
    }

    fn read_entry(&mut self) -> Result<Option<RecordEntry>, RecordError> {
        if let Some(ending) = self.ending {
            if ending.is_complete() && self.more()? {
                return Err(self.corrupt(CorruptReason::AfterEnd));
            }
            return Ok(None);
        }
        match read_frame(&mut self.input, MAX_FRAME_BYTES, &mut self.frame)? {
            Frame::Whole => {}
            Frame::TooLong => {
                return Err(self.corrupt(CorruptReason::TooLong {
                    limit: MAX_FRAME_BYTES,
                }));
            }
            Frame::Cut => {
                self.ending = Some(Ending::Cut {
                    whole_entries: self.index,
                    valid_bytes: self.position,
                    trailing_bytes: self.frame.len() as u64,
                });
                return Ok(None);
            }
        }
        let entry: RecordEntry =
            decode_frame(&self.frame, &mut self.scratch).map_err(|reason| self.corrupt(reason))?;
        self.position += self.frame.len() as u64;
        self.index += 1;
        if matches!(entry, RecordEntry::End(_)) {
            self.ending = Some(Ending::Complete);
            if self.more()? {
                return Err(self.corrupt(CorruptReason::AfterEnd));
            }
        }
        Ok(Some(entry))
    }

    /// How the record ended; `None` until [`Self::next_entry`] has returned `Ok(None)` or the
    /// end entry.
    pub fn ending(&self) -> Option<Ending> {
        self.ending
    }

    /// Whether bytes follow what was read.
    fn more(&mut self) -> Result<bool, RecordError> {
        loop {
            match self.input.fill_buf() {
                Ok(available) => return Ok(!available.is_empty()),
                Err(error) if error.kind() == std::io::ErrorKind::Interrupted => {}
                Err(error) => return Err(error.into()),
            }
        }
    }

    fn corrupt(&self, reason: CorruptReason) -> RecordError {
        RecordError::Corrupt {
            index: self.index,
            offset: self.position,
            reason,
        }
    }
}

impl<R: BufRead> Iterator for Reader<R> {
    type Item = Result<RecordEntry, RecordError>;

    fn next(&mut self) -> Option<Self::Item> {
        self.next_entry().transpose()
    }
}

/// What [`read_frame`] found.
enum Frame {
    /// A whole frame, its zero terminator last.
    Whole,
    /// The stream ended before the frame did (nothing at all, or a cut frame): its bytes.
    Cut,
    /// No zero within the limit, and more bytes follow.
    TooLong,
}

/// Reads one frame into `frame` (cleared first): up to and including its zero byte, holding at
/// most `limit` bytes.
fn read_frame<R: BufRead>(
    input: &mut R,
    limit: usize,
    frame: &mut Vec<u8>,
) -> Result<Frame, RecordError> {
    frame.clear();
    loop {
        let available = match input.fill_buf() {
            Ok(available) => available,
            Err(error) if error.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(error) => return Err(error.into()),
        };
        if available.is_empty() {
            return Ok(Frame::Cut);
        }
        if frame.len() == limit {
            return Ok(Frame::TooLong);
        }
        let window = &available[..available.len().min(limit - frame.len())];
        if let Some(zero) = window.iter().position(|&b| b == 0) {
            frame.extend_from_slice(&window[..=zero]);
            input.consume(zero + 1);
            return Ok(Frame::Whole);
        }
        let taken = window.len();
        frame.extend_from_slice(window);
        input.consume(taken);
    }
}

/// Reads into `buf` until it is full or the stream ends; the bytes read.
fn read_up_to<R: Read>(input: &mut R, buf: &mut [u8]) -> Result<usize, RecordError> {
    let mut read = 0;
    while read < buf.len() {
        match input.read(&mut buf[read..]) {
            Ok(0) => break,
            Ok(n) => read += n,
            Err(error) if error.kind() == std::io::ErrorKind::Interrupted => {}
            Err(error) => return Err(error.into()),
        }
    }
    Ok(read)
}

/// Opens the record file at `path` for reading, refusing what is not a regular file (after
/// following links) before opening it: a FIFO would block the open or the reads, a device such
/// as `/dev/zero` never ends, a directory or socket cannot be read. The open does not block
/// (`O_NONBLOCK`) and the file opened is checked again, so that a FIFO put in its place between
/// the two cannot block it either.
pub fn open_file(path: &Path) -> Result<File, RecordError> {
    let not_a_file = |file_type: std::fs::FileType| RecordError::NotAFile {
        path: path.to_owned(),
        kind: kind_of(file_type),
    };
    let metadata = std::fs::metadata(path)?;
    if !metadata.is_file() {
        return Err(not_a_file(metadata.file_type()));
    }
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)?;
    let metadata = file.metadata()?;
    if !metadata.is_file() {
        return Err(not_a_file(metadata.file_type()));
    }
    Ok(file)
}

/// What a file that is not a regular file is, in words.
fn kind_of(file_type: std::fs::FileType) -> &'static str {
    if file_type.is_fifo() {
        "FIFO"
    } else if file_type.is_char_device() {
        "character device"
    } else if file_type.is_block_device() {
        "block device"
    } else if file_type.is_dir() {
        "directory"
    } else if file_type.is_socket() {
        "socket"
    } else {
        "special file"
    }
}

/// A whole record, read into memory.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// The format version of the file.
    pub format_version: u16,
    /// The header.
    pub header: RecordHeader,
    /// Every whole entry, in order (the end entry last when the record is complete).
    pub entries: Vec<RecordEntry>,
    /// Whether it was closed or cut.
    pub ending: Ending,
}

impl Record {
    /// Reads a record from its bytes: up to its last whole entry if it was cut, refusing it if
    /// it is foreign, newer or corrupt.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, RecordError> {
        Self::from_reader(Reader::new(bytes)?)
    }

    /// Reads every entry `reader` has left into memory.
    pub fn from_reader<R: BufRead>(mut reader: Reader<R>) -> Result<Self, RecordError> {
        let mut entries = Vec::new();
        while let Some(entry) = reader.next_entry()? {
            entries.push(entry);
        }
        let ending = reader.ending().expect("set when next_entry returns None");
        Ok(Self {
            format_version: reader.version,
            header: reader.header,
            entries,
            ending,
        })
    }

    /// Reads the record in the file at `path` (see [`Reader::open`]). Its entries are held in
    /// memory: to go through a long record, read it with a [`Reader`] instead.
    pub fn read(path: &Path) -> Result<Self, RecordError> {
        Self::from_reader(Reader::open(path)?)
    }

    /// The tick entries, in order.
    pub fn ticks(&self) -> impl Iterator<Item = &super::wire::TickRecord> {
        self.entries.iter().filter_map(|entry| match entry {
            RecordEntry::Tick(tick) => Some(&**tick),
            _ => None,
        })
    }
}
