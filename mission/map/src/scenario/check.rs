//! A scenario file's TOML turned into a checked [`Scenario`]: the shape serde reads
//! ([`ScenarioFile`], unknown keys refused), and [`from_toml_str`], which makes every check a run
//! would make (the bounds, the rules between values, the drawing, the obstacles, the path, last
//! the simulator's own) and resolves defaults, the drawing file, the listed obstacles and a goal
//! into the scenario.

use super::text::{
    control_character, drawing_line_offset, line_and_column, section_not_a_table, toml_error,
    value_position,
};
use super::{Scenario, ScenarioError, read_drawing};
use crate::bounds::{
    self, Bound, MAP_ROTATION_DEG, MAX_OBSTACLES, OBSTACLE_CM, OFFSET_CM, START_HEADING_DEG,
};
use crate::drawing::{
    CharName, DrawingOptions, MapLayout, NoCell, Obstacle, ObstaclePlace, parse_drawing, quoted,
};
use crate::graph::{GraphMap, MIN_PATH, PathError};
use crate::obstacle::{self, ObstacleError, ObstacleErrorKind};
use crate::params::{BUILT_IN_MODULES, MissionFile, ModulesFile, Parameters};
use composer::ComposerParams;
use driver_sim::{NoiseConfig, Pose, RobotConfig};
use frames::{LandmarkId, MAX_PATH, TickPeriod, wrap_angle};
use nalgebra::Vector2;
use serde::Deserialize;
use std::path::Path;

/// Robot time a run gets when the scenario does not say, s: 12.5 minutes (15,000 steps of 50
/// ms), generous on purpose. A baseline that arrives late is a result to compare (the paper's
/// worst SA trial took 2.4 times PF's mean); one cut off at the limit only says it was slow.
const DEFAULT_RUN_S: u64 = 750;

/// Steps a run gets at `tick` periods when the scenario does not say ([`DEFAULT_RUN_S`]).
pub(super) fn default_max_steps(tick: TickPeriod) -> u64 {
    DEFAULT_RUN_S * 1_000_000_000 / tick.ns()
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
    obstacles: Vec<toml::Spanned<ObstacleFile>>,
    #[serde(default)]
    start: StartFile,
    path: Option<Vec<toml::Spanned<String>>>,
    goal: Option<toml::Spanned<String>>,
    #[serde(default)]
    map_rotation_deg: f64,
    max_steps: Option<u64>,
    #[serde(default)]
    timing: TimingFile,
    #[serde(default)]
    robot: RobotConfig,
    #[serde(default)]
    noise: NoiseConfig,
    #[serde(default)]
    modules: ModulesFile,
    #[serde(default)]
    composer: ComposerParams,
    #[serde(default)]
    mission: MissionFile,
}

/// `[timing]`: the run's clock.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct TimingFile {
    tick_ms: Option<u64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct StartFile {
    heading_deg: Option<f64>,
}

/// One `[[obstacles]]` entry.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObstacleFile {
    line: Option<usize>,
    column: Option<usize>,
    at: Option<String>,
    #[serde(default)]
    offset_cm: [f64; 2],
    size_cm: Option<SizeFile>,
}

/// `size_cm = 20` (a square's side) or `size_cm = [30, 20]` (width east-west, height
/// north-south), cm.
#[derive(Debug)]
struct SizeFile([f64; 2]);

impl<'de> Deserialize<'de> for SizeFile {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = SizeFile;

            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a square's side in cm (20) or [width, height] in cm ([30, 20])")
            }

            fn visit_f64<E: serde::de::Error>(self, side: f64) -> Result<SizeFile, E> {
                Ok(SizeFile([side, side]))
            }

            fn visit_i64<E: serde::de::Error>(self, side: i64) -> Result<SizeFile, E> {
                self.visit_f64(side as f64)
            }

            fn visit_u64<E: serde::de::Error>(self, side: u64) -> Result<SizeFile, E> {
                self.visit_f64(side as f64)
            }

            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<SizeFile, A::Error> {
                let width = seq
                    .next_element::<f64>()?
                    .ok_or_else(|| serde::de::Error::invalid_length(0, &self))?;
                let height = seq
                    .next_element::<f64>()?
                    .ok_or_else(|| serde::de::Error::invalid_length(1, &self))?;
                if seq.next_element::<f64>()?.is_some() {
                    return Err(serde::de::Error::invalid_length(3, &self));
                }
                Ok(SizeFile([width, height]))
            }
        }
        deserializer.deserialize_any(Visitor)
    }
}

