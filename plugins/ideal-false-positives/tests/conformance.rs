//! The host's conformance suite on this crate's shared library, loaded dynamically.

mod common;

use common::data_file;
use serde_json::json;
use vlnbound_plugin_host::PluginLibrary;
use vlnbound_plugin_host::conformance::{CheckOptions, check_perception};

/// `target/<profile>/deps/libvlnbound_ideal_false_positives.so`: `cargo test` builds the cdylib
/// next to the test binary (it only skips copying it up to `target/<profile>/`).
fn library() -> PluginLibrary {
    let exe = std::env::current_exe().unwrap();
    let file =
        format!("{}vlnbound_ideal_false_positives{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX);
    let path = exe.parent().unwrap().join(file);
    PluginLibrary::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn passes_conformance_for_every_rate_label_size_and_support_source() {
    let lib = library();
    assert_eq!(lib.manifest().name, "ideal-false-positives");
    let confusion = data_file("confusion_example.tsv");
    let sizes = data_file("sizes_example.tsv");
    // The suite's room runs 1 m beyond its objects; viewpoint vp0 stands 2 m from a wall, so floor
    // placements stay within 2 m of the camera here (the default reaches 3 m).
    let near = json!([0.5, 2.0]);
    let tables = [
        json!({"mean_per_viewpoint": 0.0}),
        json!({"mean_per_viewpoint": 3.0, "floor_distance_m": near, "seed": 3}),
        json!({"ratio": 0.5, "support": "objects"}),
        json!({"ratio": 1.0, "labels": "uniform", "vocabulary": ["stool", "lamp"], "support": "floor", "floor_distance_m": near}),
        // The table's wardrobes (2 m) go on the floor: on the room's 1.5 m objects they would
        // rise above the suite's bounds (the camera height plus 1 m).
        json!({"mean_per_viewpoint": 2.0, "labels": "confusion", "confusion_table": confusion.to_str().unwrap(),
               "sizes": "table", "size_table": sizes.to_str().unwrap(), "support": "floor", "floor_distance_m": near,
               "score": 0.5}),
        json!({"ratio": 0.3, "sizes": "any", "size_jitter": 0.2, "support": "objects"}),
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
    for (params, key) in [
        (json!({"mean_per_viewpoint": -1.0}), "mean_per_viewpoint"),
        (json!({"ratio": 1.0, "labels": "confusion", "confusion_table": "/nonexistent.tsv"}), "confusion_table"),
    ] {
        let options = CheckOptions { params, timing_calls: 5, ..CheckOptions::default() };
        let report = check_perception(&lib, &options).unwrap();
        let create = report.get("create").unwrap();
        assert!(!create.passed && create.detail.contains(key), "{report}");
    }
}
