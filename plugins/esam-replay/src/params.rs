//! The parameter table of `esam-replay`, parsed strictly and then checked.

use std::path::PathBuf;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use vlnbound_plugin_sdk::core::ModuleError;
use vlnbound_plugin_sdk::{Inputs, Manifest, bad_param, parse_params};

/// The plugin's name in manifests, experiment files and error messages.
pub const PLUGIN_NAME: &str = "esam-replay";

/// What a viewpoint without a recording gives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum MissingPolicy {
    /// No detections (the detector saw nothing there, or was not run there).
    #[default]
    Empty,
    /// A failed call naming the scan and the viewpoint.
    Error,
}

impl MissingPolicy {
    /// The name used in parameter tables.
    pub fn name(self) -> &'static str {
        match self {
            MissingPolicy::Empty => "empty",
            MissingPolicy::Error => "error",
        }
    }
}

/// The parameters, as written in the experiment file. The manifest's parameter list is derived
/// from this struct; `Default` gives the defaults (its `dir` is a placeholder: the key is
/// required).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ReplayParams {
    /// Directory of per-scan recordings: <scan>.json, or <scan>.npz with <scan>.npz.json.
    pub dir: PathBuf,
    /// Vocabulary the recorded labels are in, passed on for the vocab-mapper (e.g. scannet200).
    #[serde(default = "default_vocabulary")]
    pub vocabulary: String,
    /// Detections scoring below this are dropped, in [0, 1].
    #[serde(default)]
    pub score_threshold: f64,
    /// At most this many detections per viewpoint, the highest scores; 0 = no cap.
    #[serde(default)]
    pub top_k: usize,
    /// A viewpoint without a recording: "empty" (no detections) or "error" (the call fails).
    #[serde(default)]
    pub missing: MissingPolicy,
}

fn default_vocabulary() -> String {
    "scannet200".into()
}

impl Default for ReplayParams {
    fn default() -> Self {
        Self {
            dir: PathBuf::new(),
            vocabulary: default_vocabulary(),
            score_threshold: 0.0,
            top_k: 0,
            missing: MissingPolicy::Empty,
        }
    }
}

impl ReplayParams {
    /// Parses and checks a parameter table; errors name the plugin and the key.
    pub fn from_table(table: &serde_json::Value) -> Result<Self, ModuleError> {
        let params: ReplayParams = parse_params(PLUGIN_NAME, table)?;
        params.validate()?;
        Ok(params)
    }

    /// Semantic checks that serde cannot express, the directory's existence included.
    pub fn validate(&self) -> Result<(), ModuleError> {
        if !(0.0..=1.0).contains(&self.score_threshold) {
            let why = format!("must be in [0, 1], got {}", self.score_threshold);
            return Err(bad_param(PLUGIN_NAME, "score_threshold", why));
        }
        if self.vocabulary.trim().is_empty() {
            return Err(bad_param(PLUGIN_NAME, "vocabulary", "must not be empty"));
        }
        if !self.dir.is_dir() {
            let why = format!("`{}` is not a directory", self.dir.display());
            return Err(bad_param(PLUGIN_NAME, "dir", why));
        }
        Ok(())
    }
}

/// The manifest: name, version, description and the parameters of [`ReplayParams`]. It reads
/// neither frames nor (for its output) the ideal objects; `Inputs::Ideal` is the declaration
/// for which the harness renders no frames.
pub fn manifest() -> Manifest {
    Manifest::new(
        PLUGIN_NAME,
        env!("CARGO_PKG_VERSION"),
        "Replays detections recorded per (scan, viewpoint) from ESAM or any other 3D detector.",
    )
    .params_from::<ReplayParams>()
    .inputs(Inputs::Ideal)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;
    use vlnbound_plugin_sdk::core::modules::ModuleErrorKind;

    fn here() -> String {
        env!("CARGO_MANIFEST_DIR").to_string()
    }

    fn err(table: serde_json::Value) -> String {
        let e = ReplayParams::from_table(&table).unwrap_err();
        assert_eq!(e.kind, ModuleErrorKind::BadParameters);
        assert!(e.message.contains("esam-replay"), "{}", e.message);
        e.message
    }

    #[test]
    fn defaults_and_full_tables_parse() {
        let p = ReplayParams::from_table(&json!({"dir": here()})).unwrap();
        assert_eq!(p, ReplayParams { dir: here().into(), ..ReplayParams::default() });
        let table = json!({"dir": here(), "vocabulary": "scannet20", "score_threshold": 0.25, "top_k": 3,
                           "missing": "error"});
        let p = ReplayParams::from_table(&table).unwrap();
        assert_eq!((p.vocabulary.as_str(), p.score_threshold, p.top_k), ("scannet20", 0.25, 3));
        assert_eq!(p.missing, MissingPolicy::Error);
    }

    #[test]
    fn bad_tables_name_the_key() {
        assert!(err(json!({})).contains("`dir`"));
        assert!(err(json!({"dir": here(), "topk": 3})).contains("`topk`"));
        assert!(err(json!({"dir": here(), "score_threshold": 1.5})).contains("`score_threshold`"));
        assert!(err(json!({"dir": here(), "top_k": -1})).contains("`top_k`"));
        assert!(err(json!({"dir": here(), "missing": "skip"})).contains("`missing`"));
        assert!(err(json!({"dir": here(), "vocabulary": " "})).contains("`vocabulary`"));
        let missing = format!("{}/no-such-dir", here());
        let message = err(json!({ "dir": missing }));
        assert!(message.contains("`dir`") && message.contains(&missing), "{message}");
    }

    #[test]
    fn the_derived_spec_matches_the_struct() {
        let m = manifest();
        assert_eq!(m.inputs, Inputs::Ideal);
        let required: Vec<_> = m.params.iter().filter(|p| p.default.is_none()).map(|p| p.name.as_str()).collect();
        assert_eq!(required, ["dir"]);
        let mut table = serde_json::Value::Object(m.defaults());
        table["dir"] = json!(here());
        assert_eq!(
            ReplayParams::from_table(&table).unwrap(),
            ReplayParams { dir: here().into(), ..Default::default() }
        );
        assert_eq!(json!(MissingPolicy::Error), json!(MissingPolicy::Error.name()));
        assert_eq!(json!(MissingPolicy::Empty), json!(MissingPolicy::Empty.name()));
    }
}