/// Places one `[[obstacles]]` entry on the map.
fn listed_obstacle(
    layout: &MapLayout,
    entry: &ObstacleFile,
    place: ObstaclePlace,
) -> Result<Obstacle, ObstacleErrorKind> {
    let base = match (entry.line, entry.column, &entry.at) {
        (Some(line), Some(column), None) => {
            layout
                .cell_centre(line, column)
                .map_err(|no_cell| match no_cell {
                    NoCell::NotARow {
                        first_line,
                        last_line,
                    } => ObstacleErrorKind::NotADrawingRow {
                        line,
                        first_line,
                        last_line,
                    },
                    NoCell::Blank => ObstacleErrorKind::BlankCell { line, column },
                })?
        }
        (None, None, Some(name)) => {
            let id =
                landmark_on_map(name, &layout.graph).map_err(ObstacleErrorKind::BadLandmark)?;
            layout
                .graph
                .node(id)
                .map(|node| node.position)
                .expect("a landmark on the map has a node")
        }
        (Some(_), None, None) | (None, Some(_), None) => {
            return Err(ObstacleErrorKind::HalfACell);
        }
        _ => return Err(ObstacleErrorKind::CellOrLandmark),
    };
    let side = layout.options.obstacle_cm;
    let size = entry.size_cm.as_ref().map_or([side, side], |size| size.0);
    pair_within("size_cm", size, ["the width", "the height"], OBSTACLE_CM)?;
    pair_within("offset_cm", entry.offset_cm, ["x", "y"], OFFSET_CM)?;
    let [width_cm, height_cm] = size;
    let [dx, dy] = entry.offset_cm;
    Ok(Obstacle {
        centre: base + Vector2::new(dx, dy),
        width_cm,
        height_cm,
        place,
    })
}

/// Whether both numbers of a pair lie within `bound`: else `size_cm is [20, 0]: the height must
/// be at least 1 cm`.
fn pair_within(
    key: &str,
    pair: [f64; 2],
    names: [&str; 2],
    bound: Bound,
) -> Result<(), ObstacleErrorKind> {
    for (value, name) in pair.into_iter().zip(names) {
        if let Err(problem) = bound.check(value) {
            // "is 0: it must be at least 1 cm" → "the height must be at least 1 cm".
            let requirement = problem
                .split_once(": it ")
                .map_or(problem.as_str(), |(_, r)| r);
            return Err(ObstacleErrorKind::OutOfBounds(format!(
                "{key} is [{}, {}]: {name} {requirement}",
                bounds::number(pair[0]),
                bounds::number(pair[1])
            )));
        }
    }
    Ok(())
}

