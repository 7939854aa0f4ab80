//! `vlnbound plugins list`, `vlnbound plugins check` and `vlnbound perceive`, end to end with
//! the plugin libraries cargo wrote next to the `vlnbound` executable (run `cargo build
//! --workspace` first: `cargo test` alone does not build them).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use nalgebra::{Point3, Vector3};
use serde_json::{Value, json};
use vlnbound_core::{BoxProvenance, ObjectTable, OrientedBox, SceneObject};

use vlnbound_testkit::data_dir;

/// The viewpoint that sees the most objects (ties broken by id) and the ids it sees, sorted.
fn busiest_viewpoint(table: &ObjectTable) -> (String, Vec<String>) {
    let vp = table
        .viewpoints()
        .max_by_key(|v| (table.visible_indices(v).len(), std::cmp::Reverse(v.to_string())))
        .expect("a viewpoint")
        .to_string();
    let mut ids: Vec<String> = table.visible_from(&vp).map(|o| o.id.clone()).collect();
    ids.sort();
    (vp, ids)
}

/// Runs `perceive` with ideal masking at retention 1 and returns the sorted object ids seen.
fn perceived_ids(data: &Path, scan: &str, viewpoint: &str) -> Vec<String> {
    let args = [
        "perceive",
        "--plugin",
        "ideal-masking",
        "--params",
        "retention = 1.0",
        "--scan",
        scan,
        "--viewpoint",
        viewpoint,
        "--data",
        data.to_str().unwrap(),
    ];
    let v: Value = serde_json::from_str(&ok_stdout(&args)).unwrap();
    let mut ids: Vec<String> =
        v["detections"].as_array().unwrap().iter().map(|d| d["object_id"].as_str().unwrap().to_string()).collect();
    ids.sort();
    ids
}

fn exe_dir() -> PathBuf {
    vlnbound_testkit::vlnbound_bin!().parent().expect("target/<profile>").to_path_buf()
}

