//! The handwriting map interface as text (paper 6.2): a plain-text line drawing of corridors with
//! landmark IDs on it, converted into both the simulated world and the robot's graph map.
//!
//! # The drawing
//!
//! | character | meaning |
//! |---|---|
//! | `-` | a horizontal corridor |
//! | `\|` | a vertical corridor |
//! | `0`-`9`, `A`-`Z` except `S` | a landmark, named by that character, on a corridor (`a`-`f` are read as `A`-`F`, as older drawings wrote them) |
//! | `+` | a place where lines meet; only valid where the line runs straight through it |
//! | `o` | an obstacle on a corridor: the line continues through it |
//! | `S` | the robot's start, on a corridor (its heading comes from the scenario) |
//! | `>` `<` `^` `v` | the start, facing east, west, north or south |
//! | space | rock |
//! | `#` | a comment to the end of the line; a line that is only a comment is no row |
//!
//! Each character is a square cell `cell_cm` wide and high. Cell (column c, row r), counted from
//! 0 at the top left, has its centre at world (c · cell, (rows - 1 - r) · cell): x east, y north,
//! the bottom row at y = 0. North is up.
//!
//! Rules. Every junction (three or four lines meet), corner (a line turns) and dead end carries
//! a landmark, so every arc of the graph is one straight line between two landmarks. Two cells
//! that touch along a line connect when both accept the direction: `-` connects only east and
//! west, `|` only north and south, everything else in all four directions (so two adjacent
//! landmarks are joined by a zero-dash line). Obstacles and the start sit on straight corridor
//! cells. Parallel corridors must be far enough apart that their free space does not merge:
//! their centre lines more than `corridor_width_cm` apart.
//!
//! Size. A drawing has at most [`MAX_DRAWING_ROWS`] rows and [`MAX_DRAWING_COLUMNS`] columns
//! (comment lines and the blank lines around it not counted) and at most [`MAX_OBSTACLES`]
//! obstacles; a larger one is refused at the line where it grows too large, before the grid is
//! built, so that parsing a drawing never holds more than about 16 bytes per cell of that
//! limit. A character that means nothing is named by its code point when it does not print as
//! itself: `unknown character U+00A0 (no-break space)`.
//!
//! Landmarks. A map has at most 35: `0`-`9` and `A`-`Z` except `S`, which marks the start (`O`
//! is a landmark, `o` an obstacle; `V` a landmark, `v` a start). Their [`LandmarkId`]s are the
//! characters in base 36 (`A` is 10, `G` 16), so `0`-`F` mean what they meant when IDs were hex
//! digits, and every ID prints as the character drawn.
//!
//! # The world
//!
//! Free space is the union of one rectangle per arc (its centre line widened to the corridor
//! width) and a square of corridor width at each landmark; the boundary of that union becomes the
//! walls, collinear pieces merged (computed exactly on the rectangles' own coordinates, not on a
//! raster). An obstacle `o` is a square block `obstacle_cm` on a side, centred on its cell, four
//! walls; a scenario may add more anywhere in free space (see [`crate::scenario`]), and
//! [`crate::obstacle::check`] says whether each stands in free space and leaves the robot a way
//! past. Lines and columns in a layout are those of the file that holds the drawing. A landmark
//! sits at its cell centre.

use crate::bounds::{MAX_CORRIDOR_CELLS, MAX_DRAWING_COLUMNS, MAX_DRAWING_ROWS, MAX_OBSTACLES};
use crate::graph::{GraphArc, GraphMap, Node};
pub use crate::options::DrawingOptions;
use driver_sim::{Landmark, Wall, World};
use frames::{LandmarkId, wrap_angle};
use nalgebra::Point2;
use std::collections::{HashMap, VecDeque};
use std::f64::consts::PI;
use std::fmt;

/// A character as a message shows it: `'x'` when it prints as itself; else its code point and,
/// for the usual invisible ones, its name, `U+00A0 (no-break space)`. A printable character
/// beyond ASCII gets its code point beside it, `'–' (U+2013)`, since a look-alike (an en dash
/// for a `-`) is the usual mistake.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CharName(pub char);

impl CharName {
    /// The name of an invisible or confusable character, if it has a usual one.
    fn name(self) -> Option<&'static str> {
        Some(match self.0 {
            '\0' => "null",
            '\u{7}' => "bell",
            '\u{8}' => "backspace",
            '\u{b}' => "vertical tab",
            '\u{c}' => "form feed",
            '\r' => "carriage return",
            '\u{1b}' => "escape",
            '\u{7f}' => "delete",
            '\u{85}' => "next line",
            '\u{a0}' => "no-break space",
            '\u{ad}' => "soft hyphen",
            '\u{2002}' => "en space",
            '\u{2003}' => "em space",
            '\u{2007}' => "figure space",
            '\u{2009}' => "thin space",
            '\u{200a}' => "hair space",
            '\u{200b}' => "zero width space",
            '\u{200c}' => "zero width non-joiner",
            '\u{200d}' => "zero width joiner",
            '\u{200e}' => "left-to-right mark",
            '\u{200f}' => "right-to-left mark",
            '\u{2028}' => "line separator",
            '\u{2029}' => "paragraph separator",
            '\u{202f}' => "narrow no-break space",
            '\u{2060}' => "word joiner",
            '\u{3000}' => "ideographic space",
            '\u{feff}' => "byte order mark",
            '\u{fffd}' => "replacement character: the file was not saved as UTF-8",
            _ => return None,
        })
    }

    /// Whether the character shows nothing, or nothing of its own, on a terminal: controls,
    /// spaces other than the plain one, format characters, lone combining marks.
    fn is_invisible(self) -> bool {
        let c = self.0;
        c.is_control()
            || (c.is_whitespace() && c != ' ')
            || matches!(
                u32::from(c),
                0xad | 0x300..=0x36f
                    | 0x200b..=0x200f
                    | 0x202a..=0x202e
                    | 0x2060..=0x206f
                    | 0xfe00..=0xfe0f
                    | 0xfeff
                    | 0xfff9..=0xfffb
                    | 0xe0000..=0xe007f
            )
    }
}

