//! The parameter table of `ideal-aspect`, parsed strictly and then checked.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use vlnbound_plugin_sdk::core::ModuleError;
use vlnbound_plugin_sdk::{Manifest, Quantity, bad_param, parse_params};

use crate::distort::factor_for_iou;

/// The plugin's name in manifests, experiment files and error messages.
pub const PLUGIN_NAME: &str = "ideal-aspect";

/// The factors accepted, `[min, max]`: beyond them a 2 m box would reach past the host's 50 m
/// range check (or shrink to centimetres), which no perception error looks like.
pub const FACTOR_RANGE: [f64; 2] = [0.01, 100.0];

/// The smallest target IoU accepted: the stretch factor `(1 + phi) / (2 phi)` is 50.5 there.
pub const MIN_TARGET_IOU: f64 = 0.01;

/// Which box axis the factor scales (the other two take `1 / sqrt(factor)` each).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum AspectAxis {
    /// The shortest side (a door's thickness: the paper's Through-skill failure), ties by index.
    #[default]
    Thinnest,
    /// The longest side, ties by index.
    Longest,
    /// Box axis x (`size[0]`).
    X,
    /// Box axis y (`size[1]`).
    Y,
    /// Box axis z (`size[2]`, the height of an upright box).
    Z,
    /// One of the three, drawn per object from a seeded RNG.
    Random,
}

impl AspectAxis {
    /// The name used in parameter tables.
    pub fn name(self) -> &'static str {
        match self {
            AspectAxis::Thinnest => "thinnest",
            AspectAxis::Longest => "longest",
            AspectAxis::X => "x",
            AspectAxis::Y => "y",
            AspectAxis::Z => "z",
            AspectAxis::Random => "random",
        }
    }
}

/// Whether the calibrated factor grows or shrinks the chosen axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Direction {
    /// The chosen axis grows by `f = (1 + phi) / (2 phi) >= 1`.
    #[default]
    Stretch,
    /// The chosen axis shrinks by `f = 2 phi / (1 + phi) <= 1`.
    Shrink,
}

/// The parameters, as written in the experiment file. The manifest's parameter list is derived
/// from this struct (the doc comments are the manifest's one-line docs).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AspectParams {
    /// Scale of the chosen box axis, in [0.01, 100]; the other two axes are scaled by 1/sqrt(factor) each, so the volume is kept. Give this or `target_iou`.
    #[serde(default)]
    pub factor: Option<f64>,
    /// Target IoU in [0.01, 1] between the distorted and the input box (same centre, rotation and volume); the factor is solved for it. Give this or `factor`.
    #[serde(default)]
    pub target_iou: Option<f64>,
    /// With `target_iou` only: "stretch" (the chosen axis grows; the default) or "shrink".
    #[serde(default)]
    pub direction: Option<Direction>,
    /// The box axis the factor scales: "thinnest", "longest", "x", "y", "z" (the box's own axes) or "random" (per object).
    #[serde(default)]
    pub axis: AspectAxis,
    /// Seed of the "random" axis choice, combined with the episode seed.
    #[serde(default)]
    pub seed: u64,
}

impl AspectParams {
    /// Parses and checks a parameter table; errors name the plugin and the key.
    pub fn from_table(table: &serde_json::Value) -> Result<Self, ModuleError> {
        let params: AspectParams = parse_params(PLUGIN_NAME, table)?;
        params.validate()?;
        Ok(params)
    }

    /// Semantic checks that serde cannot express.
    pub fn validate(&self) -> Result<(), ModuleError> {
        self.factor().map(|_| ())
    }

    /// The factor applied to the chosen axis: `factor` as given, or solved from `target_iou`
    /// and `direction` (see [`factor_for_iou`]).
    pub fn factor(&self) -> Result<f64, ModuleError> {
        let [lo, hi] = FACTOR_RANGE;
        match (self.factor, self.target_iou) {
            (Some(f), None) => {
                if self.direction.is_some() {
                    return Err(bad_param(PLUGIN_NAME, "direction", "only with `target_iou` (a factor sets its own)"));
                }
                if !(lo..=hi).contains(&f) {
                    return Err(bad_param(PLUGIN_NAME, "factor", format!("must be in [{lo}, {hi}], got {f}")));
                }
                Ok(f)
            }
            (None, Some(phi)) => {
                if !(MIN_TARGET_IOU..=1.0).contains(&phi) {
                    return Err(bad_param(
                        PLUGIN_NAME,
                        "target_iou",
                        format!("must be in [{MIN_TARGET_IOU}, 1], got {phi}"),
                    ));
                }
                Ok(factor_for_iou(phi, self.direction.unwrap_or_default()))
            }
            (Some(_), Some(_)) => Err(bad_param(PLUGIN_NAME, "factor", "give `factor` or `target_iou`, not both")),
            (None, None) => Err(bad_param(PLUGIN_NAME, "target_iou", "required (or give `factor`)")),
        }
    }
}