/// Fails with the command to run when a plugin library has not been built.
fn require_cdylib(lib_name: &str) {
    let file = format!("{}{lib_name}{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX);
    let path = exe_dir().join(file);
    assert!(
        path.is_file(),
        "{} is missing: `cargo test` does not build plugin libraries; run `cargo build --workspace` first",
        path.display()
    );
}

fn vlnbound(args: &[&str]) -> Output {
    Command::new(vlnbound_testkit::vlnbound_bin!()).args(args).env_remove("VLNBOUND_PLUGIN_PATH").output().unwrap()
}

fn ok_stdout(args: &[&str]) -> String {
    let out = vlnbound(args);
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "vlnbound {args:?} failed:\n{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    stdout
}

fn temp_dir(tag: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("vlnbound-plugins-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    std::fs::create_dir_all(&p).unwrap();
    p
}

#[test]
fn plugins_list_shows_name_kind_version_abi_path_and_parameters() {
    require_cdylib("vlnbound_nearest_k");
    let broken = temp_dir("list");
    std::fs::write(broken.join("libnot_really.so"), "text").unwrap();
    let out = ok_stdout(&["plugins", "list", "--verbose", "--plugin-dir", broken.to_str().unwrap()]);
    let line = out.lines().find(|l| l.starts_with("nearest-k ")).unwrap_or_else(|| panic!("no nearest-k line:\n{out}"));
    let cols: Vec<&str> = line.split_whitespace().collect();
    let abi = vlnbound_plugin_host::ABI_VERSION.to_string();
    assert_eq!(cols[..4], ["nearest-k", "perception", env!("CARGO_PKG_VERSION"), abi.as_str()], "{line}");
    assert_eq!(Path::new(cols[4]), exe_dir().join("libvlnbound_nearest_k.so"));
    assert!(out.contains("max_distance_m") && out.contains("default 3.0"), "{out}");
    assert!(out.lines().any(|l| l.starts_with("not loadable:") && l.contains("`not_really`")), "{out}");
}

/// Issue 14, item 9: the misbehaving test fixtures are not offered as plugins unless asked.
#[test]
fn plugins_list_hides_fixtures_unless_all() {
    require_cdylib("vlnbound_nearest_k");
    require_cdylib("vlnbound_fixture_misbehaving");
    require_cdylib("vlnbound_fixture_raw_abi");
    let names = |out: &str| -> Vec<String> {
        out.lines().skip(2).filter_map(|l| l.split_whitespace().next()).map(str::to_string).collect()
    };
    let plain = ok_stdout(&["plugins", "list"]);
    let listed = names(&plain);
    assert!(listed.contains(&"nearest-k".to_string()), "{plain}");
    assert!(!listed.iter().any(|n| n == "misbehaving" || n == "raw-abi"), "{plain}");
    assert!(!plain.contains("libvlnbound_fixture_"), "{plain}");
    assert!(plain.lines().any(|l| l.contains("test fixture(s) hidden") && l.contains("--all")), "{plain}");
    let all = ok_stdout(&["plugins", "list", "--all"]);
    for fixture in ["misbehaving", "raw-abi"] {
        let line = all.lines().find(|l| l.starts_with(&format!("{fixture} "))).unwrap_or_else(|| panic!("{all}"));
        assert!(line.ends_with("(test fixture)"), "{line}");
    }
    assert!(!all.contains("hidden"), "{all}");
    // `plugins check` still finds a fixture by name: hiding is only about the listing.
    let lying = vlnbound(&["plugins", "check", "misbehaving", "--calls", "2"]);
    assert!(String::from_utf8_lossy(&lying.stdout).contains("checks"), "{:?}", lying);
}

#[test]
fn plugins_check_passes_a_good_plugin_and_fails_a_lying_one() {
    require_cdylib("vlnbound_nearest_k");
    require_cdylib("vlnbound_fixture_misbehaving");
    let out = ok_stdout(&["plugins", "check", "nearest-k", "--params", "k = 3", "--calls", "20"]);
    assert!(out.contains("all 7 checks passed"), "{out}");
    let lying = vlnbound(&["plugins", "check", "misbehaving", "--params", "output = \"foreign_id\"", "--calls", "5"]);
    assert!(!lying.status.success());
    let stdout = String::from_utf8_lossy(&lying.stdout);
    assert!(stdout.contains("FAIL  inside-scene") && stdout.contains("`not-in-scene`"), "{stdout}");
    // Regression (plugins_check_reports_failures_unambiguously): "FAILED: 2/7" read as two passes.
    let failed = stdout.lines().filter(|l| l.trim_start().starts_with("FAIL ")).count();
    assert!(stdout.contains(&format!("{failed} of 7 checks failed")), "{stdout}");
    let bad = vlnbound(&["plugins", "check", "nearest-k", "--params", "radius = 2"]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stdout).contains("FAIL  create"));
}

#[test]
fn plugins_check_runs_an_isolated_library_and_reports_its_crash() {
    require_cdylib("vlnbound_nearest_k");
    require_cdylib("vlnbound_fixture_misbehaving");
    let out =
        ok_stdout(&["plugins", "check", "nearest-k", "--params", "k = 3", "--calls", "20", "--isolation", "process"]);
    assert!(out.contains("all 7 checks passed"), "{out}");
    // In a process of its own, the segfault is a failed check, not the end of `vlnbound`.
    let crash = vlnbound(&[
        "plugins",
        "check",
        "misbehaving",
        "--params",
        "crash_in_observe = \"segfault\"",
        "--calls",
        "2",
        "--isolation",
        "process",
    ]);
    let stdout = String::from_utf8_lossy(&crash.stdout);
    assert!(!crash.status.success() && crash.status.code().is_some(), "{crash:?}");
    assert!(stdout.contains("signal 11 (SIGSEGV)"), "{stdout}");
    let bad = vlnbound(&["plugins", "check", "nearest-k", "--memory-limit-mb", "512"]);
    assert!(String::from_utf8_lossy(&bad.stderr).contains("add --isolation process"), "{bad:?}");
}

/// A two-viewpoint scan `tiny` with three objects and one R2R episode.
fn tiny_data_dir(test: &str) -> PathBuf {
    let dir = temp_dir(test);
    let conn = dir.join("mp3d/connectivity");
    std::fs::create_dir_all(&conn).unwrap();
    let pose = |x: f64, y: f64| json!([1, 0, 0, x, 0, 1, 0, y, 0, 0, 1, 1.5, 0, 0, 0, 1]);
    let records = json!([
        {"image_id": "v1", "pose": pose(0.0, 0.0), "included": true, "visible": [false, true], "unobstructed": [false, true], "height": 1.5},
        {"image_id": "v2", "pose": pose(3.0, 0.0), "included": true, "visible": [true, false], "unobstructed": [true, false], "height": 1.5},
    ]);
    std::fs::write(conn.join("tiny_connectivity.json"), records.to_string()).unwrap();
    let object = |id: &str, name: &str, x: f64, seen_by: &[&str]| SceneObject {
        id: id.into(),
        raw_name: name.into(),
        category: name.into(),
        nyu40: None,
        bbox: OrientedBox::from_yaw(Point3::new(x, 1.0, 0.5), Vector3::new(0.6, 0.5, 1.0), 0.2),
        provenance: BoxProvenance::Annotated,
        visible_from: seen_by.iter().map(|s| s.to_string()).collect(),
    };
    let table = ObjectTable::new(
        "tiny",
        vec![
            object("1", "chair", 0.5, &["v1"]),
            object("2", "table", 2.0, &["v1", "v2"]),
            object("3", "door", 3.5, &["v2"]),
        ],
    );
    std::fs::create_dir_all(dir.join("objects")).unwrap();
    std::fs::write(dir.join("objects/tiny.json"), serde_json::to_string(&table).unwrap()).unwrap();
    std::fs::create_dir_all(dir.join("r2r")).unwrap();
    let split = json!([{"path_id": 7, "scan": "tiny", "heading": 1.25, "path": ["v1", "v2"], "instructions": ["Walk past the table to the door."], "distance": 3.0}]);
    std::fs::write(dir.join("r2r/R2R_val_seen.json"), split.to_string()).unwrap();
    dir
}

#[test]
fn perceive_prints_the_observation_of_a_viewpoint() {
    require_cdylib("vlnbound_nearest_k");
    let data = tiny_data_dir("perceive");
    let d = data.to_str().unwrap();
    let out = ok_stdout(&[
        "perceive",
        "--plugin",
        "nearest-k",
        "--params",
        "k = 1",
        "--scan",
        "tiny",
        "--viewpoint",
        "v1",
        "--episode",
        "7_0",
        "--data",
        d,
    ]);
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        (v["plugin"].as_str(), v["viewpoint"].as_str(), v["ideal_objects"].as_u64()),
        (Some("nearest-k"), Some("v1"), Some(2))
    );
    assert_eq!(v["heading_rad"], json!(1.25), "the episode's start heading at its start viewpoint");
    let dets = v["detections"].as_array().unwrap();
    assert_eq!(dets.len(), 1);
    assert_eq!(
        (dets[0]["object_id"].as_str(), dets[0]["label"].as_str()),
        (Some("1"), Some("chair")),
        "the nearer of the two objects v1 sees"
    );
    assert_eq!(dets[0]["bbox"]["center"], json!([0.5, 1.0, 0.5]));
}

