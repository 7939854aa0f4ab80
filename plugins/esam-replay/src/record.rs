//! Recorded detections in memory (what both file formats parse into) and the checks both
//! formats share: the format tag, boxes, scores, the vocabulary.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use vlnbound_plugin_sdk::core::{Aabb, Detection};
use vlnbound_plugin_sdk::nalgebra::Point3;

use crate::ReplayError;

/// The format tag of both file formats (the JSON file and the NPZ sidecar).
pub const FORMAT: &str = "vlnbound-detections/1";

/// One recorded detection, checked: a finite axis-aligned box with `min <= max` per axis and a
/// score in `[0, 1]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Recorded {
    /// The label, in the recording's vocabulary.
    pub label: String,
    /// Confidence in `[0, 1]`.
    pub score: f32,
    /// Minimum corner `(x1, y1, z1)`, world metres.
    pub min: [f64; 3],
    /// Maximum corner `(x2, y2, z2)`, world metres.
    pub max: [f64; 3],
    /// The recorded instance id, if any (passed on as `Detection::object_id` when it names one
    /// of the viewpoint's objects).
    pub instance: Option<String>,
}

impl Recorded {
    /// The detection this record replays: an axis-aligned box, no achieved IoU.
    pub fn detection(&self) -> Detection {
        let aabb = Aabb::new(Point3::from(self.min), Point3::from(self.max));
        Detection {
            object_id: self.instance.clone(),
            label: self.label.clone(),
            score: self.score,
            bbox: aabb.to_oriented(),
            achieved_iou: None,
        }
    }
}

/// Everything recorded for one scan: per viewpoint, the detections in file order.
#[derive(Debug, Clone, PartialEq)]
pub struct ScanRecord {
    /// The file it was read from (the NPZ for the NPZ format).
    pub path: PathBuf,
    /// The vocabulary the file declares, if it does.
    pub vocabulary: Option<String>,
    /// Viewpoint id -> detections, in file order.
    pub viewpoints: BTreeMap<String, Vec<Recorded>>,
}

impl ScanRecord {
    /// The detections recorded at `viewpoint`; `None` when the file has no entry for it (an
    /// entry with an empty list is `Some(&[])`).
    pub fn viewpoint(&self, viewpoint: &str) -> Option<&[Recorded]> {
        self.viewpoints.get(viewpoint).map(Vec::as_slice)
    }

    /// The number of detections over all viewpoints.
    pub fn len(&self) -> usize {
        self.viewpoints.values().map(Vec::len).sum()
    }

    /// Whether no detection is recorded at all.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Checks that the declared vocabulary, if any, is `expected` (compared as the vocab-mapper
    /// compares names: case-insensitively, `_` for `-`).
    pub fn check_vocabulary(&self, expected: &str) -> Result<(), ReplayError> {
        match &self.vocabulary {
            Some(found) if !same_vocabulary(found, expected) => Err(ReplayError::Vocabulary {
                path: self.path.clone(),
                found: found.clone(),
                expected: expected.to_string(),
            }),
            _ => Ok(()),
        }
    }
}

/// Whether two vocabulary names are the same, case-insensitively and with `_` for `-`.
pub fn same_vocabulary(a: &str, b: &str) -> bool {
    let norm = |s: &str| s.trim().to_ascii_lowercase().replace('_', "-");
    norm(a) == norm(b)
}

/// Checks a format tag.
pub fn check_format(path: &Path, item: &str, format: &str) -> Result<(), ReplayError> {
    if format == FORMAT {
        Ok(())
    } else {
        Err(ReplayError::invalid(path, item, format!("format `{format}` is not `{FORMAT}`")))
    }
}

/// Checks a box `[x1, y1, z1, x2, y2, z2]`: finite, and `x1 <= x2`, `y1 <= y2`, `z1 <= z2`.
pub fn check_box(path: &Path, item: &str, b: [f64; 6]) -> Result<([f64; 3], [f64; 3]), ReplayError> {
    if let Some(k) = b.iter().position(|v| !v.is_finite()) {
        return Err(ReplayError::invalid(path, item, format!("bbox value #{k} is {}, not finite", b[k])));
    }
    for (axis, name) in ["x", "y", "z"].iter().enumerate() {
        let (lo, hi) = (b[axis], b[axis + 3]);
        if hi < lo {
            return Err(ReplayError::invalid(path, item, format!("bbox {name}2 {hi} < {name}1 {lo}")));
        }
    }
    Ok(([b[0], b[1], b[2]], [b[3], b[4], b[5]]))
}

/// Checks a score: finite and in `[0, 1]`.
pub fn check_score(path: &Path, item: &str, score: f64) -> Result<f32, ReplayError> {
    if score.is_finite() && (0.0..=1.0).contains(&score) {
        Ok(score as f32)
    } else {
        Err(ReplayError::invalid(path, item, format!("score {score} is not in [0, 1]")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boxes_and_scores_are_checked() {
        let p = Path::new("f.json");
        assert_eq!(check_box(p, "d", [0.0, 1.0, 2.0, 0.5, 1.0, 3.0]).unwrap(), ([0.0, 1.0, 2.0], [0.5, 1.0, 3.0]));
        let e = check_box(p, "d", [0.0, 0.0, 0.0, 1.0, -1.0, 1.0]).unwrap_err().to_string();
        assert!(e.contains("f.json: d: bbox y2 -1 < y1 0"), "{e}");
        let e = check_box(p, "d", [0.0, 0.0, f64::NAN, 1.0, 1.0, 1.0]).unwrap_err().to_string();
        assert!(e.contains("bbox value #2 is NaN"), "{e}");
        assert_eq!(check_score(p, "d", 1.0).unwrap(), 1.0);
        for bad in [f64::NAN, -0.1, 1.01, f64::INFINITY] {
            assert!(check_score(p, "d", bad).unwrap_err().to_string().contains("not in [0, 1]"));
        }
    }

    #[test]
    fn a_record_becomes_an_axis_aligned_detection() {
        let r = Recorded {
            label: "chair".into(),
            score: 0.5,
            min: [1.0, 2.0, 0.0],
            max: [2.0, 2.5, 1.0],
            instance: Some("7".into()),
        };
        let d = r.detection();
        assert_eq!(d.bbox.center, Point3::new(1.5, 2.25, 0.5));
        assert_eq!(d.bbox.size, vlnbound_plugin_sdk::nalgebra::Vector3::new(1.0, 0.5, 1.0));
        assert_eq!(d.bbox.aabb().min, Point3::new(1.0, 2.0, 0.0));
        assert_eq!(
            (d.object_id.as_deref(), d.label.as_str(), d.score, d.achieved_iou),
            (Some("7"), "chair", 0.5, None)
        );
    }

    #[test]
    fn vocabulary_names_compare_like_the_mapper() {
        assert!(same_vocabulary("ScanNet_200", "scannet-200"));
        assert!(!same_vocabulary("scannet20", "scannet200"));
        let record =
            ScanRecord { path: "s.json".into(), vocabulary: Some("nyu40".into()), viewpoints: BTreeMap::new() };
        let e = record.check_vocabulary("scannet200").unwrap_err().to_string();
        assert!(e.contains("s.json") && e.contains("`nyu40`") && e.contains("`scannet200`"), "{e}");
        assert!(record.check_vocabulary("NYU40").is_ok() && record.is_empty());
    }
}
