//! `scripts/esam/convert_esam_output.py` end to end: ESAM-style per-scene files (written here,
//! and by numpy itself) and a scene mapping go in, a JSON recording comes out, and the plugin
//! replays exactly the boxes, labels and scores that went in. Needs `VLNBOUND_PYTHON` (a Python
//! with numpy); skipped with a notice without it, unless `VLNBOUND_REQUIRE_PYTHON=1`.

mod replay_common;

use std::path::{Path, PathBuf};
use std::process::Command;

use replay_common::*;
use serde_json::{Value, json};
use vlnbound_esam_replay::npy::NpyArray;
use vlnbound_plugin_sdk::core::{Detection, Perception};
use vlnbound_testkit::TempDir;

fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/esam/convert_esam_output.py")
}

/// Runs the converter; `Ok(stderr)` on success, `Err(stderr)` on failure.
fn convert(python: &Path, args: &[&str]) -> Result<String, String> {
    let out = Command::new(python).arg(script()).args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    if out.status.success() { Ok(stderr) } else { Err(stderr) }
}

fn write_scene(dir: &Path, scene: &str, arrays: &[(&str, NpyArray)]) {
    // Some stored (np.savez), some deflated (np.savez_compressed).
    std::fs::write(dir.join(format!("{scene}.npz")), npz_bytes(arrays, scene.contains("0001"))).unwrap();
}

/// Each detection as (label, score, min corner, max corner, object id), in replay order.
type Summary = Vec<(String, f32, [f64; 3], [f64; 3], Option<String>)>;

fn summary(d: &[Detection]) -> Summary {
    let corners = |d: &Detection| {
        let a = d.bbox.aabb();
        ([a.min.x, a.min.y, a.min.z], [a.max.x, a.max.y, a.max.z])
    };
    d.iter().map(|d| (d.label.clone(), d.score, corners(d).0, corners(d).1, d.object_id.clone())).collect()
}

fn sorted(mut s: Summary) -> Summary {
    s.sort_by(|a, b| b.1.total_cmp(&a.1));
    s
}

fn close(a: &Summary, b: &Summary) -> bool {
    let near = |x: &[f64; 3], y: &[f64; 3]| x.iter().zip(y).all(|(p, q)| (p - q).abs() < 1e-9);
    a.len() == b.len()
        && a.iter().zip(b).all(|(p, q)| p.0 == q.0 && p.1 == q.1 && near(&p.2, &q.2) && near(&p.3, &q.3) && p.4 == q.4)
}

const CLASSES_FILE: [&str; 4] = ["armchair", "coffee table", "door", "kitchen cabinet"];

