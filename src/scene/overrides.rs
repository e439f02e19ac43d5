//! One `--set section.key=value` from the command line, checked against the
//! schema before it enters the parsed table.
//!
//! Owns the value syntax of an override (a TOML value, or else a plain
//! string) and its messages (unknown section, unknown key, wrong type). It
//! may not validate values: that is `validate.rs`, after deserialization.

use super::parse::{bad_size_length, one_line};
use super::{Scene, SECTIONS};
use crate::error::{Error, Result};

/// The value of a `--set`: a TOML value when `text` is one (`1e-3`, `true`,
/// `[1, 2]`, `"gas"`), otherwise the plain string `text`.
fn parse_override_value(text: &str) -> toml::Value {
    if let Ok(mut table) = toml::from_str::<toml::Table>(&format!("v = {text}")) {
        if table.len() == 1 {
            if let Some(value) = table.remove("v") {
                return value;
            }
        }
    }
    toml::Value::String(text.to_string())
}

/// Probes the schema with a scene holding only `section.name = value`.
///
/// Serde reports an unknown field or a wrong type as soon as it meets the
/// key, and a missing field only at the end, so `Ok` (a missing field is
/// ignored) means the key exists and the value has its type.
fn probe_override(
    section: &str,
    name: &str,
    value: &toml::Value,
) -> std::result::Result<(), toml::de::Error> {
    let inner = toml::Table::from_iter([(name.to_string(), value.clone())]);
    let probe = toml::Table::from_iter([(section.to_string(), toml::Value::Table(inner))]);
    match probe.try_into::<Scene>() {
        Err(e) if !e.message().starts_with("missing field") => Err(e),
        _ => Ok(()),
    }
}

/// The first name in backquotes in a serde message.
fn quoted_name(message: &str) -> Option<&str> {
    let start = message.find('`')? + 1;
    let len = message[start..].find('`')?;
    Some(&message[start..start + len])
}

/// Applies one `--set section.key=value` to the parsed scene table, after
/// checking the key and the type of the value against the schema.
pub(super) fn apply_override(table: &mut toml::Table, spec: &str) -> Result<()> {
    let malformed = || Error::Scene(format!("--set {spec}: expected section.key=value"));
    let (key, value_text) = spec.split_once('=').ok_or_else(malformed)?;
    let key = key.trim();
    let value_text = value_text.trim();
    let (section, name) = key.split_once('.').ok_or_else(malformed)?;
    if section.is_empty() || name.is_empty() || name.contains('.') {
        return Err(malformed());
    }
    if !SECTIONS.contains(&section) {
        return Err(Error::Scene(format!(
            "--set {key}: unknown section `{section}` (expected one of {})",
            SECTIONS.join(", ")
        )));
    }
    let mut value = parse_override_value(value_text);
    let size_in = |value: &toml::Value| {
        let cell = toml::Table::from_iter([(name.to_string(), value.clone())]);
        bad_size_length(&toml::Table::from_iter([(
            section.to_string(),
            toml::Value::Table(cell),
        )]))
    };
    if let Some(len) = size_in(&value) {
        return Err(Error::Scene(format!(
            "--set {key}={value_text}: invalid length {len}, expected an array of length 2"
        )));
    }
    if let Err(e) = probe_override(section, name, &value) {
        let message = e.message();
        let as_text = toml::Value::String(value_text.to_string());
        if message.starts_with("unknown field") && quoted_name(message) == Some(name) {
            let expected = message
                .split_once(", expected ")
                .map(|(_, rest)| format!(" (expected {rest})"))
                .unwrap_or_default();
            return Err(Error::Scene(format!("--set {key}: unknown key{expected}")));
        } else if message.starts_with("invalid type")
            && !value.is_str()
            && probe_override(section, name, &as_text).is_ok()
        {
            // `grains.file=123` names a file, it is not a number.
            value = as_text;
        } else {
            return Err(Error::Scene(format!(
                "--set {key}={value_text}: {}",
                one_line(message)
            )));
        }
    }

    let entry = table
        .entry(section.to_string())
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    match entry {
        toml::Value::Table(section_table) => {
            section_table.insert(name.to_string(), value);
            Ok(())
        }
        _ => Err(Error::Scene(format!(
            "--set {key}: `{section}` is not a table in the scene file"
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::tests::minimal;
    use std::path::PathBuf;

    #[test]
    fn override_values() {
        assert_eq!(parse_override_value("3"), toml::Value::Integer(3));
        assert_eq!(parse_override_value("1e-3"), toml::Value::Float(1e-3));
        assert_eq!(parse_override_value("true"), toml::Value::Boolean(true));
        assert_eq!(
            parse_override_value("gas"),
            toml::Value::String("gas".into())
        );
        assert_eq!(
            parse_override_value("\"gas\""),
            toml::Value::String("gas".into())
        );
        assert_eq!(
            parse_override_value("1\nw = 2"),
            toml::Value::String("1\nw = 2".into())
        );
        assert!(parse_override_value("[1, 2]").is_array());
        // A number where a file name is expected is a file name.
        let s = minimal(&["grains.init=file", "grains.file=123"]).expect("valid");
        assert_eq!(s.grains.file.as_deref(), Some("123"));
        assert_eq!(s.init_file_path(), Some(PathBuf::from("base/123")));
        // Unknown section and key.
        let e = minimal(&["grain.count=1"]).unwrap_err().to_string();
        assert!(
            e.contains("--set grain.count: unknown section `grain`"),
            "{e}"
        );
        let e = minimal(&["grains.grains=1"]).unwrap_err().to_string();
        assert!(e.contains("--set grains.grains: unknown key"), "{e}");
        let e = minimal(&["cell.size=[1, 2, 3]"]).unwrap_err().to_string();
        assert!(e.contains("invalid length 3"), "{e}");
    }
}
