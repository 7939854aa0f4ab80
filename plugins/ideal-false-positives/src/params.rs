//! The parameter table of `ideal-false-positives`, parsed strictly and then checked.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use vlnbound_plugin_sdk::core::ModuleError;
use vlnbound_plugin_sdk::{Manifest, bad_param, parse_params};

/// The plugin's name in manifests, experiment files and error messages.
pub const PLUGIN_NAME: &str = "ideal-false-positives";

/// Largest Poisson mean accepted (the inversion sampler walks `~mean` steps and needs
/// `exp(-mean)` to stay far from underflow).
pub const MAX_MEAN_PER_VIEWPOINT: f64 = 100.0;

/// Largest ratio accepted: ten invented objects per real one is already noise, not perception.
pub const MAX_RATIO: f64 = 10.0;

/// Farthest floor placement accepted, metres (well inside the host's 50 m range check).
pub const MAX_FLOOR_DISTANCE_M: f64 = 20.0;

/// Where false-positive labels come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum LabelSource {
    /// The raw name of an input object drawn uniformly: the viewpoint's label frequencies.
    #[default]
    Scene,
    /// Uniform over the `vocabulary` list.
    Uniform,
    /// The confusion table of `confusion_table`: a row per true label, weights over false labels.
    Confusion,
}

/// Where false-positive box sizes come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum SizeSource {
    /// An input object of the same label, else any input object.
    #[default]
    SameLabel,
    /// Any input object.
    Any,
    /// The size table of `size_table`, else as `same-label`.
    Table,
}

/// What false positives stand on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Support {
    /// Half on the floor near the camera, half next to or on top of input objects.
    #[default]
    Mixed,
    /// On the floor near the camera.
    Floor,
    /// Next to or on top of an input object (the floor when there is none).
    Objects,
}

/// The parameters, as written in the experiment file. The manifest's parameter list is derived
/// from this struct (the doc comments are the manifest's one-line docs); `Default` gives the
/// defaults (its `None` rate is a placeholder: one rate key is required).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FalsePositiveParams {
    /// Poisson mean of false positives per viewpoint, in [0, 100]. Give this or `ratio`.
    #[serde(default)]
    pub mean_per_viewpoint: Option<f64>,
    /// False positives per input (true) object, in [0, 10]; r*N rounded up or down at random so the mean is exactly r*N. Give this or `mean_per_viewpoint`.
    #[serde(default)]
    pub ratio: Option<f64>,
    /// Label source: "scene" (the viewpoint's label frequencies), "uniform" (over `vocabulary`) or "confusion" (`confusion_table`).
    #[serde(default)]
    pub labels: LabelSource,
    /// The labels of "uniform": non-empty, distinct (matterport-raw names).
    #[serde(default)]
    pub vocabulary: Vec<String>,
    /// TSV file of "confusion" (columns true_label, false_label, weight; true_label `*` = any object).
    #[serde(default)]
    pub confusion_table: Option<String>,
    /// Size source: "same-label" (an input object of the label, else any), "any" (any input object) or "table" (`size_table`).
    #[serde(default)]
    pub sizes: SizeSource,
    /// TSV file of "table" (columns label, size_x_m, size_y_m, size_z_m; label `*` = any).
    #[serde(default)]
    pub size_table: Option<String>,
    /// Relative size jitter in [0, 0.9]: each side is scaled by a uniform factor in [1 - j, 1 + j].
    #[serde(default = "default_size_jitter")]
    pub size_jitter: f64,
    /// Support: "mixed" (half floor, half objects), "floor" (near the camera) or "objects" (next to or on top of one).
    #[serde(default)]
    pub support: Support,
    /// Floor placements: [min, max] horizontal distance from the camera, metres, 0 <= min <= max <= 20.
    #[serde(default = "default_floor_distance_m")]
    pub floor_distance_m: [f64; 2],
    /// Camera height above the floor, metres, in [0, 3]: the floor is at the camera's z minus this.
    #[serde(default = "default_camera_height_m")]
    pub camera_height_m: f64,
    /// Score of every false positive, in [0, 1] (true objects keep score 1).
    #[serde(default = "default_score")]
    pub score: f64,
    /// Seed of the per-viewpoint draws, combined with the scan, the viewpoint and the episode seed.
    #[serde(default)]
    pub seed: u64,
}

fn default_size_jitter() -> f64 {
    0.1
}

fn default_floor_distance_m() -> [f64; 2] {
    [0.5, 3.0]
}

fn default_camera_height_m() -> f64 {
    // Matterport's nominal camera height, which the synthetic world uses too.
    1.5
}

fn default_score() -> f64 {
    1.0
}

