//! An example fourth behaviour module: a **wall follower**. It keeps the robot a set distance
//! from the wall on one side (the right by default, as traffic keeps right), from the PSD ray
//! pointing at that wall: too far from it, it wants the directions turned toward it; too near,
//! the ones turned away; with no wall on that side within reach (a junction, a room), it says
//! nothing. It sees only its PSD ranges, like Avoid, never a position.
//!
//! This file is the whole module: its configuration (a scenario's `params = { ... }` of its
//! `[[mission.modules]]` entry, or its `[modules.wall-follow]` section), each number with its
//! bound, its [`Behaviour`], and its [`constructor`]. It depends on one pfnav crate, the module
//! SDK (`pfnav_sdk`). Registered beside
//! the built-in modules ([`registry`]), it runs in process (`pfnav run --in-process`) and as a
//! process of a process run (`pfnav node module --slot N`, the same loop as the built-in
//! modules'); `src/main.rs` is `pfnav` with it registered, and `wall-follow.toml` a scenario that
//! makes it active in Next LM and Lost.
//!
//! PF: a bump of height `gain` around the direction θ_w = atan(k·e / lookahead), clamped to
//! ±`max_turn_rad`, where e is how much farther the wall is than `distance_cm` (positive: turn
//! toward it); it falls off as cos² over 90° and is 0 beyond (never negative: this module only
//! asks, Avoid forbids). TF: the PSD range of each direction, a free distance (it never lets the
//! robot go faster than the walls allow, and the composer takes the least of every TF).

use pfnav_sdk::{
    Behaviour, Bound, ModuleContext, ModuleId, ModuleInput, ParamError, PotentialFrame, Registry,
    angle_difference, bounded,
};
use serde::Deserialize;
use std::f64::consts::FRAC_PI_2;

/// The name a scenario declares this module by.
pub const NAME: &str = "wall-follow";

/// Which wall to follow.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Side {
    /// The wall on the robot's left (θ = -90°).
    Left,
    /// The wall on the robot's right (θ = +90°).
    Right,
}

/// The wall follower's parameters: a scenario's `params = { ... }`, every key optional, unknown
/// ones refused.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WallFollowConfig {
    /// The wall to follow.
    pub side: Side,
    /// The range to hold to that wall, along the side ray, cm.
    pub distance_cm: f64,
    /// A wall farther than this is not followed (a junction, an open side), cm.
    pub reach_cm: f64,
    /// The distance ahead over which the robot should make up its error, cm.
    pub lookahead_cm: f64,
    /// The steepest turn toward or away from the wall, rad.
    pub max_turn_rad: f64,
    /// The height of the PF bump, in (0, 1].
    pub gain: f64,
}

impl Default for WallFollowConfig {
    fn default() -> Self {
        Self {
            side: Side::Right,
            distance_cm: 35.0,
            reach_cm: 65.0,
            lookahead_cm: 60.0,
            max_turn_rad: 0.5,
            gain: 0.4,
        }
    }
}

/// The range held to the wall, cm: at least 1, at most 5 m (beyond any PSD a robot of this kind
/// has, the module would never see its wall).
pub const DISTANCE_CM: Bound = Bound::new(1.0, 500.0, "cm");
/// How far a wall is followed, and the lookahead, cm: 1 cm to 10 m, the longest sensor reach.
pub const LENGTH_CM: Bound = Bound::new(1.0, 1000.0, "cm");
/// The steepest turn, rad: more than nothing, at most π/2 (a wall follower drives along the
/// wall, never away from it).
pub const MAX_TURN_RAD: Bound = Bound::new(0.01, FRAC_PI_2, "rad");
/// The PF bump's height: more than nothing, at most 1 (a PF is at most 1).
pub const GAIN: Bound = Bound::new(0.01, 1.0, "");