#[test]
fn esam_scenes_become_a_recording_the_plugin_replays() {
    let Some(python) = python("the converter test") else { return };
    let tmp = TempDir::new("esam-replay", "converter");
    let (scenes, out) = (tmp.0.join("scenes"), tmp.0.join("out"));
    std::fs::create_dir_all(&scenes).unwrap();
    // ESAM's own layout: (N, 6) float32 corners, instance_scores, instance_labels, ids.
    let c0: Vec<f32> =
        vec![0.0, 0.0, 0.0, 1.0, 0.5, 0.8, 2.0, 1.0, 0.0, 2.5, 1.25, 2.0, -1.0, -1.0, 0.5, -0.5, 0.0, 1.5];
    write_scene(
        &scenes,
        "scene0000_00",
        &[
            ("pred_bbox", f32s(vec![3, 6], c0.clone())),
            ("instance_scores", f32s(vec![3], vec![0.25, 0.875, 0.5])),
            ("instance_labels", i64s(vec![3], vec![0, 2, 3])),
            ("instance", i64s(vec![3], vec![11, 12, 13])),
        ],
    );
    // mmdet3d's names and (N, 7) bottom-centre boxes with zero yaw.
    write_scene(
        &scenes,
        "scene0001_00",
        &[
            (
                "pred_bbox",
                f64s(vec![2, 7], vec![1.0, 2.0, 0.0, 0.5, 1.0, 2.0, 0.0, -3.0, 0.0, 0.0, 1.0, 2.0, 1.0, 0.0]),
            ),
            ("scores", f64s(vec![2], vec![0.625, 1.0])),
            ("labels", i64s(vec![2], vec![1, 1])),
        ],
    );
    write_scene(
        &scenes,
        "scene0002_00",
        &[
            ("pred_bbox", f64s(vec![0, 6], vec![])),
            ("instance_scores", f32s(vec![0], vec![])),
            ("instance_labels", i64s(vec![0], vec![])),
        ],
    );
    write_scene(&scenes, "unmapped", &[("pred_bbox", f64s(vec![0, 6], vec![]))]);
    // Two scenes share vp1 of scanA; a copy of the first scene is scanB's vp9.
    let csv = "scene,scan,viewpoint\nscene0000_00,scanA,vp1\nscene0001_00,scanA,vp1\nscene0002_00,scanA,vp_empty\n\
               scene0000_00_b,scanB,vp9\n";
    let (map, classes) = (tmp.0.join("map.csv"), tmp.0.join("classes.txt"));
    std::fs::write(&map, csv).unwrap();
    std::fs::copy(scenes.join("scene0000_00.npz"), scenes.join("scene0000_00_b.npz")).unwrap();
    std::fs::write(&classes, CLASSES_FILE.join("\n")).unwrap();
    let args = [
        "--scenes",
        scenes.to_str().unwrap(),
        "--mapping",
        map.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--classes",
        classes.to_str().unwrap(),
        "--box-origin",
        "bottom",
        "--source",
        "ESAM-E test",
    ];
    let note = convert(&python, &args).unwrap_or_else(|e| panic!("{e}"));
    assert!(note.contains("wrote 2 scans, 8 detections"), "{note}");
    let doc: Value = serde_json::from_slice(&std::fs::read(out.join("scanA.json")).unwrap()).unwrap();
    assert_eq!(
        (doc["format"].as_str(), doc["vocabulary"].as_str()),
        (Some("vlnbound-detections/1"), Some("scannet200"))
    );
    assert_eq!(doc["source"], json!("ESAM-E test"));
    let keys: Vec<&String> = doc["viewpoints"].as_object().unwrap().keys().collect();
    assert_eq!(keys, ["vp1", "vp_empty"]);

    let corner = |v: &[f32], i: usize, k: usize| f64::from(v[6 * i + k]);
    let scene0: Summary = (0..3)
        .map(|i| {
            let (label, score, id) =
                [("armchair", 0.25, "11"), ("door", 0.875, "12"), ("kitchen cabinet", 0.5, "13")][i];
            let min = [corner(&c0, i, 0), corner(&c0, i, 1), corner(&c0, i, 2)];
            let max = [corner(&c0, i, 3), corner(&c0, i, 4), corner(&c0, i, 5)];
            (label.to_string(), score, min, max, Some(id.to_string()))
        })
        .collect();
    // Bottom-centre (x, y, z) with sizes (dx, dy, dz): z runs from z to z + dz.
    let scene1: Summary = vec![
        ("coffee table".into(), 0.625, [0.75, 1.5, 0.0], [1.25, 2.5, 2.0], None),
        ("coffee table".into(), 1.0, [-3.5, -1.0, 0.0], [-2.5, 1.0, 1.0], None),
    ];
    let mut m = module(&out, json!({"missing": "error"}));
    // The converted instance ids name the viewpoint's objects here, so they pass on.
    let vp1 = summary(&m.observe(&input_with_objects("scanA", "vp1", &["11", "12", "13"])).unwrap().detections);
    assert!(close(&vp1, &sorted([scene0.clone(), scene1].concat())), "{vp1:?}");
    assert!(m.observe(&input("scanA", "vp_empty")).unwrap().detections.is_empty());
    let vp9 = summary(&m.observe(&input_with_objects("scanB", "vp9", &["11", "12", "13"])).unwrap().detections);
    assert!(close(&vp9, &sorted(scene0)), "{vp9:?}");
}

