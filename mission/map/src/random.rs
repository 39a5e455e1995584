//! Random corridor worlds: scenarios nobody drew, to try the robot on maps it was not tuned for
//! (`pfnav map random --seed N [--noisy]`).
//!
//! [`generate`] draws, from a seed alone (no clock, no I/O), a scenario as TOML text that
//! [`crate::scenario::parse`] accepts:
//!
//! - **A grid of landmarks**, 3-5 columns by 3-5 rows, the gap between neighbouring columns and
//!   rows 4-10 cells of 50 cm, drawn for each gap. A few grid nodes may be left out (never so
//!   many that the rest falls apart); corridors join grid neighbours: a random spanning tree of
//!   the nodes kept, so every landmark can be reached, plus a random share (0-60 %) of the other
//!   neighbour pairs. A node without a corridor is not drawn. Every junction, corner and dead end
//!   carries a landmark; a node where a corridor runs straight through carries one half of the
//!   time. Landmarks are named `0`-`9`, `A`-`Z` (no `S`) in reading order: at most 25 of the 35
//!   names.
//! - **One corridor width** of 80-120 cm (in steps of 5). Parallel corridors lie at least four
//!   cells (200 cm) apart, more than any width drawn, as the drawing rules ask.
//! - **0-3 blocks** (`o`), each on a different corridor, never on or beside a grid node's cell
//!   nor within a cell of the start or another block. A block is 20 cm (the drawing's default
//!   block) up to the width less 80 cm, so it leaves at least 40 cm on each side, more than the
//!   36 cm (1.5 diameters) the default robot needs; a world narrower than 100 cm has none.
//! - **The start**, an arrow on the corridor cell beside a random landmark, facing along the
//!   corridor toward the landmark or away from it, so that landmark (50 cm away) is the nearest,
//!   where the mission begins; the **goal**, a random landmark among the third farthest from it
//!   along the corridors, planned to by the scenario's `goal`.
//! - **`max_steps`**: five times what the route takes at the robot's top speed, in thousands,
//!   at least the default 15 000.
//! - **Noisy** worlds (`noisy: true`) turn the robot's map by up to ±10° against the world
//!   (`map_rotation_deg`, in tenths) and have a `[noise]` section: PSD σ 1.5-3 cm, compass σ
//!   2-4°, wheel slip σ 4-8 %, start σ 5 cm and 5°. Clean worlds have no rotation and the
//!   default noise ([`driver_sim::NoiseConfig::default`]). The map is drawn before the noise,
//!   so a seed's clean and noisy worlds have the same map.
//!
//! Every number is drawn as an integer (of cm, tenths, thousandths), so the text holds it
//! exactly. The text starts with a comment saying how it was made and what was drawn. A world
//! that the scenario loader refused would be drawn again from a stream derived from the seed (at
//! most [`MAX_ATTEMPTS`] times; none of the seeds the tests try needs a second), so each seed
//! yields one valid world, the same every time.

use crate::scenario::{self, ScenarioError};
use driver_sim::{NoiseConfig, RobotConfig};
use frames::TickPeriod;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BinaryHeap;
use std::fmt::{self, Write};

/// How many times a seed's world is drawn before [`generate`] gives up.
pub const MAX_ATTEMPTS: u32 = 16;

/// The landmark names, in the order they are given out.
const LANDMARK_NAMES: &[u8; 35] = b"0123456789ABCDEFGHIJKLMNOPQRTUVWXYZ";

/// A drawing cell, cm.
const CELL_CM: u32 = 50;

/// Landmark columns and rows of the grid, least and most.
const GRID_SIZE: std::ops::RangeInclusive<usize> = 3..=5;

/// Cells between neighbouring landmark columns or rows. Four keeps parallel corridors 200 cm
/// apart, beyond the widest corridor (120 cm), and leaves a cell for a block two cells from
/// either end.
const GAP_CELLS: std::ops::RangeInclusive<usize> = 4..=10;

/// Corridor widths, in steps of 5 cm.
const CORRIDOR_WIDTH_CM: std::ops::RangeInclusive<u32> = 80..=120;

/// What a block leaves free on each side, at least, cm: above the 36 cm the default robot
/// needs, with room for it to pass a block that is not quite on the centre line of its path.
const SIDE_GAP_CM: u32 = 40;

/// The smallest block, cm.
const MIN_BLOCK_CM: u32 = 20;

