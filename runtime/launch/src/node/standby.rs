//! Hot standbys of the built-in modules (`standby = true` in the launch description).
//!
//! A module with a standby keeps an **input log**: a shared-memory file (a `memfd` the
//! supervisor creates once per module and hands to every process of that module, primary or
//! standby, of every generation) holding, for every tick the primary stepped, the sensor frame
//! and the module control it stepped it with, in order. The primary appends the record before it
//! steps (the append is committed by one release store of the count), so a record in the log is a
//! tick the primary has stepped or was about to; it marks the record once it has published the
//! tick's event (MapNavi).
//!
//! The standby follows the log: woken by the primary's answers (its module's potential topic),
//! it steps every record it has not stepped, in order, in shadow, publishing nothing. It never
//! misses a tick and never sees one the primary did not step (not even with the control of
//! another tick): its state is the primary's, whatever the load and in real time too. A fresh
//! standby (or a primary restarted without one) replays the log from the first record, and so
//! starts with the state the module has now.
//!
//! Takeover: the supervisor reaps the dead primary, then publishes a restart notice naming the
//! module's slot and the standby's generation (which is above the primary's: the composer takes
//! its frames and never a dead generation's after them). The standby, woken by the notice,
//! steps what is left of the log, publishes the frame of the last logged tick at once (the
//! tick the primary may not have answered; one it had answered is the same frame again), with
//! that tick's event only if the primary had not marked it published, then goes on as the
//! primary, appending to the log itself.

use super::{NodeArgs, POLL, Status};
use frames::{
    ModuleControlFrame, ModuleId, NodeState, PotentialFrame, RunNoticeFrame, SensorFrame,
};
use ipc::{IpcNode, Topic, WaitOutcome, topics};
use modules::{Behaviour, ModuleInput};
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd, RawFd};
use std::sync::atomic::{AtomicU64, Ordering};

const MAGIC: u64 = u64::from_le_bytes(*b"pfnavIL1");

/// The log's header, at offset 0 of the file.
#[repr(C)]
struct Header {
    magic: u64,
    record_size: u64,
    capacity: u64,
    /// Records committed (release store after the record is written).
    count: AtomicU64,
    reserved: [u64; 4],
}

/// One stepped tick.
#[repr(C)]
struct Record {
    sensor: SensorFrame,
    control: ModuleControlFrame,
    /// 1 once the primary has published this tick's event.
    event_published: AtomicU64,
}

const HEADER_SIZE: usize = std::mem::size_of::<Header>();
const RECORD_SIZE: usize = std::mem::size_of::<Record>();

fn file_size(capacity: u64) -> usize {
    HEADER_SIZE + RECORD_SIZE * capacity as usize
}

