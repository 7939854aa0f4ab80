//! The parameter table of `ideal-drift`, parsed strictly and then checked.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use vlnbound_plugin_sdk::core::ModuleError;
use vlnbound_plugin_sdk::{Manifest, Quantity, bad_param, parse_params};

/// The plugin's name in manifests, experiment files and error messages.
pub const PLUGIN_NAME: &str = "ideal-drift";

/// Which axes the per-object sign vector `sigma` refers to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum DriftAxes {
    /// `Delta = t * sigma` in the world frame (the paper's "each axis").
    #[default]
    World,
    /// `Delta = t * R sigma`: along the box's own axes.
    Box,
}

impl DriftAxes {
    /// The name used in parameter tables.
    pub fn name(self) -> &'static str {
        match self {
            DriftAxes::World => "world",
            DriftAxes::Box => "box",
        }
    }
}

/// The parameters, as written in the experiment file. The manifest's parameter list is derived
/// from this struct (the doc comments are the manifest's one-line docs); `Default` gives the
/// defaults (its `target_iou` is a placeholder: the key is required).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DriftParams {
    /// Target IoU phi in [0, 1]; 1 = no drift, 0 = boxes just touch.
    pub target_iou: f64,
    /// Axes of the sign vector: "world" or "box" (the box's own axes).
    #[serde(default)]
    pub axes: DriftAxes,
    /// Seed of the per-object directions, combined with the episode seed.
    #[serde(default)]
    pub seed: u64,
}

impl DriftParams {
    /// Parses and checks a parameter table; errors name the plugin and the key.
    pub fn from_table(table: &serde_json::Value) -> Result<Self, ModuleError> {
        let params: DriftParams = parse_params(PLUGIN_NAME, table)?;
        params.validate()?;
        Ok(params)
    }

    /// Semantic checks that serde cannot express.
    pub fn validate(&self) -> Result<(), ModuleError> {
        if !(0.0..=1.0).contains(&self.target_iou) {
            return Err(bad_param(PLUGIN_NAME, "target_iou", format!("must be in [0, 1], got {}", self.target_iou)));
        }
        Ok(())
    }
}

/// The manifest: name, version, description, the parameters of [`DriftParams`], and
/// `target_iou` as the control variable of the drift curves.
pub fn manifest() -> Manifest {
    Manifest::new(
        PLUGIN_NAME,
        env!("CARGO_PKG_VERSION"),
        "Ideal boxes translated by a per-object +-1 sign vector, scaled so that IoU(noisy, ideal) equals the target.",
    )
    .params_from::<DriftParams>()
    .control("target_iou", Quantity::Iou)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;
    use vlnbound_plugin_sdk::core::modules::ModuleErrorKind;

    fn err(table: serde_json::Value) -> String {
        let e = DriftParams::from_table(&table).unwrap_err();
        assert_eq!(e.kind, ModuleErrorKind::BadParameters);
        assert!(e.message.contains("ideal-drift"), "{}", e.message);
        e.message
    }

    #[test]
    fn defaults_and_full_tables_parse() {
        let p = DriftParams::from_table(&json!({"target_iou": 0.5})).unwrap();
        assert_eq!(p, DriftParams { target_iou: 0.5, axes: DriftAxes::World, seed: 0 });
        let p = DriftParams::from_table(&json!({"target_iou": 1, "axes": "box", "seed": 7})).unwrap();
        assert_eq!(p, DriftParams { target_iou: 1.0, axes: DriftAxes::Box, seed: 7 });
    }

    #[test]
    fn bad_tables_name_the_key() {
        assert!(err(json!({"target_iou": 0.5, "sead": 1})).contains("`sead`"));
        assert!(err(json!({})).contains("`target_iou`"));
        assert!(err(json!({"target_iou": "high"})).contains("`target_iou`"));
        assert!(err(json!({"target_iou": 1.5})).contains("`target_iou`"));
        assert!(err(json!({"target_iou": -0.1})).contains("`target_iou`"));
        assert!(err(json!({"target_iou": 0.5, "axes": "diagonal"})).contains("`axes`"));
        assert!(err(json!({"target_iou": 0.5, "seed": -1})).contains("`seed`"));
        assert!(err(json!([0.5])).contains("table"));
    }

    #[test]
    fn the_derived_spec_matches_the_struct() {
        let m = manifest();
        // Only `target_iou` is required; the declared defaults parse to `Default`.
        let required: Vec<_> = m.params.iter().filter(|p| p.default.is_none()).map(|p| p.name.as_str()).collect();
        assert_eq!(required, ["target_iou"]);
        let mut table = serde_json::Value::Object(m.defaults());
        table["target_iou"] = json!(0.3);
        assert_eq!(DriftParams::from_table(&table).unwrap(), DriftParams { target_iou: 0.3, ..Default::default() });
        // A key the spec does not list is rejected.
        table["sead"] = json!(1);
        assert!(DriftParams::from_table(&table).is_err());
        assert_eq!(json!(DriftAxes::Box), json!(DriftAxes::Box.name()));
        let control = m.control.as_ref().unwrap();
        assert!(m.params.iter().any(|p| p.name == control.param));
    }
}
