//! The memory a record makes its reader hold is bounded by its largest frame, not by the file:
//! measured as the bytes this thread holds at the peak (allocation-counter).
//!
//! A long real record (the ticks of an in-process run of `small`, written again and again into
//! one record of 16 MB) is inspected, replayed and exported entry by entry from its file; a
//! file of 200 MB that is a short valid record followed by garbage is refused at the garbage;
//! the long record cut short is continued (as a restarted recorder does) entry by entry.
//! Read into memory whole ([`Record::read`]), the long record takes more than its size: that is
//! the contrast the streaming bound is measured against.

use map::scenario;
use mission::engine::{Engine, RunMethod, RunOptions};
use record::{
    EngineRecording, Inspector, McapExport, Reader, Record, RecordEntry, RecordError, Replayer,
};
use std::path::Path;

/// The most bytes held beyond what was held before, while `work` ran: this thread's
/// allocations, counted by allocation-counter's global allocator.
fn peak_of<T>(work: impl FnOnce() -> T) -> (T, usize) {
    let mut result = None;
    let info = allocation_counter::measure(|| result = Some(work()));
    (result.expect("work ran"), info.bytes_max as usize)
}

const MB: usize = 1 << 20;

/// The size of the long record, bytes.
const LONG_RECORD_BYTES: u64 = 16 << 20;

/// Writes a record at `path` of the ticks of a real run of `small` over and over (their tick and
/// sequence numbers counting on), its events once, and its end: at least `bytes` long.
fn write_long_record(path: &Path, bytes: u64) -> u64 {
    let scenario = scenario::load("small").unwrap();
    let options = RunOptions {
        method: RunMethod::Pf,
        seed: 1,
        keep_trajectory: false,
    };
    let run = path.with_extension("run.pfrec");
    let mut recording =
        EngineRecording::create(&run, &scenario, "small", options.method, 1, 0).unwrap();
    let mut engine = Engine::new(&scenario, options).unwrap();
    while !engine.is_done() {
        recording.step(&mut engine).unwrap();
    }
    recording.finish(&engine.finish().0).unwrap();
    let real = Record::read(&run).unwrap();
    std::fs::remove_file(&run).unwrap();

    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut writer = record::RecordWriter::new(file, &real.header).unwrap();
    let mut ticks = 0u64;
    let mut events_written = false;
    while writer.bytes() < bytes {
        for entry in &real.entries {
            match entry {
                RecordEntry::Tick(t) => {
                    let mut t = t.clone();
                    t.tick = ticks;
                    t.command.header.sequence = ticks;
                    ticks += 1;
                    writer.write(&RecordEntry::Tick(t)).unwrap();
                }
                RecordEntry::Event(_) if !events_written => writer.write(entry).unwrap(),
                _ => {}
            }
        }
        events_written = true;
    }
    let end = real.entries.last().unwrap().clone();
    assert!(matches!(end, RecordEntry::End(_)));
    writer.write(&end).unwrap();
    writer.flush().unwrap();
    ticks
}

