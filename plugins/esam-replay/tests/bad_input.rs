//! Bad recordings, one test per kind: each fails the call with a message naming the file and
//! the item (the array and row, or the viewpoint and detection index).

mod replay_common;

use replay_common::*;
use serde_json::{Value, json};
use vlnbound_esam_replay::npy::NpyArray;
use vlnbound_plugin_sdk::core::Perception;
use vlnbound_plugin_sdk::core::modules::ModuleErrorKind;
use vlnbound_testkit::TempDir;

const VPS: [&str; 2] = ["v0", "v1"];

fn good_dets() -> Vec<Det> {
    random_dets(5, &VPS, 6, true)
}

/// The message of the call at `v0` of scan `s` in `dir`.
fn failure(dir: &std::path::Path, params: Value) -> String {
    let e = module(dir, params).observe(&input("s", "v0")).unwrap_err();
    assert_eq!(e.kind, ModuleErrorKind::Failed, "{}", e.message);
    e.message
}

fn assert_names(message: &str, parts: &[&str]) {
    for p in parts {
        assert!(message.contains(p), "expected {p:?} in: {message}");
    }
}

/// Writes the good recording as NPZ with array `name` replaced by `replacement` (or removed).
fn npz_with(name: &str, replacement: Option<NpyArray>) -> (TempDir, String) {
    // Tests run in parallel in one process: every call gets its own directory.
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = TempDir::new("esam-replay", &format!("bad-{name}-{k}"));
    let (mut arrays, sidecar) = npz_recording(&VPS, &good_dets(), NpzStyle { compressed: false, f32_boxes: false });
    arrays.retain(|(n, _)| *n != name);
    if let Some(a) = replacement {
        arrays.push((leak(name), a));
    }
    let path = write_npz(&tmp.0, "s", &arrays, &sidecar, false);
    (tmp, path.display().to_string())
}

fn leak(s: &str) -> &'static str {
    Box::leak(s.to_string().into_boxed_str())
}

fn good_boxes() -> Vec<f64> {
    good_dets().iter().flat_map(|d| d.bbox).collect()
}

#[test]
fn a_corrupt_archive_is_named() {
    let tmp = TempDir::new("esam-replay", "corrupt-zip");
    let (arrays, sidecar) = npz_recording(&VPS, &good_dets(), NpzStyle { compressed: true, f32_boxes: false });
    let path = write_npz(&tmp.0, "s", &arrays, &sidecar, true);
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    assert_names(&failure(&tmp.0, json!({})), &[&path.display().to_string(), "zip archive", "not a readable .npz"]);
}

#[test]
fn a_damaged_entry_is_named() {
    let tmp = TempDir::new("esam-replay", "crc");
    let (arrays, sidecar) = npz_recording(&VPS, &good_dets(), NpzStyle { compressed: false, f32_boxes: false });
    let path = write_npz(&tmp.0, "s", &arrays, &sidecar, false);
    // Flip a byte of the stored scores (their zip CRC no longer matches).
    let mut bytes = std::fs::read(&path).unwrap();
    let scores: Vec<u8> = good_dets().iter().flat_map(|d| (d.score as f32).to_le_bytes()).collect();
    let at = bytes.windows(scores.len()).position(|w| w == scores.as_slice()).unwrap();
    bytes[at] ^= 0x55;
    std::fs::write(&path, &bytes).unwrap();
    assert_names(&failure(&tmp.0, json!({})), &[&path.display().to_string(), "array `scores`", "cannot extract"]);
}

#[test]
fn an_entry_that_is_not_npy_is_named() {
    let tmp = TempDir::new("esam-replay", "not-npy");
    let (arrays, sidecar) = npz_recording(&VPS, &good_dets(), NpzStyle { compressed: false, f32_boxes: false });
    let path = write_npz(&tmp.0, "s", &arrays, &sidecar, false);
    let mut bytes = std::fs::read(&path).unwrap();
    // The third entry (`labels.npy`) loses its magic; the CRC is fixed up by rewriting the zip.
    let mut entries: Vec<(&str, Vec<u8>)> = arrays.iter().map(|(n, a)| (*n, a.to_bytes())).collect();
    entries[2].1[1] = b'X';
    bytes.clear();
    let mut w = zip::ZipWriter::new(std::io::Cursor::new(bytes));
    for (n, b) in entries {
        w.start_file(format!("{n}.npy"), zip::write::SimpleFileOptions::default()).unwrap();
        std::io::Write::write_all(&mut w, &b).unwrap();
    }
    std::fs::write(&path, w.finish().unwrap().into_inner()).unwrap();
    assert_names(&failure(&tmp.0, json!({})), &[&path.display().to_string(), "array `labels`", "not a .npy array"]);
}

