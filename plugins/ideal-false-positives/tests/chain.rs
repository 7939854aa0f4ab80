//! Stacking in the agent's perception chain: masking, then drift, then aspect, then false
//! positives appended to what survives, with the drifted and distorted boxes passed along.

mod common;

use common::*;
use serde_json::json;
use vlnbound_agent::PerceptionChain;
use vlnbound_ideal_aspect::IdealAspect;
use vlnbound_ideal_drift::IdealDrift;
use vlnbound_ideal_masking::IdealMasking;
use vlnbound_plugin_sdk::PluginInfo;
use vlnbound_plugin_sdk::core::geometry::iou;
use vlnbound_plugin_sdk::core::{Perception, PerceptionInput};

fn stage<T: Perception + PluginInfo + 'static>(table: serde_json::Value) -> Box<dyn Perception> {
    Box::new(T::from_params(&table).unwrap_or_else(|e| panic!("{table}: {}", e.message)))
}

#[test]
fn false_positives_stack_after_masking_drift_and_aspect() {
    let mut chain = PerceptionChain::new(vec![
        stage::<IdealMasking>(json!({"retention": 0.5, "order": "distance"})),
        stage::<IdealDrift>(json!({"target_iou": 0.6})),
        stage::<IdealAspect>(json!({"factor": 2.0})),
        stage::<vlnbound_ideal_false_positives::IdealFalsePositives>(json!({"ratio": 1.0, "seed": 2})),
    ])
    .unwrap();
    // Alone, the aspect stage after drift: what the chain's true detections must equal.
    let mut drift = IdealDrift::from_params(&json!({"target_iou": 0.6})).unwrap();
    let aspect = IdealAspect::from_params(&json!({"factor": 2.0})).unwrap();
    chain.reset(&ctx(3)).unwrap();
    drift.reset(&ctx(3)).unwrap();
    for input in rooms(40, 12, 21) {
        let obs = chain.observe(&input).unwrap();
        let kept = input.ideal.len().div_ceil(2);
        let (real, fake): (Vec<_>, Vec<_>) = obs.detections.iter().partition(|d| d.object_id.is_some());
        assert_eq!(real.len(), kept, "{}", input.viewpoint);
        assert_eq!(fake.len(), kept, "ratio 1 of the kept objects");
        assert!(obs.detections[..kept].iter().all(|d| d.object_id.is_some()), "true detections first");
        for d in real {
            let o = input.ideal.iter().find(|o| Some(&o.id) == d.object_id.as_ref()).unwrap();
            let drifted = drift.drift_object(&input.scan, &o.id, &o.bbox).bbox;
            let expected = aspect.distort_object(&input.scan, &o.id, &drifted).bbox;
            assert_eq!(d.bbox, expected, "{}", o.id);
            // The aspect stage meets its IoU against the drifted box (factor 2: 1/3); against the
            // ideal box both errors add up, below the drift's 0.6.
            assert!((iou(&d.bbox, &drifted) - 1.0 / 3.0).abs() < 1e-6);
            assert!(iou(&d.bbox, &o.bbox) < 0.6 - 1e-3);
        }
    }
    assert_eq!(chain.dropped(), 0);
}

#[test]
fn a_stage_after_false_positives_drops_them() {
    // The documented order matters: a chain hands on only detections with an object id.
    let mut chain = PerceptionChain::new(vec![
        stage::<vlnbound_ideal_false_positives::IdealFalsePositives>(json!({"ratio": 0.5})),
        stage::<IdealDrift>(json!({"target_iou": 0.6})),
    ])
    .unwrap();
    let input: PerceptionInput = room("vp", &[2, 2, 0, 0, 0], 1);
    let obs = chain.observe(&input).unwrap();
    assert_eq!(obs.detections.len(), 4);
    assert_eq!(chain.dropped(), 2);
}
