//! Agreement with mmdetection3d 1.4.0 itself on randomized cases.
//!
//! The cases are written to JSON, `scripts/reference/mmdet3d_ap.py` runs mmdet3d's own
//! `scannet_eval` and `indoor_eval` on them with `$VLNBOUND_PYTHON` (made by
//! `scripts/setup/python.sh`), and every AP must agree to 1e-9 (NaN equals NaN). Without
//! `VLNBOUND_PYTHON` the test prints a notice and passes, unless `VLNBOUND_REQUIRE_PYTHON=1`.

mod common;

use std::path::PathBuf;
use std::process::Command;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};
use vlnbound_perception_eval::{EvalOptions, PerceptionReport, evaluate, overlap_thresholds};

const CASES: usize = 400;
const TOLERANCE: f64 = 1e-9;

fn python() -> Option<PathBuf> {
    vlnbound_testkit::python("the mmdet3d reference comparison")
}

/// Running totals: largest difference, values compared, values strictly between 0 and 1.
#[derive(Default)]
struct Stats {
    max_diff: f64,
    compared: usize,
    fractional: usize,
}

/// Compares two values, NaN (null on the Python side) equal to NaN.
fn check(what: &str, ours: f64, theirs: &Value, stats: &mut Stats) {
    let theirs = theirs.as_f64().unwrap_or(f64::NAN);
    assert_eq!(ours.is_nan(), theirs.is_nan(), "{what}: ours {ours}, mmdet3d {theirs}");
    if !ours.is_nan() {
        let d = (ours - theirs).abs();
        assert!(d <= TOLERANCE, "{what}: ours {ours}, mmdet3d {theirs}");
        stats.max_diff = stats.max_diff.max(d);
        stats.fractional += usize::from(ours > 0.0 && ours < 1.0);
    }
    stats.compared += 1;
}

fn compare(case: usize, report: &PerceptionReport, agnostic: bool, theirs: &Value, stats: &mut Stats) {
    let inst = report.instance.as_ref().expect("every case has masked predictions");
    let key = if agnostic { "instance_agnostic" } else { "instance" };
    let ref_inst = &theirs[key];
    for (ours, name) in [(inst.ap, "ap"), (inst.ap50, "ap50"), (inst.ap25, "ap25")] {
        check(&format!("case {case} {key} {name}"), ours, &ref_inst[name], stats);
    }
    for c in &inst.classes {
        let row = &ref_inst["classes"][&c.name];
        assert!(row.is_object(), "case {case} {key}: mmdet3d has no class {}", c.name);
        for (ours, name) in [(c.ap, "ap"), (c.ap50, "ap50"), (c.ap25, "ap25")] {
            check(&format!("case {case} {key} class {} {name}", c.name), ours, &row[name], stats);
        }
    }
    let key = if agnostic { "box_agnostic" } else { "box" };
    let boxes = report.boxes.as_ref().expect("every case has points");
    let ref_box = theirs[key].as_object().expect("box results");
    check(&format!("case {case} {key} mAP_0.25"), boxes.ap25, &ref_box["mAP_0.25"], stats);
    check(&format!("case {case} {key} mAP_0.50"), boxes.ap50, &ref_box["mAP_0.50"], stats);
    assert_eq!(ref_box.len(), 2 + 2 * boxes.classes.len(), "case {case} {key}: class sets differ: {ref_box:?}");
    for c in &boxes.classes {
        check(&format!("case {case} {key} {} AP25", c.name), c.ap25, &ref_box[&format!("{}_AP_0.25", c.name)], stats);
        check(&format!("case {case} {key} {} AP50", c.name), c.ap50, &ref_box[&format!("{}_AP_0.50", c.name)], stats);
    }
}

#[test]
fn agrees_with_mmdet3d_on_randomized_cases() {
    let Some(python) = python() else { return };
    let driver = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scripts/reference/mmdet3d_ap.py");
    let dir = vlnbound_testkit::TempDir::new("perception-eval", "mmdet3d-reference");
    let mut rng = ChaCha8Rng::seed_from_u64(20240108);
    let mut cases = Vec::new();
    let mut reports = Vec::new();
    for _ in 0..CASES {
        let min_region_size = if rng.random_bool(0.8) { 100 } else { rng.random_range(20..150) };
        let case = common::random_case(&mut rng, min_region_size);
        let options = |class_agnostic| EvalOptions { class_agnostic, min_region_size };
        let per_class = evaluate(&case.gt, &case.preds, &options(false)).unwrap();
        let agnostic = evaluate(&case.gt, &case.preds, &options(true)).unwrap();
        cases.push(case.reference_json(min_region_size));
        reports.push((per_class, agnostic));
    }
    let input = dir.0.join("cases.json");
    let output = dir.0.join("results.json");
    std::fs::write(&input, serde_json::to_vec(&json!({ "cases": cases })).unwrap()).unwrap();
    let status = Command::new(&python).arg(&driver).arg(&input).arg(&output).status().unwrap();
    assert!(status.success(), "{} {} failed: {status}", python.display(), driver.display());
    let results: Value = serde_json::from_slice(&std::fs::read(&output).unwrap()).unwrap();

    let overlaps: Vec<f64> = results["overlaps"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert_eq!(overlaps, overlap_thresholds().to_vec(), "thresholds must match bit for bit");
    let mut stats = Stats::default();
    let mut nan_classes = 0;
    for (i, (per_class, agnostic)) in reports.iter().enumerate() {
        let theirs = &results["results"][i];
        compare(i, per_class, false, theirs, &mut stats);
        compare(i, agnostic, true, theirs, &mut stats);
        nan_classes += per_class.instance.as_ref().map_or(0, |r| r.classes.iter().filter(|c| c.ap.is_nan()).count());
    }
    assert!(nan_classes > 0, "the generator should produce classes without GT");
    eprintln!(
        "mmdet3d reference: {CASES} cases (x2 modes), numpy {}: {} values compared ({} strictly between 0 and 1), \
         max |ours - mmdet3d| = {:e}, {nan_classes} NaN instance classes",
        results["numpy"], stats.compared, stats.fractional, stats.max_diff
    );
}