impl fmt::Display for CharName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let code = u32::from(self.0);
        match self.name() {
            Some(name) => write!(f, "U+{code:04X} ({name})"),
            None if self.is_invisible() => write!(f, "U+{code:04X}"),
            None if self.0.is_ascii() => write!(f, "'{}'", self.0),
            None => write!(f, "'{}' (U+{code:04X})", self.0),
        }
    }
}

/// A text as a message shows it: in quotes, each character that does not print as itself
/// replaced by its code point in angle brackets (`'1<U+00A0>'`).
pub fn quoted(text: &str) -> String {
    let mut out = String::from("'");
    for c in text.chars() {
        let name = CharName(c);
        if name.is_invisible() || name.name().is_some() {
            out.push_str(&format!("<U+{:04X}>", u32::from(c)));
        } else {
            out.push(c);
        }
    }
    out.push('\'');
    out
}

/// What is wrong with a drawing.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DrawingErrorKind {
    /// A character that means nothing in a drawing.
    #[error(
        "unknown character {}: draw corridors with - and |, landmarks with 0-9 and A-Z \
         except S, obstacles with o, the start with S > < ^ v",
        CharName(*.0)
    )]
    UnknownCharacter(char),
    /// More rows than [`MAX_DRAWING_ROWS`].
    #[error(
        "the drawing has more than {MAX_DRAWING_ROWS} rows (a drawing is at most \
         {MAX_DRAWING_ROWS} rows of {MAX_DRAWING_COLUMNS} columns)"
    )]
    TooManyRows,
    /// A row longer than [`MAX_DRAWING_COLUMNS`].
    #[error(
        "the row is longer than {MAX_DRAWING_COLUMNS} columns (a drawing is at most \
         {MAX_DRAWING_ROWS} rows of {MAX_DRAWING_COLUMNS} columns)"
    )]
    TooManyColumns,
    /// More obstacles than [`MAX_OBSTACLES`].
    #[error(
        "more than {MAX_OBSTACLES} obstacles: a map holds at most {MAX_OBSTACLES}, drawn and listed"
    )]
    TooManyObstacles,
    /// A lowercase letter other than `a`-`f` (landmarks) and `o`, `v` (obstacle, start).
    #[error(
        "lowercase '{0}' (name landmarks with capitals: only a-f are read as A-F; o is an \
         obstacle and v a start)"
    )]
    LowercaseLandmark(char),
    /// A tab: its width is ambiguous.
    #[error("tab character (draw with spaces)")]
    Tab,
    /// Three or four lines meet at a cell with no landmark.
    #[error("junction carries no landmark (write a landmark ID there)")]
    JunctionWithoutLandmark,
    /// A line turns at a cell with no landmark.
    #[error("corner carries no landmark (write a landmark ID there)")]
    CornerWithoutLandmark,
    /// A line ends at a `+`, obstacle or start with no landmark.
    #[error("dead end carries no landmark (write a landmark ID there)")]
    DeadEndWithoutLandmark,
    /// A `-` or `|` with nothing to connect to on one side.
    #[error("line ends without a landmark (a dead end needs a landmark ID at its last cell)")]
    DanglingLine,
    /// A `-` runs into a `|`.
    #[error("horizontal line runs into a vertical line (where lines meet, write a landmark ID)")]
    HorizontalMeetsVertical,
    /// A `|` runs into a `-`.
    #[error("vertical line runs into a horizontal line (where lines meet, write a landmark ID)")]
    VerticalMeetsHorizontal,
    /// A `+`, obstacle or start with no line through it.
    #[error("'{0}' stands on no corridor")]
    OffCorridor(char),
    /// An obstacle or start where lines meet or turn.
    #[error("'{0}' must sit on a straight corridor cell, not where lines meet or turn")]
    NotOnStraightCorridor(char),
    /// A landmark with no line to it.
    #[error("landmark {0} stands on no corridor")]
    IsolatedLandmark(LandmarkId),
    /// An ID drawn twice.
    #[error("landmark {id} appears twice (first at line {first_line}, column {first_column})")]
    DuplicateLandmark {
        /// The ID.
        id: LandmarkId,
        /// Line of its first appearance, 1-based.
        first_line: usize,
        /// Column of its first appearance, 1-based.
        first_column: usize,
    },
    /// A second start marker.
    #[error("more than one start (the first is at line {first_line}, column {first_column})")]
    SecondStart {
        /// Line of the first start, 1-based.
        first_line: usize,
        /// Column of the first start, 1-based.
        first_column: usize,
    },
    /// No start marker.
    #[error("no start (mark the robot's start on a corridor cell with S or an arrow > < ^ v)")]
    NoStart,
    /// Nothing drawn.
    #[error("the drawing has no corridors")]
    Empty,
    /// Two corridors so close that their free space would merge.
    #[error(
        "corridor too close to the one at line {other_line}, column {other_column}: at \
         corridor_width_cm {corridor_width_cm} their centre lines must be more than \
         {corridor_width_cm} cm apart (leave more blank cells between them)"
    )]
    CorridorsTooClose {
        /// Line of the other corridor's cell, 1-based.
        other_line: usize,
        /// Column of the other corridor's cell, 1-based.
        other_column: usize,
        /// The corridor width in use, cm.
        corridor_width_cm: f64,
    },
}

