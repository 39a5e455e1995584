//! Scenario files: a map drawing, the start, the landmark path (or a goal to plan to), the
//! map's error against the world, robot and noise parameters; plus the built-in scenarios.
//!
//! A scenario is TOML, unknown keys refused:
//!
//! ```toml
//! name = "small"                      # default: the file's stem
//! description = "a short L route"
//! cell_cm = 50                        # a drawing cell, cm (default 50)
//! corridor_width_cm = 90              # default 90
//! obstacle_cm = 20                    # side of an obstacle block (default 20)
//! landmark_observable_cm = 150        # default 150
//! landmark_near_cm = 20               # default 20
//! path = ["1", "2", "3"]              # landmark IDs as hex digits, or instead:
//! # goal = "3"                        # plan the shortest path from the landmark nearest the start
//! map_rotation_deg = 0                # the robot's map is turned by this against the world
//! max_steps = 6000                    # steps of 50 ms before a run gives up (default 6000)
//! drawing = '''
//! 1>---2
//!      |
//!      |
//!      3
//! '''                                 # or drawing_file = "small.map", relative to this file
//! [start]
//! heading_deg = 90                    # compass; default: the arrow, else the first arc's bearing
//! [robot]                             # driver_sim::RobotConfig, every key optional
//! [noise]                             # driver_sim::NoiseConfig, every key optional
//! ```
//!
//! The path's first landmark is where the mission starts: it must be an end of the corridor the
//! start lies on, within the landmark's observable radius. Errors name the file, and the line and
//! column for syntax and drawing errors (a drawing's lines are counted in the scenario file when
//! it is inline), or the key for impossible values.

use crate::drawing::{DrawingError, DrawingOptions, MapLayout, parse_drawing};
use crate::graph::GraphMap;
use driver_sim::{NoiseConfig, Pose, RobotConfig};
use frames::{LandmarkId, wrap_angle};
use serde::Deserialize;
use std::path::Path;

/// Steps (of 50 ms) a run gets when the scenario does not say.
pub(crate) const DEFAULT_MAX_STEPS: u64 = 6000;

/// A built-in scenario, embedded in the binary.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BuiltinScenario {
    /// Its name, as given to `load`.
    pub name: &'static str,
    /// One line saying what it tests.
    pub description: &'static str,
    /// The TOML text.
    pub source: &'static str,
}

const BUILTIN: &[BuiltinScenario] = &[
    BuiltinScenario {
        name: "corridor",
        description: "the default: crossroads, a T and dead ends, 11 landmarks, a 23.5 m route \
                      with five turns and obstacles just before three junctions",
        source: include_str!("../scenarios/corridor.toml"),
    },
    BuiltinScenario {
        name: "small",
        description: "a short L route of 4 m for fast tests",
        source: include_str!("../scenarios/small.toml"),
    },
    BuiltinScenario {
        name: "loop",
        description: "a loop of corridors; the route is planned to a goal and passes an obstacle",
        source: include_str!("../scenarios/loop.toml"),
    },
    BuiltinScenario {
        name: "dead-ends",
        description: "a spine with six dead-end branches; obstacles before two junctions tempt \
                      the robot into the wrong branch",
        source: include_str!("../scenarios/dead-ends.toml"),
    },
    BuiltinScenario {
        name: "rotated-map",
        description: "a zig-zag route whose map directions are 10 degrees off the world's",
        source: include_str!("../scenarios/rotated-map.toml"),
    },
];

/// Every built-in scenario; the first is the default.
pub fn builtin() -> &'static [BuiltinScenario] {
    BUILTIN
}

/// The built-in scenario called `name`.
pub fn find_builtin(name: &str) -> Option<&'static BuiltinScenario> {
    BUILTIN.iter().find(|scenario| scenario.name == name)
}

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
    /// Steps (of 50 ms) before a run gives up.
    pub max_steps: u64,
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
    }
}

