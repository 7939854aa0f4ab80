//! Every rejected file names the file and the item.

use vlnbound_perception_eval::{EvalOptions, GroundTruth, PerceptionEvalError, Predictions, evaluate};

const GT: &str = r#"{"classes": [{"id": 3, "name": "chair"}, {"id": 4, "name": "table"}],
  "scenes": [{"scene_id": "s1", "num_points": 3, "instance_ids": [3001, 3001, 0],
              "points": [[0,0,0],[1,1,1],[2,2,2]]}]}"#;

fn gt() -> GroundTruth {
    GroundTruth::from_json_str(GT, "gt.json").unwrap()
}

fn pred_file(instance: &str) -> String {
    format!(
        r#"{{"scenes": [{{"scene_id": "s1", "instances": [{{"label": "chair", "score": 0.5, "bbox": [0,0,0,1,1,1]}}, {instance}]}}]}}"#
    )
}

fn message(e: PerceptionEvalError) -> String {
    e.to_string()
}

fn assert_names(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "{msg:?} should contain {p:?}");
    }
}

fn pred_error(instance: &str) -> String {
    let text = pred_file(instance);
    match Predictions::from_json_str(&text, "preds.json") {
        Err(e) => message(e),
        Ok(p) => message(evaluate(&gt(), &p, &EvalOptions::default()).unwrap_err()),
    }
}

