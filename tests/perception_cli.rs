//! `vlnbound perception eval` end to end: the printed table and the JSON report agree with the
//! library on generated scenes, and bad files are named with the item at fault.

use std::path::Path;
use std::process::Command;

use serde_json::{Value, json};
use vlnbound_perception_eval::{EvalOptions, GroundTruth, Predictions, evaluate};

/// Two scenes, two classes: 150-point instances laid out on a line, predictions that find
/// some of them (full, partial or displaced masks) plus one spurious detection.
fn write_case(dir: &Path) -> (std::path::PathBuf, std::path::PathBuf) {
    let mut scenes = Vec::new();
    let mut pred_scenes = Vec::new();
    for (s, shift) in [("scene_a", 0usize), ("scene_b", 40usize)] {
        let n_inst = 4;
        let per = 150;
        let mut ids = Vec::new();
        let mut points = Vec::new();
        for k in 0..n_inst {
            let class = if k % 2 == 0 { 3 } else { 4 };
            for j in 0..per {
                ids.push(1000 * class + k + 1);
                points.push(json!([
                    k as f64 * 2.0 + (j % 10) as f64 * 0.05,
                    (j / 10) as f64 * 0.05,
                    (j % 3) as f64 * 0.1
                ]));
            }
        }
        let mut instances = Vec::new();
        for k in 0..n_inst {
            let start = k * per;
            // Instance k: a mask covering all of it (k = 0), most of it, or shifted into the next.
            let take = match (k + shift / 40) % 3 {
                0 => (start..start + per).collect::<Vec<usize>>(),
                1 => (start..start + per * 2 / 3).collect(),
                _ => (start + per / 2..(start + per * 3 / 2).min(n_inst * per)).collect(),
            };
            let label = if k % 2 == 0 { "cabinet" } else { "bed" };
            let x0 = k as f64 * 2.0;
            instances.push(json!({
                "label": label, "score": 0.9 - 0.1 * k as f64,
                "bbox": [x0, 0.0, 0.0, x0 + 0.45, 0.7, 0.2], "mask": take,
            }));
        }
        instances.push(json!({"label": "bed", "score": 0.95, "bbox": [50.0, 50.0, 0.0, 51.0, 51.0, 1.0]}));
        scenes.push(json!({"scene_id": s, "num_points": n_inst * per, "instance_ids": ids, "points": points}));
        pred_scenes.push(json!({"scene_id": s, "instances": instances}));
    }
    let gt = json!({"classes": [{"id": 3, "name": "cabinet"}, {"id": 4, "name": "bed"}], "scenes": scenes});
    let preds = json!({"scenes": pred_scenes});
    let (g, p) = (dir.join("gt.json"), dir.join("preds.json"));
    std::fs::write(&g, gt.to_string()).unwrap();
    std::fs::write(&p, preds.to_string()).unwrap();
    (g, p)
}

fn vlnbound(args: &[&str]) -> std::process::Output {
    Command::new(vlnbound_testkit::vlnbound_bin!()).args(args).output().unwrap()
}

#[test]
fn report_matches_the_library() {
    let dir = vlnbound_testkit::TempDir::new("cli", "perception-eval");
    let (g, p) = write_case(&dir.0);
    let out_json = dir.0.join("report.json");
    let o = vlnbound(&[
        "perception",
        "eval",
        "--gt",
        &g.to_string_lossy(),
        "--preds",
        &p.to_string_lossy(),
        "--json",
        &out_json.to_string_lossy(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let printed = String::from_utf8_lossy(&o.stdout);
    let expected =
        evaluate(&GroundTruth::from_path(&g).unwrap(), &Predictions::from_path(&p).unwrap(), &EvalOptions::default())
            .unwrap();
    let written: Value = serde_json::from_slice(&std::fs::read(&out_json).unwrap()).unwrap();
    assert_eq!(written, serde_json::to_value(&expected).unwrap());
    let inst = expected.instance.as_ref().expect("masks given");
    let boxes = expected.boxes.as_ref().expect("points given");
    // Partial masks fail the strict thresholds, the spurious box costs box AP: neither is perfect.
    assert!(inst.ap > 0.0 && inst.ap < 1.0, "{inst:?}");
    assert!(boxes.ap25 > 0.0 && boxes.ap25 < 1.0, "{boxes:?}");
    let mean_row = format!("{:<24} {:>6} {:>6} {:>6}", "mean", pct(inst.ap), pct(inst.ap50), pct(inst.ap25));
    assert!(printed.contains(&mean_row), "{printed}\nmissing: {mean_row}");
    assert!(printed.contains(&format!("instance box IoU (unmatched GT counts 0): {}", pct(boxes.instance_iou))));
}

fn pct(v: f64) -> String {
    if v.is_nan() { "-".into() } else { format!("{:.1}", 100.0 * v) }
}

#[test]
fn a_bad_prediction_is_named() {
    let dir = vlnbound_testkit::TempDir::new("cli", "perception-eval-bad");
    let (g, p) = write_case(&dir.0);
    let text = std::fs::read_to_string(&p).unwrap().replacen("\"score\":0.95", "\"score\":1.5", 1);
    std::fs::write(&p, text).unwrap();
    let o = vlnbound(&["perception", "eval", "--gt", &g.to_string_lossy(), "--preds", &p.to_string_lossy()]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("preds.json") && err.contains("scene_a") && err.contains("score"), "{err}");
}