/// The manifest: name, version, description, the parameters of [`AspectParams`], and
/// `target_iou` as the control variable of IoU curves.
pub fn manifest() -> Manifest {
    Manifest::new(
        PLUGIN_NAME,
        env!("CARGO_PKG_VERSION"),
        "Box proportions distorted at a fixed centre, rotation and volume: one axis scaled by a factor, \
         given or solved so that IoU(distorted, input) equals the target.",
    )
    .params_from::<AspectParams>()
    .control("target_iou", Quantity::Iou)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;
    use vlnbound_plugin_sdk::core::modules::ModuleErrorKind;

    fn err(table: serde_json::Value) -> String {
        let e = AspectParams::from_table(&table).unwrap_err();
        assert_eq!(e.kind, ModuleErrorKind::BadParameters);
        assert!(e.message.contains("ideal-aspect"), "{}", e.message);
        e.message
    }

    #[test]
    fn both_modes_parse_and_give_their_factor() {
        let p = AspectParams::from_table(&json!({"factor": 2.5})).unwrap();
        assert_eq!(p, AspectParams { factor: Some(2.5), ..Default::default() });
        assert_eq!(p.factor().unwrap(), 2.5);
        let p = AspectParams::from_table(&json!({"target_iou": 0.5, "axis": "z", "seed": 4})).unwrap();
        assert_eq!(p.axis, AspectAxis::Z);
        assert!((p.factor().unwrap() - 1.5).abs() < 1e-15, "(1 + 0.5) / (2 * 0.5)");
        let p = AspectParams::from_table(&json!({"target_iou": 0.5, "direction": "shrink"})).unwrap();
        assert!((p.factor().unwrap() - 2.0 / 3.0).abs() < 1e-15);
        assert_eq!(AspectParams::from_table(&json!({"target_iou": 1})).unwrap().factor().unwrap(), 1.0);
    }

    #[test]
    fn bad_tables_name_the_key() {
        assert!(err(json!({})).contains("`target_iou`"));
        assert!(err(json!({"target_iou": 0.5, "factr": 1})).contains("`factr`"));
        assert!(err(json!({"target_iou": 0.5, "factor": 2.0})).contains("`factor`"));
        assert!(err(json!({"target_iou": 0.0})).contains("`target_iou`"));
        assert!(err(json!({"target_iou": 1.2})).contains("`target_iou`"));
        assert!(err(json!({"target_iou": "low"})).contains("`target_iou`"));
        assert!(err(json!({"factor": 0.0})).contains("`factor`"));
        assert!(err(json!({"factor": 1000.0})).contains("`factor`"));
        assert!(err(json!({"factor": 2.0, "direction": "shrink"})).contains("`direction`"));
        assert!(err(json!({"target_iou": 0.5, "direction": "sideways"})).contains("`direction`"));
        assert!(err(json!({"target_iou": 0.5, "axis": "w"})).contains("`axis`"));
        assert!(err(json!({"target_iou": 0.5, "seed": -3})).contains("`seed`"));
    }

    #[test]
    fn the_derived_spec_matches_the_struct() {
        let m = manifest();
        let names: Vec<_> = m.params.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["factor", "target_iou", "direction", "axis", "seed"]);
        // Nothing is required by serde (one of two keys is, which `validate` checks).
        assert!(m.params.iter().all(|p| p.default.is_some()));
        let mut table = serde_json::Value::Object(m.defaults());
        table["target_iou"] = json!(0.3);
        let p = AspectParams::from_table(&table).unwrap();
        assert_eq!(p, AspectParams { target_iou: Some(0.3), ..Default::default() });
        assert_eq!(json!(AspectAxis::Longest), json!(AspectAxis::Longest.name()));
        let control = m.control.as_ref().unwrap();
        assert!(m.params.iter().any(|p| p.name == control.param));
    }
}