impl Default for FalsePositiveParams {
    fn default() -> Self {
        Self {
            mean_per_viewpoint: None,
            ratio: None,
            labels: LabelSource::default(),
            vocabulary: Vec::new(),
            confusion_table: None,
            sizes: SizeSource::default(),
            size_table: None,
            size_jitter: default_size_jitter(),
            support: Support::default(),
            floor_distance_m: default_floor_distance_m(),
            camera_height_m: default_camera_height_m(),
            score: default_score(),
            seed: 0,
        }
    }
}

/// How many false positives a viewpoint gets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rate {
    /// Poisson with this mean.
    Poisson(f64),
    /// This many per input object, stochastically rounded.
    Ratio(f64),
}

impl FalsePositiveParams {
    /// Parses and checks a parameter table; errors name the plugin and the key.
    pub fn from_table(table: &serde_json::Value) -> Result<Self, ModuleError> {
        let params: FalsePositiveParams = parse_params(PLUGIN_NAME, table)?;
        params.validate()?;
        Ok(params)
    }

    /// The rate, from whichever of `mean_per_viewpoint` and `ratio` is given.
    pub fn rate(&self) -> Result<Rate, ModuleError> {
        let in_range = |key: &str, v: f64, max: f64| {
            if (0.0..=max).contains(&v) {
                Ok(v)
            } else {
                Err(bad_param(PLUGIN_NAME, key, format!("must be in [0, {max}], got {v}")))
            }
        };
        match (self.mean_per_viewpoint, self.ratio) {
            (Some(m), None) => in_range("mean_per_viewpoint", m, MAX_MEAN_PER_VIEWPOINT).map(Rate::Poisson),
            (None, Some(r)) => in_range("ratio", r, MAX_RATIO).map(Rate::Ratio),
            (Some(_), Some(_)) => {
                Err(bad_param(PLUGIN_NAME, "ratio", "give `mean_per_viewpoint` or `ratio`, not both"))
            }
            (None, None) => Err(bad_param(PLUGIN_NAME, "mean_per_viewpoint", "required (or give `ratio`)")),
        }
    }

    /// Semantic checks that serde cannot express (the table files are read by the module).
    pub fn validate(&self) -> Result<(), ModuleError> {
        self.rate()?;
        let bad = |key: &str, why: String| Err(bad_param(PLUGIN_NAME, key, why));
        match self.labels {
            LabelSource::Uniform if self.vocabulary.is_empty() => {
                return bad("vocabulary", "required, non-empty, with `labels = \"uniform\"`".into());
            }
            LabelSource::Confusion if self.confusion_table.is_none() => {
                return bad("confusion_table", "required with `labels = \"confusion\"`".into());
            }
            _ => {}
        }
        if self.labels != LabelSource::Uniform && !self.vocabulary.is_empty() {
            return bad("vocabulary", "only with `labels = \"uniform\"`".into());
        }
        if self.labels != LabelSource::Confusion && self.confusion_table.is_some() {
            return bad("confusion_table", "only with `labels = \"confusion\"`".into());
        }
        for (i, label) in self.vocabulary.iter().enumerate() {
            if label.trim().is_empty() {
                return bad("vocabulary", format!("entry #{i} is empty"));
            }
            if self.vocabulary[..i].contains(label) {
                return bad("vocabulary", format!("`{label}` appears twice"));
            }
        }
        match (self.sizes, &self.size_table) {
            (SizeSource::Table, None) => return bad("size_table", "required with `sizes = \"table\"`".into()),
            (SizeSource::SameLabel | SizeSource::Any, Some(_)) => {
                return bad("size_table", "only with `sizes = \"table\"`".into());
            }
            _ => {}
        }
        if !(0.0..=0.9).contains(&self.size_jitter) {
            return bad("size_jitter", format!("must be in [0, 0.9], got {}", self.size_jitter));
        }
        let [near, far] = self.floor_distance_m;
        if !(0.0 <= near && near <= far && far <= MAX_FLOOR_DISTANCE_M) {
            return bad(
                "floor_distance_m",
                format!("must be [min, max] with 0 <= min <= max <= {MAX_FLOOR_DISTANCE_M}, got [{near}, {far}]"),
            );
        }
        if !(0.0..=3.0).contains(&self.camera_height_m) {
            return bad("camera_height_m", format!("must be in [0, 3], got {}", self.camera_height_m));
        }
        if !(0.0..=1.0).contains(&self.score) {
            return bad("score", format!("must be in [0, 1], got {}", self.score));
        }
        Ok(())
    }
}