/// One test, so that nothing else allocates while it measures.
#[test]
fn reading_a_record_holds_a_frame_not_the_file() {
    let dir = std::env::temp_dir().join(format!("pfnav-record-memory-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();

    // A long record, inspected, replayed and exported from its file entry by entry.
    let long = dir.join("long.pfrec");
    let ticks = write_long_record(&long, LONG_RECORD_BYTES);
    let size = std::fs::metadata(&long).unwrap().len() as usize;
    assert!(size as u64 >= LONG_RECORD_BYTES);

    let (inspection, inspect_peak) = peak_of(|| {
        let mut reader = Reader::open(&long).unwrap();
        let mut inspector = Inspector::new(reader.format_version(), reader.header());
        while let Some(entry) = reader.next_entry().unwrap() {
            inspector.entry(&entry);
        }
        inspector.finish(reader.ending().unwrap())
    });
    assert_eq!(inspection.ticks, ticks);
    assert!(inspection.complete, "{}", inspection.ending);

    let (report, replay_peak) = peak_of(|| {
        let mut reader = Reader::open(&long).unwrap();
        let mut replayer = Replayer::new(reader.header()).unwrap();
        while let Some(entry) = reader.next_entry().unwrap() {
            replayer.entry(&entry);
        }
        replayer.finish()
    });
    assert_eq!(report.ticks, ticks);

    let mcap = dir.join("long.mcap");
    let (stats, export_peak) = peak_of(|| {
        let mut reader = Reader::open(&long).unwrap();
        let out = std::io::BufWriter::new(std::fs::File::create(&mcap).unwrap());
        let mut export = McapExport::new(reader.format_version(), reader.header(), out).unwrap();
        while let Some(entry) = reader.next_entry().unwrap() {
            export.entry(&entry).unwrap();
        }
        export.finish().unwrap().0
    });
    assert_eq!(stats.ticks, ticks);

    // The same record read into memory whole.
    let (record, whole_peak) = peak_of(|| Record::read(&long).unwrap());
    assert_eq!(record.ticks().count() as u64, ticks);
    drop(record);

    eprintln!(
        "a record of {:.1} MB ({ticks} ticks): inspect holds {:.2} MB, replay {:.2} MB, export \
         {:.2} MB; read whole, {:.1} MB",
        size as f64 / MB as f64,
        inspect_peak as f64 / MB as f64,
        replay_peak as f64 / MB as f64,
        export_peak as f64 / MB as f64,
        whole_peak as f64 / MB as f64,
    );
    // A frame (a tick of `small` is about 1 KB), the file's buffer and the composer; the export
    // adds the MCAP writer's chunk (1 MiB before compression) and zstd's state.
    assert!(inspect_peak < MB, "inspect held {inspect_peak} bytes");
    assert!(replay_peak < MB, "replay held {replay_peak} bytes");
    assert!(export_peak < 8 * MB, "export held {export_peak} bytes");
    assert!(whole_peak > size, "read whole it held {whole_peak} bytes");

    // The long record cut short, as a killed recorder leaves it, and continued by the next:
    // read through once as a stream to learn what it holds, then appended to.
    let end = record::Reader::open(&long)
        .unwrap()
        .filter_map(Result::ok)
        .last()
        .unwrap();
    let file = std::fs::OpenOptions::new().write(true).open(&long).unwrap();
    file.set_len(size as u64 - 3).unwrap();
    drop(file);
    let mut seen = 0u64;
    let ((mut writer, _), append_peak) = peak_of(|| {
        record::open_append(&long, |entry| {
            if matches!(entry, RecordEntry::Tick(_)) {
                seen += 1;
            }
        })
        .unwrap()
    });
    assert_eq!(seen, ticks);
    writer.write(&end).unwrap();
    writer.flush().unwrap();
    drop(writer);
    assert_eq!(std::fs::metadata(&long).unwrap().len() as usize, size);
    assert_eq!(
        inspection_header(&long),
        *Reader::open(&long).unwrap().header()
    );
    eprintln!(
        "continuing it once cut: {:.2} MB held",
        append_peak as f64 / MB as f64
    );
    assert!(append_peak < MB, "continuing held {append_peak} bytes");

    // 200 MB: a short valid record (cut: no end entry), then garbage. Zeros (a sparse file, as
    // /dev/zero would give): refused at the first, which is no frame.
    let short = dir.join("short.pfrec");
    {
        let file = std::fs::File::create(&short).unwrap();
        let mut writer = record::RecordWriter::new(file, &inspection_header(&long)).unwrap();
        let mut reader = Reader::open(&long).unwrap();
        for _ in 0..100 {
            writer
                .write(&reader.next_entry().unwrap().unwrap())
                .unwrap();
        }
        let valid = writer.bytes();
        writer.into_inner().set_len(200 << 20).unwrap();
        let (error, peak) = peak_of(|| Record::read(&short).unwrap_err());
        assert!(
            matches!(error, RecordError::Corrupt { index: 100, offset, .. } if offset == valid),
            "{error}"
        );
        assert!(peak < 4 * MB, "refusing 200 MB of zeros held {peak} bytes");
        // Bytes without a zero: refused when the limit of one frame is reached.
        let mut file = std::fs::OpenOptions::new()
            .write(true)
            .open(&short)
            .unwrap();
        std::io::Seek::seek(&mut file, std::io::SeekFrom::Start(valid)).unwrap();
        std::io::Write::write_all(&mut file, &vec![0xA5; 4 * MB]).unwrap();
        drop(file);
        let (error, peak) = peak_of(|| Record::read(&short).unwrap_err());
        assert!(
            matches!(
                error,
                RecordError::Corrupt {
                    index: 100,
                    offset,
                    reason: record::CorruptReason::TooLong { .. },
                } if offset == valid
            ),
            "{error}"
        );
        assert!(
            peak < 4 * MB,
            "refusing 200 MB of garbage held {peak} bytes"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The header of the record at `path`.
fn inspection_header(path: &Path) -> record::RecordHeader {
    Reader::open(path).unwrap().header().clone()
}
