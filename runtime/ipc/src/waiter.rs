//! Blocking until new frames arrive, without polling: a [`Waiter`] sleeps in an epoll of its own
//! on the listeners of one or more topics' event services, which publishers notify after each
//! frame.
//!
//! Why not iceoryx2's `WaitSet`: in 0.10 it collects the triggered descriptors into a fresh `Vec`
//! on every wake-up, so every role that waits once a tick (driver and modules, the lockstep
//! composer, the recorder) allocated every tick. The epoll here reads its events into an array
//! on the stack and drains only the listeners that are ready: a wait allocates nothing
//! (`tests/waiter_alloc.rs`).
//!
//! Signals: the node's `HandleTerminationRequests` mode has iceoryx2 catch SIGTERM and SIGINT
//! (they no longer end the process) and record them; the epoll wait is cut short by the signal
//! and reads that record, as the `WaitSet` did. [`Waiter::wait`] returns
//! [`WaitOutcome::TerminationRequested`] then, and on every later call, so that a loop
//! `while let Ready(..) | TimedOut = waiter.wait(..)?` ends when the supervisor asks.

use crate::error::{OpenError, WaitError};
use crate::names::Topic;
use crate::port::{open_answers_listener, open_listener};
use crate::rt::monotonic_ns;
use crate::run_id::RunId;
use crate::service::PrivateIpc;
use frames::{MAX_MODULES, ModuleId, ModuleMask};
use iceoryx2::node::Node;
use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::FileDescriptorBased;
use iceoryx2_bb_posix::signal::SignalHandler;
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// Most topics one [`Waiter`] watches (the width of [`ReadySet`]): a composer watches the active
/// set and every module slot's potential topic, 1 + `frames::MAX_MODULES`.
pub const MAX_WAIT_TOPICS: usize = 64;

/// Set once this process has seen a termination request. iceoryx2 forgets the signal once it has
/// reported it, so the layer remembers it for every later wait.
static TERMINATION: AtomicBool = AtomicBool::new(false);

/// Whether any waiter (or [`crate::IpcNode::termination_requested`]) of this process has seen
/// SIGTERM or SIGINT.
pub fn termination_requested() -> bool {
    TERMINATION.load(Ordering::Relaxed)
}

pub(crate) fn note_termination() {
    TERMINATION.store(true, Ordering::Relaxed);
}

/// The topics, by their index in the list given to [`crate::IpcNode::waiter`], that were
/// notified.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ReadySet(u64);

impl ReadySet {
    /// Whether the topic at `index` was notified.
    pub const fn contains(self, index: usize) -> bool {
        index < MAX_WAIT_TOPICS && self.0 & (1u64 << index) != 0
    }

    /// Whether no topic was notified.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// Indices of the notified topics, ascending.
    pub fn iter(self) -> impl Iterator<Item = usize> {
        (0..MAX_WAIT_TOPICS).filter(move |i| self.contains(*i))
    }

    fn insert(&mut self, index: usize) {
        self.0 |= 1u64 << index;
    }
}

/// How a wait ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WaitOutcome {
    /// At least one topic was notified; read its subscriber.
    Ready(ReadySet),
    /// The timeout passed without a notification.
    TimedOut,
    /// SIGTERM or SIGINT arrived: the process should stop.
    TerminationRequested,
}

/// Blocks until a frame is published on one of its topics, a timeout passes, or termination is
/// requested.
#[derive(Debug)]
pub struct Waiter {
    /// The epoll instance watching every listener's descriptor (level-triggered, the event's
    /// data is the listener's index).
    epoll: OwnedFd,
    listeners: Vec<Listener<PrivateIpc>>,
    topics: Vec<Topic>,
}

fn errno() -> i32 {
    std::io::Error::last_os_error().raw_os_error().unwrap_or(0)
}

/// Whether iceoryx2's signal handler has recorded SIGTERM or SIGINT since it was last asked
/// (its record is cleared by the question: [`note_termination`] keeps it).
pub(crate) fn termination_signalled() -> bool {
    if SignalHandler::termination_requested() {
        note_termination();
    }
    termination_requested()
}

