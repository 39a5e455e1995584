//! The recorder: a preallocated lock-free queue that a real-time loop copies entries into, and a
//! writer thread that drains it to the record file. The loop's side is one copy and two atomic
//! operations: no allocation, no lock, no system call, no blocking. When the writer falls behind
//! and the queue is full, the entry is dropped and counted; the writer notes each drop in the
//! record (`RecordEntry::Dropped`).

use super::entry::{Entry, TickEntry};
use super::format::{RecordError, RecordWriter};
use super::reader::{Ending, Reader};
use super::wire::{DropRecord, EndRecord, RecordEntry, RecordHeader};
use composer::TickComposer;
use crossbeam_queue::ArrayQueue;
use frames::{MotorCommand, Tick};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::{JoinHandle, Thread};
use std::time::Duration;

/// How often the writer drains the queue when nobody wakes it: 10 ms, a fifth of a tick.
const DRAIN_PERIOD: Duration = Duration::from_millis(10);

/// What a recorder wrote.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RecorderStats {
    /// Entries written, the end entry and drop notes included.
    pub entries: u64,
    /// Bytes written, preamble and header included.
    pub bytes: u64,
    /// Entries dropped because the queue was full.
    pub dropped: u64,
}

#[derive(Debug)]
struct Shared {
    queue: ArrayQueue<Entry>,
    dropped: AtomicU64,
    stop: AtomicBool,
    /// Set by the writer thread when a write failed: the record cannot be completed.
    failed: AtomicBool,
}

type WriterResult<W> = Result<(RecordWriter<W>, RecorderStats), RecordError>;

/// Records a run: [`Recorder::push`] from the loop, [`Recorder::finish`] at the end.
///
/// `Sync`: several threads of a process may push (the queue is multi-producer).
#[derive(Debug)]
pub struct Recorder<W: Write + Send + 'static = BufWriter<std::fs::File>> {
    shared: Arc<Shared>,
    writer: Option<JoinHandle<WriterResult<W>>>,
    writer_thread: Thread,
}

impl Recorder {
    /// Entries the queue holds by default: 128 ticks, 6.4 s of a 50 ms loop that the writer
    /// may stall for. An entry holds a frame for each of the 32 module slots, used or not
    /// (35 KiB), so the queue is about 4.4 MiB.
    pub const DEFAULT_CAPACITY: usize = 128;

    /// Creates (or truncates) the record file at `path`, writes its header, and starts the
    /// writer thread with a queue of `capacity` entries.
    pub fn create(
        path: &Path,
        header: &RecordHeader,
        capacity: usize,
    ) -> Result<Self, RecordError> {
        let file = std::fs::File::create(path)?;
        Self::spawn(BufWriter::new(file), header, capacity)
    }

    /// Continues the record at `path` that a killed writer left cut short: drops the cut tail
    /// after its last whole entry, then appends. A complete record (with its end entry) is
    /// refused. Returns the recorder and the record's header.
    pub fn append(path: &Path, capacity: usize) -> Result<(Self, RecordHeader), RecordError> {
        let (writer, header) = open_append(path, |_| {})?;
        Ok((Self::start(writer, capacity)?, header))
    }
}

/// Opens the record at `path` that a killed writer left cut short, to continue it: reads it
/// through once as a stream (memory for one entry, whatever its length), showing `visit` every
/// whole entry (so that the new writer knows what is written), drops the cut tail after its
/// last whole entry and positions the writer at the end. Returns the writer and the record's
/// header. A complete record (with its end entry) is refused.
pub fn open_append(
    path: &Path,
    mut visit: impl FnMut(&RecordEntry),
) -> Result<(RecordWriter<BufWriter<File>>, RecordHeader), RecordError> {
    let mut reader = Reader::open(path)?;
    while let Some(entry) = reader.next_entry()? {
        visit(&entry);
    }
    let valid = match reader.ending().expect("set when next_entry returns None") {
        Ending::Cut { valid_bytes, .. } => valid_bytes,
        Ending::Complete => {
            return Err(RecordError::Io(std::io::Error::other(
                "the record is complete (it has its end entry): nothing can be appended",
            )));
        }
    };
    let header = reader.header().clone();
    drop(reader);
    let mut file = std::fs::OpenOptions::new().write(true).open(path)?;
    file.set_len(valid)?;
    std::io::Seek::seek(&mut file, std::io::SeekFrom::End(0))?;
    Ok((RecordWriter::resume(BufWriter::new(file), valid), header))
}

