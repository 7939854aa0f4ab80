//! Semantic checks of the configuration structs.

use crate::config::{LlmConfig, LlmPlannerConfig};
use crate::error::LlmError;

impl LlmConfig {
    /// Checks every value; the error names the key at fault.
    pub fn validate(&self) -> Result<(), LlmError> {
        let url = self.base_url.trim();
        if !(url.starts_with("http://") || url.starts_with("https://")) || url.len() <= "https://".len() {
            return Err(LlmError::bad("client.base_url", format!("`{}` is not an http(s) URL", self.base_url)));
        }
        if self.model.trim().is_empty() {
            return Err(LlmError::bad("client.model", "must not be empty"));
        }
        if !(self.temperature.is_finite() && (0.0..=2.0).contains(&self.temperature)) {
            return Err(LlmError::bad("client.temperature", format!("{} is not in [0, 2]", self.temperature)));
        }
        if !(1..=8192).contains(&self.max_tokens) {
            return Err(LlmError::bad("client.max_tokens", format!("{} is not in [1, 8192]", self.max_tokens)));
        }
        if let Some(var) = &self.api_key_env
            && !is_env_name(var)
        {
            return Err(LlmError::bad(
                "client.api_key_env",
                "must be the NAME of an environment variable ([A-Za-z_][A-Za-z0-9_]*), not a key",
            ));
        }
        positive("client.timeout_s", self.timeout_s)?;
        non_negative("client.backoff_initial_s", self.backoff_initial_s)?;
        non_negative("client.backoff_max_s", self.backoff_max_s)?;
        non_negative("client.retry_after_max_s", self.retry_after_max_s)?;
        if self.backoff_max_s < self.backoff_initial_s {
            return Err(LlmError::bad(
                "client.backoff_max_s",
                format!("{} is below backoff_initial_s = {}", self.backoff_max_s, self.backoff_initial_s),
            ));
        }
        if self.max_retries > 20 {
            return Err(LlmError::bad("client.max_retries", format!("{} is more than 20", self.max_retries)));
        }
        if let Some(dir) = &self.cache_dir
            && dir.as_os_str().is_empty()
        {
            return Err(LlmError::bad("client.cache_dir", "must not be empty (omit it to disable the cache)"));
        }
        Ok(())
    }
}

impl LlmPlannerConfig {
    /// Checks every value, the client's included.
    pub fn validate(&self) -> Result<(), LlmError> {
        self.client.validate()?;
        if self.max_graph_nodes > 64 {
            return Err(LlmError::bad("max_graph_nodes", format!("{} is more than 64", self.max_graph_nodes)));
        }
        if self.max_box_targets > 16 {
            return Err(LlmError::bad("max_box_targets", format!("{} is more than 16", self.max_box_targets)));
        }
        if self.max_objects_per_candidate > 16 || self.max_names_per_node > 32 {
            return Err(LlmError::bad("max_objects_per_candidate", "limits above 16 (32 per node) bloat the prompt"));
        }
        if !(1..=8).contains(&self.max_move_hops) {
            return Err(LlmError::bad("max_move_hops", format!("{} is not in [1, 8]", self.max_move_hops)));
        }
        if !(1..=50).contains(&self.expected_moves) {
            return Err(LlmError::bad("expected_moves", format!("{} is not in [1, 50]", self.expected_moves)));
        }
        if self.max_moves > 0 && self.max_moves < self.goal_min_moves.min(self.expected_moves) {
            return Err(LlmError::bad(
                "max_moves",
                format!("{} ends episodes before stop is ever offered", self.max_moves),
            ));
        }
        if self.through_labels.iter().any(|l| l.trim().is_empty()) {
            return Err(LlmError::bad("through_labels", "contains an empty label"));
        }
        Ok(())
    }
}

fn is_env_name(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

fn positive(key: &'static str, v: f64) -> Result<(), LlmError> {
    if v.is_finite() && v > 0.0 { Ok(()) } else { Err(LlmError::bad(key, format!("{v} is not a positive number"))) }
}

fn non_negative(key: &'static str, v: f64) -> Result<(), LlmError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(LlmError::bad(key, format!("{v} is not a non-negative number")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key_of(e: LlmError) -> &'static str {
        match e {
            LlmError::BadConfig { key, .. } => key,
            other => panic!("not a config error: {other}"),
        }
    }

    #[test]
    fn defaults_are_valid() {
        LlmPlannerConfig::default().validate().unwrap();
    }

    #[test]
    fn each_bad_value_names_its_key() {
        let base = LlmConfig::default();
        let cases: Vec<(LlmConfig, &str)> = vec![
            (LlmConfig { base_url: "localhost:8080".into(), ..base.clone() }, "client.base_url"),
            (LlmConfig { model: " ".into(), ..base.clone() }, "client.model"),
            (LlmConfig { temperature: f64::NAN, ..base.clone() }, "client.temperature"),
            (LlmConfig { temperature: 2.5, ..base.clone() }, "client.temperature"),
            (LlmConfig { max_tokens: 0, ..base.clone() }, "client.max_tokens"),
            (LlmConfig { api_key_env: Some("sk-abc123".into()), ..base.clone() }, "client.api_key_env"),
            (LlmConfig { timeout_s: 0.0, ..base.clone() }, "client.timeout_s"),
            (LlmConfig { backoff_initial_s: -1.0, ..base.clone() }, "client.backoff_initial_s"),
            (LlmConfig { backoff_max_s: 0.1, backoff_initial_s: 1.0, ..base.clone() }, "client.backoff_max_s"),
            (LlmConfig { max_retries: 100, ..base.clone() }, "client.max_retries"),
            (LlmConfig { cache_dir: Some("".into()), ..base.clone() }, "client.cache_dir"),
        ];
        for (cfg, key) in cases {
            assert_eq!(key_of(cfg.validate().unwrap_err()), key);
        }
    }

    #[test]
    fn a_key_given_as_api_key_env_is_not_echoed() {
        let cfg = LlmConfig { api_key_env: Some("sk-proj-SECRET".into()), ..LlmConfig::default() };
        let msg = cfg.validate().unwrap_err().to_string();
        assert!(!msg.contains("SECRET"), "{msg}");
    }

    #[test]
    fn the_readme_example_is_valid() {
        let readme = include_str!("../README.md");
        let start = readme.find("```toml\n").unwrap() + "```toml\n".len();
        let end = start + readme[start..].find("```").unwrap();
        let cfg: LlmPlannerConfig = toml::from_str(&readme[start..end]).unwrap();
        cfg.validate().unwrap();
        assert_eq!(cfg.client.constraint, crate::ConstraintMode::Grammar);
        assert_eq!(cfg.client.api_key_env.as_deref(), Some("OPENAI_API_KEY"));
    }

    #[test]
    fn unknown_keys_are_rejected() {
        let err = toml::from_str::<LlmPlannerConfig>("[client]\nmodle = \"x\"\n").unwrap_err().to_string();
        assert!(err.contains("modle"), "{err}");
        let cfg: LlmPlannerConfig =
            toml::from_str("max_box_targets = 3\n[client]\nconstraint = \"grammar\"\nmax_retries = 2\n").unwrap();
        assert_eq!(cfg.max_box_targets, 3);
        assert_eq!(cfg.client.constraint, crate::ConstraintMode::Grammar);
        assert_eq!(cfg.client.max_retries, 2);
    }
}
