//! Tests of the drawing parser: the graph, walls, corridors and obstacles of small drawings, the
//! located errors of bad ones, and fuzzing with lattices, with any text and with the built-in
//! scenarios' drawings. [`lattice_drawing`] is shared with the obstacle tests.

use super::*;
use proptest::prelude::*;

/// Parses with 90 cm corridors: the geometry these tests were written for (the default is
/// wider; corridors two rows apart need a width of at most one row spacing, 100 cm).
fn parse(text: &str) -> Result<MapLayout, DrawingError> {
    let options = DrawingOptions {
        corridor_width_cm: 90.0,
        ..DrawingOptions::default()
    };
    parse_drawing(text, &options)
}

fn id(c: char) -> LandmarkId {
    LandmarkId::from_name(c).unwrap()
}

const L_SHAPE: &str = "\
1S---2
     |
     |
     3
";

#[test]
fn an_l_drawing_becomes_two_arcs_with_compass_bearings_and_lengths() {
    let layout = parse(L_SHAPE).unwrap();
    let graph = &layout.graph;
    assert_eq!(graph.nodes().len(), 3);
    assert_eq!(graph.arcs().len(), 2);
    assert_eq!(graph.heading(id('1'), id('2')), Some(PI / 2.0));
    assert_eq!(graph.heading(id('2'), id('3')), Some(-PI));
    assert_eq!(graph.heading(id('3'), id('2')), Some(0.0));
    assert_eq!(graph.length(id('1'), id('2')), Some(250.0));
    assert_eq!(graph.length(id('2'), id('3')), Some(150.0));
    // Four rows: the top row is y = 150 cm.
    assert_eq!(
        graph.node(id('1')).unwrap().position,
        Point2::new(0.0, 150.0)
    );
    assert_eq!(
        graph.node(id('3')).unwrap().position,
        Point2::new(250.0, 0.0)
    );
    assert_eq!(layout.start.position, Point2::new(50.0, 150.0));
    assert_eq!(layout.start.heading_rad, None);
    assert_eq!(layout.start.between, [(id('1'), 50.0), (id('2'), 200.0)]);
}

#[test]
fn an_l_corridor_has_six_walls_around_it() {
    let layout = parse(L_SHAPE).unwrap();
    // The outline of an L is a hexagon.
    assert_eq!(layout.world.walls.len(), 6);
    let horizontal_top = layout
        .world
        .walls
        .iter()
        .find(|w| w.a.y == 195.0 && w.b.y == 195.0)
        .unwrap();
    assert_eq!(horizontal_top.a.x.min(horizontal_top.b.x), -45.0);
    assert_eq!(horizontal_top.a.x.max(horizontal_top.b.x), 295.0);
    assert_eq!(layout.world.landmarks.len(), 3);
    assert_eq!(layout.world.landmarks[0].observable_radius_cm, 150.0);
    assert_eq!(layout.world.landmarks[0].near_radius_cm, 20.0);
}

#[test]
fn corridors_are_the_free_rectangles_of_the_arcs() {
    let layout = parse(L_SHAPE).unwrap();
    assert_eq!(
        layout.corridors,
        vec![
            Corridor {
                from: id('1'),
                to: id('2'),
                min: Point2::new(0.0, 105.0),
                max: Point2::new(250.0, 195.0),
            },
            Corridor {
                from: id('2'),
                to: id('3'),
                min: Point2::new(205.0, 0.0),
                max: Point2::new(295.0, 150.0),
            },
        ]
    );
    assert!(layout.corridors[0].contains(layout.start.position));
    assert!(!layout.corridors[1].contains(layout.start.position));
}

#[test]
fn obstacles_are_square_blocks_of_four_walls() {
    let layout = parse("1>-o--2").unwrap();
    assert_eq!(layout.obstacles.len(), 1);
    assert_eq!(layout.obstacles[0].centre, Point2::new(150.0, 0.0));
    // A straight corridor is a rectangle: 4 walls, plus 4 for the block.
    assert_eq!(layout.world.walls.len(), 8);
    assert_eq!(layout.start.heading_rad, Some(PI / 2.0));
    assert_eq!(layout.graph.length(id('1'), id('2')), Some(300.0));
}

