//! A bounded spin before blocking, for lockstep only.
//!
//! In lockstep every process waits for the one before it in the tick's chain (driver → modules
//! → composer → driver), and the answer usually comes within tens of µs. Blocking in an
//! iceoryx2 wait for it costs a wake-up each time, and on a VM a wake-up that crosses to an idle
//! vCPU costs 30-45 µs (BENCHMARKS.md, transport). A [`Spin`] lets a waiting loop re-check its
//! condition for a short budget first, giving the CPU away (`sched_yield`) on every round, so
//! that the processes that have work on the same CPU run at once and the idle vCPU is not put
//! to sleep; past the budget the loop blocks as before. A real-time loop never spins: its
//! budget is zero.
//!
//! A frame found while spinning leaves its notification unconsumed; the next blocking wait
//! returns at once on it, finds nothing new, and blocks for real. The listener stays
//! "notified" meanwhile, so iceoryx2's publishers skip the datagram of later notifications
//! (`iceoryx2-cal`'s event state): spinning also saves the senders a system call.

use crate::rt::monotonic_ns;
use std::time::Duration;

/// A spin budget, started by the first [`Spin::again`] after creation or [`Spin::reset`].
#[derive(Clone, Copy, Debug)]
pub struct Spin {
    budget_ns: u64,
    started_ns: Option<u64>,
}

impl Spin {
    /// A spin of at most `budget` (zero: never spin, block at once).
    pub fn new(budget: Duration) -> Self {
        Self {
            budget_ns: u64::try_from(budget.as_nanos()).unwrap_or(u64::MAX),
            started_ns: None,
        }
    }

    /// Whether the caller should check its condition once more instead of blocking: true
    /// within the budget, after giving the CPU to whatever else is ready to run on it
    /// (`sched_yield`); false once the budget is spent, always with a zero budget, and as soon
    /// as SIGTERM or SIGINT has come, so that the caller's next wait reports it. (A lockstep
    /// chain whose every answer comes within the spin never waits otherwise: without this, a
    /// run's processes went on ticking past its end for up to half a second, until a spin
    /// happened to run out.)
    pub fn again(&mut self) -> bool {
        if self.budget_ns == 0 || crate::waiter::termination_signalled() {
            return false;
        }
        let now = monotonic_ns();
        let started = *self.started_ns.get_or_insert(now);
        if now.saturating_sub(started) >= self.budget_ns {
            return false;
        }
        // SAFETY: sched_yield takes no argument and cannot fail on Linux.
        unsafe {
            libc::sched_yield();
        }
        true
    }

    /// Starts a fresh budget at the next [`Spin::again`] (the loop made progress).
    pub fn reset(&mut self) {
        self.started_ns = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_zero_budget_never_spins() {
        let mut spin = Spin::new(Duration::ZERO);
        assert!(!spin.again());
        spin.reset();
        assert!(!spin.again());
    }

    #[test]
    fn a_budget_ends_and_a_reset_starts_a_new_one() {
        // 20 ms: long against a sched_yield, short for a test; the asserts only need the budget
        // to have started (true) and to have passed after a sleep longer than it (false).
        let mut spin = Spin::new(Duration::from_millis(20));
        assert!(spin.again());
        std::thread::sleep(Duration::from_millis(30));
        assert!(!spin.again());
        assert!(!spin.again());
        spin.reset();
        assert!(spin.again());
    }
}
