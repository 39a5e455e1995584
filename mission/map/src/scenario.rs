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
//! max_steps = 15000                   # steps of 50 ms before a run gives up (default 15000)
//!                                     #   [1-72000, an hour]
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
//! [modules.mapnavi]                   # modules::MapNaviConfig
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

use crate::bounds::{
    self, Bound, MAP_ROTATION_DEG, MAX_FILE_BYTES, MAX_OBSTACLES, MAX_STEPS, OBSTACLE_CM,
    OFFSET_CM, START_HEADING_DEG,
};
use crate::drawing::{
    CharName, DrawingError, DrawingOptions, MapLayout, NoCell, Obstacle, ObstaclePlace,
    parse_drawing, quoted,
};
use crate::graph::{GraphMap, MIN_PATH, PathError};
use crate::obstacle::{self, ObstacleError, ObstacleErrorKind};
use crate::params::{MissionFile, ModuleParams, ModuleSets, Parameters};
use composer::ComposerParams;
use driver_sim::{NoiseConfig, PlantError, Pose, RobotConfig};
use frames::{LandmarkId, MAX_PATH, wrap_angle};
use nalgebra::Vector2;
use serde::Deserialize;
use std::io::Read;
use std::path::Path;

/// Steps (of 50 ms) a run gets when the scenario does not say: 12.5 minutes of robot time,
/// generous on purpose. A baseline that arrives late is a result to compare (the paper's worst
/// SA trial took 2.4 times PF's mean); one cut off at the limit only says it was slow.
pub(crate) const DEFAULT_MAX_STEPS: u64 = 15_000;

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
    BuiltinScenario {
        name: "slalom",
        description: "a 10 m corridor with six obstacles alternately north and south of its \
                      centre line; the robot weaves past them, then turns south",
        source: include_str!("../scenarios/slalom.toml"),
    },
    BuiltinScenario {
        name: "serpentine",
        description: "a 31 m serpentine of nine 90° turns, left and right in turn, with a block \
                      on the centre line of one leg",
        source: include_str!("../scenarios/serpentine.toml"),
    },
    BuiltinScenario {
        name: "t-junctions",
        description: "a ladder of T-junctions: the route turns right, left, left, right, at each \
                      T away from an open corridor, past a block before the last T",
        source: include_str!("../scenarios/t-junctions.toml"),
    },
    BuiltinScenario {
        name: "campus",
        description: "24 landmarks named 0-9 and A-N on a grid of streets and lanes; the route \
                      is planned across it",
        source: include_str!("../scenarios/campus.toml"),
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
    /// The modules' and the composer's parameters (`[modules.*]`, `[composer]`), checked.
    pub params: Parameters,
    /// Steps (of 50 ms) before a run gives up.
    pub max_steps: u64,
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
    }
}