/// Creates a module's input log for `capacity` ticks (the scenario's step limit and a margin):
/// a sealed-size anonymous shared-memory file, close-on-exec (the supervisor hands it to the
/// module's processes only, [`inherit`]). Its pages are only allocated as records are written.
pub fn create_log(name: &str, capacity: u64) -> std::io::Result<OwnedFd> {
    let label = std::ffi::CString::new(format!("pfnav-inputs-{name}"))
        .map_err(|_| std::io::Error::other("a process name with a NUL byte"))?;
    // SAFETY: memfd_create takes a NUL-terminated name and flags.
    let fd = unsafe { libc::memfd_create(label.as_ptr(), libc::MFD_CLOEXEC) };
    if fd < 0 {
        return Err(std::io::Error::last_os_error());
    }
    // SAFETY: a fresh descriptor that nothing else owns.
    let fd = unsafe { OwnedFd::from_raw_fd(fd) };
    let size = file_size(capacity);
    // SAFETY: ftruncate on our own descriptor.
    if unsafe { libc::ftruncate(fd.as_raw_fd(), size as libc::off_t) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    let map = Mapping::new(fd.as_raw_fd(), size)?;
    // SAFETY: the mapping is at least a header long, page-aligned, and ours alone yet.
    unsafe {
        let header = map.base.cast::<Header>();
        std::ptr::write(
            header,
            Header {
                magic: MAGIC,
                record_size: RECORD_SIZE as u64,
                capacity,
                count: AtomicU64::new(0),
                reserved: [0; 4],
            },
        );
    }
    Ok(fd)
}

/// Called between fork and exec of a module's process: keeps `fd` open across exec. Only
/// async-signal-safe calls (fcntl).
pub fn inherit(fd: RawFd) -> std::io::Result<()> {
    // SAFETY: fcntl on a descriptor the parent owns; clears close-on-exec in the child only.
    if unsafe { libc::fcntl(fd, libc::F_SETFD, 0) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(())
}

struct Mapping {
    base: *mut u8,
    len: usize,
}

impl Mapping {
    fn new(fd: RawFd, len: usize) -> std::io::Result<Self> {
        // SAFETY: a shared mapping of `len` bytes of a file at least that long.
        let base = unsafe {
            libc::mmap(
                std::ptr::null_mut(),
                len,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_SHARED,
                fd,
                0,
            )
        };
        if base == libc::MAP_FAILED {
            return Err(std::io::Error::last_os_error());
        }
        Ok(Self {
            base: base.cast(),
            len,
        })
    }
}

impl Drop for Mapping {
    fn drop(&mut self) {
        // SAFETY: our own mapping, unmapped once.
        unsafe {
            libc::munmap(self.base.cast(), self.len);
        }
    }
}

/// A module's input log, as its processes see it.
pub(crate) struct InputLog {
    map: Mapping,
    capacity: u64,
}

impl std::fmt::Debug for InputLog {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("InputLog")
            .field("capacity", &self.capacity)
            .field("count", &self.count())
            .finish()
    }
}

impl InputLog {
    /// Opens the log the supervisor handed over as descriptor `fd`.
    pub(crate) fn open(fd: RawFd) -> anyhow::Result<Self> {
        // SAFETY: fstat into a zeroed struct.
        let mut stat: libc::stat = unsafe { std::mem::zeroed() };
        // SAFETY: fstat on a descriptor number; an invalid one fails with EBADF.
        if unsafe { libc::fstat(fd, &mut stat) } != 0 {
            anyhow::bail!("--input-log-fd {fd}: {}", std::io::Error::last_os_error());
        }
        let len = stat.st_size as usize;
        if len < HEADER_SIZE {
            anyhow::bail!("--input-log-fd {fd}: {len} bytes is no input log");
        }
        let map = Mapping::new(fd, len)?;
        // SAFETY: at least a header long; the supervisor wrote it before any process started.
        let header = unsafe { &*map.base.cast::<Header>() };
        if header.magic != MAGIC
            || header.record_size != RECORD_SIZE as u64
            || file_size(header.capacity) > len
        {
            anyhow::bail!("--input-log-fd {fd}: not an input log of this pfnav build");
        }
        let capacity = header.capacity;
        Ok(Self { map, capacity })
    }

    fn header(&self) -> &Header {
        // SAFETY: checked in `open`; the header's mutable part is atomic.
        unsafe { &*self.map.base.cast::<Header>() }
    }

    fn record(&self, index: u64) -> *mut Record {
        debug_assert!(index < self.capacity);
        // SAFETY: within the mapping (index below the capacity checked in `open`).
        unsafe {
            self.map
                .base
                .add(HEADER_SIZE + RECORD_SIZE * index as usize)
                .cast::<Record>()
        }
    }

    /// Records committed.
    pub(crate) fn count(&self) -> u64 {
        self.header().count.load(Ordering::Acquire)
    }

    /// Record `index` (below [`Self::count`]): the sensor frame and control the primary stepped.
    fn read(&self, index: u64) -> (SensorFrame, ModuleControlFrame) {
        let record = self.record(index);
        // SAFETY: a committed record is never written again (but its atomic flag).
        unsafe {
            (
                std::ptr::read(std::ptr::addr_of!((*record).sensor)),
                std::ptr::read(std::ptr::addr_of!((*record).control)),
            )
        }
    }

    fn event_published(&self, index: u64) -> bool {
        let record = self.record(index);
        // SAFETY: an atomic in the mapping.
        unsafe { (*std::ptr::addr_of!((*record).event_published)).load(Ordering::Acquire) != 0 }
    }

    /// The primary, before stepping: commits the tick's inputs. False when the log is full (the
    /// run went past its step limit): the standby then cannot follow any further.
    pub(crate) fn append(&mut self, sensor: &SensorFrame, control: &ModuleControlFrame) -> bool {
        let index = self.count();
        if index >= self.capacity {
            return false;
        }
        let record = self.record(index);
        // SAFETY: the one writer (the primary; the supervisor never runs two) writes a record
        // past the committed count, which no reader reads yet.
        unsafe {
            std::ptr::write(
                record,
                Record {
                    sensor: *sensor,
                    control: *control,
                    event_published: AtomicU64::new(0),
                },
            );
        }
        self.header().count.store(index + 1, Ordering::Release);
        true
    }

    /// The primary, once it has published the last record's event.
    pub(crate) fn mark_event_published(&self) {
        let Some(index) = self.count().checked_sub(1) else {
            return;
        };
        let record = self.record(index);
        // SAFETY: an atomic in the mapping.
        unsafe { (*std::ptr::addr_of!((*record).event_published)).store(1, Ordering::Release) }
    }
}

/// What a process that replayed the log resumes with: the frame of the last logged tick and
/// whether its event still has to be published.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Resume {
    pub frame: PotentialFrame,
    pub publish_event: bool,
}

