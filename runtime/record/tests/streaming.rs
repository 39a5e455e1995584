//! Reading records as a stream, through the crate's public API: what is not a regular file (a
//! FIFO, `/dev/zero` behind a link, a directory, a socket) is refused at once with its kind; a
//! frame is held only up to its limit (an endless stream after a valid record is refused, not
//! read for ever); a frame claiming a body longer than itself is refused with its offset and the
//! size it claims; and whatever the stream's buffer, a record reads as it does from memory.

use frames::{
    DirectionGrid, MAX_DIRECTIONS, MAX_MODULES, ModuleId, MotorCommand, PoseFrame, PotentialFrame,
    SensorFrame,
};
use record::{
    CorruptReason, EndRecord, Ending, Entry, Inspector, MAX_FRAME_BYTES, MAX_HEADER_BYTES,
    MAX_LISTED, Reader, Record, RecordEntry, RecordError, RecordHeader, RecordWriter, TickEntry,
    encode_frame,
};
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// A fresh directory for `name`, in the temp dir.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pfnav-streaming-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A tick of `modules` frames on an `n`-direction grid, every value set, with sensors and pose.
fn tick(k: u64, modules: usize, n: usize) -> Entry {
    let grid = DirectionGrid::new(n).unwrap();
    let mut frames = [None; MAX_MODULES];
    for (slot, frame) in frames.iter_mut().enumerate().take(modules) {
        let mut potential = PotentialFrame::empty(ModuleId(slot as u8), grid);
        potential.header.tick = k;
        potential
            .pf_mut()
            .iter_mut()
            .for_each(|v| *v = 0.123_456_789);
        potential
            .tf_mut()
            .iter_mut()
            .for_each(|v| *v = 98.765_432_1);
        *frame = Some(potential);
    }
    let mut sensors = SensorFrame::empty(grid, 80.0);
    sensors
        .ranges_mut()
        .iter_mut()
        .for_each(|r| *r = 12.345_678_9);
    Entry::Tick(TickEntry {
        tick: k,
        now_ns: Some(k.saturating_mul(50_000_000)),
        frames,
        active: Default::default(),
        command: MotorCommand::default(),
        sensors: Some(sensors),
        pose: Some(PoseFrame::default()),
    })
}

/// A record of `ticks` small ticks, with its end entry when `closed`.
fn record_bytes(ticks: u64, closed: bool) -> Vec<u8> {
    let mut writer = RecordWriter::new(Vec::new(), &RecordHeader::example()).unwrap();
    for k in 0..ticks {
        writer.write_entry(&tick(k, 3, 8)).unwrap();
    }
    if closed {
        writer
            .write(&RecordEntry::End(EndRecord::default()))
            .unwrap();
    }
    writer.into_inner()
}

/// Runs `read` on another thread and waits at most 10 s for it (a FIFO must not block it).
fn within_seconds<T: Send + 'static>(read: impl FnOnce() -> T + Send + 'static) -> Option<T> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(read());
    });
    rx.recv_timeout(Duration::from_secs(10)).ok()
}

/// The message of refusing `path` through every way in: `Reader::open`, `Record::read` and
/// `record::open_file`, each within 10 s.
fn refusals(path: &Path) -> Vec<String> {
    let path = path.to_owned();
    let started = Instant::now();
    let messages = within_seconds(move || {
        [
            Reader::open(&path).map(|_| ()).unwrap_err(),
            Record::read(&path).map(|_| ()).unwrap_err(),
            record::open_file(&path).map(|_| ()).unwrap_err(),
        ]
        .map(|error| error.to_string())
        .to_vec()
    });
    let messages = messages.expect("refusing a file that is not a regular file blocked");
    assert!(
        started.elapsed() < Duration::from_secs(2),
        "{:?}",
        started.elapsed()
    );
    messages
}

