//! The parameter table of `ideal-masking`, parsed strictly and then checked.

use serde::Deserialize;
use vlnbound_plugin_sdk::core::ModuleError;
use vlnbound_plugin_sdk::{Manifest, ParamSpec, ParamType, bad_param, parse_params};

/// The plugin's name in manifests, experiment files and error messages.
pub const PLUGIN_NAME: &str = "ideal-masking";

/// The fixed ordering of the ideal sequence before truncation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MaskOrder {
    /// Objects the instruction mentions first, then the rest; each group by distance (the
    /// paper's choice: keep key objects and those that explain the scene).
    #[default]
    InstructionFirst,
    /// By distance from the camera.
    Distance,
    /// A fixed pseudo-random permutation per (scan, viewpoint, seed).
    Random,
}

impl MaskOrder {
    /// The name used in parameter tables.
    pub fn name(self) -> &'static str {
        match self {
            MaskOrder::InstructionFirst => "instruction-first",
            MaskOrder::Distance => "distance",
            MaskOrder::Random => "random",
        }
    }
}

/// The parameters, as written in the experiment file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaskingParams {
    /// Retention ratio `rho` in `[0, 1]` (required).
    pub retention: f64,
    /// The fixed ordering.
    #[serde(default)]
    pub order: MaskOrder,
    /// Seed of the `random` order, combined with the episode's seed.
    #[serde(default)]
    pub seed: u64,
}

impl MaskingParams {
    /// Parses and checks a parameter table; errors name the plugin and the key.
    pub fn from_table(table: &serde_json::Value) -> Result<Self, ModuleError> {
        let params: MaskingParams = parse_params(PLUGIN_NAME, table)?;
        params.validate()?;
        Ok(params)
    }

    /// Semantic checks that serde cannot express.
    pub fn validate(&self) -> Result<(), ModuleError> {
        if !(0.0..=1.0).contains(&self.retention) {
            return Err(bad_param(PLUGIN_NAME, "retention", format!("must be in [0, 1], got {}", self.retention)));
        }
        Ok(())
    }
}

/// The manifest: name, version, description and documented parameters.
pub fn manifest() -> Manifest {
    Manifest::new(
        PLUGIN_NAME,
        env!("CARGO_PKG_VERSION"),
        "The ideal objects of each viewpoint in a fixed order, truncated to K = round(rho N) (missed detections).",
    )
    .param(ParamSpec::required(
        "retention",
        ParamType::Float,
        "Retention ratio rho in [0, 1]; K = round(rho N), halves away from zero.",
    ))
    .param(ParamSpec::new(
        "order",
        ParamType::String,
        "instruction-first",
        "Fixed order: \"instruction-first\", \"distance\" or \"random\".",
    ))
    .param(ParamSpec::new(
        "seed",
        ParamType::Integer,
        0,
        "Seed of the random order, combined with the episode seed.",
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;
    use vlnbound_plugin_sdk::core::modules::ModuleErrorKind;

    fn err(table: serde_json::Value) -> String {
        let e = MaskingParams::from_table(&table).unwrap_err();
        assert_eq!(e.kind, ModuleErrorKind::BadParameters);
        assert!(e.message.contains("ideal-masking"), "{}", e.message);
        e.message
    }

    #[test]
    fn defaults_and_full_tables_parse() {
        let p = MaskingParams::from_table(&json!({"retention": 0.5})).unwrap();
        assert_eq!(p, MaskingParams { retention: 0.5, order: MaskOrder::InstructionFirst, seed: 0 });
        let p = MaskingParams::from_table(&json!({"retention": 0, "order": "random", "seed": 3})).unwrap();
        assert_eq!(p, MaskingParams { retention: 0.0, order: MaskOrder::Random, seed: 3 });
        assert_eq!(
            MaskingParams::from_table(&json!({"retention": 1, "order": "distance"})).unwrap().order,
            MaskOrder::Distance
        );
    }

    #[test]
    fn bad_tables_name_the_key() {
        assert!(err(json!({"retention": 0.5, "ordering": "random"})).contains("`ordering`"));
        assert!(err(json!({"order": "random"})).contains("`retention`"));
        assert!(err(json!({"retention": "most"})).contains("`retention`"));
        assert!(err(json!({"retention": 1.01})).contains("`retention`"));
        assert!(err(json!({"retention": 0.5, "order": "alphabetical"})).contains("`order`"));
        assert!(err(json!({"retention": 0.5, "seed": 1.5})).contains("`seed`"));
        assert!(err(json!("0.5")).contains("table"));
    }

    #[test]
    fn manifest_defaults_match_serde_defaults() {
        let m = manifest();
        let mut table = serde_json::Value::Object(m.defaults());
        table["retention"] = json!(0.3);
        let p = MaskingParams::from_table(&table).unwrap();
        assert_eq!((p.order, p.seed), (MaskOrder::default(), 0));
        let names: Vec<_> = m.params.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["retention", "order", "seed"]);
        assert_eq!(m.params[1].default, Some(json!(MaskOrder::default().name())));
    }
}
