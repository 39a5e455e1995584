//! Scenario files: a map drawing, the start, the landmark path (or a goal to plan to), the
//! obstacles, the map's error against the world, robot and noise parameters; plus the built-in
//! scenarios.
//!
//! A scenario is TOML, unknown keys refused; the bounds of every number (in brackets) and why
//! they are there are in [`crate::bounds`]:
//!
//! ```toml
//! name = "small"                      # default: the file's stem
//! description = "a short L route"
//! cell_cm = 50                        # a drawing cell, cm (default 50) [5-500]
//! corridor_width_cm = 100             # default 100 [10-1000, wider than the robot, <= 10 cells]
//! obstacle_cm = 20                    # side of an obstacle o, and of a listed one (default 20)
//!                                     #   [1-1000]
//! landmark_observable_cm = 150        # default 150 [10-1000]
//! landmark_near_cm = 20               # default 20 [1 up to, and less than, the observable radius]
//! path = ["1", "2", "3"]              # landmark names [2-32 of them], or instead:
//! # goal = "3"                        # plan the shortest path from the landmark nearest the start
//! map_rotation_deg = 0                # the robot's map is turned by this against the world
//!                                     #   [-45 to 45]
//! max_steps = 15000                   # steps before a run gives up (default 750 s of them:
//!                                     #   15000 of 50 ms) [1 to an hour of them]
//! drawing = '''
//! 1>-o--2
//!       |
//!       |
//!       3
//! '''                                 # or drawing_file = "small.map", relative to this file
//!
//! [[obstacles]]                       # one more obstacle [at most 200, drawn and listed]
//! line = 16                           # on the drawn cell at this line and column: here the
//! column = 6                          #   second - after the o
//! offset_cm = [0, 25]                 # moved from the cell's centre, x east, y north (default 0)
//!                                     #   [-1000 to 1000 each]
//! size_cm = [30, 20]                  # [width east-west, height], or a side (default obstacle_cm)
//!
//! [[obstacles]]
//! at = "2"                            # or at a landmark's position
//! offset_cm = [30, -30]               # (not on the landmark itself)
//!
//! [timing]
//! tick_ms = 50                        # one tick, ms: the plant's step and every loop's period
//!                                     #   (default 50, the paper's) [1-50]; what counts ticks
//!                                     #   (max_steps, a module's _ticks) counts ticks of it
//! [start]
//! heading_deg = 90                    # compass; default: the arrow, else the first arc's bearing
//!                                     #   [-360 to 360]
//! [robot]                             # driver_sim::RobotConfig, every key optional; bounded in
//!                                     #   crate::bounds (radius 2-100 cm, speed 1-200 cm/s, ...)
//! [noise]                             # driver_sim::NoiseConfig, every key optional; bounded in
//!                                     #   crate::bounds (psd_sd_cm 0-50, compass_sd_deg 0-45, ...)
//! [modules.avoid]                     # the parameters (crate::params): modules::AvoidConfig,
//! reaction_cm = 50                    #   every key optional [bounded by its unit: _cm 0-1000,
//!                                     #   _rad 0-π, _ticks 0-72000, fractions 0-1, ...]
//! [modules.compass]                   # modules::CompassConfig
//! [modules.mapnavi]                   # modules::MapNaviConfig; and [modules.NAME] for a
//!                                     #   module of the user's own ([[mission.modules]]):
//!                                     #   handed to it as it is, bounded by the units above
//! [composer]                          # composer::ComposerParams: lambda [0-100], k_v, k_omega
//!                                     #   [0-20 1/s], max_speed_cm_s, max_turn_rad_s [at most
//!                                     #   the robot's, their default], mean "linear"|"circular"
//! ```
//!
//! The path's first landmark is where the mission starts: it must be an end of the corridor the
//! start lies on, within the landmark's observable radius. A scenario file and a drawing file are
//! at most 1 MiB each, refused by their size before they are read.
//!
//! # One validator
//!
//! Loading a scenario makes every check a run would make, so that nothing `pfnav run` (or the
//! driver process) refuses passes `pfnav map check`: the bounds of [`crate::bounds`] (which lie
//! inside what the simulator accepts), the mission's path check ([`GraphMap::check_path`], which
//! `Mission::new` calls too), and last the simulator's own checks, by building the plant
//! ([`Scenario::plant`]; a refusal there means a check of the loader's is missing). Every
//! command that reads a scenario goes through [`load`] (or [`parse`] for text).
//!
//! Errors name the file, and the line and column: of the value for a bounded or impossible
//! value the file writes (`scenario.toml: line 12, column 13: noise.psd_sd_cm is 1e300: it must
//! be at most 50 cm`), of the syntax error, of the drawing error (a drawing's lines are counted
//! in the scenario file when it is inline), of a landmark name in `path` or `goal`, of the
//! obstacle; a value that is a default, or a rule between values, names its key.
//!
//! # Landmarks
//!
//! A landmark is named by one character, a digit `0`-`9` or a capital `A`-`Z` except `S` (the
//! start): 35 landmarks at most on a map. In a drawing `a`-`f` are read as `A`-`F`, as older
//! drawings wrote them; in `path`, `goal` and `at` any lowercase letter is read as its capital.
//! A name prints the same everywhere: `map check`, run summaries, events, pictures (`0`-`F` are
//! the hex digits they always were, and `G` is ID 16). A path, given or planned, carries at most
//! 32 landmarks (`frames::MAX_PATH`, the path of a `ModuleControlFrame`); landmarks may repeat.
//!
//! # Obstacles
//!
//! An `o` in the drawing is a square of `obstacle_cm` centred on its cell, which must be a
//! straight corridor cell. Each `[[obstacles]]` entry adds a rectangle anywhere in free space:
//!
//! - where: `line` and `column` of a drawn cell, 1-based and counted as error messages count
//!   them (lines of the scenario file for an inline drawing, of the drawing file for a
//!   `drawing_file`); or `at`, a landmark's name, for its position;
//! - `offset_cm = [x, y]`: moved from there by this, x east, y north (default `[0, 0]`);
//! - `size_cm`: a square's side, or `[width, height]` (east-west, north-south; default
//!   `obstacle_cm`).
//!
//! The inline form works too: `obstacles = [{ at = "5", offset_cm = [30, -20], size_cm = 20 }]`.
//! Every obstacle, drawn or listed, must lie inside the corridors and junctions, overlap no
//! other obstacle, cover no landmark, stand clear of the robot at its start, and leave a way
//! past it at least 1.5 robot diameters wide (36 cm for the default 12 cm robot); the gaps are
//! defined in [`crate::obstacle`]. A refused obstacle is named by its line and column when
//! drawn, by its line and entry when listed:
//!
//! ```text
//! scenario.toml: line 14, column 9: the obstacle leaves gaps of 30 cm (north) and 30 cm (south) beside it in the corridor 8-9; the robot (24 cm across) needs at least 36 cm (1.5 diameters)
//! scenario.toml: line 31: [[obstacles]] entry 2: the obstacle covers landmark 5
//! ```

// The built-in scenarios; the file's shape and every check of `from_toml_str`; the errors; where
// a key or a byte stands in the TOML text, and the refusals made on the text itself.
mod builtin;
mod check;
mod error;
mod text;

pub use builtin::{BuiltinScenario, builtin, find_builtin};
pub use error::ScenarioError;

use builtin::BUILTIN;
use check::from_toml_str;
use text::line_and_column;

use crate::bounds::{self, MAX_FILE_BYTES};
use crate::drawing::{DrawingOptions, MapLayout, parse_drawing};
use crate::graph::GraphMap;
use crate::obstacle;
use crate::params::{ModuleSets, Parameters};
use driver_sim::{NoiseConfig, Pose, RobotConfig};
use frames::LandmarkId;
use std::io::Read;
use std::path::Path;

/// A scenario, checked and resolved: everything a run needs.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Its name.
    pub name: String,
    /// What it is for.
    pub description: String,
    /// Where it came from: a file path or "built-in scenario NAME".
    pub origin: String,
    /// The world, the true graph map and the corridor rectangles.
    pub layout: MapLayout,
    /// Where the robot starts, before start noise.
    pub start: Pose,
    /// The landmarks to visit, first to last; the first is where the mission starts.
    pub path: Vec<LandmarkId>,
    /// The robot's map: `layout.graph` turned by `map_rotation_rad`.
    pub robot_map: GraphMap,
    /// How far the robot's map directions are turned from the true ones, radians,
    /// clockwise-positive.
    pub map_rotation_rad: f64,
    /// The robot.
    pub robot: RobotConfig,
    /// The noise.
    pub noise: NoiseConfig,
    /// The modules' and the composer's parameters (`[modules.*]`, `[composer]`), checked.
    pub params: Parameters,
    /// Steps (ticks) before a run gives up.
    pub max_steps: u64,
    /// How long a tick lasts (`[timing] tick_ms`, 50 ms by default): the plant's step, the
    /// real-time loops' period, the stamps of frames and records.
    pub tick_period: frames::TickPeriod,
    /// The modules of a run and each mission state's active set (`[mission]`; the paper's sets
    /// by default), checked.
    pub module_sets: ModuleSets,
}

impl Scenario {
    /// The simulated robot of this scenario for `seed`: the one constructor the in-process engine
    /// and the driver process share, so both simulate the same robot (the determinism contract).
    pub fn plant(&self, seed: u64) -> Result<driver_sim::Plant, driver_sim::PlantError> {
        driver_sim::Plant::new(
            self.layout.world.clone(),
            self.robot,
            self.noise,
            self.start,
            seed,
        )
        .map(|plant| plant.with_tick_period(self.tick_period))
    }
}

