//! Where false positives go and what they look like: no object id, unmatched by the perception
//! audit, plausible sizes (of real objects or the size table) and support (the floor near the
//! camera, next to or on top of a real object), deterministic per viewpoint and seed.

mod common;

use common::*;
use nalgebra::Point3;
use serde_json::json;
use vlnbound_agent::episode::audit::PerceptionAudit;
use vlnbound_ideal_false_positives::place::{MATCH_IOU, max_overlap, overlaps, upright_size};
use vlnbound_plugin_sdk::PluginInfo;
use vlnbound_plugin_sdk::core::geometry::intersection_volume;
use vlnbound_plugin_sdk::core::{Observation, OrientedBox, Perception, PerceptionInput};

fn observe(table: serde_json::Value, input: &PerceptionInput) -> Observation {
    let mut m = module(table);
    m.reset(&ctx(7)).unwrap();
    m.observe(input).unwrap()
}

#[test]
fn false_positives_follow_the_true_detections_and_stay_unmatched() {
    for (k, input) in rooms(300, 14, 11).iter().enumerate() {
        let obs = observe(json!({"mean_per_viewpoint": 4.0, "score": 0.6, "seed": k}), input);
        let n = input.ideal.len();
        // The input first, unchanged and in order; then the invented ones.
        for (d, o) in obs.detections.iter().zip(&input.ideal) {
            assert_eq!(
                (d.object_id.as_deref(), &d.label, d.bbox, d.score),
                (Some(o.id.as_str()), &o.raw_name, o.bbox, 1.0)
            );
        }
        let true_boxes: Vec<OrientedBox> = input.ideal.iter().map(|o| o.bbox).collect();
        for d in &obs.detections[n..] {
            assert!(d.object_id.is_none() && d.achieved_iou.is_none() && d.score == 0.6);
            d.bbox.validate().unwrap();
            assert!(max_overlap(&d.bbox, &true_boxes) < MATCH_IOU, "{}: {:?}", input.viewpoint, d.bbox);
        }
        // The agent's audit: every true object matched, every false positive unmatched.
        let ideal: Vec<(&str, &OrientedBox)> = input.ideal.iter().map(|o| (o.raw_name.as_str(), &o.bbox)).collect();
        let audit = PerceptionAudit::of(&ideal, &obs.detections);
        assert_eq!((audit.ideal as usize, audit.matched_25 as usize), (n, n));
        assert_eq!(audit.detections as usize - audit.matched_25 as usize, obs.detections.len() - n);
    }
}

#[test]
fn floor_placements_stand_on_the_floor_near_the_camera() {
    let mut placed = 0;
    for input in rooms(200, 6, 12) {
        let obs = observe(
            json!({"mean_per_viewpoint": 3.0, "support": "floor", "floor_distance_m": [1.0, 2.5], "camera_height_m": 1.4}),
            &input,
        );
        let floor_z = input.position_in_world.z - 1.4;
        for d in invented(&obs) {
            let a = d.bbox.aabb();
            let distance = (d.bbox.center.xy() - input.position_in_world.xy()).norm();
            // Lifted only when every try overlapped; in these sparse rooms that never happens.
            assert!((a.min.z - floor_z).abs() < 1e-9, "bottom {} vs floor {floor_z}", a.min.z);
            assert!((1.0 - 1e-9..=2.5 + 1e-9).contains(&distance), "{distance}");
            placed += 1;
        }
    }
    assert!(placed > 400, "{placed}");
}

#[test]
fn object_placements_stand_next_to_or_on_top_of_a_real_object() {
    let (mut next_to, mut on_top) = (0, 0);
    for input in rooms(200, 10, 13) {
        let obs = observe(json!({"mean_per_viewpoint": 3.0, "support": "objects", "size_jitter": 0.0}), &input);
        for d in invented(&obs) {
            let bottom = d.bbox.aabb().min.z;
            let top_of = input.ideal.iter().any(|o| (o.bbox.aabb().max.z - bottom).abs() < 1e-9);
            let beside = input.ideal.iter().any(|o| {
                let gap = (d.bbox.center.xy() - o.bbox.center.xy()).norm() - o.bbox.horizontal_radius();
                (o.bbox.aabb().min.z - bottom).abs() < 1e-9 && gap > 0.0 && gap < 0.3 + d.bbox.horizontal_radius()
            });
            assert!(top_of || beside, "{:?} stands on nothing", d.bbox);
            next_to += usize::from(beside);
            on_top += usize::from(top_of && !beside);
        }
    }
    assert!(next_to > 100 && on_top > 100, "next to {next_to}, on top {on_top}");
}

