//! A plugin loaded from its library answers exactly as the same Rust type in-process.

mod support;

use serde_json::json;
use vlnbound_core::{EpisodeContext, Perception};
use vlnbound_nearest_k::NearestK;
use vlnbound_plugin_host::conformance::Scene;
use vlnbound_plugin_host::{InstanceOptions, PluginLibrary, PluginPerception, params_from_toml_str};
use vlnbound_plugin_sdk::PluginInfo;

#[test]
fn the_loaded_plugin_matches_the_in_process_type_on_every_viewpoint() {
    let lib = PluginLibrary::load(&support::cdylib("vlnbound_nearest_k")).unwrap();
    assert_eq!(lib.manifest(), &NearestK::manifest());
    assert_eq!(lib.hello().abi_version, vlnbound_plugin_sdk::abi::ABI_VERSION);
    let params =
        params_from_toml_str("nearest-k", "k = 4, max_distance_m = 4.0, categories = [\"chair\", \"door\", \"bed\"]")
            .unwrap();
    let mut loaded = PluginPerception::new(&lib, &params, &InstanceOptions::default()).unwrap();
    let mut native = NearestK::from_params(&params).unwrap();
    let ctx = EpisodeContext {
        instr_id: "1_2".into(),
        scan: "conformance-room".into(),
        instruction: "go".into(),
        start_viewpoint: "vp0".into(),
        heading_rad: 0.0,
        seed: 9,
    };
    loaded.reset(&ctx).unwrap();
    native.reset(&ctx).unwrap();
    let scene = Scene::room(30);
    let mut total = 0;
    for k in 0..scene.viewpoints.len() {
        let input = scene.input(k, k as u32, 0.0);
        let a = loaded.observe(&input).unwrap();
        assert_eq!(a, native.observe(&input).unwrap(), "viewpoint #{k}");
        assert!(a.detections.len() <= 4);
        assert!(a.detections.iter().all(|d| ["chair", "door", "bed"].iter().any(|c| d.label.starts_with(c))));
        total += a.detections.len();
    }
    assert!(total > 0, "some viewpoint sees a chair, door or bed");
}

#[test]
fn strict_parameters_are_enforced_through_the_library() {
    let lib = PluginLibrary::load(&support::cdylib("vlnbound_nearest_k")).unwrap();
    let e = PluginPerception::new(&lib, &json!({"k": 3, "radius": 2.0}), &InstanceOptions::default()).err().unwrap();
    let msg = e.to_string();
    // The plugin is named once (issue 14, item 8: the SDK's own prefix is not repeated).
    assert!(msg.starts_with("plugin `nearest-k`: create: parameter `radius`: unknown field `radius`"), "{msg}");
    assert_eq!(msg.matches("nearest-k").count(), 1, "{msg}");
}

#[test]
fn a_library_stays_mapped_while_an_instance_lives() {
    let mut p = {
        let lib = PluginLibrary::load(&support::cdylib("vlnbound_nearest_k")).unwrap();
        PluginPerception::new(&lib, &json!({}), &InstanceOptions::default()).unwrap()
    };
    // Every handle to the library is gone except the instance's own.
    let ctx = EpisodeContext {
        instr_id: "1_0".into(),
        scan: "s".into(),
        instruction: "".into(),
        start_viewpoint: "all".into(),
        heading_rad: 0.0,
        seed: 1,
    };
    p.reset(&ctx).unwrap();
    let mut native = NearestK::from_params(&json!({})).unwrap();
    native.reset(&ctx).unwrap();
    let input = Scene::room(30).input(0, 0, 0.0);
    let obs = p.observe(&input).unwrap();
    assert!(!obs.detections.is_empty());
    assert_eq!(obs, native.observe(&input).unwrap());
}

#[test]
fn revisits_and_changed_objects_answer_as_in_process() {
    // The wrapper sends a viewpoint's objects once and then only what changes; every answer
    // must still be the in-process answer, also when the objects of a viewpoint change.
    let lib = PluginLibrary::load(&support::cdylib("vlnbound_nearest_k")).unwrap();
    let params = json!({"k": 30, "max_distance_m": 100.0});
    let mut loaded = PluginPerception::new(&lib, &params, &InstanceOptions::default()).unwrap();
    let mut native = NearestK::from_params(&params).unwrap();
    let ctx = EpisodeContext {
        instr_id: "3_1".into(),
        scan: "conformance-room".into(),
        instruction: "go".into(),
        start_viewpoint: "vp0".into(),
        heading_rad: 0.0,
        seed: 2,
    };
    loaded.reset(&ctx).unwrap();
    native.reset(&ctx).unwrap();
    let scene = Scene::room(30);
    let mut inputs = Vec::new();
    for round in 0..3u32 {
        for k in [1, 2, 1, 0, 1] {
            let mut input = scene.input(k, round * 5 + k as u32, 0.3 * round as f64);
            // The camera moves between visits: distances (and so order and scores) change.
            input.position_in_world.x += f64::from(round);
            inputs.push(input);
        }
    }
    // The same viewpoint with one object moved and one removed, then another scan.
    let mut changed = scene.input(1, 99, 0.0);
    changed.ideal[0].bbox.center.y += 0.25;
    changed.ideal.pop();
    inputs.push(changed);
    inputs.push(scene.input(1, 100, 0.0));
    let mut other_scan = scene.input(1, 101, 0.0);
    other_scan.scan = "another-scan".into();
    other_scan.ideal.truncate(3);
    inputs.push(other_scan.clone());
    inputs.push(scene.input(1, 102, 0.0));
    // Back and forth between the scans: both stay cached, keyed by scan and viewpoint.
    inputs.push(other_scan);
    inputs.push(scene.input(1, 103, 0.0));
    for (i, input) in inputs.iter().enumerate() {
        assert_eq!(loaded.observe(input).unwrap(), native.observe(input).unwrap(), "call #{i}");
    }
}