#[test]
fn gt_file_parses_and_evaluates() {
    let preds = Predictions::from_json_str(
        &pred_file(r#"{"label": "table", "score": 1, "bbox": [0,0,0,0,0,0], "mask": [0, 2]}"#),
        "p.json",
    )
    .unwrap();
    let report = evaluate(&gt(), &preds, &EvalOptions::default()).unwrap();
    assert_eq!(report.counts.predictions, 2);
}

#[test]
fn mask_index_out_of_range() {
    let msg = pred_error(r#"{"label": "chair", "score": 0.5, "bbox": [0,0,0,1,1,1], "mask": [1, 3]}"#);
    assert_names(
        &msg,
        &["preds.json", "scene \"s1\"", "prediction 1", "\"mask\"", "index 3 out of range for 3 points"],
    );
}

#[test]
fn unsorted_mask() {
    let msg = pred_error(r#"{"label": "chair", "score": 0.5, "bbox": [0,0,0,1,1,1], "mask": [2, 1]}"#);
    assert_names(&msg, &["preds.json", "prediction 1", "\"mask\"", "strictly increasing"]);
}

#[test]
fn non_finite_and_inverted_boxes() {
    // JSON cannot spell a non-finite number (serde_json rejects 1e999 with its position);
    // values built in memory are checked by evaluate.
    let msg = pred_error(r#"{"label": "chair", "score": 0.5, "bbox": [0,0,0,1e999,1,1]}"#);
    assert_names(&msg, &["preds.json", "number out of range", "line 1"]);
    let mut preds = Predictions::from_json_str(
        &pred_file(r#"{"label": "chair", "score": 0.5, "bbox": [0,0,0,1,1,1]}"#),
        "preds.json",
    )
    .unwrap();
    preds.scenes[0].instances[1].bbox[3] = f64::NAN;
    let msg = message(evaluate(&gt(), &preds, &EvalOptions::default()).unwrap_err());
    assert_names(&msg, &["preds.json", "scene \"s1\"", "prediction 1", "\"bbox\"", "non-finite"]);
    let msg = pred_error(r#"{"label": "chair", "score": 0.5, "bbox": [2,0,0,1,1,1]}"#);
    assert_names(&msg, &["preds.json", "prediction 1", "\"bbox\"", "min corner exceeds max corner"]);
}

#[test]
fn score_outside_unit_interval() {
    let msg = pred_error(r#"{"label": "chair", "score": 1.5, "bbox": [0,0,0,1,1,1]}"#);
    assert_names(&msg, &["preds.json", "scene \"s1\"", "prediction 1", "\"score\"", "outside [0, 1]"]);
}

#[test]
fn unknown_label() {
    let msg = pred_error(r#"{"label": "sofa", "score": 0.5, "bbox": [0,0,0,1,1,1]}"#);
    assert_names(&msg, &["preds.json", "prediction 1", "\"label\"", "unknown label \"sofa\"", "gt.json"]);
}

#[test]
fn unknown_field_names_the_field_and_file() {
    let msg = pred_error(r#"{"label": "chair", "score": 0.5, "bbox": [0,0,0,1,1,1], "colour": 1}"#);
    assert_names(&msg, &["preds.json", "unknown field `colour`", "line 1"]);
}

#[test]
fn duplicate_and_unknown_and_missing_scenes() {
    let dup = r#"{"scenes": [{"scene_id": "s1", "instances": []}, {"scene_id": "s1", "instances": []}]}"#;
    assert_names(
        &message(Predictions::from_json_str(dup, "preds.json").unwrap_err()),
        &["preds.json", "scene \"s1\"", "duplicate scene"],
    );
    let other =
        Predictions::from_json_str(r#"{"scenes": [{"scene_id": "s2", "instances": []}]}"#, "preds.json").unwrap();
    let msg = message(evaluate(&gt(), &other, &EvalOptions::default()).unwrap_err());
    assert_names(&msg, &["preds.json", "scene \"s2\"", "no such scene"]);
    let none = Predictions::from_json_str(r#"{"scenes": []}"#, "preds.json").unwrap();
    let msg = message(evaluate(&gt(), &none, &EvalOptions::default()).unwrap_err());
    assert_names(&msg, &["preds.json", "scene \"s1\"", "missing"]);
    let gt_dup = GT.replace(r#"}]}"#, r#"}, {"scene_id": "s1", "num_points": 0, "instance_ids": []}]}"#);
    let msg = message(GroundTruth::from_json_str(&gt_dup, "gt.json").unwrap_err());
    assert_names(&msg, &["gt.json", "scene \"s1\"", "duplicate scene"]);
}

#[test]
fn gt_length_mismatches_and_bad_classes() {
    let short = GT.replace("[3001, 3001, 0]", "[3001, 0]");
    let msg = message(GroundTruth::from_json_str(&short, "gt.json").unwrap_err());
    assert_names(&msg, &["gt.json", "scene \"s1\"", "\"instance_ids\" has 2 entries for 3 points"]);
    let points = GT.replace("[[0,0,0],[1,1,1],[2,2,2]]", "[[0,0,0]]");
    let msg = message(GroundTruth::from_json_str(&points, "gt.json").unwrap_err());
    assert_names(&msg, &["gt.json", "scene \"s1\"", "\"points\" has 1 entries for 3 points"]);
    let mut inf = gt();
    inf.scenes[0].points.as_mut().unwrap()[1][1] = f64::INFINITY;
    let preds = Predictions::from_json_str(r#"{"scenes": [{"scene_id": "s1", "instances": []}]}"#, "p.json").unwrap();
    let msg = message(evaluate(&inf, &preds, &EvalOptions::default()).unwrap_err());
    assert_names(&msg, &["gt.json", "scene \"s1\", point 1", "non-finite"]);
    let dup = GT.replace(r#""id": 4, "name": "table""#, r#""id": 3, "name": "table""#);
    let msg = message(GroundTruth::from_json_str(&dup, "gt.json").unwrap_err());
    assert_names(&msg, &["gt.json", "class 1 (\"table\")", "duplicate class id 3"]);
    let dup = GT.replace(r#""name": "table""#, r#""name": "chair""#);
    let msg = message(GroundTruth::from_json_str(&dup, "gt.json").unwrap_err());
    assert_names(&msg, &["gt.json", "class 1", "duplicate class name"]);
}

#[test]
fn unreadable_file_names_the_path() {
    let msg = message(GroundTruth::from_path(std::path::Path::new("/nonexistent/gt.json")).unwrap_err());
    assert_names(&msg, &["/nonexistent/gt.json"]);
}
