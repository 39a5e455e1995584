//! A periodic timer on an absolute grid of CLOCK_MONOTONIC: wake-ups aim at start + k·period, so
//! lateness never accumulates into drift, and an overrun skips ahead to the newest grid point
//! instead of firing the missed ones back to back.
//!
//! The grid arithmetic is the pure [`grid_step`]; [`PeriodicTimer`] only adds the sleep
//! (`clock_nanosleep(TIMER_ABSTIME)`) and the clock read.

use crate::rt::monotonic_ns;

/// One wake-up of a [`PeriodicTimer`], as placed on the grid by [`grid_step`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Wake {
    /// The grid index served: the newest grid point not after the wake-up, start + index·period.
    /// For a control loop this is the tick to work on.
    pub index: u64,
    /// Grid points passed without a wake-up of their own (0 unless the previous cycle overran or
    /// the machine stalled).
    pub skipped: u64,
    /// How late the wake-up came after the grid point it was scheduled for, in ns (includes the
    /// skipped periods).
    pub lateness_ns: u64,
    /// The grid point the timer slept until, in CLOCK_MONOTONIC ns.
    pub scheduled_ns: u64,
    /// When the wake-up happened, in CLOCK_MONOTONIC ns.
    pub woke_ns: u64,
}

/// Places a wake-up at `now_ns` on the grid `start_ns + k·period_ns`, given that the timer was
/// sleeping until grid point `scheduled_index`. The next sleep should aim at `index + 1`.
///
/// A wake-up before its grid point (which `clock_nanosleep(TIMER_ABSTIME)` never returns) counts
/// as on time. `period_ns` must not be 0.
pub fn grid_step(start_ns: u64, period_ns: u64, scheduled_index: u64, now_ns: u64) -> Wake {
    let scheduled_ns = start_ns.saturating_add(scheduled_index.saturating_mul(period_ns));
    let lateness_ns = now_ns.saturating_sub(scheduled_ns);
    let index = scheduled_index.saturating_add(lateness_ns / period_ns);
    Wake {
        index,
        skipped: index - scheduled_index,
        lateness_ns,
        scheduled_ns,
        woke_ns: now_ns,
    }
}

/// The index of the first grid point `start_ns + k·period_ns` not before `now_ns`: where a
/// process joining a grid under way begins. `period_ns` must not be 0.
pub fn first_index_from(start_ns: u64, period_ns: u64, now_ns: u64) -> u64 {
    now_ns.saturating_sub(start_ns).div_ceil(period_ns)
}

/// Wakes the caller at start + k·period on CLOCK_MONOTONIC, k = 0, 1, 2, ..., skipping grid points
/// that have already passed.
#[derive(Clone, Debug)]
pub struct PeriodicTimer {
    start_ns: u64,
    period_ns: u64,
    next_index: u64,
}

impl PeriodicTimer {
    /// A timer whose grid starts now: the first [`PeriodicTimer::wait`] returns at once with index
    /// 0. `period_ns` of 0 is taken as 1.
    pub fn new(period_ns: u64) -> Self {
        Self::starting_at(monotonic_ns(), period_ns)
    }

    /// A timer whose grid starts at `start_ns` (CLOCK_MONOTONIC), for processes that must share a
    /// grid.
    pub fn starting_at(start_ns: u64, period_ns: u64) -> Self {
        Self {
            start_ns,
            period_ns: period_ns.max(1),
            next_index: 0,
        }
    }

    /// A timer on the grid that starts at `start_ns` whose first wait aims at the first grid point
    /// not before `now_ns`: for a process that joins a grid already under way (a restarted
    /// composer), so that its lateness counts from its own start, not from the grid's origin.
    pub fn joining(start_ns: u64, period_ns: u64, now_ns: u64) -> Self {
        let period_ns = period_ns.max(1);
        Self {
            start_ns,
            period_ns,
            next_index: first_index_from(start_ns, period_ns, now_ns),
        }
    }

    /// The grid's origin in CLOCK_MONOTONIC ns.
    pub fn start_ns(&self) -> u64 {
        self.start_ns
    }

    /// The period in ns.
    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }

    /// The grid point the next wait sleeps until, in CLOCK_MONOTONIC ns.
    pub fn next_deadline_ns(&self) -> u64 {
        self.start_ns
            .saturating_add(self.next_index.saturating_mul(self.period_ns))
    }

    /// Sleeps until the next grid point and says where the wake-up fell. Signals do not shorten
    /// the sleep (it resumes toward the same absolute time).
    pub fn wait(&mut self) -> Wake {
        sleep_until_ns(self.next_deadline_ns());
        let wake = grid_step(
            self.start_ns,
            self.period_ns,
            self.next_index,
            monotonic_ns(),
        );
        self.next_index = wake.index + 1;
        wake
    }
}

