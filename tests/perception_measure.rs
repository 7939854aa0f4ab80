//! `vlnbound perception measure`: the paper's perception proxies recovered through the sensor.
//!
//! Setup: the synthetic world's first house, 16 viewpoints, a small sensor (64x48, 12 frames)
//! with a 3 m range, so that the sensor-visible set lines up with the ideal set's 3 m rule (the
//! synthetic world's REVERIE-style observation): with the default 10 m the sensor sees objects
//! through doorways that no ideal set lists, and those GT instances are misses in every arm.
//!
//! Accounting: GT instances (at least 100 points) not in a viewpoint's ideal set are misses
//! whatever the module does, so each arm is compared with the `retention = 1` arm (the
//! reference), never with 1.0. Ideal objects the sensor does not see get an (almost) empty mask
//! from their box, below instance AP's 100-point minimum, so they are neither hits nor false
//! positives there.

use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;

/// Small sensor settings, for speed (debug builds render about 0.1 M rays/s).
const SENSOR: &str = "width = 64\nheight = 48\nframes_per_turn = 12\nrange_m = 3.0\n";
const VIEWPOINTS: &str = "16";

fn require_cdylib(lib_name: &str) {
    let file = format!("{}{lib_name}{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX);
    let dir = vlnbound_testkit::vlnbound_bin!().parent().expect("target/<profile>").to_path_buf();
    assert!(
        dir.join(&file).is_file(),
        "{file} is missing in {}: `cargo test` does not build plugin libraries; run `cargo build --workspace` first",
        dir.display()
    );
}

fn vlnbound(args: &[&str]) -> Output {
    Command::new(vlnbound_testkit::vlnbound_bin!()).args(args).env_remove("VLNBOUND_PLUGIN_PATH").output().unwrap()
}

/// Runs one arm on the synthetic house and returns the `--json` measurement.
fn measure(dir: &Path, plugin: &str, params: &str, name: &str) -> Value {
    let sensor = dir.join("sensor.toml");
    std::fs::write(&sensor, SENSOR).unwrap();
    let json = dir.join(format!("{name}.json"));
    let (s, j) = (sensor.to_str().unwrap(), json.to_str().unwrap());
    let args = ["perception", "measure", "--plugin", plugin, "--params", params, "--houses", "2"];
    let out = vlnbound(&[&args[..], &["--viewpoints", VIEWPOINTS, "--sensor", s, "--json", j]].concat());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{plugin} {params}: {}\n{stdout}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("instance AP") && stdout.contains("instance box IoU"), "{stdout}");
    serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap()
}

fn num(v: &Value, path: &[&str]) -> f64 {
    path.iter().fold(v, |v, k| &v[*k]).as_f64().unwrap_or_else(|| panic!("{path:?} is not a number in {v}"))
}

#[test]
fn masking_ap25_recovers_the_retention_ratio() {
    require_cdylib("vlnbound_ideal_masking");
    let dir = vlnbound_testkit::TempDir::new("perception-measure", "masking");
    // A random order: the default (nearest first) keeps the objects most likely to be visible,
    // which biases the kept fraction of *visible* instances above rho.
    let arm = |rho: f64| measure(&dir.0, "ideal-masking", &format!("retention = {rho}, order = \"random\""), "m");
    let reference = arm(1.0);
    let gt = num(&reference, &["totals", "gt_instances"]);
    let in_ideal = num(&reference, &["totals", "ideal_in_gt"]);
    assert!(gt >= 40.0 && in_ideal >= 0.9 * gt, "GT {gt}, in the ideal sets {in_ideal}: the 3 m sets should agree");
    let ap_ref = num(&reference, &["report_class_agnostic", "instance", "ap25"]);
    let mut last = 0.0;
    for rho in [0.3, 0.7] {
        let m = arm(rho);
        let ap = num(&m, &["report_class_agnostic", "instance", "ap25"]);
        // The proxy itself: with every score 1 and masks from ideal boxes, class-agnostic AP@25
        // is the recall, i.e. the kept fraction of GT instances (a neighbour's points inside a
        // box can cost a match or add a false positive: 2 points of slack).
        let kept = num(&m, &["totals", "detected_in_gt"]) / gt;
        assert!((ap - kept).abs() <= 0.02, "rho {rho}: AP25 {ap} vs kept fraction {kept}");
        // Against rho: the kept GT instances are a random draw of round(rho * n) per viewpoint
        // from N ideal objects in GT, so their fraction has sd sqrt(rho (1 - rho) / N) (0.06 at
        // N = 60); 2 sd plus the AP slack.
        let tolerance = 2.0 * (rho * (1.0 - rho) / in_ideal).sqrt() + 0.02;
        let ratio = ap / ap_ref;
        eprintln!("masking rho {rho}: AP25 {ap:.4} / {ap_ref:.4} = {ratio:.4} (tolerance {tolerance:.3})");
        assert!((ratio - rho).abs() <= tolerance, "rho {rho}: AP25 ratio {ratio}");
        // Class-wise AP@25 (mean over classes of few instances) is noisier; nested subsets keep
        // it monotone.
        assert!(ap > last, "AP25 not increasing in rho");
        last = ap;
    }
    assert!(ap_ref > last);
}