#[test]
fn ill_formed_json_is_named_with_line_and_column() {
    let tmp = TempDir::new("esam-replay", "bad-json");
    let path = tmp.0.join("s.json");
    std::fs::write(&path, "{\"format\": \"vlnbound-detections/1\",\n \"viewpoints\": {\"v0\": [{\"label\": 3}]}}")
        .unwrap();
    let m = failure(&tmp.0, json!({}));
    assert_names(&m, &[&path.display().to_string(), "viewpoints.v0[0].label", "line 2 column"]);
}

#[test]
fn a_wrong_shape_is_named() {
    let (tmp, path) = npz_with("pred_bbox", Some(f64s(vec![6, 5], vec![0.0; 30])));
    assert_names(&failure(&tmp.0, json!({})), &[&path, "array `pred_bbox`", "shape [6, 5], expected [6, 6]"]);
    let (tmp, path) = npz_with("scores", Some(f32s(vec![6, 1], vec![0.5; 6])));
    assert_names(&failure(&tmp.0, json!({})), &[&path, "array `scores`", "shape [6, 1], expected [6]"]);
    let (tmp, path) = npz_with("viewpoint", Some(i64s(vec![3, 2], vec![0; 6])));
    assert_names(&failure(&tmp.0, json!({})), &[&path, "array `viewpoint`", "expected [N]"]);
}

#[test]
fn a_wrong_dtype_is_named() {
    let (tmp, path) = npz_with("labels", Some(f64s(vec![6], vec![0.0; 6])));
    assert_names(&failure(&tmp.0, json!({})), &[&path, "array `labels`", "dtype <f8, expected an integer dtype"]);
    let (tmp, path) = npz_with("pred_bbox", Some(i64s(vec![6, 6], vec![0; 36])));
    assert_names(&failure(&tmp.0, json!({})), &[&path, "array `pred_bbox`", "dtype <i8, expected a float dtype"]);
}

#[test]
fn a_missing_array_is_named() {
    let (tmp, path) = npz_with("scores", None);
    let m = failure(&tmp.0, json!({}));
    assert_names(&m, &[&path, "array `scores`", "missing", "viewpoint, pred_bbox, labels, instance"]);
}

#[test]
fn a_reversed_box_is_named() {
    let mut boxes = good_boxes();
    boxes[6 * 4 + 2] = boxes[6 * 4 + 5] + 0.25; // row 4: z1 above z2
    let (tmp, path) = npz_with("pred_bbox", Some(f64s(vec![6, 6], boxes)));
    assert_names(&failure(&tmp.0, json!({})), &[&path, "array `pred_bbox` row 4", "bbox z2", "< z1"]);
    let tmp = TempDir::new("esam-replay", "reversed-json");
    let mut dets = good_dets();
    dets.iter_mut().for_each(|d| d.viewpoint = "v1".into());
    dets[1].bbox[0] = dets[1].bbox[3] + 1.0;
    let path = write_json(&tmp.0, "s", &json_recording(None, &VPS, &dets));
    let m = failure(&tmp.0, json!({}));
    assert_names(&m, &[&path.display().to_string(), "viewpoint `v1` detection #1", "bbox x2", "< x1"]);
}

#[test]
fn an_index_out_of_range_is_named() {
    let (tmp, path) = npz_with("viewpoint", Some(i64s(vec![6], vec![0, 1, 0, 2, 1, 0])));
    let m = failure(&tmp.0, json!({}));
    assert_names(&m, &[&path, "array `viewpoint` row 3", "index 2 outside the sidecar's 2 `viewpoints`"]);
    let (tmp, path) = npz_with("labels", Some(i64s(vec![6], vec![0, 1, 0, 1, -1, 0])));
    assert_names(&failure(&tmp.0, json!({})), &[&path, "array `labels` row 4", "index -1 outside the sidecar's 6"]);
    let (tmp, path) = npz_with("labels", Some(i64s(vec![6], vec![6, 1, 0, 1, 1, 0])));
    assert_names(&failure(&tmp.0, json!({})), &[&path, "array `labels` row 0", "index 6 outside"]);
}

#[test]
fn nan_is_named() {
    let mut boxes = good_boxes();
    boxes[6 * 2 + 3] = f64::NAN;
    let (tmp, path) = npz_with("pred_bbox", Some(f64s(vec![6, 6], boxes)));
    assert_names(&failure(&tmp.0, json!({})), &[&path, "array `pred_bbox` row 2", "bbox value #3 is NaN"]);
    let mut scores: Vec<f32> = good_dets().iter().map(|d| d.score as f32).collect();
    scores[5] = f32::NAN;
    let (tmp, path) = npz_with("scores", Some(f32s(vec![6], scores)));
    assert_names(&failure(&tmp.0, json!({})), &[&path, "array `scores` row 5", "score NaN is not in [0, 1]"]);
    // Python's json.dump writes NaN unless told not to; JSON has no such number.
    let tmp = TempDir::new("esam-replay", "nan-json");
    let path = tmp.0.join("s.json");
    let text = r#"{"format": "vlnbound-detections/1", "viewpoints": {"v0": [{"label": "a", "score": NaN, "bbox": [0,0,0,1,1,1]}]}}"#;
    std::fs::write(&path, text).unwrap();
    assert_names(&failure(&tmp.0, json!({})), &[&path.display().to_string(), "viewpoints.v0[0].score"]);
}

