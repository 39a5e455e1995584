//! What one death of a process means for the run: start its next generation (now or after its
//! backoff), leave it down while the run goes on, or end the run. The driver is the robot; the
//! recorder that ends by itself could not write; the bridges serve what the run survives without.

use crate::restart::{RestartDecision, RestartWindow};
use serde::Deserialize;
use std::time::Instant;

/// When a dead process is started again (a launch entry's `restart`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RestartPolicy {
    /// Never: its death ends the run.
    Never,
    /// When it did not exit with status 0.
    #[default]
    OnFailure,
    /// Whatever its exit status.
    Always,
}

/// Why the supervisor killed a process.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KillReason {
    /// `--chaos`.
    Chaos,
    /// It was alive but silent past its watchdog limit.
    Watchdog,
    /// `pfnav restart` asked.
    Operator,
    /// A standby whose primary restarted (not promoted: the standby was not ready) above its
    /// generation: it comes back above the primary's.
    Overtaken,
}

/// What a process is to the run, as far as its death goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// The driver: it is the robot, so its death ends the run.
    Driver,
    /// The recorder: killed, it comes back; ending by itself, it could not write the record.
    Recorder,
    /// The Foxglove bridge or the bridge between hosts: the run survives without it, so it
    /// comes back whatever its policy, and stays down (the run going on) when it dies too often.
    Observer,
    /// Any other process (the modules, the composer): its policy decides.
    Worker,
}

/// How a process ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Exit {
    /// Exit status 0.
    pub success: bool,
    /// Ended by a signal (no exit status).
    pub by_signal: bool,
}

impl Exit {
    /// Exited with status `code`.
    pub const fn code(code: i32) -> Self {
        Self {
            success: code == 0,
            by_signal: false,
        }
    }

    /// Ended by a signal.
    pub const SIGNALLED: Self = Self {
        success: false,
        by_signal: true,
    };
}

/// One death to judge.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Death {
    /// What the process is to the run.
    pub kind: Kind,
    /// Its launch entry's policy.
    pub policy: RestartPolicy,
    /// How it ended.
    pub exit: Exit,
    /// Why the supervisor killed it, if it did.
    pub reason: Option<KillReason>,
    /// When it was found dead.
    pub at: Instant,
}

/// What a death means.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// Start the next generation at this time (the death's, or after the backoff).
    RestartAt(Instant),
    /// It died `deaths` times within its window: it stays down and the run goes on.
    StayDown {
        /// Deaths within the window, this one included.
        deaths: usize,
    },
    /// The run ends.
    EndRun(EndCause),
}

/// Why a death ends the run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EndCause {
    /// The driver died.
    DriverDied,
    /// The recorder ended by itself: it could not write the record.
    RecorderFailed,
    /// Its restart policy does not restart it.
    NotRestarted,
    /// It died `deaths` times within its window, more than its policy allows.
    DiedTooOften {
        /// Deaths within the window, this one included.
        deaths: usize,
    },
}

