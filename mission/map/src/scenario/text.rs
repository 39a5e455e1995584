//! Where things stand in a scenario's TOML text, for the messages: the line and column of a byte
//! or of a key's value, the key a byte falls in, and the refusals made on the text itself before
//! serde reads it (a control character, a section that is not a table) or when serde cannot (a
//! syntax or type error, named by its key).

use super::ScenarioError;
use crate::drawing::CharName;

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
pub(super) const MEAN_NAMES: &str = "\"linear\" or \"circular\"";

/// A control character TOML allows nowhere in a file, not in a string nor in a comment (every
/// one but tab, and a carriage return that ends a line), refused at its line and column with
/// the key whose value holds it. The TOML parser's own message ("invalid multi-line literal
/// string", "invalid basic string") says neither which character nor which key.
pub(super) fn control_character(source: &str, origin: &str) -> Option<ScenarioError> {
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
pub(super) fn section_not_a_table(source: &str, origin: &str) -> Option<ScenarioError> {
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
pub(super) fn toml_error(source: &str, origin: &str, error: &toml::de::Error) -> ScenarioError {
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
pub(super) fn value_position(source: &str, key: &str) -> Option<(usize, usize)> {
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

/// 1-based line and column (in characters) of a byte offset (moved back to the start of the
/// character it falls in).
pub(super) fn line_and_column(source: &str, offset: usize) -> (usize, usize) {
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
pub(super) fn drawing_line_offset(source: &str, value_start: usize) -> usize {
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
