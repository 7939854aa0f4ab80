//! The onnx-detector with its shipped models: every model meets the contract and its card,
//! bad models fail when the plugin is created (naming the file and what differs), an inference
//! error fails the episode and the run goes on, the validation config places each variant at
//! its card's metrics, and re-training the smallest variant reproduces its card.
//! Needs the cdylibs and the training-data example (`cargo build --workspace --all-targets`),
//! ONNX Runtime (`ORT_DYLIB_PATH`) and, for the generated models, `VLNBOUND_PYTHON`; CI makes
//! both mandatory (`VLNBOUND_REQUIRE_ORT`, `VLNBOUND_REQUIRE_PYTHON`).

mod harness_common;

use std::path::{Path, PathBuf};
use std::process::Command;

use harness_common::{bin, results, run_with_failed_arms};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Whether ONNX Runtime is there; without it the test is skipped, unless CI requires it.
fn ort() -> bool {
    vlnbound_testkit::ort_library("an onnx-detector test").is_some()
}

fn python() -> Option<PathBuf> {
    vlnbound_testkit::python("an onnx-detector test that generates models")
}

fn variants() -> Vec<String> {
    let text = std::fs::read_to_string(root().join("models/onnx-detector/variants.toml")).unwrap();
    let spec: toml::Table = toml::from_str(&text).unwrap();
    spec["variants"].as_array().unwrap().iter().map(|v| v["name"].as_str().unwrap().to_string()).collect()
}

fn card(name: &str) -> serde_json::Value {
    let p = root().join(format!("models/onnx-detector/{name}.card.json"));
    serde_json::from_slice(&std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))).unwrap()
}

fn plugins_check(model: &Path) -> (bool, String) {
    plugins_check_with(&format!("model = \"{}\"", model.display()))
}

fn plugins_check_with(params: &str) -> (bool, String) {
    let o = Command::new(bin())
        .args(["plugins", "check", "onnx-detector", "--params", params])
        .current_dir(root())
        .output()
        .unwrap();
    (o.status.success(), format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr)))
}

#[test]
fn every_shipped_model_meets_the_contract_and_its_card() {
    let names = variants();
    assert!(names.len() >= 5, "Table I needs at least five variants: {names:?}");
    for name in &names {
        let model = root().join(format!("models/onnx-detector/{name}.onnx"));
        let bytes = std::fs::read(&model).unwrap();
        assert!(bytes.len() <= 5 << 20, "{name}: {} bytes", bytes.len());
        let c = card(name);
        let sha: String = {
            use sha2::Digest as _;
            sha2::Sha256::digest(&bytes).iter().map(|b| format!("{b:02x}")).collect()
        };
        assert_eq!(c["sha256"], sha, "{name}: the card describes another file");
        assert_eq!(c["metrics"]["sha256"], sha, "{name}: the metrics were measured on another file");
        for key in ["instance_iou", "ap25", "ap50", "ap"] {
            let v = c["metrics"]["table"][key].as_f64().unwrap();
            assert!((0.0..=1.0).contains(&v), "{name}: {key} = {v}");
        }
        if !ort() {
            return;
        }
        let (ok, out) = plugins_check(&model);
        assert!(ok && out.contains("checks passed"), "{name}: {out}");
    }
}

#[test]
fn the_table_spans_the_papers_range() {
    let ap25: Vec<f64> = variants().iter().map(|n| card(n)["metrics"]["table"]["ap25"].as_f64().unwrap()).collect();
    let (lo, hi) = ap25.iter().fold((1.0f64, 0.0f64), |(l, h), v| (l.min(*v), h.max(*v)));
    assert!(lo < 0.2 && hi > 0.6, "AP@25 from {lo:.3} to {hi:.3}: Table I spans 0.062 to 0.756");
}