#[test]
fn perceive_with_ideal_drift_reports_the_achieved_iou() {
    require_cdylib("vlnbound_ideal_drift");
    let data = tiny_data_dir("perceive-drift");
    let out = ok_stdout(&[
        "perceive",
        "--plugin",
        "ideal-drift",
        "--params",
        "target_iou = 0.5",
        "--scan",
        "tiny",
        "--viewpoint",
        "v2",
        "--data",
        data.to_str().unwrap(),
    ]);
    let v: Value = serde_json::from_str(&out).unwrap();
    let dets = v["detections"].as_array().unwrap();
    assert_eq!(dets.len(), 2);
    for d in dets {
        let iou = d["achieved_iou"].as_f64().unwrap_or_else(|| panic!("no achieved_iou in {d}"));
        assert!((iou - 0.5).abs() < 1e-3, "achieved IoU {iou}");
        assert_ne!(d["bbox"]["center"], json!([2.0, 1.0, 0.5]), "the box moved");
    }
}

#[test]
fn perceive_errors_name_what_is_wrong() {
    require_cdylib("vlnbound_nearest_k");
    let data = tiny_data_dir("perceive-errors");
    let d = data.to_str().unwrap();
    let cases: [(&[&str], &str); 4] = [
        (&["--plugin", "nearest-k", "--viewpoint", "nowhere"], "nowhere"),
        (&["--plugin", "nearest-k", "--viewpoint", "v1", "--episode", "99_0"], "episode `99_0` not found"),
        (&["--plugin", "nearest-k", "--viewpoint", "v1", "--params", "k = 0"], "parameter `k`: must be at least 1"),
        (&["--plugin", "no-such-plugin", "--viewpoint", "v1"], "plugin `no-such-plugin` not found"),
    ];
    for (extra, expected) in cases {
        let mut args = vec!["perceive", "--scan", "tiny", "--data", d];
        args.extend_from_slice(extra);
        let out = vlnbound(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && stderr.contains(expected), "{args:?}: {stderr}");
    }
}