/// Blocks per world, most.
const MAX_BLOCKS: usize = 3;

/// The most of the non-tree neighbour pairs that get a corridor, percent.
const MAX_EXTRA_PERCENT: u32 = 60;

/// The least `max_steps` (the scenario loader's default).
const MIN_MAX_STEPS: u64 = 15_000;

/// `max_steps` over the steps the route takes at the robot's top speed.
const STEPS_SLACK: f64 = 5.0;

/// A generated world: the scenario text and what was drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct RandomWorld {
    /// The scenario, TOML text with a comment header; [`crate::scenario::parse`] accepts it.
    pub toml: String,
    /// What was drawn.
    pub choices: Choices,
}

/// What a world's draw chose.
#[derive(Clone, Debug, PartialEq)]
pub struct Choices {
    /// The seed asked for.
    pub seed: u64,
    /// The draw that was taken: 0 for the seed's own, more when earlier draws were refused.
    pub attempt: u32,
    /// Landmark grid columns.
    pub columns: usize,
    /// Landmark grid rows.
    pub rows: usize,
    /// Grid nodes drawn (with at least one corridor).
    pub nodes: usize,
    /// Landmarks on the map.
    pub landmarks: usize,
    /// Corridors between grid neighbours.
    pub corridors: usize,
    /// Arcs of the graph map: fewer than the corridors where a line runs straight through a
    /// node without a landmark (its two corridors make one arc).
    pub arcs: usize,
    /// Drawing size, columns × rows of cells.
    pub drawing_cells: (usize, usize),
    /// The corridor width, cm.
    pub corridor_width_cm: f64,
    /// The side of a block, cm.
    pub obstacle_cm: f64,
    /// Blocks drawn.
    pub obstacles: usize,
    /// The map's rotation against the world, degrees.
    pub map_rotation_deg: f64,
    /// The noise of a noisy world; `None`: the default noise.
    pub noise: Option<NoiseConfig>,
    /// The landmark beside the start, where the mission begins.
    pub start_landmark: char,
    /// The start's arrow (`>` `<` `^` `v`).
    pub start_arrow: char,
    /// The goal landmark.
    pub goal: char,
    /// The planned route's length, cm.
    pub route_cm: f64,
    /// Steps before a run gives up.
    pub max_steps: u64,
}

impl Choices {
    /// The scenario's name: `random-N`, `random-N-noisy`.
    pub fn name(&self) -> String {
        name(self.seed, self.noise.is_some())
    }

    /// The command that makes this world.
    pub fn command(&self) -> String {
        command(self.seed, self.noise.is_some())
    }
}

impl fmt::Display for Choices {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "seed {}{}: {} × {} landmark grid ({} nodes drawn, {} landmarks, {} corridors, {} arcs, \
             {} × {} cells of {CELL_CM} cm), corridors {} cm wide, ",
            self.seed,
            if self.attempt == 0 {
                String::new()
            } else {
                format!(" (draw {})", self.attempt + 1)
            },
            self.columns,
            self.rows,
            self.nodes,
            self.landmarks,
            self.corridors,
            self.arcs,
            self.drawing_cells.0,
            self.drawing_cells.1,
            self.corridor_width_cm,
        )?;
        match self.obstacles {
            0 => write!(f, "no blocks")?,
            1 => write!(f, "1 block of {} cm", self.obstacle_cm)?,
            n => write!(f, "{n} blocks of {} cm", self.obstacle_cm)?,
        }
        write!(
            f,
            "; start {} beside landmark {}, goal {} ({} m along the corridors), max_steps {}; \
             map rotation {}°, ",
            self.start_arrow,
            self.start_landmark,
            self.goal,
            self.route_cm / 100.0,
            self.max_steps,
            self.map_rotation_deg,
        )?;
        match &self.noise {
            None => write!(f, "default noise"),
            Some(noise) => write!(
                f,
                "noise: PSD σ {} cm, compass σ {}°, wheel slip σ {} %, start σ {} cm / {}°",
                noise.psd_sd_cm,
                noise.compass_sd_deg,
                (noise.wheel_slip_sd * 1000.0).round() / 10.0,
                noise.start_position_sd_cm,
                noise.start_heading_sd_deg
            ),
        }
    }
}

