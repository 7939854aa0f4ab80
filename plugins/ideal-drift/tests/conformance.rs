//! The host's conformance suite on this crate's shared library, loaded dynamically.

use serde_json::json;
use vlnbound_plugin_host::PluginLibrary;
use vlnbound_plugin_host::conformance::{CheckOptions, check_perception};

/// `target/<profile>/deps/libvlnbound_ideal_drift.so`: `cargo test` builds the cdylib next
/// to the test binary (it only skips copying it up to `target/<profile>/`).
fn library() -> PluginLibrary {
    let exe = std::env::current_exe().unwrap();
    let file = format!("{}vlnbound_ideal_drift{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX);
    let path = exe.parent().unwrap().join(file);
    PluginLibrary::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn passes_conformance_for_both_axes_and_several_targets() {
    let lib = library();
    assert_eq!(lib.manifest().name, "ideal-drift");
    for axes in ["world", "box"] {
        for target_iou in [1.0, 0.6, 0.2, 0.0] {
            let options = CheckOptions {
                params: json!({"target_iou": target_iou, "axes": axes, "seed": 3}),
                timing_calls: 20,
                ..CheckOptions::default()
            };
            let report = check_perception(&lib, &options).unwrap();
            assert!(report.passed(), "{axes} {target_iou}: {report}");
            assert_eq!(report.results.len(), 7, "{report}");
        }
    }
}

#[test]
fn bad_parameters_fail_creation_across_the_abi() {
    let lib = library();
    let options = CheckOptions { params: json!({"target_iou": 1.5}), timing_calls: 5, ..CheckOptions::default() };
    let report = check_perception(&lib, &options).unwrap();
    let create = report.get("create").unwrap();
    assert!(!create.passed && create.detail.contains("target_iou"), "{report}");
}
