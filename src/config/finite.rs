//! Non-finite numbers (`nan`, `inf`) are valid TOML but never a valid experiment value: every
//! number in an experiment is a rate, a size or a count. Converted to JSON they would become
//! `null` and be reported as "invalid type: null", which names neither the value nor the cause;
//! this pass finds them first and says what they are, with the key path and position.

use std::path::Path;

use toml::de::{DeTable, DeValue};

use super::{ConfigError, Location};

/// The first non-finite float in `source` (document order), as an error naming its key path.
/// A document that does not parse is left to the parser's own error.
pub fn check(path: &Path, source: &str) -> Result<(), ConfigError> {
    let Ok(root) = DeTable::parse(source) else { return Ok(()) };
    match first_in_table(root.get_ref(), "") {
        None => Ok(()),
        Some((key_path, span, text)) => Err(ConfigError {
            file: path.to_path_buf(),
            location: Some(Location::of_offset(source, span.start)),
            key_path,
            message: format!("`{text}` is not finite; expected a finite number"),
        }),
    }
}

type Found = (String, std::ops::Range<usize>, String);

fn first_in_table(table: &DeTable<'_>, prefix: &str) -> Option<Found> {
    // Document order, so the error points at the first offender a reader meets.
    let mut entries: Vec<_> = table.iter().collect();
    entries.sort_by_key(|(k, _)| k.span().start);
    entries.into_iter().find_map(|(key, value)| {
        let name = key.get_ref().as_ref();
        let path = if prefix.is_empty() { name.to_string() } else { format!("{prefix}.{name}") };
        first_in_value(value.get_ref(), value.span(), path)
    })
}

fn first_in_value(value: &DeValue<'_>, span: std::ops::Range<usize>, path: String) -> Option<Found> {
    match value {
        DeValue::Float(f) => {
            let text = f.as_str();
            let finite = text.replace('_', "").parse::<f64>().is_ok_and(f64::is_finite);
            (!finite).then(|| (path, span, text.to_string()))
        }
        DeValue::Array(items) => items
            .iter()
            .enumerate()
            .find_map(|(i, item)| first_in_value(item.get_ref(), item.span(), format!("{path}[{i}]"))),
        DeValue::Table(t) => first_in_table(t, &path),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn error(source: &str) -> Option<ConfigError> {
        check(Path::new("x.toml"), source).err()
    }

    #[test]
    fn nan_in_a_sweep_is_named_with_its_index() {
        let e = error("[[arms]]\nname = \"a\"\n[[arms.perception]]\nplugin = \"p\"\nsweep = { r = [0.5, nan] }\n")
            .expect("nan is refused");
        assert_eq!(e.key_path, "arms[0].perception[0].sweep.r[1]");
        assert!(e.to_string().contains("`nan` is not finite"), "{e}");
        assert_eq!(e.location.map(|l| l.line), Some(5));
    }

    #[test]
    fn inf_and_overflowing_literals_are_refused_finite_ones_pass() {
        assert!(error("[experiment]\nlambda = -inf\n").is_some_and(|e| e.key_path == "experiment.lambda"));
        assert!(error("a = { b = 1e999 }\n").is_some_and(|e| e.key_path == "a.b"));
        assert!(error("a = 1.5e3\nb = [1, 2.0]\nc = \"nan\"\n").is_none());
    }
}
