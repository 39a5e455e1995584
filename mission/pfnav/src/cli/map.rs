//! `pfnav map check`, `pfnav map render`, `pfnav map random` and `pfnav scenarios`: validate a
//! map drawing or a scenario and show its graph map, draw it as SVG, make a random corridor
//! world, list the built-in scenarios.

use anyhow::Context;
use map::drawing::{DrawingOptions, MapLayout};
use map::obstacle;
use map::render::{self, Overlays};
use map::scenario::{self, Scenario, ScenarioError};
use serde_json::json;
use std::fmt::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// `pfnav map` subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum MapCommand {
    /// Validate a map drawing or scenario; print its landmarks, arcs and walls.
    ///
    /// Prints each landmark (position in cm, neighbours), each arc (from → to, map direction as a
    /// compass bearing in degrees, east = 90°, length in cm), each obstacle (where it was given,
    /// its block, the gaps beside it), the wall count, the start and, for a scenario, the landmark
    /// path and the parameters a run uses (every key of `[modules.avoid]`, `[modules.compass]`,
    /// `[modules.mapnavi]` and `[composer]`, those not at their default marked). Exits 0 when
    /// valid; when not, prints the error (file, line and column or
    /// `[[obstacles]]` entry, what is wrong) and exits 1. Every obstacle must leave a way past it
    /// at least 1.5 robot diameters wide (36 cm for the default robot of 12 cm radius). A
    /// scenario is checked exactly as `pfnav run` checks it (robot, noise, sizes, path, the
    /// simulator's own checks), every number against its physical bound: what it calls valid,
    /// runs.
    Check(CheckArgs),
    /// Draw a map drawing or scenario as an SVG picture.
    ///
    /// Shows free space, walls, obstacles, landmarks with their IDs, observable areas (shaded
    /// circles) and near zones, the graph's arcs (dashed), the scenario's path (shaded) and the
    /// start (a triangle pointing along its heading). North is up.
    Render(RenderArgs),
    /// Make a random corridor world nobody drew, as a scenario file.
    ///
    /// A grid of 3-5 × 3-5 landmarks 4-10 cells apart, joined by corridors (a random spanning
    /// tree plus some more), one corridor width of 80-120 cm, 0-3 blocks that leave at least
    /// 40 cm on each side, the start beside a landmark and the goal far from it. The same seed
    /// gives the same world. With --noisy the map is turned up to ±10° against the world and the
    /// sensors, wheels and start are noisier than the default; without it the map is true and
    /// the noise the default. The TOML goes to stdout, or to --out (then a line on stdout says
    /// what was drawn); the file's header says how it was made.
    Random(RandomArgs),
}

