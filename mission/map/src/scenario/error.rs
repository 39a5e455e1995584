//! Why a scenario could not be loaded ([`ScenarioError`]): every refusal names the file, and the
//! line and column when the file writes the value at fault.

use crate::bounds::MAX_FILE_BYTES;
use crate::drawing::DrawingError;
use crate::obstacle::ObstacleError;
use driver_sim::PlantError;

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