/// The name of the world of `seed`: `random-N`, or `random-N-noisy`.
pub fn name(seed: u64, noisy: bool) -> String {
    if noisy {
        format!("random-{seed}-noisy")
    } else {
        format!("random-{seed}")
    }
}

/// The command that makes the world of `seed`.
fn command(seed: u64, noisy: bool) -> String {
    format!(
        "pfnav map random --seed {seed}{}",
        if noisy { " --noisy" } else { "" }
    )
}

/// The world of `seed`, noisy or clean. The same seed gives the same text. An error is the
/// scenario loader's refusal of the last of [`MAX_ATTEMPTS`] draws (none is known).
pub fn generate(seed: u64, noisy: bool) -> Result<RandomWorld, ScenarioError> {
    let origin = name(seed, noisy);
    let mut refusal = None;
    for attempt in 0..MAX_ATTEMPTS {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        // Each retry draws from a stream of its own, derived from the seed.
        rng.set_stream(u64::from(attempt));
        let world = draw(&mut rng, seed, attempt, noisy);
        match scenario::parse(&world.toml, &origin) {
            Ok(_) => return Ok(world),
            Err(error) => refusal = Some(error),
        }
    }
    Err(refusal.expect("at least one draw was made"))
}

/// A node of the landmark grid: its column and row in the grid.
type GridNode = (usize, usize);

/// A corridor between two grid neighbours, `a` west or north of `b`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Edge {
    a: usize,
    b: usize,
}

/// The landmark grid of a draw.
struct Grid {
    columns: usize,
    rows: usize,
    /// Drawing column of each grid column.
    x: Vec<usize>,
    /// Drawing row of each grid row, top first.
    y: Vec<usize>,
}

impl Grid {
    fn index(&self, (column, row): GridNode) -> usize {
        row * self.columns + column
    }

    fn node(&self, index: usize) -> GridNode {
        (index % self.columns, index / self.columns)
    }

    /// The drawing cell (column, row) of a node.
    fn cell(&self, index: usize) -> (usize, usize) {
        let (column, row) = self.node(index);
        (self.x[column], self.y[row])
    }

    fn len(&self) -> usize {
        self.columns * self.rows
    }

    /// Every pair of grid neighbours, west-east pairs and north-south pairs, in reading order.
    fn neighbour_pairs(&self) -> Vec<Edge> {
        let mut pairs = Vec::new();
        for row in 0..self.rows {
            for column in 0..self.columns {
                let a = self.index((column, row));
                if column + 1 < self.columns {
                    pairs.push(Edge {
                        a,
                        b: self.index((column + 1, row)),
                    });
                }
                if row + 1 < self.rows {
                    pairs.push(Edge {
                        a,
                        b: self.index((column, row + 1)),
                    });
                }
            }
        }
        pairs
    }

    fn horizontal(&self, edge: Edge) -> bool {
        self.node(edge.a).1 == self.node(edge.b).1
    }

    /// Cells from `a` to `b` along the edge.
    fn length_cells(&self, edge: Edge) -> usize {
        let (ax, ay) = self.cell(edge.a);
        let (bx, by) = self.cell(edge.b);
        bx.abs_diff(ax) + by.abs_diff(ay)
    }

    /// The cell `steps` from `from` (an end of the edge) toward its other end.
    fn cell_along(&self, edge: Edge, from: usize, steps: usize) -> (usize, usize) {
        let (x, y) = self.cell(from);
        let toward_b = from == edge.a;
        match (self.horizontal(edge), toward_b) {
            (true, true) => (x + steps, y),
            (true, false) => (x - steps, y),
            (false, true) => (x, y + steps),
            (false, false) => (x, y - steps),
        }
    }
}

/// Whether the nodes marked `kept` are joined, through `pairs` between kept nodes, into one
/// piece.
fn connected(kept: &[bool], pairs: &[Edge]) -> bool {
    let Some(first) = kept.iter().position(|&k| k) else {
        return false;
    };
    let mut seen = vec![false; kept.len()];
    seen[first] = true;
    let mut stack = vec![first];
    while let Some(node) = stack.pop() {
        for pair in pairs {
            let next = if pair.a == node {
                pair.b
            } else if pair.b == node {
                pair.a
            } else {
                continue;
            };
            if kept[next] && !seen[next] {
                seen[next] = true;
                stack.push(next);
            }
        }
    }
    kept.iter().zip(&seen).all(|(&k, &s)| !k || s)
}

