//! The model contract, checked when a model is opened: what the graph's inputs, outputs and
//! metadata must be (CONTRACT.md is the reference for people exporting their own network).
//! Pure: the ONNX Runtime session is only asked for the names, types, shapes and metadata.

use crate::features::{FEATURE_COUNT, FEATURE_NAMES};

/// The value of `vlnbound.contract` this plugin implements.
pub const CONTRACT: &str = "vlnbound-point-classifier/1";
/// The input: standardised features, float32 `[n, FEATURE_COUNT]`.
pub const INPUT: &str = "features";
/// Output: the class index per point, int64 `[n]`.
pub const OUTPUT_LABEL: &str = "label";
/// Output: the probability of that class per point, float32 `[n]`.
pub const OUTPUT_SCORE: &str = "score";

/// The detector vocabularies the vocab-mapper has tables for (`vlnbound.vocabulary` must be
/// one: a label in any other vocabulary would reach the navigator unmapped, silently). A test
/// keeps this list equal to the mapper's.
pub const KNOWN_VOCABULARIES: [&str; 5] = ["scannet20", "scannet200", "nyu40", "mpcat40", "matterport-raw"];

/// Element type and shape of a graph input or output (`-1` for a dynamic dimension).
#[derive(Debug, Clone, PartialEq)]
pub struct Port {
    /// Name.
    pub name: String,
    /// Element type (`"float32"`, `"int64"`, ...); `None` for a non-tensor.
    pub dtype: Option<String>,
    /// Dimensions.
    pub shape: Vec<i64>,
}

/// A checked model: its vocabulary, classes and preprocessing constants.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelContract {
    /// The vocabulary of the class names (`"scannet20"`, `"scannet200"`, ...).
    pub vocabulary: String,
    /// Class names, by output index.
    pub classes: Vec<String>,
    /// Per class: never an object (void, wall, floor, ceiling).
    pub is_void: Vec<bool>,
    /// Per feature: the mean subtracted before the network.
    pub feature_mean: Vec<f32>,
    /// Per feature: the scale divided by (never 0).
    pub feature_std: Vec<f32>,
    /// The training summary (`vlnbound.training`), as JSON, if present.
    pub training: Option<serde_json::Value>,
}

impl ModelContract {
    /// Standardises a row-major `n x FEATURE_COUNT` matrix in place.
    pub fn standardise(&self, features: &mut [f32]) {
        for row in features.chunks_exact_mut(FEATURE_COUNT) {
            for (k, x) in row.iter_mut().enumerate() {
                *x = (*x - self.feature_mean[k]) / self.feature_std[k];
            }
        }
    }
}