#[test]
fn bad_models_fail_when_the_plugin_is_created_naming_the_file_and_the_difference() {
    if !ort() {
        return;
    }
    let dir = vlnbound_testkit::TempDir::new("onnx", "bad-models");
    // A missing ONNX Runtime library is named.
    let model = root().join("models/onnx-detector/esam-mini-sv300.onnx");
    let (ok, out) = plugins_check_with(&format!(
        "model = \"{}\", ort_library = \"/nonexistent/libonnxruntime.so.1.32.0\"",
        model.display()
    ));
    assert!(
        !ok && out.contains("parameter `ort_library`") && out.contains("/nonexistent/libonnxruntime.so.1.32.0"),
        "{out}"
    );
    assert!(out.contains("does not exist"), "{out}");
    // So is a file that is not ONNX Runtime (any other shared library).
    let other = bin().parent().unwrap().join(format!(
        "{}vlnbound_ideal_masking{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    ));
    let (ok, out) =
        plugins_check_with(&format!("model = \"{}\", ort_library = \"{}\"", model.display(), other.display()));
    assert!(
        !ok && out.contains("cannot load the ONNX Runtime library") && out.contains("vlnbound_ideal_masking"),
        "{out}"
    );
    let missing = dir.0.join("nothing-here.onnx");
    let (ok, out) = plugins_check(&missing);
    assert!(!ok && out.contains("nothing-here.onnx") && out.contains("cannot read the model"), "{out}");
    let corrupt = dir.0.join("corrupt.onnx");
    std::fs::write(&corrupt, b"this is not a protobuf").unwrap();
    let (ok, out) = plugins_check(&corrupt);
    assert!(!ok && out.contains("corrupt.onnx") && out.contains("cannot open the model"), "{out}");
    let Some(py) = python() else { return };
    let made = Command::new(py).arg(root().join("scripts/train/make_bad_models.py")).arg(&dir.0).output().unwrap();
    assert!(made.status.success(), "{}", String::from_utf8_lossy(&made.stderr));
    for (file, needles) in [
        ("wrong_input.onnx", &["expected exactly one input `features`", "found `x`"][..]),
        ("no_metadata.onnx", &["no `vlnbound.contract`", "no `vlnbound.classes`"][..]),
        ("unknown_vocabulary.onnx", &["`coco` is unknown to the vocab-mapper"][..]),
    ] {
        let (ok, out) = plugins_check(&dir.0.join(file));
        assert!(!ok && out.contains(file), "{file}: {out}");
        for n in needles {
            assert!(out.contains(n), "{file}: no {n:?} in {out}");
        }
    }
}

#[test]
fn an_inference_error_fails_the_episode_with_the_reason_and_the_run_goes_on() {
    if !ort() {
        return;
    }
    let Some(py) = python() else { return };
    let dir = vlnbound_testkit::TempDir::new("onnx", "runtime-error");
    let made = Command::new(py).arg(root().join("scripts/train/make_bad_models.py")).arg(&dir.0).output().unwrap();
    assert!(made.status.success(), "{}", String::from_utf8_lossy(&made.stderr));
    let exp = dir.0.join("exp.toml");
    let text = format!(
        r#"
[experiment]
name = "onnx-runtime-error"
max_consecutive_failures = 0
[dataset]
kind = "synthetic"
seed = 5
houses = 3
split = "val_unseen"
sample = 6
[sensor]
width = 64
height = 48
frames_per_turn = 8
[[arms]]
name = "broken"
role = "real"
[[arms.perception]]
plugin = "onnx-detector"
params = {{ model = "{}", stride = 3 }}
[[arms]]
name = "nan"
role = "real"
[[arms.perception]]
plugin = "onnx-detector"
params = {{ model = "{}", stride = 3 }}
[[arms]]
name = "ideal"
[[arms.perception]]
plugin = "ideal-masking"
params = {{ retention = 1.0 }}
"#,
        dir.0.join("fails_at_runtime.onnx").display(),
        dir.0.join("nan_scores.onnx").display()
    );
    std::fs::write(&exp, text).unwrap();
    let out = dir.0.join("run");
    run_with_failed_arms(&exp, &out, &["broken", "nan"]);
    let lines = results(&out);
    assert_eq!(lines.len(), 18, "6 episodes x 3 arms, none lost");
    for r in lines.iter().filter(|r| r["arm"] == "broken") {
        assert_eq!(r["outcome"], "failed", "{r}");
        let f = r["failure"].as_str().unwrap();
        assert!(f.contains("onnx-detector") && f.contains("inference failed"), "{f}");
    }
    // Issue 25, item 9: NaN scores fail the episode naming the point, not zero detections.
    for r in lines.iter().filter(|r| r["arm"] == "nan") {
        assert_eq!(r["outcome"], "failed", "{r}");
        let f = r["failure"].as_str().unwrap();
        assert!(f.contains("model output `score` is not finite at point 0 (NaN)"), "{f}");
    }
    assert!(lines.iter().filter(|r| r["arm"] == "ideal").all(|r| r["outcome"] != "failed"));
}

#[test]
fn the_validation_configs_mark_each_variant_with_its_card_metrics_and_place_it_by_audit() {
    for config in ["configs/paper_esam_validation.toml", "configs/paper_esam_validation_llm.toml"] {
        let text = std::fs::read_to_string(root().join(config)).unwrap();
        let exp: toml::Table = toml::from_str(&text).unwrap();
        let arms = exp["arms"].as_array().unwrap();
        let real: Vec<_> = arms.iter().filter(|a| a.get("role").and_then(|r| r.as_str()) == Some("real")).collect();
        assert_eq!(real.len(), variants().len(), "{config}: one real arm per variant");
        for arm in real {
            let stage = &arm["perception"].as_array().unwrap()[0];
            assert_eq!(stage["plugin"].as_str(), Some("onnx-detector"));
            let model = stage["params"]["model"].as_str().unwrap();
            let name = Path::new(model).file_stem().unwrap().to_str().unwrap();
            let m = &card(name)["metrics"]["table"];
            // Placed where the run measures it (the audit), the card's proxies as markers.
            assert!(arm.get("measured").is_none(), "{config}: {name}: `measured` would override the audit");
            let card_values = &arm["card"];
            let round = |v: f64| (v * 1000.0).round() / 1000.0;
            assert_eq!(
                card_values["retention"].as_float(),
                Some(round(m["ap25"].as_f64().unwrap())),
                "{config}: {name}"
            );
            assert_eq!(
                card_values["target_iou"].as_float(),
                Some(round(m["instance_iou"].as_f64().unwrap())),
                "{config}: {name}"
            );
        }
    }
}

#[test]
fn retraining_the_smallest_variant_reproduces_its_card() {
    if !ort() {
        return;
    }
    let Some(py) = python() else { return };
    let dir = vlnbound_testkit::TempDir::new("onnx", "retrain");
    let bins = bin().parent().unwrap().to_path_buf();
    let o = Command::new(py)
        .arg(root().join("scripts/train/train_variants.py"))
        .args(["--check", "esam-mini-sv300", "--out-dir"])
        .arg(dir.0.join("out"))
        .arg("--bin-dir")
        .arg(&bins)
        .arg("--data-dir")
        .arg(dir.0.join("data"))
        .current_dir(root())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(report["within"], true, "{report:#}");
}
