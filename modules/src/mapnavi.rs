//! The MapNavi module (paper 5.4.3, Fig. 7): leads the robot along the supervisor's landmark path
//! and raises the mission events ARRIVAL, NEXT, FOUND, LOST and GOAL.
//!
//! # States and events
//!
//! - **Start**: with a path (`path_len > 0`, `next_landmark` set) → Arrival raising ARRIVAL
//!   about the current landmark (`path[path_index - 1]`, or `path[0]` when `path_index` is 0);
//!   already at the path's last landmark → Stop raising GOAL; no path → No Plan.
//! - **Arrival**: PF toward `control.desired_heading_rad` seen from the compass (the heading
//!   fall-off of Table 2). TF is the g_MapNavi row times [`MapNaviConfig::arrival_tf_scale`]
//!   (0 by default: the robot turns on the spot, "after rotating to the next landmark").
//!   Facing the heading within [`MapNaviConfig::facing_tolerance_rad`] → Next LM raising NEXT
//!   about `control.next_landmark`.
//! - **Next LM**: PF 0. Hearing any landmark other than the one just left (the landmark of the
//!   last ARRIVAL) → Approach raising FOUND about the heard landmark.
//! - **Approach**: PF toward the heard landmark's receiver bearing. Its near zone (or the
//!   upward receiver) heard → Near. Nothing but the landmark just left heard → Lost.
//! - **Near**: the near landmark is `control.next_landmark` → Detect; another → Recovery.
//! - **Detect**: `control.next_is_goal` → Stop raising GOAL; else → Arrival raising ARRIVAL
//!   about the detected landmark.
//! - **Recovery**: → Arrival raising ARRIVAL about the unintended landmark; the supervisor knows
//!   from the id that it was not the intended one and re-plans from there.
//! - **Lost**: PF toward where the target was last heard (the compass heading of its last
//!   bearing in Approach or Near; the paper leaves Lost's PF open). Re-heard → Approach *without
//!   an event*: the supervisor was never told the landmark was lost, so it is still in its Found
//!   state. Not heard for [`MapNaviConfig::lost_ticks`] ticks → Next LM raising LOST about the
//!   lost landmark.
//! - **Stop**: PF 0, TF 0: the robot stops. Left only by a reset.
//! - **No Plan**: PF 0; as soon as control carries a path, Start's decision is taken.
//!
//! One transition per tick, on that tick's inputs; the frame reports the state entered. Outside
//! Arrival and Stop the TF is the fixed g_MapNavi row (Table 3: 70, 53, 3, 0, 0 cm at 0°, 45°,
//! 90°, 135°, behind), "the same as Compass".
//!
//! # Waiting for the supervisor's answer
//!
//! After raising an event MapNavi remembers the control epoch it saw, and until a control frame
//! with a newer epoch arrives it neither reads control (Arrival's heading, Near's intended
//! landmark, Detect's goal flag, No Plan's path) nor raises another event; in Arrival it outputs
//! PF 0 and TF 0 meanwhile. Transitions that need neither (Approach ↔ Lost, Approach → Near)
//! still happen. This relies on the supervisor publishing a new control frame in answer to
//! every event, which it does because every event changes its mission state, a control field.
//!
//! # Resuming after a restart
//!
//! Start reads `control.mission_state` through [`MissionStateCodes`]. With the supervisor in
//! Arrival (where it starts a mission), not started (0) or in an unknown state, MapNavi announces
//! itself with ARRIVAL about the current landmark as above; for a supervisor already in Arrival
//! that is a repeat about the leg's origin, which changes nothing but re-publishes control. A
//! restarted MapNavi that finds the supervisor further on resumes silently: Next LM or Lost →
//! Next LM, Found → Approach (which falls to Lost, with its timeout, if nothing is heard), Goal →
//! Stop. The landmark just left is taken from the path (`path[path_index - 1]`). A control
//! `reset` (once per epoch) drops all state and takes the same decision.

use crate::compass::{front_transform, heading_potential};
use crate::perception::{HeadingFilter, HeadingParams};
use crate::{
    AngularProfile, Behaviour, ConfigError, ModuleInput, ResetLatch, non_negative, sanitise,
};
use frames::{
    LandmarkId, LandmarkReading, MissionEventKind, ModuleControlFrame, ModuleId, PotentialFrame,
    Tick, angle_difference, wrap_angle,
};
use serde::{Deserialize, Serialize};