#[test]
fn a_fifo_a_device_a_directory_and_a_socket_are_refused_at_once_with_their_kind() {
    let dir = scratch("kinds");
    let fifo = dir.join("f.pfrec");
    let c_path = std::ffi::CString::new(fifo.as_os_str().as_encoded_bytes()).unwrap();
    // SAFETY: a valid NUL-terminated path; mkfifo only makes the file.
    assert_eq!(unsafe { libc::mkfifo(c_path.as_ptr(), 0o600) }, 0);
    let zero = dir.join("z.pfrec");
    std::os::unix::fs::symlink("/dev/zero", &zero).unwrap();
    let sub = dir.join("d.pfrec");
    std::fs::create_dir(&sub).unwrap();
    let socket = dir.join("s.pfrec");
    let _listener = std::os::unix::net::UnixListener::bind(&socket).unwrap();
    for (path, kind) in [
        (&fifo, "FIFO"),
        (&zero, "character device"),
        (&PathBuf::from("/dev/null"), "character device"),
        (&sub, "directory"),
        (&socket, "socket"),
    ] {
        let expected = format!("{} is a {kind}, not a record file", path.display());
        for message in refusals(path) {
            assert_eq!(message, expected);
        }
    }
    // A link to a real record is read through.
    let real = dir.join("real.pfrec");
    std::fs::write(&real, record_bytes(3, true)).unwrap();
    let link = dir.join("link.pfrec");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    assert_eq!(Record::read(&link).unwrap().entries.len(), 4);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The frame of a seal whose body length says `claimed` bytes, with a few bytes of body.
fn frame_claiming(claimed: u64) -> Vec<u8> {
    let mut decoded = Vec::new();
    let mut value = claimed;
    loop {
        let byte = (value & 0x7f) as u8;
        value >>= 7;
        if value == 0 {
            decoded.push(byte);
            break;
        }
        decoded.push(byte | 0x80);
    }
    decoded.extend_from_slice(&[1, 2, 3]);
    // COBS of bytes without a zero: one block, then the terminator.
    let mut frame = vec![decoded.len() as u8 + 1];
    frame.extend_from_slice(&decoded);
    frame.push(0);
    frame
}

#[test]
fn an_entry_claiming_a_huge_size_is_refused_with_its_offset_and_the_size() {
    let bytes = record_bytes(2, false);
    for claimed in [1u64 << 40, u64::from(u32::MAX), 1 << 20, 100] {
        let mut file = bytes.clone();
        let frame = frame_claiming(claimed);
        file.extend_from_slice(&frame);
        let error = Record::from_bytes(&file).unwrap_err();
        assert!(
            matches!(
                error,
                RecordError::Corrupt {
                    index: 2,
                    offset,
                    reason: CorruptReason::ClaimedTooLong { claimed: c, frame_bytes },
                } if offset == bytes.len() as u64 && c == claimed && frame_bytes == frame.len()
            ),
            "{error}"
        );
        assert_eq!(
            error.to_string(),
            format!(
                "corrupt record: entry 2 at byte {}: the frame claims a body of {claimed} bytes \
                 but is {} bytes long",
                bytes.len(),
                frame.len()
            )
        );
    }
}

#[test]
fn an_endless_stream_after_a_valid_record_is_refused_after_one_frame_s_worth() {
    let bytes = record_bytes(2, false);
    // Bytes without a zero for ever: no frame end within the limit.
    let endless = BufReader::new(std::io::Cursor::new(bytes.clone()).chain(std::io::repeat(1)));
    let error = Record::from_reader(Reader::new(endless).unwrap()).unwrap_err();
    assert_eq!(
        error.to_string(),
        format!(
            "corrupt record: entry 2 at byte {}: no frame end within {MAX_FRAME_BYTES} bytes: a \
             frame of this format is at most {MAX_FRAME_BYTES} bytes",
            bytes.len()
        )
    );
    // Zeros for ever (/dev/zero): the first is a frame of one byte, which does not decode.
    let zeros = BufReader::new(std::io::Cursor::new(bytes.clone()).chain(std::io::repeat(0)));
    let error = Record::from_reader(Reader::new(zeros).unwrap()).unwrap_err();
    assert!(
        matches!(
            error,
            RecordError::Corrupt {
                index: 2,
                offset,
                reason: CorruptReason::Framing,
            } if offset == bytes.len() as u64
        ),
        "{error}"
    );
    // After a closed record, anything is refused at once.
    let closed = record_bytes(2, true);
    let after = BufReader::new(std::io::Cursor::new(closed.clone()).chain(std::io::repeat(7)));
    let error = Record::from_reader(Reader::new(after).unwrap()).unwrap_err();
    assert!(
        matches!(
            error,
            RecordError::Corrupt {
                index: 3,
                reason: CorruptReason::AfterEnd,
                ..
            }
        ),
        "{error}"
    );
    // A header without its end: refused at the header's limit.
    let mut preamble = record::MAGIC.to_vec();
    preamble.extend_from_slice(&record::FORMAT_VERSION.to_le_bytes());
    let endless = BufReader::new(std::io::Cursor::new(preamble).chain(std::io::repeat(1)));
    let error = Reader::new(endless).unwrap_err();
    assert_eq!(
        error.to_string(),
        format!(
            "corrupt record header: no frame end within {MAX_HEADER_BYTES} bytes: a frame of \
             this format is at most {MAX_HEADER_BYTES} bytes"
        )
    );
}

#[test]
fn a_cut_entry_of_exactly_the_limit_is_cut_and_one_byte_more_is_corrupt() {
    let bytes = record_bytes(2, false);
    let mut file = bytes.clone();
    file.resize(bytes.len() + MAX_FRAME_BYTES, 1);
    let record = Record::from_bytes(&file).unwrap();
    assert_eq!(
        record.ending,
        Ending::Cut {
            whole_entries: 2,
            valid_bytes: bytes.len() as u64,
            trailing_bytes: MAX_FRAME_BYTES as u64,
        }
    );
    file.push(1);
    assert!(matches!(
        Record::from_bytes(&file),
        Err(RecordError::Corrupt {
            reason: CorruptReason::TooLong { .. },
            ..
        })
    ));
}

#[test]
fn a_record_read_through_any_buffer_is_the_record_read_from_memory_at_every_cut() {
    let bytes = record_bytes(4, true);
    for cut in 0..=bytes.len() {
        let whole = Record::from_bytes(&bytes[..cut]);
        for capacity in [1, 2, 7, 64, 8192] {
            let reader = BufReader::with_capacity(capacity, &bytes[..cut]);
            let streamed = Reader::new(reader).and_then(Record::from_reader);
            match (&whole, &streamed) {
                (Ok(a), Ok(b)) => assert_eq!(a, b, "cut {cut}, buffer {capacity}"),
                (Err(a), Err(b)) => {
                    assert_eq!(a.to_string(), b.to_string(), "cut {cut}, buffer {capacity}");
                }
                _ => panic!("cut {cut}, buffer {capacity}: {whole:?} against {streamed:?}"),
            }
        }
    }
}

#[test]
fn a_header_larger_than_an_entry_reads_back_and_one_beyond_its_limit_is_not_written() {
    // The scenario's text and drawing of a large scenario: 3 MiB in the header.
    let mut header = RecordHeader::example();
    header.source.toml = "# a large scenario\n".repeat((2 << 20) / 19);
    header.source.drawing = "-".repeat(1 << 20);
    let mut writer = RecordWriter::new(Vec::new(), &header).unwrap();
    writer
        .write(&RecordEntry::End(EndRecord::default()))
        .unwrap();
    let bytes = writer.into_inner();
    assert!(bytes.len() > 3 * MAX_FRAME_BYTES);
    assert_eq!(Record::from_bytes(&bytes).unwrap().header, header);
    // Beyond the reader's limit: refused when the record is created, nothing written.
    header.source.toml = "x".repeat(MAX_HEADER_BYTES);
    let error = RecordWriter::new(Vec::new(), &header).unwrap_err();
    assert!(
        matches!(
            error,
            RecordError::TooLarge {
                what: "header",
                limit: MAX_HEADER_BYTES,
                ..
            }
        ),
        "{error}"
    );
}

#[test]
fn the_largest_tick_is_a_thirtieth_of_the_entry_limit_and_a_larger_entry_is_not_written() {
    let largest = RecordEntry::from_entry(&tick(u64::MAX, MAX_MODULES, MAX_DIRECTIONS));
    let bytes = encode_frame(&largest).unwrap().len();
    assert!(
        bytes * 30 < MAX_FRAME_BYTES,
        "the largest tick is {bytes} bytes"
    );
    let mut writer = RecordWriter::new(Vec::new(), &RecordHeader::example()).unwrap();
    let before = writer.bytes();
    let RecordEntry::Tick(mut huge) = largest else {
        unreachable!()
    };
    huge.frames[0].pf = vec![0.5; MAX_FRAME_BYTES / 8];
    let error = writer.write(&RecordEntry::Tick(huge)).unwrap_err();
    assert!(
        matches!(
            error,
            RecordError::TooLarge {
                what: "entry",
                limit: MAX_FRAME_BYTES,
                ..
            }
        ),
        "{error}"
    );
    assert_eq!(writer.bytes(), before);
    assert_eq!(writer.into_inner().len() as u64, before);
}

#[test]
fn an_inspection_lists_a_bounded_number_of_events_and_counts_them_all() {
    let mut writer = RecordWriter::new(Vec::new(), &RecordHeader::example()).unwrap();
    let events = MAX_LISTED as u64 + 5;
    for k in 0..events {
        writer
            .write(&RecordEntry::Event(record::MissionEventRecord {
                tick: k,
                kind: 1,
                landmark: 1,
                from_state: 0,
                to_state: 1,
                path: vec![1, 2],
            }))
            .unwrap();
        // Every other tick missing: a gap per tick.
        writer.write_entry(&tick(2 * k + 1, 1, 8)).unwrap();
    }
    let bytes = writer.into_inner();
    let mut reader = Reader::new(&bytes[..]).unwrap();
    let mut inspector = Inspector::new(reader.format_version(), reader.header());
    while let Some(entry) = reader.next_entry().unwrap() {
        inspector.entry(&entry);
    }
    let inspection = inspector.finish(reader.ending().unwrap());
    assert_eq!(inspection.event_count, events);
    assert_eq!(inspection.events.len(), MAX_LISTED);
    assert_eq!(inspection.gap_count, events);
    assert_eq!(inspection.gaps.len(), MAX_LISTED);
    assert_eq!(inspection.missing_ticks, events);
    assert!(
        inspection.ending.ends_with(", and 5 more gaps"),
        "{}",
        &inspection.ending[inspection.ending.len() - 60..]
    );
}
