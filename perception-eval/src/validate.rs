//! Semantic checks of the input files; each error names the file and the item.

use std::collections::{BTreeMap, BTreeSet};

use crate::error::PerceptionEvalError;
use crate::format::{GroundTruth, GtScene, PredScene, Predictions};

/// Largest class id whose GT ids `1000 * class + 999` still fit in u32.
const MAX_CLASS_ID: u32 = (u32::MAX - 999) / 1000;

/// Checks one file's own rules: unique class ids and names, unique scenes, lengths, finite points.
pub(crate) fn ground_truth(gt: &GroundTruth) -> Result<(), PerceptionEvalError> {
    let file = gt.source.as_str();
    let mut ids = BTreeSet::new();
    let mut names = BTreeSet::new();
    for (i, class) in gt.classes.iter().enumerate() {
        let item = format!("class {i} (\"{}\")", class.name);
        if class.id > MAX_CLASS_ID {
            return Err(PerceptionEvalError::invalid(
                file,
                item,
                format!("field \"id\": {} exceeds {MAX_CLASS_ID}", class.id),
            ));
        }
        if class.name.is_empty() {
            return Err(PerceptionEvalError::invalid(file, item, "field \"name\" is empty"));
        }
        if !ids.insert(class.id) {
            return Err(PerceptionEvalError::invalid(file, item, format!("duplicate class id {}", class.id)));
        }
        if !names.insert(class.name.as_str()) {
            return Err(PerceptionEvalError::invalid(file, item, "duplicate class name"));
        }
    }
    let mut scenes = BTreeSet::new();
    for scene in &gt.scenes {
        if !scenes.insert(scene.scene_id.as_str()) {
            return Err(PerceptionEvalError::invalid(file, scene_item(&scene.scene_id), "duplicate scene"));
        }
        gt_scene(file, scene)?;
    }
    Ok(())
}

fn scene_item(scene_id: &str) -> String {
    format!("scene \"{scene_id}\"")
}

fn gt_scene(file: &str, scene: &GtScene) -> Result<(), PerceptionEvalError> {
    let item = scene_item(&scene.scene_id);
    if scene.instance_ids.len() != scene.num_points {
        let reason =
            format!("field \"instance_ids\" has {} entries for {} points", scene.instance_ids.len(), scene.num_points);
        return Err(PerceptionEvalError::invalid(file, item, reason));
    }
    if let Some(points) = &scene.points {
        if points.len() != scene.num_points {
            let reason = format!("field \"points\" has {} entries for {} points", points.len(), scene.num_points);
            return Err(PerceptionEvalError::invalid(file, item, reason));
        }
        if let Some(i) = points.iter().position(|p| p.iter().any(|v| !v.is_finite())) {
            return Err(PerceptionEvalError::invalid(
                file,
                format!("{item}, point {i}"),
                "field \"points\": non-finite coordinate",
            ));
        }
    }
    Ok(())
}

/// Checks the predictions file's own rules: unique scenes, scores, boxes, sorted masks.
pub(crate) fn predictions(preds: &Predictions) -> Result<(), PerceptionEvalError> {
    let file = preds.source.as_str();
    let mut scenes = BTreeSet::new();
    for scene in &preds.scenes {
        if !scenes.insert(scene.scene_id.as_str()) {
            return Err(PerceptionEvalError::invalid(file, scene_item(&scene.scene_id), "duplicate scene"));
        }
        pred_scene(file, scene)?;
    }
    Ok(())
}

fn pred_item(scene_id: &str, index: usize, field: &str) -> String {
    format!("scene \"{scene_id}\", prediction {index}, field \"{field}\"")
}

fn pred_scene(file: &str, scene: &PredScene) -> Result<(), PerceptionEvalError> {
    for (i, pred) in scene.instances.iter().enumerate() {
        if !(0.0..=1.0).contains(&pred.score) {
            let reason = format!("score {} is outside [0, 1]", pred.score);
            return Err(PerceptionEvalError::invalid(file, pred_item(&scene.scene_id, i, "score"), reason));
        }
        let b = &pred.bbox;
        if b.iter().any(|v| !v.is_finite()) {
            return Err(PerceptionEvalError::invalid(
                file,
                pred_item(&scene.scene_id, i, "bbox"),
                "non-finite coordinate",
            ));
        }
        if (0..3).any(|k| b[k] > b[k + 3]) {
            let reason = "min corner exceeds max corner (expected [x1, y1, z1, x2, y2, z2])";
            return Err(PerceptionEvalError::invalid(file, pred_item(&scene.scene_id, i, "bbox"), reason));
        }
        let unsorted =
            pred.mask.as_ref().and_then(|m| m.windows(2).position(|w| w[0] >= w[1]).map(|k| (m[k], m[k + 1])));
        if let Some((first, second)) = unsorted {
            let reason = format!("indices must be strictly increasing ({first} then {second})");
            return Err(PerceptionEvalError::invalid(file, pred_item(&scene.scene_id, i, "mask"), reason));
        }
    }
    Ok(())
}

/// Checks the rules that need both files; returns, per GT scene in order, its predictions.
pub(crate) fn pair<'a>(gt: &GroundTruth, preds: &'a Predictions) -> Result<Vec<&'a PredScene>, PerceptionEvalError> {
    let file = preds.source.as_str();
    let names: BTreeSet<&str> = gt.classes.iter().map(|c| c.name.as_str()).collect();
    let gt_scenes: BTreeMap<&str, &GtScene> = gt.scenes.iter().map(|s| (s.scene_id.as_str(), s)).collect();
    let mut by_id = BTreeMap::new();
    for scene in &preds.scenes {
        let Some(gt_scene) = gt_scenes.get(scene.scene_id.as_str()) else {
            let reason = format!("no such scene in the ground truth ({})", gt.source);
            return Err(PerceptionEvalError::invalid(file, scene_item(&scene.scene_id), reason));
        };
        for (i, pred) in scene.instances.iter().enumerate() {
            if !names.contains(pred.label.as_str()) {
                let reason = format!("unknown label \"{}\" (not in the class table of {})", pred.label, gt.source);
                return Err(PerceptionEvalError::invalid(file, pred_item(&scene.scene_id, i, "label"), reason));
            }
            let last = pred.mask.as_ref().and_then(|m| m.last()).copied();
            if let Some(last) = last.filter(|&l| l as usize >= gt_scene.num_points) {
                let reason = format!("index {last} out of range for {} points", gt_scene.num_points);
                return Err(PerceptionEvalError::invalid(file, pred_item(&scene.scene_id, i, "mask"), reason));
            }
        }
        by_id.insert(scene.scene_id.as_str(), scene);
    }
    gt.scenes
        .iter()
        .map(|s| {
            by_id.get(s.scene_id.as_str()).copied().ok_or_else(|| {
                let reason = "missing (every GT scene needs an entry, even an empty one)";
                PerceptionEvalError::invalid(file, scene_item(&s.scene_id), reason)
            })
        })
        .collect()
}