/// Loads a built-in scenario by name, or a scenario file by path.
pub fn load(spec: &str) -> Result<Scenario, ScenarioError> {
    if let Some(scenario) = find_builtin(spec) {
        return from_toml_str(
            scenario.source,
            &format!("built-in scenario {}", scenario.name),
            None,
        );
    }
    let path = Path::new(spec);
    let text = read(path).map_err(|error| match error {
        ScenarioError::Read { error, .. } if error.kind() == std::io::ErrorKind::NotFound => {
            ScenarioError::NotFound {
                spec: spec.to_owned(),
                builtins: BUILTIN
                    .iter()
                    .map(|scenario| scenario.name)
                    .collect::<Vec<_>>()
                    .join(", "),
            }
        }
        other => other,
    })?;
    let mut scenario = from_toml_str(&text, spec, path.parent())?;
    if scenario.name.is_empty() {
        scenario.name = path
            .file_stem()
            .map(|stem| stem.to_string_lossy().into_owned())
            .unwrap_or_default();
    }
    Ok(scenario)
}

/// Parses and checks a scenario given as TOML text, every check [`load`] makes; `origin` names
/// it in errors. Its drawing must be inline (a `drawing_file` is relative to a file).
pub fn parse(source: &str, origin: &str) -> Result<Scenario, ScenarioError> {
    from_toml_str(source, origin, None)
}

/// Loads a plain drawing file (no scenario) with `options` (checked against their bounds), its
/// obstacles checked for the default robot ([`RobotConfig::default`]); errors name the file.
pub fn load_drawing(path: &Path, options: &DrawingOptions) -> Result<MapLayout, ScenarioError> {
    let origin = path.display().to_string();
    bounds::check_options(options).map_err(|(key, message)| ScenarioError::Invalid {
        origin: origin.clone(),
        at: None,
        key: key.to_owned(),
        message,
    })?;
    let layout = read_drawing(path, options)?;
    obstacle::check(&layout, RobotConfig::default().radius_cm)
        .map_err(|error| ScenarioError::Obstacle { origin, error })?;
    Ok(layout)
}

/// Reads and parses a drawing file, obstacles not yet checked.
fn read_drawing(path: &Path, options: &DrawingOptions) -> Result<MapLayout, ScenarioError> {
    let text = read(path)?;
    parse_drawing(&text, options).map_err(|error| ScenarioError::Drawing {
        origin: path.display().to_string(),
        error,
    })
}

/// Reads a scenario or drawing file as text. A file larger than [`MAX_FILE_BYTES`] is refused
/// before it is read (and while it is read, for one whose size is not known ahead: a pipe, a
/// device), one that is not UTF-8 with the line and column of its first bad byte; a leading
/// byte order mark is dropped.
fn read(path: &Path) -> Result<String, ScenarioError> {
    let name = || path.display().to_string();
    let failed = |error: std::io::Error| ScenarioError::Read {
        path: name(),
        error,
    };
    let file = std::fs::File::open(path).map_err(failed)?;
    let size = file.metadata().map_err(failed)?.len();
    if size > MAX_FILE_BYTES {
        return Err(ScenarioError::TooLarge {
            path: name(),
            bytes: Some(size),
        });
    }
    let mut bytes = Vec::with_capacity(size as usize);
    file.take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(failed)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(ScenarioError::TooLarge {
            path: name(),
            bytes: None,
        });
    }
    let text = String::from_utf8(bytes).map_err(|error| {
        let valid = error.utf8_error().valid_up_to();
        let bytes = error.as_bytes();
        let before = std::str::from_utf8(&bytes[..valid]).unwrap_or_default();
        let (line, column) = line_and_column(before, before.len());
        ScenarioError::NotUtf8 {
            path: name(),
            line,
            column,
            byte: bytes[valid],
        }
    })?;
    Ok(match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_owned(),
        None => text,
    })
}

#[cfg(test)]
mod tests {
    use super::check::default_max_steps;
    use super::text::MEAN_NAMES;
    use super::*;
    use crate::drawing::ObstaclePlace;
    use frames::TickPeriod;
    use std::f64::consts::PI;

    fn id(c: char) -> LandmarkId {
        LandmarkId::from_name(c).unwrap()
    }

    fn ids(text: &str) -> Vec<LandmarkId> {
        text.chars().map(id).collect()
    }

    const SMALL_BODY: &str = "\
path = [\"1\", \"2\", \"3\"]
drawing = '''
1S---2
     |
     |
     3
'''
";

    fn parse(source: &str) -> Result<Scenario, ScenarioError> {
        from_toml_str(source, "test.toml", None)
    }

    #[test]
    fn every_builtin_scenario_loads_and_says_what_it_is() {
        for builtin in builtin() {
            let scenario = load(builtin.name).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(scenario.name, builtin.name);
            assert_eq!(
                scenario.description, builtin.description,
                "{}",
                builtin.name
            );
            assert!(scenario.layout.graph.is_path(&scenario.path));
            assert!(scenario.path.len() >= 2, "{}", builtin.name);
        }
        assert_eq!(builtin()[0].name, "corridor");
    }

    #[test]
    fn the_default_scenario_is_a_long_route_with_turns_junctions_and_obstacles() {
        let scenario = load("corridor").unwrap();
        let graph = &scenario.layout.graph;
        assert!(graph.nodes().len() >= 8);
        let length = graph.path_length(&scenario.path).unwrap();
        assert!((2000.0..=3000.0).contains(&length), "{length}");
        let degrees: Vec<usize> = graph
            .nodes()
            .iter()
            .map(|node| graph.neighbours(node.id).len())
            .collect();
        assert!(degrees.contains(&4), "a crossroads");
        assert!(degrees.contains(&3), "a T-intersection");
        assert!(degrees.contains(&1), "a dead end");
        let turns = scenario
            .path
            .windows(3)
            .filter(|w| graph.heading(w[0], w[1]) != graph.heading(w[1], w[2]))
            .count();
        assert!(turns >= 4, "{turns}");
        // Obstacles stand on the route, within 1.5 m of a junction of degree 3 or more.
        let on_route_before_junction = scenario
            .layout
            .obstacles
            .iter()
            .filter(|obstacle| {
                scenario.path.windows(2).any(|w| {
                    let corridor = scenario
                        .layout
                        .corridors
                        .iter()
                        .find(|c| (c.from, c.to) == (w[0].min(w[1]), w[0].max(w[1])))
                        .unwrap();
                    let to = graph.node(w[1]).unwrap();
                    corridor.contains(obstacle.centre)
                        && graph.neighbours(w[1]).len() >= 3
                        && (to.position - obstacle.centre).norm() <= 150.0
                })
            })
            .count();
        assert!(on_route_before_junction >= 2, "{on_route_before_junction}");
        // At 20 cm/s the route takes well over 1,000 steps of 50 ms.
        assert!(length / 20.0 / 0.05 > 1500.0);
        assert_eq!(scenario.start.heading_rad, PI / 2.0);
        assert_eq!(scenario.max_steps, default_max_steps(TickPeriod::DEFAULT));
        assert_eq!(scenario.max_steps, 15_000);
        assert_eq!(scenario.tick_period, TickPeriod::DEFAULT);
    }

    #[test]
    fn the_rotated_map_scenario_turns_the_robots_map_by_ten_degrees() {
        let scenario = load("rotated-map").unwrap();
        let arc = scenario.layout.graph.arcs()[0];
        let turned = scenario.robot_map.heading(arc.from, arc.to).unwrap();
        assert!(
            (frames::angle_difference(arc.heading_rad, turned) - 10f64.to_radians()).abs() < 1e-9
        );
    }

    #[test]
    fn a_goal_is_planned_from_the_landmark_nearest_the_start() {
        let scenario = load("loop").unwrap();
        assert_eq!(scenario.path, ids("1456"));
        // No heading given and `S` has none: the robot faces along the first arc (south).
        assert_eq!(scenario.start.heading_rad, -PI);
    }

    #[test]
    fn a_minimal_scenario_takes_every_default() {
        let scenario = parse(SMALL_BODY).unwrap();
        assert_eq!(scenario.path, ids("123"));
        assert_eq!(scenario.layout.options, DrawingOptions::default());
        assert_eq!(scenario.robot, RobotConfig::default());
        assert_eq!(scenario.noise, NoiseConfig::default());
        assert_eq!(scenario.map_rotation_rad, 0.0);
        assert_eq!(scenario.robot_map, scenario.layout.graph);
        assert_eq!(scenario.start.heading_rad, PI / 2.0);
        assert_eq!(scenario.name, "");
    }

    #[test]
    fn robot_noise_and_start_sections_are_read() {
        let source = format!(
            "{SMALL_BODY}map_rotation_deg = -5\nmax_steps = 100\n[start]\nheading_deg = 45\n\
             [robot]\nmax_speed_cm_s = 20\n[noise]\npsd_sd_cm = 0\n"
        );
        let scenario = parse(&source).unwrap();
        assert_eq!(scenario.robot.max_speed_cm_s, 20.0);
        assert_eq!(scenario.noise.psd_sd_cm, 0.0);
        assert_eq!(scenario.max_steps, 100);
        assert!((scenario.start.heading_rad - PI / 4.0).abs() < 1e-12);
        assert!((scenario.map_rotation_rad + 5f64.to_radians()).abs() < 1e-12);
    }