#[test]
fn drift_instance_iou_recovers_the_target_iou() {
    require_cdylib("vlnbound_ideal_drift");
    require_cdylib("vlnbound_ideal_masking");
    let dir = vlnbound_testkit::TempDir::new("perception-measure", "drift");
    let iou = |m: &Value| num(m, &["report", "boxes", "instance_iou"]);
    let reference = iou(&measure(&dir.0, "ideal-masking", "retention = 1.0", "ref"));
    // GT boxes are the boxes of the points the sensor saw: inside the table's boxes and often much
    // thinner (one face of a tall cupboard), so even undrifted boxes score well under 1.
    assert!(reference > 0.2 && reference < 0.9, "undrifted instance IoU {reference}");
    for phi in [0.4, 0.8] {
        let ratio = iou(&measure(&dir.0, "ideal-drift", &format!("target_iou = {phi}"), "d")) / reference;
        eprintln!("drift phi {phi}: instance IoU ratio {ratio:.4}");
        // The drift gives IoU phi against the table's box, not the tighter points box: a box
        // well inside the table's stays covered a little longer (ratio above phi), one on its
        // face can be left behind (below). Measured within 0.05; 0.1 allows for either.
        assert!((ratio - phi).abs() <= 0.1, "phi {phi}: instance IoU ratio {ratio}");
    }
}

#[test]
fn bad_plugin_or_params_are_clear_errors() {
    require_cdylib("vlnbound_ideal_masking");
    let cases: [(&[&str], &[&str]); 5] = [
        (&["--plugin", "no-such-plugin"], &["no-such-plugin", "not found"]),
        (&["--plugin", "ideal-masking", "--params", "retention = "], &["ideal-masking", "TOML"]),
        (&["--plugin", "ideal-masking", "--params", "retention = 1.5"], &["retention", "[0, 1]"]),
        (&["--plugin", "ideal-masking", "--params", "retention = 1, colour = 2"], &["colour"]),
        (&["--plugin", "ideal-masking", "--params", "retention = 1", "--classes", "nyu"], &["--classes", "nyu"]),
    ];
    for (args, wanted) in cases {
        let out = vlnbound(&[&["perception", "measure"], args].concat());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(stderr.starts_with("error: "), "{args:?}: {stderr}");
        for w in wanted {
            assert!(stderr.contains(w), "{args:?}: `{w}` missing from {stderr}");
        }
    }
}