impl WallFollowConfig {
    /// Checks the numbers against their bounds ([`DISTANCE_CM`], [`LENGTH_CM`],
    /// [`MAX_TURN_RAD`], [`GAIN`]) and a reach beyond the distance.
    pub fn validate(&self) -> Result<(), ParamError> {
        bounded("distance_cm", self.distance_cm, DISTANCE_CM)?;
        bounded("reach_cm", self.reach_cm, LENGTH_CM)?;
        bounded("lookahead_cm", self.lookahead_cm, LENGTH_CM)?;
        bounded("max_turn_rad", self.max_turn_rad, MAX_TURN_RAD)?;
        bounded("gain", self.gain, GAIN)?;
        if self.reach_cm <= self.distance_cm {
            return Err(format!(
                "reach_cm ({}) must be more than distance_cm ({}): a wall held at the distance \
                 must be within reach",
                self.reach_cm, self.distance_cm
            )
            .into());
        }
        Ok(())
    }
}

/// What the wall follower is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    /// No wall on its side within reach: PF 0.
    NoWall,
    /// Following the wall.
    Following,
}

/// The wall follower.
#[derive(Clone, Debug)]
pub struct WallFollow {
    slot: ModuleId,
    config: WallFollowConfig,
    state: State,
}

impl WallFollow {
    /// A wall follower in `slot` (its frames carry it).
    pub fn new(slot: ModuleId, config: WallFollowConfig) -> Self {
        Self {
            slot,
            config,
            state: State::NoWall,
        }
    }

    /// What it is doing.
    pub fn state(&self) -> State {
        self.state
    }
}

impl Behaviour for WallFollow {
    fn id(&self) -> ModuleId {
        self.slot
    }

    fn step(&mut self, input: &ModuleInput<'_>) -> PotentialFrame {
        let sensors = input.sensors;
        let grid = sensors.grid();
        let mut frame = PotentialFrame::empty(self.slot, grid);
        frame.header.tick = sensors.header.tick;
        let c = &self.config;
        // TF: each direction's free range.
        for (tf, &range) in frame.tf_mut().iter_mut().zip(sensors.ranges()) {
            *tf = if range.is_finite() {
                range.max(0.0)
            } else {
                0.0
            };
        }
        let toward = match c.side {
            Side::Left => -FRAC_PI_2,
            Side::Right => FRAC_PI_2,
        };
        let wall = sensors.ranges()[grid.nearest(toward)];
        self.state = if wall.is_finite() && wall <= c.reach_cm {
            State::Following
        } else {
            State::NoWall
        };
        if self.state == State::Following {
            // Farther than the distance: turn toward the wall's side.
            let error = wall - c.distance_cm;
            let turn = (error / c.lookahead_cm)
                .atan()
                .clamp(-c.max_turn_rad, c.max_turn_rad);
            let wanted = turn * toward.signum();
            for (i, pf) in frame.pf_mut().iter_mut().enumerate() {
                let off = angle_difference(wanted, grid.angle(i)).abs();
                *pf = if off < FRAC_PI_2 {
                    c.gain * off.cos().powi(2)
                } else {
                    0.0
                };
            }
        }
        frame.state = self.state_code();
        frame
    }

    fn reset(&mut self) {
        self.state = State::NoWall;
    }

    fn state_code(&self) -> u8 {
        match self.state {
            State::NoWall => 0,
            State::Following => 1,
        }
    }

    fn state_name(&self) -> &'static str {
        match self.state {
            State::NoWall => "NoWall",
            State::Following => "Following",
        }
    }
}

/// Builds the wall follower a scenario declares, from its parameters.
pub fn constructor(ctx: &ModuleContext<'_>) -> Result<Box<dyn Behaviour>, ParamError> {
    let config: WallFollowConfig = ctx.params()?;
    config.validate()?;
    Ok(Box::new(WallFollow::new(ctx.decl.slot, config)))
}

/// The built-in modules and this one: what `pfnav-wall-follow` runs with.
pub fn registry() -> Registry {
    Registry::builtin().with(NAME, constructor)
}

#[cfg(test)]
mod tests {
    use super::*;
    use pfnav_sdk::{DirectionGrid, ModuleControlFrame, RegistryError, SensorFrame, scenario};
    use std::f64::consts::FRAC_PI_4;