/// The supervisor's mission state codes (`ModuleControlFrame::mission_state`) that a restarted
/// MapNavi resumes from silently. The defaults are the mission crate's codes, which number
/// Fig. 9's states by the event that enters them (NEXT = 2 → Next LM, FOUND = 3 → Found, ...);
/// any other code (0 "not started", 1 Arrival) makes Start announce ARRIVAL.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct MissionStateCodes {
    /// Supervisor in Next LM.
    pub next_lm: u8,
    /// Supervisor in Found.
    pub found: u8,
    /// Supervisor in Lost.
    pub lost: u8,
    /// Supervisor in Goal.
    pub goal: u8,
}

impl MissionStateCodes {
    /// Fig. 9's states numbered by the code of the event that enters them.
    pub const DEFAULT: Self = Self {
        next_lm: 2,
        found: 3,
        lost: 4,
        goal: 5,
    };
}

impl Default for MissionStateCodes {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// MapNavi's shapes and limits.
///
/// A scenario's `[modules.mapnavi]` section (every key optional, unknown ones refused).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct MapNaviConfig {
    /// PF by angular distance from the target direction, values in [0, 1].
    pub pf_fall_off: AngularProfile,
    /// TF in cm by angle from the robot's front (Table 3's g_MapNavi row).
    pub tf_cm: AngularProfile,
    /// In Arrival the TF row is multiplied by this (0: turn on the spot; 1: as elsewhere).
    pub arrival_tf_scale: f64,
    /// Arrival → Next LM once the compass is within this of the desired heading, radians.
    pub facing_tolerance_rad: f64,
    /// Lost → Next LM (LOST) after this many ticks without hearing a landmark, counted by the
    /// sensor frames' `header.tick`, so ticks the module missed count too.
    pub lost_ticks: u64,
    /// The supervisor's state codes to resume from.
    pub mission_states: MissionStateCodes,
    /// The compass's and the wheels' noise, for the heading filter (off by default).
    pub heading: HeadingParams,
}

impl MapNaviConfig {
    /// The paper's rows and this project's choices for the rest.
    pub const DEFAULT: Self = Self {
        pf_fall_off: AngularProfile::HEADING_FALL_OFF,
        tf_cm: AngularProfile([70.0, 53.0, 3.0, 0.0, 0.0]),
        arrival_tf_scale: 0.0,
        facing_tolerance_rad: 15.0 * std::f64::consts::PI / 180.0,
        lost_ticks: 40,
        mission_states: MissionStateCodes::DEFAULT,
        heading: HeadingParams::DEFAULT,
    };

    /// Checks the profiles and that the scale and tolerance are finite and ≥ 0.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.pf_fall_off.validate("pf_fall_off", 0.0, 1.0)?;
        self.tf_cm.validate("tf_cm", 0.0, f64::MAX)?;
        non_negative("arrival_tf_scale", self.arrival_tf_scale)?;
        non_negative("facing_tolerance_rad", self.facing_tolerance_rad)?;
        self.heading.validate()
    }
}

impl Default for MapNaviConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

frames::code_enum! {
    /// MapNavi's states (Fig. 7).
    pub enum State {
        /// Initial settings; decides on the first control frame.
        Start = 0,
        /// At a landmark, turning to the next arc's map direction.
        Arrival = 1,
        /// Travelling to the next landmark, outside any observable area.
        NextLm = 2,
        /// Inside a landmark's observable area, heading for it.
        Approach = 3,
        /// In a landmark's near zone, identifying it.
        Near = 4,
        /// The landmark was lost while approaching it.
        Lost = 5,
        /// Identified the intended landmark.
        Detect = 6,
        /// Reached an unintended landmark.
        Recovery = 7,
        /// At the destination: the robot stops.
        Stop = 8,
        /// No path was given.
        NoPlan = 9,
    }
}

impl State {
    /// Name for logs and records.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Start => "Start",
            Self::Arrival => "Arrival",
            Self::NextLm => "NextLm",
            Self::Approach => "Approach",
            Self::Near => "Near",
            Self::Lost => "Lost",
            Self::Detect => "Detect",
            Self::Recovery => "Recovery",
            Self::Stop => "Stop",
            Self::NoPlan => "NoPlan",
        }
    }

    /// Whether MapNavi claims control under SA in this state.
    pub const fn claims_control(self) -> bool {
        matches!(
            self,
            Self::Arrival
                | Self::Approach
                | Self::Near
                | Self::Detect
                | Self::Recovery
                | Self::Stop
        )
    }
}

/// A mission event and the landmark it is about.
pub type Event = (MissionEventKind, LandmarkId);