/// A drawing error at a 1-based line and column (columns count characters).
#[derive(Clone, Debug, PartialEq)]
pub struct DrawingError {
    /// Line in the drawing text, 1-based.
    pub line: usize,
    /// Column, 1-based, in characters.
    pub column: usize,
    /// What is wrong.
    pub kind: DrawingErrorKind,
}

impl fmt::Display for DrawingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "line {}, column {}: {}",
            self.line, self.column, self.kind
        )
    }
}

impl std::error::Error for DrawingError {}

impl DrawingError {
    /// The same error with every line number moved down by `lines`: for a drawing that starts
    /// after `lines` lines of a larger file.
    pub(crate) fn shifted(self, lines: usize) -> DrawingError {
        let kind = match self.kind {
            DrawingErrorKind::DuplicateLandmark {
                id,
                first_line,
                first_column,
            } => DrawingErrorKind::DuplicateLandmark {
                id,
                first_line: first_line + lines,
                first_column,
            },
            DrawingErrorKind::SecondStart {
                first_line,
                first_column,
            } => DrawingErrorKind::SecondStart {
                first_line: first_line + lines,
                first_column,
            },
            DrawingErrorKind::CorridorsTooClose {
                other_line,
                other_column,
                corridor_width_cm,
            } => DrawingErrorKind::CorridorsTooClose {
                other_line: other_line + lines,
                other_column,
                corridor_width_cm,
            },
            other => other,
        };
        DrawingError {
            line: self.line + lines,
            column: self.column,
            kind,
        }
    }
}

/// The free rectangle of one arc, for telling which corridor the robot is in. It runs from the
/// centre of one landmark's cell to the other's and is `corridor_width_cm` wide, so it overlaps
/// the junction squares at its ends by half a corridor width.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Corridor {
    /// The smaller landmark ID of the arc.
    pub from: LandmarkId,
    /// The larger landmark ID of the arc.
    pub to: LandmarkId,
    /// Lower left corner, world cm.
    pub min: Point2<f64>,
    /// Upper right corner, world cm.
    pub max: Point2<f64>,
}

impl Corridor {
    /// Whether `point` (world cm) lies in the rectangle, edges included.
    pub fn contains(&self, point: Point2<f64>) -> bool {
        (self.min.x..=self.max.x).contains(&point.x) && (self.min.y..=self.max.y).contains(&point.y)
    }
}

/// An obstacle block: an axis-aligned rectangle, four walls.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obstacle {
    /// Centre, world cm.
    pub centre: Point2<f64>,
    /// Extent east-west, cm.
    pub width_cm: f64,
    /// Extent north-south, cm.
    pub height_cm: f64,
    /// Where it was given, for messages.
    pub place: ObstaclePlace,
}

impl Obstacle {
    /// Lower left (south-west) corner, world cm.
    pub fn min(&self) -> Point2<f64> {
        Point2::new(
            self.centre.x - self.width_cm / 2.0,
            self.centre.y - self.height_cm / 2.0,
        )
    }

    /// Upper right (north-east) corner, world cm.
    pub fn max(&self) -> Point2<f64> {
        Point2::new(
            self.centre.x + self.width_cm / 2.0,
            self.centre.y + self.height_cm / 2.0,
        )
    }

    /// Its four walls, counter-clockwise from the south-west corner.
    pub fn walls(&self) -> [Wall; 4] {
        let (min, max) = (self.min(), self.max());
        let corners = [
            min,
            Point2::new(max.x, min.y),
            max,
            Point2::new(min.x, max.y),
        ];
        std::array::from_fn(|i| Wall {
            a: corners[i],
            b: corners[(i + 1) % 4],
        })
    }
}

/// Where an obstacle was given: what its messages name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObstaclePlace {
    /// An `o` in the drawing.
    Drawn {
        /// 1-based line in the file that holds the drawing (the scenario file when the drawing
        /// is inline).
        line: usize,
        /// 1-based column, in characters.
        column: usize,
    },
    /// An entry of a scenario's `[[obstacles]]`.
    Listed {
        /// 1-based index among the entries.
        entry: usize,
        /// 1-based line of the scenario file where the entry starts.
        line: usize,
    },
}

impl ObstaclePlace {
    /// The obstacle as another message refers to it: `the obstacle drawn at line 5, column 9`
    /// or `the obstacle of [[obstacles]] entry 2 (line 30)`.
    pub fn reference(&self) -> String {
        match self {
            ObstaclePlace::Drawn { line, column } => {
                format!("the obstacle drawn at line {line}, column {column}")
            }
            ObstaclePlace::Listed { entry, line } => {
                format!("the obstacle of [[obstacles]] entry {entry} (line {line})")
            }
        }
    }
}

