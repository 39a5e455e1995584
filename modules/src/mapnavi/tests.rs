//! MapNavi's tests: scripted legs through every transition, the wait-for-newer-control rule,
//! resuming, fine grids and the output laws.

use super::*;
use frames::{DirectionGrid, MAX_PATH, SensorFrame};
use proptest::prelude::*;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_3};

use MissionEventKind::{
    Arrival as ARRIVAL, Found as FOUND, Goal as GOAL, Lost as LOST, Next as NEXT,
};

/// A MapNavi, the supervisor's control and the sensors, stepped one tick at a time.
struct Run {
    navi: MapNavi,
    control: ModuleControlFrame,
    sensors: SensorFrame,
}

impl Run {
    fn new(grid: DirectionGrid) -> Self {
        Self {
            navi: MapNavi::new(MapNaviConfig::default()),
            control: ModuleControlFrame::default(),
            sensors: SensorFrame::empty(grid, 80.0),
        }
    }

    /// The paper's grid, with the supervisor having started a mission on leg `index` of `path`
    /// (as the mission crate does: in Arrival).
    fn on_path(path: &[u8], index: u8, heading: f64) -> Self {
        let mut run = Self::new(DirectionGrid::paper());
        run.publish(|c| set_leg(c, path, index, heading, ARRIVAL_STATE));
        run
    }

    /// The supervisor publishes a changed control frame (a newer epoch).
    fn publish(&mut self, edit: impl FnOnce(&mut ModuleControlFrame)) {
        edit(&mut self.control);
        self.control.epoch += 1;
    }

    /// The supervisor answers an event by entering mission state `code`.
    fn answer(&mut self, code: u8) {
        self.publish(|c| c.mission_state = code);
    }

    fn hear(&mut self, id: u8, sector: u8, near: bool) {
        self.sensors.landmark = LandmarkReading {
            id: LandmarkId(id),
            sector,
            near: u8::from(near),
            ..LandmarkReading::NOTHING
        };
    }

    fn silence(&mut self) {
        self.sensors.landmark = LandmarkReading::NOTHING;
    }

    /// The robot turns to `compass_rad` by the next tick, as its motors report: the heading
    /// filter follows a turn the motors report at once.
    fn face(&mut self, compass_rad: f64) {
        self.sensors.motor_omega_rad_s = angle_difference(self.sensors.compass_rad, compass_rad)
            / frames::TickPeriod::DEFAULT.seconds();
        self.sensors.compass_rad = compass_rad;
    }

    fn step(&mut self) -> PotentialFrame {
        let frame = self.navi.step(&ModuleInput {
            sensors: &self.sensors,
            control: &self.control,
        });
        assert_eq!(frame.header.tick, self.sensors.header.tick);
        self.sensors.header.tick += 1;
        self.sensors.motor_omega_rad_s = 0.0;
        frame
    }

    /// Steps once and checks the state entered and the event raised.
    fn expect(&mut self, state: State, event: Option<(MissionEventKind, u8)>) -> PotentialFrame {
        let tick = self.sensors.header.tick;
        let frame = self.step();
        assert_eq!(
            State::from_code(frame.state),
            Some(state),
            "tick {tick}: state {}",
            self.navi.state_name()
        );
        let got = frame.event().map(|kind| (kind, frame.event_landmark.0));
        assert_eq!(got, event, "tick {tick}: event");
        assert_eq!(frame.claims(), state.claims_control());
        frame
    }
}

/// Control for leg `index` of `path`: heading for `path[index]` along `heading`.
fn set_leg(c: &mut ModuleControlFrame, path: &[u8], index: u8, heading: f64, mission: u8) {
    c.path = [LandmarkId::NONE; MAX_PATH];
    for (slot, &id) in c.path.iter_mut().zip(path) {
        *slot = LandmarkId(id);
    }
    c.path_len = path.len() as u8;
    c.path_index = index;
    c.next_landmark = path
        .get(index as usize)
        .map_or(LandmarkId::NONE, |&id| LandmarkId(id));
    c.next_is_goal = u8::from(index as usize + 1 == path.len());
    c.desired_heading_rad = heading;
    c.mission_state = mission;
}