/// Checks the ports and the metadata; the error lists every difference found, one per line.
pub fn check(
    inputs: &[Port],
    outputs: &[Port],
    metadata: &dyn Fn(&str) -> Option<String>,
) -> Result<ModelContract, Vec<String>> {
    let mut problems = Vec::new();
    match inputs {
        [p] if p.name == INPUT => {
            check_port(p, "float32", &[-1, FEATURE_COUNT as i64], &mut problems);
        }
        _ => problems.push(format!(
            "inputs: expected exactly one input `{INPUT}` (float32 [n, {FEATURE_COUNT}]), found {}",
            names(inputs)
        )),
    }
    for (name, dtype) in [(OUTPUT_LABEL, "int64"), (OUTPUT_SCORE, "float32")] {
        match outputs.iter().find(|p| p.name == name) {
            Some(p) => check_port(p, dtype, &[-1], &mut problems),
            None => problems.push(format!("outputs: no output `{name}` ({dtype} [n]); found {}", names(outputs))),
        }
    }
    let get = |key: &str, problems: &mut Vec<String>| {
        let v = metadata(key);
        if v.is_none() {
            problems.push(format!("metadata: no `{key}`"));
        }
        v
    };
    if let Some(c) = get("vlnbound.contract", &mut problems)
        && c != CONTRACT
    {
        problems.push(format!("metadata: `vlnbound.contract` is `{c}`, this plugin implements `{CONTRACT}`"));
    }
    let vocabulary = get("vlnbound.vocabulary", &mut problems).unwrap_or_default();
    let canonical = vocabulary.to_lowercase().replace('_', "-");
    if !vocabulary.is_empty() && !KNOWN_VOCABULARIES.contains(&canonical.as_str()) {
        problems.push(format!(
            "metadata: the vocabulary `{vocabulary}` is unknown to the vocab-mapper (it knows {})",
            KNOWN_VOCABULARIES.join(", ")
        ));
    }
    let classes: Vec<String> = json_list(get("vlnbound.classes", &mut problems), "vlnbound.classes", &mut problems);
    let void: Vec<String> =
        json_list(get("vlnbound.void_classes", &mut problems), "vlnbound.void_classes", &mut problems);
    let features: Vec<String> = json_list(get("vlnbound.features", &mut problems), "vlnbound.features", &mut problems);
    let mean: Vec<f32> = json_list(get("vlnbound.feature_mean", &mut problems), "vlnbound.feature_mean", &mut problems);
    let std: Vec<f32> = json_list(get("vlnbound.feature_std", &mut problems), "vlnbound.feature_std", &mut problems);
    if classes.is_empty() {
        problems.push("metadata: `vlnbound.classes` lists no class".into());
    }
    for v in &void {
        if !classes.contains(v) {
            problems.push(format!("metadata: void class `{v}` is not among `vlnbound.classes`"));
        }
    }
    if !features.is_empty() && features.iter().map(String::as_str).ne(FEATURE_NAMES) {
        let first = features.iter().zip(FEATURE_NAMES).position(|(a, b)| a != b).unwrap_or(features.len());
        problems.push(format!(
            "metadata: `vlnbound.features` must be this plugin's {FEATURE_COUNT} features in order ({}); \
             it has {} names and differs first at position {first}",
            FEATURE_NAMES.join(", "),
            features.len()
        ));
    }
    for (key, values) in [("vlnbound.feature_mean", &mean), ("vlnbound.feature_std", &std)] {
        if values.len() != FEATURE_COUNT {
            problems.push(format!("metadata: `{key}` has {} values, expected {FEATURE_COUNT}", values.len()));
        } else if values.iter().any(|x| !x.is_finite()) {
            problems.push(format!("metadata: `{key}` has a non-finite value"));
        }
    }
    if std.iter().any(|s| *s <= 0.0) {
        problems.push("metadata: `vlnbound.feature_std` must be positive".into());
    }
    let training = metadata("vlnbound.training").and_then(|t| serde_json::from_str(&t).ok());
    if !problems.is_empty() {
        return Err(problems);
    }
    let is_void = classes.iter().map(|c| void.contains(c)).collect();
    Ok(ModelContract { vocabulary: canonical, classes, is_void, feature_mean: mean, feature_std: std, training })
}

fn names(ports: &[Port]) -> String {
    if ports.is_empty() {
        return "none".into();
    }
    ports.iter().map(|p| format!("`{}`", p.name)).collect::<Vec<_>>().join(", ")
}

fn check_port(p: &Port, dtype: &str, shape: &[i64], problems: &mut Vec<String>) {
    if p.dtype.as_deref() != Some(dtype) {
        problems.push(format!(
            "`{}`: element type is {}, expected {dtype}",
            p.name,
            p.dtype.as_deref().unwrap_or("not a tensor")
        ));
    }
    // A dynamic dimension in the contract accepts any size; a fixed one must match.
    let fits = p.shape.len() == shape.len() && p.shape.iter().zip(shape).all(|(a, b)| *b == -1 || a == b);
    if !fits {
        problems.push(format!("`{}`: shape is {:?}, expected {:?} (-1 = any)", p.name, p.shape, shape));
    }
}

fn json_list<T: serde::de::DeserializeOwned>(value: Option<String>, key: &str, problems: &mut Vec<String>) -> Vec<T> {
    let Some(v) = value else { return Vec::new() };
    serde_json::from_str(&v).unwrap_or_else(|e| {
        problems.push(format!("metadata: `{key}` is not a JSON list of the right type: {e}"));
        Vec::new()
    })
}

#[cfg(test)]
mod tests;