/// Parses and checks a scenario's TOML text: every check the simulator and the mission would
/// make, and every bound of [`crate::bounds`], so that a scenario that loads is one that runs.
/// `origin` names it in errors; `base_dir` is where a `drawing_file` is looked for (`None`:
/// inline drawings only). The name is empty when the file gives none.
pub(super) fn from_toml_str(
    source: &str,
    origin: &str,
    base_dir: Option<&Path>,
) -> Result<Scenario, ScenarioError> {
    if let Some(error) = control_character(source, origin) {
        return Err(error);
    }
    if let Some(error) = section_not_a_table(source, origin) {
        return Err(error);
    }
    let file: ScenarioFile =
        toml::from_str(source).map_err(|error| toml_error(source, origin, &error))?;
    // A value at fault, at the line and column where the file writes it (if it does).
    let invalid = |key: &'static str, message: String| ScenarioError::Invalid {
        origin: origin.to_owned(),
        at: value_position(source, key),
        key: key.to_owned(),
        message,
    };
    // The name and description are printed as they are (summaries, `pfnav scenarios`, the
    // record): a control character in them (an escape sequence, a NUL, which TOML lets a string
    // write as `\u001b`) would act on the terminal instead of printing. A description may run
    // over lines and hold tabs.
    for (key, text, allowed) in [
        ("name", file.name.as_deref().unwrap_or(""), &[][..]),
        ("description", file.description.as_str(), &['\n', '\t'][..]),
    ] {
        if let Some(c) = text
            .chars()
            .find(|c| c.is_control() && !allowed.contains(c))
        {
            return Err(invalid(
                key,
                format!(
                    "{key} holds {}, a control character: it is printed as it is, so it must \
                     print as itself",
                    CharName(c)
                ),
            ));
        }
    }
    let refused = |(key, message): bounds::Refusal| invalid(key, message);
    let bounded = |key: &'static str, bound: Bound, value: f64| {
        bound
            .check(value)
            .map_err(|problem| invalid(key, format!("{key} {problem}")))
    };

    let defaults = DrawingOptions::default();
    let options = DrawingOptions {
        cell_cm: file.cell_cm.unwrap_or(defaults.cell_cm),
        corridor_width_cm: file.corridor_width_cm.unwrap_or(defaults.corridor_width_cm),
        obstacle_cm: file.obstacle_cm.unwrap_or(defaults.obstacle_cm),
        landmark_observable_cm: file
            .landmark_observable_cm
            .unwrap_or(defaults.landmark_observable_cm),
        landmark_near_cm: file.landmark_near_cm.unwrap_or(defaults.landmark_near_cm),
    };
    bounds::check_options(&options).map_err(refused)?;
    let robot = file.robot;
    bounds::check_robot(&robot).map_err(refused)?;
    bounds::check_noise(&file.noise).map_err(refused)?;
    // Avoid's body and sensor range are the robot's: a robot drawn bigger, or with shorter PSDs,
    // gets an Avoid that knows it (an Avoid with another radius would steer a body it does not
    // have, and one with a longer range would read "no echo" as an obstacle at the PSD's end).
    let mut modules = file.modules.builtin;
    for (key, set, robot_key, robot_value) in [
        (
            "modules.avoid.robot_radius_cm",
            modules.avoid.robot_radius_cm,
            "robot.radius_cm",
            robot.radius_cm,
        ),
        (
            "modules.avoid.max_range_cm",
            modules.avoid.max_range_cm,
            "robot.psd_max_range_cm",
            robot.psd_max_range_cm,
        ),
    ] {
        if value_position(source, key).is_some() && set != robot_value {
            return Err(invalid(
                key,
                format!(
                    "{key} is {}: Avoid's body and PSD range are the robot's ({robot_key} {} \
                     cm); set {robot_key} instead",
                    bounds::number(set),
                    bounds::number(robot_value)
                ),
            ));
        }
    }
    modules.avoid.robot_radius_cm = robot.radius_cm;
    modules.avoid.max_range_cm = robot.psd_max_range_cm;
    let params = Parameters {
        modules,
        composer: file.composer,
    };
    bounds::check_parameters(&params, &robot).map_err(|refusal| {
        let at = refusal
            .keys
            .iter()
            .find_map(|key| value_position(source, key));
        ScenarioError::Invalid {
            origin: origin.to_owned(),
            at,
            key: refusal.keys.into_iter().next().unwrap_or_default(),
            message: refusal.message,
        }
    })?;
    let mission_refused =
        |(offset, key, message): crate::params::MissionRefusal| ScenarioError::Invalid {
            origin: origin.to_owned(),
            at: offset.map(|offset| line_and_column(source, offset)),
            key,
            message,
        };
    let mut module_sets = file
        .mission
        .resolve(|offset| line_and_column(source, offset))
        .map_err(mission_refused)?;
    file.modules
        .attach(&mut module_sets)
        .map_err(mission_refused)?;
    // The parameters of the modules of the user's own are bounded by their units too, at their
    // place in `[modules.<name>]`, else at the module's name (inline `params`).
    for decl in &module_sets.modules {
        if BUILT_IN_MODULES.iter().any(|(name, _)| *name == decl.name) {
            continue;
        }
        let section = format!("modules.{}", decl.name);
        bounds::check_by_unit(&section, &decl.params).map_err(|refusal| {
            let key = refusal.keys.into_iter().next().unwrap_or_default();
            ScenarioError::Invalid {
                origin: origin.to_owned(),
                at: value_position(source, &key).or(decl.at),
                key,
                message: refusal.message,
            }
        })?;
    }
    let diameter = 2.0 * robot.radius_cm;
    if options.corridor_width_cm <= diameter {
        return Err(invalid(
            "corridor_width_cm",
            format!(
                "corridor_width_cm is {}: a corridor must be wider than the robot ({} cm across, \
                 robot.radius_cm {} cm)",
                bounds::number(options.corridor_width_cm),
                bounds::number(diameter),
                bounds::number(robot.radius_cm)
            ),
        ));
    }
    let map_rotation_deg = bounded("map_rotation_deg", MAP_ROTATION_DEG, file.map_rotation_deg)?;
    let heading_deg = file
        .start
        .heading_deg
        .map(|degrees| bounded("start.heading_deg", START_HEADING_DEG, degrees))
        .transpose()?;
    let tick_period = match file.timing.tick_ms {
        None => TickPeriod::DEFAULT,
        Some(ms) => TickPeriod::from_ms(ms).ok_or_else(|| {
            invalid(
                "timing.tick_ms",
                format!(
                    "timing.tick_ms is {ms}: it must be {} to {} ms",
                    bounds::TICK_MS.start(),
                    bounds::TICK_MS.end()
                ),
            )
        })?,
    };
    let max_steps = file
        .max_steps
        .unwrap_or_else(|| default_max_steps(tick_period));
    let steps = bounds::max_steps(tick_period);
    if !steps.contains(&max_steps) {
        return Err(invalid(
            "max_steps",
            format!(
                "max_steps is {max_steps}: it must be {} to {} (an hour of {tick_period} steps)",
                steps.start(),
                steps.end()
            ),
        ));
    }

    // The file that holds the drawing: this one, or the drawing file. Lines in the layout are
    // that file's.
    let mut drawing_origin = origin.to_owned();
    let mut layout = match (&file.drawing, &file.drawing_file) {
        (Some(drawing), None) => {
            // Lines of the scenario file before the drawing's first line.
            let line_offset = drawing_line_offset(source, drawing.span().start);
            let mut layout = parse_drawing(drawing.get_ref(), &options).map_err(|error| {
                ScenarioError::Drawing {
                    origin: origin.to_owned(),
                    error: error.shifted(line_offset),
                }
            })?;
            layout.shift_lines(line_offset);
            layout
        }
        (None, Some(relative)) => {
            let Some(base_dir) = base_dir else {
                return Err(invalid(
                    "drawing_file",
                    "drawing_file: only a scenario read from a file can name a drawing file; \
                     inline the drawing with drawing = '''...'''"
                        .to_owned(),
                ));
            };
            let path = base_dir.join(relative);
            drawing_origin = path.display().to_string();
            // A file that cannot be read at all is the scenario's fault, at its drawing_file;
            // a fault inside the drawing file is named at its own line.
            read_drawing(&path, &options).map_err(|error| match error {
                ScenarioError::Read { path, error } => invalid(
                    "drawing_file",
                    format!("drawing_file: cannot read {path}: {error}"),
                ),
                ScenarioError::TooLarge { .. } => {
                    invalid("drawing_file", format!("drawing_file: {error}"))
                }
                other => other,
            })?
        }
        (Some(_), Some(_)) => {
            return Err(invalid(
                "drawing",
                "drawing: give drawing or drawing_file, not both".to_owned(),
            ));
        }
        (None, None) => {
            return Err(invalid(
                "drawing",
                "drawing: missing: give the map as drawing = '''...''' or drawing_file = \"...\""
                    .to_owned(),
            ));
        }
    };

    let drawn = layout.obstacles.len();
    for (index, entry) in file.obstacles.iter().enumerate() {
        let place = ObstaclePlace::Listed {
            entry: index + 1,
            line: line_and_column(source, entry.span().start).0,
        };
        let fail = |kind| ScenarioError::Obstacle {
            origin: origin.to_owned(),
            error: ObstacleError { place, kind },
        };
        if drawn + index >= MAX_OBSTACLES {
            return Err(fail(ObstacleErrorKind::TooMany));
        }
        let obstacle = listed_obstacle(&layout, entry.get_ref(), place).map_err(fail)?;
        layout.add_obstacle(obstacle);
    }
    obstacle::check(&layout, robot.radius_cm).map_err(|error| ScenarioError::Obstacle {
        origin: match error.place {
            ObstaclePlace::Drawn { .. } => drawing_origin.clone(),
            ObstaclePlace::Listed { .. } => origin.to_owned(),
        },
        error,
    })?;

    let graph = &layout.graph;
    // A landmark name at its place in the file.
    let at = |name: &toml::Spanned<String>| Some(line_and_column(source, name.span().start));
    let name_on_map = |key: &'static str, name: &toml::Spanned<String>| {
        landmark_on_map(name.get_ref(), graph).map_err(|message| ScenarioError::Invalid {
            origin: origin.to_owned(),
            at: at(name),
            key: key.to_owned(),
            message: format!("{key}: {message}"),
        })
    };
    let path = match (&file.path, &file.goal) {
        (Some(names), None) => {
            let path = names
                .iter()
                .map(|name| name_on_map("path", name))
                .collect::<Result<Vec<_>, _>>()?;
            graph.check_path(&path).map_err(|error| match error {
                PathError::TooShort(count) => invalid(
                    "path",
                    format!(
                        "path: has {count} landmark{}; a run needs at least {MIN_PATH} (where the \
                         mission starts and where it goes)",
                        if count == 1 { "" } else { "s" }
                    ),
                ),
                PathError::TooLong(count) => invalid(
                    "path",
                    format!("path: has {count} landmarks; a run carries at most {MAX_PATH}"),
                ),
                PathError::NotAdjacent { index, from, to } => ScenarioError::Invalid {
                    origin: origin.to_owned(),
                    at: at(&names[index]),
                    key: "path".to_owned(),
                    message: format!(
                        "path: landmarks {from} and {to} are not joined by a corridor"
                    ),
                },
            })?;
            path
        }
        (None, Some(goal_name)) => {
            let goal = name_on_map("goal", goal_name)?;
            let nearest = layout.start.between[0].0;
            let path = graph.shortest_path(nearest, goal).ok_or_else(|| {
                invalid(
                    "goal",
                    format!(
                        "goal: landmark {goal} cannot be reached from landmark {nearest}, the \
                         landmark nearest the start"
                    ),
                )
            })?;
            graph.check_path(&path).map_err(|error| {
                invalid(
                    "goal",
                    match error {
                        PathError::TooShort(_) => format!(
                            "goal: landmark {goal} is the landmark nearest the start, where the \
                             mission begins: name another, or give the path"
                        ),
                        PathError::TooLong(count) => format!(
                            "goal: the shortest path from landmark {nearest} to {goal} has \
                             {count} landmarks; a run carries at most {MAX_PATH}"
                        ),
                        PathError::NotAdjacent { .. } => {
                            format!("goal: the planned path {error}")
                        }
                    },
                )
            })?;
            path
        }
        (Some(_), Some(_)) => {
            return Err(invalid(
                "path",
                "path: give path or goal, not both".to_owned(),
            ));
        }
        (None, None) => {
            return Err(invalid(
                "path",
                "path: missing: give path = [\"1\", \"2\", ...] or goal = \"7\"".to_owned(),
            ));
        }
    };

    let first = path[0];
    let start = &layout.start;
    let Some(&(_, distance)) = start.between.iter().find(|(id, _)| *id == first) else {
        return Err(invalid(
            "path",
            format!(
                "path: the path starts at landmark {first}, but the start at line {}, column {} \
                 of the drawing is on the corridor between {} and {}: begin the path at one of \
                 them",
                start.line, start.column, start.between[0].0, start.between[1].0
            ),
        ));
    };
    if distance > options.landmark_observable_cm {
        return Err(invalid(
            "path",
            format!(
                "path: the start is {} cm from landmark {first}, where the path begins, beyond \
                 landmark_observable_cm ({} cm): draw the start nearer to it",
                bounds::number(distance),
                bounds::number(options.landmark_observable_cm)
            ),
        ));
    }

    let heading_rad = match heading_deg {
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

    let map_rotation_rad = map_rotation_deg.to_radians();
    let scenario = Scenario {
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
        params,
        max_steps,
        tick_period,
        module_sets,
        layout,
    };
    // The simulator's own checks, on the scenario as a run builds it (they do not depend on the
    // seed): every check above is meant to refuse first, with a better message.
    scenario.plant(0).map_err(|error| ScenarioError::Plant {
        origin: origin.to_owned(),
        error,
    })?;
    Ok(scenario)
}

/// Parses a landmark's name (one character, 0-9 or A-Z except S; lowercase is read as
/// capitals) and checks it is on the map.
fn landmark_on_map(text: &str, graph: &GraphMap) -> Result<LandmarkId, String> {
    let mut chars = text.trim().chars();
    let id = match (chars.next(), chars.next()) {
        (Some(c), None) if !c.eq_ignore_ascii_case(&'S') => {
            LandmarkId::from_name(c.to_ascii_uppercase())
        }
        _ => None,
    };
    let Some(id) = id else {
        return Err(format!(
            "{} is not a landmark name (one character: 0-9, or A-Z except S)",
            quoted(text)
        ));
    };
    if graph.contains(id) {
        Ok(id)
    } else {
        Err(format!("landmark {id} is not on the map"))
    }
}
