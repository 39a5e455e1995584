//! When a dead process starts again: the restart window, the most restarts it allows and the
//! backoff, as a small type the supervisor keeps per process.
//!
//! Pure: it is told when the process died and answers when its next generation starts (a due
//! time the supervisor's event loop waits for, never a sleep) or that the process has died too
//! often. It reads no clock: the time is an argument, any `Instant` the caller took.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// What to do about one death.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RestartDecision {
    /// Start the next generation at this time (the death's time plus the backoff).
    RestartAt(Instant),
    /// It died `deaths` times within the window (this death included), more than the policy
    /// allows: do not restart it.
    GiveUp {
        /// Deaths within the window, this one included.
        deaths: usize,
    },
}

/// The restart window, the most restarts within it, and the backoff of one process, with the
/// times of its restarts still inside the window.
///
/// A death at time t first forgets the restarts more than `window` before t; if `max_restarts`
/// remain, the process is given up; otherwise it restarts after `backoff_ms` doubled for each
/// restart still in the window, at most `max_backoff_ms`. A restart asked for by hand is not a
/// death and is not counted ([`RestartWindow::on_death`] is not called for it).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RestartWindow {
    window: Duration,
    max_restarts: u32,
    backoff_ms: u64,
    max_backoff_ms: u64,
    /// Restart times within the window, oldest first (at most `max_restarts` of them).
    recent: VecDeque<Instant>,
}

impl RestartWindow {
    /// A policy of at most `max_restarts` restarts within `window`, waiting `backoff_ms`
    /// doubled per restart in the window, at most `max_backoff_ms`.
    pub fn new(window: Duration, max_restarts: u32, backoff_ms: u64, max_backoff_ms: u64) -> Self {
        Self {
            window,
            max_restarts,
            backoff_ms,
            max_backoff_ms,
            recent: VecDeque::new(),
        }
    }

    /// The process died at `died_at`: when it starts again, or that it is given up. A restart
    /// counts from the time of the death it answers, so the window and the backoff do not
    /// depend on how late the caller looks.
    pub fn on_death(&mut self, died_at: Instant) -> RestartDecision {
        while self
            .recent
            .front()
            .is_some_and(|&t| died_at.saturating_duration_since(t) > self.window)
        {
            self.recent.pop_front();
        }
        if self.recent.len() >= self.max_restarts as usize {
            return RestartDecision::GiveUp {
                deaths: self.recent.len() + 1,
            };
        }
        let wait = backoff(self.backoff_ms, self.recent.len(), self.max_backoff_ms);
        // A due time past what an `Instant` holds (only a cap of centuries could ask for one)
        // would never come: that is giving up, said at once rather than by a panic.
        let Some(at) = died_at.checked_add(wait) else {
            return RestartDecision::GiveUp {
                deaths: self.recent.len() + 1,
            };
        };
        self.recent.push_back(died_at);
        RestartDecision::RestartAt(at)
    }

    /// Restarts counted in the window as of the last death.
    pub fn recent_restarts(&self) -> usize {
        self.recent.len()
    }
}

/// The wait before a restart: `backoff_ms` doubled for each of the `recent_restarts` already in
/// the window, at most `max_backoff_ms`; saturating, so no setting overflows.
pub fn backoff(backoff_ms: u64, recent_restarts: usize, max_backoff_ms: u64) -> Duration {
    // 2^16 already takes any base of at least 1 ms past a minute; a larger shift would only
    // overflow the multiplier.
    let doubled = backoff_ms.saturating_mul(1u64 << recent_restarts.min(16));
    Duration::from_millis(doubled.min(max_backoff_ms))
}

#[cfg(test)]
mod tests {
    use super::*;

    const MAX: u64 = 60_000;

    /// Times as offsets from one base: the policy only compares and adds them.
    fn at(base: Instant, ms: u64) -> Instant {
        base + Duration::from_millis(ms)
    }

    fn restart_ms(base: Instant, decision: RestartDecision) -> u64 {
        match decision {
            RestartDecision::RestartAt(t) => t.duration_since(base).as_millis() as u64,
            RestartDecision::GiveUp { deaths } => panic!("gave up after {deaths} deaths"),
        }
    }

    #[test]
    fn backoff_doubles_per_recent_restart_and_never_passes_the_bound() {
        let cases = [
            (0, 0, 0),
            (100, 0, 100),
            (100, 1, 200),
            (100, 3, 800),
            (100, 9, 51_200),
            (100, 10, MAX),
            (100, 100, MAX),
            (100, usize::MAX, MAX),
            (MAX, 5, MAX),
            (1, 16, MAX),
            (1, 15, 32_768),
            (u64::MAX, 0, MAX),
            (u64::MAX, usize::MAX, MAX),
        ];
        for (base, recent, expected_ms) in cases {
            assert_eq!(
                backoff(base, recent, MAX),
                Duration::from_millis(expected_ms),
                "backoff({base}, {recent})"
            );
        }
    }

