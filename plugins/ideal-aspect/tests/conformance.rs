//! The host's conformance suite on this crate's shared library, loaded dynamically.

use serde_json::json;
use vlnbound_plugin_host::PluginLibrary;
use vlnbound_plugin_host::conformance::{CheckOptions, check_perception};

/// `target/<profile>/deps/libvlnbound_ideal_aspect.so`: `cargo test` builds the cdylib next
/// to the test binary (it only skips copying it up to `target/<profile>/`).
fn library() -> PluginLibrary {
    let exe = std::env::current_exe().unwrap();
    let file = format!("{}vlnbound_ideal_aspect{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX);
    let path = exe.parent().unwrap().join(file);
    PluginLibrary::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn passes_conformance_in_both_modes_and_every_axis() {
    let lib = library();
    assert_eq!(lib.manifest().name, "ideal-aspect");
    let tables = [
        json!({"target_iou": 1.0}),
        json!({"target_iou": 0.3, "seed": 3}),
        json!({"target_iou": 0.3, "direction": "shrink", "axis": "longest"}),
        json!({"factor": 2.0, "axis": "random", "seed": 3}),
        json!({"factor": 0.5, "axis": "z"}),
    ];
    for params in tables {
        let options = CheckOptions { params: params.clone(), timing_calls: 20, ..CheckOptions::default() };
        let report = check_perception(&lib, &options).unwrap();
        assert!(report.passed(), "{params}: {report}");
        assert_eq!(report.results.len(), 7, "{report}");
    }
}

#[test]
fn bad_parameters_fail_creation_across_the_abi() {
    let lib = library();
    for (params, key) in [(json!({"target_iou": 0.0}), "target_iou"), (json!({"factor": -1.0}), "factor")] {
        let options = CheckOptions { params, timing_calls: 5, ..CheckOptions::default() };
        let report = check_perception(&lib, &options).unwrap();
        let create = report.get("create").unwrap();
        assert!(!create.passed && create.detail.contains(key), "{report}");
    }
}