/// Steps the module over the log's records it has not stepped yet.
pub(crate) struct Shadow {
    stepped: u64,
    last: Option<PotentialFrame>,
}

impl Shadow {
    pub(crate) fn new() -> Self {
        Self {
            stepped: 0,
            last: None,
        }
    }

    /// Steps every record not stepped yet; returns how many.
    pub(crate) fn catch_up(&mut self, log: &InputLog, behaviour: &mut dyn Behaviour) -> u64 {
        let count = log.count();
        let from = self.stepped;
        while self.stepped < count {
            let (sensor, control) = log.read(self.stepped);
            let mut frame = behaviour.step(&ModuleInput {
                sensors: &sensor,
                control: &control,
            });
            frame.header.tick = sensor.header.tick;
            frame.header.stamp_ns = sensor.header.stamp_ns;
            self.last = Some(frame);
            self.stepped += 1;
        }
        count - from
    }

    /// The last tick stepped.
    pub(crate) fn last_tick(&self) -> Option<frames::Tick> {
        self.last.map(|f| f.header.tick)
    }

    /// After the last catch-up: what to publish on taking over.
    pub(crate) fn resume(&self, log: &InputLog) -> Option<Resume> {
        let frame = self.last?;
        let published = self.stepped.checked_sub(1).map(|i| log.event_published(i));
        Some(Resume {
            frame,
            publish_event: frame.event().is_some() && published == Some(false),
        })
    }
}

/// Before a module process with an input log serves: a primary (a restarted one) replays the
/// log; a standby reports ready, follows the log in shadow and returns once the supervisor
/// promotes it. `Ok(None)` when termination was asked for first; else what to publish at once.
pub(super) fn prepare(
    node: &IpcNode,
    args: &NodeArgs,
    module: ModuleId,
    log: &InputLog,
    behaviour: &mut dyn Behaviour,
    status: &mut Status,
) -> anyhow::Result<Option<Option<Resume>>> {
    let mut shadow = Shadow::new();
    if !args.standby {
        let replayed = shadow.catch_up(log, behaviour);
        tracing::debug!(replayed, "input log replayed");
        return Ok(Some(shadow.resume(log)));
    }
    // Notices with a buffer: the promotion must not be overwritten by a later notice before we
    // read it.
    let notices = node.recording_subscriber::<RunNoticeFrame>(topics::NOTICES)?;
    // The primary commits a record before it answers: its answer wakes us to step it.
    let waiter = node.waiter(&[Topic::Potential(module), Topic::Notices])?;
    status.publish(NodeState::Ready);
    loop {
        let stepped = shadow.catch_up(log, behaviour);
        if stepped > 0 {
            let counters = status.counters();
            counters.ticks += stepped;
            counters.header.tick = shadow.last_tick().unwrap_or(0);
        }
        let mut promoted = false;
        notices.drain(|notice| promoted |= promotes(notice, module, args.generation));
        if promoted {
            let stepped = shadow.catch_up(log, behaviour);
            status.counters().standby = 0;
            tracing::info!(
                generation = args.generation,
                last_tick = shadow.last_tick(),
                stepped_at_takeover = stepped,
                "promoted: taking over from the primary"
            );
            return Ok(Some(shadow.resume(log)));
        }
        if let WaitOutcome::TerminationRequested = waiter.wait(POLL)? {
            return Ok(None);
        }
        status.heartbeat();
    }
}

