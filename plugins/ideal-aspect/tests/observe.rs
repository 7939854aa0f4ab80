//! The `ideal-aspect` module end to end: order and labels, the target IoU on every box, the
//! factor mode's proportions, the axis choices, determinism, and degenerate boxes.

use nalgebra::{Point3, Vector3};
use serde_json::json;
use vlnbound_ideal_aspect::IdealAspect;
use vlnbound_plugin_sdk::PluginInfo;
use vlnbound_plugin_sdk::core::geometry::iou;
use vlnbound_plugin_sdk::core::{BoxProvenance, EpisodeContext, OrientedBox, Perception, PerceptionInput, SceneObject};

fn object(id: &str, name: &str, bbox: OrientedBox) -> SceneObject {
    SceneObject {
        id: id.into(),
        raw_name: name.into(),
        category: name.into(),
        nyu40: None,
        bbox,
        provenance: BoxProvenance::Synthetic,
        visible_from: Vec::new(),
    }
}

fn input(viewpoint: &str, objects: Vec<SceneObject>) -> PerceptionInput {
    PerceptionInput {
        scan: "s".into(),
        viewpoint: viewpoint.into(),
        t: 0,
        position_in_world: Point3::new(0.0, 0.0, 1.5),
        heading_rad: 0.0,
        ideal: objects,
        frames: Default::default(),
    }
}

fn ctx(seed: u64) -> EpisodeContext {
    EpisodeContext {
        instr_id: "1_0".into(),
        scan: "s".into(),
        instruction: String::new(),
        start_viewpoint: "v0".into(),
        heading_rad: 0.0,
        seed,
    }
}

/// Doors (thin across), chairs and tables, at several yaws.
fn scene() -> Vec<SceneObject> {
    (0..12)
        .map(|i| {
            let f = f64::from(i);
            let (name, size) = match i % 3 {
                0 => ("door", Vector3::new(0.9, 0.05, 2.0)),
                1 => ("chair", Vector3::new(0.5 + 0.02 * f, 0.45, 0.9)),
                _ => ("table", Vector3::new(1.6, 0.8 + 0.01 * f, 0.75)),
            };
            let bbox = OrientedBox::from_yaw(Point3::new(f, -0.5 * f, 0.3 * f), size, 0.37 * f);
            object(&format!("obj{i}"), name, bbox)
        })
        .collect()
}

fn module(table: serde_json::Value) -> IdealAspect {
    IdealAspect::from_params(&table).unwrap()
}

#[test]
fn every_box_meets_the_target_at_fixed_centre_and_volume() {
    let objects = scene();
    for phi in [0.05, 0.2, 0.5, 0.8, 1.0] {
        for (direction, axis) in [("stretch", "thinnest"), ("shrink", "longest"), ("stretch", "random")] {
            let mut m = module(json!({"target_iou": phi, "direction": direction, "axis": axis, "seed": 2}));
            m.reset(&ctx(11)).unwrap();
            let obs = m.observe(&input("v1", objects.clone())).unwrap();
            assert_eq!(obs.vocabulary, "matterport-raw");
            assert_eq!(obs.detections.len(), objects.len());
            for (d, o) in obs.detections.iter().zip(&objects) {
                assert_eq!(d.object_id.as_deref(), Some(o.id.as_str()));
                assert_eq!((d.label.as_str(), d.score), (o.raw_name.as_str(), 1.0));
                let general = iou(&d.bbox, &o.bbox);
                assert!((general - phi).abs() < 1e-6, "{direction} {axis} phi {phi} {}: {general}", o.id);
                assert!((d.achieved_iou.unwrap() - general).abs() < 1e-9);
                assert_eq!(d.bbox.center, o.bbox.center);
                assert_eq!(d.bbox.rotation, o.bbox.rotation);
                assert!((d.bbox.volume() - o.bbox.volume()).abs() < 1e-12 * o.bbox.volume());
            }
        }
    }
}

