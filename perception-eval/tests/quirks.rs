//! Hand-computed cases, one per quirk of mmdet3d's ScanNet instance AP.

use vlnbound_perception_eval::{
    ClassEntry, EvalOptions, GroundTruth, GtScene, PerceptionReport, PredInstance, PredScene, Predictions, evaluate,
    overlap_thresholds,
};

/// A scene built from (id, point count) runs; returns the GT and each run's point indices.
fn scene(runs: &[(u32, usize)]) -> (GtScene, Vec<Vec<u32>>) {
    let mut ids = Vec::new();
    let mut spans = Vec::new();
    for &(id, n) in runs {
        let start = ids.len() as u32;
        ids.extend(std::iter::repeat_n(id, n));
        spans.push((start..start + n as u32).collect());
    }
    let gt = GtScene { scene_id: "s".into(), num_points: ids.len(), instance_ids: ids, points: None };
    (gt, spans)
}

fn pred(label: &str, score: f64, mask: Vec<u32>) -> PredInstance {
    PredInstance { label: label.into(), score, bbox: [0.0; 6], mask: Some(mask) }
}

fn run(gt_scene: GtScene, preds: Vec<PredInstance>, agnostic: bool) -> PerceptionReport {
    let classes = vec![ClassEntry { id: 3, name: "chair".into() }, ClassEntry { id: 4, name: "table".into() }];
    let gt = GroundTruth { classes, scenes: vec![gt_scene], source: "gt.json".into() };
    let preds =
        Predictions { scenes: vec![PredScene { scene_id: "s".into(), instances: preds }], source: "p.json".into() };
    let options = EvalOptions { class_agnostic: agnostic, ..EvalOptions::default() };
    evaluate(&gt, &preds, &options).unwrap()
}

fn cat(spans: &[&[u32]]) -> Vec<u32> {
    let mut v: Vec<u32> = spans.iter().flat_map(|s| s.iter().copied()).collect();
    v.sort_unstable();
    v
}

#[test]
fn thresholds_are_numpy_float64_values() {
    let t = overlap_thresholds();
    assert_eq!(t[0], 0.5);
    assert_eq!(t[1], 0.55);
    assert_eq!(t[2], 0.6000000000000001);
    assert_eq!(t[8], 0.9000000000000004);
    assert_eq!(t[9], 0.25);
}

#[test]
fn strict_greater_than_and_rounded_thresholds() {
    // IoU 300/500 = 0.6 passes 0.55 but not 0.6000000000000001; the 200 extra points are
    // another class's GT (not void), so the miss is a false positive.
    let (gt, s) = scene(&[(3001, 300), (4001, 200)]);
    let r = run(gt, vec![pred("chair", 0.9, cat(&[&s[0], &s[1]]))], false);
    let chair = &r.instance.unwrap().classes[0];
    assert_eq!(chair.per_threshold[1], 1.0);
    assert_eq!(chair.per_threshold[2], 0.0);
    // Exactly 0.5 fails the 0.5 threshold.
    let (gt, s) = scene(&[(3001, 200), (4001, 200)]);
    let r = run(gt, vec![pred("chair", 0.9, cat(&[&s[0], &s[1][..200]]))], false);
    assert_eq!(r.instance.unwrap().classes[0].ap50, 0.0);
}

#[test]
fn instances_and_masks_under_100_points_are_ignored() {
    let (gt, s) = scene(&[(3001, 99), (4001, 150)]);
    let preds = vec![pred("chair", 0.9, s[0].clone()), pred("table", 0.8, s[1][..99].to_vec())];
    let r = run(gt, preds, false);
    let inst = r.instance.unwrap();
    assert!(inst.classes[0].ap25.is_nan()); // the chair is too small to be GT
    assert_eq!(inst.classes[1].ap25, 0.0); // the table's only prediction is too small
    assert_eq!((r.counts.gt_instances, r.counts.gt_instances_evaluated, r.counts.predictions_evaluated), (2, 1, 0));
}

#[test]
fn greedy_in_prediction_order_not_score() {
    // P covers 100 points of A and of B (IoU 1/3 with each); Q covers 190 of A. A takes P
    // because P comes first; Q is A's duplicate (a false positive); B finds P used: AP 0.5.
    let (gt, s) = scene(&[(3001, 200), (3002, 200)]);
    let p = pred("chair", 0.2, cat(&[&s[0][..100], &s[1][..100]]));
    let q = pred("chair", 0.9, s[0][..190].to_vec());
    let r = run(gt.clone(), vec![p.clone(), q.clone()], false);
    assert_eq!(r.instance.unwrap().classes[0].ap25, 0.5);
    // Q first: A takes Q; P is A's duplicate (an FP at 0.2) yet stays unused, so B takes it
    // too (a TP at 0.2). Curve r = [1, .5, 0], p = [2/3, 1, 1]: AP = 1/6 + 1/2 + 1/4.
    let r = run(gt, vec![q, p], false);
    let ap25 = r.instance.unwrap().classes[0].ap25;
    assert!((ap25 - 11.0 / 12.0).abs() < 1e-15, "{ap25}");
}

