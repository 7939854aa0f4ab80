use nalgebra::{Point3, Vector3};
use vlnbound_plugin_sdk::core::modules::ModuleErrorKind;
use vlnbound_plugin_sdk::core::{BoxProvenance, OrientedBox, SceneObject};

use super::*;

fn object(id: &str, category: &str, x: f64) -> SceneObject {
    SceneObject {
        id: id.into(),
        raw_name: format!("{category} {id}"),
        category: category.into(),
        nyu40: None,
        bbox: OrientedBox::axis_aligned(Point3::new(x, 0.0, 1.0), Vector3::new(0.5, 0.5, 0.5)),
        provenance: BoxProvenance::Synthetic,
        visible_from: vec!["v0".into()],
    }
}

fn input(ideal: Vec<SceneObject>) -> PerceptionInput {
    PerceptionInput {
        scan: "s".into(),
        viewpoint: "v0".into(),
        t: 0,
        position_in_world: Point3::new(0.0, 0.0, 1.0),
        heading_rad: 0.0,
        ideal,
        frames: Default::default(),
    }
}

fn ctx() -> EpisodeContext {
    EpisodeContext {
        instr_id: "1_0".into(),
        scan: "s".into(),
        instruction: "go".into(),
        start_viewpoint: "v0".into(),
        heading_rad: 0.0,
        seed: 7,
    }
}

#[test]
fn keeps_the_k_nearest_in_range_of_the_chosen_categories() {
    let params = serde_json::json!({"k": 2, "max_distance_m": 2.5, "categories": ["chair", "door"]});
    let mut p = NearestK::from_params(&params).unwrap();
    p.reset(&ctx()).unwrap();
    let objs = vec![
        object("a", "chair", 2.0),
        object("b", "table", 0.5),
        object("c", "door", 1.0),
        object("d", "chair", 1.5),
        object("e", "chair", 3.0),
    ];
    let obs = p.observe(&input(objs)).unwrap();
    let ids: Vec<_> = obs.detections.iter().map(|d| d.object_id.clone().unwrap()).collect();
    assert_eq!(ids, ["c", "d"]);
    assert!((obs.detections[0].score - 0.6).abs() < 1e-6);
}

#[test]
fn observe_before_reset_is_an_error() {
    let mut p = NearestK::from_params(&serde_json::Value::Null).unwrap();
    let e = p.observe(&input(vec![])).unwrap_err();
    assert!(e.message.contains("before reset"), "{}", e.message);
}

#[test]
fn bad_parameters_name_the_plugin_and_key() {
    let e = NearestK::from_params(&serde_json::json!({"k": 0})).unwrap_err();
    assert_eq!(e.kind, ModuleErrorKind::BadParameters);
    assert!(e.message.contains("`nearest-k`") && e.message.contains("`k`"), "{}", e.message);
    let e = NearestK::from_params(&serde_json::json!({"radius": 1.0})).unwrap_err();
    assert!(e.message.contains("`radius`"), "{}", e.message);
}