    #[test]
    fn restarts_wait_their_growing_backoff_from_the_death() {
        let base = Instant::now();
        let mut policy = RestartWindow::new(Duration::from_secs(60), 10, 100, MAX);
        // Deaths 1 s apart: each restart counts from its own death.
        let waits: Vec<u64> = (0..5)
            .map(|i| restart_ms(base, policy.on_death(at(base, i * 1_000))) - i * 1_000)
            .collect();
        assert_eq!(waits, [100, 200, 400, 800, 1_600]);
        assert_eq!(policy.recent_restarts(), 5);
    }

    #[test]
    fn no_backoff_restarts_at_the_death() {
        let base = Instant::now();
        let mut policy = RestartWindow::new(Duration::from_secs(60), 3, 0, MAX);
        for i in 0..3 {
            assert_eq!(
                policy.on_death(at(base, i)),
                RestartDecision::RestartAt(at(base, i))
            );
        }
    }

    #[test]
    fn the_backoff_stops_growing_at_its_cap() {
        let base = Instant::now();
        let mut policy = RestartWindow::new(Duration::from_secs(3_600), 1_000, 1_000, MAX);
        let mut last = 0;
        for i in 0..40 {
            let died = i * 10;
            last = restart_ms(base, policy.on_death(at(base, died))) - died;
            assert!(last <= MAX, "restart {i} waits {last} ms");
        }
        assert_eq!(last, MAX);
    }

    #[test]
    fn the_largest_backoff_setting_neither_overflows_nor_waits_past_the_cap() {
        let base = Instant::now();
        let mut policy = RestartWindow::new(Duration::from_secs(3_600), 1_000, u64::MAX, MAX);
        for i in 0..20 {
            assert_eq!(
                policy.on_death(at(base, i)),
                RestartDecision::RestartAt(at(base, i + MAX)),
                "death {i}"
            );
        }
        // Even uncapped, the largest setting is a due time (or a refusal), never an overflow.
        let mut uncapped = RestartWindow::new(Duration::from_secs(1), 5, u64::MAX, u64::MAX);
        for i in 0..5 {
            match uncapped.on_death(at(base, i)) {
                RestartDecision::RestartAt(t) => {
                    assert_eq!(
                        t.duration_since(at(base, i)),
                        Duration::from_millis(u64::MAX)
                    )
                }
                RestartDecision::GiveUp { deaths } => assert_eq!(deaths, i as usize + 1),
            }
        }
    }

    #[test]
    fn one_death_more_than_the_window_allows_gives_up() {
        let base = Instant::now();
        let mut policy = RestartWindow::new(Duration::from_secs(10), 3, 0, MAX);
        for i in 0..3 {
            assert!(matches!(
                policy.on_death(at(base, i * 1_000)),
                RestartDecision::RestartAt(_)
            ));
        }
        assert_eq!(
            policy.on_death(at(base, 3_000)),
            RestartDecision::GiveUp { deaths: 4 }
        );
        // A refused death is not a restart: the count stays at the limit.
        assert_eq!(policy.recent_restarts(), 3);
        assert_eq!(
            policy.on_death(at(base, 4_000)),
            RestartDecision::GiveUp { deaths: 4 }
        );
    }

    #[test]
    fn no_restarts_allowed_gives_up_at_the_first_death() {
        let base = Instant::now();
        let mut policy = RestartWindow::new(Duration::from_secs(10), 0, 0, MAX);
        assert_eq!(policy.on_death(base), RestartDecision::GiveUp { deaths: 1 });
    }

    #[test]
    fn restarts_older_than_the_window_are_forgotten_and_the_backoff_resets() {
        let base = Instant::now();
        let mut policy = RestartWindow::new(Duration::from_secs(10), 2, 100, MAX);
        assert_eq!(restart_ms(base, policy.on_death(at(base, 0))), 100);
        assert_eq!(restart_ms(base, policy.on_death(at(base, 5_000))), 5_200);
        // Exactly the window after the first: still inside it (older than the window is out).
        assert_eq!(
            policy.on_death(at(base, 10_000)),
            RestartDecision::GiveUp { deaths: 3 }
        );
        // Just past it, the first is forgotten: one left in the window, backoff 200.
        assert_eq!(restart_ms(base, policy.on_death(at(base, 10_001))), 10_201);
        assert_eq!(policy.recent_restarts(), 2);
        // Long after every restart: the window is empty, the backoff back at its base.
        assert_eq!(restart_ms(base, policy.on_death(at(base, 60_000))), 60_100);
        assert_eq!(policy.recent_restarts(), 1);
    }

    #[test]
    fn a_death_reported_out_of_order_counts_in_the_window() {
        // The supervisor reaps in its loop; two deaths may reach it in either order. An earlier
        // time than the newest restart must neither panic nor drop that restart.
        let base = Instant::now();
        let mut policy = RestartWindow::new(Duration::from_secs(10), 5, 0, MAX);
        policy.on_death(at(base, 5_000));
        assert_eq!(
            policy.on_death(at(base, 4_000)),
            RestartDecision::RestartAt(at(base, 4_000))
        );
        assert_eq!(policy.recent_restarts(), 2);
    }
}
