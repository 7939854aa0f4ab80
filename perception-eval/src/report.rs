//! Options and the serializable report.
//!
//! NaN (a class without GT, or no class at all) serializes as JSON `null`.

use serde::{Deserialize, Serialize};

/// How to evaluate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvalOptions {
    /// Every labelled GT instance is one class "object" and labels are ignored (as the
    /// ScanNet200 configs evaluate instances). Id 0 keeps its meaning; groups become void.
    pub class_agnostic: bool,
    /// GT instances and predicted masks under this many points are ignored by instance AP
    /// (mmdet3d's `min_region_sizes`, 100).
    pub min_region_size: usize,
}

impl Default for EvalOptions {
    fn default() -> Self {
        EvalOptions { class_agnostic: false, min_region_size: 100 }
    }
}

/// Everything `evaluate` measures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PerceptionReport {
    /// Whether this is the class-agnostic evaluation.
    pub class_agnostic: bool,
    /// Instance AP; `None` when no prediction carries a mask.
    pub instance: Option<InstanceApReport>,
    /// Box AP and instance box IoU; `None` when a GT scene has no `points`.
    pub boxes: Option<BoxReport>,
    /// What went in.
    pub counts: Counts,
}

/// ScanNet instance AP (`evaluate_semantic_instance.py`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InstanceApReport {
    /// Per class, in class-table order (one "object" row when class-agnostic).
    pub classes: Vec<InstanceClassAp>,
    /// nanmean over classes and the thresholds 0.50 ... 0.90.
    pub ap: f64,
    /// nanmean over classes at 0.50.
    pub ap50: f64,
    /// nanmean over classes at 0.25 (the paper's retention proxy).
    pub ap25: f64,
}

/// One class's instance AP; NaN when the class has no GT.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InstanceClassAp {
    /// Class name.
    pub name: String,
    /// Mean over the thresholds 0.50 ... 0.90.
    pub ap: f64,
    /// At 0.50.
    pub ap50: f64,
    /// At 0.25.
    pub ap25: f64,
    /// At each of [`crate::overlap_thresholds`].
    pub per_threshold: Vec<f64>,
}

/// Box metrics over axis-aligned boxes (GT: the boxes of the instances' points).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoxReport {
    /// Per class that has GT or predictions, in the order mmdet3d's result lists them (first
    /// appearance, scene by scene, predictions before GT).
    pub classes: Vec<BoxClassAp>,
    /// mAP at IoU 0.25 (`indoor_eval`'s `mAP_0.25`; NaN when a predicted class has no GT).
    pub ap25: f64,
    /// mAP at IoU 0.50.
    pub ap50: f64,
    /// The paper's instance box IoU: mean over GT instances of the best same-class IoU.
    pub instance_iou: f64,
}

/// One class's box AP.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoxClassAp {
    /// Class name.
    pub name: String,
    /// AP at IoU 0.25.
    pub ap25: f64,
    /// AP at IoU 0.50.
    pub ap50: f64,
}

/// Counts of what was evaluated.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Counts {
    /// Scenes.
    pub scenes: usize,
    /// Points over all scenes.
    pub points: usize,
    /// Labelled GT instances (id >= 1000, class in the table), any size.
    pub gt_instances: usize,
    /// Of those, the ones instance AP evaluates (at least `min_region_size` points).
    pub gt_instances_evaluated: usize,
    /// Predictions.
    pub predictions: usize,
    /// Predictions with a mask of at least `min_region_size` points.
    pub predictions_evaluated: usize,
}