/// The root of `node` in a union-find forest, halving paths on the way.
fn root(parent: &mut [usize], mut node: usize) -> usize {
    while parent[node] != node {
        parent[node] = parent[parent[node]];
        node = parent[node];
    }
    node
}

/// Shuffles `items` (Fisher-Yates).
fn shuffle<T>(rng: &mut ChaCha8Rng, items: &mut [T]) {
    for i in (1..items.len()).rev() {
        let j = rng.random_range(0..=i);
        items.swap(i, j);
    }
}

/// A whole number in `range` over `scale`: a value the TOML text holds exactly.
fn scaled(rng: &mut ChaCha8Rng, range: std::ops::RangeInclusive<i32>, scale: f64) -> f64 {
    f64::from(rng.random_range(range)) / scale
}

/// One draw of a world.
fn draw(rng: &mut ChaCha8Rng, seed: u64, attempt: u32, noisy: bool) -> RandomWorld {
    // The grid and the drawing cell of each of its columns and rows.
    let columns = rng.random_range(GRID_SIZE);
    let rows = rng.random_range(GRID_SIZE);
    let mut offsets = |count: usize| {
        let mut at = vec![0];
        for _ in 1..count {
            let last = *at.last().expect("one offset at least");
            at.push(last + rng.random_range(GAP_CELLS));
        }
        at
    };
    let x = offsets(columns);
    let y = offsets(rows);
    let grid = Grid {
        columns,
        rows,
        x,
        y,
    };
    let pairs = grid.neighbour_pairs();

    // Leave out a few nodes, as long as the rest hangs together.
    let mut kept = vec![true; grid.len()];
    let leave_out = rng.random_range(0..=grid.len() / 5);
    let mut order: Vec<usize> = (0..grid.len()).collect();
    shuffle(rng, &mut order);
    let mut left_out = 0;
    for &node in &order {
        if left_out == leave_out {
            break;
        }
        kept[node] = false;
        if connected(&kept, &pairs) {
            left_out += 1;
        } else {
            kept[node] = true;
        }
    }

    // A random spanning tree of the kept nodes (Kruskal on shuffled pairs), then a random share
    // of the other pairs.
    let mut candidates: Vec<Edge> = pairs
        .iter()
        .copied()
        .filter(|pair| kept[pair.a] && kept[pair.b])
        .collect();
    shuffle(rng, &mut candidates);
    let mut parent: Vec<usize> = (0..grid.len()).collect();
    let extra_percent = rng.random_range(0..=MAX_EXTRA_PERCENT);
    let mut edges = Vec::new();
    let mut extra = Vec::new();
    for pair in candidates {
        let (ra, rb) = (root(&mut parent, pair.a), root(&mut parent, pair.b));
        if ra != rb {
            parent[ra] = rb;
            edges.push(pair);
        } else {
            extra.push(pair);
        }
    }
    for pair in extra {
        if rng.random_range(0..100) < extra_percent {
            edges.push(pair);
        }
    }
    // Reading order, so the drawing does not depend on the shuffle's order of the pairs.
    edges.sort_by_key(|edge| (edge.a, edge.b));

    // Which drawn nodes carry a landmark: all but some where a line runs straight through.
    let incident = |node: usize| -> Vec<Edge> {
        edges
            .iter()
            .copied()
            .filter(|edge| edge.a == node || edge.b == node)
            .collect()
    };
    let mut landmark: Vec<Option<char>> = vec![None; grid.len()];
    let mut drawn = vec![false; grid.len()];
    let mut names = LANDMARK_NAMES.iter();
    for node in 0..grid.len() {
        let at = incident(node);
        if at.is_empty() {
            continue;
        }
        drawn[node] = true;
        let straight = at.len() == 2 && grid.horizontal(at[0]) == grid.horizontal(at[1]);
        if !straight || rng.random_bool(0.5) {
            let name = names.next().expect("at most 25 nodes, 35 names");
            landmark[node] = Some(char::from(*name));
        }
    }

    // The drawing.
    let width = grid.x[columns - 1] + 1;
    let height = grid.y[rows - 1] + 1;
    let mut cells = vec![vec![' '; width]; height];
    for &edge in &edges {
        let symbol = if grid.horizontal(edge) { '-' } else { '|' };
        for step in 1..grid.length_cells(edge) {
            let (cx, cy) = grid.cell_along(edge, edge.a, step);
            cells[cy][cx] = symbol;
        }
    }
    for node in (0..grid.len()).filter(|&node| drawn[node]) {
        let (cx, cy) = grid.cell(node);
        cells[cy][cx] = match landmark[node] {
            Some(name) => name,
            None if grid.horizontal(incident(node)[0]) => '-',
            None => '|',
        };
    }

    // The start: beside a landmark, facing along its corridor, toward it or away.
    let landmarks: Vec<usize> = (0..grid.len())
        .filter(|&node| landmark[node].is_some())
        .collect();
    let start_node = landmarks[rng.random_range(0..landmarks.len())];
    let start_edges = incident(start_node);
    let start_edge = start_edges[rng.random_range(0..start_edges.len())];
    let start_cell = grid.cell_along(start_edge, start_node, 1);
    let away_is_positive = start_node == start_edge.a;
    let facing_away = rng.random_bool(0.5);
    let start_arrow = match (grid.horizontal(start_edge), away_is_positive == facing_away) {
        (true, true) => '>',
        (true, false) => '<',
        (false, true) => 'v',
        (false, false) => '^',
    };
    cells[start_cell.1][start_cell.0] = start_arrow;

    // Blocks: the width leaves room for them from 100 cm on.
    let width_steps = (*CORRIDOR_WIDTH_CM.end() - *CORRIDOR_WIDTH_CM.start()) / 5;
    let corridor_width_cm = *CORRIDOR_WIDTH_CM.start() + 5 * rng.random_range(0..=width_steps);
    let largest_block_cm = corridor_width_cm.saturating_sub(2 * SIDE_GAP_CM);
    let obstacle_cm = if largest_block_cm >= MIN_BLOCK_CM {
        5 * rng.random_range(MIN_BLOCK_CM / 5..=largest_block_cm / 5)
    } else {
        0
    };
    let wanted_blocks = if obstacle_cm > 0 {
        rng.random_range(0..=MAX_BLOCKS)
    } else {
        0
    };
    let mut blocks: Vec<(usize, usize)> = Vec::new();
    if wanted_blocks > 0 {
        let mut corridors = edges.clone();
        shuffle(rng, &mut corridors);
        for edge in corridors {
            if blocks.len() == wanted_blocks {
                break;
            }
            // Cells two or more from either end, not within a cell of the start or a block.
            let far = |cell: (usize, usize), other: (usize, usize)| {
                cell.0.abs_diff(other.0) + cell.1.abs_diff(other.1) >= 2
            };
            let places: Vec<(usize, usize)> = (2..=grid.length_cells(edge) - 2)
                .map(|step| grid.cell_along(edge, edge.a, step))
                .filter(|&cell| far(cell, start_cell) && blocks.iter().all(|&b| far(cell, b)))
                .collect();
            if places.is_empty() {
                continue;
            }
            let cell = places[rng.random_range(0..places.len())];
            cells[cell.1][cell.0] = 'o';
            blocks.push(cell);
        }
    }

    // The goal: among the third of the landmarks farthest from the start's, along corridors.
    let distance = distances(&grid, &edges, start_node);
    let mut goals: Vec<usize> = landmarks
        .iter()
        .copied()
        .filter(|&node| node != start_node)
        .collect();
    goals.sort_by_key(|&node| (std::cmp::Reverse(distance[node]), node));
    let farthest = goals.len().div_ceil(3);
    let goal_node = goals[rng.random_range(0..farthest)];
    let route_cells = distance[goal_node];
    let route_cm = (route_cells * CELL_CM as usize) as f64;
    let full_speed_steps =
        route_cm / RobotConfig::default().max_speed_cm_s / TickPeriod::DEFAULT.seconds();
    let max_steps = ((STEPS_SLACK * full_speed_steps / 1000.0).ceil() as u64 * 1000).clamp(
        MIN_MAX_STEPS,
        *crate::bounds::max_steps(TickPeriod::DEFAULT).end(),
    );

    // The map's error and the noise.
    let (map_rotation_deg, noise) = if noisy {
        let rotation = scaled(rng, -100..=100, 10.0);
        let noise = NoiseConfig {
            psd_sd_cm: scaled(rng, 15..=30, 10.0),
            compass_sd_deg: scaled(rng, 20..=40, 10.0),
            wheel_slip_sd: scaled(rng, 40..=80, 1000.0),
            start_position_sd_cm: 5.0,
            start_heading_sd_deg: 5.0,
        };
        (rotation, Some(noise))
    } else {
        (0.0, None)
    };

    let choices = Choices {
        seed,
        attempt,
        columns,
        rows,
        nodes: drawn.iter().filter(|&&d| d).count(),
        landmarks: landmarks.len(),
        corridors: edges.len(),
        arcs: edges.len() - (drawn.iter().filter(|&&d| d).count() - landmarks.len()),
        drawing_cells: (width, height),
        corridor_width_cm: f64::from(corridor_width_cm),
        obstacle_cm: f64::from(obstacle_cm),
        obstacles: blocks.len(),
        map_rotation_deg,
        noise,
        start_landmark: landmark[start_node].expect("the start is beside a landmark"),
        start_arrow,
        goal: landmark[goal_node].expect("the goal is a landmark"),
        route_cm,
        max_steps,
    };
    let drawing: Vec<String> = cells
        .iter()
        .map(|row| row.iter().collect::<String>().trim_end().to_owned())
        .collect();
    RandomWorld {
        toml: scenario_text(&choices, &drawing),
        choices,
    }
}