impl Waiter {
    /// A waiter on `topics` (1 to [`MAX_WAIT_TOPICS`]).
    pub fn open(node: &Node<PrivateIpc>, run: &RunId, topics: &[Topic]) -> Result<Self, OpenError> {
        if topics.is_empty() || topics.len() > MAX_WAIT_TOPICS {
            return Err(OpenError::WaitTopicCount {
                requested: topics.len(),
            });
        }
        let listeners = topics
            .iter()
            .map(|topic| open_listener(node, run, *topic))
            .collect::<Result<Vec<_>, _>>()?;
        // SAFETY: a plain system call; the descriptor it returns is ours alone.
        let fd = unsafe { libc::epoll_create1(libc::EPOLL_CLOEXEC) };
        if fd < 0 {
            return Err(OpenError::Epoll(errno()));
        }
        // SAFETY: `fd` is a fresh descriptor nothing else owns.
        let epoll = unsafe { OwnedFd::from_raw_fd(fd) };
        for (index, listener) in listeners.iter().enumerate() {
            let mut event = libc::epoll_event {
                events: libc::EPOLLIN as u32,
                u64: index as u64,
            };
            // SAFETY: only read; the listener (owned by this waiter with the epoll) keeps the
            // descriptor open while the epoll watches it.
            let listener_fd = unsafe { listener.file_descriptor().native_handle() };
            // SAFETY: both descriptors are open; `event` is a valid epoll_event.
            if unsafe { libc::epoll_ctl(fd, libc::EPOLL_CTL_ADD, listener_fd, &mut event) } < 0 {
                return Err(OpenError::Epoll(errno()));
            }
        }
        Ok(Self {
            epoll,
            listeners,
            topics: topics.to_vec(),
        })
    }

    /// The topics watched; a [`ReadySet`] index refers to this list.
    pub fn topics(&self) -> &[Topic] {
        &self.topics
    }

    /// Blocks until at least one topic is notified (returns which, and consumes their
    /// notifications), `timeout` passes, or SIGTERM/SIGINT arrives. A zero timeout only checks.
    ///
    /// Notifications that arrived before the call wake it at once (the epoll is level-triggered
    /// on the listeners' descriptors), so no frame published between two waits is missed.
    pub fn wait(&self, timeout: Duration) -> Result<WaitOutcome, WaitError> {
        if termination_requested() {
            return Ok(WaitOutcome::TerminationRequested);
        }
        let timeout_ns = u64::try_from(timeout.as_nanos()).unwrap_or(u64::MAX);
        let deadline_ns = monotonic_ns().saturating_add(timeout_ns);
        let mut events = [libc::epoll_event { events: 0, u64: 0 }; MAX_WAIT_TOPICS];
        loop {
            if termination_signalled() {
                return Ok(WaitOutcome::TerminationRequested);
            }
            let remaining_ns = deadline_ns.saturating_sub(monotonic_ns());
            let spec = libc::timespec {
                tv_sec: (remaining_ns / 1_000_000_000).min(i64::MAX as u64) as libc::time_t,
                tv_nsec: (remaining_ns % 1_000_000_000) as libc::c_long,
            };
            let forever = deadline_ns == u64::MAX;
            // SAFETY: `events` holds MAX_WAIT_TOPICS entries; `spec` is a valid timespec.
            let ready = unsafe {
                libc::epoll_pwait2(
                    self.epoll.as_raw_fd(),
                    events.as_mut_ptr(),
                    MAX_WAIT_TOPICS as libc::c_int,
                    if forever { std::ptr::null() } else { &spec },
                    std::ptr::null(),
                )
            };
            if ready < 0 {
                match errno() {
                    // Cut by a signal: the next round tells whether it was SIGTERM/SIGINT.
                    libc::EINTR => continue,
                    error => return Err(WaitError::Epoll(error)),
                }
            }
            let mut set = ReadySet::default();
            for event in &events[..ready as usize] {
                let index = event.u64 as usize;
                let count = self.listeners[index]
                    .try_wait(|_| {})
                    .map_err(WaitError::Drain)?;
                if count > 0 {
                    set.insert(index);
                }
            }
            if !set.is_empty() {
                return Ok(WaitOutcome::Ready(set));
            }
            if monotonic_ns() >= deadline_ns {
                return Ok(WaitOutcome::TimedOut);
            }
        }
    }
}

/// The module slots whose answers woke an [`AnswerListener`] wait: a fixed-size mask over the
/// slots named by the answers' event ids ([`crate::answer_event_id`]), plus whether some answer
/// named no slot ([`crate::ANSWER_ANY_SLOT`], or an id out of range), so that every slot must
/// be read. Many answers of one slot before a wait coalesce into one activation (iceoryx2's
/// event state is a bit set with counts): the slot is in the mask once, and its topic, read once,
/// holds the newest frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Answers {
    slots: ModuleMask,
    any_slot: bool,
    notifications: u64,
}

impl Answers {
    /// The answers of the event ids `ids`, as a wait would collect them.
    pub fn of_event_ids(ids: impl IntoIterator<Item = usize>) -> Self {
        let mut answers = Self::default();
        for id in ids {
            answers.note(id, 1);
        }
        answers
    }

    fn note(&mut self, id: usize, count: u64) {
        self.notifications += count;
        match id.checked_sub(1) {
            Some(slot) if slot < MAX_MODULES => {
                self.slots = self.slots.with(ModuleId(slot as u8));
            }
            _ => self.any_slot = true,
        }
    }