#[test]
fn annotated_scan_measures() {
    let Some(data) = vlnbound_testkit::data_dir() else { return };
    require_cdylib("vlnbound_ideal_masking");
    let dir = vlnbound_testkit::TempDir::new("perception-measure", "real");
    let sensor = dir.0.join("sensor.toml");
    std::fs::write(&sensor, SENSOR).unwrap();
    let json = dir.0.join("real.json");
    let out = vlnbound(&[
        "perception",
        "measure",
        "--plugin",
        "ideal-masking",
        "--params",
        "retention = 1.0",
        "--data",
        data.to_str().unwrap(),
        "--viewpoints",
        "4",
        "--sensor",
        sensor.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let m: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(m["scan"], "5q7pvUzZiYa");
    assert!(num(&m, &["totals", "gt_instances"]) > 0.0);
    // Every kept ideal object the sensor sees in GT is found at IoU 0.25.
    let ap = num(&m, &["report_class_agnostic", "instance", "ap25"]);
    assert!(ap > 0.0, "AP25 {ap}");
}

#[test]
fn the_scene_scope_fuses_every_viewpoint_into_one_scene() {
    require_cdylib("vlnbound_ideal_masking");
    let dir = vlnbound_testkit::TempDir::new("perception-measure", "scene");
    let sensor = dir.0.join("sensor.toml");
    std::fs::write(&sensor, SENSOR).unwrap();
    let run = |scope: &str| {
        let json = dir.0.join(format!("{scope}.json"));
        let args =
            ["perception", "measure", "--plugin", "ideal-masking", "--params", "retention = 1.0", "--houses", "2"];
        let (s, j) = (sensor.to_str().unwrap(), json.to_str().unwrap());
        let out = vlnbound(&[&args[..], &["--viewpoints", "6", "--sensor", s, "--json", j, "--scope", scope]].concat());
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_str::<Value>(&std::fs::read_to_string(&json).unwrap()).unwrap()
    };
    let (per_viewpoint, scene) = (run("viewpoint"), run("scene"));
    assert_eq!(num(&per_viewpoint, &["report", "counts", "scenes"]), 6.0);
    assert_eq!(num(&scene, &["report", "counts", "scenes"]), 1.0);
    // Objects seen from several viewpoints are one GT instance and one (merged) prediction.
    let gt = |v: &Value| num(v, &["report", "counts", "gt_instances"]);
    let preds = |v: &Value| num(v, &["report", "counts", "predictions"]);
    assert!(gt(&scene) <= gt(&per_viewpoint) && preds(&scene) <= preds(&per_viewpoint));
    assert!(gt(&scene) > 0.0 && preds(&scene) > 0.0);
    let o = vlnbound(&[
        "perception",
        "measure",
        "--plugin",
        "ideal-masking",
        "--params",
        "retention = 1.0",
        "--scope",
        "scan",
    ]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("--scope `scan`"));
}

#[test]
fn a_detector_vocabulary_maps_the_ground_truth_over_several_houses() {
    require_cdylib("vlnbound_ideal_masking");
    let dir = vlnbound_testkit::TempDir::new("perception-measure", "vocabulary");
    let sensor = dir.0.join("sensor.toml");
    std::fs::write(&sensor, SENSOR).unwrap();
    let map = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/onnx-detector/synth_labels.tsv");
    let json = dir.0.join("m.json");
    let classes = format!("{}:scannet20", map.display());
    let base = ["perception", "measure", "--plugin", "ideal-masking", "--params", "retention = 1.0", "--houses", "3"];
    let (s, j) = (sensor.to_str().unwrap(), json.to_str().unwrap());
    let out = vlnbound(
        &[
            &base[..],
            &["--measure-houses", "2", "--viewpoints", "4", "--sensor", s, "--classes", &classes, "--json", j],
        ]
        .concat(),
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let m: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(m["scans"].as_array().unwrap().len(), 2, "{m}");
    assert_eq!(m["viewpoints"].as_array().unwrap().len(), 8);
    // GT classes are ScanNet20 names: `couch` is `sofa`, `dresser` has no class.
    let names: Vec<&str> =
        m["report"]["instance"]["classes"].as_array().unwrap().iter().map(|c| c["name"].as_str().unwrap()).collect();
    assert!(names.iter().all(|n| !["couch", "dresser", "lamp"].contains(n)), "{names:?}");
    assert!(names.iter().any(|n| ["sofa", "chair", "table", "cabinet", "bed"].contains(n)), "{names:?}");
    // Ideal detections (raw names) reach their ScanNet20 class through the same map.
    assert!(num(&m, &["report", "instance", "ap25"]) > 0.5, "{}", m["report"]["instance"]);
    // Bad class maps and house counts are named.
    for (extra, needle) in [
        (vec!["--classes", &format!("{}:nope", map.display())], "no column `nope`"),
        (vec!["--classes", "/nonexistent.tsv:scannet20"], "/nonexistent.tsv"),
        (vec!["--measure-houses", "7"], "--measure-houses 7 exceeds the world's 3 houses"),
    ] {
        let out = vlnbound(&[&base[..], &["--viewpoints", "2", "--sensor", s], &extra[..]].concat());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(needle), "{extra:?}: {err}");
    }
}