    #[test]
    fn the_tick_period_is_read_and_the_default_step_limit_is_the_same_robot_time() {
        let scenario = parse(&format!("{SMALL_BODY}[timing]\ntick_ms = 10\n")).unwrap();
        assert_eq!(scenario.tick_period, TickPeriod::from_ms(10).unwrap());
        assert_eq!(scenario.max_steps, 75_000);
        let plant = scenario.plant(1).unwrap();
        assert_eq!(plant.tick_period(), scenario.tick_period);
        // An hour of 1 ms steps is accepted; an hour of 50 ms steps is the default's limit.
        let fast = format!("{SMALL_BODY}max_steps = 3600000\n[timing]\ntick_ms = 1\n");
        assert_eq!(parse(&fast).unwrap().max_steps, 3_600_000);
        assert!(parse(&format!("{SMALL_BODY}max_steps = 3600000\n")).is_err());
    }

    #[test]
    fn parameter_sections_are_read_and_default_to_the_compiled_in_values() {
        assert_eq!(parse(SMALL_BODY).unwrap().params, Parameters::default());
        let source = format!(
            "{SMALL_BODY}[modules.avoid]\nreaction_cm = 50\nstop_margin_cm = 4\n\
             [modules.compass]\ntf_cm = [90, 60, 4, 0, 0]\n[modules.mapnavi]\nlost_ticks = 60\n\
             [composer]\nk_v = 0.6\nmax_speed_cm_s = 25\nmean = \"circular\"\n"
        );
        let params = parse(&source).unwrap().params;
        assert_eq!(params.modules.avoid.reaction_cm, 50.0);
        assert_eq!(params.modules.avoid.stop_margin_cm, 4.0);
        assert_eq!(
            params.modules.avoid.open_cm,
            modules::AvoidConfig::DEFAULT.open_cm
        );
        assert_eq!(params.modules.compass.tf_cm.0, [90.0, 60.0, 4.0, 0.0, 0.0]);
        assert_eq!(params.modules.mapnavi.lost_ticks, 60);
        assert_eq!(params.composer.k_v, 0.6);
        assert_eq!(params.composer.max_speed_cm_s, Some(25.0));
        assert_eq!(params.composer.max_turn_rad_s, None);
        assert_eq!(params.composer.mean, composer::AngleMean::Circular);
        // Dotted keys at the top level are the same sections.
        let dotted = format!("modules.avoid.reaction_cm = 50\n{SMALL_BODY}");
        assert_eq!(
            parse(&dotted).unwrap().params.modules.avoid.reaction_cm,
            50.0
        );
    }

    /// Each kind of bad parameter and the located message it must give: out of range, unknown
    /// key (naming the known ones), wrong type, a rule between fields, a rule with the robot.
    #[test]
    fn bad_parameters_are_refused_with_the_file_line_key_and_allowed_range() {
        let with = |extra: &str| format!("{SMALL_BODY}{extra}\n");
        // SMALL_BODY has 7 lines; the extra text starts on line 8.
        let cases: Vec<(String, &str)> = vec![
            (
                with("[modules.avoid]\nreaction_cm = 5000"),
                "test.toml: line 9, column 15: modules.avoid.reaction_cm is 5000: it must be at \
                 most 1000 cm",
            ),
            (
                with("[modules.avoid]\nattract_within_rad = -0.5"),
                "test.toml: line 9, column 22: modules.avoid.attract_within_rad is -0.5: it must \
                 be at least 0 rad",
            ),
            (
                with("[modules.avoid]\nshadow_fraction = nan"),
                "test.toml: line 9, column 19: modules.avoid.shadow_fraction is NaN: it must be a \
                 number from 0 to 1",
            ),
            (
                with("[modules.compass]\ntf_cm = [100, 75, 5000, 0, 0]"),
                "test.toml: line 9, column 9: modules.compass.tf_cm holds 5000: each value must \
                 be at most 1000 cm",
            ),
            (
                with("[modules.mapnavi]\nlost_ticks = 100000"),
                "test.toml: line 9, column 14: modules.mapnavi.lost_ticks is 100000: it must be \
                 at most 72000 ticks",
            ),
            (
                with("[composer]\nk_v = 50"),
                "test.toml: line 9, column 7: composer.k_v is 50: it must be at most 20 1/s",
            ),
            (
                with("[modules.avoid]\nreaktion_cm = 50"),
                "test.toml: line 9, column 1: modules.avoid: unknown field `reaktion_cm`, expected \
                 one of",
            ),
            (
                with("[modules.avoidance]\nreaction_cm = 50"),
                "test.toml: line 8, column 10: modules.avoidance: no module \"avoidance\" is \
                 declared: [modules.NAME] sets the parameters of avoid, compass, mapnavi (declare \
                 others in [[mission.modules]])",
            ),
            (
                with("[composer]\nmethod = \"sa\""),
                "test.toml: line 9, column 1: composer: unknown field `method`, expected one of \
                 `lambda`, `k_v`, `k_omega`, `max_speed_cm_s`, `max_turn_rad_s`, `mean`",
            ),
            (
                with("[modules.avoid]\nreaction_cm = \"far\""),
                "test.toml: line 9, column 15: modules.avoid.reaction_cm: invalid type: string \
                 \"far\", expected f64",
            ),
            (
                with("[modules.avoid]\nmemory_ticks = 1.5"),
                "test.toml: line 9, column 16: modules.avoid.memory_ticks: invalid type: floating \
                 point `1.5`, expected u64",
            ),
            (
                with("[composer]\nmean = \"median\""),
                "test.toml: line 9, column 8: composer.mean: unknown variant `median`, expected \
                 `linear` or `circular`",
            ),
            (
                with("[modules.avoid]\nrotate_enter_front_cm = 4"),
                "test.toml: line 9, column 25: modules.avoid: stop_margin_cm (5) must be less \
                 than rotate_enter_front_cm (4): the robot only approaches the stop margin, so \
                 Rotate must begin before it",
            ),
            (
                with("[modules.avoid]\nstop_margin_cm = 8"),
                "test.toml: line 9, column 18: modules.avoid: stop_margin_cm (8) must be less \
                 than rotate_enter_front_cm (7): the robot only approaches the stop margin, so \
                 Rotate must begin before it",
            ),
            (
                with("[modules.mapnavi.mission_states]\nfound = 7"),
                "test.toml: line 8, column 1: modules.mapnavi.mission_states: the supervisor's \
                 mission state codes are the mission's own, not a parameter: leave them out",
            ),
            (
                with("[composer]\nmax_speed_cm_s = 40"),
                "test.toml: line 9, column 18: composer.max_speed_cm_s is 40: it must be at most \
                 the robot's robot.max_speed_cm_s (30 cm/s), which the simulator holds the robot \
                 to anyway",
            ),
        ];
        for (source, expected) in cases {
            let got = refusal(&source);
            assert!(
                got.starts_with(expected),
                "{source}\ngot:  {got}\nwant: {expected}"
            );
        }
        // The rule holds whichever side moves: a wider margin with a later Rotate is fine.
        assert_eq!(
            refusal(&with(
                "[modules.avoid]\nstop_margin_cm = 8\nrotate_enter_front_cm = 9"
            )),
            "accepted"
        );
    }

    /// The message for `source`, or `accepted`.
    fn refusal(source: &str) -> String {
        match parse(source) {
            Ok(_) => "accepted".to_owned(),
            Err(error) => error.to_string(),
        }
    }

