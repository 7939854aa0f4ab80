//! Parameter tables: the experiment file's TOML, converted to the JSON object a plugin parses.

use crate::HostError;

/// Converts a TOML table (an experiment file's `[perception.params]`) to JSON. Dates become
/// strings.
pub fn params_from_toml(table: &toml::Table) -> serde_json::Value {
    serde_json::Value::Object(table.iter().map(|(k, v)| (k.clone(), toml_to_json(v))).collect())
}

/// Parses TOML text (`k = 5, categories = ["door"]` as in `--params`, or several lines) into
/// the JSON parameter table of `plugin`. Empty text is an empty table.
pub fn params_from_toml_str(plugin: &str, text: &str) -> Result<serde_json::Value, HostError> {
    // `--params 'k = 5, x = 1'` is an inline table without braces: accept both forms.
    let table: Result<toml::Table, _> = text.parse::<toml::Table>().or_else(|first| {
        let inline = format!("params = {{ {text} }}");
        match inline.parse::<toml::Table>() {
            Ok(mut t) => match t.remove("params") {
                Some(toml::Value::Table(p)) => Ok(p),
                _ => Err(first),
            },
            Err(_) => Err(first),
        }
    });
    let table = table
        .map_err(|e| HostError::ParamsSyntax { plugin: plugin.into(), detail: e.to_string().trim().to_string() })?;
    Ok(params_from_toml(&table))
}

fn toml_to_json(v: &toml::Value) -> serde_json::Value {
    use serde_json::Value as J;
    match v {
        toml::Value::String(s) => J::String(s.clone()),
        toml::Value::Integer(i) => J::from(*i),
        toml::Value::Float(f) => serde_json::Number::from_f64(*f).map_or(J::Null, J::Number),
        toml::Value::Boolean(b) => J::Bool(*b),
        toml::Value::Datetime(d) => J::String(d.to_string()),
        toml::Value::Array(a) => J::Array(a.iter().map(toml_to_json).collect()),
        toml::Value::Table(t) => params_from_toml(t),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inline_and_multiline_toml_give_the_same_table() {
        let a = params_from_toml_str("p", "k = 5, categories = [\"door\"], rate = 0.5").unwrap();
        let b = params_from_toml_str("p", "k = 5\ncategories = [\"door\"]\nrate = 0.5\n").unwrap();
        assert_eq!(a, b);
        assert_eq!(a, serde_json::json!({"k": 5, "categories": ["door"], "rate": 0.5}));
        assert_eq!(params_from_toml_str("p", "").unwrap(), serde_json::json!({}));
    }

    #[test]
    fn bad_toml_names_the_plugin_and_position() {
        let e = params_from_toml_str("nearest-k", "k = = 5").unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("plugin `nearest-k`") && msg.contains("line 1"), "{msg}");
    }
}
