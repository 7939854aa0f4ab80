//! Ideal predictions score 1; masking a fraction of instances leaves AP@25 at that fraction
//! (the paper reads AP@25 as the retention rho of the masking perception).

mod common;

use proptest::prelude::*;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use vlnbound_perception_eval::{AxisBox, EvalOptions, PredInstance, PredScene, evaluate};

/// Perfect predictions for the labelled instances of `case` (masks, labels, boxes), keeping
/// per class the first `round(rho * n)` instances in a seeded shuffle.
fn ideal(case: &common::Case, rho: f64, seed: u64) -> (Vec<PredScene>, Vec<(usize, usize)>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let names: Vec<(u32, String)> = case.gt.classes.iter().map(|c| (c.id, c.name.clone())).collect();
    let mut labelled: Vec<(usize, u32, &Vec<u32>)> = Vec::new();
    for (s, members) in case.instances.iter().enumerate() {
        for (id, idx) in members {
            if *id >= 1000 && names.iter().any(|(c, _)| *c == id / 1000) && idx.len() >= 100 {
                labelled.push((s, *id, idx));
            }
        }
    }
    labelled.shuffle(&mut rng);
    let mut kept_per_class = Vec::new();
    let mut scenes: Vec<PredScene> =
        case.gt.scenes.iter().map(|s| PredScene { scene_id: s.scene_id.clone(), instances: Vec::new() }).collect();
    for (class, name) in &names {
        let of_class: Vec<_> = labelled.iter().filter(|(_, id, _)| id / 1000 == *class).collect();
        let keep = (rho * of_class.len() as f64).round() as usize;
        kept_per_class.push((keep, of_class.len()));
        for (i, &&(s, _, idx)) in of_class.iter().take(keep).enumerate() {
            let points = case.gt.scenes[s].points.as_ref().unwrap();
            let b = AxisBox::around(idx.iter().map(|&p| points[p as usize])).unwrap();
            let bbox = [b.min[0], b.min[1], b.min[2], b.max[0], b.max[1], b.max[2]];
            let score = 1.0 / (i + 2) as f64;
            scenes[s].instances.push(PredInstance { label: name.clone(), score, bbox, mask: Some(idx.clone()) });
        }
    }
    (scenes, kept_per_class)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn perfect_predictions_score_one(seed in any::<u64>()) {
        let case = common::random_case(&mut ChaCha8Rng::seed_from_u64(seed), 100);
        let (scenes, kept) = ideal(&case, 1.0, seed);
        prop_assume!(kept.iter().any(|&(_, n)| n > 0));
        let mut preds = case.preds.clone();
        preds.scenes = scenes;
        let r = evaluate(&case.gt, &preds, &EvalOptions::default()).unwrap();
        let inst = r.instance.unwrap();
        // 1 up to the curve's summation rounding (mmdet3d's dot product rounds the same way).
        for v in [inst.ap, inst.ap50, inst.ap25] {
            prop_assert!((v - 1.0).abs() < 1e-12, "{}", v);
        }
        let boxes = r.boxes.unwrap();
        // Tiny instances (< 100 points) have GT boxes but no prediction here: box AP only
        // reaches 1 for classes whose instances are all large, so check IoU of the kept ones.
        prop_assert!(boxes.instance_iou > 0.0 && boxes.instance_iou <= 1.0);
        let agnostic = evaluate(&case.gt, &preds, &EvalOptions { class_agnostic: true, ..EvalOptions::default() }).unwrap();
        prop_assert!((agnostic.instance.unwrap().ap25 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn masking_leaves_ap25_at_the_kept_fraction(seed in any::<u64>(), rho in 0.05f64..1.0) {
        let case = common::random_case(&mut ChaCha8Rng::seed_from_u64(seed), 100);
        let (scenes, kept) = ideal(&case, rho, seed ^ 1);
        prop_assume!(scenes.iter().any(|s| !s.instances.is_empty()));
        let mut preds = case.preds.clone();
        preds.scenes = scenes;
        let inst = evaluate(&case.gt, &preds, &EvalOptions::default()).unwrap().instance.unwrap();
        // Per class AP@25 is exactly kept / n (precision 1 at every recall step) ...
        let fractions: Vec<f64> = kept.iter().filter(|&&(_, n)| n > 0).map(|&(k, n)| k as f64 / n as f64).collect();
        let expected = fractions.iter().sum::<f64>() / fractions.len() as f64;
        prop_assert!((inst.ap25 - expected).abs() < 1e-12, "ap25 {} expected {}", inst.ap25, expected);
        // ... which rounding keeps within half an instance of rho per class.
        let slack = kept.iter().filter(|&&(_, n)| n > 0).map(|&(_, n)| 0.5 / n as f64).fold(0.0, f64::max);
        prop_assert!((inst.ap25 - rho).abs() <= slack + 1e-12, "ap25 {} rho {}", inst.ap25, rho);
    }
}
