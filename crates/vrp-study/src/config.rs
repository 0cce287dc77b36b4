//! Scenario loading: a preset name or a TOML file, with one-line errors that name the problem.

use crate::bail;
use crate::error::{Result, StudyError};
use std::path::Path;
use vrp_guidance::scenario::Scenario;

/// Parse a scenario from TOML text and validate it. `origin` names the source in errors.
///
/// Every error is one line: `ORIGIN: line L, column C: MESSAGE` for TOML syntax/type errors (toml's
/// own messages are multi-line with a source excerpt; only the message is kept, newlines folded), and
/// `ORIGIN: FIELD = VALUE is out of range: ALLOWED` (or `ORIGIN: FIELD: PROBLEM`) for validation errors.
///
/// A `path.waypoints_file` is read relative to the current directory (see [`parse_scenario_in`]).
pub fn parse_scenario(text: &str, origin: &str) -> Result<Scenario> {
    parse_scenario_in(text, origin, Path::new("."))
}

/// [`parse_scenario`] with a `path.waypoints_file` read relative to `base` (the scenario file's
/// folder): its waypoints fill `path.waypoints` and the file name is cleared, so the scenario that
/// results (and `vrpg show` prints) is self-contained ([`crate::waypoints`]).
pub fn parse_scenario_in(text: &str, origin: &str, base: &Path) -> Result<Scenario> {
    let mut scn: Scenario = toml::from_str(text).map_err(|e| {
        let msg = match one_line(e.message()) {
            // Some syntax errors carry no text at all (e.g. `key =` at the end of the file).
            m if m.is_empty() => {
                "invalid TOML (a value, key or bracket is missing here)".to_string()
            }
            m => m,
        };
        match e.span() {
            Some(span) => {
                // Byte offsets: count newlines on bytes, never slice the str (a span may fall inside
                // a multi-byte character).
                let start = span.start.min(text.len());
                let before = &text.as_bytes()[..start];
                let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
                let col_start = before
                    .iter()
                    .rposition(|&b| b == b'\n')
                    .map_or(0, |i| i + 1);
                let column = String::from_utf8_lossy(&before[col_start..])
                    .chars()
                    .count()
                    + 1;
                crate::invalid!("{origin}: line {line}, column {column}: {msg}")
            }
            // Without a span toml's Display is the message plus "in `KEY.PATH`": one line once folded.
            None => crate::invalid!("{origin}: {}", one_line(&e.to_string())),
        }
    })?;
    crate::waypoints::fill_from_file(&mut scn, base)
        .map_err(|e| crate::invalid!("{origin}: {}", one_line(&e.to_string())))?;
    scn.validate()
        .map_err(|e| crate::invalid!("{origin}: {}", one_line(&e.to_string())))?;
    Ok(scn)
}

/// A scenario from an already parsed document (a table of sections, as the TOML file would give;
/// the Python package's `Scenario.from_dict`, the campaign overrides), with the same deserialisation
/// and validation as [`parse_scenario_in`]. Errors are `ORIGIN: MESSAGE`, one line, without the line
/// and column a document has no text for.
pub fn scenario_from_value(doc: toml::Value, origin: &str, base: &Path) -> Result<Scenario> {
    let mut scn: Scenario = doc
        .try_into()
        .map_err(|e: toml::de::Error| crate::invalid!("{origin}: {}", one_line(&e.to_string())))?;
    crate::waypoints::fill_from_file(&mut scn, base)
        .map_err(|e| crate::invalid!("{origin}: {}", one_line(&e.to_string())))?;
    scn.validate()
        .map_err(|e| crate::invalid!("{origin}: {}", one_line(&e.to_string())))?;
    Ok(scn)
}

/// Fold a message onto one line: newlines and runs of whitespace become single spaces, and other
/// control characters (which a file or flag may smuggle into an echoed value) are escaped.
pub fn one_line(msg: &str) -> String {
    msg.split_whitespace()
        .map(|w| {
            w.chars()
                .map(|c| {
                    if c.is_control() {
                        c.escape_default().to_string()
                    } else {
                        c.to_string()
                    }
                })
                .collect::<String>()
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// Largest scenario TOML file read (bytes).
pub const MAX_SCENARIO_BYTES: u64 = 1 << 20;

/// Read a text file of at most `cap` bytes; a larger one (or an endless one such as `/dev/zero`) is
/// refused after reading `cap + 1` bytes. `what` names the file's role in the message.
pub fn read_capped(path: &Path, cap: u64, what: &str) -> Result<String> {
    use std::io::Read;
    let read_err = |err| StudyError::Read {
        path: path.display().to_string(),
        err,
    };
    let f = std::fs::File::open(path).map_err(read_err)?;
    let mut bytes = Vec::new();
    f.take(cap + 1).read_to_end(&mut bytes).map_err(read_err)?;
    if bytes.len() as u64 > cap {
        bail!(
            "{}: the {what} is larger than {cap} bytes (the limit for a {what}); is it the right file?",
            path.display()
        );
    }
    String::from_utf8(bytes).map_err(|e| {
        crate::invalid!(
            "{}: the {what} is not UTF-8 text (invalid byte at offset {})",
            path.display(),
            e.utf8_error().valid_up_to()
        )
    })
}

/// A preset by name, or a TOML file by path.
pub fn load_scenario(spec: &str) -> Result<Scenario> {
    if let Ok(s) = Scenario::preset(spec) {
        return Ok(s);
    }
    let path = Path::new(spec);
    if !path.exists() {
        let names: Vec<&str> = vrp_guidance::scenario::PRESETS
            .iter()
            .map(|(n, _)| *n)
            .collect();
        bail!(
            "'{spec}' is neither a preset ({}) nor an existing file",
            names.join(", ")
        );
    }
    let text = read_capped(path, MAX_SCENARIO_BYTES, "scenario file")?;
    let base = path.parent().unwrap_or(Path::new("."));
    parse_scenario_in(&text, spec, base)
}
