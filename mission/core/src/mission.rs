//! The mission supervisor's event-driven state machine (paper 5.6, Fig. 9 for PF and PMF,
//! Fig. 10 for SA): it follows MapNavi's events through the landmark path, decides which modules
//! the composer takes (the active set) and what the modules aim for (module control).
//!
//! Pure: it is told the tick, it reads no clock. The in-process engine and the supervisor process
//! drive the same code, which is what makes their runs identical.
//!
//! A switch decided while handling an event of tick k holds from tick k + 1
//! (`ActiveSetFrame::effective_tick`): the composer of tick k has already composed with the old
//! set, and in lockstep it composes tick k + 1 only once the supervisor has answered.

use frames::{
    ActiveSetFrame, FrameHeader, LandmarkId, MAX_MODULES, MAX_PATH, MissionEventKind,
    ModuleControlFrame, ModuleMask, Tick,
};
use map::graph::{GraphMap, PathError};

frames::code_enum! {
    /// The supervisor's states (Fig. 9); code 0 in frames (`mission_state`) is "not started".
    pub enum MissionState {
        /// At a landmark, turning toward the next arc: MapNavi alone.
        Arrival = 1,
        /// Travelling the corridor toward the next landmark: Avoid, Compass, MapNavi.
        NextLm = 2,
        /// In the next landmark's observable area: Avoid and MapNavi (no corridor to follow).
        Found = 3,
        /// Lost the landmark while approaching: Avoid, Compass, MapNavi.
        Lost = 4,
        /// At the final landmark: MapNavi alone (it stops the robot).
        Goal = 5,
    }
}

impl MissionState {
    /// Name as in the paper's figures.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Arrival => "Arrival",
            Self::NextLm => "Next LM",
            Self::Found => "Found",
            Self::Lost => "Lost",
            Self::Goal => "Goal",
        }
    }

    /// The state an event leads to (the arrows of Fig. 9 and Fig. 10, which agree on the states).
    pub const fn after(event: MissionEventKind) -> Self {
        match event {
            MissionEventKind::Arrival => Self::Arrival,
            MissionEventKind::Next => Self::NextLm,
            MissionEventKind::Found => Self::Found,
            MissionEventKind::Lost => Self::Lost,
            MissionEventKind::Goal => Self::Goal,
        }
    }

    /// The paper's modules for this state (Fig. 9): the default of a scenario without a
    /// `[mission]` section ([`map::params::PAPER_ACTIVE_SETS`]). Under SA the same sets are
    /// stacked as layers in the composer by slot, Avoid above Compass above MapNavi (Fig. 10).
    /// A run composes the sets of its scenario: [`Mission::modules_of`].
    pub fn modules(self) -> ModuleMask {
        map::params::PAPER_ACTIVE_SETS[self.index()]
    }

    /// This state's index in per-state tables ([`map::params::STATE_KEYS`] order): code - 1.
    pub const fn index(self) -> usize {
        self.code() as usize - 1
    }

    /// The state's key in a scenario's `[mission.active]` (`next_lm`, ...).
    pub const fn key(self) -> &'static str {
        map::params::STATE_KEYS[self.index()]
    }
}

/// Why a mission could not be set up.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum MissionError {
    /// The path is too short, too long or not a walk on the map: the check the scenario loader
    /// makes too ([`GraphMap::check_path`]), so a scenario that loads is a mission that starts.
    #[error(transparent)]
    Path(#[from] PathError),
}

/// What handling one event changed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Transition {
    /// The state before.
    pub from: MissionState,
    /// The state after.
    pub to: MissionState,
    /// Whether the active module set changed (a new epoch from the next tick).
    pub active_set_changed: bool,
    /// Whether the path was re-planned (the robot reached an unintended landmark).
    pub replanned: bool,
}

/// The mission supervisor's state machine.
#[derive(Clone, Debug)]
pub struct Mission {
    graph: GraphMap,
    path: Vec<LandmarkId>,
    /// Index in `path` of the landmark the robot is heading for.
    target: usize,
    state: MissionState,
    /// The active set of each state, by [`MissionState::index`].
    sets: [ModuleMask; 5],
    active: ActiveSetFrame,
    control: ModuleControlFrame,
    visited: Vec<LandmarkId>,
    replans: u32,
    finished: bool,
}

