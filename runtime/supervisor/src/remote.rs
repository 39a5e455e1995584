//! A module of another host, as the robot's supervisor hears of it through the bridges: how
//! many reports came, the longest gap between two (where a lost link shows), and whether it is
//! ready, so that the run starts only once every module of every host is.

use crate::machine::Reported;
use std::time::{Duration, Instant};

/// The reports heard from one module of another host.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RemoteHeard {
    last_heard: Option<Instant>,
    longest_silence: Duration,
    reports: u64,
    state: Option<Reported>,
}

impl RemoteHeard {
    /// A report saying `state` came at `now`.
    pub fn heard(&mut self, now: Instant, state: Reported) {
        if let Some(last) = self.last_heard {
            self.longest_silence = self
                .longest_silence
                .max(now.saturating_duration_since(last));
        }
        self.last_heard = Some(now);
        self.reports += 1;
        self.state = Some(state);
    }

    /// Its last report says it is ready or working (not starting, not ending).
    pub fn is_ready(&self) -> bool {
        matches!(self.state, Some(Reported::Ready | Reported::Running))
    }

    /// Reports heard.
    pub fn reports(&self) -> u64 {
        self.reports
    }

    /// The longest gap between two reports heard (none before the second).
    pub fn longest_silence(&self) -> Duration {
        self.longest_silence
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(base: Instant, ms: u64) -> Instant {
        base + Duration::from_millis(ms)
    }

    #[test]
    fn a_module_never_heard_is_not_ready_and_has_no_silence_yet() {
        let r = RemoteHeard::default();
        assert!(!r.is_ready());
        assert_eq!((r.reports(), r.longest_silence()), (0, Duration::ZERO));
    }

    #[test]
    fn a_remote_module_is_ready_while_it_reports_ready_or_running_only() {
        let t0 = Instant::now();
        let mut r = RemoteHeard::default();
        for (state, ready) in [
            (Reported::Starting, false),
            (Reported::Ready, true),
            (Reported::Running, true),
            (Reported::Ending, false),
        ] {
            r.heard(t0, state);
            assert_eq!(r.is_ready(), ready, "{state:?}");
        }
    }

    #[test]
    fn the_longest_gap_between_two_reports_is_kept() {
        let t0 = Instant::now();
        let mut r = RemoteHeard::default();
        r.heard(ms(t0, 5_000), Reported::Ready);
        assert_eq!(r.longest_silence(), Duration::ZERO, "from the first report");
        r.heard(ms(t0, 5_100), Reported::Running);
        r.heard(ms(t0, 7_100), Reported::Running);
        r.heard(ms(t0, 7_200), Reported::Running);
        assert_eq!(r.longest_silence(), Duration::from_secs(2));
        assert_eq!(r.reports(), 4);
    }

    #[test]
    fn a_report_out_of_order_neither_panics_nor_shortens_the_longest_gap() {
        let t0 = Instant::now();
        let mut r = RemoteHeard::default();
        r.heard(ms(t0, 1_000), Reported::Running);
        r.heard(ms(t0, 1_500), Reported::Running);
        r.heard(ms(t0, 1_400), Reported::Running);
        assert_eq!(r.longest_silence(), Duration::from_millis(500));
    }
}
