//! Obstacles in free space: where they may stand, and whether the robot still gets past them.
//!
//! Every obstacle, drawn (`o`) or listed (a scenario's `[[obstacles]]`), is an axis-aligned
//! rectangle. [`check`] refuses one that
//!
//! - sticks out of free space (the corridor rectangles and junction squares of
//!   [`crate::drawing`]; touching a wall is fine),
//! - overlaps another obstacle (touching is fine: the two then act as one block),
//! - covers a landmark's position,
//! - covers the start: the robot standing there (`robot.radius_cm` around it) would touch it,
//! - or leaves no passable way past it (below).
//!
//! # Gaps
//!
//! The robot passes a gap at least [`PASSABLE_DIAMETERS`] of its diameters wide: 36 cm for the
//! default robot of 12 cm radius. Each corridor (an arc's rectangle, from one landmark's centre
//! to the other's, the corridor width across) is checked as a strip whose two long sides are
//! walls. An obstacle standing in it (its part inside the strip) has a gap on each side: north
//! and south of it in an east-west corridor, west and east in a north-south one. On a side,
//! the gap is the way the robot would have to squeeze through to pass the obstacle there: the
//! distance across to the wall, unless other obstacles stand in between, and then the least,
//! over every chain of obstacles from this one to that wall, of the widest step along the
//! chain (a step is the distance between two obstacles' rectangles, or from the last one across
//! to the wall). For a lone obstacle that is plainly its distance to each wall. An obstacle is
//! refused when both its gaps are narrower than the minimum: a chain of narrow steps then runs
//! from wall to wall through it, and no way past is wide enough. The robot may pass on either
//! side, so one wide gap is enough.
//!
//! At a junction the strips of its arcs overlap, and an obstacle there is checked in each strip
//! it stands in. A strip's long side counts as a wall even where a side corridor opens, which
//! errs toward refusing. An obstacle in no strip (a corner's outer quarter, beyond a dead end's
//! landmark) closes no corridor. Everything is computed on the rectangles' own coordinates, not
//! on a raster.

use crate::bounds::MAX_OBSTACLES;
use crate::drawing::{Corridor, MapLayout, Obstacle, ObstaclePlace, Rect};
use frames::LandmarkId;
use nalgebra::Point2;
use std::fmt;

/// The narrowest gap the robot passes, in robot diameters.
pub const PASSABLE_DIAMETERS: f64 = 1.5;

/// Slack for comparing computed centimetres: a micrometre.
const SLACK_CM: f64 = 1e-4;

/// The narrowest gap (cm) a robot of `robot_radius_cm` passes: [`PASSABLE_DIAMETERS`] diameters.
pub fn minimum_gap_cm(robot_radius_cm: f64) -> f64 {
    PASSABLE_DIAMETERS * 2.0 * robot_radius_cm
}

/// A side of an obstacle, across its corridor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// North of it, in an east-west corridor.
    North,
    /// South of it, in an east-west corridor.
    South,
    /// West of it, in a north-south corridor.
    West,
    /// East of it, in a north-south corridor.
    East,
}

impl fmt::Display for Side {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Side::North => "north",
            Side::South => "south",
            Side::West => "west",
            Side::East => "east",
        })
    }
}

/// The gaps beside one obstacle in one corridor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gaps {
    /// The smaller landmark ID of the corridor's arc.
    pub from: LandmarkId,
    /// The larger landmark ID of the corridor's arc.
    pub to: LandmarkId,
    /// The gap on each side, cm: north then south, or west then east.
    pub sides: [(Side, f64); 2],
}

impl Gaps {
    /// The wider of the two gaps, cm.
    pub fn widest_cm(&self) -> f64 {
        self.sides[0].1.max(self.sides[1].1)
    }
}