const CODES: MissionStateCodes = MissionStateCodes::DEFAULT;

/// The supervisor's Arrival code: where it starts a mission.
const ARRIVAL_STATE: u8 = 1;

fn argmax(values: &[f64]) -> usize {
    (0..values.len())
        .max_by(|&a, &b| values[a].total_cmp(&values[b]))
        .unwrap()
}

/// Brings a run on path [1, 2, 3] to Approach toward landmark 2, FOUND answered.
fn approaching_2() -> Run {
    let mut run = Run::on_path(&[1, 2, 3], 1, FRAC_PI_2);
    run.expect(State::Arrival, Some((ARRIVAL, 1)));
    run.answer(ARRIVAL_STATE);
    run.face(FRAC_PI_2);
    run.expect(State::NextLm, Some((NEXT, 2)));
    run.answer(CODES.next_lm);
    run.hear(2, 0, false);
    run.expect(State::Approach, Some((FOUND, 2)));
    run.answer(CODES.found);
    run
}

#[test]
fn mapnavi_follows_a_whole_path_to_the_goal() {
    let mut run = Run::on_path(&[1, 2, 3], 1, FRAC_PI_2);
    // Start: announces the landmark it stands at.
    let frame = run.expect(State::Arrival, Some((ARRIVAL, 1)));
    assert!(frame.pf().iter().all(|&p| p == 0.0), "waits for the answer");
    run.answer(ARRIVAL_STATE);

    // Arrival: turns toward the arc's heading (π/2 to the right), on the spot.
    let frame = run.expect(State::Arrival, None);
    assert_eq!(DirectionGrid::paper().angle(argmax(frame.pf())), FRAC_PI_2);
    assert!(frame.tf().iter().all(|&g| g == 0.0));
    run.face(FRAC_PI_2 - 0.1);
    run.expect(State::NextLm, Some((NEXT, 2)));
    run.answer(CODES.next_lm);

    // Next LM: the landmark just left is not the next one.
    run.hear(1, 3, false);
    let frame = run.expect(State::NextLm, None);
    assert!(frame.pf().iter().all(|&p| p == 0.0));
    assert_eq!(frame.tf(), &[0.0, 0.0, 3.0, 53.0, 70.0, 53.0, 3.0, 0.0]);
    run.hear(2, 1, false);
    run.expect(State::Approach, Some((FOUND, 2)));
    run.answer(CODES.found);

    // Approach: heads for the receiver that hears it.
    let frame = run.expect(State::Approach, None);
    assert_eq!(
        argmax(frame.pf()),
        DirectionGrid::paper().nearest(FRAC_PI_3)
    );
    run.hear(2, LandmarkReading::SECTOR_ABOVE, true);
    run.expect(State::Near, None);
    run.expect(State::Detect, None);
    run.expect(State::Arrival, Some((ARRIVAL, 2)));
    assert_eq!(run.navi.last_landmark(), Some(LandmarkId(2)));

    // The supervisor plans the last leg.
    run.publish(|c| set_leg(c, &[1, 2, 3], 2, -FRAC_PI_2, ARRIVAL_STATE));
    run.face(-FRAC_PI_2);
    run.expect(State::NextLm, Some((NEXT, 3)));
    run.answer(CODES.next_lm);
    run.expect(State::NextLm, None); // still under landmark 2
    run.hear(3, 0, false);
    run.expect(State::Approach, Some((FOUND, 3)));
    run.answer(CODES.found);
    run.hear(3, 0, true);
    run.expect(State::Near, None);
    run.expect(State::Detect, None);
    let frame = run.expect(State::Stop, Some((GOAL, 3)));
    assert!(frame.pf().iter().all(|&p| p == 0.0));
    assert!(frame.tf().iter().all(|&g| g == 0.0), "the robot stops");
    run.answer(CODES.goal);
    run.expect(State::Stop, None);
}