#[test]
fn sizes_come_from_objects_of_the_label_or_the_size_table() {
    let j = 0.1;
    for input in rooms(100, 10, 14) {
        let obs = observe(json!({"mean_per_viewpoint": 3.0, "size_jitter": j}), &input);
        for d in invented(&obs) {
            let fits = input.ideal.iter().filter(|o| o.raw_name == d.label).any(|o| {
                let ratio = d.bbox.size.component_div(&upright_size(&o.bbox));
                ratio.iter().all(|r| (1.0 - j - 1e-12..=1.0 + j + 1e-12).contains(r))
            });
            assert!(fits, "{} of size {:?} is no {} of the viewpoint, jittered", d.label, d.bbox.size, d.label);
        }
    }
    let sizes = data_file("sizes_example.tsv");
    let table = json!({"mean_per_viewpoint": 3.0, "labels": "uniform", "vocabulary": ["stool", "bed", "vase"],
                       "sizes": "table", "size_table": sizes.to_str().unwrap(), "size_jitter": 0.0});
    let mut seen = 0;
    for input in rooms(50, 5, 15) {
        for d in invented(&observe(table.clone(), &input)) {
            let expected = match d.label.as_str() {
                "stool" => [0.43, 0.377, 0.696],
                "bed" => [2.322, 1.932, 0.877],
                _ => [0.5, 0.5, 0.5], // `vase` has no row: the `*` row
            };
            assert_eq!(d.bbox.size, nalgebra::Vector3::from(expected), "{}", d.label);
            seen += 1;
        }
    }
    assert!(seen > 100);
}

#[test]
fn draws_are_fixed_per_viewpoint_and_follow_the_seeds() {
    let input = room("vp", &[3, 2, 1, 1, 1], 1);
    let mut m = module(json!({"mean_per_viewpoint": 5.0, "seed": 1}));
    m.reset(&ctx(4)).unwrap();
    let first = m.observe(&input).unwrap();
    assert!(!invented(&first).is_empty());
    assert_eq!(m.observe(&input).unwrap(), first, "a revisit invents other objects");
    let elsewhere = PerceptionInput { viewpoint: "other".into(), ..input.clone() };
    assert_ne!(m.observe(&elsewhere).unwrap(), first, "the viewpoint is ignored");
    m.reset(&ctx(5)).unwrap();
    assert_ne!(m.observe(&input).unwrap(), first, "the episode seed is ignored");
    let mut other = module(json!({"mean_per_viewpoint": 5.0, "seed": 2}));
    other.reset(&ctx(4)).unwrap();
    assert_ne!(other.observe(&input).unwrap(), first, "the plugin seed is ignored");
    let mut again = module(json!({"mean_per_viewpoint": 5.0, "seed": 1}));
    again.reset(&ctx(4)).unwrap();
    assert_eq!(again.observe(&input).unwrap(), first, "not deterministic across instances");
}