    fn frame_with_right_wall(range_cm: f64) -> PotentialFrame {
        let grid = DirectionGrid::paper();
        let mut sensors = SensorFrame::empty(grid, 80.0);
        sensors.ranges_mut()[grid.nearest(FRAC_PI_2)] = range_cm;
        let control = ModuleControlFrame::default();
        let mut module = WallFollow::new(ModuleId(3), WallFollowConfig::default());
        module.step(&ModuleInput {
            sensors: &sensors,
            control: &control,
        })
    }

    /// How much more the PF wants the right diagonal (+45°) than the left one (-45°).
    fn rightward(frame: &PotentialFrame) -> f64 {
        let grid = DirectionGrid::paper();
        let pf = |angle: f64| frame.pf()[grid.nearest(angle)];
        pf(FRAC_PI_4) - pf(-FRAC_PI_4)
    }

    #[test]
    fn it_turns_toward_a_far_wall_away_from_a_near_one_and_ignores_none() {
        let far = frame_with_right_wall(60.0);
        assert_eq!(far.state, 1);
        assert!(rightward(&far) > 0.1, "{:?}", far.pf());
        let near = frame_with_right_wall(15.0);
        assert!(rightward(&near) < -0.1, "{:?}", near.pf());
        let at = frame_with_right_wall(35.0);
        assert!(rightward(&at).abs() < 1e-12, "{:?}", at.pf());
        assert!((at.pf()[DirectionGrid::paper().front()] - 0.4).abs() < 1e-12);
        let none = frame_with_right_wall(80.0);
        assert_eq!(none.state, 0);
        assert!(none.pf().iter().all(|&p| p == 0.0));
        // The PF never forbids, and is at most the gain; the TF is the free range.
        for frame in [&far, &near, &at] {
            assert!(frame.pf().iter().all(|&p| (0.0..=0.4).contains(&p)));
        }
        assert_eq!(far.tf()[DirectionGrid::paper().nearest(FRAC_PI_2)], 60.0);
    }

    /// The small built-in scenario with the wall follower in slot 3, its parameters `params`.
    fn with_params(params: &str) -> String {
        format!(
            "{}\n[[mission.modules]]\nname = \"avoid\"\n[[mission.modules]]\nname = \
             \"mapnavi\"\n[[mission.modules]]\nname = \"wall-follow\"\nslot = 3\nparams = {{ \
             {params} }}\n",
            scenario::find_builtin("small").unwrap().source
        )
    }

    fn refusal(params: &str) -> RegistryError {
        let scenario = scenario::parse(&with_params(params), "w.toml").unwrap();
        registry().build_all(&scenario).unwrap_err()
    }

    #[test]
    fn bad_params_are_refused_with_the_key() {
        let error = refusal("distance_cm = 90").to_string();
        assert!(
            error.ends_with(
                "module \"wall-follow\": reach_cm (65) must be more than distance_cm (90): a wall \
                 held at the distance must be within reach"
            ),
            "{error}"
        );
        let error = refusal("colour = 1").to_string();
        assert!(error.contains("params: unknown field `colour`"), "{error}");
    }

    #[test]
    fn a_param_out_of_its_bound_is_refused_naming_the_value_and_the_bound() {
        // Within what the scenario loader allows a `_cm` (1000 cm), beyond this module's bound.
        let error = refusal("distance_cm = 900, reach_cm = 950");
        let RegistryError::Refused {
            problem,
            at: Some(_),
            ..
        } = &error
        else {
            panic!("not a refusal at the module's line: {error:?}");
        };
        assert_eq!(
            **problem,
            ParamError::OutOfBounds {
                key: "distance_cm".into(),
                value: 900.0,
                bound: DISTANCE_CM
            }
        );
        let text = error.to_string();
        assert!(
            text.starts_with("w.toml: line ")
                && text.ends_with(
                    ", column 8: module \"wall-follow\": distance_cm is 900: it must be at most \
                     500 cm"
                ),
            "{text}"
        );
        let gain = refusal("gain = 0").to_string();
        assert!(
            gain.ends_with("module \"wall-follow\": gain is 0: it must be at least 0.01"),
            "{gain}"
        );
        // Within every bound: built.
        let fine = scenario::parse(&with_params("distance_cm = 40, gain = 0.3"), "w.toml").unwrap();
        assert_eq!(registry().build_all(&fine).unwrap().len(), 3);
    }
}