#[test]
fn mapnavi_waits_for_newer_control_before_acting_on_it_after_an_event() {
    let mut run = Run::on_path(&[1, 2, 3], 1, 0.0);
    run.face(0.0); // already facing the arc
    run.expect(State::Arrival, Some((ARRIVAL, 1)));
    for _ in 0..3 {
        let frame = run.expect(State::Arrival, None);
        assert!(frame.pf().iter().all(|&p| p == 0.0));
        assert!(frame.tf().iter().all(|&g| g == 0.0));
        assert!(run.navi.awaiting_control());
        assert_eq!(run.navi.pending_event(), Some((ARRIVAL, LandmarkId(1))));
    }
    run.answer(ARRIVAL_STATE);
    run.expect(State::NextLm, Some((NEXT, 2)));
    assert!(run.navi.awaiting_control());

    // No second event before the first is answered.
    run.hear(2, 0, false);
    run.expect(State::NextLm, None);
    run.answer(CODES.next_lm);
    run.expect(State::Approach, Some((FOUND, 2)));

    // Near does not read the intended landmark until FOUND is answered.
    run.hear(2, 0, true);
    run.expect(State::Near, None);
    run.expect(State::Near, None);
    run.answer(CODES.found);
    run.expect(State::Detect, None);
}

#[test]
fn mapnavi_goes_lost_comes_back_silently_and_raises_lost_after_its_timeout() {
    let mut run = approaching_2();
    run.silence();
    run.expect(State::Lost, None);
    run.hear(2, 0, false);
    run.expect(State::Approach, None);

    // The landmark just left does not count as hearing the target.
    run.hear(1, 0, false);
    run.expect(State::Lost, None);
    let lost_ticks = MapNaviConfig::default().lost_ticks;
    for _ in 1..lost_ticks {
        run.expect(State::Lost, None);
    }
    run.expect(State::NextLm, Some((LOST, 2)));
    run.answer(CODES.lost);
    run.hear(2, 5, false);
    run.expect(State::Approach, Some((FOUND, 2)));
}

#[test]
fn lost_heads_where_the_target_was_last_heard_as_the_compass_turns() {
    let mut run = approaching_2();
    let grid = DirectionGrid::paper();
    // Heard dead ahead while facing east (π/2): the target lies east.
    let heard = run.expect(State::Approach, None);
    assert_eq!(argmax(heard.pf()), grid.front());
    run.silence();
    let lost = run.expect(State::Lost, None);
    assert_eq!(argmax(lost.pf()), grid.front(), "{:?}", lost.pf());
    // Turned to face north (0), east is a quarter to the right.
    run.face(0.0);
    let lost = run.expect(State::Lost, None);
    assert_eq!(
        argmax(lost.pf()),
        grid.nearest(FRAC_PI_2),
        "{:?}",
        lost.pf()
    );
    assert!(lost.pf()[grid.nearest(-FRAC_PI_2)] <= 0.0);
    // Once LOST is raised the bearing is forgotten: Next LM wants nothing.
    for _ in 0..MapNaviConfig::default().lost_ticks {
        run.step();
    }
    assert_eq!(run.navi.state(), State::NextLm);
    let next = run.expect(State::NextLm, None);
    assert!(next.pf().iter().all(|&p| p == 0.0));
}

#[test]
fn mapnavi_recovers_at_an_unintended_landmark() {
    let mut run = approaching_2();
    run.hear(7, 2, true);
    run.expect(State::Near, None);
    run.expect(State::Recovery, None);
    run.expect(State::Arrival, Some((ARRIVAL, 7)));
    assert_eq!(run.navi.last_landmark(), Some(LandmarkId(7)));
    // The supervisor re-plans from 7 back to 2.
    run.publish(|c| set_leg(c, &[7, 2, 3], 1, 0.0, ARRIVAL_STATE));
    run.face(0.05);
    run.expect(State::NextLm, Some((NEXT, 2)));
}