#[test]
fn void_and_small_gt_points_excuse_a_false_positive() {
    // Class 9 is not in the table: its points are void. A prediction on them is not an FP.
    let (gt, s) = scene(&[(3001, 100), (9001, 100), (3002, 50), (4001, 100)]);
    let good = pred("chair", 0.5, s[0].clone());
    let on_void = pred("chair", 0.9, s[1].clone());
    let on_small = pred("chair", 0.9, cat(&[&s[2], &s[1][..50]]));
    let on_table = pred("chair", 0.9, s[3].clone());
    let aps = |preds| {
        let c = run(gt.clone(), preds, false).instance.unwrap().classes[0].clone();
        (c.ap, c.ap25)
    };
    assert_eq!(aps(vec![good.clone(), on_void]), (1.0, 1.0));
    // IoU with the small GT is 0.5: found at 0.25, excused (void + small = all) from 0.5 up.
    assert_eq!(aps(vec![good.clone(), on_small]), (1.0, 1.0));
    // On another class's GT nothing excuses it: FP above the TP. Curve r = [1, 0, 0],
    // p = [0.5, 0, 1]: AP = 0.5 * (1 - 0) / 2 + 0 + 1 * (0 - 0) / 2 = 0.25.
    assert_eq!(aps(vec![good, on_table]), (0.25, 0.25));
}

#[test]
fn curve_has_no_precision_envelope() {
    // TP 0.9, FP 0.8, TP 0.7 over two GT: r = [1, .5, .5, 0], p = [2/3, .5, 1, 1];
    // AP = 1/6 + 1/8 + 1/4 + 1/4 = 19/24 (the VOC envelope would give 5/6).
    let (gt, s) = scene(&[(3001, 100), (3002, 100), (4001, 100)]);
    let preds =
        vec![pred("chair", 0.9, s[0].clone()), pred("chair", 0.8, s[2].clone()), pred("chair", 0.7, s[1].clone())];
    let inst = run(gt, preds, false).instance.unwrap();
    assert!((inst.classes[0].ap25 - 19.0 / 24.0).abs() < 1e-15);
    assert_eq!(inst.classes[1].ap25, 0.0); // table: GT, no predictions
    assert!((inst.ap25 - 19.0 / 48.0).abs() < 1e-15);
}

#[test]
fn class_without_gt_is_nan_and_left_out_of_the_mean() {
    let (gt, s) = scene(&[(3001, 100), (0, 100)]);
    let preds = vec![pred("chair", 0.9, s[0].clone()), pred("table", 0.9, s[1].clone())];
    let inst = run(gt, preds, false).instance.unwrap();
    assert!(inst.classes[1].ap.is_nan() && inst.classes[1].ap25.is_nan());
    assert_eq!((inst.ap, inst.ap50, inst.ap25), (1.0, 1.0, 1.0));
}

#[test]
fn no_gt_at_all_gives_nan_everywhere() {
    let (gt, s) = scene(&[(0, 200)]);
    let inst = run(gt, vec![pred("chair", 0.9, s[0].clone())], false).instance.unwrap();
    assert!(inst.ap.is_nan() && inst.ap50.is_nan() && inst.ap25.is_nan());
}

#[test]
fn class_agnostic_ignores_labels() {
    let (gt, s) = scene(&[(3001, 100), (4001, 100)]);
    let preds = vec![pred("table", 0.9, s[0].clone()), pred("chair", 0.8, s[1].clone())];
    let per_class = run(gt.clone(), preds.clone(), false).instance.unwrap();
    assert_eq!(per_class.ap25, 0.0);
    let agnostic = run(gt, preds, true).instance.unwrap();
    assert_eq!(agnostic.classes.len(), 1);
    assert_eq!((agnostic.classes[0].name.as_str(), agnostic.ap, agnostic.ap25), ("object", 1.0, 1.0));
}

#[test]
fn predictions_without_masks_give_no_instance_ap() {
    let (gt, _) = scene(&[(3001, 100)]);
    let box_only = PredInstance { label: "chair".into(), score: 0.5, bbox: [0.0; 6], mask: None };
    let r = run(gt, vec![box_only], false);
    assert!(r.instance.is_none() && r.boxes.is_none()); // and no points: no box metrics
}

#[test]
fn nan_serializes_as_null() {
    let (gt, s) = scene(&[(0, 200)]);
    let r = run(gt, vec![pred("chair", 0.9, s[0].clone())], false);
    let json = serde_json::to_string(&r).unwrap();
    assert!(json.contains("\"ap25\":null"), "{json}");
}