/// What is wrong with an obstacle.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ObstacleErrorKind {
    /// Part of it lies outside the corridors and junctions.
    #[error(
        "the obstacle ({} × {} cm, centred at x {}, y {} cm) sticks out of the corridor: \
         it must lie inside the corridors and junctions",
        cm(*width_cm), cm(*height_cm), cm(centre.x), cm(centre.y)
    )]
    OutsideFreeSpace {
        /// Its centre, world cm.
        centre: Point2<f64>,
        /// Its width, cm.
        width_cm: f64,
        /// Its height, cm.
        height_cm: f64,
    },
    /// It overlaps another obstacle.
    #[error("the obstacle overlaps {}", other.reference())]
    OverlapsObstacle {
        /// The other obstacle, given before this one.
        other: ObstaclePlace,
    },
    /// A landmark's position lies on it.
    #[error("the obstacle covers landmark {0}")]
    CoversLandmark(LandmarkId),
    /// The robot at its start would touch it.
    #[error(
        "the obstacle covers the start at line {line}, column {column}: the robot standing \
         there ({} cm across) would touch it",
        cm(*robot_diameter_cm)
    )]
    CoversStart {
        /// 1-based line of the start marker.
        line: usize,
        /// 1-based column of the start marker.
        column: usize,
        /// The robot's diameter, cm.
        robot_diameter_cm: f64,
    },
    /// Both ways past it are narrower than the robot passes.
    #[error(
        "the obstacle leaves gaps of {} cm ({}) and {} cm ({}) beside it in the corridor {}-{}; \
         the robot ({} cm across) needs at least {} cm ({PASSABLE_DIAMETERS} diameters)",
        cm_below(gaps.sides[0].1), gaps.sides[0].0, cm_below(gaps.sides[1].1), gaps.sides[1].0,
        gaps.from, gaps.to, cm(*robot_diameter_cm), cm(*minimum_cm)
    )]
    NoPassableGap {
        /// The gaps, in the corridor that it closes.
        gaps: Gaps,
        /// The robot's diameter, cm.
        robot_diameter_cm: f64,
        /// The narrowest gap the robot passes, cm.
        minimum_cm: f64,
    },
    /// A listed obstacle names a cell by line without column, or column without line.
    #[error("give both line and column (a cell of the drawing)")]
    HalfACell,
    /// A listed obstacle names both a cell and a landmark, or neither.
    #[error(
        "give either line and column (a cell of the drawing) or at (a landmark's name), \
         exactly one of them"
    )]
    CellOrLandmark,
    /// A listed obstacle's line is no row of the drawing.
    #[error(
        "line {line} is no row of the drawing (its rows are lines {first_line} to {last_line}, \
         as error messages count them)"
    )]
    NotADrawingRow {
        /// The line given.
        line: usize,
        /// The drawing's first row's line.
        first_line: usize,
        /// The drawing's last row's line.
        last_line: usize,
    },
    /// A listed obstacle's cell is blank.
    #[error("line {line}, column {column} of the drawing is blank: name a drawn cell")]
    BlankCell {
        /// The line given.
        line: usize,
        /// The column given.
        column: usize,
    },
    /// A listed obstacle's landmark is not a name or not on the map.
    #[error("at: {0}")]
    BadLandmark(String),
    /// A listed obstacle's size or offset lies outside its bound ([`crate::bounds`]): the key,
    /// the value and the bound, as `size_cm is [20, 0]: the height must be at least 1 cm`.
    #[error("{0}")]
    OutOfBounds(String),
    /// The entry would make more obstacles than a map holds.
    #[error(
        "more than {MAX_OBSTACLES} obstacles: a map holds at most {MAX_OBSTACLES}, drawn and listed"
    )]
    TooMany,
}

/// An obstacle error, and where the obstacle was given.
#[derive(Clone, Debug, PartialEq)]
pub struct ObstacleError {
    /// The obstacle at fault.
    pub place: ObstaclePlace,
    /// What is wrong.
    pub kind: ObstacleErrorKind,
}

impl fmt::Display for ObstacleError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.place, self.kind)
    }
}

impl std::error::Error for ObstacleError {}

