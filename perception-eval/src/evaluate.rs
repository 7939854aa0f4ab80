//! `evaluate`: both files in, a report out.

use crate::box_ap::indoor_eval;
use crate::error::PerceptionEvalError;
use crate::format::{GroundTruth, GtScene, PredScene, Predictions};
use crate::geometry::{AxisBox, GtBox, PredBox, mean_instance_iou};
use crate::instance_ap::{class_averages, evaluate_matches, overall_averages};
use crate::instance_match::{GtRole, MaskPred, assign_scene};
use crate::report::{BoxClassAp, BoxReport, Counts, EvalOptions, InstanceApReport, InstanceClassAp, PerceptionReport};
use crate::validate;

/// How GT ids and labels map onto evaluated class slots in one mode.
struct ClassMap<'a> {
    gt: &'a GroundTruth,
    agnostic: bool,
    zero_is_class: bool,
}

impl ClassMap<'_> {
    fn names(&self) -> Vec<String> {
        if self.agnostic { vec!["object".to_owned()] } else { self.gt.classes.iter().map(|c| c.name.clone()).collect() }
    }

    fn slot_of_class_id(&self, class_id: u32) -> Option<usize> {
        self.gt.classes.iter().position(|c| c.id == class_id)
    }

    /// The role of a GT id, mirroring `util_3d.get_instances` and the void mask.
    fn role(&self, id: u32) -> GtRole {
        if id == 0 {
            return if self.zero_is_class { GtRole::Background } else { GtRole::Void };
        }
        match self.slot_of_class_id(id / 1000) {
            None => GtRole::Void,
            Some(_) if self.agnostic && id < 1000 => GtRole::Void,
            Some(_) if self.agnostic => GtRole::Instance { class: 0 },
            Some(slot) => GtRole::Instance { class: slot },
        }
    }

    /// A labelled instance: what counts as GT for the box metrics and the counts.
    fn labelled(&self, id: u32) -> Option<usize> {
        match self.role(id) {
            GtRole::Instance { class } if id >= 1000 => Some(class),
            _ => None,
        }
    }

    fn slot_of_label(&self, label: &str) -> usize {
        // Labels were checked against the table by validate::pair.
        if self.agnostic { 0 } else { self.gt.classes.iter().position(|c| c.name == label).unwrap_or(0) }
    }
}

/// Evaluates predictions against ground truth: instance AP (both files checked to agree,
/// predictions without a mask left out), box AP and instance box IoU (when the GT has points).
pub fn evaluate(
    gt: &GroundTruth,
    preds: &Predictions,
    options: &EvalOptions,
) -> Result<PerceptionReport, PerceptionEvalError> {
    validate::ground_truth(gt)?;
    validate::predictions(preds)?;
    let paired = validate::pair(gt, preds)?;
    let map = ClassMap { gt, agnostic: options.class_agnostic, zero_is_class: gt.classes.iter().any(|c| c.id == 0) };
    let names = map.names();
    let min = options.min_region_size;

    let any_mask = paired.iter().any(|s| s.instances.iter().any(|p| p.mask.is_some()));
    let matches: Vec<_> = gt.scenes.iter().zip(&paired).map(|(g, p)| assign(&map, g, p, min)).collect();
    let instance = any_mask.then(|| {
        let ap = evaluate_matches(&matches, names.len(), min);
        let classes = names
            .iter()
            .zip(&ap)
            .map(|(name, row)| {
                let (ap, ap50, ap25) = class_averages(row);
                InstanceClassAp { name: name.clone(), ap, ap50, ap25, per_threshold: row.to_vec() }
            })
            .collect();
        let (ap, ap50, ap25) = overall_averages(&ap);
        InstanceApReport { classes, ap, ap50, ap25 }
    });

    let boxes = gt.scenes.iter().all(|s| s.points.is_some()).then(|| {
        let scenes: Vec<_> = gt.scenes.iter().zip(&paired).map(|(g, p)| scene_boxes(&map, g, p)).collect();
        let (classes, [ap25, ap50]) = indoor_eval(&scenes);
        let classes = classes
            .into_iter()
            .map(|c| BoxClassAp { name: names.get(c.class).cloned().unwrap_or_default(), ap25: c.ap[0], ap50: c.ap[1] })
            .collect();
        BoxReport { classes, ap25, ap50, instance_iou: mean_instance_iou(&scenes) }
    });

    let gt_sizes: Vec<(u32, usize)> = gt.scenes.iter().flat_map(|s| instance_sizes(&s.instance_ids)).collect();
    let labelled: Vec<usize> = gt_sizes.iter().filter(|(id, _)| map.labelled(*id).is_some()).map(|&(_, n)| n).collect();
    let counts = Counts {
        scenes: gt.scenes.len(),
        points: gt.scenes.iter().map(|s| s.num_points).sum(),
        gt_instances: labelled.len(),
        gt_instances_evaluated: labelled.iter().filter(|&&n| n >= min).count(),
        predictions: paired.iter().map(|s| s.instances.len()).sum(),
        predictions_evaluated: matches.iter().map(|m| m.preds.len()).sum(),
    };
    Ok(PerceptionReport { class_agnostic: options.class_agnostic, instance, boxes, counts })
}

fn assign(map: &ClassMap<'_>, gt: &GtScene, preds: &PredScene, min: usize) -> crate::instance_match::SceneMatches {
    let masks: Vec<MaskPred<'_>> = preds
        .instances
        .iter()
        .filter_map(|p| {
            p.mask.as_deref().map(|mask| MaskPred { class: map.slot_of_label(&p.label), score: p.score, mask })
        })
        .collect();
    assign_scene(&gt.instance_ids, &masks, |id| map.role(id), min)
}

/// Distinct GT ids of a scene (ascending) with their point counts.
fn instance_sizes(ids: &[u32]) -> Vec<(u32, usize)> {
    let mut counts = std::collections::BTreeMap::new();
    for &id in ids {
        *counts.entry(id).or_insert(0usize) += 1;
    }
    counts.into_iter().collect()
}

/// GT boxes (labelled instances in ascending id order, any size) and predicted boxes.
fn scene_boxes(map: &ClassMap<'_>, gt: &GtScene, preds: &PredScene) -> (Vec<GtBox>, Vec<PredBox>) {
    let points = gt.points.as_deref().unwrap_or(&[]);
    let mut by_id: std::collections::BTreeMap<u32, Vec<[f64; 3]>> = std::collections::BTreeMap::new();
    for (&id, p) in gt.instance_ids.iter().zip(points) {
        if map.labelled(id).is_some() {
            by_id.entry(id).or_default().push(*p);
        }
    }
    let gts = by_id
        .into_iter()
        .filter_map(|(id, pts)| Some(GtBox { class: map.labelled(id)?, bbox: AxisBox::around(pts)? }))
        .collect();
    let preds = preds
        .instances
        .iter()
        .map(|p| PredBox { class: map.slot_of_label(&p.label), score: p.score, bbox: AxisBox::from_corners(p.bbox) })
        .collect();
    (gts, preds)
}