impl Mission {
    /// A mission along `path` (its first landmark is where the robot starts) over `graph`,
    /// with the paper's active sets ([`MissionState::modules`]). It starts in Arrival: MapNavi
    /// alone, turning toward the first arc.
    pub fn new(graph: GraphMap, path: Vec<LandmarkId>) -> Result<Self, MissionError> {
        Self::with_sets(graph, path, map::params::PAPER_ACTIVE_SETS)
    }

    /// A mission whose states compose `sets` (by [`MissionState::index`]: a scenario's
    /// `module_sets.active`, checked by the scenario loader).
    pub fn with_sets(
        graph: GraphMap,
        path: Vec<LandmarkId>,
        sets: [ModuleMask; 5],
    ) -> Result<Self, MissionError> {
        check_path(&graph, &path)?;
        let state = MissionState::Arrival;
        let mut mission = Self {
            graph,
            visited: vec![path[0]],
            path,
            target: 1,
            state,
            sets,
            active: ActiveSetFrame {
                modules: sets[state.index()],
                mission_state: state.code(),
                gains: [1.0; MAX_MODULES],
                epoch: 1,
                ..ActiveSetFrame::default()
            },
            control: ModuleControlFrame::default(),
            replans: 0,
            finished: false,
        };
        mission.publish_control(0);
        Ok(mission)
    }

    /// The current state.
    pub fn state(&self) -> MissionState {
        self.state
    }

    /// The modules this mission composes in `state`.
    pub fn modules_of(&self, state: MissionState) -> ModuleMask {
        self.sets[state.index()]
    }

    /// The active set in force (from `effective_tick` on).
    pub fn active_set(&self) -> &ActiveSetFrame {
        &self.active
    }

    /// What the modules aim for now.
    pub fn control(&self) -> &ModuleControlFrame {
        &self.control
    }

    /// The current plan, start first.
    pub fn path(&self) -> &[LandmarkId] {
        &self.path
    }

    /// Landmarks reached so far, in order (the start first).
    pub fn visited(&self) -> &[LandmarkId] {
        &self.visited
    }

    /// The landmark the robot heads for, and the one it comes from.
    pub fn leg(&self) -> (LandmarkId, LandmarkId) {
        (self.path[self.target - 1], self.path[self.target])
    }

    /// What is left of the plan: the landmark the robot heads for, then the rest to the goal.
    pub fn remaining_path(&self) -> &[LandmarkId] {
        &self.path[self.target.min(self.path.len())..]
    }

    /// Times the path was re-planned after reaching an unintended landmark.
    pub fn replans(&self) -> u32 {
        self.replans
    }

    /// Whether the goal has been reached.
    pub fn is_finished(&self) -> bool {
        self.finished
    }

    /// The graph map the mission plans on.
    pub fn graph(&self) -> &GraphMap {
        &self.graph
    }

    /// Handles MapNavi's `event` about `landmark`, raised with its frame for `tick`. The new
    /// active set holds from `tick + 1`; module control is always re-published with a new epoch,
    /// which is how MapNavi knows its event was answered.
    pub fn handle(
        &mut self,
        event: MissionEventKind,
        landmark: LandmarkId,
        tick: Tick,
    ) -> Transition {
        let from = self.state;
        let mut replanned = false;
        match event {
            MissionEventKind::Arrival => replanned = self.arrive(landmark),
            MissionEventKind::Goal => {
                if self.visited.last() != Some(&landmark) {
                    self.visited.push(landmark);
                }
                self.finished = true;
            }
            MissionEventKind::Next | MissionEventKind::Found | MissionEventKind::Lost => {}
        }
        let to = MissionState::after(event);
        self.state = to;
        let modules = self.modules_of(to);
        let active_set_changed = modules != self.active.modules;
        self.active.header = FrameHeader::at(tick);
        self.active.mission_state = to.code();
        self.active.finished = u8::from(self.finished);
        self.active.events_handled += 1;
        if active_set_changed || self.finished {
            self.active.modules = modules;
            self.active.epoch += 1;
            self.active.effective_tick = tick + 1;
        }
        self.publish_control(tick);
        Transition {
            from,
            to,
            active_set_changed,
            replanned,
        }
    }

