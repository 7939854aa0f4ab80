//! Indoor box AP as mmdet3d's `indoor_eval` computes it ('area' mode).
//!
//! One deliberate difference: mmdet3d orders detections by `np.argsort(-score)`, whose order
//! among equal scores is unspecified (it can turn an AP of 1.0 into 0.5). Here equal scores
//! keep their input order: scene order, then prediction order within a scene.

use crate::geometry::{GtBox, PredBox, box_iou};
use crate::numpy::{mean_f32, mean_f64, pairwise_sum};

/// The box AP thresholds, as the ScanNet detection configs pass them.
pub(crate) const BOX_THRESHOLDS: [f64; 2] = [0.25, 0.5];

/// One class's box AP at each threshold, in the order mmdet3d's result dict lists classes.
#[derive(Debug, Clone)]
pub(crate) struct ClassBoxAp {
    pub(crate) class: usize,
    /// Widened from float32 when the class has predictions (mmdet3d stores AP in float32).
    pub(crate) ap: [f64; 2],
    has_pred: bool,
}

/// Per class AP (in mmdet3d's class order) and the mAP per threshold.
pub(crate) fn indoor_eval(scenes: &[(Vec<GtBox>, Vec<PredBox>)]) -> (Vec<ClassBoxAp>, [f64; 2]) {
    // mmdet3d's dicts are filled scene by scene, predictions before GT, so a class's place
    // in the mean (which matters in float32) is its first appearance in that walk.
    let mut order: Vec<usize> = Vec::new();
    for (gts, preds) in scenes {
        for class in preds.iter().map(|p| p.class).chain(gts.iter().map(|g| g.class)) {
            if !order.contains(&class) {
                order.push(class);
            }
        }
    }
    let classes: Vec<ClassBoxAp> = order
        .iter()
        .map(|&class| {
            let has_pred = scenes.iter().any(|(_, preds)| preds.iter().any(|p| p.class == class));
            // A class in GT only scores np.zeros(1): 0, in float64.
            let ap = if has_pred { eval_det_cls(scenes, class) } else { [0.0; 2] };
            ClassBoxAp { class, ap, has_pred }
        })
        .collect();
    let mut map = [f64::NAN; 2];
    for (t, m) in map.iter_mut().enumerate() {
        // np.mean over a list of 1-element arrays: all float32 -> float32 arithmetic; one
        // float64 zeros(1) among them promotes the whole mean to float64.
        *m = if !classes.is_empty() && classes.iter().all(|c| c.has_pred) {
            let values: Vec<f32> = classes.iter().map(|c| c.ap[t] as f32).collect();
            f64::from(mean_f32(&values))
        } else {
            mean_f64(&classes.iter().map(|c| c.ap[t]).collect::<Vec<_>>())
        };
    }
    (classes, map)
}

/// `eval_det_cls` for one class, every threshold; results rounded through float32.
fn eval_det_cls(scenes: &[(Vec<GtBox>, Vec<PredBox>)], class: usize) -> [f64; 2] {
    let gts: Vec<Vec<&GtBox>> = scenes.iter().map(|(g, _)| g.iter().filter(|b| b.class == class).collect()).collect();
    let npos: usize = gts.iter().map(Vec::len).sum();
    let mut dets: Vec<(usize, &PredBox)> = Vec::new();
    for (s, (_, preds)) in scenes.iter().enumerate() {
        dets.extend(preds.iter().filter(|p| p.class == class).map(|p| (s, p)));
    }
    // Stable: equal scores keep input order (see the module docs).
    dets.sort_by(|a, b| b.1.score.total_cmp(&a.1.score));
    let mut taken: Vec<Vec<[bool; 2]>> = gts.iter().map(|g| vec![[false; 2]; g.len()]).collect();
    let mut tp = vec![[0.0f64; 2]; dets.len()];
    let mut fp = vec![[0.0f64; 2]; dets.len()];
    for (d, &(s, det)) in dets.iter().enumerate() {
        // The first GT with the highest IoU; no fallback to the second best if it is taken.
        let mut best: Option<(usize, f64)> = None;
        for (j, gt) in gts[s].iter().enumerate() {
            let iou = box_iou(&det.bbox, &gt.bbox);
            if best.is_none_or(|(_, b)| iou > b) {
                best = Some((j, iou));
            }
        }
        for (t, &th) in BOX_THRESHOLDS.iter().enumerate() {
            match best {
                Some((j, iou)) if iou > th && !taken[s][j][t] => {
                    tp[d][t] = 1.0;
                    taken[s][j][t] = true;
                }
                _ => fp[d][t] = 1.0,
            }
        }
    }
    let mut ap = [0.0; 2];
    for (t, out) in ap.iter_mut().enumerate() {
        let (mut tp_sum, mut fp_sum) = (0.0, 0.0);
        let mut recall = Vec::with_capacity(dets.len());
        let mut precision = Vec::with_capacity(dets.len());
        for d in 0..dets.len() {
            tp_sum += tp[d][t];
            fp_sum += fp[d][t];
            // npos = 0 gives 0/0 = NaN recall, hence NaN AP, as in numpy.
            recall.push(tp_sum / npos as f64);
            precision.push(tp_sum / f64::max(tp_sum + fp_sum, f64::EPSILON));
        }
        *out = f64::from(area_ap(&recall, &precision) as f32);
    }
    ap
}