/// Centimetres for a message: to a tenth, without a trailing `.0`.
fn cm(value: f64) -> f64 {
    (value * 10.0).round() / 10.0
}

/// A gap for a message: rounded down to a tenth, so that a gap just short of the minimum never
/// prints as the minimum.
fn cm_below(value: f64) -> f64 {
    ((value + SLACK_CM) * 10.0).floor() / 10.0
}

/// Checks every obstacle of `layout` for a robot of `robot_radius_cm` (positive): placements
/// first, in the order of `layout.obstacles`, then gaps. The first fault is the error.
pub fn check(layout: &MapLayout, robot_radius_cm: f64) -> Result<(), ObstacleError> {
    let free = free_rects(layout);
    let diameter = 2.0 * robot_radius_cm;
    for (index, obstacle) in layout.obstacles.iter().enumerate() {
        let fail = |kind| ObstacleError {
            place: obstacle.place,
            kind,
        };
        let rect = rect_of(obstacle);
        if !inside(rect, &free) {
            return Err(fail(ObstacleErrorKind::OutsideFreeSpace {
                centre: obstacle.centre,
                width_cm: obstacle.width_cm,
                height_cm: obstacle.height_cm,
            }));
        }
        if let Some(landmark) = layout
            .graph
            .nodes()
            .iter()
            .find(|node| contains(rect, node.position))
        {
            return Err(fail(ObstacleErrorKind::CoversLandmark(landmark.id)));
        }
        if point_distance(rect, layout.start.position) < robot_radius_cm - SLACK_CM {
            return Err(fail(ObstacleErrorKind::CoversStart {
                line: layout.start.line,
                column: layout.start.column,
                robot_diameter_cm: diameter,
            }));
        }
        if let Some(other) = layout.obstacles[..index]
            .iter()
            .find(|other| overlap(rect, rect_of(other)))
        {
            return Err(fail(ObstacleErrorKind::OverlapsObstacle {
                other: other.place,
            }));
        }
    }
    let minimum = minimum_gap_cm(robot_radius_cm);
    for (obstacle, gaps) in layout.obstacles.iter().zip(gaps(layout)) {
        if let Some(closed) = gaps
            .into_iter()
            .find(|gaps| gaps.widest_cm() < minimum - SLACK_CM)
        {
            return Err(ObstacleError {
                place: obstacle.place,
                kind: ObstacleErrorKind::NoPassableGap {
                    gaps: closed,
                    robot_diameter_cm: diameter,
                    minimum_cm: minimum,
                },
            });
        }
    }
    Ok(())
}

/// The gaps beside each obstacle of `layout.obstacles`, in every corridor it stands in, in the
/// order of `layout.corridors` (none for an obstacle in no corridor's strip).
pub fn gaps(layout: &MapLayout) -> Vec<Vec<Gaps>> {
    let mut out = vec![Vec::new(); layout.obstacles.len()];
    for corridor in &layout.corridors {
        for (index, gaps) in strip_gaps(layout, corridor) {
            out[index].push(gaps);
        }
    }
    out
}

