//! Reading a record: the header, then the entries one frame at a time, stopping cleanly at a
//! cut entry and refusing a corrupt one.

use super::format::{
    CorruptReason, FORMAT_VERSION, MAGIC, MAX_FRAME_BYTES, PREAMBLE_BYTES, RecordError,
    decode_frame,
};
use super::wire::{RecordEntry, RecordHeader};
use std::fmt;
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

/// Reads the entries of a record held in memory, one at a time.
#[derive(Debug)]
pub struct Reader<'a> {
    bytes: &'a [u8],
    position: usize,
    index: usize,
    version: u16,
    header: RecordHeader,
    ending: Option<Ending>,
    scratch: Vec<u8>,
}

impl<'a> Reader<'a> {
    /// Checks the magic and version and reads the header. Refuses a foreign file, a newer
    /// format and a corrupt or cut header.
    pub fn new(bytes: &'a [u8]) -> Result<Self, RecordError> {
        let magic_len = MAGIC.len().min(bytes.len());
        if bytes[..magic_len] != MAGIC[..magic_len] {
            return Err(RecordError::Foreign);
        }
        let cut_header = RecordError::CutHeader {
            bytes: bytes.len() as u64,
        };
        if bytes.len() < PREAMBLE_BYTES {
            return Err(cut_header);
        }
        let version = u16::from_le_bytes([bytes[MAGIC.len()], bytes[MAGIC.len() + 1]]);
        if version == 0 {
            return Err(RecordError::VersionZero);
        }
        if version > FORMAT_VERSION {
            return Err(RecordError::NewerVersion { found: version });
        }
        if version < FORMAT_VERSION {
            return Err(RecordError::OlderVersion { found: version });
        }
        let mut scratch = Vec::new();
        let rest = &bytes[PREAMBLE_BYTES..];
        let Some(end) = frame_end(rest) else {
            return Err(if rest.len() > MAX_FRAME_BYTES {
                RecordError::CorruptHeader {
                    reason: CorruptReason::TooLong,
                }
            } else {
                cut_header
            });
        };
        let header = decode_frame(&rest[..end], &mut scratch)
            .map_err(|reason| RecordError::CorruptHeader { reason })?;
        Ok(Self {
            bytes,
            position: PREAMBLE_BYTES + end,
            index: 0,
            version,
            header,
            ending: None,
            scratch,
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
        let rest = &self.bytes[self.position..];
        if let Some(ending) = self.ending {
            if ending.is_complete() && !rest.is_empty() {
                return Err(self.corrupt(CorruptReason::AfterEnd));
            }
            return Ok(None);
        }
        let Some(end) = frame_end(rest) else {
            if rest.len() > MAX_FRAME_BYTES {
                return Err(self.corrupt(CorruptReason::TooLong));
            }
            self.ending = Some(Ending::Cut {
                whole_entries: self.index,
                valid_bytes: self.position as u64,
                trailing_bytes: rest.len() as u64,
            });
            return Ok(None);
        };
        let entry: RecordEntry =
            decode_frame(&rest[..end], &mut self.scratch).map_err(|reason| self.corrupt(reason))?;
        self.position += end;
        self.index += 1;
        if matches!(entry, RecordEntry::End(_)) {
            self.ending = Some(Ending::Complete);
            if self.position < self.bytes.len() {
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

    fn corrupt(&self, reason: CorruptReason) -> RecordError {
        RecordError::Corrupt {
            index: self.index,
            offset: self.position as u64,
            reason,
        }
    }
}

impl Iterator for Reader<'_> {
    type Item = Result<RecordEntry, RecordError>;

    fn next(&mut self) -> Option<Self::Item> {
        self.next_entry().transpose()
    }
}

/// The length of the first frame of `bytes`, zero terminator included, if it is whole.
fn frame_end(bytes: &[u8]) -> Option<usize> {
    let window = &bytes[..bytes.len().min(MAX_FRAME_BYTES)];
    window.iter().position(|&b| b == 0).map(|zero| zero + 1)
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
        let mut reader = Reader::new(bytes)?;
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

    /// Reads the record in the file at `path`.
    pub fn read(path: &Path) -> Result<Self, RecordError> {
        Self::from_bytes(&std::fs::read(path)?)
    }

    /// The tick entries, in order.
    pub fn ticks(&self) -> impl Iterator<Item = &super::wire::TickRecord> {
        self.entries.iter().filter_map(|entry| match entry {
            RecordEntry::Tick(tick) => Some(&**tick),
            _ => None,
        })
    }
}