/// Why a scenario could not be loaded. Every variant names the file; most the line too.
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
    /// A file is larger than [`MAX_FILE_BYTES`]; it is refused before it is read.
    #[error(
        "{path}: the file has {}: a scenario or drawing file is at most {MAX_FILE_BYTES} bytes \
         (1 MiB)",
        match .bytes { Some(bytes) => format!("{bytes} bytes"), None => "more".to_owned() }
    )]
    TooLarge {
        /// The file.
        path: String,
        /// Its size, when it was known before reading (not for a pipe or a device).
        bytes: Option<u64>,
    },
    /// A file is not UTF-8 text.
    #[error(
        "{path}: line {line}, column {column}: byte 0x{byte:02X} is not UTF-8 text: save the \
         file as UTF-8"
    )]
    NotUtf8 {
        /// The file.
        path: String,
        /// 1-based line of the first bad byte.
        line: usize,
        /// 1-based column (in characters) of the first bad byte.
        column: usize,
        /// The byte.
        byte: u8,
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
    /// A value is impossible, or outside its bound ([`crate::bounds`]).
    #[error("{origin}: {}{message}", Located(*.at))]
    Invalid {
        /// The file.
        origin: String,
        /// 1-based line and column of the value, when the file writes it (a default, or a
        /// rule between values, has none).
        at: Option<(usize, usize)>,
        /// The key at fault, dotted (`noise.psd_sd_cm`, `modules.avoid.reaction_cm`).
        key: String,
        /// What is wrong, naming the key: `noise.psd_sd_cm is 1e300: it must be at most 50 cm`.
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
    /// An obstacle, drawn or listed, cannot stand where it is given, or closes the way.
    #[error("{origin}: {error}")]
    Obstacle {
        /// The file that gives the obstacle: the drawing's for a drawn one.
        origin: String,
        /// The error, with the obstacle's line (and column, or `[[obstacles]]` entry).
        error: ObstacleError,
    },
    /// The simulator refuses what every check above accepted. The checks are meant to refuse
    /// everything the simulator would, so this says a check is missing.
    #[error("{origin}: the simulator refuses the scenario: {error}")]
    Plant {
        /// The file.
        origin: String,
        /// The simulator's reason.
        error: PlantError,
    },
}

/// `line 3, column 7: ` before a message, or nothing.
struct Located(Option<(usize, usize)>);

impl std::fmt::Display for Located {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.0 {
            Some((line, column)) => write!(f, "line {line}, column {column}: "),
            None => Ok(()),
        }
    }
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
    robot: RobotConfig,
    #[serde(default)]
    noise: NoiseConfig,
    #[serde(default)]
    modules: ModuleParams,
    #[serde(default)]
    composer: ComposerParams,
    #[serde(default)]
    mission: MissionFile,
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

/// Parses and checks a scenario's TOML text: every check the simulator and the mission would
/// make, and every bound of [`crate::bounds`], so that a scenario that loads is one that runs.
/// `origin` names it in errors; `base_dir` is where a `drawing_file` is looked for (`None`:
/// inline drawings only). The name is empty when the file gives none.
pub(crate) fn from_toml_str(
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
    let mut modules = file.modules;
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
    let module_sets = file
        .mission
        .resolve(|offset| line_and_column(source, offset))
        .map_err(|(offset, key, message)| ScenarioError::Invalid {
            origin: origin.to_owned(),
            at: offset.map(|offset| line_and_column(source, offset)),
            key,
            message,
        })?;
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
    let max_steps = file.max_steps.unwrap_or(DEFAULT_MAX_STEPS);
    if !MAX_STEPS.contains(&max_steps) {
        return Err(invalid(
            "max_steps",
            format!(
                "max_steps is {max_steps}: it must be {} to {} (an hour of 50 ms steps)",
                MAX_STEPS.start(),
                MAX_STEPS.end()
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

/// The sections a scenario writes as one table each (`[robot]`), dotted.
const TABLE_KEYS: [&str; 10] = [
    "start",
    "robot",
    "noise",
    "modules",
    "modules.avoid",
    "modules.compass",
    "modules.mapnavi",
    "composer",
    "mission",
    "mission.active",
];

/// The names `composer.mean` takes, for the message of a value of another type (the TOML
/// deserializer of an enumeration only says "wanted string or table").
const MEAN_NAMES: &str = "\"linear\" or \"circular\"";

/// A control character TOML allows nowhere in a file, not in a string nor in a comment (every
/// one but tab, and a carriage return that ends a line), refused at its line and column with
/// the key whose value holds it. The TOML parser's own message ("invalid multi-line literal
/// string", "invalid basic string") says neither which character nor which key.
fn control_character(source: &str, origin: &str) -> Option<ScenarioError> {
    let bytes = source.as_bytes();
    let forbidden = |(i, c): &(usize, char)| match *c {
        '\t' | '\n' => false,
        '\r' => bytes.get(i + 1) != Some(&b'\n'),
        c => c < ' ' || c == '\u{7f}',
    };
    let (offset, c) = source.char_indices().find(forbidden)?;
    // Each such character is one byte: with spaces in their place the text keeps its offsets
    // and parses (if nothing else is wrong), so the key at the offset can be found.
    let blanked: String = source
        .char_indices()
        .map(|ic| if forbidden(&ic) { ' ' } else { ic.1 })
        .collect();
    let key = key_at(&blanked, offset).map(|(key, _)| key);
    let rule = "a control character: TOML allows none in a file but tab, not even in a string \
                or a comment (delete it)";
    Some(ScenarioError::Invalid {
        origin: origin.to_owned(),
        at: Some(line_and_column(source, offset)),
        key: key.clone().unwrap_or_default(),
        message: match key {
            Some(key) => format!("{key} holds {}, {rule}", CharName(c)),
            None => format!("{} is {rule}", CharName(c)),
        },
    })
}

/// A section ([`TABLE_KEYS`]) written as something else than one table, at its value. Refused
/// before the sections are read: serde reads a struct from an array too, field by field in
/// order (`noise = [1, 2]` would set `psd_sd_cm` and `compass_sd_deg`), and for other values
/// says only what the first field wanted (`[[robot]]`: "invalid type: map, expected f64").
fn section_not_a_table(source: &str, origin: &str) -> Option<ScenarioError> {
    let document = toml::de::DeTable::parse(source).ok()?;
    TABLE_KEYS.iter().find_map(|&key| {
        let mut table = document.get_ref();
        let mut parts = key.split('.').peekable();
        while let Some(part) = parts.next() {
            let (_, value) = table
                .iter()
                .find(|(name, _)| name.get_ref().as_ref() == part)?;
            match value.get_ref() {
                toml::de::DeValue::Table(inner) => table = inner,
                other if parts.peek().is_none() => {
                    return Some(ScenarioError::Invalid {
                        origin: origin.to_owned(),
                        at: Some(line_and_column(source, value.span().start)),
                        key: key.to_owned(),
                        message: format!(
                            "{key} is {}: it must be one table, written [{key}] with its keys on \
                             the lines below it",
                            value_kind(other)
                        ),
                    });
                }
                // A parent that is not a table is reported as its own key.
                _ => return None,
            }
        }
        None
    })
}

/// A TOML syntax or type error, at its line and column, naming the key it is about when the
/// text parses far enough to tell: `composer.mean is an integer: expected "linear" or
/// "circular"`, `modules.avoid.reaction_cm: invalid type: ...`.
fn toml_error(source: &str, origin: &str, error: &toml::de::Error) -> ScenarioError {
    let offset = error.span().map(|span| span.start);
    let (line, column) = offset.map_or((1, 1), |offset| line_and_column(source, offset));
    let message = error.message().trim_end();
    let message = match offset.and_then(|offset| key_at(source, offset)) {
        None => message.to_owned(),
        Some((key, kind)) => {
            if message.starts_with("unknown field") {
                // The key is the stranger; the table it stands in is what the message lists.
                match key.rsplit_once('.') {
                    Some((table, _)) => format!("{table}: {message}"),
                    None => message.to_owned(),
                }
            } else if message == "wanted string or table" {
                let expected = if key == "composer.mean" {
                    MEAN_NAMES
                } else {
                    "a string"
                };
                format!("{key} is {kind}: expected {expected}")
            } else {
                format!("{key}: {message}")
            }
        }
    };
    ScenarioError::Toml {
        origin: origin.to_owned(),
        line,
        column,
        message,
    }
}

/// The dotted key (`modules.avoid.reaction_cm`; an array's entries add no index) whose name or
/// value spans byte `offset` of `source`, the innermost one, and what kind of value it has
/// (`an integer`, `a table`, ...); `None` when the text does not parse or no key spans it.
fn key_at(source: &str, offset: usize) -> Option<(String, &'static str)> {
    let document = toml::de::DeTable::parse(source).ok()?;
    let mut found = None;
    find_key(document.get_ref(), offset, "", &mut found);
    found
}

/// What kind of value `value` is, as a message says it: `an integer`, `an array of tables`.
fn value_kind(value: &toml::de::DeValue<'_>) -> &'static str {
    use toml::de::DeValue;
    match value {
        DeValue::String(_) => "a string",
        DeValue::Integer(_) => "an integer",
        DeValue::Float(_) => "a float",
        DeValue::Boolean(_) => "a boolean",
        DeValue::Datetime(_) => "a date or time",
        DeValue::Table(_) => "a table",
        DeValue::Array(items)
            if !items.is_empty()
                && items
                    .iter()
                    .all(|item| matches!(item.get_ref(), DeValue::Table(_))) =>
        {
            "an array of tables"
        }
        DeValue::Array(_) => "an array",
    }
}

/// [`key_at`] within `table`, whose keys are under `prefix`.
fn find_key(
    table: &toml::de::DeTable<'_>,
    offset: usize,
    prefix: &str,
    found: &mut Option<(String, &'static str)>,
) {
    use toml::de::DeValue;
    let spans = |span: std::ops::Range<usize>| {
        span.start <= offset && offset < span.end.max(span.start + 1)
    };
    for (key, value) in table {
        let name = key.get_ref().as_ref();
        let dotted = if prefix.is_empty() {
            name.to_owned()
        } else {
            format!("{prefix}.{name}")
        };
        if spans(key.span()) || spans(value.span()) {
            *found = Some((dotted.clone(), value_kind(value.get_ref())));
        }
        match value.get_ref() {
            DeValue::Table(inner) => find_key(inner, offset, &dotted, found),
            DeValue::Array(items) => {
                for item in items {
                    if let DeValue::Table(inner) = item.get_ref() {
                        find_key(inner, offset, &dotted, found);
                    }
                }
            }
            _ => {}
        }
    }
}

/// 1-based line and column of the value of `key` (dotted: `noise.psd_sd_cm`) where `source`
/// writes it; `None` when it does not (a default) or cannot be parsed.
fn value_position(source: &str, key: &str) -> Option<(usize, usize)> {
    let document = toml::de::DeTable::parse(source).ok()?;
    let mut table = document.get_ref();
    let mut parts = key.split('.').peekable();
    while let Some(part) = parts.next() {
        let (_, value) = table
            .iter()
            .find(|(name, _)| name.get_ref().as_ref() == part)?;
        if parts.peek().is_none() {
            return Some(line_and_column(source, value.span().start));
        }
        match value.get_ref() {
            toml::de::DeValue::Table(inner) => table = inner,
            _ => return None,
        }
    }
    None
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

/// 1-based line and column (in characters) of a byte offset (moved back to the start of the
/// character it falls in).
fn line_and_column(source: &str, offset: usize) -> (usize, usize) {
    let mut end = offset.min(source.len());
    while !source.is_char_boundary(end) {
        end -= 1;
    }
    let before = &source[..end];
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
    let rest = source.get(value_start.min(source.len())..).unwrap_or("");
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
                "test.toml: line 8, column 10: modules: unknown field `avoidance`, expected one of \
                 `avoid`, `compass`, `mapnavi`",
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
                 `start`, `path`, `goal`, `map_rotation_deg`, `max_steps`, `robot`, `noise`, \
                 `modules`, `composer`, `mission`",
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
                format!("{avoid_mapnavi}[[mission.modules]]\nname = \"x\"\nslot = 8\n"),
                "test.toml: line 14, column 8: mission.modules.slot: slot 8 of module \"x\" is \
                 not 3 to 7: a run has 8 module slots and 0-2 are the built-in modules'",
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
                 `slot`, 3 to 7 (0-2 are the built-in modules')",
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