/// The start of a message about the obstacle: `line 5, column 9` or
/// `line 30: [[obstacles]] entry 2`.
impl fmt::Display for ObstaclePlace {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ObstaclePlace::Drawn { line, column } => write!(f, "line {line}, column {column}"),
            ObstaclePlace::Listed { entry, line } => {
                write!(f, "line {line}: [[obstacles]] entry {entry}")
            }
        }
    }
}

/// One row of the drawing as read, comments cut: what a cell named by line and column is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DrawnRow {
    /// 1-based line in the file that holds the drawing.
    pub line: usize,
    /// Its characters, one per cell from column 1.
    pub cells: Vec<char>,
}

/// Why a line and column name no drawn cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NoCell {
    /// The line is no row of the drawing (before it, after it, or a comment line).
    NotARow {
        /// The drawing's first row's line.
        first_line: usize,
        /// The drawing's last row's line.
        last_line: usize,
    },
    /// The cell is blank (rock), or past the end of its line.
    Blank,
}

/// Where the robot starts, as drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrawnStart {
    /// Centre of the start cell, world cm.
    pub position: Point2<f64>,
    /// Compass bearing of an arrow marker, radians; `None` for `S`.
    pub heading_rad: Option<f64>,
    /// The two landmarks at the ends of the start's corridor, each with its distance (cm) from
    /// the start, nearer first (ties: smaller ID first).
    pub between: [(LandmarkId, f64); 2],
    /// 1-based line of the marker in the file that holds the drawing.
    pub line: usize,
    /// 1-based column of the marker.
    pub column: usize,
}

/// A drawing converted: the simulated world, the robot's map, and what the engine and renderer
/// need besides.
#[derive(Clone, Debug, PartialEq)]
pub struct MapLayout {
    /// Walls, obstacle edges and landmarks for the simulator.
    pub world: World,
    /// The true graph map (map directions as drawn).
    pub graph: GraphMap,
    /// The free rectangle of every arc, in the order of `graph.arcs()`.
    pub corridors: Vec<Corridor>,
    /// Every obstacle block (their edges are in `world.walls` too): the drawn ones in reading
    /// order, then a scenario's listed ones.
    pub obstacles: Vec<Obstacle>,
    /// The start marker.
    pub start: DrawnStart,
    /// The options the layout was built with.
    pub options: DrawingOptions,
    /// Rows of the drawing (after blank rows at top and bottom are dropped).
    pub rows: usize,
    /// Columns of the drawing (its widest row).
    pub columns: usize,
    /// The drawing's rows as read, top first.
    pub drawn_rows: Vec<DrawnRow>,
}

impl MapLayout {
    /// World position (cm) of the centre of the cell at a 1-based `line` (as in `drawn_rows`)
    /// and `column`, if something is drawn there.
    pub fn cell_centre(&self, line: usize, column: usize) -> Result<Point2<f64>, NoCell> {
        let not_a_row = NoCell::NotARow {
            first_line: self.drawn_rows.first().map_or(1, |row| row.line),
            last_line: self.drawn_rows.last().map_or(1, |row| row.line),
        };
        let row = self
            .drawn_rows
            .iter()
            .position(|row| row.line == line)
            .ok_or(not_a_row)?;
        let drawn = column
            .checked_sub(1)
            .and_then(|index| self.drawn_rows[row].cells.get(index))
            .is_some_and(|&c| c != ' ');
        if !drawn {
            return Err(NoCell::Blank);
        }
        Ok(Point2::new(
            (column - 1) as f64 * self.options.cell_cm,
            (self.rows - 1 - row) as f64 * self.options.cell_cm,
        ))
    }

    /// Adds an obstacle and its walls.
    pub(crate) fn add_obstacle(&mut self, obstacle: Obstacle) {
        self.world.walls.extend(obstacle.walls());
        self.obstacles.push(obstacle);
    }

    /// The same layout with every line moved down by `lines`: for a drawing that starts after
    /// `lines` lines of a larger file.
    pub(crate) fn shift_lines(&mut self, lines: usize) {
        self.start.line += lines;
        for row in &mut self.drawn_rows {
            row.line += lines;
        }
        for obstacle in &mut self.obstacles {
            if let ObstaclePlace::Drawn { line, .. } = &mut obstacle.place {
                *line += lines;
            }
        }
    }
}

/// Converts a drawing into a world, a graph map and corridor rectangles. `options` must hold
/// positive finite sizes (the scenario loader checks them); errors name the drawing's own line
/// and column.
pub fn parse_drawing(text: &str, options: &DrawingOptions) -> Result<MapLayout, DrawingError> {
    let grid = Grid::read(text)?;
    grid.check_connections()?;
    grid.check_spacing(options)?;
    let start_cell = grid.start.ok_or(DrawingError {
        line: 1,
        column: 1,
        kind: DrawingErrorKind::NoStart,
    })?;
    Ok(grid.build(start_cell, options))
}

/// The four directions in the drawing, north up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Direction {
    North,
    East,
    South,
    West,
}

impl Direction {
    const ALL: [Direction; 4] = [
        Direction::North,
        Direction::East,
        Direction::South,
        Direction::West,
    ];

    /// Column and row step (rows grow downward).
    fn step(self) -> (isize, isize) {
        match self {
            Direction::North => (0, -1),
            Direction::East => (1, 0),
            Direction::South => (0, 1),
            Direction::West => (-1, 0),
        }
    }

    fn opposite(self) -> Direction {
        match self {
            Direction::North => Direction::South,
            Direction::East => Direction::West,
            Direction::South => Direction::North,
            Direction::West => Direction::East,
        }
    }