/// Judges `death`; a restart it counts goes into `window` (one asked for by hand does not).
pub fn judge(death: &Death, window: &mut RestartWindow) -> Verdict {
    if death.kind == Kind::Driver {
        return Verdict::EndRun(EndCause::DriverDied);
    }
    if death.kind == Kind::Recorder && death.reason.is_none() && !death.exit.by_signal {
        // Restarting it would only lose more of the record.
        return Verdict::EndRun(EndCause::RecorderFailed);
    }
    let restart = match (death.reason, death.policy) {
        _ if death.kind == Kind::Observer => true,
        (_, RestartPolicy::Never) => false,
        (Some(_), _) => true,
        (None, RestartPolicy::OnFailure) => !death.exit.success,
        (None, RestartPolicy::Always) => true,
    };
    if !restart {
        return Verdict::EndRun(EndCause::NotRestarted);
    }
    if death.reason == Some(KillReason::Operator) {
        // Asked for by hand: at once, and not a failure counted against the window.
        return Verdict::RestartAt(death.at);
    }
    match window.on_death(death.at) {
        RestartDecision::RestartAt(due) => Verdict::RestartAt(due),
        RestartDecision::GiveUp { deaths } if death.kind == Kind::Observer => {
            Verdict::StayDown { deaths }
        }
        RestartDecision::GiveUp { deaths } => Verdict::EndRun(EndCause::DiedTooOften { deaths }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    /// At most 2 restarts in 10 s, 100 ms backoff doubling.
    fn window() -> RestartWindow {
        RestartWindow::new(Duration::from_secs(10), 2, 100, 60_000)
    }

    fn death(kind: Kind, policy: RestartPolicy, exit: Exit, reason: Option<KillReason>) -> Death {
        Death {
            kind,
            policy,
            exit,
            reason,
            at: Instant::now(),
        }
    }

    fn after(d: &Death, ms: u64) -> Verdict {
        Verdict::RestartAt(d.at + Duration::from_millis(ms))
    }

    #[test]
    fn the_driver_dying_ends_the_run_however_it_died() {
        for exit in [Exit::code(0), Exit::code(1), Exit::SIGNALLED] {
            for reason in [None, Some(KillReason::Watchdog), Some(KillReason::Chaos)] {
                for policy in [RestartPolicy::Always, RestartPolicy::OnFailure] {
                    let d = death(Kind::Driver, policy, exit, reason);
                    assert_eq!(
                        judge(&d, &mut window()),
                        Verdict::EndRun(EndCause::DriverDied),
                        "{exit:?} {reason:?} {policy:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn a_recorder_that_ends_by_itself_ends_the_run() {
        for code in [0, 1, 2] {
            let d = death(
                Kind::Recorder,
                RestartPolicy::Always,
                Exit::code(code),
                None,
            );
            assert_eq!(
                judge(&d, &mut window()),
                Verdict::EndRun(EndCause::RecorderFailed)
            );
        }
    }

    #[test]
    fn a_recorder_killed_by_a_signal_or_by_chaos_comes_back() {
        let d = death(
            Kind::Recorder,
            RestartPolicy::OnFailure,
            Exit::SIGNALLED,
            None,
        );
        assert_eq!(judge(&d, &mut window()), after(&d, 100));
        let d = death(
            Kind::Recorder,
            RestartPolicy::OnFailure,
            Exit::code(0),
            Some(KillReason::Chaos),
        );
        assert_eq!(judge(&d, &mut window()), after(&d, 100));
    }

    #[test]
    fn an_observer_comes_back_whatever_its_policy_and_exit() {
        for policy in [
            RestartPolicy::Never,
            RestartPolicy::OnFailure,
            RestartPolicy::Always,
        ] {
            let d = death(Kind::Observer, policy, Exit::code(0), None);
            assert_eq!(judge(&d, &mut window()), after(&d, 100), "{policy:?}");
        }
    }

    #[test]
    fn an_observer_that_dies_too_often_stays_down_and_the_run_goes_on() {
        let mut w = window();
        let d = death(Kind::Observer, RestartPolicy::Never, Exit::SIGNALLED, None);
        assert_eq!(judge(&d, &mut w), after(&d, 100));
        assert_eq!(judge(&d, &mut w), after(&d, 200));
        assert_eq!(judge(&d, &mut w), Verdict::StayDown { deaths: 3 });
    }

    #[test]
    fn a_worker_that_dies_too_often_ends_the_run() {
        let mut w = window();
        let d = death(Kind::Worker, RestartPolicy::Always, Exit::SIGNALLED, None);
        assert_eq!(judge(&d, &mut w), after(&d, 100));
        assert_eq!(judge(&d, &mut w), after(&d, 200));
        assert_eq!(
            judge(&d, &mut w),
            Verdict::EndRun(EndCause::DiedTooOften { deaths: 3 })
        );
    }

    #[test]
    fn a_worker_whose_policy_is_never_ends_the_run_even_when_killed() {
        for reason in [None, Some(KillReason::Chaos), Some(KillReason::Watchdog)] {
            let d = death(Kind::Worker, RestartPolicy::Never, Exit::SIGNALLED, reason);
            assert_eq!(
                judge(&d, &mut window()),
                Verdict::EndRun(EndCause::NotRestarted),
                "{reason:?}"
            );
        }
    }

    #[test]
    fn on_failure_restarts_a_failure_and_ends_the_run_on_success() {
        let failed = death(Kind::Worker, RestartPolicy::OnFailure, Exit::code(3), None);
        assert_eq!(judge(&failed, &mut window()), after(&failed, 100));
        let signalled = death(
            Kind::Worker,
            RestartPolicy::OnFailure,
            Exit::SIGNALLED,
            None,
        );
        assert_eq!(judge(&signalled, &mut window()), after(&signalled, 100));
        let clean = death(Kind::Worker, RestartPolicy::OnFailure, Exit::code(0), None);
        assert_eq!(
            judge(&clean, &mut window()),
            Verdict::EndRun(EndCause::NotRestarted)
        );
    }

    #[test]
    fn always_restarts_even_a_clean_exit() {
        let d = death(Kind::Worker, RestartPolicy::Always, Exit::code(0), None);
        assert_eq!(judge(&d, &mut window()), after(&d, 100));
    }

    #[test]
    fn a_process_the_supervisor_killed_restarts_whatever_its_exit() {
        for reason in [
            KillReason::Chaos,
            KillReason::Watchdog,
            KillReason::Overtaken,
        ] {
            let d = death(
                Kind::Worker,
                RestartPolicy::OnFailure,
                Exit::code(0),
                Some(reason),
            );
            assert_eq!(judge(&d, &mut window()), after(&d, 100), "{reason:?}");
        }
    }

    #[test]
    fn a_restart_asked_by_hand_is_at_once_and_not_counted() {
        let mut w = window();
        let d = death(
            Kind::Worker,
            RestartPolicy::OnFailure,
            Exit::SIGNALLED,
            Some(KillReason::Operator),
        );
        for _ in 0..10 {
            assert_eq!(judge(&d, &mut w), Verdict::RestartAt(d.at));
        }
        assert_eq!(w.recent_restarts(), 0);
        // The window is whole for real deaths after them.
        let crash = death(
            Kind::Worker,
            RestartPolicy::OnFailure,
            Exit::SIGNALLED,
            None,
        );
        assert_eq!(judge(&crash, &mut w), after(&crash, 100));
    }

    #[test]
    fn a_restart_policy_is_read_in_kebab_case() {
        use serde::de::IntoDeserializer;
        for (text, policy) in [
            ("never", RestartPolicy::Never),
            ("on-failure", RestartPolicy::OnFailure),
            ("always", RestartPolicy::Always),
        ] {
            let read: Result<RestartPolicy, serde::de::value::Error> =
                RestartPolicy::deserialize(text.into_deserializer());
            assert_eq!(read.unwrap(), policy);
        }
        let wrong: Result<RestartPolicy, serde::de::value::Error> =
            RestartPolicy::deserialize("on_failure".into_deserializer());
        assert!(wrong.is_err());
        assert_eq!(RestartPolicy::default(), RestartPolicy::OnFailure);
    }
}
