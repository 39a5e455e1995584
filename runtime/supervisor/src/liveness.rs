//! Whether a process is heard: every status report is a sign of life. Silent past its staleness
//! limit, its output is missing (it is stale, alive or not); alive and silent past its watchdog
//! limit, it is hung and the supervisor kills it. A new generation gets a start-up grace until
//! its first report.

use std::time::{Duration, Instant};

/// The reports heard from one process over its generations.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Liveness {
    /// When the current generation was started.
    spawned_at: Instant,
    /// The last report of any generation (the first one's start before that).
    last_heard: Instant,
    /// Whether the current generation has reported.
    heard: bool,
    /// Stale now, since then.
    stale_since: Option<Instant>,
    /// Times it went stale.
    stale_episodes: u32,
    /// The longest silence seen.
    longest_silence: Duration,
}

impl Liveness {
    /// A first generation started at `now`, not heard yet.
    pub fn started(now: Instant) -> Self {
        Self {
            spawned_at: now,
            last_heard: now,
            heard: false,
            stale_since: None,
            stale_episodes: 0,
            longest_silence: Duration::ZERO,
        }
    }

    /// A next generation started at `now`: not heard yet (the silence runs on from the last
    /// report of any generation).
    pub fn restarted(&mut self, now: Instant) {
        self.spawned_at = now;
        self.heard = false;
    }

    /// A report came at `now`.
    pub fn heard(&mut self, now: Instant) {
        self.last_heard = now;
        self.heard = true;
    }

    /// When the current generation was started.
    pub fn spawned_at(&self) -> Instant {
        self.spawned_at
    }

    /// Time since the last report of any generation.
    pub fn silence(&self, now: Instant) -> Duration {
        now.saturating_duration_since(self.last_heard)
    }

    /// Silent past `limit`.
    pub fn is_stale(&self, now: Instant, limit: Duration) -> bool {
        self.silence(now) > limit
    }

    /// Time the watchdog counts: since the last report or, when this generation has not
    /// reported yet, since its start.
    pub fn watched_silence(&self, now: Instant) -> Duration {
        now.saturating_duration_since(self.last_heard.max(self.spawned_at))
    }

    /// Silent past the watchdog's `limit` (with `startup_grace` added while this generation
    /// has not reported). The caller asks only for a process alive and not being killed.
    pub fn watchdog_expired(&self, now: Instant, limit: Duration, startup_grace: Duration) -> bool {
        let limit = if self.heard {
            limit
        } else {
            limit + startup_grace
        };
        self.watched_silence(now) > limit
    }

    /// Notes the silence at `now` against the staleness `limit`: the longest silence, and a
    /// new stale episode when it goes stale.
    pub fn observe(&mut self, now: Instant, limit: Duration) {
        self.longest_silence = self.longest_silence.max(self.silence(now));
        match (self.is_stale(now, limit), self.stale_since) {
            (true, None) => {
                self.stale_since = Some(now);
                self.stale_episodes += 1;
            }
            (false, Some(_)) => self.stale_since = None,
            _ => {}
        }
    }

    /// Times it went stale.
    pub fn stale_episodes(&self) -> u32 {
        self.stale_episodes
    }

    /// The longest silence seen.
    pub fn longest_silence(&self) -> Duration {
        self.longest_silence
    }

    /// A promoted standby carries on its dead primary's record: the episodes and the longest
    /// silence are the role's, whichever process served it.
    pub fn carry_record_of(&mut self, primary: &Self) {
        self.stale_episodes = primary.stale_episodes;
        self.longest_silence = primary.longest_silence;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMIT: Duration = Duration::from_millis(300);
    const GRACE: Duration = Duration::from_secs(10);

    fn ms(base: Instant, ms: u64) -> Instant {
        base + Duration::from_millis(ms)
    }

    #[test]
    fn a_process_is_stale_only_when_silent_past_its_limit() {
        let t0 = Instant::now();
        let mut l = Liveness::started(t0);
        assert!(
            !l.is_stale(ms(t0, 300), LIMIT),
            "at the limit is not past it"
        );
        assert!(l.is_stale(ms(t0, 301), LIMIT));
        l.heard(ms(t0, 301));
        assert!(!l.is_stale(ms(t0, 500), LIMIT));
        assert_eq!(l.silence(ms(t0, 500)), Duration::from_millis(199));
    }

    #[test]
    fn going_stale_counts_one_episode_until_heard_again() {
        let t0 = Instant::now();
        let mut l = Liveness::started(t0);
        for t in [400, 500, 600] {
            l.observe(ms(t0, t), LIMIT);
        }
        assert_eq!(l.stale_episodes(), 1, "one silence is one episode");
        l.heard(ms(t0, 650));
        l.observe(ms(t0, 700), LIMIT);
        l.observe(ms(t0, 1_000), LIMIT);
        assert_eq!(l.stale_episodes(), 2);
        assert_eq!(l.longest_silence(), Duration::from_millis(600));
    }

    #[test]
    fn the_watchdog_gives_a_new_generation_its_startup_grace() {
        let t0 = Instant::now();
        let l = Liveness::started(t0);
        assert!(!l.watchdog_expired(ms(t0, 5_000), LIMIT, GRACE));
        assert!(l.watchdog_expired(ms(t0, 10_301), LIMIT, GRACE));
    }

    #[test]
    fn once_heard_the_watchdog_counts_from_the_last_report_without_grace() {
        let t0 = Instant::now();
        let mut l = Liveness::started(t0);
        l.heard(ms(t0, 1_000));
        assert!(!l.watchdog_expired(ms(t0, 1_300), LIMIT, GRACE));
        assert!(l.watchdog_expired(ms(t0, 1_301), LIMIT, GRACE));
    }

    #[test]
    fn a_restarted_generation_is_watched_from_its_start_not_its_predecessors_last_report() {
        let t0 = Instant::now();
        let mut l = Liveness::started(t0);
        l.heard(ms(t0, 100));
        l.restarted(ms(t0, 5_000));
        // Long after the predecessor's last report, but the new one is within its grace.
        assert!(!l.watchdog_expired(ms(t0, 6_000), LIMIT, GRACE));
        assert_eq!(l.watched_silence(ms(t0, 6_000)), Duration::from_secs(1));
        // Its staleness still counts from the last report of any generation.
        assert!(l.is_stale(ms(t0, 6_000), LIMIT));
        assert_eq!(l.spawned_at(), ms(t0, 5_000));
    }

    #[test]
    fn a_promoted_standby_carries_its_primarys_record() {
        let t0 = Instant::now();
        let mut primary = Liveness::started(t0);
        primary.observe(ms(t0, 900), LIMIT);
        let mut standby = Liveness::started(t0);
        standby.heard(ms(t0, 900));
        standby.carry_record_of(&primary);
        assert_eq!(standby.stale_episodes(), 1);
        assert_eq!(standby.longest_silence(), Duration::from_millis(900));
        assert!(
            !standby.is_stale(ms(t0, 1_000), LIMIT),
            "its own reports count"
        );
    }
}