/// Whether `notice` promotes the standby of module `module` at `generation`: the supervisor's
/// restart notice for its slot and exactly its generation.
pub(crate) fn promotes(notice: &frames::RunNoticeFrame, module: ModuleId, generation: u32) -> bool {
    notice.kind == frames::NoticeKind::Restart.code()
        && notice.module == module.0
        && notice.generation == generation
}

#[cfg(test)]
mod tests {
    use super::*;
    use frames::DirectionGrid;
    use modules::{Avoid, AvoidConfig};

    fn sensors(tick: u64) -> SensorFrame {
        let mut s = SensorFrame::empty(DirectionGrid::paper(), 0.0);
        s.header.tick = tick;
        for (i, r) in s.ranges_cm.iter_mut().enumerate() {
            *r = 20.0 + ((tick as usize * 7 + i * 13) % 60) as f64;
        }
        s.motor_v_cm_s = 5.0;
        s
    }

    #[test]
    fn a_standby_replaying_the_log_has_the_primarys_state_and_resumes_its_last_tick() {
        let fd = create_log("test", 64).unwrap();
        let mut writer = InputLog::open(fd.as_raw_fd()).unwrap();
        let reader = InputLog::open(fd.as_raw_fd()).unwrap();
        let mut primary = Avoid::new(AvoidConfig::default());
        let mut standby = Avoid::new(AvoidConfig::default());
        let mut shadow = Shadow::new();
        let control = ModuleControlFrame {
            epoch: 1,
            ..ModuleControlFrame::default()
        };
        let mut last = None;
        for tick in 0..40 {
            let s = sensors(tick);
            assert!(writer.append(&s, &control));
            let mut f = primary.step(&ModuleInput {
                sensors: &s,
                control: &control,
            });
            f.header.tick = tick;
            last = Some(f);
            // The standby lags: it catches up every third tick only.
            if tick % 3 == 0 {
                shadow.catch_up(&reader, &mut standby);
            }
        }
        shadow.catch_up(&reader, &mut standby);
        assert_eq!(reader.count(), 40);
        let resume = shadow.resume(&reader).unwrap();
        assert_eq!(resume.frame, last.unwrap());
        // The next tick is stepped alike by both.
        let s = sensors(40);
        let input = ModuleInput {
            sensors: &s,
            control: &control,
        };
        assert_eq!(primary.step(&input), standby.step(&input));
    }

    #[test]
    fn a_full_log_refuses_and_a_foreign_descriptor_is_no_log() {
        let fd = create_log("test", 2).unwrap();
        let mut log = InputLog::open(fd.as_raw_fd()).unwrap();
        let c = ModuleControlFrame::default();
        assert!(log.append(&sensors(0), &c));
        assert!(log.append(&sensors(1), &c));
        assert!(!log.append(&sensors(2), &c));
        assert_eq!(log.count(), 2);
        assert!(!log.event_published(1));
        log.mark_event_published();
        assert!(log.event_published(1));
        let file = std::fs::File::open("/proc/self/exe").unwrap();
        assert!(InputLog::open(file.as_raw_fd()).is_err());
        assert!(InputLog::open(-1).is_err());
    }
}
