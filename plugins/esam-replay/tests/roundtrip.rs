//! Both formats end to end: random recordings written as JSON and as NPZ (stored and deflated,
//! float64 and float32 boxes) replay the same detections, equal to what was written.

mod replay_common;

use replay_common::*;
use serde_json::json;
use vlnbound_plugin_sdk::core::{Detection, Perception};
use vlnbound_plugin_sdk::nalgebra::{Point3, Rotation3, Vector3};
use vlnbound_testkit::TempDir;

const VIEWPOINTS: [&str; 4] = ["vp_a", "vp_b", "vp_c", "vp_listed_empty"];
// Detections fall on the first three only, so the fourth is recorded with nothing in it.
const USED: [&str; 3] = ["vp_a", "vp_b", "vp_c"];

/// Each detection as (label, score, box centre, box size, object id).
type Summary = Vec<(String, f32, Point3<f64>, Vector3<f64>, Option<String>)>;

/// What replaying `dets` at `viewpoint` must give: highest score first, ties in file order.
fn expected(dets: &[Det], viewpoint: &str) -> Summary {
    let mut at: Vec<&Det> = dets.iter().filter(|d| d.viewpoint == viewpoint).collect();
    at.sort_by(|a, b| b.score.total_cmp(&a.score));
    at.iter()
        .map(|d| {
            let b = d.bbox;
            let center = Point3::new((b[0] + b[3]) / 2.0, (b[1] + b[4]) / 2.0, (b[2] + b[5]) / 2.0);
            let size = Vector3::new(b[3] - b[0], b[4] - b[1], b[5] - b[2]);
            (d.label.clone(), d.score as f32, center, size, d.instance.map(|i| i.to_string()))
        })
        .collect()
}

fn summary(d: &[Detection]) -> Summary {
    d.iter().map(|d| (d.label.clone(), d.score, d.bbox.center, d.bbox.size, d.object_id.clone())).collect()
}

#[test]
fn json_and_npz_recordings_replay_the_same_detections() {
    let tmp = TempDir::new("esam-replay", "roundtrip");
    for (seed, n, instances) in [(1, 40, true), (2, 40, false), (3, 1, true), (4, 0, false), (5, 300, true)] {
        let dets = random_dets(seed, &USED, n, instances);
        let json_dir = tmp.0.join(format!("json{seed}"));
        let npz_dir = tmp.0.join(format!("npz{seed}"));
        std::fs::create_dir_all(&json_dir).unwrap();
        std::fs::create_dir_all(&npz_dir).unwrap();
        write_json(&json_dir, "scanA", &json_recording(Some("scannet200"), &VIEWPOINTS, &dets));
        let (arrays, sidecar) = npz_recording(&VIEWPOINTS, &dets, NpzStyle { compressed: false, f32_boxes: false });
        write_npz(&npz_dir, "scanA", &arrays, &sidecar, seed % 2 == 0);
        let (mut from_json, mut from_npz) = (module(&json_dir, json!({})), module(&npz_dir, json!({})));
        let mut total = 0;
        for vp in VIEWPOINTS {
            let a = from_json.observe(&input_seeing_ids("scanA", vp)).unwrap();
            let b = from_npz.observe(&input_seeing_ids("scanA", vp)).unwrap();
            assert_eq!(a, b, "seed {seed} {vp}");
            assert_eq!(a.vocabulary, "scannet200");
            assert_eq!(summary(&a.detections), expected(&dets, vp), "seed {seed} {vp}");
            assert!(a.detections.iter().all(|d| d.achieved_iou.is_none() && d.bbox.validate().is_ok()));
            assert!(a.detections.iter().all(|d| d.bbox.rotation == Rotation3::identity()), "axis-aligned");
            total += a.detections.len();
        }
        assert_eq!(total, n, "seed {seed}: every detection is replayed once");
    }
}

#[test]
fn float32_boxes_replay_their_float32_values() {
    let tmp = TempDir::new("esam-replay", "f32");
    let dets = random_dets(9, &USED, 60, true);
    let (arrays, sidecar) = npz_recording(&VIEWPOINTS, &dets, NpzStyle { compressed: true, f32_boxes: true });
    write_npz(&tmp.0, "s", &arrays, &sidecar, true);
    // The JSON twin holds the float32 values, widened exactly.
    let widened: Vec<Det> =
        dets.iter().map(|d| Det { bbox: d.bbox.map(|v| f64::from(v as f32)), ..d.clone() }).collect();
    let twin = tmp.0.join("twin");
    std::fs::create_dir_all(&twin).unwrap();
    write_json(&twin, "s", &json_recording(None, &VIEWPOINTS, &widened));
    let (mut npz, mut json) = (module(&tmp.0, json!({})), module(&twin, json!({})));
    for vp in VIEWPOINTS {
        let a = npz.observe(&input_seeing_ids("s", vp)).unwrap();
        assert_eq!(a, json.observe(&input_seeing_ids("s", vp)).unwrap(), "{vp}");
        assert_eq!(summary(&a.detections), expected(&widened, vp));
        // And they differ from the float64 originals somewhere: the test can tell them apart.
        if vp == "vp_a" {
            assert_ne!(summary(&a.detections), expected(&dets, vp));
        }
    }
}

#[test]
fn a_scan_is_parsed_once_and_kept() {
    let tmp = TempDir::new("esam-replay", "cache");
    let dets = random_dets(11, &USED, 20, false);
    let path = write_json(&tmp.0, "s", &json_recording(None, &VIEWPOINTS, &dets));
    let mut m = module(&tmp.0, json!({}));
    let first: Vec<_> = VIEWPOINTS.iter().map(|vp| m.observe(&input("s", vp)).unwrap()).collect();
    // Replacing the file changes nothing for this instance: it parsed the file once.
    std::fs::write(&path, b"not json").unwrap();
    let again: Vec<_> = VIEWPOINTS.iter().map(|vp| m.observe(&input("s", vp)).unwrap()).collect();
    assert_eq!(first, again);
    // A new instance reads the new content, and a failure is kept too (same message each call).
    let mut fresh = module(&tmp.0, json!({}));
    let e1 = fresh.observe(&input("s", "vp_a")).unwrap_err();
    std::fs::write(&path, serde_json::to_vec(&json_recording(None, &VIEWPOINTS, &dets)).unwrap()).unwrap();
    let e2 = fresh.observe(&input("s", "vp_b")).unwrap_err();
    assert_eq!(e1, e2);
    assert!(e1.message.contains(&path.display().to_string()), "{}", e1.message);
}