/// The gaps of the obstacles standing in one corridor's strip, by obstacle index.
fn strip_gaps(layout: &MapLayout, corridor: &Corridor) -> Vec<(usize, Gaps)> {
    let (Some(from), Some(to)) = (
        layout.graph.node(corridor.from),
        layout.graph.node(corridor.to),
    ) else {
        return Vec::new();
    };
    let east_west = from.position.y == to.position.y;
    let strip = Rect {
        min: corridor.min,
        max: corridor.max,
    };
    // The part of each obstacle inside the strip, where it has an area.
    let parts: Vec<(usize, Rect)> = layout
        .obstacles
        .iter()
        .enumerate()
        .filter_map(|(index, obstacle)| Some((index, clip(rect_of(obstacle), strip)?)))
        .collect();
    let count = parts.len();
    if count == 0 {
        return Vec::new();
    }
    // Nodes 0..count are the obstacles, then wall `a` (north, or west) and wall `b` (south, or
    // east). Steps between them, then the minimax over chains through obstacles.
    let (a, b) = (count, count + 1);
    let mut step = vec![vec![f64::INFINITY; count + 2]; count + 2];
    for (i, &(_, part)) in parts.iter().enumerate() {
        let (to_a, to_b) = if east_west {
            (strip.max.y - part.max.y, part.min.y - strip.min.y)
        } else {
            (part.min.x - strip.min.x, strip.max.x - part.max.x)
        };
        step[i][a] = to_a;
        step[a][i] = to_a;
        step[i][b] = to_b;
        step[b][i] = to_b;
        step[i][i] = 0.0;
        for (j, &(_, other)) in parts.iter().enumerate().skip(i + 1) {
            let distance = rect_distance(part, other);
            step[i][j] = distance;
            step[j][i] = distance;
        }
    }
    // Floyd-Warshall over (min, max): the least widest step of any chain, through obstacle
    // nodes only (a chain may not pass through a wall).
    for k in 0..count {
        for i in 0..count + 2 {
            for j in 0..count + 2 {
                let through = step[i][k].max(step[k][j]);
                if through < step[i][j] {
                    step[i][j] = through;
                }
            }
        }
    }
    let (side_a, side_b) = if east_west {
        (Side::North, Side::South)
    } else {
        (Side::West, Side::East)
    };
    parts
        .iter()
        .enumerate()
        .map(|(i, &(index, _))| {
            let gaps = Gaps {
                from: corridor.from,
                to: corridor.to,
                sides: [(side_a, step[i][a]), (side_b, step[i][b])],
            };
            (index, gaps)
        })
        .collect()
}

/// Free space: every corridor rectangle and every landmark's square.
fn free_rects(layout: &MapLayout) -> Vec<Rect> {
    let half = layout.options.corridor_width_cm / 2.0;
    layout
        .corridors
        .iter()
        .map(|corridor| Rect {
            min: corridor.min,
            max: corridor.max,
        })
        .chain(
            layout
                .graph
                .nodes()
                .iter()
                .map(|node| Rect::around(node.position, half, half)),
        )
        .collect()
}

fn rect_of(obstacle: &Obstacle) -> Rect {
    Rect {
        min: obstacle.min(),
        max: obstacle.max(),
    }
}

/// Whether `rect` lies inside the union of `free`, exactly: `rect` is cut along every edge of
/// `free` that crosses it, and each piece, which lies wholly inside or wholly outside every
/// free rectangle, must be covered.
fn inside(rect: Rect, free: &[Rect]) -> bool {
    let cuts = |low: f64, high: f64, edges: &mut dyn Iterator<Item = f64>| {
        let mut cuts: Vec<f64> = edges
            .filter(|&edge| edge > low + SLACK_CM && edge < high - SLACK_CM)
            .collect();
        cuts.push(low);
        cuts.push(high);
        cuts.sort_by(f64::total_cmp);
        cuts.dedup_by(|a, b| (*a - *b).abs() < SLACK_CM);
        cuts
    };
    let xs = cuts(
        rect.min.x,
        rect.max.x,
        &mut free.iter().flat_map(|r| [r.min.x, r.max.x]),
    );
    let ys = cuts(
        rect.min.y,
        rect.max.y,
        &mut free.iter().flat_map(|r| [r.min.y, r.max.y]),
    );
    xs.windows(2).all(|x| {
        ys.windows(2).all(|y| {
            let centre = Point2::new((x[0] + x[1]) / 2.0, (y[0] + y[1]) / 2.0);
            free.iter().any(|r| contains(*r, centre))
        })
    })
}

/// Whether `point` lies in `rect`, edges included.
fn contains(rect: Rect, point: Point2<f64>) -> bool {
    (rect.min.x..=rect.max.x).contains(&point.x) && (rect.min.y..=rect.max.y).contains(&point.y)
}