#[test]
fn mapnavi_without_a_path_has_no_plan_until_one_arrives() {
    let mut run = Run::new(DirectionGrid::paper());
    let frame = run.expect(State::NoPlan, None);
    assert!(frame.pf().iter().all(|&p| p == 0.0));
    run.publish(|c| c.desired_heading_rad = 1.0);
    run.expect(State::NoPlan, None);
    run.publish(|c| set_leg(c, &[4, 5], 1, 0.0, 0));
    run.expect(State::Arrival, Some((ARRIVAL, 4)));
}

#[test]
fn mapnavi_starting_at_the_goal_stops_raising_goal() {
    for (path, index) in [(&[6u8][..], 0u8), (&[6][..], 1), (&[5, 6][..], 2)] {
        let mut run = Run::on_path(path, index, 0.0);
        run.expect(State::Stop, Some((GOAL, 6)));
    }
}

#[test]
fn a_restarted_mapnavi_resumes_the_supervisors_leg_without_announcing() {
    for (mission, state) in [
        (CODES.next_lm, State::NextLm),
        (CODES.lost, State::NextLm),
        (CODES.found, State::Approach),
        (CODES.goal, State::Stop),
    ] {
        let mut run = Run::new(DirectionGrid::paper());
        run.publish(|c| set_leg(c, &[1, 2, 3], 2, 0.5, mission));
        run.expect(state, None);
        assert!(!run.navi.awaiting_control());
        assert_eq!(run.navi.last_landmark(), Some(LandmarkId(2)));
    }

    // A supervisor in Arrival, not started or in an unknown state hears ARRIVAL again.
    for mission in [ARRIVAL_STATE, 0, 200] {
        let mut run = Run::new(DirectionGrid::paper());
        run.publish(|c| set_leg(c, &[1, 2, 3], 2, 0.5, mission));
        run.expect(State::Arrival, Some((ARRIVAL, 2)));
    }

    // Resumed in Next LM it ignores the landmark it left and finds the next one.
    let mut run = Run::new(DirectionGrid::paper());
    run.publish(|c| set_leg(c, &[1, 2, 3], 2, 0.5, CODES.next_lm));
    run.hear(2, 0, false);
    run.expect(State::NextLm, None);
    run.hear(3, 0, false);
    run.expect(State::Approach, Some((FOUND, 3)));
}

#[test]
fn a_control_reset_starts_over_once() {
    let mut run = approaching_2();
    run.publish(|c| {
        set_leg(c, &[2, 3], 1, 0.0, 0);
        c.reset = 1;
    });
    run.expect(State::Arrival, Some((ARRIVAL, 2)));
    // The flag stays set in the frame but is honoured once: no second ARRIVAL.
    run.expect(State::Arrival, None);
}

#[test]
fn mapnavi_peaks_toward_the_landmark_sector_on_every_grid() {
    for n in [8, 16, 32, 64] {
        let grid = DirectionGrid::new(n).unwrap();
        for sector in 0..LandmarkReading::HORIZONTAL_SECTORS {
            let mut run = Run::new(grid);
            run.publish(|c| set_leg(c, &[1, 2], 1, 0.0, CODES.found));
            run.hear(2, sector, false);
            let frame = run.expect(State::Approach, None);
            let bearing = run.sensors.landmark.bearing_rad().unwrap();
            let best = argmax(frame.pf());
            assert_eq!(best, grid.nearest(bearing), "N = {n}, sector {sector}");
            assert_eq!(frame.pf().len(), n);
            assert!((frame.tf()[grid.front()] - 70.0).abs() < 1e-12);
        }
    }
}