#[test]
fn habitat_frames_and_rotated_boxes_are_mapped_to_matterport() {
    let Some(python) = python("the converter test") else { return };
    let tmp = TempDir::new("esam-replay", "converter-frames");
    let yaw = std::f64::consts::FRAC_PI_2;
    // Centre (1, 2, 3), sizes (4, 2, 1), turned a quarter: x and y extents swap.
    write_scene(
        &tmp.0,
        "s",
        &[
            ("pred_bbox", f64s(vec![1, 7], vec![1.0, 2.0, 3.0, 4.0, 2.0, 1.0, yaw])),
            ("scores", f64s(vec![1], vec![0.5])),
            ("labels", i64s(vec![1], vec![0])),
        ],
    );
    let (map, out) = (tmp.0.join("map.csv"), tmp.0.join("out"));
    std::fs::write(&map, "scene,scan,viewpoint\ns,scan,vp\n").unwrap();
    let base = [
        "--scenes",
        tmp.0.to_str().unwrap(),
        "--mapping",
        map.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--classes",
        "scannet18",
        "--box-origin",
        "center",
    ];
    let refused = convert(&python, &base).unwrap_err();
    assert!(
        refused.contains("s.npz: array `pred_bbox` row 0: yaw") && refused.contains("--rotated envelope"),
        "{refused}"
    );
    assert!(!out.exists(), "nothing is written when a scene fails");
    let args = [&base[..], &["--rotated", "envelope", "--habitat-to-matterport"]].concat();
    convert(&python, &args).unwrap_or_else(|e| panic!("{e}"));
    // Habitat box: x in [0, 2], y in [0, 4], z in [2.5, 3.5]; Matterport (x, -z, y).
    let obs = module(&out, json!({"vocabulary": "scannet20"})).observe(&input("scan", "vp")).unwrap();
    let expected: Summary = vec![("cabinet".into(), 0.5, [0.0, -3.5, 0.0], [2.0, -2.5, 4.0], None)];
    assert!(close(&summary(&obs.detections), &expected), "{:?}", summary(&obs.detections));
}

#[test]
fn bad_scenes_fail_naming_the_file_and_the_row() {
    let Some(python) = python("the converter test") else { return };
    let tmp = TempDir::new("esam-replay", "converter-bad");
    let good = |scores: Vec<f64>, labels: Vec<i64>, boxes: Vec<f64>| {
        vec![
            ("pred_bbox", f64s(vec![2, 6], boxes)),
            ("scores", f64s(vec![2], scores)),
            ("labels", i64s(vec![2], labels)),
        ]
    };
    let ok_box = vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0];
    let mut reversed = ok_box.clone();
    reversed[6] = 2.0;
    let cases: Vec<(Vec<(&str, NpyArray)>, &str)> = vec![
        (good(vec![0.5, 0.5], vec![0, 1], reversed), "array `pred_bbox` row 1: a max corner below the min"),
        (good(vec![0.5, 1.5], vec![0, 1], ok_box.clone()), "array `scores` row 1: score 1.5"),
        (good(vec![0.5, 0.5], vec![0, 18], ok_box.clone()), "array `labels` row 1: index 18 outside the 18 classes"),
        (vec![("pred_bbox", f64s(vec![2, 6], ok_box.clone()))], "none of the arrays instance_scores, scores"),
    ];
    std::fs::write(tmp.0.join("map.csv"), "scene,scan,viewpoint\nbad,scan,vp\n").unwrap();
    let (map, out) = (tmp.0.join("map.csv"), tmp.0.join("out"));
    let args = [
        "--scenes",
        tmp.0.to_str().unwrap(),
        "--mapping",
        map.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--classes",
        "scannet18",
    ];
    for (arrays, expected) in cases {
        write_scene(&tmp.0, "bad", &arrays);
        let e = convert(&python, &args).unwrap_err();
        assert!(e.contains(&format!("{}: {expected}", tmp.0.join("bad.npz").display())), "{e}");
        assert!(!out.exists(), "nothing is written when a scene fails");
    }
    std::fs::write(&map, "scene,scan,viewpoint\nabsent,scan,vp\n").unwrap();
    let e = convert(&python, &args).unwrap_err();
    assert!(e.contains("scene `absent`: no absent.npz"), "{e}");
}