#[test]
fn empty_viewpoints_draw_only_from_sources_that_need_no_objects() {
    let empty = input("empty", Point3::new(0.0, 0.0, 1.5), Vec::new());
    let confusion = data_file("confusion_example.tsv");
    let total = |table: serde_json::Value| {
        (0..200)
            .map(|v| {
                invented(&observe(table.clone(), &PerceptionInput { viewpoint: format!("e{v}"), ..empty.clone() }))
                    .len()
            })
            .sum::<usize>()
    };
    assert_eq!(total(json!({"mean_per_viewpoint": 2.0})), 0, "scene labels need objects");
    assert!(total(json!({"mean_per_viewpoint": 2.0, "labels": "uniform", "vocabulary": ["box"]})) > 300);
    let with_any =
        json!({"mean_per_viewpoint": 2.0, "labels": "confusion", "confusion_table": confusion.to_str().unwrap()});
    assert!(total(with_any) > 300, "the `*` row needs no anchor");
    // Without objects every false positive stands on the floor with the fallback size.
    let obs = observe(
        json!({"mean_per_viewpoint": 4.0, "labels": "uniform", "vocabulary": ["box"], "size_jitter": 0.0}),
        &empty,
    );
    for d in invented(&obs) {
        assert_eq!(d.bbox.size, nalgebra::Vector3::new(0.5, 0.5, 0.5));
        assert!(d.bbox.aabb().min.z.abs() < 1e-9);
    }
}

#[test]
fn table_files_are_read_and_their_errors_name_the_key_and_file() {
    let confusion = data_file("confusion_example.tsv");
    let sizes = data_file("sizes_example.tsv");
    let table = json!({"ratio": 0.5, "labels": "confusion", "confusion_table": confusion.to_str().unwrap(),
                       "sizes": "table", "size_table": sizes.to_str().unwrap()});
    let obs = observe(table, &room("vp", &[4, 2, 1, 1, 2], 3));
    assert_eq!(invented(&obs).len(), 5);
    for (key, extra) in [
        ("confusion_table", json!({"labels": "confusion", "confusion_table": "/nonexistent/c.tsv"})),
        (
            "size_table",
            json!({"sizes": "table", "size_table": sizes.parent().unwrap().join("missing.tsv").to_str().unwrap()}),
        ),
        ("size_table", json!({"sizes": "table", "size_table": confusion.to_str().unwrap()})),
    ] {
        let mut t = extra.as_object().unwrap().clone();
        t.insert("ratio".into(), json!(1.0));
        let e = vlnbound_ideal_false_positives::IdealFalsePositives::from_params(&serde_json::Value::Object(t))
            .unwrap_err();
        assert!(e.message.contains(&format!("parameter `{key}`")) && e.message.contains(".tsv"), "{}", e.message);
    }
}

#[test]
fn the_separating_axis_test_agrees_with_the_clipping_volume() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let random_box = |rng: &mut rand_chacha::ChaCha8Rng| {
        let q = nalgebra::Quaternion::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            1.0,
        );
        OrientedBox {
            center: Point3::new(rng.random_range(-1.5..1.5), rng.random_range(-1.5..1.5), rng.random_range(-1.5..1.5)),
            size: nalgebra::Vector3::new(
                rng.random_range(0.1..2.0),
                rng.random_range(0.1..2.0),
                rng.random_range(0.1..2.0),
            ),
            rotation: nalgebra::UnitQuaternion::from_quaternion(q).to_rotation_matrix(),
        }
    };
    let (mut both, mut neither) = (0, 0);
    for _ in 0..20_000 {
        let (a, b) = (random_box(&mut rng), random_box(&mut rng));
        let volume = intersection_volume(&a, &b);
        let sat = overlaps(&a, &b);
        assert!(sat || volume <= 1e-12, "SAT separates boxes sharing {volume} m^3: {a:?} {b:?}");
        assert!(!sat || volume > 0.0, "SAT overlaps boxes the clipping keeps apart: {a:?} {b:?}");
        both += usize::from(sat);
        neither += usize::from(!sat);
    }
    assert!(both > 2000 && neither > 2000, "{both} {neither}");
    // A box standing on another's top face touches it: no overlap.
    let table = OrientedBox::from_yaw(Point3::new(0.0, 0.0, 0.4), nalgebra::Vector3::new(1.6, 0.9, 0.8), 0.3);
    let vase = OrientedBox::from_yaw(Point3::new(0.1, 0.0, 0.8 + 0.15), nalgebra::Vector3::new(0.2, 0.2, 0.3), 1.1);
    assert!(!overlaps(&table, &vase) && overlaps(&table, &vase.translated(&nalgebra::Vector3::new(0.0, 0.0, -0.01))));
}