/// The MapNavi module.
#[derive(Clone, Debug)]
pub struct MapNavi {
    config: MapNaviConfig,
    state: State,
    /// The landmark of the last ARRIVAL: Next LM does not take it for the next one.
    left: LandmarkId,
    /// The landmark being approached or identified.
    target: LandmarkId,
    /// The tick Lost was entered.
    lost_since: Tick,
    /// Where the target was last heard, as a compass heading (rad): Lost heads there.
    last_heard_heading_rad: Option<f64>,
    /// The control epoch seen when the last event was raised, until a newer one arrives.
    awaiting_newer_than: Option<u64>,
    /// The event raised last, until answered.
    pending: Option<Event>,
    /// The heading filter (off by default: the compass as it reads), and what it read this
    /// tick (a compass bearing, rad): MapNavi faces, heads and remembers by it.
    heading: HeadingFilter,
    heading_rad: f64,
    reset_latch: ResetLatch,
}

impl MapNavi {
    /// A MapNavi module with `config`, in Start.
    pub fn new(config: MapNaviConfig) -> Self {
        Self {
            config,
            state: State::Start,
            left: LandmarkId::NONE,
            target: LandmarkId::NONE,
            lost_since: 0,
            last_heard_heading_rad: None,
            awaiting_newer_than: None,
            pending: None,
            heading: HeadingFilter::new(),
            heading_rad: f64::NAN,
            reset_latch: ResetLatch::default(),
        }
    }

    /// The current state.
    pub fn state(&self) -> State {
        self.state
    }

    /// Whether MapNavi waits for the supervisor's answer to its last event.
    pub fn awaiting_control(&self) -> bool {
        self.awaiting_newer_than.is_some()
    }

    /// The last event raised while it is unanswered (an adapter may repeat it if it fears the
    /// frame that carried it was lost).
    pub fn pending_event(&self) -> Option<Event> {
        self.pending
    }

    /// The landmark of the last ARRIVAL, which Next LM ignores.
    pub fn last_landmark(&self) -> Option<LandmarkId> {
        self.left.get()
    }

    /// The landmark being approached or identified.
    pub fn target_landmark(&self) -> Option<LandmarkId> {
        self.target.get()
    }

    /// Start's decision (also taken from No Plan once a path arrives, and after a reset).
    fn begin(&mut self, control: &ModuleControlFrame) -> Option<Event> {
        let path = control.path();
        if path.is_empty() {
            self.state = State::NoPlan;
            return None;
        }
        let current_index = (control.path_index as usize)
            .saturating_sub(1)
            .min(path.len() - 1);
        let current = path[current_index];
        let at_goal = current_index == path.len() - 1;
        let codes = self.config.mission_states;
        let mission = control.mission_state;
        self.left = current;
        self.target = control.next_landmark;
        let (state, event) = if mission == codes.goal {
            (State::Stop, None)
        } else if at_goal {
            (State::Stop, Some((MissionEventKind::Goal, current)))
        } else if control.next_landmark.get().is_none() {
            (State::NoPlan, None)
        } else if mission == codes.next_lm || mission == codes.lost {
            (State::NextLm, None)
        } else if mission == codes.found {
            (State::Approach, None)
        } else {
            (State::Arrival, Some((MissionEventKind::Arrival, current)))
        };
        self.state = state;
        event
    }

    /// At most one transition on this tick's inputs; returns the event it raises.
    fn transition(&mut self, input: &ModuleInput<'_>) -> Option<Event> {
        let control = input.control;
        let sensors = input.sensors;
        let free = self.awaiting_newer_than.is_none();
        let reading = &sensors.landmark;
        let heard = reading.landmark().filter(|&id| id != self.left);
        let tick = sensors.header.tick;
        match self.state {
            State::Start => self.begin(control),
            State::NoPlan if free && !control.path().is_empty() => self.begin(control),
            State::Arrival if free => {
                let error = angle_difference(self.heading_rad, control.desired_heading_rad);
                if error.abs() <= self.config.facing_tolerance_rad {
                    self.state = State::NextLm;
                    Some((MissionEventKind::Next, control.next_landmark))
                } else {
                    None
                }
            }
            State::NextLm if free => {
                let id = heard?;
                self.target = id;
                self.state = State::Approach;
                Some((MissionEventKind::Found, id))
            }
            State::Approach => {
                match heard {
                    Some(id) => {
                        self.target = id;
                        if in_near_zone(reading) {
                            self.state = State::Near;
                        }
                    }
                    None => {
                        self.state = State::Lost;
                        self.lost_since = tick;
                    }
                }
                None
            }
            State::Near if free => {
                self.state = if self.target == control.next_landmark {
                    State::Detect
                } else {
                    State::Recovery
                };
                None
            }
            State::Detect if free => {
                if control.next_is_goal != 0 {
                    self.state = State::Stop;
                    Some((MissionEventKind::Goal, self.target))
                } else {
                    self.left = self.target;
                    self.state = State::Arrival;
                    Some((MissionEventKind::Arrival, self.target))
                }
            }
            State::Recovery if free => {
                self.left = self.target;
                self.state = State::Arrival;
                Some((MissionEventKind::Arrival, self.target))
            }
            State::Lost => {
                if let Some(id) = heard {
                    self.target = id;
                    self.state = State::Approach;
                    None
                } else if free && tick.saturating_sub(self.lost_since) >= self.config.lost_ticks {
                    self.state = State::NextLm;
                    Some((MissionEventKind::Lost, self.target))
                } else {
                    None
                }
            }
            _ => None,
        }
    }