    /// Each broken scenario and the message it must give.
    #[test]
    fn bad_scenarios_name_the_file_the_key_or_the_line() {
        let with = |extra: &str| format!("{extra}\n{SMALL_BODY}");
        let cases: Vec<(String, &str)> = vec![
            (
                with("colour = 3"),
                "test.toml: line 1, column 1: unknown field `colour`, expected one of `name`, \
                 `description`, `drawing`, `drawing_file`, `cell_cm`, `corridor_width_cm`, \
                 `obstacle_cm`, `landmark_observable_cm`, `landmark_near_cm`, `obstacles`, \
                 `start`, `path`, `goal`, `map_rotation_deg`, `max_steps`, `timing`, `robot`, \
                 `noise`, `modules`, `composer`, `mission`",
            ),
            (
                with("corridor_width_cm = -90"),
                "test.toml: line 1, column 21: corridor_width_cm is -90: it must be at least 10 cm",
            ),
            (
                with("corridor_width_cm = 20"),
                "test.toml: line 1, column 21: corridor_width_cm is 20: a corridor must be wider \
                 than the robot (24 cm across, robot.radius_cm 12 cm)",
            ),
            (
                "path = [\"1\", \"2\"]\nobstacle_cm = 60\ndrawing = '''\n1S-o-2\n'''\n".to_owned(),
                "test.toml: line 4, column 4: the obstacle leaves gaps of 20 cm (north) and 20 cm \
                 (south) beside it in the corridor 1-2; the robot (24 cm across) needs at least \
                 36 cm (1.5 diameters)",
            ),
            (
                "path = [\"1\", \"2\"]\ncorridor_width_cm = 150\ndrawing = '''\n1S--2\n\n\n3---4\n'''\n"
                    .to_owned(),
                "test.toml: line 7, column 1: corridor too close to the one at line 4, column 1: \
                 at corridor_width_cm 150 their centre lines must be more than 150 cm apart \
                 (leave more blank cells between them)",
            ),
            (
                with("landmark_near_cm = 200"),
                "test.toml: line 1, column 20: landmark_near_cm is 200: the near zone must be \
                 smaller than the observable radius landmark_observable_cm (150 cm)",
            ),
            (
                with("max_steps = 0"),
                "test.toml: line 1, column 13: max_steps is 0: it must be 1 to 72000 (an hour of \
                 50 ms steps)",
            ),
            (
                with("timing = { tick_ms = 0 }"),
                "test.toml: line 1, column 22: timing.tick_ms is 0: it must be 1 to 50 ms",
            ),
            (
                with("timing = { tick_ms = 2 }\nmax_steps = 1800001"),
                "test.toml: line 2, column 13: max_steps is 1800001: it must be 1 to 1800000 (an \
                 hour of 2 ms steps)",
            ),
            (
                "path = [\"1\", \"7\"]\ndrawing = '''\n1S---2\n'''\n".to_owned(),
                "test.toml: line 1, column 14: path: landmark 7 is not on the map",
            ),
            (
                "path = [\"1\", \"10\"]\ndrawing = '''\n1S---2\n'''\n".to_owned(),
                "test.toml: line 1, column 14: path: '10' is not a landmark name (one character: \
                 0-9, or A-Z except S)",
            ),
            (
                "path = [\"1\", \"2\\u00a0x\"]\ndrawing = '''\n1S---2\n'''\n".to_owned(),
                "test.toml: line 1, column 14: path: '2<U+00A0>x' is not a landmark name (one \
                 character: 0-9, or A-Z except S)",
            ),
            (
                SMALL_BODY.replace("\"2\", \"3\"", "\"3\""),
                "test.toml: line 1, column 14: path: landmarks 1 and 3 are not joined by a \
                 corridor",
            ),
            (
                SMALL_BODY.replace("\"1\", \"2\", \"3\"", "\"3\", \"2\""),
                "test.toml: line 1, column 8: path: the path starts at landmark 3, but the start \
                 at line 3, column 2 of the drawing is on the corridor between 1 and 2: begin the \
                 path at one of them",
            ),
            (
                "path = [\"1\", \"2\"]\ndrawing = '''\n1----S----2\n'''\n".to_owned(),
                "test.toml: line 1, column 8: path: the start is 250 cm from landmark 1, where the \
                 path begins, beyond landmark_observable_cm (150 cm): draw the start nearer to it",
            ),
            (
                "path = [\"1\"]\ndrawing = '''\n1S---2\n'''\n".to_owned(),
                "test.toml: line 1, column 8: path: has 1 landmark; a run needs at least 2 (where \
                 the mission starts and where it goes)",
            ),
            (
                "path = []\ndrawing = '''\n1S---2\n'''\n".to_owned(),
                "test.toml: line 1, column 8: path: has 0 landmarks; a run needs at least 2 \
                 (where the mission starts and where it goes)",
            ),
            (
                "goal = \"1\"\ndrawing = '''\n1S---2\n'''\n".to_owned(),
                "test.toml: line 1, column 8: goal: landmark 1 is the landmark nearest the start, \
                 where the mission begins: name another, or give the path",
            ),
            (
                "goal = \"3\"\ndrawing = '''\n1S---2\n\n\n3---4\n'''\n".to_owned(),
                "test.toml: line 1, column 8: goal: landmark 3 cannot be reached from landmark 1, \
                 the landmark nearest the start",
            ),
            (
                format!("goal = \"3\"\n{SMALL_BODY}"),
                "test.toml: line 2, column 8: path: give path or goal, not both",
            ),
            (
                "drawing = '''\n1S---2\n'''\n".to_owned(),
                "test.toml: path: missing: give path = [\"1\", \"2\", ...] or goal = \"7\"",
            ),
            (
                "path = [\"1\"]\n".to_owned(),
                "test.toml: drawing: missing: give the map as drawing = '''...''' or \
                 drawing_file = \"...\"",
            ),
            (
                format!("drawing_file = \"x.map\"\n{SMALL_BODY}"),
                "test.toml: line 3, column 11: drawing: give drawing or drawing_file, not both",
            ),
            (
                "path = [\"1\"]\ndrawing_file = \"x.map\"\n".to_owned(),
                "test.toml: line 2, column 16: drawing_file: only a scenario read from a file can \
                 name a drawing file; inline the drawing with drawing = '''...'''",
            ),
            (
                "path = [\"1\", \"2\"]\n\ndrawing = '''\n1S-+\n   |\n   2\n'''\n".to_owned(),
                "test.toml: line 4, column 4: corner carries no landmark (write a landmark ID there)",
            ),
            (
                "max_steps = -3\n".to_owned(),
                "test.toml: line 1, column 13: max_steps: invalid value: integer `-3`, expected u64",
            ),
            // A control character in the file: TOML's own message ("invalid multi-line literal
            // string") named neither the character nor the key.
            (
                SMALL_BODY.replace("1S---2\n     |", "1S---2\n     |\u{1}"),
                "test.toml: line 4, column 7: drawing holds U+0001, a control character: TOML \
                 allows none in a file but tab, not even in a string or a comment (delete it)",
            ),
            (
                with("name = \"a\u{1b}[31mred\""),
                "test.toml: line 1, column 10: name holds U+001B (escape), a control character: \
                 TOML allows none in a file but tab, not even in a string or a comment (delete \
                 it)",
            ),
            (
                with("name = \"a\u{0}b\""),
                "test.toml: line 1, column 10: name holds U+0000 (null), a control character: \
                 TOML allows none in a file but tab, not even in a string or a comment (delete \
                 it)",
            ),
            (
                with("# a comment \u{7}\nname = \"x\""),
                "test.toml: line 1, column 13: U+0007 (bell) is a control character: TOML allows \
                 none in a file but tab, not even in a string or a comment (delete it)",
            ),
            // ... and one a TOML string writes as an escape: the name is printed as it is.
            (
                with("name = \"a\\u001b[31mred\""),
                "test.toml: line 1, column 8: name holds U+001B (escape), a control character: \
                 it is printed as it is, so it must print as itself",
            ),
            (
                with("name = \"a\\u0000b\""),
                "test.toml: line 1, column 8: name holds U+0000 (null), a control character: it \
                 is printed as it is, so it must print as itself",
            ),
            (
                with("description = \"two\\nlines\\u0085\""),
                "test.toml: line 1, column 15: description holds U+0085 (next line), a control \
                 character: it is printed as it is, so it must print as itself",
            ),
            // A section of another type than a table: the message named neither the key nor
            // the type it must have ("invalid type: map, expected f64", "expected struct
            // ModuleParams").
            (
                format!("{SMALL_BODY}[[robot]]\nradius_cm = 10\n"),
                "test.toml: line 8, column 1: robot is an array of tables: it must be one table, \
                 written [robot] with its keys on the lines below it",
            ),
            (
                with("modules = 5"),
                "test.toml: line 1, column 11: modules is an integer: it must be one table, \
                 written [modules] with its keys on the lines below it",
            ),
            (
                with("noise = [1, 2]"),
                "test.toml: line 1, column 9: noise is an array: it must be one table, written \
                 [noise] with its keys on the lines below it",
            ),
            // An enumeration given another type: "wanted string or table" alone.
            (
                format!("{SMALL_BODY}[composer]\nmean = 7\n"),
                "test.toml: line 9, column 8: composer.mean is an integer: expected \"linear\" \
                 or \"circular\"",
            ),
            (
                with("robot = { radius_cm = true }"),
                "test.toml: line 1, column 23: robot.radius_cm: invalid type: boolean `true`, \
                 expected f64",
            ),
        ];
        for (source, expected) in cases {
            assert_eq!(refusal(&source), expected, "source:\n{source}");
        }
        // The names the mean's message lists are the ones it takes.
        for name in ["linear", "circular"] {
            assert!(MEAN_NAMES.contains(&format!("\"{name}\"")));
            let source = format!("{SMALL_BODY}[composer]\nmean = \"{name}\"\n");
            assert_eq!(refusal(&source), "accepted", "{name}");
        }
        assert!(
            refusal(&format!("{SMALL_BODY}[composer]\nmean = \"x\"\n"))
                .ends_with("expected `linear` or `circular`")
        );
        // A drawing file that cannot be read: at the scenario's drawing_file.
        let missing = from_toml_str(
            "path = [\"1\", \"2\"]\ndrawing_file = \"no-such.map\"\n",
            "test.toml",
            Some(Path::new("/nonexistent-pfnav-dir")),
        )
        .unwrap_err()
        .to_string();
        assert_eq!(
            missing,
            "test.toml: line 2, column 16: drawing_file: cannot read \
             /nonexistent-pfnav-dir/no-such.map: No such file or directory (os error 2)"
        );
    }