    fn bit(self) -> u8 {
        1 << (self as u8)
    }

    /// Compass bearing, radians, in [-π, π).
    fn bearing_rad(self) -> f64 {
        wrap_angle(f64::from(self as u8) * PI / 2.0)
    }
}

/// One drawn cell.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Glyph {
    Horizontal,
    Vertical,
    Plus,
    Landmark(LandmarkId),
    Obstacle,
    /// The start: `S` or an arrow.
    Start(char),
}

impl Glyph {
    fn from_char(c: char) -> Result<Option<Glyph>, DrawingErrorKind> {
        Ok(Some(match c {
            ' ' => return Ok(None),
            '-' => Glyph::Horizontal,
            '|' => Glyph::Vertical,
            '+' => Glyph::Plus,
            'o' => Glyph::Obstacle,
            'S' | '^' | '>' | 'v' | '<' => Glyph::Start(c),
            '\t' => return Err(DrawingErrorKind::Tab),
            'a'..='f' => Glyph::Landmark(
                LandmarkId::from_name(c.to_ascii_uppercase()).expect("a-f name landmarks"),
            ),
            'a'..='z' => return Err(DrawingErrorKind::LowercaseLandmark(c)),
            _ => match LandmarkId::from_name(c) {
                Some(id) => Glyph::Landmark(id),
                None => return Err(DrawingErrorKind::UnknownCharacter(c)),
            },
        }))
    }

    fn accepts(self, direction: Direction) -> bool {
        match self {
            Glyph::Horizontal => matches!(direction, Direction::East | Direction::West),
            Glyph::Vertical => matches!(direction, Direction::North | Direction::South),
            _ => true,
        }
    }

    /// The compass bearing an arrow start marker points to, radians; `None` for `S` and every
    /// other glyph.
    fn start_heading_rad(self) -> Option<f64> {
        let direction = match self {
            Glyph::Start('^') => Direction::North,
            Glyph::Start('>') => Direction::East,
            Glyph::Start('v') => Direction::South,
            Glyph::Start('<') => Direction::West,
            _ => return None,
        };
        Some(direction.bearing_rad())
    }

    fn symbol(self) -> char {
        match self {
            Glyph::Horizontal => '-',
            Glyph::Vertical => '|',
            Glyph::Plus => '+',
            Glyph::Obstacle => 'o',
            Glyph::Start(c) => c,
            Glyph::Landmark(id) => id.name().unwrap_or('?'),
        }
    }
}

/// A cell position: column, row (from the top).
type Cell = (usize, usize);

/// The drawing as a grid of glyphs.
struct Grid {
    rows: usize,
    columns: usize,
    glyphs: Vec<Option<Glyph>>,
    /// The text line (1-based) of each row.
    lines: Vec<usize>,
    /// The characters of each row.
    text: Vec<Vec<char>>,
    start: Option<Cell>,
}

impl Grid {
    /// Reads the characters: a drawing too large, unknown characters, duplicate IDs, extra
    /// starts and too many obstacles fail here. Nothing is allocated for a row beyond the
    /// limits: the size is checked line by line as the text is read.
    fn read(text: &str) -> Result<Grid, DrawingError> {
        let mut rows: Vec<(usize, Vec<char>)> = Vec::new();
        // Lines of the blank rows since the last drawn one: kept only if a drawn row follows
        // (blank rows above and below the drawing carry nothing), and never more than the
        // limit, so that a text of blank lines costs nothing.
        let mut blank_lines: Vec<usize> = Vec::new();
        for (index, raw) in text.lines().enumerate() {
            let line = index + 1;
            let (content, comment) = match raw.find('#') {
                Some(at) => (&raw[..at], true),
                None => (raw, false),
            };
            let content = content.trim_end();
            if content.is_empty() {
                if !comment && !rows.is_empty() && blank_lines.len() < MAX_DRAWING_ROWS {
                    blank_lines.push(line);
                }
                continue;
            }
            let too_large = |column, kind| DrawingError { line, column, kind };
            if content.chars().nth(MAX_DRAWING_COLUMNS).is_some() {
                return Err(too_large(
                    MAX_DRAWING_COLUMNS + 1,
                    DrawingErrorKind::TooManyColumns,
                ));
            }
            if rows.len() + blank_lines.len() >= MAX_DRAWING_ROWS {
                return Err(too_large(1, DrawingErrorKind::TooManyRows));
            }
            rows.extend(blank_lines.drain(..).map(|blank| (blank, Vec::new())));
            rows.push((line, content.chars().collect()));
        }

        let columns = rows.iter().map(|(_, chars)| chars.len()).max().unwrap_or(0);
        let (lines, text): (Vec<usize>, Vec<Vec<char>>) = rows.into_iter().unzip();
        let mut grid = Grid {
            rows: lines.len(),
            columns,
            glyphs: vec![None; lines.len() * columns],
            lines,
            text,
            start: None,
        };
        let mut landmarks = [None::<Cell>; LandmarkId::NAMED as usize];
        let mut obstacles = 0;
        for row in 0..grid.rows {
            for column in 0..grid.text[row].len() {
                let c = grid.text[row][column];
                let glyph = Glyph::from_char(c).map_err(|kind| grid.error((column, row), kind))?;
                match glyph {
                    Some(Glyph::Landmark(id)) => {
                        if let Some(first) = landmarks[usize::from(id.0)] {
                            let (first_line, first_column) = grid.position(first);
                            return Err(grid.error(
                                (column, row),
                                DrawingErrorKind::DuplicateLandmark {
                                    id,
                                    first_line,
                                    first_column,
                                },
                            ));
                        }
                        landmarks[usize::from(id.0)] = Some((column, row));
                    }
                    Some(Glyph::Start(..)) => {
                        if let Some(first) = grid.start {
                            let (first_line, first_column) = grid.position(first);
                            return Err(grid.error(
                                (column, row),
                                DrawingErrorKind::SecondStart {
                                    first_line,
                                    first_column,
                                },
                            ));
                        }
                        grid.start = Some((column, row));
                    }
                    Some(Glyph::Obstacle) => {
                        obstacles += 1;
                        if obstacles > MAX_OBSTACLES {
                            return Err(
                                grid.error((column, row), DrawingErrorKind::TooManyObstacles)
                            );
                        }
                    }
                    _ => {}
                }
                grid.glyphs[row * columns + column] = glyph;
            }
        }
        if grid.glyphs.iter().all(Option::is_none) {
            return Err(DrawingError {
                line: 1,
                column: 1,
                kind: DrawingErrorKind::Empty,
            });
        }
        Ok(grid)
    }