    /// ARRIVAL at `landmark`: the intended one advances the plan; the start repeats nothing; any
    /// other is an unintended landmark, from which the rest of the path is planned anew.
    fn arrive(&mut self, landmark: LandmarkId) -> bool {
        let (from, to) = self.leg();
        if landmark == to {
            self.visited.push(landmark);
            if self.target + 1 < self.path.len() {
                self.target += 1;
            }
            false
        } else if landmark == from {
            false
        } else {
            self.visited.push(landmark);
            let goal = *self.path.last().expect("path has at least two landmarks");
            match self.graph.shortest_path(landmark, goal) {
                Some(plan) if plan.len() >= 2 && plan.len() <= MAX_PATH => {
                    self.path = plan;
                    self.target = 1;
                    self.replans += 1;
                    true
                }
                // No way on from here on the map: keep the plan; MapNavi reports what it finds.
                _ => false,
            }
        }
    }

    fn publish_control(&mut self, tick: Tick) {
        let (from, to) = self.leg();
        let control = &mut self.control;
        control.header = FrameHeader::at(tick);
        control.epoch += 1;
        control.desired_heading_rad = self.graph.heading(from, to).unwrap_or(0.0);
        control.next_landmark = to;
        control.next_is_goal = u8::from(self.target + 1 == self.path.len());
        control.mission_state = self.state.code();
        control.path_len = self.path.len() as u8;
        control.path_index = self.target as u8;
        control.path = [LandmarkId::NONE; MAX_PATH];
        control.path[..self.path.len()].copy_from_slice(&self.path);
    }
}

