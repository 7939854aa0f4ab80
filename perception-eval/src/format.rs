//! The two input files as serde types, and reading them.
//!
//! Shapes are strict (`deny_unknown_fields`); the semantic rules (lengths, ranges, unique ids)
//! are checked by `validate` as soon as a file is parsed, and the rules that need both files
//! (scene ids, labels, mask ranges) when they are evaluated together.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::PerceptionEvalError;
use crate::validate;

/// One evaluated class: its id (the `class` in GT ids `1000 * class + instance`) and name.
///
/// The table plays the part of mmdet3d's `valid_class_ids` and `class_labels`: points whose
/// `id / 1000` is not in it are void.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClassEntry {
    /// Class id as encoded in the GT instance ids.
    pub id: u32,
    /// Class name, the label predictions use.
    pub name: String,
}

/// The ground-truth file: the class table and the scenes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroundTruth {
    /// The evaluated classes, in report order.
    pub classes: Vec<ClassEntry>,
    /// The scenes, in evaluation order.
    pub scenes: Vec<GtScene>,
    /// Where this was read from, for error messages (not part of the file).
    #[serde(skip)]
    pub source: String,
}

/// One ground-truth scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GtScene {
    /// Scene id, unique in the file.
    pub scene_id: String,
    /// Number of points.
    pub num_points: usize,
    /// Per point, `1000 * class + instance`; 0 (or any id whose class is not in the table)
    /// is unlabelled.
    pub instance_ids: Vec<u32>,
    /// Per point, xyz (metres). Needed for the box metrics (GT boxes are the axis-aligned
    /// boxes of the instances' points); without it those are not computed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<Vec<[f64; 3]>>,
}

/// The predictions file: one entry per GT scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Predictions {
    /// Per scene, the predicted instances.
    pub scenes: Vec<PredScene>,
    /// Where this was read from, for error messages (not part of the file).
    #[serde(skip)]
    pub source: String,
}

/// The predictions for one scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PredScene {
    /// The GT scene these belong to.
    pub scene_id: String,
    /// Predicted instances; their order matters (instance AP matches greedily in this order).
    pub instances: Vec<PredInstance>,
}

/// One predicted instance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PredInstance {
    /// Class name from the GT class table.
    pub label: String,
    /// Confidence in [0, 1].
    pub score: f64,
    /// Axis-aligned box `[x1, y1, z1, x2, y2, z2]`, min corner first.
    pub bbox: [f64; 6],
    /// The instance's points as strictly increasing indices into the scene's points; only
    /// predictions with a mask take part in instance AP.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mask: Option<Vec<u32>>,
}

fn read(path: &Path) -> Result<String, PerceptionEvalError> {
    std::fs::read_to_string(path).map_err(|error| PerceptionEvalError::Io { path: path.to_owned(), error })
}

fn parse<T: for<'de> Deserialize<'de>>(text: &str, file: &str) -> Result<T, PerceptionEvalError> {
    serde_json::from_str(text).map_err(|error| PerceptionEvalError::Json { file: file.to_owned(), error })
}

impl GroundTruth {
    /// Reads and checks a ground-truth file.
    pub fn from_path(path: &Path) -> Result<Self, PerceptionEvalError> {
        Self::from_json_str(&read(path)?, &path.display().to_string())
    }

    /// Parses and checks ground-truth JSON; `file` names it in errors.
    pub fn from_json_str(text: &str, file: &str) -> Result<Self, PerceptionEvalError> {
        let mut gt: GroundTruth = parse(text, file)?;
        gt.source = file.to_owned();
        validate::ground_truth(&gt)?;
        Ok(gt)
    }
}

impl Predictions {
    /// Reads and checks a predictions file (the checks that need no GT).
    pub fn from_path(path: &Path) -> Result<Self, PerceptionEvalError> {
        Self::from_json_str(&read(path)?, &path.display().to_string())
    }

    /// Parses and checks predictions JSON; `file` names it in errors.
    pub fn from_json_str(text: &str, file: &str) -> Result<Self, PerceptionEvalError> {
        let mut preds: Predictions = parse(text, file)?;
        preds.source = file.to_owned();
        validate::predictions(&preds)?;
        Ok(preds)
    }
}
