//! The conformance suite on the real plugins, the example plugin and the misbehaving fixture
//! (which must fail exactly the checks it violates).

mod support;

use std::time::Duration;

use serde_json::json;
use vlnbound_plugin_host::PluginLibrary;
use vlnbound_plugin_host::conformance::{CheckOptions, CheckReport, check_perception};

fn check(lib_name: &str, params: serde_json::Value) -> CheckReport {
    check_with_timeout(lib_name, params, Duration::from_secs(10))
}

fn check_with_timeout(lib_name: &str, params: serde_json::Value, call_timeout: Duration) -> CheckReport {
    let lib = PluginLibrary::load(&support::cdylib(lib_name)).unwrap();
    let options = CheckOptions { params, timing_calls: 50, call_timeout, ..CheckOptions::default() };
    check_perception(&lib, &options).unwrap()
}

fn assert_passes(report: &CheckReport) {
    assert!(report.passed(), "{report}");
    assert_eq!(report.results.len(), 7, "{report}");
    let t = report.timing.expect("timing measured");
    assert_eq!(t.calls, 50);
    assert!(t.median <= t.max);
}

/// Names of the failed checks.
fn failed(report: &CheckReport) -> Vec<&'static str> {
    report.results.iter().filter(|r| !r.passed).map(|r| r.name).collect()
}

#[test]
fn the_example_plugin_passes() {
    let report = check("vlnbound_nearest_k", json!({"k": 5}));
    assert_passes(&report);
    assert!(report.get("lifecycle").unwrap().detail.contains("observe before reset is an error"), "{report}");
}

#[test]
fn ideal_drift_passes_at_several_target_ious() {
    for iou in [1.0, 0.5, 0.1] {
        assert_passes(&check("vlnbound_ideal_drift", json!({"target_iou": iou, "seed": 4})));
    }
}

#[test]
fn ideal_masking_passes_for_each_order() {
    for (retention, order) in [(1.0, "instruction-first"), (0.5, "distance"), (0.2, "random")] {
        assert_passes(&check("vlnbound_ideal_masking", json!({"retention": retention, "order": order, "seed": 2})));
    }
}

#[test]
fn the_echoing_fixture_passes() {
    assert_passes(&check("vlnbound_fixture_misbehaving", json!({})));
}

#[test]
fn each_violation_fails_its_own_check() {
    let cases = [
        (json!({"output": "nan"}), "non-finite"),
        (json!({"output": "outside"}), "leaves the scene bounds"),
        (json!({"output": "foreign_id"}), "`not-in-scene` is not in the scene"),
    ];
    for (params, why) in cases {
        let report = check("vlnbound_fixture_misbehaving", params.clone());
        assert_eq!(failed(&report), ["inside-scene"], "{params}: {report}");
        assert!(report.get("inside-scene").unwrap().detail.contains(why), "{params}: {report}");
    }
    let report = check("vlnbound_fixture_misbehaving", json!({"output": "unseeded"}));
    assert_eq!(failed(&report), ["determinism"], "{report}");
}

#[test]
fn panics_and_hangs_fail_checks_without_stopping_the_suite() {
    let report = check("vlnbound_fixture_misbehaving", json!({"panic_in": "observe"}));
    assert_eq!(failed(&report), ["lifecycle", "determinism", "inside-scene", "timing"], "{report}");
    assert!(report.get("lifecycle").unwrap().detail.contains("panicked in observe"), "{report}");

    let report = check_with_timeout(
        "vlnbound_fixture_misbehaving",
        json!({"observe_sleep_ms": 5_000}),
        Duration::from_millis(200),
    );
    assert_eq!(failed(&report), ["lifecycle", "determinism", "inside-scene", "timing"], "{report}");
    assert!(report.get("timing").unwrap().detail.contains("observe timed out"), "{report}");
}