    /// Every value `pfnav run` refused while `map check` said valid, every absurd
    /// value that was accepted, and the exact message each gives now: one line per case.
    #[test]
    fn every_number_is_bounded_with_the_bound_in_the_message() {
        let with = |extra: &str| refusal(&format!("{SMALL_BODY}{extra}\n"));
        let cases = [
            (
                "[noise]\npsd_sd_cm = -1",
                "test.toml: line 9, column 13: noise.psd_sd_cm is -1: it must be at least 0 cm",
            ),
            (
                "[noise]\npsd_sd_cm = nan",
                "test.toml: line 9, column 13: noise.psd_sd_cm is NaN: it must be a number from \
                 0 cm to 50 cm",
            ),
            (
                "[noise]\npsd_sd_cm = 1e300",
                "test.toml: line 9, column 13: noise.psd_sd_cm is 1e300: it must be at most 50 cm",
            ),
            (
                "[noise]\ncompass_sd_deg = 1e300",
                "test.toml: line 9, column 18: noise.compass_sd_deg is 1e300: it must be at most \
                 45°",
            ),
            (
                "[noise]\nstart_position_sd_cm = inf",
                "test.toml: line 9, column 24: noise.start_position_sd_cm is inf: it must be a \
                 number from 0 cm to 50 cm",
            ),
            (
                "[noise]\nstart_heading_sd_deg = 720",
                "test.toml: line 9, column 24: noise.start_heading_sd_deg is 720: it must be at \
                 most 180°",
            ),
            (
                "[noise]\nwheel_slip_sd = 1.5",
                "test.toml: line 9, column 17: noise.wheel_slip_sd is 1.5: it must be at most 0.5",
            ),
            (
                "[robot]\ndirections = 0",
                "test.toml: line 9, column 14: robot.directions is 0: it must be an even count \
                 from 4 to 64 (one PSD per direction of the grid, straight ahead among them)",
            ),
            (
                "[robot]\ndirections = 7",
                "test.toml: line 9, column 14: robot.directions is 7: it must be an even count \
                 from 4 to 64 (one PSD per direction of the grid, straight ahead among them)",
            ),
            (
                "[robot]\npsd_min_range_cm = 90",
                "test.toml: line 9, column 20: robot.psd_min_range_cm is 90: it must be less \
                 than robot.psd_max_range_cm (80 cm)",
            ),
            (
                "[robot]\npsd_max_range_cm = 10\npsd_min_range_cm = 5",
                "test.toml: line 9, column 20: robot.psd_max_range_cm is 10: it must reach \
                 beyond the robot's body, more than robot.radius_cm (12 cm)",
            ),
            (
                "[robot]\npsd_max_range_cm = 1e6",
                "test.toml: line 9, column 20: robot.psd_max_range_cm is 1000000: it must be at \
                 most 1000 cm",
            ),
            (
                "[robot]\nradius_cm = 0",
                "test.toml: line 9, column 13: robot.radius_cm is 0: it must be at least 2 cm",
            ),
            (
                "[robot]\nwheel_base_cm = 30",
                "test.toml: line 9, column 17: robot.wheel_base_cm is 30: the wheels are under \
                 the robot, so it must be at most its diameter, 24 cm (robot.radius_cm 12 cm)",
            ),
            (
                "[robot]\nmax_speed_cm_s = 1e300",
                "test.toml: line 9, column 18: robot.max_speed_cm_s is 1e300: it must be at most \
                 200 cm/s",
            ),
            (
                "[robot]\nmax_accel_cm_s2 = -5",
                "test.toml: line 9, column 19: robot.max_accel_cm_s2 is -5: it must be at least \
                 1 cm/s²",
            ),
            (
                "[robot]\nmax_turn_rad_s = 100",
                "test.toml: line 9, column 18: robot.max_turn_rad_s is 100: it must be at most \
                 10 rad/s",
            ),
            (
                "[robot]\nmax_turn_accel_rad_s2 = 0",
                "test.toml: line 9, column 25: robot.max_turn_accel_rad_s2 is 0: it must be at \
                 least 0.1 rad/s²",
            ),
            (
                "corridor_width_cm = 1e300",
                "test.toml: line 8, column 21: corridor_width_cm is 1e300: it must be at most \
                 1000 cm",
            ),
            (
                "corridor_width_cm = 600",
                "test.toml: line 8, column 21: corridor_width_cm is 600: it must be at most 10 \
                 cells of 50 cm (cell_cm), 500 cm: corridors are drawn one character wide",
            ),
            (
                "cell_cm = 1e300",
                "test.toml: line 8, column 11: cell_cm is 1e300: it must be at most 500 cm",
            ),
            (
                "cell_cm = 1",
                "test.toml: line 8, column 11: cell_cm is 1: it must be at least 5 cm",
            ),
            (
                "obstacle_cm = 0.5",
                "test.toml: line 8, column 15: obstacle_cm is 0.5: it must be at least 1 cm",
            ),
            (
                "landmark_observable_cm = 1e4",
                "test.toml: line 8, column 26: landmark_observable_cm is 10000: it must be at \
                 most 1000 cm",
            ),
            (
                "landmark_near_cm = 0",
                "test.toml: line 8, column 20: landmark_near_cm is 0: it must be at least 1 cm",
            ),
            (
                "map_rotation_deg = 90",
                "test.toml: line 8, column 20: map_rotation_deg is 90: it must be at most 45°",
            ),
            (
                "[start]\nheading_deg = -1e9",
                "test.toml: line 9, column 15: start.heading_deg is -1e9: it must be at least \
                 -360°",
            ),
            (
                "max_steps = 100000000",
                "test.toml: line 8, column 13: max_steps is 100000000: it must be 1 to 72000 (an \
                 hour of 50 ms steps)",
            ),
            (
                "robot = { radius_cm = 200 }",
                "test.toml: line 8, column 23: robot.radius_cm is 200: it must be at most 100 cm",
            ),
            (
                "noise.psd_sd_cm = 60",
                "test.toml: line 8, column 19: noise.psd_sd_cm is 60: it must be at most 50 cm",
            ),
            ("[noise]\npsd_sd_cm = 50\nwheel_slip_sd = 0.5", "accepted"),
            (
                "cell_cm = 5\ncorridor_width_cm = 50\n[robot]\nradius_cm = 2\nwheel_base_cm = 4",
                "accepted",
            ),
        ];
        for (extra, expected) in cases {
            assert_eq!(with(extra), expected, "extra:\n{extra}");
        }
    }

    /// The loader's last check builds the plant, so a scenario that loads always has one.
    #[test]
    fn a_loaded_scenario_always_builds_its_plant() {
        for builtin in builtin() {
            let scenario = load(builtin.name).unwrap();
            for seed in 0..4 {
                scenario.plant(seed).unwrap();
            }
        }
    }