#[test]
fn a_crossroads_has_twelve_walls_and_four_arcs() {
    let layout = parse("    1\n    |\n    |\n2---5---3\n    |\n    S\n    |\n    4\n").unwrap();
    assert_eq!(layout.graph.arcs().len(), 4);
    assert_eq!(layout.graph.neighbours(id('5')).len(), 4);
    assert_eq!(layout.world.walls.len(), 12);
}

#[test]
fn comments_and_lowercase_ids_are_read() {
    let layout = parse(
        "# a comment line\n\n  a---b # trailing comment\n  |   |\n  ^   |\n  |   |\n  c---d\n",
    )
    .unwrap();
    assert_eq!(layout.graph.arcs().len(), 4);
    assert!(layout.graph.contains(LandmarkId(0xA)));
    assert_eq!(layout.start.line, 5);
    assert_eq!(layout.start.column, 3);
    assert_eq!(layout.start.heading_rad, Some(0.0));
    assert_eq!(layout.rows, 5);
}

/// Each bad drawing and the message it must give.
#[test]
fn bad_drawings_give_the_line_column_and_what_is_wrong() {
    let cases: &[(&str, &str)] = &[
        (
            "1-S-+\n    |\n    2",
            "line 1, column 5: corner carries no landmark (write a landmark ID there)",
        ),
        (
            "1-S-+-2\n    |\n    3",
            "line 1, column 5: junction carries no landmark (write a landmark ID there)",
        ),
        (
            "1-S-2-+",
            "line 1, column 7: dead end carries no landmark (write a landmark ID there)",
        ),
        (
            "1-S-2--",
            "line 1, column 7: line ends without a landmark (a dead end needs a landmark ID at its last cell)",
        ),
        (
            "1-S-2\n\n\n|\n3",
            "line 4, column 1: line ends without a landmark (a dead end needs a landmark ID at its last cell)",
        ),
        (
            "1-S--|\n     |\n     2",
            "line 1, column 5: horizontal line runs into a vertical line (where lines meet, write a landmark ID)",
        ),
        (
            "1-S---2\n   |\n   3",
            "line 2, column 4: vertical line runs into a horizontal line (where lines meet, write a landmark ID)",
        ),
        (
            "1-S-2\n\n\n\n1---3",
            "line 5, column 1: landmark 1 appears twice (first at line 1, column 1)",
        ),
        (
            "1-S-*-2",
            "line 1, column 5: unknown character '*': draw corridors with - and |, landmarks with 0-9 and A-Z except S, obstacles with o, the start with S > < ^ v",
        ),
        (
            "1-S-x-2",
            "line 1, column 5: lowercase 'x' (name landmarks with capitals: only a-f are read as A-F; o is an obstacle and v a start)",
        ),
        (
            "G-S-2\n\n\n\nG---3",
            "line 5, column 1: landmark G appears twice (first at line 1, column 1)",
        ),
        (
            "1-S-Z\n\n\n    Y",
            "line 4, column 5: landmark Y stands on no corridor",
        ),
        (
            "1-S-\t-2",
            "line 1, column 5: tab character (draw with spaces)",
        ),
        (
            "1-S-2\n\n\n\n3-S-4",
            "line 5, column 3: more than one start (the first is at line 1, column 3)",
        ),
        (
            "1---2",
            "line 1, column 1: no start (mark the robot's start on a corridor cell with S or an arrow > < ^ v)",
        ),
        (
            "# only a comment\n\n",
            "line 1, column 1: the drawing has no corridors",
        ),
        (
            "1-S-2\n\n\n    7",
            "line 4, column 5: landmark 7 stands on no corridor",
        ),
        (
            "1-S-2\n\n\n  o",
            "line 4, column 3: 'o' stands on no corridor",
        ),
        (
            "1-o-2\n  |\n  S\n  |\n  3",
            "line 1, column 3: 'o' must sit on a straight corridor cell, not where lines meet or turn",
        ),
        (
            "1-S-o",
            "line 1, column 5: dead end carries no landmark (write a landmark ID there)",
        ),
        (
            "1-S-2\n3---4",
            "line 2, column 2: corridor too close to the one at line 1, column 2: at corridor_width_cm 90 their centre lines must be more than 90 cm apart (leave more blank cells between them)",
        ),
    ];
    for (drawing, message) in cases {
        let error = parse(drawing).unwrap_err();
        assert_eq!(error.to_string(), *message, "drawing:\n{drawing}");
    }
}

