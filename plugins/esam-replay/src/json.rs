//! The JSON format, `<dir>/<scan>.json` (see README.md), and the strict JSON decoding that the
//! NPZ sidecar shares: unknown keys are refused, errors name the file, the path of the item in
//! the document (`viewpoints.vp1[2].score`), and the line and column.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;
use serde::de::DeserializeOwned;

use crate::ReplayError;
use crate::record::{Recorded, ScanRecord, check_box, check_format, check_score};

/// The whole file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonFile {
    format: String,
    #[serde(default)]
    vocabulary: Option<String>,
    /// Free text (which detector, which checkpoint); not read.
    #[serde(default, rename = "source")]
    _source: Option<String>,
    viewpoints: BTreeMap<String, Vec<JsonDetection>>,
}

/// One detection as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonDetection {
    label: String,
    score: f64,
    bbox: [f64; 6],
    #[serde(default)]
    instance: Option<Instance>,
    /// The point mask, world metres: checked for shape (JSON has no non-finite numbers), not
    /// passed on (a [`Detection`](vlnbound_plugin_sdk::core::Detection) carries a box only).
    #[serde(default, rename = "points")]
    _points: Option<Vec<[f64; 3]>>,
}

/// An instance id: ESAM's integers, or another detector's (or an oracle's) object ids.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum Instance {
    Number(i64),
    Text(String),
}

impl Instance {
    fn into_id(self) -> String {
        match self {
            Instance::Number(n) => n.to_string(),
            Instance::Text(s) => s,
        }
    }
}

/// Decodes `bytes` (the content of `path`) as a `T`, refusing trailing content.
pub fn decode<T: DeserializeOwned>(path: &Path, bytes: &[u8]) -> Result<T, ReplayError> {
    let de = &mut serde_json::Deserializer::from_slice(bytes);
    let value = serde_path_to_error::deserialize(&mut *de).map_err(|e| {
        let item = match e.path().to_string() {
            p if p == "." => "document".to_string(),
            p => p,
        };
        ReplayError::Json { path: path.to_path_buf(), item, detail: e.into_inner().to_string() }
    })?;
    de.end().map_err(|e| ReplayError::Json {
        path: path.to_path_buf(),
        item: "document".into(),
        detail: e.to_string(),
    })?;
    Ok(value)
}

/// Parses and checks a JSON recording (`bytes`, the content of `path`).
pub fn parse_json(path: &Path, bytes: &[u8]) -> Result<ScanRecord, ReplayError> {
    let file: JsonFile = decode(path, bytes)?;
    check_format(path, "`format`", &file.format)?;
    let mut viewpoints = BTreeMap::new();
    for (viewpoint, detections) in file.viewpoints {
        let mut records = Vec::with_capacity(detections.len());
        for (i, d) in detections.into_iter().enumerate() {
            let item = format!("viewpoint `{viewpoint}` detection #{i}");
            let (min, max) = check_box(path, &item, d.bbox)?;
            let score = check_score(path, &item, d.score)?;
            records.push(Recorded { label: d.label, score, min, max, instance: d.instance.map(Instance::into_id) });
        }
        viewpoints.insert(viewpoint, records);
    }
    Ok(ScanRecord { path: path.to_path_buf(), vocabulary: file.vocabulary, viewpoints })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<ScanRecord, ReplayError> {
        parse_json(Path::new("/d/s.json"), text.as_bytes())
    }

    #[test]
    fn a_file_parses_in_order_with_instances_of_both_kinds() {
        let r = parse(
            r#"{"format": "vlnbound-detections/1", "vocabulary": "scannet200", "source": "ESAM-E",
                "viewpoints": {"vp1": [
                  {"label": "chair", "score": 0.83, "bbox": [0, 1, 0, 0.5, 1.5, 0.9], "instance": 17},
                  {"label": "door", "score": 0.4, "bbox": [2, 2, 0, 2.1, 3, 2], "instance": "obj3",
                   "points": [[2.05, 2.5, 1.0]]}],
                "vp2": []}}"#,
        )
        .unwrap();
        assert_eq!(r.vocabulary.as_deref(), Some("scannet200"));
        let vp1 = r.viewpoint("vp1").unwrap();
        assert_eq!(vp1.len(), 2);
        assert_eq!((vp1[0].label.as_str(), vp1[0].score, vp1[0].instance.as_deref()), ("chair", 0.83, Some("17")));
        assert_eq!((vp1[0].min, vp1[0].max), ([0.0, 1.0, 0.0], [0.5, 1.5, 0.9]));
        assert_eq!(vp1[1].instance.as_deref(), Some("obj3"));
        assert_eq!(r.viewpoint("vp2"), Some(&[][..]));
        assert_eq!(r.viewpoint("vp3"), None);
    }

    #[test]
    fn errors_name_the_file_and_the_item() {
        let e = parse(r#"{"format": "vlnbound-detections/1", "viewpoints": {"vp1": [{"label": "a", "score": "x", "bbox": [0,0,0,1,1,1]}]}}"#)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("/d/s.json: viewpoints.vp1[0].score: invalid type"), "{e}");
        let e = parse(r#"{"format": "vlnbound-detections/1", "viewpoints": {}, "extra": 1}"#).unwrap_err().to_string();
        assert!(e.contains("/d/s.json") && e.contains("unknown field `extra`") && e.contains("line 1"), "{e}");
        let e = parse(r#"{"format": "vlnbound-detections/1", "viewpoints": {}} trailing"#).unwrap_err().to_string();
        assert!(e.starts_with("/d/s.json: document: trailing characters"), "{e}");
        let e = parse(r#"{"format": "vlnbound-detections/2", "viewpoints": {}}"#).unwrap_err().to_string();
        assert!(e.contains("/d/s.json: `format`: format `vlnbound-detections/2`"), "{e}");
        // JSON has no non-finite numbers: an overflow, or the `NaN` Python's json.dump writes,
        // is an error at its place in the document.
        let bad_point = r#"{"format": "vlnbound-detections/1", "viewpoints": {"v": [
            {"label": "a", "score": 0.5, "bbox": [0,0,0,1,1,1], "points": [[0,0,0], [1e999, 0, 0]]}]}}"#;
        let e = parse(bad_point).unwrap_err().to_string();
        assert!(e.starts_with("/d/s.json: viewpoints.v[0].points[1][0]: number out of range at line 2"), "{e}");
        let nan = r#"{"format": "vlnbound-detections/1", "viewpoints": {"v": [
            {"label": "a", "score": 0.5, "bbox": [0,0,0,NaN,1,1]}]}}"#;
        let e = parse(nan).unwrap_err().to_string();
        assert!(e.starts_with("/d/s.json: viewpoints.v[0].bbox[3]: expected value at line 2"), "{e}");
        let short = r#"{"format": "vlnbound-detections/1", "viewpoints": {"v": [
            {"label": "a", "score": 0.5, "bbox": [0,0,0,1,1], "points": [[0, 0]]}]}}"#;
        let e = parse(short).unwrap_err().to_string();
        assert!(e.starts_with("/d/s.json: viewpoints.v[0].bbox: invalid length 5"), "{e}");
    }
}
