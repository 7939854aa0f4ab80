//! The parameter table of `ideal-masking`, parsed strictly and then checked.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use vlnbound_plugin_sdk::core::ModuleError;
use vlnbound_plugin_sdk::{Manifest, Quantity, bad_param, parse_params};

/// The plugin's name in manifests, experiment files and error messages.
pub const PLUGIN_NAME: &str = "ideal-masking";

/// The fixed ordering of the ideal sequence before truncation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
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

/// The parameters, as written in the experiment file. The manifest's parameter list is derived
/// from this struct (the doc comments are the manifest's one-line docs); `Default` gives the
/// defaults (its `retention` is a placeholder: the key is required).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MaskingParams {
    /// Retention ratio rho in [0, 1]; K = round(rho N), halves away from zero.
    pub retention: f64,
    /// Fixed order: "instruction-first", "distance" or "random".
    #[serde(default)]
    pub order: MaskOrder,
    /// Seed of the random order, combined with the episode seed.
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

/// The manifest: name, version, description, the parameters of [`MaskingParams`], and
/// `retention` as the control variable of the retention curves.
pub fn manifest() -> Manifest {
    Manifest::new(
        PLUGIN_NAME,
        env!("CARGO_PKG_VERSION"),
        "The ideal objects of each viewpoint in a fixed order, truncated to K = round(rho N) (missed detections).",
    )
    .params_from::<MaskingParams>()
    .control("retention", Quantity::Retention)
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
    fn the_derived_spec_matches_the_struct() {
        let m = manifest();
        // Only `retention` is required; the declared defaults parse to `Default`.
        let required: Vec<_> = m.params.iter().filter(|p| p.default.is_none()).map(|p| p.name.as_str()).collect();
        assert_eq!(required, ["retention"]);
        let mut table = serde_json::Value::Object(m.defaults());
        table["retention"] = json!(0.3);
        assert_eq!(MaskingParams::from_table(&table).unwrap(), MaskingParams { retention: 0.3, ..Default::default() });
        // A key the spec does not list is rejected.
        table["ordering"] = json!("random");
        assert!(MaskingParams::from_table(&table).is_err());
        // The enum's wire names are its table names.
        assert_eq!(json!(MaskOrder::Distance), json!(MaskOrder::Distance.name()));
        let control = m.control.as_ref().unwrap();
        assert!(m.params.iter().any(|p| p.name == control.param));
    }
}
