//! The host's conformance suite on this crate's shared library, loaded dynamically.

use serde_json::json;
use vlnbound_plugin_host::PluginLibrary;
use vlnbound_plugin_host::conformance::{CheckOptions, check_perception};

/// `target/<profile>/deps/libvlnbound_ideal_masking.so`: `cargo test` builds the cdylib next
/// to the test binary (it only skips copying it up to `target/<profile>/`).
fn library() -> PluginLibrary {
    let exe = std::env::current_exe().unwrap();
    let file = format!("{}vlnbound_ideal_masking{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX);
    let path = exe.parent().unwrap().join(file);
    PluginLibrary::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn passes_conformance_for_every_order_and_retention() {
    let lib = library();
    assert_eq!(lib.manifest().name, "ideal-masking");
    for order in ["instruction-first", "distance", "random"] {
        for retention in [0.0, 0.3, 1.0] {
            let options = CheckOptions {
                params: json!({"retention": retention, "order": order, "seed": 3}),
                timing_calls: 20,
                ..CheckOptions::default()
            };
            let report = check_perception(&lib, &options).unwrap();
            assert!(report.passed(), "{order} {retention}: {report}");
            assert_eq!(report.results.len(), 7, "{report}");
        }
    }
}

#[test]
fn bad_parameters_fail_creation_across_the_abi() {
    let lib = library();
    let options = CheckOptions { params: json!({"retention": 1.5}), timing_calls: 5, ..CheckOptions::default() };
    let report = check_perception(&lib, &options).unwrap();
    let create = report.get("create").unwrap();
    assert!(!create.passed && create.detail.contains("retention"), "{report}");
}
