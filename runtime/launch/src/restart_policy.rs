//! The restart policy of a launch entry: the supervisor crate's [`RestartWindow`] with the
//! entry's window, most restarts and backoff.

pub use supervisor::restart::{RestartDecision, RestartWindow, backoff};

use crate::launch::{MAX_BACKOFF_MS, ProcessSpec};
use std::time::Duration;

/// The policy a launch entry sets (`window_s`, `max_restarts`, `backoff_ms`), capped at
/// [`MAX_BACKOFF_MS`].
pub fn for_process(spec: &ProcessSpec) -> RestartWindow {
    RestartWindow::new(
        Duration::from_secs(spec.window_s),
        spec.max_restarts,
        spec.backoff_ms,
        MAX_BACKOFF_MS,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Instant;

    fn at(base: Instant, ms: u64) -> Instant {
        base + Duration::from_millis(ms)
    }

    fn restart_ms(base: Instant, decision: RestartDecision) -> u64 {
        match decision {
            RestartDecision::RestartAt(due) => due.duration_since(base).as_millis() as u64,
            RestartDecision::GiveUp { deaths } => panic!("gave up after {deaths} deaths"),
        }
    }

    #[test]
    fn a_launch_entry_sets_the_policy() {
        let text = include_str!("../default.toml").replace(
            "name = \"avoid\"\n",
            "name = \"avoid\"\nbackoff_ms = 250\nmax_restarts = 2\nwindow_s = 5\n",
        );
        let launch = crate::launch::Launch::parse_named(&text, "test.toml").unwrap();
        let spec = launch.process.iter().find(|p| p.name == "avoid").unwrap();
        let mut policy = for_process(spec);
        let base = Instant::now();
        assert_eq!(restart_ms(base, policy.on_death(at(base, 0))), 250);
        assert_eq!(restart_ms(base, policy.on_death(at(base, 1_000))), 1_500);
        assert_eq!(
            policy.on_death(at(base, 2_000)),
            RestartDecision::GiveUp { deaths: 3 }
        );
        // Five seconds and a little after the first restart, one slot is free again.
        assert_eq!(restart_ms(base, policy.on_death(at(base, 5_001))), 5_501);
    }
}