#[test]
fn perceive_on_real_data_sees_the_object_table_of_the_viewpoint() {
    let Some(data) = data_dir() else { return };
    require_cdylib("vlnbound_ideal_masking");
    let scan = "5q7pvUzZiYa";
    let table = vlnbound_r2r::objects::load_table(&data, scan).unwrap();
    let (viewpoint, ids) = busiest_viewpoint(&table);
    assert!(ids.len() >= 5, "{viewpoint} sees {} objects", ids.len());
    assert_eq!(perceived_ids(&data, scan, &viewpoint), ids);
}

#[test]
fn perceive_on_the_synthetic_world_sees_the_object_table_of_the_viewpoint() {
    require_cdylib("vlnbound_ideal_masking");
    let world = temp_dir("synth");
    ok_stdout(&["synth", "--out", world.to_str().unwrap(), "--houses", "1", "--paths-per-house", "1"]);
    let scans = std::fs::read_to_string(world.join("mp3d/connectivity/scans.txt")).unwrap();
    let scan = scans.lines().next().expect("one scan").trim().to_string();
    let table = vlnbound_r2r::objects::load_table(&world, &scan).unwrap();
    let (viewpoint, ids) = busiest_viewpoint(&table);
    assert!(!ids.is_empty());
    assert_eq!(perceived_ids(&world, &scan, &viewpoint), ids);
}

#[test]
fn plugins_check_runs_on_a_real_scan() {
    let Some(data) = data_dir() else { return };
    require_cdylib("vlnbound_ideal_drift");
    let args = [
        "plugins",
        "check",
        "ideal-drift",
        "--params",
        "target_iou = 0.3",
        "--calls",
        "20",
        "--scan",
        "5q7pvUzZiYa",
        "--data",
        data.to_str().unwrap(),
    ];
    let out = ok_stdout(&args);
    assert!(out.contains("all 7 checks passed"), "{out}");
}

#[test]
fn plugins_check_runs_on_the_synthetic_world() {
    require_cdylib("vlnbound_nearest_k");
    let world = temp_dir("check-synth");
    ok_stdout(&["synth", "--out", world.to_str().unwrap(), "--houses", "1", "--paths-per-house", "1"]);
    let scans = std::fs::read_to_string(world.join("mp3d/connectivity/scans.txt")).unwrap();
    let scan = scans.lines().next().expect("one scan").trim().to_string();
    let out = ok_stdout(&[
        "plugins",
        "check",
        "nearest-k",
        "--calls",
        "20",
        "--scan",
        &scan,
        "--data",
        world.to_str().unwrap(),
    ]);
    assert!(out.contains("all 7 checks passed"), "{out}");
    let detections: usize = out
        .lines()
        .find(|l| l.contains("inside-scene"))
        .and_then(|l| l.split_whitespace().nth(2))
        .and_then(|n| n.parse().ok())
        .unwrap_or(0);
    assert!(detections > 0, "{out}");
}

/// Issue 25, item 8: one silent `NAME.plugin.toml` held `plugins list` for 60.7 s and a silent
/// command stage held a run with `call_timeout_s = 3` for 60.1 s (a hard-coded describe
/// deadline). The listing has its own short deadline (`--describe-timeout-s`, 5 s by default);
/// a run gives hello and describe its call deadline.
#[test]
fn a_silent_command_plugin_is_cut_off_at_the_listing_and_the_run_deadlines() {
    let d = temp_dir("silent");
    std::fs::write(d.join("silent.plugin.toml"), "command = [\"sleep\", \"60\"]\n").unwrap();
    let started = std::time::Instant::now();
    let out = vlnbound(&["plugins", "list", "--plugin-dir", d.to_str().unwrap(), "--describe-timeout-s", "1"]);
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(started.elapsed() < std::time::Duration::from_secs(20), "the listing waited {:?}", started.elapsed());
    assert!(text.contains("plugin `sleep 60`: hello timed out after 1."), "{text}");
    let exp = d.join("exp.toml");
    std::fs::write(
        &exp,
        "[experiment]\nname = \"silent\"\ncall_timeout_s = 2\n[dataset]\nkind = \"synthetic\"\nseed = 5\nhouses = 2\n\
         sample = 2\n[[arms]]\nname = \"m\"\n[[arms.perception]]\ncommand = [\"sleep\", \"60\"]\n",
    )
    .unwrap();
    let started = std::time::Instant::now();
    let out = vlnbound(&["run", exp.to_str().unwrap(), "--out", d.join("out").to_str().unwrap(), "-q"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(started.elapsed() < std::time::Duration::from_secs(20), "the run waited {:?}", started.elapsed());
    assert!(err.contains("hello timed out after 2.") && err.contains("arms[0].perception[0]"), "{err}");
}
