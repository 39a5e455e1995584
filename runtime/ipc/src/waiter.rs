//! Blocking until new frames arrive, without polling: a [`Waiter`] sleeps in an iceoryx2
//! `WaitSet` on the event services of one or more topics, which publishers notify after each
//! frame.
//!
//! Signals: while a process waits in a `WaitSet`, iceoryx2 handles SIGTERM and SIGINT itself (they
//! no longer end the process) and reports them to the waiter. [`Waiter::wait`] returns
//! [`WaitOutcome::TerminationRequested`] then, and on every later call, so that a loop
//! `while let Ready(..) | TimedOut = waiter.wait(..)?` ends when the supervisor asks.

use crate::error::{OpenError, WaitError};
use crate::names::Topic;
use crate::port::{open_answers_listener, open_listener};
use crate::rt::monotonic_ns;
use crate::run_id::RunId;
use crate::service::PrivateIpc;
use iceoryx2::node::Node;
use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::{
    CallbackProgression, SignalHandlingMode, WaitSet, WaitSetBuilder, WaitSetGuard,
};
use iceoryx2::waitset::WaitSetRunResult;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// Most topics one [`Waiter`] watches (the width of [`ReadySet`]).
pub const MAX_WAIT_TOPICS: usize = 32;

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
pub struct ReadySet(u32);

impl ReadySet {
    /// Whether the topic at `index` was notified.
    pub const fn contains(self, index: usize) -> bool {
        index < MAX_WAIT_TOPICS && self.0 & (1 << index) != 0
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
        self.0 |= 1 << index;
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
    waitset: WaitSet<PrivateIpc>,
    listeners: Vec<Listener<PrivateIpc>>,
    topics: Vec<Topic>,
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
        let waitset = WaitSetBuilder::new()
            .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
            .create::<PrivateIpc>()
            .map_err(OpenError::WaitSet)?;
        Ok(Self {
            waitset,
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
    /// Notifications that arrived before the call wake it at once, so no frame published between
    /// two waits is missed.
    pub fn wait(&self, timeout: Duration) -> Result<WaitOutcome, WaitError> {
        if termination_requested() {
            return Ok(WaitOutcome::TerminationRequested);
        }
        let timeout_ns = u64::try_from(timeout.as_nanos()).unwrap_or(u64::MAX);
        let deadline_ns = monotonic_ns().saturating_add(timeout_ns);
        loop {
            let remaining = if deadline_ns == u64::MAX {
                Duration::MAX
            } else {
                Duration::from_nanos(deadline_ns.saturating_sub(monotonic_ns()))
            };
            // Attached for this wait only: a guard borrows both the wait set and the listener,
            // which could not then live in the same struct. Attaching costs two epoll_ctl calls;
            // the guards live on the stack, so a wait allocates nothing of ours (a real-time
            // loop waits here every tick).
            let run = {
                let mut guards: [Option<WaitSetGuard<'_, '_, PrivateIpc>>; MAX_WAIT_TOPICS] =
                    std::array::from_fn(|_| None);
                for (guard, listener) in guards.iter_mut().zip(&self.listeners) {
                    *guard = Some(
                        self.waitset
                            .attach_notification(listener)
                            .map_err(WaitError::Attach)?,
                    );
                }
                self.waitset
                    .wait_and_process_once_with_timeout(
                        |_| CallbackProgression::Continue,
                        remaining,
                    )
                    .map_err(WaitError::Run)?
            };
            match run {
                WaitSetRunResult::TerminationRequest => {
                    note_termination();
                    return Ok(WaitOutcome::TerminationRequested);
                }
                // The sleep was cut by some signal. The next round's check tells whether it was
                // SIGTERM/SIGINT (iceoryx2 then answers TerminationRequest) or another one.
                WaitSetRunResult::Interrupt => continue,
                WaitSetRunResult::StopRequest | WaitSetRunResult::AllEventsHandled => {}
            }
            let ready = self.drain()?;
            if !ready.is_empty() {
                return Ok(WaitOutcome::Ready(ready));
            }
            if monotonic_ns() >= deadline_ns {
                return Ok(WaitOutcome::TimedOut);
            }
        }
    }

    /// Consumes every pending notification; returns the topics that had any.
    fn drain(&self) -> Result<ReadySet, WaitError> {
        let mut ready = ReadySet::default();
        for (index, listener) in self.listeners.iter().enumerate() {
            let count = listener.try_wait(|_| {}).map_err(WaitError::Drain)?;
            if count > 0 {
                ready.insert(index);
            }
        }
        Ok(ready)
    }
}

/// Blocks until any module of the run publishes a potential frame (every module's publisher
/// notifies the run's answers service too), a timeout passes, or a signal arrives: the real-time
/// composer's wait for its modules' answers to a sensor frame. One listener, no wait set, so a
/// wait allocates nothing (see `tests/waiter_alloc.rs`).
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

    /// Waits at most `timeout` for answers; consumes every pending notification and returns how
    /// many there were (0: the timeout passed, or a signal cut the wait short; the caller checks
    /// its clock and [`termination_requested`] anyway). Notifications sent before the call wake
    /// it at once.
    pub fn wait(&self, timeout: Duration) -> Result<u64, WaitError> {
        match self.listener.timed_wait(|_| {}, timeout) {
            Ok(count) => Ok(count),
            Err(iceoryx2::port::listener::ListenerWaitError::InterruptSignal) => Ok(0),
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
}
