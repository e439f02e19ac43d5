//! A scene file's text to a [`Scene`]: TOML syntax, the schema, the `--set`
//! overrides in order, then validation.
//!
//! Owns where an error points: `origin:line:column` with the offending line
//! whenever the error sits in the file. The overrides themselves are in
//! `overrides.rs`, the checks of the values in `validate.rs`.

use super::overrides::apply_override;
use super::Scene;
use crate::error::{Error, Result};
use serde::Deserialize;
use std::path::Path;

/// Reads, overrides, checks and returns the scene in the file `path`.
///
/// `overrides` are `--set` arguments `section.key=value`, applied in order
/// after parsing and before deserialization, so they may add a key the file
/// lacks or replace a bad value. `base_dir` becomes the file's folder. A file
/// that cannot be read gives [`Error::Io`] naming it; every other failure is
/// an [`Error::Scene`] naming the file (with line and column when the error
/// sits in the file) or the override.
pub fn load(path: &Path, overrides: &[String]) -> Result<Scene> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    from_toml_str(&text, &path.display().to_string(), &base_dir, overrides)
}

/// Like [`load`], from the text of a scene file. `origin` names the text in
/// messages (usually the file name); `base_dir` is where relative paths in the
/// scene resolve.
pub fn from_toml_str(
    text: &str,
    origin: &str,
    base_dir: &Path,
    overrides: &[String],
) -> Result<Scene> {
    // Syntax first, with line and column.
    let mut table: toml::Table =
        toml::from_str(text).map_err(|e| located_error(origin, text, &e))?;
    // The schema check on the text itself keeps the positions. An unknown
    // key cannot be removed by an override, so it is final; other errors
    // (a missing key, a wrong type) may be fixed by an override.
    let direct = toml::from_str::<Scene>(text);
    if let Err(e) = &direct {
        if overrides.is_empty() || e.message().starts_with("unknown field") {
            return Err(located_error(origin, text, e));
        }
    }
    for spec in overrides {
        apply_override(&mut table, spec)?;
    }
    // Overrides were checked when applied, so a bad size is the file's.
    if let Some(len) = bad_size_length(&table) {
        return Err(size_length_error(origin, text, len));
    }
    let mut scene = match direct {
        Ok(scene) if overrides.is_empty() => scene,
        direct => match table.try_into::<Scene>() {
            Ok(scene) => scene,
            Err(e) => {
                // Point into the file when the error is the file's own.
                return Err(match &direct {
                    Err(file_error) if file_error.message() == e.message() => {
                        located_error(origin, text, file_error)
                    }
                    _ => Error::Scene(format!("{origin}: {}", one_line(&e.to_string()))),
                });
            }
        },
    };
    scene.base_dir = base_dir.to_path_buf();
    // (The resolutions are those of the scene as the user gave it: a
    // study that loosens the tolerance on purpose, `edgran accuracy`,
    // changes a loaded scene.)
    scene
        .validate()
        .and_then(|()| scene.validate_resolution())
        .map_err(|e| match e {
            Error::Scene(message) => Error::Scene(format!("{origin}: {message}")),
            other => other,
        })?;
    Ok(scene)
}

/// `origin:line:column: message (`source line`)` for a TOML error.
fn located_error(origin: &str, text: &str, error: &toml::de::Error) -> Error {
    let message = one_line(error.message());
    // A span over the whole document (a missing top-level key) locates
    // nothing.
    let span = error
        .span()
        .filter(|span| span.start > 0 || span.end < text.trim_end().len());
    match span {
        Some(span) => {
            let (line, column) = line_column(text, span.start);
            let source = text.lines().nth(line - 1).unwrap_or("").trim();
            if source.is_empty() {
                Error::Scene(format!("{origin}:{line}:{column}: {message}"))
            } else {
                Error::Scene(format!(
                    "{origin}:{line}:{column}: {message} (at `{source}`)"
                ))
            }
        }
        None => Error::Scene(format!("{origin}: {message}")),
    }
}

/// The length of `cell.size` when it is an array of other than two numbers
/// (serde fills `[f64; 2]` from a longer array without complaint).
pub(super) fn bad_size_length(table: &toml::Table) -> Option<usize> {
    match table.get("cell")?.get("size")? {
        toml::Value::Array(a) if a.len() != 2 => Some(a.len()),
        _ => None,
    }
}

/// The error for a `cell.size` of `len` numbers, located in `text` if it
/// can be.
fn size_length_error(origin: &str, text: &str, len: usize) -> Error {
    #[derive(Deserialize)]
    struct Probe {
        cell: Option<ProbeCell>,
    }
    #[derive(Deserialize)]
    struct ProbeCell {
        size: Option<toml::Spanned<toml::Value>>,
    }
    let message =
        format!("cell.size: invalid length {len}, expected an array of length 2 [Lx, Ly]");
    let span = toml::from_str::<Probe>(text)
        .ok()
        .and_then(|p| p.cell)
        .and_then(|c| c.size)
        .map(|s| s.span());
    match span {
        Some(span) => {
            let (line, column) = line_column(text, span.start);
            Error::Scene(format!("{origin}:{line}:{column}: {message}"))
        }
        None => Error::Scene(format!("{origin}: {message}")),
    }
}

/// 1-based line and column (in characters) of byte `offset` in `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = text[line_start..offset].chars().count() + 1;
    (line, column)
}

/// Joins the lines of a message with spaces.
pub(super) fn one_line(message: &str) -> String {
    message
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::tests::minimal;
    use crate::scene::SECTIONS;

    #[test]
    fn sections_match_the_schema() {
        let scene = minimal(&[]).expect("valid");
        let table = toml::Table::try_from(&scene).expect("serializes");
        let keys: Vec<&str> = table.keys().map(String::as_str).collect();
        let mut sections = SECTIONS.to_vec();
        sections.sort_unstable();
        let mut keys = keys;
        keys.sort_unstable();
        assert_eq!(keys, sections);
        assert_eq!(scene.base_dir, Path::new("base"));
    }

    #[test]
    fn line_and_column() {
        assert_eq!(line_column("ab\ncd", 0), (1, 1));
        assert_eq!(line_column("ab\ncd", 4), (2, 2));
        assert_eq!(line_column("é\nxé = 1", 6), (2, 3));
        assert_eq!(line_column("ab", 99), (1, 3));
    }
}