#[test]
fn numpy_written_scenes_with_masks_and_pickles_convert() {
    let Some(python) = python("the converter test") else { return };
    let tmp = TempDir::new("esam-replay", "converter-numpy");
    // As a lab would save ESAM's data sample: np.savez_compressed, and a pickled dict holding
    // `pred_pts_seg` with ESAM's one-element mask list.
    let writer = r#"
import sys, numpy as np
d = sys.argv[1]
points = np.array([[0, 0, 0, 9], [1, 1, 1, 9], [2, 2, 2, 9], [3, 3, 3, 9]], dtype=np.float32)
mask = np.array([[True, True, True, False], [False, False, False, True]])
box = np.array([[0, 0, 0, 2, 2, 2], [3, 3, 3, 3, 3, 3]], dtype=np.float32)
np.savez_compressed(f"{d}/a.npz", pred_bbox=box, instance_scores=np.array([0.5, 0.25], np.float32),
                    instance_labels=np.array([2, 5]), points=points, pts_instance_mask=mask)
seg = {"instance_scores": np.array([0.75]), "instance_labels": np.array([0]), "pts_instance_mask": [mask[:1]]}
np.save(f"{d}/b.npy", {"pred_bbox": box[:1], "pred_pts_seg": seg, "points": points}, allow_pickle=True)
"#;
    run_python(&python, writer, &[tmp.0.as_os_str()]);
    let (map, out) = (tmp.0.join("map.csv"), tmp.0.join("out"));
    std::fs::write(&map, "scene,scan,viewpoint\na,scan,v1\nb,scan,v2\n").unwrap();
    let base = [
        "--scenes",
        tmp.0.to_str().unwrap(),
        "--mapping",
        map.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--classes",
        "scannet18",
        "--with-points",
        "--max-points",
        "2",
    ];
    let e = convert(&python, &base).unwrap_err();
    assert!(e.contains("b.npy: a pickled file; pass --allow-pickle"), "{e}");
    convert(&python, &[&base[..], &["--allow-pickle"]].concat()).unwrap_or_else(|e| panic!("{e}"));
    let doc: Value = serde_json::from_slice(&std::fs::read(out.join("scan.json")).unwrap()).unwrap();
    assert_eq!(doc["vocabulary"], json!("scannet20"), "the preset's vocabulary");
    let v1 = &doc["viewpoints"]["v1"];
    assert_eq!(v1[0]["points"], json!([[0.0, 0.0, 0.0], [2.0, 2.0, 2.0]]), "every second of three, at most 2");
    assert_eq!(v1[1]["points"], json!([[3.0, 3.0, 3.0]]));
    assert_eq!(doc["viewpoints"]["v2"][0]["points"], json!([[0.0, 0.0, 0.0], [2.0, 2.0, 2.0]]));
    let mut m = module(&out, json!({"vocabulary": "scannet20"}));
    let got = summary(&m.observe(&input("scan", "v1")).unwrap().detections);
    let expected: Summary =
        vec![("chair".into(), 0.5, [0.0; 3], [2.0; 3], None), ("door".into(), 0.25, [3.0; 3], [3.0; 3], None)];
    assert!(close(&got, &expected), "{got:?}");
    let got = summary(&m.observe(&input("scan", "v2")).unwrap().detections);
    assert!(close(&got, &[("cabinet".into(), 0.75, [0.0; 3], [2.0; 3], None)].to_vec()), "{got:?}");
}
