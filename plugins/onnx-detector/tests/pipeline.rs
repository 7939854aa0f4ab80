//! The detector on rendered synthetic turns: features agree with the sensor's geometry, a
//! shipped model finds the objects a turn sees, caches return what was computed, and objects
//! keep their ids across time nodes. The model tests need ONNX Runtime (`ORT_DYLIB_PATH`).

use std::path::PathBuf;

use nalgebra::Point3;
use vlnbound_onnx_detector::features::{FEATURE_COUNT, FEATURE_NAMES, frame_points};
use vlnbound_onnx_detector::{DetectorParams, OnnxDetector};
use vlnbound_plugin_sdk::core::{Frames, Observation, Perception, PerceptionInput};
use vlnbound_sensor::{Sensor, SensorConfig, SensorScene, Turn, backproject};
use vlnbound_synth::{House, SynthConfig, World};

fn house() -> House {
    World::generate_house(&SynthConfig { seed: 7, houses: 1, ..SynthConfig::default() }, 0).unwrap()
}

fn turn(house: &House, k: usize) -> Turn {
    let scene = SensorScene::from_synth_house(house).unwrap();
    let vp = &house.viewpoints()[k];
    Sensor::new(SensorConfig::default())
        .unwrap()
        .render_turn(&scene, house.scan(), &vp.id, &vp.position_in_world)
        .unwrap()
}

fn input(turn: &Turn, t: u32) -> PerceptionInput {
    PerceptionInput {
        scan: turn.scan.clone(),
        viewpoint: turn.viewpoint_id.clone(),
        t,
        position_in_world: turn.position_in_world,
        heading_rad: 0.0,
        ideal: Vec::new(),
        frames: Frames::new(turn.frames.clone()),
    }
}

fn model(name: &str) -> String {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../../models/onnx-detector/{name}.onnx"));
    p.to_string_lossy().into_owned()
}

fn ort() -> bool {
    vlnbound_testkit::ort_library("a detector test with a shipped model").is_some()
}

#[test]
fn sampled_points_lie_where_the_sensor_says_and_floors_face_up() {
    let h = house();
    let t = turn(&h, 0);
    let frame = &t.frames[0];
    let points = frame_points(frame, 4).unwrap();
    assert!(points.len() > 500, "{} points", points.len());
    assert_eq!(points.features.len(), points.len() * FEATURE_COUNT);
    assert_eq!(FEATURE_NAMES.len(), FEATURE_COUNT);
    assert!(points.features.iter().all(|x| x.is_finite()));
    // Every sampled point is the sensor's own back-projection of that pixel.
    let all = backproject(frame).unwrap();
    for (i, &px) in points.pixel.iter().enumerate() {
        let (u, v) = (px % frame.width, px / frame.width);
        let b = all.iter().find(|b| b.u == u && b.v == v).unwrap();
        let p = Point3::from(points.point_in_world[i].map(f64::from));
        assert!((p - b.point_in_world).norm() < 1e-4, "pixel {u},{v}");
    }
    // Floor pixels (their class is `floor`) have upward normals, walls horizontal ones (but at
    // object edges, where a neighbour lies on another surface).
    let floor = t.class_names.iter().position(|c| c == "floor").unwrap() as i32;
    let wall = t.class_names.iter().position(|c| c == "wall").unwrap() as i32;
    let (mut up, mut floors, mut level, mut walls) = (0, 0, 0, 0);
    for (f, truth) in t.frames.iter().zip(&t.truth) {
        let points = frame_points(f, 4).unwrap();
        for (i, &px) in points.pixel.iter().enumerate() {
            let nz = points.features[i * FEATURE_COUNT + 2];
            match truth.class_id[px as usize] {
                c if c == floor => {
                    floors += 1;
                    up += usize::from(nz > 0.95);
                }
                c if c == wall => {
                    walls += 1;
                    level += usize::from(nz.abs() < 0.1);
                }
                _ => {}
            }
        }
    }
    assert!(floors > 0 && up * 5 >= floors * 4, "{up} of {floors} floor points face up");
    assert!(walls > 0 && level * 5 >= walls * 4, "{level} of {walls} wall points are vertical");
}