fn check_path(graph: &GraphMap, path: &[LandmarkId]) -> Result<(), MissionError> {
    Ok(graph.check_path(path)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use MissionEventKind as E;
    use MissionState as S;
    use frames::ModuleId;
    use map::graph::{GraphArc, Node};
    use nalgebra::Point2;
    use std::f64::consts::PI;

    fn id(value: u8) -> LandmarkId {
        LandmarkId(value)
    }

    /// 1 -east- 2 -south- 3, the long way round 1 -south- 4 -east- 3, and 5 on no corridor.
    fn square() -> GraphMap {
        let node = |value, x, y| Node {
            id: id(value),
            position: Point2::new(x, y),
        };
        let arc = |from, to, heading_rad, length_cm| GraphArc {
            from: id(from),
            to: id(to),
            heading_rad,
            length_cm,
        };
        GraphMap::new(
            vec![
                node(1, 0.0, 100.0),
                node(2, 100.0, 100.0),
                node(3, 100.0, 0.0),
                node(4, 0.0, 0.0),
                node(5, 500.0, 500.0),
            ],
            vec![
                arc(1, 2, PI / 2.0, 100.0),
                arc(2, 3, PI, 100.0),
                arc(4, 1, 0.0, 100.0),
                arc(4, 3, PI / 2.0, 150.0),
            ],
        )
        .unwrap()
    }

    /// The mission along 1 → 2 → 3.
    fn mission() -> Mission {
        Mission::new(square(), vec![id(1), id(2), id(3)]).unwrap()
    }

    fn modules(ids: &[ModuleId]) -> ModuleMask {
        ModuleMask::of(ids)
    }

    /// A mission brought into `state` by the event that leads there, about the landmark it
    /// starts from (an ARRIVAL there repeats nothing), handled at tick 10.
    fn in_state(state: S) -> Mission {
        let mut mission = mission();
        let event = match state {
            S::Arrival => E::Arrival,
            S::NextLm => E::Next,
            S::Found => E::Found,
            S::Lost => E::Lost,
            S::Goal => E::Goal,
        };
        mission.handle(event, id(1), 10);
        assert_eq!(mission.state(), state);
        mission
    }

    #[test]
    fn each_state_composes_the_modules_of_fig_9() {
        use ModuleId as M;
        let expected = [
            (S::Arrival, modules(&[M::MAPNAVI])),
            (S::NextLm, modules(&[M::AVOID, M::COMPASS, M::MAPNAVI])),
            (S::Found, modules(&[M::AVOID, M::MAPNAVI])),
            (S::Lost, modules(&[M::AVOID, M::COMPASS, M::MAPNAVI])),
            (S::Goal, modules(&[M::MAPNAVI])),
        ];
        for (state, set) in expected {
            assert_eq!(state.modules(), set, "{}", state.name());
            // And the mission in that state publishes that set, under that state's code.
            let mission = in_state(state);
            assert_eq!(mission.active_set().modules, set, "{}", state.name());
            assert_eq!(mission.active_set().mission_state, state.code());
            assert_eq!(mission.control().mission_state, state.code());
        }
        // The robot drives forward only where Avoid is composed.
        for state in S::ALL {
            let moving = matches!(state, S::NextLm | S::Found | S::Lost);
            assert_eq!(
                state.modules().contains(M::AVOID),
                moving,
                "{}",
                state.name()
            );
        }
    }

    #[test]
    fn state_codes_round_trip_and_zero_is_not_started() {
        for state in S::ALL {
            assert_eq!(S::from_code(state.code()), Some(state));
        }
        let codes: Vec<u8> = S::ALL.iter().map(|s| s.code()).collect();
        assert_eq!(codes, [1, 2, 3, 4, 5]);
        assert_eq!(S::from_code(0), None);
        assert_eq!(S::from_code(6), None);
        let names: Vec<&str> = S::ALL.iter().map(|s| s.name()).collect();
        assert_eq!(names, ["Arrival", "Next LM", "Found", "Lost", "Goal"]);
    }

    #[test]
    fn a_mission_starts_in_arrival_with_mapnavi_alone_aiming_at_the_first_arc() {
        let mission = mission();
        assert_eq!(mission.state(), S::Arrival);
        let active = mission.active_set();
        assert_eq!(active.modules, modules(&[ModuleId::MAPNAVI]));
        assert_eq!(active.mission_state, S::Arrival.code());
        assert_eq!((active.epoch, active.effective_tick), (1, 0));
        assert_eq!((active.events_handled, active.finished), (0, 0));
        assert_eq!(active.gains, [1.0; MAX_MODULES]);
        let control = mission.control();
        assert_eq!(control.epoch, 1);
        assert_eq!(control.header.tick, 0);
        assert_eq!(control.desired_heading_rad, PI / 2.0);
        assert_eq!(control.next_landmark, id(2));
        assert_eq!(control.next_is_goal, 0);
        assert_eq!((control.path_len, control.path_index), (3, 1));
        assert_eq!(control.path(), [id(1), id(2), id(3)]);
        assert_eq!(mission.leg(), (id(1), id(2)));
        assert_eq!(mission.visited(), [id(1)]);
        assert!(!mission.is_finished());
    }

    #[test]
    fn the_arrows_of_fig_9_lead_where_the_paper_says_with_the_set_switch() {
        // (from, event, to, whether the composed set changes)
        let arrows = [
            (S::Arrival, E::Next, S::NextLm, true),
            (S::NextLm, E::Found, S::Found, true),
            (S::Found, E::Lost, S::Lost, true),
            (S::Lost, E::Found, S::Found, true),
            (S::Lost, E::Next, S::NextLm, false),
            (S::Found, E::Arrival, S::Arrival, true),
            (S::NextLm, E::Arrival, S::Arrival, true),
            (S::Found, E::Goal, S::Goal, true),
            (S::Arrival, E::Goal, S::Goal, false),
        ];
        for (from, event, to, changed) in arrows {
            let mut mission = in_state(from);
            let transition = mission.handle(event, id(1), 20);
            assert_eq!(
                transition,
                Transition {
                    from,
                    to,
                    active_set_changed: changed,
                    replanned: false,
                },
                "{} --{}-->",
                from.name(),
                event.name()
            );
            assert_eq!(mission.state(), to);
            assert_eq!(mission.active_set().modules, to.modules());
        }
    }

    #[test]
    fn every_event_from_every_state_enters_its_state_and_switches_only_on_a_new_set() {
        for from in S::ALL {
            for event in [E::Arrival, E::Next, E::Found, E::Lost, E::Goal] {
                let mut mission = in_state(from);
                let before = *mission.active_set();
                let control_epoch = mission.control().epoch;
                let transition = mission.handle(event, id(1), 20);
                let to = S::after(event);
                let what = format!("{} --{}-->", from.name(), event.name());
                assert_eq!((transition.from, transition.to), (from, to), "{what}");
                let changed = from.modules() != to.modules();
                assert_eq!(transition.active_set_changed, changed, "{what}");
                let after = mission.active_set();
                assert_eq!(after.events_handled, before.events_handled + 1, "{what}");
                assert_eq!(after.header.tick, 20, "{what}");
                // A new epoch, in force from the next tick, exactly when the set changes or the
                // run finishes (the composer must see the finish even with the same set).
                let new_epoch = changed || event == E::Goal || from == S::Goal;
                if new_epoch {
                    assert_eq!(after.epoch, before.epoch + 1, "{what}");
                    assert_eq!(after.effective_tick, 21, "{what}");
                } else {
                    assert_eq!(after.epoch, before.epoch, "{what}");
                    assert_eq!(after.effective_tick, before.effective_tick, "{what}");
                }
                // Module control is answered on every event: MapNavi knows it was heard.
                assert_eq!(mission.control().epoch, control_epoch + 1, "{what}");
                assert_eq!(mission.control().header.tick, 20, "{what}");
            }
        }
    }

    #[test]
    fn events_handled_counts_every_event_and_the_epoch_only_the_switches() {
        let mut mission = mission();
        // Arrival (start) → Next LM → Lost → Next LM (same set) → Lost (same) → Found.
        let events = [E::Next, E::Lost, E::Next, E::Lost, E::Found];
        let mut epochs = Vec::new();
        for (i, event) in events.into_iter().enumerate() {
            mission.handle(event, id(2), 100 + i as u64);
            assert_eq!(mission.active_set().events_handled, i as u64 + 1);
            epochs.push((
                mission.active_set().epoch,
                mission.active_set().effective_tick,
            ));
        }
        assert_eq!(epochs, [(2, 101), (2, 101), (2, 101), (2, 101), (3, 105)]);
        assert_eq!(mission.control().epoch, 1 + events.len() as u64);
    }

    #[test]
    fn arriving_at_the_intended_landmark_advances_the_plan_and_the_control() {
        let mut mission = mission();
        mission.handle(E::Next, id(1), 1);
        mission.handle(E::Found, id(2), 40);
        let transition = mission.handle(E::Arrival, id(2), 50);
        assert!(!transition.replanned);
        assert_eq!(mission.visited(), [id(1), id(2)]);
        assert_eq!(mission.leg(), (id(2), id(3)));
        let control = mission.control();
        assert_eq!(control.next_landmark, id(3));
        // South: bearings are kept in [-π, π).
        assert_eq!(control.desired_heading_rad, -PI);
        assert_eq!(control.next_is_goal, 1);
        assert_eq!(control.path_index, 2);
        // The goal: finished, the goal visited once, the composer told from the next tick.
        mission.handle(E::Next, id(2), 60);
        mission.handle(E::Arrival, id(3), 90);
        assert_eq!(mission.visited(), [id(1), id(2), id(3)]);
        assert!(!mission.is_finished());
        let epoch = mission.active_set().epoch;
        mission.handle(E::Goal, id(3), 91);
        assert!(mission.is_finished());
        assert_eq!(mission.state(), S::Goal);
        assert_eq!(mission.visited(), [id(1), id(2), id(3)]);
        let active = mission.active_set();
        assert_eq!(active.finished, 1);
        assert_eq!((active.epoch, active.effective_tick), (epoch + 1, 92));
        assert_eq!(active.modules, modules(&[ModuleId::MAPNAVI]));
    }

    #[test]
    fn goal_without_a_last_arrival_records_the_goal_landmark() {
        let mut mission = mission();
        mission.handle(E::Goal, id(3), 7);
        assert!(mission.is_finished());
        assert_eq!(mission.visited(), [id(1), id(3)]);
    }

    #[test]
    fn arriving_at_the_start_again_repeats_nothing() {
        let mut mission = mission();
        mission.handle(E::Next, id(1), 1);
        let transition = mission.handle(E::Arrival, id(1), 5);
        assert!(!transition.replanned);
        assert_eq!(mission.visited(), [id(1)]);
        assert_eq!(mission.leg(), (id(1), id(2)));
        assert_eq!(mission.replans(), 0);
    }

    #[test]
    fn an_unintended_landmark_replans_from_there_to_the_goal() {
        let mut mission = mission();
        mission.handle(E::Next, id(1), 1);
        let transition = mission.handle(E::Arrival, id(4), 30);
        assert!(transition.replanned);
        assert_eq!(mission.replans(), 1);
        assert_eq!(mission.path(), [id(4), id(3)]);
        assert_eq!(mission.visited(), [id(1), id(4)]);
        assert_eq!(mission.leg(), (id(4), id(3)));
        let control = mission.control();
        assert_eq!(control.path(), [id(4), id(3)]);
        assert_eq!((control.path_len, control.path_index), (2, 1));
        assert_eq!(control.next_landmark, id(3));
        assert_eq!(control.next_is_goal, 1);
        assert_eq!(control.desired_heading_rad, PI / 2.0);
    }

    #[test]
    fn an_unintended_landmark_with_no_way_on_keeps_the_plan() {
        let mut mission = mission();
        mission.handle(E::Next, id(1), 1);
        let transition = mission.handle(E::Arrival, id(5), 30);
        assert!(!transition.replanned);
        assert_eq!(mission.replans(), 0);
        assert_eq!(mission.path(), [id(1), id(2), id(3)]);
        assert_eq!(mission.visited(), [id(1), id(5)]);
        assert_eq!(mission.leg(), (id(1), id(2)));
    }

    #[test]
    fn a_path_that_is_not_a_walk_on_the_map_is_refused() {
        let refused = |path: Vec<LandmarkId>| Mission::new(square(), path).unwrap_err();
        assert_eq!(
            refused(vec![id(1)]),
            MissionError::Path(PathError::TooShort(1))
        );
        assert_eq!(
            refused(vec![id(1), id(3)]),
            MissionError::Path(PathError::NotAdjacent {
                index: 1,
                from: id(1),
                to: id(3)
            })
        );
        assert!(matches!(
            refused(vec![id(1); MAX_PATH + 1]),
            MissionError::Path(PathError::TooLong(_))
        ));
    }

    /// The plan left as `small`'s mission (1 → 2 → 3) is run, event by event, as a lockstep run
    /// raises them: what the status line's ETA is measured on.
    #[test]
    fn the_remaining_path_starts_at_the_landmark_the_robot_heads_for() {
        let scenario = map::scenario::load("small").unwrap();
        let mut mission = Mission::new(scenario.robot_map.clone(), scenario.path.clone()).unwrap();
        let ids = |ids: &[u8]| ids.iter().map(|&i| LandmarkId(i)).collect::<Vec<_>>();
        assert_eq!(mission.path(), ids(&[1, 2, 3]));
        assert_eq!(mission.remaining_path(), ids(&[2, 3]));
        let events = [
            (MissionEventKind::Arrival, 1, 0, [2, 3].as_slice()),
            (MissionEventKind::Next, 2, 1, &[2, 3]),
            (MissionEventKind::Found, 2, 56, &[2, 3]),
            (MissionEventKind::Arrival, 2, 128, &[3]),
            (MissionEventKind::Next, 3, 155, &[3]),
            (MissionEventKind::Found, 3, 211, &[3]),
        ];
        for (event, landmark, tick, left) in events {
            mission.handle(event, LandmarkId(landmark), tick);
            assert_eq!(
                mission.remaining_path(),
                ids(left),
                "after {event:?} at tick {tick}"
            );
        }
        assert_eq!(mission.leg(), (LandmarkId(2), LandmarkId(3)));
    }

    #[test]
    fn a_mission_composes_the_sets_it_is_given_and_switches_on_them() {
        let [avoid, compass, mapnavi] = ModuleId::BUILT_IN;
        let fourth = ModuleId(3);
        // Next LM takes a fourth module; Found takes the same set as Next LM.
        let mut sets = map::params::PAPER_ACTIVE_SETS;
        sets[S::NextLm.index()] = modules(&[avoid, mapnavi, fourth]);
        sets[S::Found.index()] = modules(&[avoid, mapnavi, fourth]);
        let mut mission = Mission::with_sets(square(), vec![id(1), id(2), id(3)], sets).unwrap();
        assert_eq!(mission.active_set().modules, modules(&[mapnavi]));
        let next = mission.handle(E::Next, id(1), 5);
        assert!(next.active_set_changed);
        assert_eq!(
            mission.active_set().modules,
            modules(&[avoid, mapnavi, fourth])
        );
        assert_eq!(mission.modules_of(S::NextLm), sets[1]);
        // The same set in the next state: no switch, no new epoch.
        let epoch = mission.active_set().epoch;
        let found = mission.handle(E::Found, id(2), 9);
        assert!(!found.active_set_changed);
        assert_eq!(mission.active_set().epoch, epoch);
        mission.handle(E::Lost, id(2), 12);
        assert_eq!(
            mission.active_set().modules,
            modules(&[avoid, compass, mapnavi])
        );
        // The keys and indices follow the frame codes.
        let keys: Vec<&str> = S::ALL.iter().map(|s| s.key()).collect();
        assert_eq!(keys, ["arrival", "next_lm", "found", "lost", "goal"]);
    }
}
