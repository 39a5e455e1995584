//! Which mission events are new. MapNavi raises at most one event per tick, so an event of a
//! tick already handled is a successor's (a standby's or a restarted process's, replaying its
//! input log) repeat of what its dead predecessor published just before it died.

/// Remembers the tick of the last event handled.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EventGate {
    last_tick: Option<u64>,
}

/// An event let through.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Admitted {
    /// Whether the mission state entered at the previous event was in force for at least one
    /// whole tick before this one (so a command composed under it exists to check).
    pub previous_state_in_force: bool,
}

impl EventGate {
    /// An event of tick `tick`: `None` when that tick's event (or a later one's) was handled.
    pub fn admit(&mut self, tick: u64) -> Option<Admitted> {
        if self.last_tick.is_some_and(|t| tick <= t) {
            return None;
        }
        let previous_state_in_force = self.last_tick.is_some_and(|t| t + 1 < tick);
        self.last_tick = Some(tick);
        Some(Admitted {
            previous_state_in_force,
        })
    }

    /// The tick of the last event handled.
    pub fn last_tick(&self) -> Option<u64> {
        self.last_tick
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_event_of_a_tick_already_handled_is_a_repeat() {
        let mut gate = EventGate::default();
        assert!(gate.admit(5).is_some());
        assert_eq!(gate.admit(5), None, "the same tick again");
        assert_eq!(gate.admit(3), None, "an older tick");
        assert!(gate.admit(6).is_some());
        assert_eq!(gate.last_tick(), Some(6));
    }

    #[test]
    fn the_first_event_has_no_state_in_force_before_it() {
        let mut gate = EventGate::default();
        assert_eq!(
            gate.admit(0),
            Some(Admitted {
                previous_state_in_force: false
            })
        );
    }

    #[test]
    fn a_state_entered_on_the_previous_tick_was_never_in_force() {
        let mut gate = EventGate::default();
        gate.admit(10);
        assert!(!gate.admit(11).unwrap().previous_state_in_force);
        assert!(gate.admit(13).unwrap().previous_state_in_force);
    }

    #[test]
    fn a_repeat_does_not_move_the_gate() {
        let mut gate = EventGate::default();
        gate.admit(10);
        assert_eq!(gate.admit(10), None);
        // Tick 12 follows tick 10's event (not a repeat's), so the state was in force at 11.
        assert!(gate.admit(12).unwrap().previous_state_in_force);
    }
}
