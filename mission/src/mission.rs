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
    ModuleControlFrame, ModuleId, ModuleMask, Tick,
};
use map::graph::{GraphMap, PathError};

/// The supervisor's states (Fig. 9).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MissionState {
    /// At a landmark, turning toward the next arc: MapNavi alone.
    Arrival,
    /// Travelling the corridor toward the next landmark: Avoid, Compass, MapNavi.
    NextLm,
    /// In the next landmark's observable area: Avoid and MapNavi (no corridor to follow).
    Found,
    /// Lost the landmark while approaching: Avoid, Compass, MapNavi.
    Lost,
    /// At the final landmark: MapNavi alone (it stops the robot).
    Goal,
}

impl MissionState {
    /// Every state, in code order.
    pub const ALL: [Self; 5] = [
        Self::Arrival,
        Self::NextLm,
        Self::Found,
        Self::Lost,
        Self::Goal,
    ];

    /// The code written to frames (`mission_state` fields); 0 is "not started".
    pub const fn code(self) -> u8 {
        match self {
            Self::Arrival => 1,
            Self::NextLm => 2,
            Self::Found => 3,
            Self::Lost => 4,
            Self::Goal => 5,
        }
    }

    /// The state for a frame code.
    pub const fn from_code(code: u8) -> Option<Self> {
        match code {
            1 => Some(Self::Arrival),
            2 => Some(Self::NextLm),
            3 => Some(Self::Found),
            4 => Some(Self::Lost),
            5 => Some(Self::Goal),
            _ => None,
        }
    }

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

    /// The modules composed in this state (Fig. 9). Under SA the same sets are stacked as layers
    /// in the composer, Avoid above Compass above MapNavi (Fig. 10).
    pub fn modules(self) -> ModuleMask {
        use ModuleId as M;
        match self {
            Self::Arrival | Self::Goal => ModuleMask::of(&[M::MAPNAVI]),
            Self::NextLm | Self::Lost => ModuleMask::of(&[M::AVOID, M::COMPASS, M::MAPNAVI]),
            Self::Found => ModuleMask::of(&[M::AVOID, M::MAPNAVI]),
        }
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
    active: ActiveSetFrame,
    control: ModuleControlFrame,
    visited: Vec<LandmarkId>,
    replans: u32,
    finished: bool,
}

impl Mission {
    /// A mission along `path` (its first landmark is where the robot starts) over `graph`.
    /// It starts in Arrival: MapNavi alone, turning toward the first arc.
    pub fn new(graph: GraphMap, path: Vec<LandmarkId>) -> Result<Self, MissionError> {
        check_path(&graph, &path)?;
        let state = MissionState::Arrival;
        let mut mission = Self {
            graph,
            visited: vec![path[0]],
            path,
            target: 1,
            state,
            active: ActiveSetFrame {
                modules: state.modules(),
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
        let modules = to.modules();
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

    /// The plan left as `small`'s mission (1 → 2 → 3) is run, event by event, as a lockstep run
    /// raises them: what the status line's ETA is measured on (issue 13).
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
}