/// Why a scenario could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// Neither a built-in name nor an existing file.
    #[error("no built-in scenario and no file named '{spec}' (built-in: {builtins})")]
    NotFound {
        /// What was asked for.
        spec: String,
        /// The built-in names, comma-separated.
        builtins: String,
    },
    /// A file could not be read.
    #[error("cannot read {path}: {error}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        error: std::io::Error,
    },
    /// The TOML is malformed, has an unknown key or a value of the wrong type.
    #[error("{origin}: line {line}, column {column}: {message}")]
    Toml {
        /// The file.
        origin: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The parser's message.
        message: String,
    },
    /// A value is impossible.
    #[error("{origin}: {key}: {message}")]
    Invalid {
        /// The file.
        origin: String,
        /// The key at fault.
        key: &'static str,
        /// What is wrong with it.
        message: String,
    },
    /// The drawing is wrong.
    #[error("{origin}: {error}")]
    Drawing {
        /// The file holding the drawing.
        origin: String,
        /// The error, its line counted in that file.
        error: DrawingError,
    },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    name: Option<String>,
    #[serde(default)]
    description: String,
    drawing: Option<toml::Spanned<String>>,
    drawing_file: Option<String>,
    cell_cm: Option<f64>,
    corridor_width_cm: Option<f64>,
    obstacle_cm: Option<f64>,
    landmark_observable_cm: Option<f64>,
    landmark_near_cm: Option<f64>,
    #[serde(default)]
    start: StartFile,
    path: Option<Vec<String>>,
    goal: Option<String>,
    #[serde(default)]
    map_rotation_deg: f64,
    max_steps: Option<u64>,
    #[serde(default)]
    robot: RobotConfig,
    #[serde(default)]
    noise: NoiseConfig,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct StartFile {
    heading_deg: Option<f64>,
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

/// Loads a plain drawing file (no scenario) with `options`; errors name the file.
pub fn load_drawing(path: &Path, options: &DrawingOptions) -> Result<MapLayout, ScenarioError> {
    let text = read(path)?;
    parse_drawing(&text, options).map_err(|error| ScenarioError::Drawing {
        origin: path.display().to_string(),
        error,
    })
}

fn read(path: &Path) -> Result<String, ScenarioError> {
    std::fs::read_to_string(path).map_err(|error| ScenarioError::Read {
        path: path.display().to_string(),
        error,
    })
}

/// Parses and checks a scenario's TOML text. `origin` names it in errors; `base_dir` is where a
/// `drawing_file` is looked for (`None`: inline drawings only). The name is empty when the file
/// gives none.
pub(crate) fn from_toml_str(
    source: &str,
    origin: &str,
    base_dir: Option<&Path>,
) -> Result<Scenario, ScenarioError> {
    let file: ScenarioFile = toml::from_str(source).map_err(|error| {
        let (line, column) = error
            .span()
            .map(|span| line_and_column(source, span.start))
            .unwrap_or((1, 1));
        ScenarioError::Toml {
            origin: origin.to_owned(),
            line,
            column,
            message: error.message().trim_end().to_owned(),
        }
    })?;
    let invalid = |key: &'static str, message: String| ScenarioError::Invalid {
        origin: origin.to_owned(),
        key,
        message,
    };

    let defaults = DrawingOptions::default();
    let options = DrawingOptions {
        cell_cm: positive(&invalid, "cell_cm", file.cell_cm, defaults.cell_cm)?,
        corridor_width_cm: positive(
            &invalid,
            "corridor_width_cm",
            file.corridor_width_cm,
            defaults.corridor_width_cm,
        )?,
        obstacle_cm: positive(
            &invalid,
            "obstacle_cm",
            file.obstacle_cm,
            defaults.obstacle_cm,
        )?,
        landmark_observable_cm: positive(
            &invalid,
            "landmark_observable_cm",
            file.landmark_observable_cm,
            defaults.landmark_observable_cm,
        )?,
        landmark_near_cm: positive(
            &invalid,
            "landmark_near_cm",
            file.landmark_near_cm,
            defaults.landmark_near_cm,
        )?,
    };
    let robot = file.robot;
    if !(robot.radius_cm.is_finite() && robot.radius_cm > 0.0) {
        return Err(invalid(
            "robot.radius_cm",
            format!("must be a positive number of cm, got {}", robot.radius_cm),
        ));
    }
    let diameter = 2.0 * robot.radius_cm;
    if options.corridor_width_cm <= diameter {
        return Err(invalid(
            "corridor_width_cm",
            format!(
                "a {} cm corridor leaves no room for the robot ({diameter} cm across)",
                options.corridor_width_cm
            ),
        ));
    }
    let beside = (options.corridor_width_cm - options.obstacle_cm) / 2.0;
    if beside <= diameter {
        return Err(invalid(
            "obstacle_cm",
            format!(
                "a {} cm obstacle in a {} cm corridor leaves {beside} cm on each side, not \
                 enough for the robot ({diameter} cm across)",
                options.obstacle_cm, options.corridor_width_cm
            ),
        ));
    }
    if options.landmark_near_cm >= options.landmark_observable_cm {
        return Err(invalid(
            "landmark_near_cm",
            format!(
                "the near zone ({} cm) must be smaller than the observable radius \
                 landmark_observable_cm ({} cm)",
                options.landmark_near_cm, options.landmark_observable_cm
            ),
        ));
    }
    if !file.map_rotation_deg.is_finite() {
        return Err(invalid("map_rotation_deg", "must be a number".to_owned()));
    }
    let max_steps = file.max_steps.unwrap_or(DEFAULT_MAX_STEPS);
    if max_steps == 0 {
        return Err(invalid("max_steps", "must be at least 1".to_owned()));
    }

    // Lines of the scenario file before the drawing's first line (0 for a drawing file).
    let mut line_offset = 0;
    let layout = match (&file.drawing, &file.drawing_file) {
        (Some(drawing), None) => {
            line_offset = drawing_line_offset(source, drawing.span().start);
            parse_drawing(drawing.get_ref(), &options).map_err(|error| ScenarioError::Drawing {
                origin: origin.to_owned(),
                error: error.shifted(line_offset),
            })?
        }
        (None, Some(relative)) => {
            let Some(base_dir) = base_dir else {
                return Err(invalid(
                    "drawing_file",
                    "only a scenario read from a file can name a drawing file; inline the \
                     drawing with drawing = '''...'''"
                        .to_owned(),
                ));
            };
            load_drawing(&base_dir.join(relative), &options)?
        }
        (Some(_), Some(_)) => {
            return Err(invalid(
                "drawing",
                "give drawing or drawing_file, not both".to_owned(),
            ));
        }
        (None, None) => {
            return Err(invalid(
                "drawing",
                "missing: give the map as drawing = '''...''' or drawing_file = \"...\"".to_owned(),
            ));
        }
    };

    let graph = &layout.graph;
    let path = match (&file.path, &file.goal) {
        (Some(path), None) => {
            if path.is_empty() {
                return Err(invalid("path", "is empty".to_owned()));
            }
            let path = path
                .iter()
                .map(|text| landmark_on_map(text, graph).map_err(|m| invalid("path", m)))
                .collect::<Result<Vec<_>, _>>()?;
            if let Some(pair) = path
                .windows(2)
                .find(|pair| graph.arc(pair[0], pair[1]).is_none())
            {
                return Err(invalid(
                    "path",
                    format!(
                        "landmarks {} and {} are not joined by a corridor",
                        pair[0], pair[1]
                    ),
                ));
            }
            path
        }
        (None, Some(goal)) => {
            let goal = landmark_on_map(goal, graph).map_err(|m| invalid("goal", m))?;
            let nearest = layout.start.between[0].0;
            graph.shortest_path(nearest, goal).ok_or_else(|| {
                invalid(
                    "goal",
                    format!(
                        "landmark {goal} cannot be reached from landmark {nearest}, the \
                         landmark nearest the start"
                    ),
                )
            })?
        }
        (Some(_), Some(_)) => {
            return Err(invalid("path", "give path or goal, not both".to_owned()));
        }
        (None, None) => {
            return Err(invalid(
                "path",
                "missing: give path = [\"1\", \"2\", ...] or goal = \"7\"".to_owned(),
            ));
        }
    };

    let first = path[0];
    let start = &layout.start;
    let Some(&(_, distance)) = start.between.iter().find(|(id, _)| *id == first) else {
        return Err(invalid(
            "path",
            format!(
                "the path starts at landmark {first}, but the start at line {}, column {} of the \
                 drawing is on the corridor between {} and {}: begin the path at one of them",
                start.line + line_offset,
                start.column,
                start.between[0].0,
                start.between[1].0
            ),
        ));
    };
    if distance > options.landmark_observable_cm {
        return Err(invalid(
            "path",
            format!(
                "the start is {distance} cm from landmark {first}, where the path begins, beyond \
                 landmark_observable_cm ({} cm): draw the start nearer to it",
                options.landmark_observable_cm
            ),
        ));
    }

    let heading_rad = match file.start.heading_deg {
        Some(degrees) if !degrees.is_finite() => {
            return Err(invalid("start.heading_deg", "must be a number".to_owned()));
        }
        Some(degrees) => wrap_angle(degrees.to_radians()),
        None => start.heading_rad.unwrap_or_else(|| match path.get(1) {
            Some(&second) => graph.heading(first, second).unwrap_or(0.0),
            None => {
                let target = graph
                    .node(first)
                    .map_or(start.position, |node| node.position);
                let delta = target - start.position;
                wrap_angle(delta.x.atan2(delta.y))
            }
        }),
    };

    let map_rotation_rad = file.map_rotation_deg.to_radians();
    Ok(Scenario {
        name: file.name.unwrap_or_default(),
        description: file.description,
        origin: origin.to_owned(),
        start: Pose {
            position: start.position,
            heading_rad,
        },
        path,
        robot_map: layout.graph.rotated(map_rotation_rad),
        map_rotation_rad,
        robot,
        noise: file.noise,
        max_steps,
        layout,
    })
}

