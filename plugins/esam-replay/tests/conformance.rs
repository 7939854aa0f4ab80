//! The host's conformance suite on this crate's shared library, loaded dynamically, replaying
//! recordings of the suite's own room (written in both formats from its objects).

mod replay_common;

use replay_common::*;
use serde_json::{Value, json};
use vlnbound_plugin_host::conformance::{CheckOptions, Scene, check_perception};
use vlnbound_plugin_host::{InstanceOptions, PluginLibrary, PluginPerception};
use vlnbound_plugin_sdk::Inputs;
use vlnbound_testkit::TempDir;

/// `target/<profile>/deps/libvlnbound_esam_replay.so`: `cargo test` builds the cdylib next to
/// the test binary (it only skips copying it up to `target/<profile>/`).
fn library() -> PluginLibrary {
    let exe = std::env::current_exe().unwrap();
    let file = format!("{}vlnbound_esam_replay{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX);
    let path = exe.parent().unwrap().join(file);
    PluginLibrary::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A recording of the suite's room: at each viewpoint, the objects it sees as axis-aligned
/// boxes (the envelopes of the objects' rotated boxes), scores falling with the object index.
/// The last viewpoint is left out, so `missing = "error"` has something to refuse.
fn room_recording(scene: &Scene) -> (Vec<&'static str>, Vec<Det>) {
    let recorded: Vec<&'static str> = scene.viewpoints[..scene.viewpoints.len() - 1]
        .iter()
        .map(|(id, _)| &*Box::leak(id.clone().into_boxed_str()))
        .collect();
    let mut dets = Vec::new();
    for vp in &recorded {
        for (i, o) in scene.table.visible_from(vp).enumerate() {
            let a = o.bbox.aabb();
            dets.push(Det {
                viewpoint: vp.to_string(),
                label: CLASSES[i % CLASSES.len()].to_string(),
                score: 1.0 - (i % 50) as f64 / 64.0,
                bbox: [a.min.x, a.min.y, a.min.z, a.max.x, a.max.y, a.max.z],
                instance: None,
            });
        }
    }
    (recorded, dets)
}

fn options(params: Value) -> CheckOptions {
    CheckOptions { params, timing_calls: 20, ..CheckOptions::default() }
}

#[test]
fn passes_conformance_on_both_formats() {
    let lib = library();
    assert_eq!(lib.manifest().name, "esam-replay");
    assert_eq!(lib.inputs(), Inputs::Ideal, "no frames are rendered for it");
    let scene = Scene::room(30);
    let (vps, dets) = room_recording(&scene);
    let tmp = TempDir::new("esam-replay", "conformance");
    let (json_dir, npz_dir) = (tmp.0.join("json"), tmp.0.join("npz"));
    std::fs::create_dir_all(&json_dir).unwrap();
    std::fs::create_dir_all(&npz_dir).unwrap();
    write_json(&json_dir, scene.table.scan(), &json_recording(Some("scannet200"), &vps, &dets));
    let (arrays, sidecar) = npz_recording(&vps, &dets, NpzStyle { compressed: true, f32_boxes: false });
    write_npz(&npz_dir, scene.table.scan(), &arrays, &sidecar, true);
    for dir in [&json_dir, &npz_dir] {
        for params in [json!({"dir": dir}), json!({"dir": dir, "score_threshold": 0.5, "top_k": 4})] {
            let report = check_perception(&lib, &options(params.clone())).unwrap();
            assert!(report.passed(), "{params}: {report}");
            assert_eq!(report.results.len(), 7, "{report}");
            let inside = report.get("inside-scene").unwrap();
            assert!(!inside.detail.starts_with("0 detections"), "the recording was replayed: {report}");
        }
    }
}

#[test]
fn replays_across_the_abi_what_the_module_replays_in_process() {
    let lib = library();
    let scene = Scene::room(30);
    let (vps, dets) = room_recording(&scene);
    let tmp = TempDir::new("esam-replay", "abi");
    write_json(&tmp.0, scene.table.scan(), &json_recording(None, &vps, &dets));
    let params = json!({"dir": tmp.0, "top_k": 6});
    let mut remote = PluginPerception::new(&lib, &params, &InstanceOptions::default()).unwrap();
    let mut local = module(&tmp.0, json!({"top_k": 6}));
    for k in 0..scene.viewpoints.len() {
        let input = scene.input(k, k as u32, 0.0);
        let a = remote.try_observe(&input).unwrap();
        let b = vlnbound_plugin_sdk::core::Perception::observe(&mut local, &input).unwrap();
        assert_eq!(a, b, "viewpoint #{k}");
        assert!(a.detections.len() <= 6);
    }
}

#[test]
fn bad_parameters_and_missing_records_fail_across_the_abi() {
    let lib = library();
    let tmp = TempDir::new("esam-replay", "abi-errors");
    let absent = tmp.0.join("absent");
    let report = check_perception(&lib, &options(json!({"dir": absent}))).unwrap();
    let create = report.get("create").unwrap();
    assert!(!create.passed && create.detail.contains("`dir`"), "{report}");
    assert!(create.detail.contains(&absent.display().to_string()), "{report}");
    // The room's last viewpoint is not recorded: `missing = "error"` fails the episode there.
    let scene = Scene::room(30);
    let (vps, dets) = room_recording(&scene);
    write_json(&tmp.0, scene.table.scan(), &json_recording(None, &vps, &dets));
    let report = check_perception(&lib, &options(json!({"dir": tmp.0, "missing": "error"}))).unwrap();
    let lifecycle = report.get("lifecycle").unwrap();
    let last = &scene.viewpoints.last().unwrap().0;
    assert!(!lifecycle.passed, "{report}");
    assert!(lifecycle.detail.contains(&format!("viewpoint `{last}`")), "{report}");
    assert!(lifecycle.detail.contains("conformance-room"), "{report}");
}