/// Each character that means nothing and how the message shows it: itself when it prints
/// as itself, else by code point and name.
#[test]
fn an_unknown_character_is_shown_by_its_code_point_when_it_does_not_print_as_itself() {
    let cases = [
        ('*', "'*'"),
        ('\u{a0}', "U+00A0 (no-break space)"),
        ('\u{200b}', "U+200B (zero width space)"),
        ('\u{feff}', "U+FEFF (byte order mark)"),
        ('\u{1}', "U+0001"),
        ('\r', "U+000D (carriage return)"),
        ('\u{301}', "U+0301"),
        ('\u{2013}', "'\u{2013}' (U+2013)"),
        ('é', "'é' (U+00E9)"),
        (
            '\u{fffd}',
            "U+FFFD (replacement character: the file was not saved as UTF-8)",
        ),
    ];
    for (c, shown) in cases {
        let drawing = format!("1-S-{c}-2");
        assert_eq!(
            parse(&drawing).unwrap_err().to_string(),
            format!(
                "line 1, column 5: unknown character {shown}: draw corridors with - and |, \
                 landmarks with 0-9 and A-Z except S, obstacles with o, the start with S > \
                 < ^ v"
            ),
            "U+{:04X}",
            u32::from(c)
        );
    }
    assert_eq!(quoted("1\u{a0}2"), "'1<U+00A0>2'");
    assert_eq!(quoted("É"), "'É'");
}

/// A drawing is refused at the line where it grows past its limits, and one at the limits
/// is read. Blank and comment lines around it do not count.
#[test]
fn a_drawing_beyond_its_rows_columns_or_obstacles_is_refused_where_it_grows_too_large() {
    let error = |text: &str| parse(text).unwrap_err().to_string();
    let long_row = format!("1S{}2", "-".repeat(MAX_DRAWING_COLUMNS - 3));
    assert!(parse(&long_row).is_ok(), "1000 columns");
    assert_eq!(
        error(&format!("{long_row}-")),
        "line 1, column 1001: the row is longer than 1000 columns (a drawing is at most 1000 \
         rows of 1000 columns)"
    );
    // A vertical corridor of 1000 rows, with blank and comment lines around it.
    let column = |rows: usize| {
        let mut text = String::from("\n\n# a comment\n1\nS\n");
        text.push_str(&"|\n".repeat(rows - 3));
        text.push_str("2\n\n\n");
        text
    };
    assert!(parse(&column(MAX_DRAWING_ROWS)).is_ok(), "1000 rows");
    assert_eq!(
        error(&column(MAX_DRAWING_ROWS + 1)),
        "line 1004, column 1: the drawing has more than 1000 rows (a drawing is at most 1000 \
         rows of 1000 columns)"
    );
    // A hundred thousand blank lines cost nothing and are not rows.
    let padded = format!("{}1S---2{}", "\n".repeat(100_000), "\n".repeat(100_000));
    assert_eq!(parse(&padded).unwrap().rows, 1);
    let obstacles = |count: usize| format!("1S{}2", "-o".repeat(count));
    assert!(parse(&obstacles(MAX_OBSTACLES)).is_ok(), "200 obstacles");
    assert_eq!(
        error(&obstacles(MAX_OBSTACLES + 1)),
        "line 1, column 404: more than 200 obstacles: a map holds at most 200, drawn and \
         listed"
    );
}

#[test]
fn corridors_two_rows_apart_are_far_enough_at_ninety_centimetres() {
    assert!(parse("1-S-2\n\n3---4").is_ok());
    let wide = DrawingOptions {
        corridor_width_cm: 100.0,
        ..DrawingOptions::default()
    };
    // Exactly one corridor width apart: their free space would touch.
    assert!(matches!(
        parse_drawing("1-S-2\n\n3---4", &wide).map_err(|e| e.kind),
        Err(DrawingErrorKind::CorridorsTooClose { .. })
    ));
}