/// A positive finite value, or the default when absent.
fn positive(
    invalid: &impl Fn(&'static str, String) -> ScenarioError,
    key: &'static str,
    value: Option<f64>,
    default: f64,
) -> Result<f64, ScenarioError> {
    match value {
        None => Ok(default),
        Some(value) if value.is_finite() && value > 0.0 => Ok(value),
        Some(value) => Err(invalid(
            key,
            format!("must be a positive number of cm, got {value}"),
        )),
    }
}

/// Parses a landmark ID written as one hex digit and checks it is on the map.
fn landmark_on_map(text: &str, graph: &GraphMap) -> Result<LandmarkId, String> {
    let mut chars = text.trim().chars();
    let id = match (chars.next().and_then(|c| c.to_digit(16)), chars.next()) {
        (Some(digit), None) => LandmarkId(digit as u8),
        _ => {
            return Err(format!(
                "'{text}' is not a landmark ID (one hex digit, 0-9 or A-F)"
            ));
        }
    };
    if graph.contains(id) {
        Ok(id)
    } else {
        Err(format!("landmark {id} is not on the map"))
    }
}

/// 1-based line and column (in characters) of a byte offset.
fn line_and_column(source: &str, offset: usize) -> (usize, usize) {
    let before = &source[..offset.min(source.len())];
    let line = before.matches('\n').count() + 1;
    let column = before
        .rsplit('\n')
        .next()
        .map_or(0, |tail| tail.chars().count())
        + 1;
    (line, column)
}

/// How many file lines come before an inline drawing's first line, given where its string
/// value starts. TOML drops a newline right after the opening `'''` or `"""`.
fn drawing_line_offset(source: &str, value_start: usize) -> usize {
    let (line, _) = line_and_column(source, value_start);
    let rest = &source[value_start.min(source.len())..];
    let multiline = rest.starts_with("'''") || rest.starts_with("\"\"\"");
    let after = rest.get(3..).unwrap_or("");
    if multiline && (after.starts_with('\n') || after.starts_with("\r\n")) {
        line
    } else {
        line - 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn id(c: char) -> LandmarkId {
        LandmarkId(c.to_digit(16).unwrap() as u8)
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
        assert_eq!(scenario.max_steps, DEFAULT_MAX_STEPS);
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

    /// Each broken scenario and the message it must give.
    #[test]
    fn bad_scenarios_name_the_file_the_key_or_the_line() {
        let with = |extra: &str| format!("{extra}\n{SMALL_BODY}");
        let cases: Vec<(String, &str)> = vec![
            (
                with("colour = 3"),
                "test.toml: line 1, column 1: unknown field `colour`",
            ),
            (
                with("corridor_width_cm = -90"),
                "test.toml: corridor_width_cm: must be a positive number of cm, got -90",
            ),
            (
                with("corridor_width_cm = 20"),
                "test.toml: corridor_width_cm: a 20 cm corridor leaves no room for the robot",
            ),
            (
                with("obstacle_cm = 60"),
                "test.toml: obstacle_cm: a 60 cm obstacle in a 100 cm corridor leaves 20 cm",
            ),
            (
                "path = [\"1\", \"2\"]\ncorridor_width_cm = 150\ndrawing = '''\n1S--2\n\n\n3---4\n'''\n"
                    .to_owned(),
                "test.toml: line 7, column 1: corridor too close to the one at line 4, column 1: \
                 at corridor_width_cm 150",
            ),
            (
                with("landmark_near_cm = 200"),
                "test.toml: landmark_near_cm: the near zone (200 cm) must be smaller",
            ),
            (
                with("max_steps = 0"),
                "test.toml: max_steps: must be at least 1",
            ),
            (
                "path = [\"1\", \"7\"]\ndrawing = '''\n1S---2\n'''\n".to_owned(),
                "test.toml: path: landmark 7 is not on the map",
            ),
            (
                "path = [\"1\", \"x\"]\ndrawing = '''\n1S---2\n'''\n".to_owned(),
                "test.toml: path: 'x' is not a landmark ID",
            ),
            (
                SMALL_BODY.replace("\"2\", \"3\"", "\"3\""),
                "test.toml: path: landmarks 1 and 3 are not joined by a corridor",
            ),
            (
                SMALL_BODY.replace("\"1\", \"2\", \"3\"", "\"3\", \"2\""),
                "test.toml: path: the path starts at landmark 3, but the start at line 3, column 2 \
                 of the drawing is on the corridor between 1 and 2",
            ),
            (
                "path = [\"1\", \"2\"]\ndrawing = '''\n1----S----2\n'''\n".to_owned(),
                "test.toml: path: the start is 250 cm from landmark 1",
            ),
            (
                "goal = \"3\"\ndrawing = '''\n1S---2\n\n\n3---4\n'''\n".to_owned(),
                "test.toml: goal: landmark 3 cannot be reached from landmark 1",
            ),
            (
                format!("goal = \"3\"\n{SMALL_BODY}"),
                "test.toml: path: give path or goal, not both",
            ),
            (
                "drawing = '''\n1S---2\n'''\n".to_owned(),
                "test.toml: path: missing",
            ),
            (
                "path = [\"1\"]\n".to_owned(),
                "test.toml: drawing: missing",
            ),
            (
                format!("drawing_file = \"x.map\"\n{SMALL_BODY}"),
                "test.toml: drawing: give drawing or drawing_file, not both",
            ),
            (
                "path = [\"1\"]\ndrawing_file = \"x.map\"\n".to_owned(),
                "test.toml: drawing_file: only a scenario read from a file",
            ),
            (
                "path = [\"1\", \"2\"]\n\ndrawing = '''\n1S-+\n   |\n   2\n'''\n".to_owned(),
                "test.toml: line 4, column 4: corner carries no landmark (write a landmark ID there)",
            ),
            (
                "max_steps = -3\n".to_owned(),
                "test.toml: line 1, column 13: invalid value",
            ),
        ];
        for (source, expected) in cases {
            let message = parse(&source).unwrap_err().to_string();
            assert!(
                message.starts_with(expected),
                "expected {expected:?}\n     got {message:?}\nsource:\n{source}"
            );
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

    #[test]
    fn an_unknown_name_lists_the_builtins() {
        let message = load("no-such-scenario").unwrap_err().to_string();
        assert_eq!(
            message,
            "no built-in scenario and no file named 'no-such-scenario' (built-in: corridor, \
             small, loop, dead-ends, rotated-map)"
        );
    }
}