/// Arguments of `pfnav map check`.
#[derive(Debug, clap::Args)]
#[command(after_help = "Example: pfnav map check my-world.toml")]
pub struct CheckArgs {
    /// A built-in scenario name (see `pfnav scenarios`), a scenario file (.toml) or a plain
    /// drawing file (any other name, e.g. .txt or .map; read with the default sizes: 50 cm
    /// cells, 100 cm corridors, 20 cm obstacles, and checked for the default robot of 12 cm
    /// radius).
    #[arg(value_name = "SCENARIO_OR_DRAWING")]
    pub source: String,
    /// Print JSON (keys: valid, source, nodes, arcs, walls, ...) instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `pfnav map render`.
#[derive(Debug, clap::Args)]
#[command(after_help = "Example: pfnav map render corridor --svg corridor.svg")]
pub struct RenderArgs {
    /// A built-in scenario name, a scenario file (.toml) or a plain drawing file.
    #[arg(value_name = "SCENARIO_OR_DRAWING")]
    pub source: String,
    /// Where to write the SVG.
    #[arg(long, value_name = "FILE")]
    pub svg: PathBuf,
}

/// Arguments of `pfnav map random`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Example: pfnav map random --seed 7 --noisy --out world.toml, then pfnav run world.toml"
)]
pub struct RandomArgs {
    /// The seed of the world.
    #[arg(long)]
    pub seed: u64,
    /// Turn the map against the world and make the sensors, wheels and start noisier.
    #[arg(long)]
    pub noisy: bool,
    /// Where to write the scenario (default: stdout).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// Arguments of `pfnav scenarios`.
#[derive(Debug, clap::Args)]
#[command(after_help = "Example: pfnav scenarios, then pfnav run NAME")]
pub struct ScenariosArgs {
    /// Print each scenario's drawing under its description.
    #[arg(long)]
    pub drawings: bool,
}

/// Runs a `pfnav map` subcommand.
pub fn run(command: MapCommand) -> anyhow::Result<ExitCode> {
    match command {
        MapCommand::Check(args) => {
            let loaded = load_source(&args.source);
            match (loaded, args.json) {
                (Ok(loaded), false) => print!("{}", check_report(&loaded)),
                (Ok(loaded), true) => println!("{:#}", check_json(&loaded)),
                (Err(error), false) => {
                    eprintln!("pfnav: error: {error}");
                    return Ok(ExitCode::from(1));
                }
                (Err(error), true) => {
                    let report = json!({
                        "valid": false,
                        "source": args.source,
                        "error": error.to_string(),
                    });
                    println!("{report:#}");
                    return Ok(ExitCode::from(1));
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        MapCommand::Render(args) => {
            let inputs = super::output::scenario_files(&args.source);
            let inputs: Vec<(&str, &Path)> =
                inputs.iter().map(|p| ("the map", p.as_path())).collect();
            super::output::refuse_inputs("render", &inputs, &[("--svg", &args.svg)])?;
            let loaded = load_source(&args.source)?;
            let picture = render::svg(loaded.layout(), &overlays(&loaded));
            super::output::write(&args.svg, picture.as_bytes())?;
            let layout = loaded.layout();
            println!(
                "wrote {}: {} landmarks, {} arcs, {} walls",
                args.svg.display(),
                layout.graph.nodes().len(),
                layout.graph.arcs().len(),
                layout.world.walls.len()
            );
            Ok(ExitCode::SUCCESS)
        }
        MapCommand::Random(args) => {
            let world = map::random::generate(args.seed, args.noisy)
                .context("the random world was refused")?;
            match &args.out {
                None => print!("{}", world.toml),
                Some(out) => {
                    super::output::write(out, world.toml.as_bytes())?;
                    println!("wrote {}: {}", out.display(), world.choices);
                }
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// Runs `pfnav scenarios`.
pub fn scenarios(args: ScenariosArgs) -> anyhow::Result<ExitCode> {
    print!("{}", scenarios_report(args.drawings));
    Ok(ExitCode::SUCCESS)
}

/// What `map check` and `map render` read.
#[derive(Debug)]
enum Loaded {
    /// A scenario (built-in or file).
    Scenario(Box<Scenario>),
    /// A plain drawing file.
    Drawing {
        /// The file.
        origin: String,
        /// Its layout at the default sizes.
        layout: Box<MapLayout>,
    },
}

impl Loaded {
    fn layout(&self) -> &MapLayout {
        match self {
            Loaded::Scenario(scenario) => &scenario.layout,
            Loaded::Drawing { layout, .. } => layout,
        }
    }

    fn origin(&self) -> &str {
        match self {
            Loaded::Scenario(scenario) => &scenario.origin,
            Loaded::Drawing { origin, .. } => origin,
        }
    }

    /// The robot's radius the obstacles were checked for, cm.
    fn robot_radius_cm(&self) -> f64 {
        match self {
            Loaded::Scenario(scenario) => scenario.robot.radius_cm,
            Loaded::Drawing { .. } => driver_sim::RobotConfig::default().radius_cm,
        }
    }
}

/// A built-in name or a `.toml` file is a scenario; any other existing file is a drawing.
fn load_source(source: &str) -> Result<Loaded, ScenarioError> {
    let path = Path::new(source);
    let is_toml = path
        .extension()
        .is_some_and(|extension| extension.eq_ignore_ascii_case("toml"));
    if scenario::find_builtin(source).is_some() || is_toml || !path.is_file() {
        return scenario::load(source).map(|s| Loaded::Scenario(Box::new(s)));
    }
    let layout = scenario::load_drawing(path, &DrawingOptions::default())?;
    Ok(Loaded::Drawing {
        origin: source.to_owned(),
        layout: Box::new(layout),
    })
}

fn overlays(loaded: &Loaded) -> Overlays {
    match loaded {
        Loaded::Scenario(scenario) => Overlays {
            title: Some(format!("{}: {}", scenario.name, path_text(&scenario.path))),
            start: Some(scenario.start),
            path: scenario.path.clone(),
            trajectories: Vec::new(),
        },
        Loaded::Drawing { origin, .. } => Overlays {
            title: Some(origin.clone()),
            ..Overlays::default()
        },
    }
}

/// A compass bearing in radians as degrees in [0, 360).
fn degrees(bearing_rad: f64) -> f64 {
    let degrees = bearing_rad.to_degrees().rem_euclid(360.0);
    // Round away float dust so that 90° prints as 90.0, and 359.99999 as 0.0.
    let rounded = (degrees * 1e6).round() / 1e6;
    if rounded >= 360.0 { 0.0 } else { rounded }
}

fn path_text(path: &[frames::LandmarkId]) -> String {
    path.iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join(" → ")
}

/// The text `map check` prints for a valid source.
fn check_report(loaded: &Loaded) -> String {
    let layout = loaded.layout();
    let graph = &layout.graph;
    let options = &layout.options;
    let mut out = String::new();
    let _ = writeln!(out, "{}: valid", loaded.origin());
    if let Loaded::Scenario(scenario) = loaded
        && !scenario.description.is_empty()
    {
        let _ = writeln!(out, "  {}", scenario.description);
    }
    let _ = writeln!(
        out,
        "  drawing {} × {} cells of {} cm; corridors {} cm wide; drawn obstacles {} cm",
        layout.columns,
        layout.rows,
        options.cell_cm,
        options.corridor_width_cm,
        options.obstacle_cm
    );
    let _ = writeln!(
        out,
        "  {} landmarks (observable within {} cm, near within {} cm), {} arcs, {} walls, {} obstacles",
        graph.nodes().len(),
        options.landmark_observable_cm,
        options.landmark_near_cm,
        graph.arcs().len(),
        layout.world.walls.len(),
        layout.obstacles.len()
    );
    let start = &layout.start;
    let heading = match loaded {
        Loaded::Scenario(scenario) => Some(scenario.start.heading_rad),
        Loaded::Drawing { .. } => start.heading_rad,
    };
    let _ = writeln!(
        out,
        "  start at ({}, {}) cm, heading {}, between {} ({} cm) and {} ({} cm)",
        start.position.x,
        start.position.y,
        heading.map_or("not drawn".to_owned(), |h| format!("{}°", degrees(h))),
        start.between[0].0,
        start.between[0].1,
        start.between[1].0,
        start.between[1].1
    );
    out.push_str("landmarks:\n  id      x_cm     y_cm  neighbours\n");
    for node in graph.nodes() {
        let neighbours: Vec<String> = graph
            .neighbours(node.id)
            .iter()
            .map(ToString::to_string)
            .collect();
        let _ = writeln!(
            out,
            "  {:<3} {:>8.0} {:>8.0}  {}",
            node.id.to_string(),
            node.position.x,
            node.position.y,
            neighbours.join(" ")
        );
    }
    out.push_str("arcs (map direction as a compass bearing, east = 90°):\n");
    for arc in graph.arcs() {
        let _ = writeln!(
            out,
            "  {} → {}  {:>6.1}°  {:>6.0} cm",
            arc.from,
            arc.to,
            degrees(arc.heading_rad),
            arc.length_cm
        );
    }
    if !layout.obstacles.is_empty() {
        let _ = writeln!(
            out,
            "obstacles (gaps beside each; the robot, {} cm across, needs {} cm):",
            2.0 * loaded.robot_radius_cm(),
            obstacle::minimum_gap_cm(loaded.robot_radius_cm())
        );
        let places: Vec<String> = layout
            .obstacles
            .iter()
            .map(|o| o.place.to_string())
            .collect();
        let width = places.iter().map(|p| p.chars().count()).max().unwrap_or(0);
        for ((obstacle, place), gaps) in layout
            .obstacles
            .iter()
            .zip(&places)
            .zip(obstacle::gaps(layout))
        {
            let gaps = if gaps.is_empty() {
                "in no corridor's way".to_owned()
            } else {
                gaps.iter().map(gaps_text).collect::<Vec<_>>().join("; ")
            };
            let _ = writeln!(
                out,
                "  {place:<width$}  ({}, {}) cm, {} × {} cm, {gaps}",
                obstacle.centre.x, obstacle.centre.y, obstacle.width_cm, obstacle.height_cm
            );
        }
    }
    if let Loaded::Scenario(scenario) = loaded {
        let length = graph.path_length(&scenario.path).unwrap_or(0.0);
        let _ = writeln!(
            out,
            "path: {} ({} arcs, {} cm)",
            path_text(&scenario.path),
            scenario.path.len().saturating_sub(1),
            length
        );
        if scenario.map_rotation_rad != 0.0 {
            let _ = writeln!(
                out,
                "the robot's map is turned {}° clockwise from the world",
                scenario.map_rotation_rad.to_degrees()
            );
        }
        let _ = writeln!(
            out,
            "max steps: {} of {} ({:.0} s of robot time)",
            scenario.max_steps,
            scenario.tick_period,
            scenario.tick_period.ticks_seconds(scenario.max_steps)
        );
        out.push_str(&parameters_text(scenario));
    }
    out
}

/// The parameters a run of `scenario` uses, every one, as a scenario file writes them (for
/// `map check` and `run --dry-run`).
pub(super) fn parameters_text(scenario: &Scenario) -> String {
    let settings = scenario.params.settings(&scenario.robot);
    let changed = settings.iter().filter(|s| s.default.is_some()).count();
    format!(
        "parameters ({changed} not the default, marked *; set them in the scenario's \
         [modules.avoid], [modules.compass], [modules.mapnavi] and [composer] sections):\n{}",
        map::params::settings_text(&settings)
    )
}

/// The parameters as JSON: `{"modules.avoid": {"reaction_cm": {"value": 40, "default": 60},
/// ...}, ...}`, `default` only where the value is not it.
pub(super) fn parameters_json(scenario: &Scenario) -> serde_json::Value {
    let mut sections = serde_json::Map::new();
    for setting in scenario.params.settings(&scenario.robot) {
        let section = sections.entry(setting.section).or_insert_with(|| json!({}));
        let mut entry = json!({ "value": setting.value });
        if let Some(default) = setting.default {
            entry["default"] = json!(default);
        }
        section[setting.key] = entry;
    }
    serde_json::Value::Object(sections)
}

/// "gaps 15 cm north, 65 cm south in 1-2".
fn gaps_text(gaps: &obstacle::Gaps) -> String {
    let [(a, gap_a), (b, gap_b)] = gaps.sides;
    format!(
        "gaps {} cm {a}, {} cm {b} in {}-{}",
        (gap_a * 10.0).round() / 10.0,
        (gap_b * 10.0).round() / 10.0,
        gaps.from,
        gaps.to
    )
}

/// The JSON `map check --json` prints for a valid source.
fn check_json(loaded: &Loaded) -> serde_json::Value {
    let layout = loaded.layout();
    let graph = &layout.graph;
    let nodes: Vec<_> = graph
        .nodes()
        .iter()
        .map(|node| {
            json!({
                "id": node.id.to_string(),
                "x_cm": node.position.x,
                "y_cm": node.position.y,
                "neighbours": graph.neighbours(node.id).iter().map(ToString::to_string).collect::<Vec<_>>(),
            })
        })
        .collect();
    let arcs: Vec<_> = graph
        .arcs()
        .iter()
        .map(|arc| {
            json!({
                "from": arc.from.to_string(),
                "to": arc.to.to_string(),
                "heading_deg": degrees(arc.heading_rad),
                "length_cm": arc.length_cm,
            })
        })
        .collect();
    let mut report = json!({
        "valid": true,
        "source": loaded.origin(),
        "cell_cm": layout.options.cell_cm,
        "corridor_width_cm": layout.options.corridor_width_cm,
        "nodes": nodes,
        "arcs": arcs,
        "walls": layout.world.walls.len(),
        "obstacles": layout.obstacles.len(),
        "obstacle_blocks": layout
            .obstacles
            .iter()
            .zip(obstacle::gaps(layout))
            .map(|(obstacle, gaps)| {
                json!({
                    "place": obstacle.place.to_string(),
                    "x_cm": obstacle.centre.x,
                    "y_cm": obstacle.centre.y,
                    "width_cm": obstacle.width_cm,
                    "height_cm": obstacle.height_cm,
                    "gaps": gaps
                        .iter()
                        .map(|gaps| {
                            let mut entry = serde_json::Map::new();
                            entry.insert(
                                "corridor".to_owned(),
                                json!([gaps.from.to_string(), gaps.to.to_string()]),
                            );
                            for (side, gap_cm) in gaps.sides {
                                entry.insert(format!("{side}_cm"), json!(gap_cm));
                            }
                            serde_json::Value::Object(entry)
                        })
                        .collect::<Vec<_>>(),
                })
            })
            .collect::<Vec<_>>(),
        "start": {
            "x_cm": layout.start.position.x,
            "y_cm": layout.start.position.y,
            "heading_deg": layout.start.heading_rad.map(degrees),
        },
    });
    if let Loaded::Scenario(scenario) = loaded {
        report["name"] = json!(scenario.name);
        report["start"]["heading_deg"] = json!(degrees(scenario.start.heading_rad));
        report["path"] = json!(
            scenario
                .path
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
        );
        report["path_length_cm"] = json!(graph.path_length(&scenario.path));
        report["map_rotation_deg"] = json!(scenario.map_rotation_rad.to_degrees());
        report["max_steps"] = json!(scenario.max_steps);
        report["tick_ms"] = json!(scenario.tick_period.ms());
        report["parameters"] = parameters_json(scenario);
    }
    report
}

/// The text `pfnav scenarios` prints.
fn scenarios_report(drawings: bool) -> String {
    let builtins = scenario::builtin();
    let width = builtins.iter().map(|b| b.name.len()).max().unwrap_or(0);
    let mut out = String::new();
    for (index, builtin) in builtins.iter().enumerate() {
        let default = if index == 0 { " (default)" } else { "" };
        let _ = writeln!(
            out,
            "{:<width$}  {}{default}",
            builtin.name, builtin.description
        );
        if drawings
            && let Ok(table) = builtin.source.parse::<toml::Table>()
            && let Some(drawing) = table.get("drawing").and_then(|v| v.as_str())
        {
            for line in drawing.lines() {
                let _ = writeln!(out, "    {line}");
            }
            out.push('\n');
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Debug, Parser)]
    struct TestCli {
        #[command(subcommand)]
        command: MapCommand,
    }

    #[test]
    fn check_and_render_parse_their_arguments() {
        let cli = TestCli::try_parse_from(["pfnav", "check", "corridor", "--json"]).unwrap();
        assert!(matches!(
            cli.command,
            MapCommand::Check(CheckArgs { json: true, .. })
        ));
        let cli =
            TestCli::try_parse_from(["pfnav", "render", "small", "--svg", "/tmp/x.svg"]).unwrap();
        assert!(
            matches!(cli.command, MapCommand::Render(RenderArgs { svg, .. }) if svg == Path::new("/tmp/x.svg"))
        );
        assert!(TestCli::try_parse_from(["pfnav", "render", "small"]).is_err());
    }

    #[test]
    fn render_refuses_to_draw_over_its_own_map() {
        let dir = std::env::temp_dir().join(format!("pfnav-map-render-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let drawing = dir.join("map.txt");
        std::fs::write(&drawing, "1>--2\n").unwrap();
        let args = RenderArgs {
            source: drawing.to_str().unwrap().to_owned(),
            svg: dir.join(".").join("map.txt"),
        };
        let error = run(MapCommand::Render(args)).unwrap_err();
        assert!(
            error.to_string().contains("is the same file as the map"),
            "{error}"
        );
        assert_eq!(std::fs::read_to_string(&drawing).unwrap(), "1>--2\n");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn random_takes_a_seed_and_writes_a_world_that_checks() {
        let cli = TestCli::try_parse_from(["pfnav", "random", "--seed", "12", "--noisy"]).unwrap();
        assert!(matches!(
            cli.command,
            MapCommand::Random(RandomArgs {
                seed: 12,
                noisy: true,
                out: None
            })
        ));
        assert!(TestCli::try_parse_from(["pfnav", "random"]).is_err());
        let dir = std::env::temp_dir().join(format!("pfnav-map-random-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let out = dir.join("world.toml");
        let args = RandomArgs {
            seed: 12,
            noisy: true,
            out: Some(out.clone()),
        };
        assert_eq!(run(MapCommand::Random(args)).unwrap(), ExitCode::SUCCESS);
        let text = std::fs::read_to_string(&out).unwrap();
        assert_eq!(text, map::random::generate(12, true).unwrap().toml);
        let loaded = load_source(out.to_str().unwrap()).unwrap();
        assert!(check_report(&loaded).contains(": valid\n"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_check_report_lists_landmarks_arcs_and_the_path() {
        let loaded = load_source("small").unwrap();
        let report = check_report(&loaded);
        assert!(
            report.starts_with("built-in scenario small: valid\n"),
            "{report}"
        );
        assert!(report.contains("3 landmarks"), "{report}");
        assert!(report.contains("2 arcs, 6 walls, 0 obstacles"), "{report}");
        assert!(report.contains("  1 → 2    90.0°     250 cm\n"), "{report}");
        assert!(report.contains("  2 → 3   180.0°     150 cm\n"), "{report}");
        assert!(
            report.contains("path: 1 → 2 → 3 (2 arcs, 400 cm)"),
            "{report}"
        );
        assert!(report.contains("heading 90°"), "{report}");
        assert!(
            report.contains("max steps: 1500 of 50 ms (75 s of robot time)"),
            "{report}"
        );
    }

    #[test]
    fn the_check_json_has_nodes_arcs_and_walls() {
        let loaded = load_source("rotated-map").unwrap();
        let report = check_json(&loaded);
        assert_eq!(report["valid"], true);
        assert_eq!(report["nodes"].as_array().unwrap().len(), 6);
        assert_eq!(report["arcs"].as_array().unwrap().len(), 5);
        assert_eq!(report["arcs"][0]["from"], "1");
        assert_eq!(report["arcs"][0]["heading_deg"], 90.0);
        assert_eq!(report["map_rotation_deg"], 10.0);
        assert_eq!(report["tick_ms"], 50.0);
        assert_eq!(report["path"], json!(["1", "2", "3", "5", "6"]));
        assert!(report["walls"].as_u64().unwrap() > 4);
    }

    #[test]
    fn the_check_prints_every_parameter_and_marks_those_the_scenario_sets() {
        let dir = std::env::temp_dir().join(format!("pfnav-map-params-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("tuned.toml");
        let source = format!(
            "{}\n[modules.avoid]\nreaction_cm = 40\n[composer]\nk_v = 0.6\n",
            scenario::find_builtin("small").unwrap().source
        );
        std::fs::write(&file, source).unwrap();
        let loaded = load_source(file.to_str().unwrap()).unwrap();
        let report = check_report(&loaded);
        assert!(
            report.contains("parameters (2 not the default, marked *"),
            "{report}"
        );
        assert!(
            report.contains("  * reaction_cm = 40  # default 60\n"),
            "{report}"
        );
        assert!(
            report.contains("  * k_v = 0.6  # default 0.5\n"),
            "{report}"
        );
        assert!(report.contains("    stop_margin_cm = 5\n"), "{report}");
        assert!(report.contains("  [modules.mapnavi]\n"), "{report}");
        let json = check_json(&loaded);
        let avoid = &json["parameters"]["modules.avoid"];
        assert_eq!(
            avoid["reaction_cm"],
            json!({"value": 40.0, "default": 60.0})
        );
        assert_eq!(avoid["stop_margin_cm"], json!({"value": 5.0}));
        assert_eq!(avoid["memory_ticks"], json!({"value": 200}));
        assert_eq!(
            json["parameters"]["composer"]["max_speed_cm_s"],
            json!({"value": 30.0})
        );
        assert_eq!(
            json["parameters"]["composer"]["mean"],
            json!({"value": "linear"})
        );
        // The built-ins set none.
        let builtin = check_report(&load_source("corridor").unwrap());
        assert!(
            builtin.contains("parameters (0 not the default"),
            "{builtin}"
        );
        assert!(!builtin.contains("  * "), "{builtin}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_plain_drawing_file_is_checked_with_default_sizes_and_errors_name_it() {
        let dir = std::env::temp_dir().join(format!("pfnav-map-cli-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("good.map");
        let bad = dir.join("bad.txt");
        std::fs::write(&good, "1>--2\n").unwrap();
        std::fs::write(&bad, "1>--+\n    |\n    2\n").unwrap();
        let loaded = load_source(good.to_str().unwrap()).unwrap();
        assert!(matches!(loaded, Loaded::Drawing { .. }));
        assert!(check_report(&loaded).contains("heading 90°"));
        let message = load_source(bad.to_str().unwrap()).unwrap_err().to_string();
        assert_eq!(
            message,
            format!(
                "{}: line 1, column 5: corner carries no landmark (write a landmark ID there)",
                bad.display()
            )
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_check_report_lists_obstacles_with_their_gaps_and_prints_letters_as_landmarks() {
        let dir = std::env::temp_dir().join(format!("pfnav-map-cli-obst-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("g.toml");
        std::fs::write(
            &file,
            "path = [\"G\", \"h\"]\ndrawing = '''\nG>-o---H\n'''\n\
             [[obstacles]]\nline = 3\ncolumn = 6\noffset_cm = [0, 25]\n",
        )
        .unwrap();
        let loaded = load_source(file.to_str().unwrap()).unwrap();
        let report = check_report(&loaded);
        assert!(
            report.contains("\n  G          0        0  H\n"),
            "{report}"
        );
        assert!(report.contains("  G → H    90.0°     350 cm\n"), "{report}");
        assert!(report.contains("path: G → H (1 arcs, 350 cm)"), "{report}");
        assert!(
            report.contains(
                "obstacles (gaps beside each; the robot, 24 cm across, needs 36 cm):\n\
                 \x20 line 3, column 4               (150, 0) cm, 20 × 20 cm, gaps 40 cm north, \
                 40 cm south in G-H\n\
                 \x20 line 5: [[obstacles]] entry 1  (250, 25) cm, 20 × 20 cm, gaps 15 cm north, \
                 65 cm south in G-H\n"
            ),
            "{report}"
        );
        let json = check_json(&loaded);
        assert_eq!(json["path"], json!(["G", "H"]));
        assert_eq!(
            json["obstacle_blocks"][1]["place"],
            "line 5: [[obstacles]] entry 1"
        );
        assert_eq!(json["obstacle_blocks"][1]["gaps"][0]["north_cm"], 15.0);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn check_help_gives_the_default_sizes_of_a_plain_drawing() {
        use clap::CommandFactory;
        let mut command = TestCli::command();
        let help = command
            .find_subcommand_mut("check")
            .unwrap()
            .render_long_help()
            .to_string();
        assert!(
            help.contains("50 cm cells, 100 cm corridors, 20 cm obstacles"),
            "{help}"
        );
        assert!(!help.contains("90 cm"), "{help}");
    }

    #[test]
    fn scenarios_lists_every_builtin_with_its_description() {
        let report = scenarios_report(false);
        for builtin in scenario::builtin() {
            assert!(report.contains(builtin.name));
            assert!(report.contains(builtin.description));
        }
        assert!(report.lines().next().unwrap().ends_with("(default)"));
        let with_drawings = scenarios_report(true);
        assert!(with_drawings.contains("    1>---2\n"), "{with_drawings}");
    }

    #[test]
    fn degrees_are_compass_bearings_from_zero_to_360() {
        assert_eq!(degrees(-std::f64::consts::PI), 180.0);
        assert_eq!(degrees(-std::f64::consts::FRAC_PI_2), 270.0);
        assert_eq!(degrees(-1e-12), 0.0);
    }
}