#[test]
fn a_score_outside_zero_one_is_named() {
    let tmp = TempDir::new("esam-replay", "score-range");
    let mut dets = good_dets();
    dets.iter_mut().for_each(|d| d.viewpoint = "v0".into());
    dets[3].score = 1.5;
    let path = write_json(&tmp.0, "s", &json_recording(None, &VPS, &dets));
    let m = failure(&tmp.0, json!({}));
    assert_names(&m, &[&path.display().to_string(), "viewpoint `v0` detection #3", "score 1.5 is not in [0, 1]"]);
}

#[test]
fn a_missing_or_bad_sidecar_is_named() {
    let (tmp, path) = npz_with("labels", Some(i64s(vec![6], vec![0; 6])));
    let sidecar = format!("{path}.json");
    std::fs::remove_file(&sidecar).unwrap();
    assert_names(&failure(&tmp.0, json!({})), &[&path, "sidecar", &sidecar, "do not exist"]);
    let cases = [
        (
            json!({"format": "vlnbound-detections/1", "viewpoints": VPS, "classes": CLASSES, "colour": 1}),
            "unknown field `colour`",
        ),
        (json!({"format": "vlnbound-detections/1", "viewpoints": VPS}), "missing field `classes`"),
        (
            json!({"format": "vlnbound-detections/1", "viewpoints": ["v0", "v0"], "classes": CLASSES}),
            "viewpoints[1]: `v0` is listed twice",
        ),
        (json!({"format": "detections", "viewpoints": VPS, "classes": CLASSES}), "format `detections` is not"),
        (
            json!({"format": "vlnbound-detections/1", "viewpoints": [1, 2], "classes": CLASSES}),
            "viewpoints[0]: invalid type",
        ),
    ];
    for (doc, expected) in cases {
        std::fs::write(&sidecar, serde_json::to_vec(&doc).unwrap()).unwrap();
        assert_names(&failure(&tmp.0, json!({})), &[&sidecar, expected]);
    }
}

#[test]
fn a_vocabulary_mismatch_is_named() {
    let tmp = TempDir::new("esam-replay", "vocab");
    let path = write_json(&tmp.0, "s", &json_recording(Some("nyu40"), &VPS, &good_dets()));
    let m = failure(&tmp.0, json!({"vocabulary": "scannet200"}));
    assert_names(&m, &[&path.display().to_string(), "vocabulary `nyu40`", "`scannet200`"]);
    assert!(module(&tmp.0, json!({"vocabulary": "NYU40"})).observe(&input("s", "v0")).is_ok());
    let npz = tmp.0.join("n");
    std::fs::create_dir_all(&npz).unwrap();
    let (arrays, mut sidecar) = npz_recording(&VPS, &good_dets(), NpzStyle { compressed: false, f32_boxes: false });
    sidecar["vocabulary"] = json!("scannet20");
    let path = write_npz(&npz, "s", &arrays, &sidecar, false);
    let m = failure(&npz, json!({}));
    assert_names(&m, &[&path.display().to_string(), "vocabulary `scannet20`", "`scannet200`"]);
}

#[test]
fn two_formats_for_one_scan_are_refused() {
    let tmp = TempDir::new("esam-replay", "both");
    write_json(&tmp.0, "s", &json_recording(None, &VPS, &good_dets()));
    let (arrays, sidecar) = npz_recording(&VPS, &good_dets(), NpzStyle { compressed: false, f32_boxes: false });
    write_npz(&tmp.0, "s", &arrays, &sidecar, false);
    assert_names(&failure(&tmp.0, json!({})), &["scan `s`", "s.json", "s.npz", "keep one"]);
}

#[test]
fn a_scan_id_that_is_a_path_is_refused() {
    let tmp = TempDir::new("esam-replay", "path-scan");
    for scan in ["../s", "a/b", "..", ""] {
        let e = module(&tmp.0, json!({})).observe(&input(scan, "v0")).unwrap_err();
        assert_eq!(e.kind, ModuleErrorKind::Incompatible);
        assert!(e.message.contains(&format!("scan `{scan}`")), "{}", e.message);
    }
}
