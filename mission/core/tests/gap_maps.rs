//! Accepted means drivable: a block whose gaps are 1.5 robot diameters (36 cm) or more is passed
//! wherever it stands — mid-corridor, one or two cells before the junction where the route
//! turns, one or two cells after it — for a turn either way, by PF on every seed tried; a block
//! that leaves less is refused by the loader, naming the file, line and column.
//!
//! The maps are drawn here: a corridor east from landmark 1 to 2, where the route turns south
//! (right) or north (left) to 3, with a 20 cm block (the drawing's default), the corridor
//! `2 × gap + 20` cm wide. Thinner blocks are not yet safe: a post a few cm wide can stand
//! between two of the eight rays until the robot is on it (docs/experiments.md, Random worlds).

use map::scenario::{self, Scenario};
use mission::engine::{Engine, RunMethod, RunOptions};

const BLOCK_CM: u32 = 20;
const GAPS_CM: [u32; 4] = [36, 38, 40, 45];
const POSITIONS: [&str; 5] = ["mid", "before-1", "before-2", "after-1", "after-2"];
const SEEDS: std::ops::RangeInclusive<u64> = 1..=3;

/// The scenario text with a block leaving `gap_cm` either side at `position`, the route turning
/// right (south) or left (north) at landmark 2.
fn gap_map(gap_cm: u32, position: &str, right: bool) -> String {
    let mut row: Vec<char> = format!("1>{}2", "-".repeat(12)).chars().collect();
    let mut leg: Vec<String> = vec!["              |".to_owned(); 5];
    leg.push("              3".to_owned());
    match position {
        "mid" => row[7] = 'o',
        "before-1" => row[13] = 'o',
        "before-2" => row[12] = 'o',
        "after-1" => leg[0] = "              o".to_owned(),
        "after-2" => leg[1] = "              o".to_owned(),
        other => panic!("no position {other}"),
    }
    let row: String = row.into_iter().collect();
    let lines: Vec<String> = if right {
        std::iter::once(row).chain(leg).collect()
    } else {
        leg.into_iter().rev().chain(std::iter::once(row)).collect()
    };
    let turn = if right { "right" } else { "left" };
    format!(
        "name = \"gap-{gap_cm}-{position}-{turn}\"\ncell_cm = 50\ncorridor_width_cm = \
         {}\nobstacle_cm = {BLOCK_CM}\npath = [\"1\", \"2\", \"3\"]\ndrawing = '''\n{}\n'''\n",
        2 * gap_cm + BLOCK_CM,
        lines.join("\n")
    )
}

fn load(text: &str, origin: &str) -> Scenario {
    scenario::parse(text, origin).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

#[test]
fn pf_passes_every_gap_of_one_and_a_half_diameters_wherever_the_block_stands() {
    let mut failures = Vec::new();
    let mut runs = 0;
    for gap in GAPS_CM {
        for position in POSITIONS {
            for right in [true, false] {
                let text = gap_map(gap, position, right);
                let scenario = load(&text, "gap map");
                for seed in SEEDS {
                    let options = RunOptions {
                        method: RunMethod::Pf,
                        seed,
                        keep_trajectory: false,
                    };
                    let summary = Engine::new(&scenario, options)
                        .unwrap_or_else(|e| panic!("{}: {e}", scenario.name))
                        .run_to_end()
                        .0;
                    runs += 1;
                    println!(
                        "{} seed {seed}: reached {}, {} steps, {} collisions, clearance {:.1} cm",
                        scenario.name,
                        summary.reached_goal,
                        summary.steps,
                        summary.collisions,
                        summary.min_clearance_cm
                    );
                    if !summary.reached_goal || summary.collisions > 0 {
                        failures.push(format!(
                            "{} seed {seed}: reached {}, {} collisions",
                            scenario.name, summary.reached_goal, summary.collisions
                        ));
                    }
                }
            }
        }
    }
    assert_eq!(runs, GAPS_CM.len() * POSITIONS.len() * 2 * SEEDS.count());
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_block_that_leaves_less_than_one_and_a_half_diameters_is_refused_at_its_place() {
    // 35 cm either side: the block is 22 cm in the 92 cm corridor.
    let text = gap_map(36, "before-1", true).replace("obstacle_cm = 20", "obstacle_cm = 22");
    let error = scenario::parse(&text, "narrow.toml")
        .unwrap_err()
        .to_string();
    // The block is on the drawing's first row (line 7 of the text), column 14.
    assert!(
        error.starts_with("narrow.toml: line 7, column 14: the obstacle leaves gaps of 35 cm"),
        "{error}"
    );
    assert!(
        error.contains("needs at least 36 cm (1.5 diameters)"),
        "{error}"
    );
}