#[test]
fn a_cell_is_named_by_its_line_and_column_as_error_messages_count_them() {
    let layout = parse("# a comment\n\n1S-o2\n    |\n    3\n").unwrap();
    assert_eq!(layout.cell_centre(3, 1), Ok(Point2::new(0.0, 100.0)));
    assert_eq!(layout.cell_centre(5, 5), Ok(Point2::new(200.0, 0.0)));
    assert_eq!(layout.cell_centre(4, 1), Err(NoCell::Blank));
    assert_eq!(layout.cell_centre(3, 6), Err(NoCell::Blank));
    assert_eq!(layout.cell_centre(3, 0), Err(NoCell::Blank));
    let not_a_row = Err(NoCell::NotARow {
        first_line: 3,
        last_line: 5,
    });
    assert_eq!(layout.cell_centre(1, 1), not_a_row);
    assert_eq!(layout.cell_centre(6, 1), not_a_row);
    assert_eq!(
        layout.obstacles[0].place,
        ObstaclePlace::Drawn { line: 3, column: 4 }
    );
    let mut shifted = layout.clone();
    shifted.shift_lines(10);
    assert_eq!(shifted.cell_centre(13, 1), Ok(Point2::new(0.0, 100.0)));
    assert_eq!(shifted.start.line, 13);
    assert_eq!(
        shifted.obstacles[0].place,
        ObstaclePlace::Drawn {
            line: 13,
            column: 4
        }
    );
}

#[test]
fn landmarks_beyond_f_are_capital_letters_and_keep_their_names() {
    let layout = parse("G>-H-Z\n|\n|\nR---0").unwrap();
    let names: Vec<String> = layout
        .graph
        .nodes()
        .iter()
        .map(|node| node.id.to_string())
        .collect();
    assert_eq!(names, ["0", "G", "H", "R", "Z"]);
    assert_eq!(layout.graph.length(id('G'), id('R')), Some(150.0));
    assert_eq!(layout.start.between[0].0, id('G'));
}

#[test]
fn a_plus_where_the_line_runs_straight_is_just_a_line() {
    let layout = parse("1-S-+-2").unwrap();
    assert_eq!(layout.graph.length(id('1'), id('2')), Some(300.0));
}

/// Draws landmarks on a 4×4 lattice, `spacing` cells apart, joined where `edges` says, and
/// the start on the first drawn arc. `None` when no arc is drawn.
pub(crate) fn lattice_drawing(edges: &[bool], spacing: usize) -> Option<(String, usize)> {
    let size = 3 * spacing + 1;
    let mut grid = vec![vec![' '; size]; size];
    let mut count = 0;
    let mut k = 0;
    let mut used = [false; 16];
    for i in 0..16usize {
        let (c, r) = ((i % 4) * spacing, (i / 4) * spacing);
        if i % 4 < 3 {
            if edges[k] {
                for step in 1..spacing {
                    grid[r][c + step] = '-';
                }
                used[i] = true;
                used[i + 1] = true;
                count += 1;
            }
            k += 1;
        }
        if i / 4 < 3 {
            if edges[k] {
                for step in 1..spacing {
                    grid[r + step][c] = '|';
                }
                used[i] = true;
                used[i + 4] = true;
                count += 1;
            }
            k += 1;
        }
    }
    for (i, &is_used) in used.iter().enumerate() {
        if is_used {
            let (c, r) = ((i % 4) * spacing, (i / 4) * spacing);
            grid[r][c] = char::from_digit(i as u32, 16).unwrap().to_ascii_uppercase();
        }
    }
    let first = grid
        .iter_mut()
        .flat_map(|row| row.iter_mut())
        .find(|c| **c == '-' || **c == '|')?;
    *first = 'S';
    let text = grid
        .iter()
        .map(|row| row.iter().collect::<String>())
        .collect::<Vec<_>>()
        .join("\n");
    Some((text, count))
}

proptest! {
    #[test]
    fn every_lattice_drawing_converts_into_closed_walls_clear_of_its_landmarks(
        edges in proptest::collection::vec(any::<bool>(), 24),
        spacing in 3usize..6,
    ) {
        let Some((text, count)) = lattice_drawing(&edges, spacing) else { return Ok(()) };
        let layout = parse(&text).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        prop_assert_eq!(layout.graph.arcs().len(), count);
        prop_assert_eq!(layout.corridors.len(), count);
        for arc in layout.graph.arcs() {
            prop_assert!((arc.length_cm - spacing as f64 * 50.0).abs() < 1e-9);
        }
        // The boundary is closed: every wall end is shared by exactly two walls.
        let walls = &layout.world.walls;
        for wall in walls {
            for end in [wall.a, wall.b] {
                let sharing = walls.iter().filter(|w| w.a == end || w.b == end).count();
                prop_assert_eq!(sharing, 2, "{:?}\n{}", end, text);
            }
        }
        // Every landmark has half a corridor width of free space around it.
        for node in layout.graph.nodes() {
            for wall in walls {
                let distance = segment_distance(node.position, wall);
                prop_assert!(distance >= 45.0 - 1e-9, "{:?} {:?}", node, wall);
            }
        }
    }
}