/// Whether two rectangles share more than an edge.
fn overlap(a: Rect, b: Rect) -> bool {
    a.min.x < b.max.x - SLACK_CM
        && b.min.x < a.max.x - SLACK_CM
        && a.min.y < b.max.y - SLACK_CM
        && b.min.y < a.max.y - SLACK_CM
}

/// The part of `rect` inside `strip`, if it has an area.
fn clip(rect: Rect, strip: Rect) -> Option<Rect> {
    let clipped = Rect {
        min: Point2::new(rect.min.x.max(strip.min.x), rect.min.y.max(strip.min.y)),
        max: Point2::new(rect.max.x.min(strip.max.x), rect.max.y.min(strip.max.y)),
    };
    (clipped.max.x - clipped.min.x > SLACK_CM && clipped.max.y - clipped.min.y > SLACK_CM)
        .then_some(clipped)
}

/// Euclidean distance between two rectangles (0 when they touch or overlap).
fn rect_distance(a: Rect, b: Rect) -> f64 {
    let dx = (a.min.x - b.max.x).max(b.min.x - a.max.x).max(0.0);
    let dy = (a.min.y - b.max.y).max(b.min.y - a.max.y).max(0.0);
    dx.hypot(dy)
}

/// Euclidean distance from `point` to `rect` (0 inside).
fn point_distance(rect: Rect, point: Point2<f64>) -> f64 {
    rect_distance(
        rect,
        Rect {
            min: point,
            max: point,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drawing::{DrawingOptions, parse_drawing};
    use proptest::prelude::*;

    fn layout(text: &str) -> MapLayout {
        parse_drawing(text, &DrawingOptions::default()).unwrap()
    }

    /// Adds a `width` × `height` block centred at (`x`, `y`) cm as listed entry `entry`.
    fn add(layout: &mut MapLayout, entry: usize, x: f64, y: f64, width: f64, height: f64) {
        layout.add_obstacle(Obstacle {
            centre: Point2::new(x, y),
            width_cm: width,
            height_cm: height,
            place: ObstaclePlace::Listed { entry, line: 1 },
        });
    }

    fn id(name: char) -> LandmarkId {
        LandmarkId::from_name(name).unwrap()
    }

    /// A corridor 1-2 along y = 0 from x = 0 to 600, the start at x = 50.
    const LINE: &str = "1>----------2";

    #[test]
    fn a_lone_obstacle_has_its_distances_to_the_walls_as_gaps() {
        let mut layout = layout(LINE);
        add(&mut layout, 1, 300.0, 20.0, 20.0, 30.0);
        assert_eq!(
            gaps(&layout),
            [vec![Gaps {
                from: id('1'),
                to: id('2'),
                sides: [(Side::North, 15.0), (Side::South, 55.0)],
            }]]
        );
        assert_eq!(check(&layout, 12.0), Ok(()));
        // In a north-south corridor the sides are west and east.
        let mut layout = self::layout("1\nv\n|\n|\n|\n2");
        add(&mut layout, 1, -30.0, 100.0, 20.0, 20.0);
        assert_eq!(
            gaps(&layout)[0][0].sides,
            [(Side::West, 10.0), (Side::East, 70.0)]
        );
    }

    #[test]
    fn touching_obstacles_act_as_one_block() {
        let mut layout = layout(LINE);
        // Two 20 cm blocks side by side across the corridor: one 40 cm block, gaps 30 and 30.
        add(&mut layout, 1, 300.0, 10.0, 20.0, 20.0);
        add(&mut layout, 2, 300.0, -10.0, 20.0, 20.0);
        let error = check(&layout, 12.0).unwrap_err();
        assert_eq!(error.place, ObstaclePlace::Listed { entry: 1, line: 1 });
        assert_eq!(
            error.to_string(),
            "line 1: [[obstacles]] entry 1: the obstacle leaves gaps of 30 cm (north) and 30 cm \
             (south) beside it in the corridor 1-2; the robot (24 cm across) needs at least 36 \
             cm (1.5 diameters)"
        );
    }

    #[test]
    fn a_slalom_passes_when_its_obstacles_stand_far_enough_apart() {
        // 30 cm blocks alternately flush with the north and the south wall: each leaves 70 cm
        // on its open side, and the diagonal between neighbours is what the robot squeezes
        // through.
        let slalom = |spacing: f64| {
            let mut layout = layout(LINE);
            for k in 0..4 {
                let y = if k % 2 == 0 { 35.0 } else { -35.0 };
                add(
                    &mut layout,
                    k + 1,
                    150.0 + spacing * k as f64,
                    y,
                    30.0,
                    30.0,
                );
            }
            check(&layout, 12.0)
        };
        // 100 cm apart: 70 cm along, 40 cm across between them.
        assert_eq!(slalom(100.0), Ok(()));
        // 40 cm apart: 10 cm along, 40 cm across: 41.2 cm, still wide enough.
        assert_eq!(slalom(40.0), Ok(()));
        // Taller blocks, 10 cm apart along and 20 cm across: a 22.4 cm diagonal closes the way.
        let mut layout = layout(LINE);
        add(&mut layout, 1, 150.0, 30.0, 30.0, 40.0);
        add(&mut layout, 2, 190.0, -30.0, 30.0, 40.0);
        let message = check(&layout, 12.0).unwrap_err().to_string();
        assert!(
            message.contains("gaps of 0 cm (north) and 22.3 cm (south)"),
            "{message}"
        );
    }

    #[test]
    fn an_obstacle_in_a_corners_outer_quarter_closes_no_corridor() {
        // An L: 1 east to 2, 2 south to 3. North-east of 2's centre lies outside both strips.
        let mut layout = layout("1>---2\n     |\n     |\n     3");
        let two = layout.graph.node(id('2')).unwrap().position;
        add(&mut layout, 1, two.x + 30.0, two.y + 30.0, 30.0, 30.0);
        assert_eq!(gaps(&layout), [Vec::new()]);
        assert_eq!(check(&layout, 12.0), Ok(()));
        // The inner corner's rock, between the arms, is no free space.
        let mut layout = self::layout("1>---2\n     |\n     |\n     3");
        add(&mut layout, 1, two.x - 60.0, two.y - 60.0, 10.0, 10.0);
        assert!(matches!(
            check(&layout, 12.0).map_err(|e| e.kind),
            Err(ObstacleErrorKind::OutsideFreeSpace { .. })
        ));
    }

    #[test]
    fn an_obstacle_may_touch_a_wall_and_span_a_junction_and_its_corridor() {
        let mut layout = layout("1>---2---3");
        let two = layout.graph.node(id('2')).unwrap().position;
        // Flush with the north wall, from the junction square into the corridor east of it.
        add(&mut layout, 1, two.x + 40.0, two.y + 40.0, 40.0, 20.0);
        assert_eq!(check(&layout, 12.0), Ok(()));
        assert_eq!(
            gaps(&layout)[0],
            [Gaps {
                from: id('2'),
                to: id('3'),
                sides: [(Side::North, 0.0), (Side::South, 80.0)],
            }]
        );
    }

    /// Whether the robot can pass along `corridor`, found another way: union-find over the
    /// obstacles' parts in the strip, joined when closer than `minimum`, and the two walls.
    fn strip_closed(layout: &MapLayout, corridor: &Corridor, minimum: f64) -> bool {
        let from = layout.graph.node(corridor.from).unwrap().position;
        let to = layout.graph.node(corridor.to).unwrap().position;
        let east_west = from.y == to.y;
        let strip = Rect {
            min: corridor.min,
            max: corridor.max,
        };
        let parts: Vec<Rect> = layout
            .obstacles
            .iter()
            .filter_map(|o| clip(rect_of(o), strip))
            .collect();
        let n = parts.len();
        let mut parent: Vec<usize> = (0..n + 2).collect();
        fn root(parent: &mut [usize], mut i: usize) -> usize {
            while parent[i] != i {
                i = parent[i];
            }
            i
        }
        let join = |parent: &mut Vec<usize>, a: usize, b: usize| {
            let (ra, rb) = (root(parent, a), root(parent, b));
            parent[ra] = rb;
        };
        for (i, part) in parts.iter().enumerate() {
            let (low, high) = if east_west {
                (part.min.y - strip.min.y, strip.max.y - part.max.y)
            } else {
                (part.min.x - strip.min.x, strip.max.x - part.max.x)
            };
            if low < minimum - SLACK_CM {
                join(&mut parent, i, n);
            }
            if high < minimum - SLACK_CM {
                join(&mut parent, i, n + 1);
            }
            for (j, other) in parts.iter().enumerate().skip(i + 1) {
                if rect_distance(*part, *other) < minimum - SLACK_CM {
                    join(&mut parent, i, j);
                }
            }
        }
        root(&mut parent, n) == root(&mut parent, n + 1)
    }

    proptest! {
        #[test]
        fn random_obstacles_are_refused_or_stand_in_free_space_with_a_way_past(
            edges in proptest::collection::vec(any::<bool>(), 24),
            spacing in 3usize..6,
            blocks in proptest::collection::vec(
                (any::<usize>(), -45.0..45.0f64, -45.0..45.0f64, 2.0..60.0f64, 2.0..60.0f64),
                0..5,
            ),
            radius in 8.0..16.0f64,
        ) {
            let Some((text, _)) = crate::drawing::tests::lattice_drawing(&edges, spacing) else {
                return Ok(());
            };
            let mut layout = self::layout(&text);
            let cells: Vec<(usize, usize)> = layout
                .drawn_rows
                .iter()
                .flat_map(|row| {
                    row.cells
                        .iter()
                        .enumerate()
                        .filter(|(_, c)| **c != ' ')
                        .map(move |(i, _)| (row.line, i + 1))
                })
                .collect();
            for (entry, &(pick, dx, dy, width, height)) in blocks.iter().enumerate() {
                let (line, column) = cells[pick % cells.len()];
                let centre = layout.cell_centre(line, column).unwrap();
                add(&mut layout, entry + 1, centre.x + dx, centre.y + dy, width, height);
            }
            let minimum = minimum_gap_cm(radius);
            match check(&layout, radius) {
                Ok(()) => {
                    let free = free_rects(&layout);
                    for (i, obstacle) in layout.obstacles.iter().enumerate() {
                        let (min, max) = (obstacle.min(), obstacle.max());
                        for a in 0..=8 {
                            for b in 0..=8 {
                                let point = Point2::new(
                                    min.x + (max.x - min.x) * f64::from(a) / 8.0,
                                    min.y + (max.y - min.y) * f64::from(b) / 8.0,
                                );
                                prop_assert!(
                                    free.iter().any(|r| contains(*r, point)),
                                    "{:?} sticks out at {:?}\n{}", obstacle, point, text
                                );
                            }
                        }
                        for other in &layout.obstacles[..i] {
                            prop_assert!(!overlap(rect_of(obstacle), rect_of(other)));
                        }
                        for node in layout.graph.nodes() {
                            prop_assert!(!contains(rect_of(obstacle), node.position));
                        }
                        prop_assert!(
                            point_distance(rect_of(obstacle), layout.start.position)
                                >= radius - SLACK_CM
                        );
                    }
                    for corridor in &layout.corridors {
                        prop_assert!(
                            !strip_closed(&layout, corridor, minimum),
                            "{:?} closed\n{}\n{:?}", corridor, text, layout.obstacles
                        );
                    }
                }
                Err(error) => {
                    prop_assert!(!error.to_string().is_empty());
                    if let ObstacleErrorKind::NoPassableGap { gaps, .. } = error.kind {
                        let corridor = layout
                            .corridors
                            .iter()
                            .find(|c| (c.from, c.to) == (gaps.from, gaps.to))
                            .unwrap();
                        prop_assert!(strip_closed(&layout, corridor, minimum));
                        prop_assert!(gaps.widest_cm() < minimum);
                    }
                }
            }
        }
    }
}
