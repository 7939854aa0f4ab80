//! The `ideal-drift` module end to end: parameters, order, determinism, degenerate boxes, and
//! the annotated boxes of the real scan when `VLNBOUND_DATA` is set.

use nalgebra::{Point3, Vector3};
use serde_json::json;
use vlnbound_ideal_drift::IdealDrift;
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

fn input(scan: &str, viewpoint: &str, objects: Vec<SceneObject>) -> PerceptionInput {
    PerceptionInput {
        scan: scan.into(),
        viewpoint: viewpoint.into(),
        t: 0,
        position_in_world: Point3::origin(),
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

fn scene() -> Vec<SceneObject> {
    (0..12)
        .map(|i| {
            let f = f64::from(i);
            let bbox = OrientedBox::from_yaw(
                Point3::new(f, -f * 0.5, 0.3 * f),
                Vector3::new(0.4 + 0.1 * f, 1.5 - 0.1 * f, 0.7),
                0.37 * f,
            );
            object(&format!("obj{i}"), if i % 2 == 0 { "chair" } else { "sliding door" }, bbox)
        })
        .collect()
}

fn module(table: serde_json::Value) -> IdealDrift {
    IdealDrift::from_params(&table).unwrap()
}

#[test]
fn output_keeps_order_labels_and_reaches_target() {
    let objects = scene();
    for axes in ["world", "box"] {
        let mut m = module(json!({"target_iou": 0.4, "axes": axes, "seed": 5}));
        m.reset(&ctx(11)).unwrap();
        let obs = m.observe(&input("s", "v1", objects.clone())).unwrap();
        assert_eq!(obs.vocabulary, "matterport-raw");
        assert_eq!(obs.detections.len(), objects.len());
        for (d, o) in obs.detections.iter().zip(&objects) {
            assert_eq!(d.object_id.as_deref(), Some(o.id.as_str()));
            assert_eq!(d.label, o.raw_name);
            assert_eq!(d.score, 1.0);
            let general = iou(&d.bbox, &o.bbox);
            assert!((general - 0.4).abs() < 1e-6, "{axes} {}: {general}", o.id);
            assert!((d.achieved_iou.unwrap() - general).abs() < 1e-9);
        }
    }
}

#[test]
fn an_object_drifts_the_same_way_at_every_viewpoint() {
    let objects = scene();
    let mut m = module(json!({"target_iou": 0.6}));
    m.reset(&ctx(3)).unwrap();
    let first = m.observe(&input("s", "v1", objects.clone())).unwrap();
    // Another viewpoint sees the objects in reverse order and only some of them.
    let subset: Vec<_> = objects.iter().rev().step_by(2).cloned().collect();
    let second = m.observe(&input("s", "v2", subset.clone())).unwrap();
    for d in &second.detections {
        let same = first.detections.iter().find(|e| e.object_id == d.object_id).unwrap();
        assert_eq!(same.bbox, d.bbox);
    }
    assert_eq!(
        second.detections.iter().map(|d| d.object_id.clone().unwrap()).collect::<Vec<_>>(),
        subset.iter().map(|o| o.id.clone()).collect::<Vec<_>>()
    );
}

#[test]
fn seeds_change_directions_and_phi_one_changes_nothing() {
    let objects = scene();
    let centres = |m: &mut IdealDrift, seed: u64| {
        m.reset(&ctx(seed)).unwrap();
        m.observe(&input("s", "v1", objects.clone()))
            .unwrap()
            .detections
            .iter()
            .map(|d| d.bbox.center)
            .collect::<Vec<_>>()
    };
    let mut a = module(json!({"target_iou": 0.5, "seed": 1}));
    let mut b = module(json!({"target_iou": 0.5, "seed": 2}));
    let (ca, cb) = (centres(&mut a, 0), centres(&mut b, 0));
    assert!(ca.iter().zip(&cb).filter(|(x, y)| x != y).count() >= 6, "plugin seed barely matters");
    let (ca7, ca8) = (centres(&mut a, 7), centres(&mut a, 8));
    assert_ne!(ca7, ca8, "episode seed is ignored");
    assert_eq!(centres(&mut a, 7), ca7, "not deterministic");
    let mut still = module(json!({"target_iou": 1.0}));
    still.reset(&ctx(9)).unwrap();
    let obs = still.observe(&input("s", "v1", objects.clone())).unwrap();
    for (d, o) in obs.detections.iter().zip(&objects) {
        assert_eq!(d.bbox, o.bbox);
        assert_eq!(d.achieved_iou, Some(1.0));
    }
}

/// The bits of a box: centre, size, rotation.
fn bits(b: &OrientedBox) -> Vec<u64> {
    b.center.iter().chain(b.size.iter()).chain(b.rotation.matrix().iter()).map(|v| v.to_bits()).collect()
}

#[test]
fn phi_one_returns_the_ideal_boxes_bit_for_bit() {
    // Signed zeros are where a zero translation would show (-0.0 + 0.0 is 0.0).
    let mut objects = scene();
    objects.push(object(
        "signed-zero",
        "chair",
        OrientedBox::from_yaw(Point3::new(-0.0, 0.0, -0.0), Vector3::new(0.5, 0.5, 0.5), -0.0),
    ));
    for axes in ["world", "box"] {
        for seed in [0, 3, 9] {
            let mut m = module(json!({"target_iou": 1.0, "axes": axes, "seed": seed}));
            m.reset(&ctx(seed)).unwrap();
            let obs = m.observe(&input("s", "v1", objects.clone())).unwrap();
            assert_eq!(obs.detections.len(), objects.len());
            for (d, o) in obs.detections.iter().zip(&objects) {
                assert_eq!(bits(&d.bbox), bits(&o.bbox), "{axes} seed {seed} {}", o.id);
                assert_eq!(d.achieved_iou, Some(1.0));
            }
        }
    }
}

#[test]
fn degenerate_boxes_stay_put_without_nan() {
    let flat =
        object("flat", "picture", OrientedBox::from_yaw(Point3::new(1.0, 2.0, 1.5), Vector3::new(0.8, 0.0, 0.6), 0.4));
    let mut nan_box = object("nan", "lamp", OrientedBox::axis_aligned(Point3::origin(), Vector3::new(1.0, 1.0, 1.0)));
    nan_box.bbox.size.y = f64::NAN;
    let mut m = module(json!({"target_iou": 0.3, "axes": "box"}));
    let obs = m.observe(&input("s", "v", vec![flat.clone(), nan_box])).unwrap();
    assert_eq!(obs.detections[0].bbox, flat.bbox);
    assert_eq!(obs.detections[0].achieved_iou, None);
    assert_eq!(obs.detections[1].achieved_iou, None);
    assert!(obs.detections[1].bbox.center.iter().all(|v| v.is_finite()));
}

#[test]
fn bad_parameters_are_rejected() {
    for table in [json!({"target_iou": 2.0}), json!({"target_iou": 0.5, "axis": "box"}), json!({"axes": "box"})] {
        let e = IdealDrift::from_params(&table).unwrap_err();
        assert!(e.message.contains("ideal-drift"), "{}", e.message);
    }
}

use vlnbound_testkit::data_dir;

/// Every box of the annotated scan (VLA-3D) and of two scans with estimated boxes, as the
/// project's R2R adapter builds the object tables.
#[test]
fn real_object_tables_reach_every_target() {
    let Some(dir) = data_dir() else { return };
    for scan in ["5q7pvUzZiYa", "zsNo4HB9uLZ", "2azQ1b91cZZ"] {
        let table = vlnbound_r2r::objects::load_table(&dir, scan).unwrap_or_else(|e| panic!("{scan}: {e}"));
        let objects = table.objects().to_vec();
        assert!(objects.len() > 50, "{scan}: {} objects", objects.len());
        for axes in ["world", "box"] {
            for phi in [0.0, 0.05, 0.2, 0.4, 0.6, 0.8, 0.95, 1.0] {
                let mut m = module(json!({"target_iou": phi, "axes": axes}));
                m.reset(&ctx(1)).unwrap();
                let obs = m.observe(&input(scan, "v", objects.clone())).unwrap();
                for (d, o) in obs.detections.iter().zip(&objects) {
                    assert!(o.bbox.volume() > 0.0, "{scan} {}: degenerate box in a real table", o.id);
                    let general = iou(&d.bbox, &o.bbox);
                    assert!((general - phi).abs() < 1e-6, "{scan} {axes} phi {phi} object {}: {general}", o.id);
                    assert!((d.achieved_iou.unwrap() - general).abs() < 1e-9);
                }
            }
        }
    }
}