impl<W: Write + Send + 'static> Recorder<W> {
    /// Writes the header to `out` (here, so an unwritable destination fails now) and starts the
    /// writer thread with a queue of `capacity` entries (at least 1), all allocated now.
    pub fn spawn(out: W, header: &RecordHeader, capacity: usize) -> Result<Self, RecordError> {
        let mut writer = RecordWriter::new(out, header)?;
        writer.flush()?;
        Self::start(writer, capacity)
    }

    /// Starts the writer thread over `writer` with a queue of `capacity` entries.
    fn start(writer: RecordWriter<W>, capacity: usize) -> Result<Self, RecordError> {
        let shared = Arc::new(Shared {
            queue: ArrayQueue::new(capacity.max(1)),
            dropped: AtomicU64::new(0),
            stop: AtomicBool::new(false),
            failed: AtomicBool::new(false),
        });
        let thread_shared = Arc::clone(&shared);
        let handle = std::thread::Builder::new()
            .name("pfnav-record".to_owned())
            .spawn(move || drain(writer, &thread_shared))?;
        Ok(Self {
            shared,
            writer_thread: handle.thread().clone(),
            writer: Some(handle),
        })
    }

    /// Queues a tick: one copy into preallocated memory, never blocking. Returns false (and
    /// counts a drop) when the queue is full.
    pub fn push(&self, entry: &TickEntry) -> bool {
        self.push_entry(&Entry::Tick(*entry))
    }

    /// Queues any entry, as [`Self::push`].
    pub fn push_entry(&self, entry: &Entry) -> bool {
        match self.shared.queue.push(*entry) {
            Ok(()) => true,
            Err(_) => {
                self.shared.dropped.fetch_add(1, Ordering::Relaxed);
                false
            }
        }
    }

    /// Records the tick `composer` just composed into `command`: [`TickEntry::from_composer`]
    /// and [`Self::push`] in one, for the composer's loop.
    pub fn push_composed(
        &self,
        tick: Tick,
        now_ns: Option<u64>,
        composer: &TickComposer,
        command: &MotorCommand,
    ) -> bool {
        self.push(&TickEntry::from_composer(tick, now_ns, composer, command))
    }

    /// Queues `entry`, waiting for room if the queue is full: lossless, for runs that may go
    /// slower rather than lose ticks (lockstep, in process). Wakes the writer when it waits.
    pub fn push_waiting(&self, entry: &Entry) {
        let mut pending = *entry;
        loop {
            match self.shared.queue.push(pending) {
                Ok(()) => return,
                Err(back) => {
                    pending = back;
                    self.writer_thread.unpark();
                    std::thread::sleep(Duration::from_micros(200));
                }
            }
        }
    }

    /// Whether the writer thread has failed to write (disk full, file-size limit, ...): every
    /// entry after that is lost, so the run should end. One atomic load.
    pub fn failed(&self) -> bool {
        self.shared.failed.load(Ordering::Acquire)
    }

    /// Stops the writer and returns why it failed (or `Ok` with what it wrote, if it had not).
    pub fn abort(mut self) -> Result<RecorderStats, RecordError> {
        let (writer, stats) = self.stop()?;
        drop(writer);
        Ok(stats)
    }

    /// Entries dropped so far.
    pub fn dropped(&self) -> u64 {
        self.shared.dropped.load(Ordering::Relaxed)
    }

    /// Drains the queue, writes `end` (with the drop count) and closes the record.
    pub fn finish(mut self, end: EndRecord) -> Result<RecorderStats, RecordError> {
        let (mut writer, stats) = self.stop()?;
        writer.write(&RecordEntry::End(EndRecord {
            dropped_entries: stats.dropped,
            ..end
        }))?;
        writer.flush()?;
        Ok(RecorderStats {
            entries: writer.entries(),
            bytes: writer.bytes(),
            dropped: stats.dropped,
        })
    }

    /// Stops the writer thread after it has drained the queue.
    fn stop(&mut self) -> WriterResult<W> {
        self.shared.stop.store(true, Ordering::Release);
        self.writer_thread.unpark();
        let handle = self.writer.take().ok_or(RecordError::WriterPanicked)?;
        handle.join().map_err(|_| RecordError::WriterPanicked)?
    }
}

impl<W: Write + Send + 'static> Drop for Recorder<W> {
    /// A recorder dropped without `finish` still writes what it queued (the record then has no
    /// end entry and reads as cut short).
    fn drop(&mut self) {
        if self.writer.is_some() {
            let _ = self.stop();
        }
    }
}

/// The writer thread: drain, write, flush, sleep; until told to stop and the queue is empty.
/// After an error it keeps draining (so pushers never wait on a dead writer) and reports it.
fn drain<W: Write>(mut writer: RecordWriter<W>, shared: &Shared) -> WriterResult<W> {
    let mut noted_drops = 0;
    let mut failure = None;
    loop {
        let stopping = shared.stop.load(Ordering::Acquire);
        while let Some(entry) = shared.queue.pop() {
            if failure.is_some() {
                continue;
            }
            if let Err(error) = writer.write_entry(&entry) {
                failure = Some(error);
                shared.failed.store(true, Ordering::Release);
            }
        }
        let dropped = shared.dropped.load(Ordering::Relaxed);
        if failure.is_none() && dropped != noted_drops {
            noted_drops = dropped;
            let note = RecordEntry::Dropped(DropRecord {
                total_dropped: dropped,
            });
            if let Err(error) = writer.write(&note) {
                failure = Some(error);
                shared.failed.store(true, Ordering::Release);
            }
        }
        if failure.is_none()
            && let Err(error) = writer.flush()
        {
            failure = Some(error);
            shared.failed.store(true, Ordering::Release);
        }
        if stopping {
            break;
        }
        std::thread::park_timeout(DRAIN_PERIOD);
    }
    if let Some(error) = failure {
        return Err(error);
    }
    let stats = RecorderStats {
        entries: writer.entries(),
        bytes: writer.bytes(),
        dropped: shared.dropped.load(Ordering::Relaxed),
    };
    Ok((writer, stats))
}