    #[test]
    fn a_scenario_file_names_its_drawing_file_relative_to_itself() {
        let dir = std::env::temp_dir().join(format!("pfnav-scenario-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("l.map"), "1S---2\n     |\n     |\n     3\n").unwrap();
        std::fs::write(dir.join("bad.map"), "1S---2--\n").unwrap();
        std::fs::write(
            dir.join("l.toml"),
            "path = [\"1\", \"2\", \"3\"]\ndrawing_file = \"l.map\"\n",
        )
        .unwrap();
        std::fs::write(
            dir.join("bad.toml"),
            "path = [\"1\", \"2\"]\ndrawing_file = \"bad.map\"\n",
        )
        .unwrap();
        let scenario = load(dir.join("l.toml").to_str().unwrap()).unwrap();
        assert_eq!(scenario.name, "l");
        assert_eq!(scenario.path, ids("123"));
        let message = load(dir.join("bad.toml").to_str().unwrap())
            .unwrap_err()
            .to_string();
        assert!(
            message.ends_with("bad.map: line 1, column 8: line ends without a landmark (a dead end needs a landmark ID at its last cell)"),
            "{message}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A file too large is refused before it is read, by its size (or while it is read, for a
    /// device that has no size); one that is not UTF-8 by the place of its first bad byte; a
    /// byte order mark is dropped.
    #[test]
    fn a_file_too_large_or_not_utf8_is_refused_with_where_and_why() {
        let dir = std::env::temp_dir().join(format!("pfnav-scenario-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let write = |name: &str, bytes: &[u8]| {
            let path = dir.join(name);
            std::fs::write(&path, bytes).unwrap();
            path.to_str().unwrap().to_owned()
        };
        let drawing = |path: &str| match load_drawing(Path::new(path), &DrawingOptions::default()) {
            Ok(_) => "accepted".to_owned(),
            Err(error) => error.to_string(),
        };
        let big = write("big.map", &vec![b' '; MAX_FILE_BYTES as usize + 1]);
        assert_eq!(
            drawing(&big),
            format!(
                "{big}: the file has 1048577 bytes: a scenario or drawing file is at most 1048576 \
                 bytes (1 MiB)"
            )
        );
        assert_eq!(
            drawing("/dev/zero"),
            "/dev/zero: the file has more: a scenario or drawing file is at most 1048576 bytes \
             (1 MiB)"
        );
        let latin1 = write("latin1.map", b"1S---2\n\n\n3-\xe9-4\n");
        assert_eq!(
            drawing(&latin1),
            format!(
                "{latin1}: line 4, column 3: byte 0xE9 is not UTF-8 text: save the file as UTF-8"
            )
        );
        let bom = write("bom.map", "\u{feff}1S---2\n".as_bytes());
        assert_eq!(drawing(&bom), "accepted");
        let scenario = write(
            "big.toml",
            b"path = [\"1\", \"2\"]\ndrawing_file = \"big.map\"\n",
        );
        assert_eq!(
            load(&scenario).unwrap_err().to_string(),
            format!(
                "{}: line 2, column 16: drawing_file: {}: the file has 1048577 bytes: a scenario \
                 or drawing file is at most 1048576 bytes (1 MiB)",
                scenario,
                dir.join("big.map").display()
            )
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Every file in the scenarios directory (the built-ins and the one example beside them,
    /// junction-obstacles) loads, and uses what it shows: listed obstacles, landmarks beyond F.
    #[test]
    fn every_scenario_file_in_the_scenarios_directory_loads() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
        let mut names = Vec::new();
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                let scenario = load(path.to_str().unwrap()).unwrap_or_else(|e| panic!("{e}"));
                assert!(
                    scenario.layout.graph.is_path(&scenario.path),
                    "{}",
                    path.display()
                );
                names.push(scenario.name);
            }
        }
        names.sort();
        assert_eq!(
            names,
            [
                "campus",
                "corridor",
                "dead-ends",
                "junction-obstacles",
                "loop",
                "rotated-map",
                "serpentine",
                "slalom",
                "small",
                "t-junctions",
            ]
        );
        let campus = load(dir.join("campus.toml").to_str().unwrap()).unwrap();
        assert_eq!(campus.layout.graph.nodes().len(), 24);
        let slalom = load(dir.join("slalom.toml").to_str().unwrap()).unwrap();
        let sides: Vec<bool> = slalom
            .layout
            .obstacles
            .iter()
            .map(|o| o.centre.y > slalom.layout.start.position.y)
            .collect();
        assert_eq!(sides, [true, false, true, false, true, false]);
        for gaps in crate::obstacle::gaps(&slalom.layout).concat() {
            assert!(gaps.widest_cm() >= 40.0, "{gaps:?}");
        }
    }

    /// Obstacles drawn in a drawing file are named in that file; listed ones name the drawing
    /// file's lines and are named in the scenario file.
    #[test]
    fn obstacles_of_a_drawing_file_are_named_in_the_file_that_gives_them() {
        let dir = std::env::temp_dir().join(format!("pfnav-scenario-obst-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("o.map"), "# a drawing\n1S--o--2\n").unwrap();
        let write = |name: &str, extra: &str| {
            let path = dir.join(name);
            std::fs::write(
                &path,
                format!("path = [\"1\", \"2\"]\ndrawing_file = \"o.map\"\n{extra}"),
            )
            .unwrap();
            path.to_str().unwrap().to_owned()
        };
        let wide = write("wide.toml", "obstacle_cm = 40\n");
        assert_eq!(
            load(&wide).unwrap_err().to_string(),
            format!(
                "{}: line 2, column 5: the obstacle leaves gaps of 30 cm (north) and 30 cm \
                 (south) beside it in the corridor 1-2; the robot (24 cm across) needs at least \
                 36 cm (1.5 diameters)",
                dir.join("o.map").display()
            )
        );
        let listed = write(
            "listed.toml",
            "[[obstacles]]\nline = 2\ncolumn = 6\noffset_cm = [-45, 0]\n",
        );
        assert_eq!(
            load(&listed).unwrap_err().to_string(),
            format!(
                "{listed}: line 3: [[obstacles]] entry 1: the obstacle overlaps the obstacle \
                 drawn at line 2, column 5"
            )
        );
        let fine = write(
            "fine.toml",
            "[[obstacles]]\nline = 2\ncolumn = 3\noffset_cm = [0, 30]\n",
        );
        assert_eq!(load(&fine).unwrap().layout.obstacles.len(), 2);
        // A plain drawing file is checked for the default robot.
        let options = DrawingOptions {
            obstacle_cm: 40.0,
            ..DrawingOptions::default()
        };
        let message = load_drawing(&dir.join("o.map"), &options)
            .unwrap_err()
            .to_string();
        assert!(
            message.contains("line 2, column 5: the obstacle leaves gaps of 30 cm"),
            "{message}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_unknown_name_lists_the_builtins() {
        let message = load("no-such-scenario").unwrap_err().to_string();
        assert_eq!(
            message,
            "no built-in scenario and no file named 'no-such-scenario' (built-in: corridor, \
             small, loop, dead-ends, rotated-map, slalom, serpentine, t-junctions, campus)"
        );
    }

    /// A straight corridor 1-2 of 500 cm along y = 0 with the start at x = 50 and an obstacle
    /// `o` at x = 400 (line 3, column 9); entries appended after line 4.
    const LINE_BODY: &str = "\
path = [\"1\", \"2\"]
drawing = '''
1>------o-2
'''
";

    /// The message for `LINE_BODY` followed by `extra`.
    fn line_error(extra: &str) -> String {
        match parse(&format!("{LINE_BODY}{extra}")) {
            Ok(_) => "accepted".to_owned(),
            Err(error) => error.to_string(),
        }
    }

    /// Each obstacle that cannot stand where it is given and the exact message it must give.
    #[test]
    fn bad_obstacles_name_the_file_the_entry_or_the_cell_and_what_is_wrong() {
        let closing = "the robot (24 cm across) needs at least 36 cm (1.5 diameters)";
        let cases: Vec<(&str, String)> = vec![
            (
                "[[obstacles]]\nline = 3\ncolumn = 5\noffset_cm = [0, 45]\n",
                "test.toml: line 5: [[obstacles]] entry 1: the obstacle (20 × 20 cm, centred at \
                 x 200, y 45 cm) sticks out of the corridor: it must lie inside the corridors \
                 and junctions"
                    .to_owned(),
            ),
            (
                "[[obstacles]]\nat = \"2\"\noffset_cm = [45, 0]\nsize_cm = [20, 10]\n",
                "test.toml: line 5: [[obstacles]] entry 1: the obstacle (20 × 10 cm, centred at \
                 x 545, y 0 cm) sticks out of the corridor: it must lie inside the corridors \
                 and junctions"
                    .to_owned(),
            ),
            (
                "[[obstacles]]\nline = 3\ncolumn = 5\n\n[[obstacles]]\nline = 3\ncolumn = 9\n\
                 offset_cm = [5, 5]\n",
                "test.toml: line 9: [[obstacles]] entry 2: the obstacle overlaps the obstacle \
                 drawn at line 3, column 9"
                    .to_owned(),
            ),
            (
                "[[obstacles]]\nline = 3\ncolumn = 5\n\n[[obstacles]]\nline = 3\ncolumn = 5\n\
                 offset_cm = [-15, 0]\n",
                "test.toml: line 9: [[obstacles]] entry 2: the obstacle overlaps the obstacle of \
                 [[obstacles]] entry 1 (line 5)"
                    .to_owned(),
            ),
            (
                "[[obstacles]]\nat = \"2\"\noffset_cm = [0, 5]\n",
                "test.toml: line 5: [[obstacles]] entry 1: the obstacle covers landmark 2"
                    .to_owned(),
            ),
            (
                "[[obstacles]]\nline = 3\ncolumn = 2\n",
                "test.toml: line 5: [[obstacles]] entry 1: the obstacle covers the start at line \
                 3, column 2: the robot standing there (24 cm across) would touch it"
                    .to_owned(),
            ),
            (
                "[[obstacles]]\nline = 3\ncolumn = 3\noffset_cm = [-30, 0]\n",
                "test.toml: line 5: [[obstacles]] entry 1: the obstacle covers the start at line \
                 3, column 2: the robot standing there (24 cm across) would touch it"
                    .to_owned(),
            ),
            (
                "[[obstacles]]\nline = 3\ncolumn = 5\nsize_cm = [20, 30]\n",
                format!(
                    "test.toml: line 5: [[obstacles]] entry 1: the obstacle leaves gaps of 35 cm \
                     (north) and 35 cm (south) beside it in the corridor 1-2; {closing}"
                ),
            ),
            (
                // Two blocks from opposite walls, 5 cm apart along the corridor and 20 cm across:
                // the diagonal between them is 20.6 cm.
                "[[obstacles]]\nline = 3\ncolumn = 5\noffset_cm = [0, 30]\nsize_cm = [20, 40]\n\n\
                 [[obstacles]]\nline = 3\ncolumn = 5\noffset_cm = [25, -30]\nsize_cm = [20, 40]\n",
                format!(
                    "test.toml: line 5: [[obstacles]] entry 1: the obstacle leaves gaps of 0 cm \
                     (north) and 20.6 cm (south) beside it in the corridor 1-2; {closing}"
                ),
            ),
            (
                "obstacles = [{ line = 3, column = 5, size_cm = 70 }]\n",
                format!(
                    "test.toml: line 5: [[obstacles]] entry 1: the obstacle leaves gaps of 15 cm \
                     (north) and 15 cm (south) beside it in the corridor 1-2; {closing}"
                ),
            ),
            (
                "[[obstacles]]\nline = 1\ncolumn = 5\n",
                "test.toml: line 5: [[obstacles]] entry 1: line 1 is no row of the drawing (its \
                 rows are lines 3 to 3, as error messages count them)"
                    .to_owned(),
            ),
            (
                "[[obstacles]]\nline = 3\ncolumn = 12\n",
                "test.toml: line 5: [[obstacles]] entry 1: line 3, column 12 of the drawing is \
                 blank: name a drawn cell"
                    .to_owned(),
            ),
            (
                "[[obstacles]]\nline = 3\n",
                "test.toml: line 5: [[obstacles]] entry 1: give both line and column (a cell of \
                 the drawing)"
                    .to_owned(),
            ),
            (
                "[[obstacles]]\nline = 3\ncolumn = 5\nat = \"1\"\n",
                "test.toml: line 5: [[obstacles]] entry 1: give either line and column (a cell \
                 of the drawing) or at (a landmark's name), exactly one of them"
                    .to_owned(),
            ),
            (
                "[[obstacles]]\noffset_cm = [10, 0]\n",
                "test.toml: line 5: [[obstacles]] entry 1: give either line and column (a cell \
                 of the drawing) or at (a landmark's name), exactly one of them"
                    .to_owned(),
            ),
            (
                "[[obstacles]]\nat = \"7\"\n",
                "test.toml: line 5: [[obstacles]] entry 1: at: landmark 7 is not on the map"
                    .to_owned(),
            ),
            (
                "[[obstacles]]\nat = \"S\"\n",
                "test.toml: line 5: [[obstacles]] entry 1: at: 'S' is not a landmark name (one \
                 character: 0-9, or A-Z except S)"
                    .to_owned(),
            ),
            (
                "[[obstacles]]\nline = 3\ncolumn = 5\nsize_cm = [20, 0]\n",
                "test.toml: line 5: [[obstacles]] entry 1: size_cm is [20, 0]: the height must \
                 be at least 1 cm"
                    .to_owned(),
            ),
            (
                "[[obstacles]]\nline = 3\ncolumn = 5\nsize_cm = [20, 20, 20]\n",
                "test.toml: line 8, column 11: obstacles.size_cm: invalid length 3, expected a square's side in cm \
                 (20) or [width, height] in cm ([30, 20])"
                    .to_owned(),
            ),
            (
                "[[obstacles]]\nline = 3\ncolumn = 5\nsize_cm = \"big\"\n",
                "test.toml: line 8, column 11: obstacles.size_cm: invalid type: string \"big\", expected a square's \
                 side in cm (20) or [width, height] in cm ([30, 20])"
                    .to_owned(),
            ),
            (
                "[[obstacles]]\nline = 3\ncolumn = 5\ncolour = 1\n",
                "test.toml: line 8, column 1: obstacles: unknown field `colour`, expected one of \
                 `line`, `column`, `at`, `offset_cm`, `size_cm`"
                    .to_owned(),
            ),
            (
                "obstacle_cm = 30\n",
                format!(
                    "test.toml: line 3, column 9: the obstacle leaves gaps of 35 cm (north) and \
                     35 cm (south) beside it in the corridor 1-2; {closing}"
                ),
            ),
        ];
        for (extra, expected) in cases {
            assert_eq!(line_error(extra), expected, "extra:\n{extra}");
        }
    }

    #[test]
    fn an_obstacle_off_the_centre_line_becomes_four_walls_where_the_entry_says() {
        let scenario = parse(&format!(
            "{LINE_BODY}[[obstacles]]\nline = 3\ncolumn = 5\noffset_cm = [10, -25]\n\
             size_cm = [30, 20]\n"
        ))
        .unwrap();
        let obstacle = scenario.layout.obstacles[1];
        assert_eq!(obstacle.centre, nalgebra::Point2::new(210.0, -25.0));
        assert_eq!(obstacle.place, ObstaclePlace::Listed { entry: 1, line: 5 });
        let walls = &scenario.layout.world.walls;
        // The corridor's 4 walls, the drawn block's 4, then the listed block's 4.
        assert_eq!(walls.len(), 12);
        let corners: Vec<(f64, f64)> = walls[8..].iter().map(|w| (w.a.x, w.a.y)).collect();
        assert_eq!(
            corners,
            [
                (195.0, -35.0),
                (225.0, -35.0),
                (225.0, -15.0),
                (195.0, -15.0)
            ]
        );
        for (i, wall) in walls[8..].iter().enumerate() {
            assert_eq!(wall.b, walls[8 + (i + 1) % 4].a);
        }
    }

    #[test]
    fn a_gap_of_one_and_a_half_diameters_passes_and_one_centimetre_less_does_not() {
        // A block flush with the south wall, `height` tall: the gap north of it is 100 - height.
        let block = |height: f64, radius: &str| {
            parse(&format!(
                "{LINE_BODY}[[obstacles]]\nline = 3\ncolumn = 5\noffset_cm = [0, {}]\n\
                 size_cm = [20, {height}]\n{radius}",
                height / 2.0 - 50.0
            ))
        };
        assert!(block(64.0, "").is_ok(), "a 36 cm gap");
        let message = block(65.0, "").unwrap_err().to_string();
        assert!(
            message.ends_with(
                "gaps of 35 cm (north) and 0 cm (south) beside it in the corridor 1-2; the robot \
                 (24 cm across) needs at least 36 cm (1.5 diameters)"
            ),
            "{message}"
        );
        let small = "[robot]\nradius_cm = 10\n";
        assert!(block(70.0, small).is_ok(), "a 30 cm gap for a 10 cm robot");
        let message = block(70.5, small).unwrap_err().to_string();
        assert!(
            message.ends_with(
                "gaps of 29.5 cm (north) and 0 cm (south) beside it in the corridor 1-2; the \
                 robot (20 cm across) needs at least 30 cm (1.5 diameters)"
            ),
            "{message}"
        );
    }

    #[test]
    fn avoid_takes_the_robots_body_and_psd_range_and_refuses_others() {
        let robot = "[robot]\nradius_cm = 10\npsd_max_range_cm = 60\n";
        let avoid = parse(&format!("{SMALL_BODY}{robot}"))
            .unwrap()
            .params
            .modules
            .avoid;
        assert_eq!((avoid.robot_radius_cm, avoid.max_range_cm), (10.0, 60.0));
        // Written as the robot's, it is accepted; any other value is refused at its line.
        let same = format!("{SMALL_BODY}{robot}[modules.avoid]\nrobot_radius_cm = 10\n");
        assert!(parse(&same).is_ok());
        let other = format!("{SMALL_BODY}{robot}[modules.avoid]\nmax_range_cm = 80\n");
        let message = parse(&other).unwrap_err().to_string();
        assert!(
            message.contains("line 12")
                && message.contains(
                    "modules.avoid.max_range_cm is 80: Avoid's body and PSD range are the \
                     robot's (robot.psd_max_range_cm 60 cm); set robot.psd_max_range_cm instead"
                ),
            "{message}"
        );
    }

    #[test]
    fn an_obstacle_in_a_junction_is_checked_in_every_corridor_it_stands_in() {
        use crate::obstacle::{Gaps, Side};
        // A crossroads at 5 (x 200, y 200); the block stands north-east of its centre.
        let source = "path = [\"2\", \"5\", \"3\"]\ndrawing = '''\n    1\n    |\n    |\n\
                      2>--5---3\n    |\n    |\n    |\n    4\n'''\n[[obstacles]]\nat = \"5\"\n\
                      offset_cm = [25, 25]\n";
        let scenario = parse(source).unwrap();
        let gaps = crate::obstacle::gaps(&scenario.layout);
        assert_eq!(
            gaps[0],
            [
                Gaps {
                    from: id('1'),
                    to: id('5'),
                    sides: [(Side::West, 65.0), (Side::East, 15.0)],
                },
                Gaps {
                    from: id('3'),
                    to: id('5'),
                    sides: [(Side::North, 15.0), (Side::South, 65.0)],
                },
            ]
        );
        // Centred across the west arm's mouth, 70 cm tall, it closes 2-5.
        let closed = source.replace(
            "offset_cm = [25, 25]\n",
            "offset_cm = [-40, 0]\nsize_cm = [20, 70]\n",
        );
        let message = parse(&closed).unwrap_err().to_string();
        assert!(
            message
                .contains("gaps of 15 cm (north) and 15 cm (south) beside it in the corridor 2-5"),
            "{message}"
        );
    }

    #[test]
    fn the_documented_example_scenario_loads() {
        let doc = include_str!("scenario.rs");
        let start = doc.find("//! ```toml\n").unwrap() + "//! ```toml\n".len();
        let end = start + doc[start..].find("//! ```\n").unwrap();
        let example: String = doc[start..end]
            .lines()
            .map(|line| {
                line.strip_prefix("//! ")
                    .unwrap_or(line.trim_start_matches("//!"))
            })
            .map(|line| format!("{line}\n"))
            .collect();
        let scenario = parse(&example).unwrap_or_else(|e| panic!("{e}\n{example}"));
        assert_eq!(scenario.layout.obstacles.len(), 3);
        assert_eq!(scenario.path, ids("123"));
    }

    /// Twenty landmarks, 0-9 and A-J, in a loop: the names go in, the graph and the planned path
    /// use them, and they come out the same.
    #[test]
    fn a_twenty_landmark_map_keeps_its_names_from_drawing_to_path_to_print() {
        let drawing = "drawing = '''\n\
                       0>-1-2-3-4-5-6-7-8-9\n\
                       |                  |\n\
                       |                  |\n\
                       J--I-H-G-F-E-D-C-B-A\n\
                       '''\n";
        let scenario = parse(&format!("goal = \"g\"\n{drawing}")).unwrap();
        assert_eq!(scenario.layout.graph.nodes().len(), 20);
        let names: Vec<String> = scenario.path.iter().map(ToString::to_string).collect();
        assert_eq!(names.concat(), "0JIHG");
        assert_eq!(
            scenario.layout.graph.heading(id('G'), id('F')),
            Some(PI / 2.0)
        );
        let svg = crate::render::svg(&scenario.layout, &crate::render::Overlays::default());
        for name in ["G", "H", "I", "J"] {
            assert!(svg.contains(&format!(">{name}</text>")), "{name}");
        }
        // The whole loop given as a path, lowercase accepted, comes back in capitals.
        let all = "0123456789abcdefghij0";
        let path = all
            .chars()
            .map(|c| format!("\"{c}\""))
            .collect::<Vec<_>>()
            .join(", ");
        let scenario = parse(&format!("path = [{path}]\n{drawing}")).unwrap();
        let names: Vec<String> = scenario.path.iter().map(ToString::to_string).collect();
        assert_eq!(names.concat(), all.to_uppercase());
        assert!(scenario.layout.graph.is_path(&scenario.path));
    }

    #[test]
    fn a_path_longer_than_a_frame_carries_is_refused() {
        let pairs = vec!["\"1\", \"2\""; 17].join(", ");
        let message = parse(&format!("path = [{pairs}]\ndrawing = '''\n1S---2\n'''\n"))
            .unwrap_err()
            .to_string();
        assert_eq!(
            message,
            "test.toml: line 1, column 8: path: has 34 landmarks; a run carries at most 32"
        );
    }

    #[test]
    fn without_a_mission_section_a_run_has_the_papers_modules_and_sets() {
        let scenario = parse(SMALL_BODY).unwrap();
        assert_eq!(scenario.module_sets, ModuleSets::paper());
        for builtin in builtin() {
            let scenario = load(builtin.name).unwrap();
            assert_eq!(
                scenario.module_sets,
                ModuleSets::paper(),
                "{}",
                builtin.name
            );
        }
    }

    #[test]
    fn a_mission_section_declares_modules_and_the_sets_of_each_state() {
        use frames::{ModuleId, ModuleMask};
        let source = format!(
            "{SMALL_BODY}
[[mission.modules]]
name = \"mapnavi\"
[[mission.modules]]
name = \"centring\"
slot = 5
params = {{ gain = 0.5 }}
[[mission.modules]]
name = \"avoid\"
slot = 0
[mission.active]
next_lm = [\"avoid\", \"mapnavi\", \"centring\"]
arrival = []
"
        );
        let sets = parse(&source).unwrap().module_sets;
        let names: Vec<_> = sets
            .modules
            .iter()
            .map(|m| (m.name.as_str(), m.slot.0))
            .collect();
        // In slot order; compass is not declared, so no state takes it.
        assert_eq!(names, [("avoid", 0), ("mapnavi", 2), ("centring", 5)]);
        let centring = sets.by_name("centring").unwrap();
        assert_eq!(centring.params.get("gain"), Some(&toml::Value::Float(0.5)));
        assert_eq!(centring.at, Some((12, 8)));
        let [avoid, _, mapnavi] = ModuleId::BUILT_IN;
        assert_eq!(
            sets.active,
            [
                ModuleMask::EMPTY,
                ModuleMask::of(&[avoid, mapnavi, ModuleId(5)]),
                ModuleMask::of(&[avoid, mapnavi]),
                ModuleMask::of(&[avoid, mapnavi]),
                ModuleMask::of(&[mapnavi]),
            ]
        );
        assert_eq!(sets.names(sets.active[1]), ["avoid", "mapnavi", "centring"]);
        assert_eq!(sets.active_of_code(2), sets.active[1]);
        assert_eq!(sets.active_of_code(0), ModuleMask::EMPTY);
    }

    #[test]
    fn a_module_of_its_own_takes_its_parameters_inline_or_from_its_section_and_may_be_external() {
        let declared = format!(
            "{SMALL_BODY}
[[mission.modules]]
name = \"avoid\"
[[mission.modules]]
name = \"mapnavi\"
[[mission.modules]]
name = \"fifth\"
slot = 3
external = true
[[mission.modules]]
name = \"sixth\"
slot = 4
params = {{ reach_cm = 70, side = \"left\" }}
"
        );
        let section = format!("{declared}[modules.fifth]\nreach_cm = 70\nside = \"left\"\n");
        let sets = parse(&section).unwrap().module_sets;
        let (fifth, sixth) = (
            sets.by_name("fifth").unwrap(),
            sets.by_name("sixth").unwrap(),
        );
        assert!(fifth.external && !sixth.external);
        assert_eq!(fifth.params, sixth.params);
        assert_eq!(
            fifth.params.get("reach_cm"),
            Some(&toml::Value::Integer(70))
        );
        assert!(
            sets.modules
                .iter()
                .filter(|m| m.name != "fifth")
                .all(|m| !m.external)
        );
        // Without a section, no parameters.
        assert!(
            parse(&declared)
                .unwrap()
                .module_sets
                .by_name("fifth")
                .unwrap()
                .params
                .is_empty()
        );
    }

    #[test]
    fn a_bad_mission_section_is_refused_at_its_line_and_column() {
        let with = |extra: &str| refusal(&format!("{SMALL_BODY}{extra}"));
        let avoid_mapnavi =
            "[[mission.modules]]\nname = \"avoid\"\n[[mission.modules]]\nname = \"mapnavi\"\n";
        let cases = [
            (
                format!("{avoid_mapnavi}[mission.active]\nfound = [\"mapnavi\", \"wall\"]\n"),
                "test.toml: line 13, column 21: mission.active.found: unknown module \"wall\": \
                 the run's modules are avoid, mapnavi (declare others in [[mission.modules]])",
            ),
            (
                "[mission.active]\nlost = [\"compass\", \"mapnavi\"]\n".to_owned(),
                "test.toml: line 9, column 8: mission.active.lost: the robot moves in this \
                 state, so Avoid, the fail-safe module, must be active in it",
            ),
            (
                format!("{avoid_mapnavi}[[mission.modules]]\nname = \"x\"\nslot = 32\n"),
                "test.toml: line 14, column 8: mission.modules.slot: slot 32 of module \"x\" is \
                 not 3 to 31: a run has 32 module slots and 0-2 are the built-in modules'",
            ),
            (
                format!(
                    "{avoid_mapnavi}[[mission.modules]]\nname = \"x\"\nslot = 4\n\
                     [[mission.modules]]\nname = \"y\"\nslot = 4\n"
                ),
                "test.toml: line 16, column 8: mission.modules.slot: slot 4 of module \"y\" is \
                 already module \"x\"'s",
            ),
            (
                format!("{avoid_mapnavi}[[mission.modules]]\nname = \"x\"\n"),
                "test.toml: line 13, column 8: mission.modules.slot: module \"x\" needs a \
                 `slot`, 3 to 31 (0-2 are the built-in modules')",
            ),
            (
                "[[mission.modules]]\nname = \"compass\"\nslot = 0\n".to_owned(),
                "test.toml: line 10, column 8: mission.modules.slot: compass is built in, in \
                 slot 1: its slot cannot be 0 (leave `slot` out)",
            ),
            (
                "[[mission.modules]]\nname = \"mapnavi\"\n".to_owned(),
                "test.toml: line 8, column 1: mission.modules: avoid is not declared: every \
                 run needs it (it is the fail-safe module: without it nothing stops the robot \
                 before a wall)",
            ),
            (
                format!("{avoid_mapnavi}[[mission.modules]]\nname = \"avoid\"\n"),
                "test.toml: line 13, column 8: mission.modules.name: module \"avoid\" is \
                 declared twice",
            ),
            (
                format!("{avoid_mapnavi}[[mission.modules]]\nname = \"Wall\"\nslot = 3\n"),
                "test.toml: line 13, column 8: mission.modules.name: \"Wall\" is not a module \
                 name: a lowercase letter, then lowercase letters, digits and '-', at most 24 \
                 characters",
            ),
            (
                "[[mission.modules]]\nname = \"avoid\"\nparams = { k = 1 }\n".to_owned(),
                "test.toml: line 10, column 10: mission.modules.params: avoid is built in: its \
                 parameters are set in [modules.avoid]",
            ),
            (
                "[[mission.modules]]\nname = \"compass\"\nexternal = true\n".to_owned(),
                "test.toml: line 10, column 12: mission.modules.external: compass is built in: a \
                 program of your own plays its slot through a launch description's process (role \
                 = \"module\", module = 1, command = [...]), not as an external module",
            ),
            (
                format!(
                    "{avoid_mapnavi}[[mission.modules]]\nname = \"x\"\nslot = 3\n\
                     params = {{ k = 1 }}\n[modules.x]\nk = 2\n"
                ),
                "test.toml: line 16, column 10: modules.x: module \"x\" has `params` in its \
                 [[mission.modules]] entry already: give its parameters in one place",
            ),
            (
                format!(
                    "{avoid_mapnavi}[[mission.modules]]\nname = \"x\"\nslot = 3\n[modules.y]\n"
                ),
                "test.toml: line 15, column 10: modules.y: no module \"y\" is declared: \
                 [modules.NAME] sets the parameters of avoid, compass, mapnavi and x (declare \
                 others in [[mission.modules]])",
            ),
            (
                format!(
                    "{avoid_mapnavi}[[mission.modules]]\nname = \"x\"\nslot = 3\n\
                     external = true\n[modules.x]\nside = \"left\"\nreach_cm = 5000\n"
                ),
                "test.toml: line 18, column 12: modules.x.reach_cm is 5000: it must be at most \
                 1000 cm",
            ),
            (
                format!(
                    "{avoid_mapnavi}[[mission.modules]]\nname = \"x\"\nslot = 3\n\
                     params = {{ turn_rad = [0.5, -1] }}\n"
                ),
                "test.toml: line 13, column 8: modules.x.turn_rad holds -1: each value must be at \
                 least 0 rad",
            ),
        ];
        for (extra, expected) in cases {
            assert_eq!(with(&extra), expected, "{extra}");
        }
        // An unknown state is the parser's refusal, at its key.
        let unknown = with("[mission.active]\nmoving = [\"avoid\"]\n");
        assert!(
            unknown
                .starts_with("test.toml: line 9, column 1: mission.active: unknown field `moving`"),
            "{unknown}"
        );
    }
}