/// Characters a drawing is made of, weighted toward lines and rock, with the mistakes people
/// make: tabs, lowercase letters, look-alikes and invisible characters.
fn drawing_char() -> impl Strategy<Value = char> {
    prop::sample::select(vec![
        '-', '-', '-', '-', '|', '|', '|', ' ', ' ', ' ', ' ', ' ', '+', 'o', 'S', '>', '<', '^',
        'v', '1', '2', '3', '4', '7', 'A', 'G', 'Z', 'a', 'x', '#', '\t', '\u{a0}', '\u{2013}',
        '\u{feff}', '\r', '\u{0}',
    ])
}

/// Any drawing error is located inside the text and prints no invisible character.
fn check_error(text: &str, error: &DrawingError) -> Result<(), TestCaseError> {
    let lines = text.lines().count().max(1);
    prop_assert!(
        (1..=lines).contains(&error.line),
        "line {} of {}",
        error.line,
        lines
    );
    prop_assert!(error.column >= 1);
    let message = error.to_string();
    prop_assert!(
        !message.chars().any(|c| CharName(c).is_invisible()),
        "{:?}",
        message
    );
    Ok(())
}

/// What every layout the parser returns must be: finite walls, named landmarks within the
/// limits, each on an arc, a start between two landmarks of the graph.
fn check_layout(layout: &MapLayout) -> Result<(), TestCaseError> {
    prop_assert!(layout.rows <= MAX_DRAWING_ROWS && layout.columns <= MAX_DRAWING_COLUMNS);
    prop_assert!(layout.graph.nodes().len() <= LandmarkId::NAMED as usize);
    prop_assert!(layout.obstacles.len() <= MAX_OBSTACLES);
    for wall in &layout.world.walls {
        prop_assert!(
            wall.a
                .coords
                .iter()
                .chain(wall.b.coords.iter())
                .all(|c| c.is_finite())
        );
    }
    for node in layout.graph.nodes() {
        prop_assert!(!layout.graph.neighbours(node.id).is_empty());
    }
    for (id, distance) in layout.start.between {
        prop_assert!(layout.graph.contains(id) && distance.is_finite());
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// Fuzzing: any text of up to 40 × 40 characters is a layout or a located
    /// error, never a panic.
    #[test]
    fn any_text_is_a_layout_or_a_located_error(
        rows in proptest::collection::vec(proptest::collection::vec(drawing_char(), 0..40), 0..40),
    ) {
        let text: Vec<String> = rows.into_iter().map(|row| row.into_iter().collect()).collect();
        let text = text.join("\n");
        match parse(&text) {
            Ok(layout) => check_layout(&layout)?,
            Err(error) => check_error(&text, &error)?,
        }
    }

    /// Fuzzing: a built-in scenario's drawing with a few cells changed reaches
    /// the deeper checks (connections, spacing, the graph); still a layout or a located
    /// error.
    #[test]
    fn a_real_drawing_with_cells_changed_is_a_layout_or_a_located_error(
        which in 0usize..5,
        changes in proptest::collection::vec((any::<prop::sample::Index>(), drawing_char()), 1..6),
    ) {
        let source = crate::scenario::builtin()[which].source;
        let start = source.find("'''\n").unwrap() + 4;
        let end = start + source[start..].find("'''").unwrap();
        let mut cells: Vec<char> = source[start..end].chars().collect();
        for (at, c) in changes {
            let at = at.index(cells.len());
            cells[at] = c;
        }
        let text: String = cells.into_iter().collect();
        match parse_drawing(&text, &DrawingOptions::default()) {
            Ok(layout) => check_layout(&layout)?,
            Err(error) => check_error(&text, &error)?,
        }
    }
}

fn segment_distance(p: Point2<f64>, wall: &Wall) -> f64 {
    let ab = wall.b - wall.a;
    let t = ((p - wall.a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
    (p - (wall.a + ab * t)).norm()
}