/// The manifest: name, version, description and the parameters of [`FalsePositiveParams`]. No
/// control variable: false positives are neither of the two quantities the curves are drawn over.
pub fn manifest() -> Manifest {
    Manifest::new(
        PLUGIN_NAME,
        env!("CARGO_PKG_VERSION"),
        "The input detections plus spurious ones (no object id) at a Poisson or per-object rate, with drawn \
         labels, plausible sizes and support, seeded per viewpoint.",
    )
    .params_from::<FalsePositiveParams>()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;
    use vlnbound_plugin_sdk::core::modules::ModuleErrorKind;

    fn err(table: serde_json::Value) -> String {
        let e = FalsePositiveParams::from_table(&table).unwrap_err();
        assert_eq!(e.kind, ModuleErrorKind::BadParameters);
        assert!(e.message.contains("ideal-false-positives"), "{}", e.message);
        e.message
    }

    #[test]
    fn rates_and_sources_parse() {
        let p = FalsePositiveParams::from_table(&json!({"mean_per_viewpoint": 2})).unwrap();
        assert_eq!(p, FalsePositiveParams { mean_per_viewpoint: Some(2.0), ..Default::default() });
        assert_eq!(p.rate().unwrap(), Rate::Poisson(2.0));
        let p = FalsePositiveParams::from_table(&json!({
            "ratio": 0.5, "labels": "uniform", "vocabulary": ["chair", "lamp"], "sizes": "table",
            "size_table": "s.tsv", "support": "floor", "floor_distance_m": [1, 2], "score": 0.4, "seed": 9
        }))
        .unwrap();
        assert_eq!(p.rate().unwrap(), Rate::Ratio(0.5));
        assert_eq!((p.labels, p.sizes, p.support), (LabelSource::Uniform, SizeSource::Table, Support::Floor));
        let p =
            FalsePositiveParams::from_table(&json!({"ratio": 0, "labels": "confusion", "confusion_table": "c.tsv"}));
        assert_eq!(p.unwrap().labels, LabelSource::Confusion);
    }

    #[test]
    fn bad_tables_name_the_key() {
        assert!(err(json!({})).contains("`mean_per_viewpoint`"));
        assert!(err(json!({"mean_per_viewpoint": 1, "ratio": 1})).contains("`ratio`"));
        assert!(err(json!({"mean_per_viewpoint": -1})).contains("`mean_per_viewpoint`"));
        assert!(err(json!({"mean_per_viewpoint": 101})).contains("`mean_per_viewpoint`"));
        assert!(err(json!({"ratio": 11})).contains("`ratio`"));
        assert!(err(json!({"ratio": "many"})).contains("`ratio`"));
        assert!(err(json!({"ratio": 1, "mean": 2})).contains("`mean`"));
        assert!(err(json!({"ratio": 1, "labels": "uniform"})).contains("`vocabulary`"));
        assert!(err(json!({"ratio": 1, "labels": "uniform", "vocabulary": ["a", "a"]})).contains("`vocabulary`"));
        assert!(err(json!({"ratio": 1, "labels": "uniform", "vocabulary": [" "]})).contains("`vocabulary`"));
        assert!(err(json!({"ratio": 1, "vocabulary": ["a"]})).contains("`vocabulary`"));
        assert!(err(json!({"ratio": 1, "labels": "confusion"})).contains("`confusion_table`"));
        assert!(err(json!({"ratio": 1, "confusion_table": "c.tsv"})).contains("`confusion_table`"));
        assert!(err(json!({"ratio": 1, "labels": "frequent"})).contains("`labels`"));
        assert!(err(json!({"ratio": 1, "sizes": "table"})).contains("`size_table`"));
        assert!(err(json!({"ratio": 1, "size_table": "s.tsv"})).contains("`size_table`"));
        assert!(err(json!({"ratio": 1, "size_jitter": 1.0})).contains("`size_jitter`"));
        assert!(err(json!({"ratio": 1, "support": "walls"})).contains("`support`"));
        assert!(err(json!({"ratio": 1, "floor_distance_m": [2, 1]})).contains("`floor_distance_m`"));
        assert!(err(json!({"ratio": 1, "floor_distance_m": [0, 30]})).contains("`floor_distance_m`"));
        assert!(err(json!({"ratio": 1, "floor_distance_m": [1]})).contains("`floor_distance_m`"));
        assert!(err(json!({"ratio": 1, "camera_height_m": -0.1})).contains("`camera_height_m`"));
        assert!(err(json!({"ratio": 1, "score": 1.5})).contains("`score`"));
        assert!(err(json!({"ratio": 1, "seed": -1})).contains("`seed`"));
    }

    #[test]
    fn the_derived_spec_matches_the_struct() {
        let m = manifest();
        assert!(m.control.is_none());
        assert!(m.params.iter().all(|p| p.default.is_some()), "one rate key is required, which `validate` checks");
        let names: Vec<_> = m.params.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names[..2], ["mean_per_viewpoint", "ratio"]);
        let mut table = serde_json::Value::Object(m.defaults());
        table["ratio"] = json!(0.25);
        let p = FalsePositiveParams::from_table(&table).unwrap();
        assert_eq!(p, FalsePositiveParams { ratio: Some(0.25), ..Default::default() });
        assert_eq!(json!(SizeSource::SameLabel), json!("same-label"));
    }
}