#[test]
fn a_bad_frame_is_an_error_naming_the_sizes() {
    let h = house();
    let mut frame = turn(&h, 0).frames[0].clone();
    frame.depth_m.truncate(10);
    let e = frame_points(&frame, 4).unwrap_err();
    assert!(e.contains("10 values") && e.contains("160 x 120"), "{e}");
}

fn detect(d: &mut OnnxDetector, input: &PerceptionInput) -> Observation {
    d.observe(input).unwrap()
}

#[test]
fn the_best_s200_model_finds_what_the_turn_sees_and_caches_it() {
    if !ort() {
        return;
    }
    let h = house();
    let t = turn(&h, 0);
    let dir = std::env::temp_dir().join(format!("vlnbound-onnx-cache-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let params = DetectorParams {
        model: model("esam-mini-svmv-full"),
        cache_dir: Some(dir.to_string_lossy().into_owned()),
        ..DetectorParams::default()
    };
    let mut d = OnnxDetector::new(params.clone()).unwrap();
    assert_eq!(d.model().contract.vocabulary, "scannet200");
    let obs = detect(&mut d, &input(&t, 0));
    assert_eq!(obs.vocabulary, "scannet200");
    assert!(!obs.detections.is_empty());
    // Most large objects the turn sees are found: a same-class detection overlaps their box.
    let visible = vlnbound_sensor::visible_objects(&t, 400);
    let table = h.objects();
    let labels = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/onnx-detector/synth_labels.tsv"),
    )
    .unwrap();
    let s200 = |raw: &str| {
        labels
            .lines()
            .find_map(|l| l.strip_prefix(&format!("{raw}\t")))
            .map(|r| r.split('\t').next().unwrap_or("").to_string())
    };
    let (mut found, mut total) = (0, 0);
    for &i in &visible {
        let o = &table.objects()[i as usize];
        let Some(class) = s200(&o.raw_name) else { continue };
        total += 1;
        let g = o.bbox.aabb();
        let hit = |d: &vlnbound_plugin_sdk::core::Detection| {
            let b = d.bbox.aabb();
            (0..3).all(|k| b.min[k] < g.max[k] && g.min[k] < b.max[k])
        };
        let hit = obs.detections.iter().any(|det| det.label == class && hit(det));
        found += usize::from(hit);
    }
    assert!(total >= 3 && found * 2 >= total, "found {found} of {total} visible objects: {:?}", obs.detections);
    // A detector knows no ground-truth ids.
    assert!(obs.detections.iter().all(|x| x.object_id.is_none()));
    // The disk cache holds the viewpoint, and a new instance reading it reports the same.
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
    let mut again = OnnxDetector::new(params).unwrap();
    assert_eq!(detect(&mut again, &input(&t, 0)), obs);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn objects_seen_again_at_the_next_time_node_merge_into_the_episode_map() {
    if !ort() {
        return;
    }
    let h = house();
    let (a, b) = (turn(&h, 0), turn(&h, 1));
    let mut d =
        OnnxDetector::new(DetectorParams { model: model("esam-mini-svmv-full"), ..DetectorParams::default() }).unwrap();
    let first = detect(&mut d, &input(&a, 0)).detections.len();
    assert_eq!(d.episode_objects(), first);
    let second = detect(&mut d, &input(&b, 1)).detections.len();
    // The second viewpoint sees some of the same objects: they join the map, not add to it.
    assert!(d.episode_objects() < first + second, "{} objects from {first} + {second}", d.episode_objects());
    // A new episode (t = 0) starts a new map.
    let fresh = detect(&mut d, &input(&b, 0)).detections.len();
    assert_eq!(d.episode_objects(), fresh);
    // Without time-node merging there is no map.
    let mut flat = OnnxDetector::new(DetectorParams {
        model: model("esam-mini-svmv-full"),
        merge_time_nodes: false,
        ..DetectorParams::default()
    })
    .unwrap();
    detect(&mut flat, &input(&b, 1));
    assert_eq!(flat.episode_objects(), 0);
}

#[test]
fn the_known_vocabularies_are_the_mappers_tables() {
    assert_eq!(
        vlnbound_onnx_detector::contract::KNOWN_VOCABULARIES,
        vlnbound_vocab_mapper::TABLE_VOCABULARIES,
        "a detector vocabulary must be one the vocab-mapper has a table for"
    );
}