#[test]
fn mapnavi_reproduces_table_2_and_3_rows_for_a_target_at_minus_pi_over_4() {
    // Table 2's f_MapNavi row is the heading fall-off around -π/4 (the scene's landmark).
    let grid = DirectionGrid::paper();
    let mut pf = [0.0; 8];
    heading_potential(
        grid,
        -std::f64::consts::FRAC_PI_4,
        &MapNaviConfig::default().pf_fall_off,
        &mut pf,
    );
    let want = [0.0, 0.2, 0.5, 1.0, 0.5, 0.2, 0.0, 0.0];
    for (i, (g, w)) in pf.iter().zip(want).enumerate() {
        assert!((g - w).abs() < 1e-9, "θ_{i}: {g} != {w}");
    }
    let mut tf = [0.0; 8];
    front_transform(grid, &MapNaviConfig::default().tf_cm, 1.0, &mut tf);
    assert_eq!(tf, [0.0, 0.0, 3.0, 53.0, 70.0, 53.0, 3.0, 0.0]);
}

#[test]
fn state_codes_round_trip() {
    for state in State::ALL {
        assert_eq!(State::from_code(state.code()), Some(state));
    }
    assert_eq!(State::from_code(10), None);
}

#[test]
fn config_parses_from_toml_and_refuses_unknown_fields() {
    let config: MapNaviConfig =
        toml::from_str("lost_ticks = 60\n[mission_states]\nfound = 7\n").unwrap();
    assert_eq!(config.lost_ticks, 60);
    assert_eq!(config.mission_states.found, 7);
    assert_eq!(config.mission_states.goal, 5);
    assert!(toml::from_str::<MapNaviConfig>("lost = 60").is_err());
    assert_eq!(MapNaviConfig::default().validate(), Ok(()));
    let bad = MapNaviConfig {
        facing_tolerance_rad: -0.1,
        ..MapNaviConfig::DEFAULT
    };
    assert!(bad.validate().is_err());
}

/// One tick of arbitrary input: landmark reading, compass, and maybe a new control frame.
#[derive(Clone, Debug)]
struct ArbitraryTick {
    id: u8,
    sector: u8,
    near: u8,
    compass: f64,
    control: Option<(Vec<u8>, u8, u8, u8, u8, f64)>,
}

fn arbitrary_tick() -> impl Strategy<Value = ArbitraryTick> {
    let id = prop_oneof![0u8..5, Just(LandmarkId::NONE.0)];
    let control = prop::option::of((
        prop::collection::vec(0u8..5, 0..5),
        0u8..6,
        0u8..7,
        0u8..2,
        0u8..2,
        proptest::num::f64::ANY,
    ));
    (id, 0u8..9, 0u8..3, proptest::num::f64::ANY, control).prop_map(
        |(id, sector, near, compass, control)| ArbitraryTick {
            id,
            sector,
            near,
            compass,
            control,
        },
    )
}

proptest! {
    #[test]
    fn mapnavi_output_is_bounded_and_events_wait_for_newer_control(
        n in prop::sample::select(vec![8usize, 16, 32, 64]),
        ticks in prop::collection::vec(arbitrary_tick(), 1..80),
    ) {
        let mut run = Run::new(DirectionGrid::new(n).unwrap());
        let mut last_event_epoch: Option<u64> = None;
        for tick in ticks {
            if let Some((path, index, mission, goal, reset, heading)) = tick.control {
                run.publish(|c| {
                    set_leg(c, &path, index, heading, mission);
                    c.next_is_goal = goal;
                    c.reset = reset;
                });
            }
            run.sensors.landmark = LandmarkReading {
                id: LandmarkId(tick.id),
                sector: tick.sector,
                near: tick.near,
                ..LandmarkReading::NOTHING
            };
            run.face(tick.compass);
            let frame = run.step();
            prop_assert_eq!(frame.pf().len(), n);
            for &p in frame.pf() {
                prop_assert!((-1.0..=1.0).contains(&p));
            }
            for &g in frame.tf() {
                prop_assert!(g.is_finite() && g >= 0.0);
            }
            prop_assert!(State::from_code(frame.state).is_some());
            if frame.event != 0 {
                prop_assert!(frame.event().is_some());
                let epoch = run.control.epoch;
                if let Some(previous) = last_event_epoch {
                    prop_assert!(epoch > previous, "two events at epoch {}", epoch);
                }
                last_event_epoch = Some(epoch);
            }
        }
    }
}