    /// The slots named by the answers that woke the wait.
    pub const fn slots(self) -> ModuleMask {
        self.slots
    }

    /// Whether some answer named no slot: its writer is not known, every slot must be read.
    pub const fn any_slot(self) -> bool {
        self.any_slot
    }

    /// The slots of `present` to read: those named, or all of them when some answer named none.
    pub const fn to_read(self, present: ModuleMask) -> ModuleMask {
        if self.any_slot {
            present
        } else {
            ModuleMask(self.slots.0 & present.0)
        }
    }

    /// How many notifications were consumed (coalesced ones counted each).
    pub const fn notifications(self) -> u64 {
        self.notifications
    }

    /// Whether no notification came (the timeout passed, or a signal cut the wait short).
    pub const fn is_empty(self) -> bool {
        self.notifications == 0
    }
}

/// Blocks until any module of the run publishes a potential frame (every module's publisher
/// notifies the run's answers service too, with its slot's event id), a timeout passes, or a
/// signal arrives: the real-time composer's wait for its modules' answers to a sensor frame. One
/// listener, no wait set, and the woken slots are gathered into a mask on the stack, so a wait
/// allocates nothing (see `tests/waiter_alloc.rs`).
#[derive(Debug)]
pub struct AnswerListener {
    listener: Listener<PrivateIpc>,
}

impl AnswerListener {
    /// A listener on run `run`'s answers.
    pub fn open(node: &Node<PrivateIpc>, run: &RunId) -> Result<Self, OpenError> {
        Ok(Self {
            listener: open_answers_listener(node, run)?,
        })
    }

    /// Waits at most `timeout` for answers; consumes every pending notification and returns
    /// which slots they named (empty: the timeout passed, or a signal cut the wait short; the
    /// caller checks its clock and [`termination_requested`] anyway). Notifications sent before
    /// the call wake it at once. A slot's notification follows its frame's send, so the frame is
    /// on the slot's topic when the slot is reported.
    pub fn wait(&self, timeout: Duration) -> Result<Answers, WaitError> {
        let mut answers = Answers::default();
        match self.listener.timed_wait(
            |event| answers.note(event.id.as_value(), event.count),
            timeout,
        ) {
            Ok(_) => Ok(answers),
            Err(iceoryx2::port::listener::ListenerWaitError::InterruptSignal) => Ok(answers),
            Err(error) => Err(WaitError::Drain(error)),
        }
    }

    /// [`AnswerListener::wait`] without blocking: the answers pending now.
    pub fn try_wait(&self) -> Result<Answers, WaitError> {
        let mut answers = Answers::default();
        match self
            .listener
            .try_wait(|event| answers.note(event.id.as_value(), event.count))
        {
            Ok(_) => Ok(answers),
            Err(iceoryx2::port::listener::ListenerWaitError::InterruptSignal) => Ok(answers),
            Err(error) => Err(WaitError::Drain(error)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ready_set_reports_exactly_the_inserted_indices() {
        let mut ready = ReadySet::default();
        assert!(ready.is_empty());
        ready.insert(0);
        ready.insert(5);
        ready.insert(31);
        assert_eq!(ready.iter().collect::<Vec<_>>(), vec![0, 5, 31]);
        assert!(!ready.contains(1));
        assert!(!ready.contains(32));
    }

    #[test]
    fn answers_name_the_slots_of_their_event_ids_and_an_unnamed_one_reads_all() {
        // Slot s notifies with id s + 1.
        let answers = Answers::of_event_ids([4, 18]);
        assert_eq!(
            answers.slots(),
            ModuleMask::of(&[ModuleId(3), ModuleId(17)])
        );
        assert!(!answers.any_slot());
        assert_eq!(answers.notifications(), 2);
        let present = ModuleMask::of(&[ModuleId(0), ModuleId(3), ModuleId(17), ModuleId(31)]);
        assert_eq!(
            answers.to_read(present),
            ModuleMask::of(&[ModuleId(3), ModuleId(17)])
        );
        // Only slots of the launch are read.
        assert_eq!(
            answers.to_read(ModuleMask::of(&[ModuleId(3)])),
            ModuleMask::of(&[ModuleId(3)])
        );
        // Id 0 (a plain notify) and an id past the last slot name no slot: read them all.
        for unnamed in [crate::ANSWER_ANY_SLOT, MAX_MODULES + 1, 255] {
            let answers = Answers::of_event_ids([4, unnamed]);
            assert!(answers.any_slot(), "id {unnamed}");
            assert_eq!(answers.to_read(present), present, "id {unnamed}");
        }
        assert_eq!(
            Answers::of_event_ids([crate::answer_event_id(ModuleId(31))]).slots(),
            ModuleMask::of(&[ModuleId(31)])
        );
        assert!(Answers::default().is_empty());
    }
}
