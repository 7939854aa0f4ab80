//! `score_threshold`, `top_k`, the output order, and what a viewpoint or scan without a
//! recording gives under `missing = "empty"` and `"error"`.

mod replay_common;

use replay_common::*;
use serde_json::json;
use vlnbound_plugin_sdk::core::Perception;
use vlnbound_plugin_sdk::core::modules::ModuleErrorKind;
use vlnbound_testkit::TempDir;

fn det(viewpoint: &str, label: &str, score: f64) -> Det {
    Det {
        viewpoint: viewpoint.into(),
        label: label.into(),
        score,
        bbox: [0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
        instance: None,
    }
}

/// Five detections at `v1` (labels name their file position), none at the listed `v_empty`.
fn scene(tmp: &TempDir) {
    let dets =
        [det("v1", "a0", 0.1), det("v1", "a1", 0.5), det("v1", "a2", 0.7), det("v1", "a3", 0.9), det("v1", "a4", 0.5)];
    write_json(&tmp.0, "s", &json_recording(Some("scannet20"), &["v1", "v_empty"], &dets));
}

fn labels(tmp: &TempDir, params: serde_json::Value, viewpoint: &str) -> Vec<String> {
    let mut table = json!({"vocabulary": "scannet20"});
    table.as_object_mut().unwrap().extend(params.as_object().unwrap().clone());
    let obs = module(&tmp.0, table).observe(&input("s", viewpoint)).unwrap();
    assert_eq!(obs.vocabulary, "scannet20");
    obs.detections.into_iter().map(|d| d.label).collect()
}

#[test]
fn output_is_by_score_with_ties_in_file_order() {
    let tmp = TempDir::new("esam-replay", "order");
    scene(&tmp);
    assert_eq!(labels(&tmp, json!({}), "v1"), ["a3", "a2", "a1", "a4", "a0"]);
}

#[test]
fn score_threshold_keeps_scores_at_or_above_it() {
    let tmp = TempDir::new("esam-replay", "threshold");
    scene(&tmp);
    assert_eq!(labels(&tmp, json!({"score_threshold": 0.5}), "v1"), ["a3", "a2", "a1", "a4"]);
    // 0.7 is not exact in f32 (0.699999988): the file's 0.7 still passes a threshold of 0.7.
    assert_eq!(labels(&tmp, json!({"score_threshold": 0.7}), "v1"), ["a3", "a2"]);
    assert_eq!(labels(&tmp, json!({"score_threshold": 0.95}), "v1"), Vec::<String>::new());
    assert_eq!(labels(&tmp, json!({"score_threshold": 0.0}), "v1").len(), 5);
}

#[test]
fn top_k_keeps_the_highest_scores() {
    let tmp = TempDir::new("esam-replay", "topk");
    scene(&tmp);
    assert_eq!(labels(&tmp, json!({"top_k": 1}), "v1"), ["a3"]);
    assert_eq!(labels(&tmp, json!({"top_k": 3}), "v1"), ["a3", "a2", "a1"]);
    assert_eq!(labels(&tmp, json!({"top_k": 0}), "v1").len(), 5, "0 is no cap");
    assert_eq!(labels(&tmp, json!({"top_k": 50}), "v1").len(), 5);
    assert_eq!(labels(&tmp, json!({"top_k": 3, "score_threshold": 0.6}), "v1"), ["a3", "a2"]);
}

#[test]
fn filters_hold_on_random_recordings() {
    let tmp = TempDir::new("esam-replay", "random-filters");
    let vps = ["v0", "v1", "v2"];
    let dets = random_dets(21, &vps, 200, false);
    write_json(&tmp.0, "s", &json_recording(None, &vps, &dets));
    for (threshold, top_k) in [(0.0, 0), (0.25, 0), (0.5, 7), (0.9, 3), (0.0, 1), (1.0, 0)] {
        let mut m = module(&tmp.0, json!({"score_threshold": threshold, "top_k": top_k}));
        for vp in vps {
            let got = m.observe(&input("s", vp)).unwrap().detections;
            let mut passing: Vec<f32> =
                dets.iter().filter(|d| d.viewpoint == vp && d.score >= threshold).map(|d| d.score as f32).collect();
            passing.sort_by(|a, b| b.total_cmp(a));
            if top_k > 0 {
                passing.truncate(top_k);
            }
            let scores: Vec<f32> = got.iter().map(|d| d.score).collect();
            assert_eq!(scores, passing, "threshold {threshold} top_k {top_k} {vp}");
        }
    }
}

#[test]
fn a_viewpoint_without_a_record_is_empty_or_an_error() {
    let tmp = TempDir::new("esam-replay", "missing-vp");
    scene(&tmp);
    let file = tmp.0.join("s.json").display().to_string();
    assert!(labels(&tmp, json!({}), "v_other").is_empty());
    assert!(labels(&tmp, json!({"missing": "empty"}), "v_other").is_empty());
    // A viewpoint listed with no detections is recorded: empty under either policy.
    assert!(labels(&tmp, json!({"missing": "error"}), "v_empty").is_empty());
    let e = module(&tmp.0, json!({"missing": "error", "vocabulary": "scannet20"}))
        .observe(&input("s", "v_other"))
        .unwrap_err();
    assert_eq!(e.kind, ModuleErrorKind::Failed);
    assert!(e.message.contains("scan `s`, viewpoint `v_other`") && e.message.contains(&file), "{}", e.message);
    assert!(e.message.contains("has no entry for this viewpoint"), "{}", e.message);
}

#[test]
fn a_scan_without_a_file_is_empty_or_an_error() {
    let tmp = TempDir::new("esam-replay", "missing-scan");
    let obs = module(&tmp.0, json!({})).observe(&input("nowhere", "v1")).unwrap();
    assert!(obs.detections.is_empty());
    assert_eq!(obs.vocabulary, "scannet200", "the default vocabulary");
    let e = module(&tmp.0, json!({"missing": "error"})).observe(&input("nowhere", "v1")).unwrap_err();
    let (json_path, npz_path) = (tmp.0.join("nowhere.json"), tmp.0.join("nowhere.npz"));
    assert!(e.message.contains("scan `nowhere`, viewpoint `v1`"), "{}", e.message);
    assert!(e.message.contains(&json_path.display().to_string()), "{}", e.message);
    assert!(e.message.contains(&npz_path.display().to_string()), "{}", e.message);
}