    fn write_output(&self, input: &ModuleInput<'_>, frame: &mut PotentialFrame) {
        let grid = input.sensors.grid();
        let c = &self.config;
        match self.state {
            State::Stop => {}
            State::Arrival => {
                if self.awaiting_newer_than.is_none() {
                    let relative =
                        angle_difference(self.heading_rad, input.control.desired_heading_rad);
                    heading_potential(grid, relative, &c.pf_fall_off, frame.pf_mut());
                    front_transform(grid, &c.tf_cm, c.arrival_tf_scale, frame.tf_mut());
                }
            }
            State::Approach | State::Near => {
                if let Some(bearing) = self.target_bearing(input) {
                    heading_potential(grid, bearing, &c.pf_fall_off, frame.pf_mut());
                }
                front_transform(grid, &c.tf_cm, 1.0, frame.tf_mut());
            }
            State::Lost => {
                if let Some(heading) = self.last_heard_heading_rad {
                    let relative = angle_difference(self.heading_rad, heading);
                    heading_potential(grid, relative, &c.pf_fall_off, frame.pf_mut());
                }
                front_transform(grid, &c.tf_cm, 1.0, frame.tf_mut());
            }
            _ => front_transform(grid, &c.tf_cm, 1.0, frame.tf_mut()),
        }
    }
}

impl MapNavi {
    /// The bearing of the target this tick (relative to the front), if it is heard.
    fn target_bearing(&self, input: &ModuleInput<'_>) -> Option<f64> {
        let reading = &input.sensors.landmark;
        (reading.landmark() == self.target.get())
            .then(|| reading.bearing_rad())
            .flatten()
    }
}

/// Whether the reading places the robot in the heard landmark's near zone: the near flag, or
/// only the upward receiver hearing it.
fn in_near_zone(reading: &LandmarkReading) -> bool {
    reading.is_near() || reading.sector == LandmarkReading::SECTOR_ABOVE
}

impl Behaviour for MapNavi {
    fn id(&self) -> ModuleId {
        ModuleId::MAPNAVI
    }

    fn step(&mut self, input: &ModuleInput<'_>) -> PotentialFrame {
        let control = input.control;
        if self.reset_latch.take(control) {
            self.reset();
        }
        if let Some(seen) = self.awaiting_newer_than
            && control.epoch > seen
        {
            self.awaiting_newer_than = None;
            self.pending = None;
        }
        self.heading_rad = self.heading.update(&self.config.heading, input.sensors);
        let event = self.transition(input);
        self.last_heard_heading_rad = match self.state {
            State::Approach | State::Near => self
                .target_bearing(input)
                .map(|bearing| wrap_angle(self.heading_rad + bearing))
                .or(self.last_heard_heading_rad),
            State::Lost => self.last_heard_heading_rad,
            _ => None,
        };
        let mut frame = PotentialFrame::empty(ModuleId::MAPNAVI, input.sensors.grid());
        frame.header.tick = input.sensors.header.tick;
        if let Some((kind, landmark)) = event {
            frame.set_event(kind, landmark);
            self.awaiting_newer_than = Some(control.epoch);
            self.pending = event;
        }
        self.write_output(input, &mut frame);
        frame.state = self.state.code();
        frame.claims_control = u8::from(self.state.claims_control());
        sanitise(&mut frame);
        frame
    }

    fn reset(&mut self) {
        *self = Self {
            reset_latch: self.reset_latch,
            ..Self::new(self.config)
        };
    }

    fn state_code(&self) -> u8 {
        self.state.code()
    }

    fn state_name(&self) -> &'static str {
        self.state.name()
    }
}

#[cfg(test)]
mod tests;