/// Sleeps until CLOCK_MONOTONIC reaches `deadline_ns`, resuming after signals.
pub fn sleep_until_ns(deadline_ns: u64) {
    let deadline = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: `deadline` is a valid timespec; with TIMER_ABSTIME the remainder is unused.
        let result = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &deadline,
                std::ptr::null_mut(),
            )
        };
        if result != libc::EINTR {
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const MS: u64 = 1_000_000;

    #[test]
    fn grid_step_places_wakes_on_the_grid() {
        // (scheduled index, now, expected index, skipped, lateness), start 1000 ms, period 50 ms.
        let start = 1000 * MS;
        let cases = [
            (0, start, 0, 0, 0),
            (0, start + 200_000, 0, 0, 200_000),
            (3, start + 150 * MS + 49 * MS, 3, 0, 49 * MS),
            (3, start + 150 * MS + 50 * MS, 4, 1, 50 * MS),
            (3, start + 150 * MS + 130 * MS, 5, 2, 130 * MS),
            // Early (never returned by an absolute sleep): on time.
            (3, start + 100 * MS, 3, 0, 0),
        ];
        for (scheduled, now, index, skipped, lateness) in cases {
            let wake = grid_step(start, 50 * MS, scheduled, now);
            assert_eq!(
                (wake.index, wake.skipped, wake.lateness_ns),
                (index, skipped, lateness),
                "scheduled {scheduled}, now {now}"
            );
        }
    }

    proptest! {
        #[test]
        fn a_late_wake_serves_the_newest_grid_point_and_the_next_one_is_ahead(
            start in 0u64..1 << 40,
            period in 1u64..1 << 30,
            scheduled in 0u64..1 << 16,
            late in 0u64..1 << 36,
        ) {
            let now = start + scheduled * period + late;
            let wake = grid_step(start, period, scheduled, now);
            let served = start + wake.index * period;
            prop_assert!(served <= now);
            prop_assert!(now < served + period);
            prop_assert_eq!(wake.skipped, wake.index - scheduled);
            prop_assert_eq!(wake.lateness_ns, late);
            prop_assert_eq!(wake.scheduled_ns, start + scheduled * period);
        }

        #[test]
        fn an_on_time_wake_skips_nothing(
            start in 0u64..1 << 40,
            period in 1u64..1 << 30,
            scheduled in 0u64..1 << 16,
            frac in 0.0f64..1.0,
        ) {
            let late = ((period - 1) as f64 * frac) as u64;
            let wake = grid_step(start, period, scheduled, start + scheduled * period + late);
            prop_assert_eq!(wake.index, scheduled);
            prop_assert_eq!(wake.skipped, 0);
        }
    }

    #[test]
    fn a_timer_joining_a_grid_under_way_aims_at_the_next_grid_point() {
        let start = 1000 * MS;
        // (now, first index aimed at)
        let cases = [
            (0, 0),
            (start, 0),
            (start + 1, 1),
            (start + 50 * MS, 1),
            (start + 7_700 * MS + 3, 155),
        ];
        for (now, index) in cases {
            let timer = PeriodicTimer::joining(start, 50 * MS, now);
            assert_eq!(
                timer.next_deadline_ns(),
                start + index * 50 * MS,
                "now {now}"
            );
            assert!(timer.next_deadline_ns() >= now);
            // A wake-up at that grid point is on time: no false lateness, no false miss.
            let wake = grid_step(start, 50 * MS, index, timer.next_deadline_ns());
            assert_eq!((wake.index, wake.lateness_ns, wake.skipped), (index, 0, 0));
        }
    }

    #[test]
    fn a_real_timer_wakes_on_increasing_grid_points() {
        // Nothing tight on timing: this VM can stall for up to 90 ms.
        let mut timer = PeriodicTimer::new(5 * MS);
        let mut previous: Option<Wake> = None;
        for _ in 0..5 {
            let wake = timer.wait();
            assert!(wake.woke_ns >= wake.scheduled_ns);
            assert!(wake.woke_ns >= timer.start_ns() + wake.index * 5 * MS);
            if let Some(previous) = previous {
                assert_eq!(wake.index, previous.index + 1 + wake.skipped);
            }
            assert!(timer.next_deadline_ns() > wake.woke_ns);
            previous = Some(wake);
        }
    }

    #[test]
    fn an_overrun_is_reported_as_skipped_periods() {
        let mut timer = PeriodicTimer::new(5 * MS);
        let first = timer.wait();
        std::thread::sleep(std::time::Duration::from_millis(23));
        let second = timer.wait();
        assert!(second.skipped >= 3, "{second:?}");
        assert_eq!(second.index, first.index + 1 + second.skipped);
        assert!(second.lateness_ns >= 15 * MS, "{second:?}");
    }
}