    fn glyph(&self, (column, row): Cell) -> Option<Glyph> {
        self.glyphs[row * self.columns + column]
    }

    /// 1-based line and column of a cell.
    fn position(&self, (column, row): Cell) -> (usize, usize) {
        (self.lines[row], column + 1)
    }

    fn error(&self, cell: Cell, kind: DrawingErrorKind) -> DrawingError {
        let (line, column) = self.position(cell);
        DrawingError { line, column, kind }
    }

    fn neighbour(&self, (column, row): Cell, direction: Direction) -> Option<Cell> {
        let (dc, dr) = direction.step();
        let column = column.checked_add_signed(dc)?;
        let row = row.checked_add_signed(dr)?;
        (column < self.columns && row < self.rows).then_some((column, row))
    }

    /// Whether `cell` connects to its neighbour in `direction`.
    fn connects(&self, cell: Cell, direction: Direction) -> bool {
        let (Some(glyph), Some(next)) = (self.glyph(cell), self.neighbour(cell, direction)) else {
            return false;
        };
        glyph.accepts(direction)
            && self
                .glyph(next)
                .is_some_and(|other| other.accepts(direction.opposite()))
    }

    /// The directions `cell` connects in, as bits.
    fn connections(&self, cell: Cell) -> u8 {
        Direction::ALL
            .into_iter()
            .filter(|&direction| self.connects(cell, direction))
            .fold(0, |bits, direction| bits | direction.bit())
    }

