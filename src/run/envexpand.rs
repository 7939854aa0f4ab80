//! `${VAR}` and `${VAR:-default}` in module parameters, expanded when modules are built (not
//! in the resolved config), so a run directory does not depend on, say, the port a local LLM
//! server happened to get, and no environment value is written into results.

/// Expands every string of `value`; errors name the variable and the key path.
pub fn expand(value: &serde_json::Value, key_path: &str) -> Result<serde_json::Value, String> {
    Ok(match value {
        serde_json::Value::String(s) => {
            serde_json::Value::String(expand_str(s).map_err(|e| format!("`{key_path}`: {e}"))?)
        }
        serde_json::Value::Array(a) => serde_json::Value::Array(
            a.iter().enumerate().map(|(i, v)| expand(v, &format!("{key_path}[{i}]"))).collect::<Result<_, _>>()?,
        ),
        serde_json::Value::Object(o) => serde_json::Value::Object(
            o.iter()
                .map(|(k, v)| Ok((k.clone(), expand(v, &format!("{key_path}.{k}"))?)))
                .collect::<Result<_, String>>()?,
        ),
        other => other.clone(),
    })
}

fn expand_str(s: &str) -> Result<String, String> {
    let mut out = String::with_capacity(s.len());
    let mut rest = s;
    while let Some(start) = rest.find("${") {
        out.push_str(&rest[..start]);
        let after = &rest[start + 2..];
        let end = after.find('}').ok_or_else(|| format!("unclosed `${{` in `{s}`"))?;
        let inner = &after[..end];
        let (name, default) = match inner.split_once(":-") {
            Some((n, d)) => (n, Some(d)),
            None => (inner, None),
        };
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(format!("`${{{inner}}}` is not an environment variable reference"));
        }
        match (std::env::var(name), default) {
            (Ok(v), _) if !v.is_empty() => out.push_str(&v),
            (_, Some(d)) => out.push_str(d),
            _ => {
                return Err(format!("environment variable `{name}` is not set (and `${{{name}}}` has no `:-default`)"));
            }
        }
        rest = &after[end + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expands_set_unset_and_defaults() {
        // SAFETY: this test is the only user of these variable names.
        unsafe {
            std::env::set_var("VLNBOUND_TEST_EXPAND_PORT", "9191");
            std::env::remove_var("VLNBOUND_TEST_EXPAND_UNSET");
        }
        let v = serde_json::json!({"client": {"base_url": "http://127.0.0.1:${VLNBOUND_TEST_EXPAND_PORT}/v1", "model": "${VLNBOUND_TEST_EXPAND_UNSET:-gemma}"}, "n": 3});
        let e = expand(&v, "planner.params").unwrap();
        assert_eq!(e["client"]["base_url"], "http://127.0.0.1:9191/v1");
        assert_eq!(e["client"]["model"], "gemma");
        assert_eq!(e["n"], 3);
        let err = expand(&serde_json::json!({"x": "${VLNBOUND_TEST_EXPAND_UNSET}"}), "planner.params").unwrap_err();
        assert!(err.contains("planner.params.x") && err.contains("VLNBOUND_TEST_EXPAND_UNSET"), "{err}");
        assert!(expand(&serde_json::json!("${oops"), "k").is_err());
    }
}