#[test]
fn factor_mode_sets_the_proportions() {
    let objects = scene();
    let mut m = module(json!({"factor": 3.0, "axis": "z"}));
    assert_eq!(m.factor(), 3.0);
    let obs = m.observe(&input("v1", objects.clone())).unwrap();
    for (d, o) in obs.detections.iter().zip(&objects) {
        let ratio = d.bbox.size.component_div(&o.bbox.size);
        let expected = Vector3::new(1.0 / 3f64.sqrt(), 1.0 / 3f64.sqrt(), 3.0);
        assert!((ratio - expected).norm() < 1e-12, "{}: {ratio:?}", o.id);
        // The IoU of a factor-3 distortion is (1/3) / (2 - 1/3) = 0.2, whatever the box.
        assert!((iou(&d.bbox, &o.bbox) - 0.2).abs() < 1e-6);
    }
}

#[test]
fn a_stretched_door_thickness_overtakes_its_width() {
    // The paper's Through-skill failure: thickness 0.05 m, width 0.9 m. Stretching the thinnest
    // side by f and shrinking the others by sqrt(f) swaps them once f^1.5 > 0.9 / 0.05 = 18.
    let door = object("d", "door", OrientedBox::axis_aligned(Point3::origin(), Vector3::new(0.9, 0.05, 2.0)));
    let thinnest = |f: f64| {
        let mut m = module(json!({"factor": f}));
        let s = m.observe(&input("v", vec![door.clone()])).unwrap().detections[0].bbox.size;
        if s.x < s.y { 0 } else { 1 }
    };
    assert_eq!(thinnest(6.0), 1, "18^(2/3) = 6.87: not swapped yet");
    assert_eq!(thinnest(7.5), 0, "swapped: the Through skill would cross along the door's width");
}

#[test]
fn random_axes_are_stable_per_object_and_follow_the_seeds() {
    let objects = scene();
    let axes = |m: &mut IdealAspect, viewpoint: &str, objs: Vec<SceneObject>| -> Vec<(String, usize)> {
        let obs = m.observe(&input(viewpoint, objs.clone())).unwrap();
        obs.detections
            .iter()
            .zip(&objs)
            .map(|(d, o)| {
                let r = d.bbox.size.component_div(&o.bbox.size);
                (o.id.clone(), (0..3).max_by(|&a, &b| r[a].total_cmp(&r[b])).unwrap())
            })
            .collect()
    };
    let mut m = module(json!({"factor": 2.0, "axis": "random", "seed": 1}));
    m.reset(&ctx(5)).unwrap();
    let first = axes(&mut m, "v1", objects.clone());
    let reversed: Vec<_> = objects.iter().rev().cloned().collect();
    let mut second = axes(&mut m, "v2", reversed);
    second.reverse();
    assert_eq!(first, second, "an object's axis depends on the viewpoint or the order");
    let used: std::collections::BTreeSet<usize> = first.iter().map(|(_, a)| *a).collect();
    assert_eq!(used.len(), 3, "12 objects should use all three axes: {first:?}");
    m.reset(&ctx(6)).unwrap();
    assert_ne!(axes(&mut m, "v1", objects.clone()), first, "episode seed ignored");
    let mut other = module(json!({"factor": 2.0, "axis": "random", "seed": 2}));
    other.reset(&ctx(5)).unwrap();
    assert_ne!(axes(&mut other, "v1", objects.clone()), first, "plugin seed ignored");
    m.reset(&ctx(5)).unwrap();
    assert_eq!(axes(&mut m, "v1", objects), first, "not deterministic");
}

#[test]
fn degenerate_boxes_pass_through_without_nan() {
    let flat =
        object("flat", "picture", OrientedBox::from_yaw(Point3::new(1.0, 2.0, 1.5), Vector3::new(0.8, 0.0, 0.6), 0.4));
    let mut nan = object("nan", "lamp", OrientedBox::axis_aligned(Point3::origin(), Vector3::repeat(1.0)));
    nan.bbox.center.x = f64::NAN;
    let mut m = module(json!({"target_iou": 0.4}));
    let obs = m.observe(&input("v", vec![flat.clone(), nan])).unwrap();
    assert_eq!(obs.detections[0].bbox, flat.bbox);
    assert_eq!(obs.detections[0].achieved_iou, None);
    assert_eq!(obs.detections[1].achieved_iou, None);
}
