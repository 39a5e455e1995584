//! Decisions about one process among its generations and its hot standby: whether a dead
//! primary's standby takes over, which generation comes next, and what a `pfnav restart`
//! request or a `--chaos` fault does.

/// A standby as the supervisor sees it when its primary dies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StandbyView {
    /// Its process runs (not reaped).
    pub alive: bool,
    /// The supervisor is killing it.
    pub being_killed: bool,
    /// Its last status report is its own (its pid) and says `Ready`: it follows the primary.
    pub ready: bool,
}

/// What the death of a primary that has a standby leads to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Takeover {
    /// The standby is promoted at once; a fresh standby starts behind it.
    Promote,
    /// The standby is not ready: the primary restarts as usual (replaying the input log) and
    /// the standby, below the primary's next generation, is killed to come back above it.
    KillOvertakenStandby,
    /// The standby is down or going down already: the primary restarts as usual.
    PrimaryRestarts,
}

/// What to do when a primary with `standby` dies.
pub fn on_primary_death(standby: StandbyView) -> Takeover {
    if standby.alive && !standby.being_killed && standby.ready {
        Takeover::Promote
    } else if standby.alive && !standby.being_killed {
        Takeover::KillOvertakenStandby
    } else {
        Takeover::PrimaryRestarts
    }
}

/// The generation to start next for a role whose processes (a primary and its standby) are
/// at `generations`: above every one of them, so that the composer takes the newer
/// generation's frames and never an older one's after them.
pub fn next_generation(generations: impl IntoIterator<Item = u32>) -> u32 {
    generations.into_iter().max().unwrap_or(0) + 1
}

/// The process a `pfnav restart` names, as the supervisor sees it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RestartTarget {
    /// Its launch entry restarts it (not the driver, not `restart = "never"`).
    pub restartable: bool,
    /// Its process runs.
    pub alive: bool,
    /// Killed by the supervisor, not reaped yet.
    pub being_killed: bool,
    /// Dead, its next generation due.
    pub restart_due: bool,
    /// Another request's reply is awaited.
    pub replying: bool,
}

/// The answer to a `pfnav restart` request.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RestartAnswer {
    /// No process of that name.
    UnknownProcess,
    /// Never restarted: killing it would end the run.
    NotRestartable,
    /// Restarting already (or not running): asked again later.
    Busy,
    /// Kill it (reason: the operator); the reply goes out once its next generation started.
    Kill,
}

/// Answers a `pfnav restart` of `target` (`None`: no process of that name).
pub fn restart_request(target: Option<RestartTarget>) -> RestartAnswer {
    match target {
        None => RestartAnswer::UnknownProcess,
        Some(t) if !t.restartable => RestartAnswer::NotRestartable,
        Some(t) if !t.alive || t.being_killed || t.restart_due || t.replying => RestartAnswer::Busy,
        Some(_) => RestartAnswer::Kill,
    }
}

/// A `--chaos` fault: kills its process every `every_ticks` ticks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ChaosClock {
    every_ticks: u64,
    next: u64,
}

impl ChaosClock {
    /// A fault every `every_ticks` ticks (at least 1), the first at tick `every_ticks`.
    pub fn new(every_ticks: u64) -> Self {
        let every_ticks = every_ticks.max(1);
        Self {
            every_ticks,
            next: every_ticks,
        }
    }

    /// Whether the fault strikes at `tick`; when it does, the next one is `every_ticks` later.
    /// A strike finds its process perhaps restarting: the caller then lets it pass.
    pub fn strikes(&mut self, tick: u64) -> bool {
        if tick < self.next {
            return false;
        }
        self.next = tick + self.every_ticks;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const READY: StandbyView = StandbyView {
        alive: true,
        being_killed: false,
        ready: true,
    };

    #[test]
    fn a_ready_standby_is_promoted() {
        assert_eq!(on_primary_death(READY), Takeover::Promote);
    }

    #[test]
    fn a_standby_not_yet_ready_is_killed_to_come_back_above_the_primary() {
        let starting = StandbyView {
            ready: false,
            ..READY
        };
        assert_eq!(on_primary_death(starting), Takeover::KillOvertakenStandby);
    }

    #[test]
    fn a_standby_down_or_being_killed_leaves_the_primary_to_restart() {
        for standby in [
            StandbyView {
                alive: false,
                ..READY
            },
            StandbyView {
                being_killed: true,
                ..READY
            },
            StandbyView {
                alive: false,
                being_killed: false,
                ready: false,
            },
        ] {
            assert_eq!(on_primary_death(standby), Takeover::PrimaryRestarts);
        }
    }

    #[test]
    fn the_next_generation_is_above_every_process_of_the_role() {
        assert_eq!(next_generation([3, 4]), 5);
        assert_eq!(next_generation([4, 3]), 5);
        assert_eq!(next_generation([0]), 1);
        assert_eq!(next_generation(std::iter::empty()), 1);
    }

    const RUNNING: RestartTarget = RestartTarget {
        restartable: true,
        alive: true,
        being_killed: false,
        restart_due: false,
        replying: false,
    };

    #[test]
    fn a_restart_request_kills_a_running_restartable_process() {
        assert_eq!(restart_request(Some(RUNNING)), RestartAnswer::Kill);
    }

    #[test]
    fn a_restart_request_for_no_such_process_or_one_never_restarted_is_refused() {
        assert_eq!(restart_request(None), RestartAnswer::UnknownProcess);
        let driver = RestartTarget {
            restartable: false,
            ..RUNNING
        };
        assert_eq!(restart_request(Some(driver)), RestartAnswer::NotRestartable);
    }

    #[test]
    fn a_restart_request_for_a_process_restarting_already_is_busy() {
        for busy in [
            RestartTarget {
                alive: false,
                ..RUNNING
            },
            RestartTarget {
                being_killed: true,
                ..RUNNING
            },
            RestartTarget {
                restart_due: true,
                ..RUNNING
            },
            RestartTarget {
                replying: true,
                ..RUNNING
            },
        ] {
            assert_eq!(restart_request(Some(busy)), RestartAnswer::Busy, "{busy:?}");
        }
    }

    #[test]
    fn a_chaos_fault_strikes_every_so_many_ticks_from_its_last_strike() {
        let mut clock = ChaosClock::new(10);
        let strikes: Vec<u64> = (0..45).filter(|&t| clock.strikes(t)).collect();
        assert_eq!(strikes, vec![10, 20, 30, 40]);
        // Ticks seen late (a stall): one strike, and the next counts from it.
        let mut clock = ChaosClock::new(10);
        assert!(clock.strikes(25));
        assert!(!clock.strikes(30));
        assert!(clock.strikes(35));
    }

    #[test]
    fn a_chaos_fault_of_zero_ticks_strikes_every_tick_without_looping() {
        let mut clock = ChaosClock::new(0);
        assert!(!clock.strikes(0));
        assert!(clock.strikes(1));
        assert!(clock.strikes(2));
    }
}