/// Cells along corridors from `from` to every grid node (`usize::MAX`: not reached).
fn distances(grid: &Grid, edges: &[Edge], from: usize) -> Vec<usize> {
    let mut distance = vec![usize::MAX; grid.len()];
    distance[from] = 0;
    let mut queue = BinaryHeap::from([std::cmp::Reverse((0, from))]);
    while let Some(std::cmp::Reverse((d, node))) = queue.pop() {
        if d > distance[node] {
            continue;
        }
        for edge in edges {
            let next = if edge.a == node {
                edge.b
            } else if edge.b == node {
                edge.a
            } else {
                continue;
            };
            let through = d + grid.length_cells(*edge);
            if through < distance[next] {
                distance[next] = through;
                queue.push(std::cmp::Reverse((through, next)));
            }
        }
    }
    distance
}

/// The scenario's TOML text.
fn scenario_text(choices: &Choices, drawing: &[String]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Generated by `{}`: a corridor world nobody drew.",
        choices.command()
    );
    // The summary of what was drawn, wrapped into comment lines.
    let mut line = String::from("#");
    for word in choices.to_string().split(' ') {
        if line.len() + 1 + word.len() > 99 {
            let _ = writeln!(out, "{line}");
            line = String::from("#");
        }
        line.push(' ');
        line.push_str(word);
    }
    let _ = writeln!(out, "{line}");
    let _ = writeln!(out, "name = \"{}\"", choices.name());
    let _ = writeln!(
        out,
        "description = \"a random corridor world: {} landmarks on a {} × {} grid, corridors {} cm \
         wide, {} block{}{}\"",
        choices.landmarks,
        choices.columns,
        choices.rows,
        choices.corridor_width_cm,
        choices.obstacles,
        if choices.obstacles == 1 { "" } else { "s" },
        if choices.noise.is_some() {
            ", map turned and noisy"
        } else {
            ""
        }
    );
    let _ = writeln!(out, "cell_cm = {CELL_CM}");
    let _ = writeln!(out, "corridor_width_cm = {}", choices.corridor_width_cm);
    if choices.obstacles > 0 {
        let _ = writeln!(out, "obstacle_cm = {}", choices.obstacle_cm);
    }
    let _ = writeln!(out, "goal = \"{}\"", choices.goal);
    let _ = writeln!(out, "map_rotation_deg = {}", choices.map_rotation_deg);
    let _ = writeln!(out, "max_steps = {}", choices.max_steps);
    out.push_str("drawing = '''\n");
    for row in drawing {
        let _ = writeln!(out, "{row}");
    }
    out.push_str("'''\n");
    if let Some(noise) = &choices.noise {
        out.push_str("\n[noise]\n");
        let _ = writeln!(out, "psd_sd_cm = {}", noise.psd_sd_cm);
        let _ = writeln!(out, "compass_sd_deg = {}", noise.compass_sd_deg);
        let _ = writeln!(out, "wheel_slip_sd = {}", noise.wheel_slip_sd);
        let _ = writeln!(out, "start_position_sd_cm = {}", noise.start_position_sd_cm);
        let _ = writeln!(out, "start_heading_sd_deg = {}", noise.start_heading_sd_deg);
    }
    out
}

#[cfg(test)]
mod tests;