    fn cells(&self) -> impl Iterator<Item = (Cell, Glyph)> + '_ {
        (0..self.rows).flat_map(move |row| {
            (0..self.columns)
                .filter_map(move |column| self.glyph((column, row)).map(|g| ((column, row), g)))
        })
    }

    /// Every line continues, every meeting, turn and end carries a landmark.
    fn check_connections(&self) -> Result<(), DrawingError> {
        let straight = [
            Direction::East.bit() | Direction::West.bit(),
            Direction::North.bit() | Direction::South.bit(),
        ];
        for (cell, glyph) in self.cells() {
            let bits = self.connections(cell);
            let degree = bits.count_ones();
            let kind = match glyph {
                Glyph::Horizontal | Glyph::Vertical => {
                    let (along, crossing, meets) = if glyph == Glyph::Horizontal {
                        (
                            [Direction::West, Direction::East],
                            Glyph::Vertical,
                            DrawingErrorKind::HorizontalMeetsVertical,
                        )
                    } else {
                        (
                            [Direction::North, Direction::South],
                            Glyph::Horizontal,
                            DrawingErrorKind::VerticalMeetsHorizontal,
                        )
                    };
                    along
                        .into_iter()
                        .find(|&d| bits & d.bit() == 0)
                        .map(|open| {
                            let next = self.neighbour(cell, open).and_then(|n| self.glyph(n));
                            if next == Some(crossing) {
                                meets
                            } else {
                                DrawingErrorKind::DanglingLine
                            }
                        })
                }
                Glyph::Landmark(id) => {
                    (degree == 0).then_some(DrawingErrorKind::IsolatedLandmark(id))
                }
                Glyph::Plus => match degree {
                    0 => Some(DrawingErrorKind::OffCorridor('+')),
                    1 => Some(DrawingErrorKind::DeadEndWithoutLandmark),
                    2 if !straight.contains(&bits) => Some(DrawingErrorKind::CornerWithoutLandmark),
                    2 => None,
                    _ => Some(DrawingErrorKind::JunctionWithoutLandmark),
                },
                Glyph::Obstacle | Glyph::Start(..) => match degree {
                    0 => Some(DrawingErrorKind::OffCorridor(glyph.symbol())),
                    1 => Some(DrawingErrorKind::DeadEndWithoutLandmark),
                    2 if straight.contains(&bits) => None,
                    _ => Some(DrawingErrorKind::NotOnStraightCorridor(glyph.symbol())),
                },
            };
            if let Some(kind) = kind {
                return Err(self.error(cell, kind));
            }
        }
        Ok(())
    }

    /// Parallel corridors stay more than a corridor width apart: two drawn cells whose widened
    /// squares touch must be joined by a line no longer than their Manhattan distance (as at a
    /// junction or corner); otherwise their free space would merge.
    fn check_spacing(&self, options: &DrawingOptions) -> Result<(), DrawingError> {
        let width_cells = options.corridor_width_cm / options.cell_cm;
        // Cells this many apart (or fewer) on both axes have touching free squares. Checked
        // options keep the ratio within MAX_CORRIDOR_CELLS; a NaN or larger ratio (options not
        // checked) is clamped to it, so the work per cell stays bounded.
        let reach = ((width_cells + 1e-9).floor().max(0.0) as usize)
            .min(MAX_CORRIDOR_CELLS as usize)
            .min(self.rows.max(self.columns));
        if reach == 0 {
            return Ok(());
        }
        for (cell, _) in self.cells() {
            let near = self.distances_within(cell, 2 * reach);
            let (column, row) = cell;
            for other_row in row.saturating_sub(reach)..(row + reach + 1).min(self.rows) {
                for other_column in
                    column.saturating_sub(reach)..(column + reach + 1).min(self.columns)
                {
                    let other = (other_column, other_row);
                    // Each pair once: only cells after this one in reading order.
                    if (other_row, other_column) <= (row, column) || self.glyph(other).is_none() {
                        continue;
                    }
                    let manhattan = column.abs_diff(other_column) + row.abs_diff(other_row);
                    let joined = near.get(&other) == Some(&manhattan);
                    if !joined {
                        let (other_line, other_column) = self.position(cell);
                        return Err(self.error(
                            other,
                            DrawingErrorKind::CorridorsTooClose {
                                other_line,
                                other_column,
                                corridor_width_cm: options.corridor_width_cm,
                            },
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// Cells reachable from `from` along lines within `limit` steps, with their distance.
    fn distances_within(&self, from: Cell, limit: usize) -> HashMap<Cell, usize> {
        let mut seen = HashMap::from([(from, 0)]);
        let mut queue = VecDeque::from([(from, 0)]);
        while let Some((cell, steps)) = queue.pop_front() {
            if steps == limit {
                continue;
            }
            for direction in Direction::ALL {
                if !self.connects(cell, direction) {
                    continue;
                }
                let Some(next) = self.neighbour(cell, direction) else {
                    continue;
                };
                if let std::collections::hash_map::Entry::Vacant(entry) = seen.entry(next) {
                    entry.insert(steps + 1);
                    queue.push_back((next, steps + 1));
                }
            }
        }
        seen
    }

    /// World position of a cell's centre, cm.
    fn world(&self, (column, row): Cell, cell_cm: f64) -> Point2<f64> {
        Point2::new(
            column as f64 * cell_cm,
            (self.rows - 1 - row) as f64 * cell_cm,
        )
    }

    /// From a landmark, follows the line in `direction` to the next landmark: (its ID and cell,
    /// the cells passed, steps).
    fn follow(&self, from: Cell, direction: Direction) -> (LandmarkId, Cell, Vec<Cell>, usize) {
        let mut cell = from;
        let mut passed = Vec::new();
        let mut steps = 0;
        loop {
            cell = self
                .neighbour(cell, direction)
                .expect("checked lines continue to a landmark");
            steps += 1;
            match self.glyph(cell) {
                Some(Glyph::Landmark(id)) => return (id, cell, passed, steps),
                _ => passed.push(cell),
            }
        }
    }

    /// Builds the layout of a checked grid.
    fn build(&self, start_cell: Cell, options: &DrawingOptions) -> MapLayout {
        let cell_cm = options.cell_cm;
        let half_width = options.corridor_width_cm / 2.0;
        let mut nodes = Vec::new();
        let mut arcs = Vec::new();
        let mut corridors = Vec::new();
        let mut free = Vec::new();
        let mut start_between = None;
        for (cell, glyph) in self.cells() {
            let Glyph::Landmark(id) = glyph else { continue };
            let position = self.world(cell, cell_cm);
            nodes.push(Node { id, position });
            free.push(Rect::around(position, half_width, half_width));
            // Follow only east and south, so every arc is met once.
            for direction in [Direction::East, Direction::South] {
                if !self.connects(cell, direction) {
                    continue;
                }
                let (to, to_cell, passed, steps) = self.follow(cell, direction);
                let end = self.world(to_cell, cell_cm);
                if passed.contains(&start_cell) {
                    let start = self.world(start_cell, cell_cm);
                    let mut ends = [(id, (start - position).norm()), (to, (start - end).norm())];
                    ends.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
                    start_between = Some(ends);
                }
                let rect = Rect::spanning(position, end, half_width);
                arcs.push(GraphArc {
                    from: id,
                    to,
                    heading_rad: direction.bearing_rad(),
                    length_cm: steps as f64 * cell_cm,
                });
                corridors.push((id.min(to), id.max(to), rect));
                free.push(rect);
            }
        }
        let graph = GraphMap::new(nodes, arcs).expect("a checked drawing makes a valid graph");
        corridors.sort_by_key(|&(from, to, _)| (from, to));
        let corridors = corridors
            .into_iter()
            .map(|(from, to, rect)| Corridor {
                from,
                to,
                min: rect.min,
                max: rect.max,
            })
            .collect();

        let mut walls = boundary_walls(&free);
        let mut obstacles = Vec::new();
        for (cell, glyph) in self.cells() {
            if glyph == Glyph::Obstacle {
                let (line, column) = self.position(cell);
                let obstacle = Obstacle {
                    centre: self.world(cell, cell_cm),
                    width_cm: options.obstacle_cm,
                    height_cm: options.obstacle_cm,
                    place: ObstaclePlace::Drawn { line, column },
                };
                walls.extend(obstacle.walls());
                obstacles.push(obstacle);
            }
        }
        let landmarks = graph
            .nodes()
            .iter()
            .map(|node| Landmark {
                id: node.id,
                position: node.position,
                observable_radius_cm: options.landmark_observable_cm,
                near_radius_cm: options.landmark_near_cm,
            })
            .collect();
        let (line, column) = self.position(start_cell);
        let heading_rad = self.glyph(start_cell).and_then(Glyph::start_heading_rad);
        MapLayout {
            world: World { walls, landmarks },
            graph,
            corridors,
            obstacles,
            start: DrawnStart {
                position: self.world(start_cell, cell_cm),
                heading_rad,
                between: start_between.expect("a checked start lies on an arc"),
                line,
                column,
            },
            options: *options,
            rows: self.rows,
            columns: self.columns,
            drawn_rows: self
                .lines
                .iter()
                .zip(&self.text)
                .map(|(&line, cells)| DrawnRow {
                    line,
                    cells: cells.clone(),
                })
                .collect(),
        }
    }
}

/// An axis-aligned rectangle, world cm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Rect {
    pub(crate) min: Point2<f64>,
    pub(crate) max: Point2<f64>,
}

impl Rect {
    pub(crate) fn around(centre: Point2<f64>, half_x: f64, half_y: f64) -> Rect {
        Rect {
            min: Point2::new(centre.x - half_x, centre.y - half_y),
            max: Point2::new(centre.x + half_x, centre.y + half_y),
        }
    }

    /// The segment from `a` to `b` (axis-aligned) widened by `half_width` on each side.
    fn spanning(a: Point2<f64>, b: Point2<f64>, half_width: f64) -> Rect {
        let horizontal = (a.y - b.y).abs() < (a.x - b.x).abs();
        let (pad_x, pad_y) = if horizontal {
            (0.0, half_width)
        } else {
            (half_width, 0.0)
        };
        Rect {
            min: Point2::new(a.x.min(b.x) - pad_x, a.y.min(b.y) - pad_y),
            max: Point2::new(a.x.max(b.x) + pad_x, a.y.max(b.y) + pad_y),
        }
    }
}

/// Sorted distinct values (closer than a micrometre counts as equal).
fn distinct(mut values: Vec<f64>) -> Vec<f64> {
    values.sort_by(f64::total_cmp);
    values.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
    values
}

/// The boundary of a union of rectangles as wall segments, collinear pieces merged. Exact: the
/// plane is cut along every rectangle edge, each piece is free or not, and a wall runs wherever
/// a free piece meets a non-free one.
fn boundary_walls(rects: &[Rect]) -> Vec<Wall> {
    let xs = distinct(rects.iter().flat_map(|r| [r.min.x, r.max.x]).collect());
    let ys = distinct(rects.iter().flat_map(|r| [r.min.y, r.max.y]).collect());
    if xs.len() < 2 || ys.len() < 2 {
        return Vec::new();
    }
    let (nx, ny) = (xs.len() - 1, ys.len() - 1);
    let mut covered = vec![false; nx * ny];
    for i in 0..nx {
        for j in 0..ny {
            let centre = Point2::new((xs[i] + xs[i + 1]) / 2.0, (ys[j] + ys[j + 1]) / 2.0);
            covered[i * ny + j] = rects.iter().any(|r| {
                (r.min.x..=r.max.x).contains(&centre.x) && (r.min.y..=r.max.y).contains(&centre.y)
            });
        }
    }
    let free = |i: isize, j: isize| {
        i >= 0
            && j >= 0
            && (i as usize) < nx
            && (j as usize) < ny
            && covered[i as usize * ny + j as usize]
    };
    let mut walls = Vec::new();
    // Vertical walls on x = xs[i]: a run of pieces along y with the same free side.
    for (i, &x) in xs.iter().enumerate() {
        let mut run: Option<(usize, bool)> = None;
        for j in 0..=ny {
            let side = (j < ny)
                .then(|| {
                    let (left, right) = (
                        free(i as isize - 1, j as isize),
                        free(i as isize, j as isize),
                    );
                    (left != right).then_some(right)
                })
                .flatten();
            if run.map(|(_, s)| s) != side {
                if let Some((from, _)) = run.take() {
                    walls.push(Wall {
                        a: Point2::new(x, ys[from]),
                        b: Point2::new(x, ys[j]),
                    });
                }
                run = side.map(|s| (j, s));
            }
        }
    }
    // Horizontal walls on y = ys[j].
    for (j, &y) in ys.iter().enumerate() {
        let mut run: Option<(usize, bool)> = None;
        for i in 0..=nx {
            let side = (i < nx)
                .then(|| {
                    let (below, above) = (
                        free(i as isize, j as isize - 1),
                        free(i as isize, j as isize),
                    );
                    (below != above).then_some(above)
                })
                .flatten();
            if run.map(|(_, s)| s) != side {
                if let Some((from, _)) = run.take() {
                    walls.push(Wall {
                        a: Point2::new(xs[from], y),
                        b: Point2::new(xs[i], y),
                    });
                }
                run = side.map(|s| (i, s));
            }
        }
    }
    walls
}

#[cfg(test)]
pub(crate) mod tests;