/// `average_precision(mode='area')`: the precision envelope, summed where recall changes.
fn area_ap(recall: &[f64], precision: &[f64]) -> f64 {
    let mrec: Vec<f64> = std::iter::once(0.0).chain(recall.iter().copied()).chain(std::iter::once(1.0)).collect();
    let mut mpre: Vec<f64> =
        std::iter::once(0.0).chain(precision.iter().copied()).chain(std::iter::once(0.0)).collect();
    for i in (1..mpre.len()).rev() {
        // np.maximum propagates NaN.
        mpre[i - 1] = if mpre[i - 1].is_nan() || mpre[i].is_nan() { f64::NAN } else { mpre[i - 1].max(mpre[i]) };
    }
    let terms: Vec<f64> = (0..mrec.len() - 1)
        .filter(|&i| mrec[i + 1] != mrec[i]) // NaN != NaN holds, as in numpy
        .map(|i| (mrec[i + 1] - mrec[i]) * mpre[i + 1])
        .collect();
    pairwise_sum(&terms)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::AxisBox;

    fn cube(x: f64) -> AxisBox {
        AxisBox::from_corners([x, 0.0, 0.0, x + 1.0, 1.0, 1.0])
    }

    fn pred(class: usize, score: f64, x: f64) -> PredBox {
        PredBox { class, score, bbox: cube(x) }
    }

    #[test]
    fn area_mode_uses_the_envelope() {
        // TP, FP, TP over 2 GT: recall 0.5, 0.5, 1; precision 1, 0.5, 2/3 -> 0.5 + 0.5 * 2/3.
        let ap = area_ap(&[0.5, 0.5, 1.0], &[1.0, 0.5, 2.0 / 3.0]);
        assert!((ap - (0.5 + 1.0 / 3.0)).abs() < 1e-15);
    }

    #[test]
    fn taken_best_gt_gives_false_positive_without_fallback() {
        // Both detections overlap GT 0 best; the second also overlaps GT 1, but may not use it.
        let gts = vec![GtBox { class: 0, bbox: cube(0.0) }, GtBox { class: 0, bbox: cube(0.6) }];
        let preds = vec![pred(0, 0.9, 0.0), pred(0, 0.8, 0.1)];
        let (classes, map) = indoor_eval(&[(gts, preds)]);
        assert_eq!(classes.len(), 1);
        // TP then FP at both thresholds: recall 0.5 then 0.5, precision 1 then 0.5 -> 0.5.
        assert_eq!(classes[0].ap, [0.5, 0.5]);
        assert_eq!(map, [0.5, 0.5]);
    }

    #[test]
    fn predicted_class_without_gt_makes_map_nan_and_gt_only_class_scores_zero() {
        let gts = vec![GtBox { class: 0, bbox: cube(0.0) }];
        let (classes, map) = indoor_eval(&[(gts.clone(), vec![pred(1, 0.5, 0.0)])]);
        assert_eq!(classes.iter().map(|c| c.class).collect::<Vec<_>>(), [1, 0]);
        assert!(classes[0].ap[0].is_nan());
        assert_eq!(classes[1].ap, [0.0, 0.0]);
        assert!(map[0].is_nan());
    }

    #[test]
    fn ties_keep_input_order() {
        // Same score: the miss listed first is ranked first, so AP is 0.5, not 1.0.
        let gts = vec![GtBox { class: 0, bbox: cube(0.0) }];
        let (classes, _) = indoor_eval(&[(gts.clone(), vec![pred(0, 0.5, 5.0), pred(0, 0.5, 0.0)])]);
        assert_eq!(classes[0].ap, [0.5, 0.5]);
        let (classes, _) = indoor_eval(&[(gts, vec![pred(0, 0.5, 0.0), pred(0, 0.5, 5.0)])]);
        assert_eq!(classes[0].ap, [1.0, 1.0]);
    }
}
