//! The perception audit through `vlnbound run` and `vlnbound report`: real-perception arms are
//! measured against the ideal observation and placed on the curves at their measured retention
//! and IoU; bound arms carry no audit unless asked. Needs the cdylibs: `cargo build --workspace`.

mod harness_common;

use std::path::{Path, PathBuf};
use std::process::Command;

use harness_common::{bin, results};
use serde_json::Value;

fn require_plugins() {
    let dir = bin().parent().unwrap().to_path_buf();
    for lib in ["libvlnbound_ideal_masking.so", "libvlnbound_ideal_drift.so", "libvlnbound_nearest_k.so"] {
        assert!(
            dir.join(lib).exists(),
            "{} missing in {}: run `cargo build --workspace` before the tests",
            lib,
            dir.display()
        );
    }
}

fn experiment(dir: &Path, audit_all: bool) -> PathBuf {
    let text = format!(
        r#"
[experiment]
name = "audit-test"
seeds = [0]
audit_perception = {audit_all}
[dataset]
kind = "synthetic"
seed = 5
houses = 6
split = "val_unseen"
[[arms]]
name = "mask"
[[arms.perception]]
plugin = "ideal-masking"
sweep = {{ retention = [0.3, 0.7] }}
[[arms]]
name = "drift"
role = "real"
[[arms.perception]]
plugin = "ideal-drift"
sweep = {{ target_iou = [0.1, 0.6] }}
[[arms]]
name = "nearest"
role = "real"
[[arms.perception]]
plugin = "nearest-k"
sweep = {{ k = [1, 4] }}
"#
    );
    let p = dir.join("exp.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn run_and_report(name: &str, audit_all: bool) -> (PathBuf, Value) {
    require_plugins();
    let d = vlnbound_testkit::scratch_dir("harness-audit", name);
    let exp = experiment(&d, audit_all);
    let out = d.join("run");
    harness_common::run(&exp, &out);
    let report = d.join("report");
    let o = Command::new(bin())
        .args(["report", &out.to_string_lossy(), "--out", &report.to_string_lossy()])
        .output()
        .unwrap();
    assert!(o.status.success(), "vlnbound report failed:\n{}", String::from_utf8_lossy(&o.stderr));
    let json: Value = serde_json::from_slice(&std::fs::read(report.join("report.json")).unwrap()).unwrap();
    (d, json)
}

fn arm<'a>(json: &'a Value, name: &str) -> &'a Value {
    json["arms"].as_array().unwrap().iter().find(|a| a["name"] == name).unwrap_or_else(|| panic!("no arm {name}"))
}

#[test]
fn real_arms_are_measured_and_placed_on_the_curves() {
    let (d, json) = run_and_report("real", false);
    // Drift keeps every object: the instance IoU is the calibrated target, exactly, and an
    // object is retained at the 0.25 threshold only when the target clears it.
    for (phi, retained) in [(0.1, 0.0), (0.6, 1.0)] {
        let m = &arm(&json, &format!("drift[target_iou={phi}]"))["perception"];
        assert!((m["iou"].as_f64().unwrap() - phi).abs() < 1e-6, "{m}");
        assert_eq!(m["retention"].as_f64().unwrap(), retained, "{m}");
        assert!(m["ideal"].as_u64().unwrap() > 100, "{m}");
    }
    // nearest-k keeps exact boxes: precision 1, and more objects with a larger k.
    let (k1, k4) = (&arm(&json, "nearest[k=1]")["perception"], &arm(&json, "nearest[k=4]")["perception"]);
    assert_eq!(k1["precision"].as_f64().unwrap(), 1.0, "{k1}");
    assert!(k1["retention"].as_f64().unwrap() < k4["retention"].as_f64().unwrap(), "{k1} {k4}");
    assert!(
        (k4["iou"].as_f64().unwrap() - k4["retention"].as_f64().unwrap()).abs() < 1e-9,
        "exact boxes: IoU 1 or 0 per object"
    );
    // Bound arms are not audited unless asked.
    assert!(arm(&json, "mask[retention=0.3]")["perception"].is_null());
    let lines = results(&d.join("run"));
    assert!(
        lines.iter().filter(|r| r["arm"].as_str().unwrap().starts_with("mask[")).all(|r| r.get("perception").is_none())
    );
    assert!(
        lines
            .iter()
            .filter(|r| r["arm"].as_str().unwrap().starts_with("nearest["))
            .all(|r| r["perception"]["ideal"].as_u64().is_some())
    );
    // nearest-k sits on the retention and drift axes at its audited values, as real points: the
    // retention, and on the drift axis the IoU of its matched boxes (misses are the retention
    // axis's business).
    for (section, key) in [("retention", "retention"), ("drift", "matched_iou")] {
        let curve = json[section]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["base"] == "nearest")
            .unwrap_or_else(|| panic!("nearest not in {section}"));
        assert_eq!(curve["role"], "real");
        let xs: Vec<f64> = curve["points"].as_array().unwrap().iter().map(|p| p["x"].as_f64().unwrap()).collect();
        let want = [k1[key].as_f64().unwrap(), k4[key].as_f64().unwrap()];
        assert_eq!(xs, want, "{section}");
    }
    let md = std::fs::read_to_string(d.join("report/README.md")).unwrap();
    assert!(
        md.contains("## Perception measured against the ideal observation") && md.contains("| nearest[k=4] |"),
        "{md}"
    );
}

#[test]
fn audit_of_masking_arms_recovers_the_retention_ratio() {
    let (_, json) = run_and_report("all", true);
    for rho in [0.3, 0.7] {
        let m = &arm(&json, &format!("mask[retention={rho}]"))["perception"];
        // K = round(rho * N) per viewpoint: the pooled ratio is rho up to rounding.
        let measured = m["retention"].as_f64().unwrap();
        assert!((measured - rho).abs() < 0.08, "rho {rho}: measured {measured}");
        assert_eq!(m["precision"].as_f64().unwrap(), 1.0);
    }
}
