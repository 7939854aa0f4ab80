//! The Python side of the process protocol, run for real: the SDK's own test suite (with and
//! without numpy), the examples' tests, the Python planner through `vlnbound run` beside the
//! built-in planner, and the Python ONNX detector through `vlnbound run` and the conformance
//! suite. Skipped with a notice without the project's Python environment, unless
//! `VLNBOUND_REQUIRE_PYTHON=1` (CI).

mod harness_common;

use std::path::{Path, PathBuf};
use std::process::Command;

use harness_common::{assert_valid_trajectories, bin, results, summary_arm};
use vlnbound_core::Split;

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// `python -m unittest discover -s DIR` (with `env`), which must pass; returns its report.
fn unittest(python: &Path, dir: &str, env: &[(&str, &str)]) -> String {
    let o = Command::new(python)
        .args(["-m", "unittest", "discover", "-s", dir])
        .current_dir(repo())
        .env("VLNBOUND_BIN", bin())
        .envs(env.iter().copied())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "unittest in {dir}:\n{err}");
    err
}

/// The number of tests a unittest report ran, and how many it skipped.
fn counts(report: &str) -> (usize, usize) {
    let ran = report.lines().find_map(|l| l.strip_prefix("Ran ")?.split(' ').next()?.parse().ok()).unwrap_or(0);
    let skipped = report.split("skipped=").nth(1).and_then(|r| r.split(')').next()?.parse().ok()).unwrap_or(0);
    (ran, skipped)
}

#[test]
fn the_python_sdk_and_example_suites_pass_with_and_without_numpy() {
    let Some(python) = vlnbound_testkit::python("the Python SDK's tests") else { return };
    let (ran, skipped) = counts(&unittest(&python, "plugins/sdk-python/tests", &[]));
    assert!(ran >= 60 && skipped == 0, "the SDK suite ran {ran}, skipped {skipped}");
    // Blobs as `Blob` objects, numpy installed but switched off.
    let (ran_off, _) = counts(&unittest(&python, "plugins/sdk-python/tests", &[("VLNBOUND_PLUGIN_NUMPY", "0")]));
    assert_eq!(ran_off, ran);
    // A Python without numpy at all, when the machine has one (numpy is optional).
    let bare = Command::new("python3").args(["-c", "import numpy"]).output();
    if bare.is_ok_and(|o| !o.status.success()) {
        let (ran_bare, skipped_bare) = counts(&unittest(Path::new("python3"), "plugins/sdk-python/tests", &[]));
        assert_eq!(ran_bare, ran);
        assert!(skipped_bare > 0, "the numpy-only tests say so without numpy");
    }
    let (ran, _) = counts(&unittest(&python, "examples/python-planner", &[]));
    assert!(ran >= 5, "planner example: {ran}");
    // The detector's tests compare its features with the Rust exporter, built beside `bin()`.
    let exporter = bin().parent().map(|d| d.join("examples/training_data")).unwrap_or_default();
    let exporter = exporter.to_string_lossy().into_owned();
    let (ran, skipped) = counts(&unittest(&python, "examples/python-detector", &[("VLNBOUND_EXPORTER", &exporter)]));
    assert!(ran >= 5 && skipped == 0, "detector example: ran {ran}, skipped {skipped}");
}

fn run_example(name: &str, out: &Path) {
    let o = Command::new(bin())
        .args(["run"])
        .arg(repo().join(format!("examples/{name}/experiment.toml")))
        .arg("--out")
        .arg(out)
        .arg("-q")
        .output()
        .unwrap();
    assert!(o.status.success(), "{name}: {}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn the_python_planner_runs_beside_the_built_in_planner_on_the_same_episodes() {
    let Some(_) = vlnbound_testkit::python("the Python planner example") else { return };
    let dir = vlnbound_testkit::TempDir::new("python", "planner");
    let out = dir.0.join("run");
    run_example("python-planner", &out);
    let lines = results(&out);
    assert!(lines.iter().all(|r| r["outcome"] != "failed"), "no failed episode");
    assert_valid_trajectories(&lines, 7, 20, Split::ValUnseen);
    let py: Vec<_> = lines.iter().filter(|r| r["arm"].as_str().is_some_and(|a| a.starts_with("py-landmark"))).collect();
    let builtin = lines.iter().filter(|r| r["arm"].as_str().is_some_and(|a| a.starts_with("landmark["))).count();
    assert_eq!(py.len(), builtin, "the same episodes");
    // It makes decisions of its own: it reaches goals, and its plan calls are counted.
    let arm = summary_arm(&out, "py-landmark[retention=1.0]");
    assert!(arm["sr"]["value"].as_f64().unwrap() > 0.05, "{arm}");
}

#[test]
fn the_python_onnx_detector_runs_on_frames_and_passes_the_conformance_suite() {
    let Some(python) = vlnbound_testkit::python("the Python detector example") else { return };
    let dir = vlnbound_testkit::TempDir::new("python", "detector");
    let out = dir.0.join("run");
    run_example("python-detector", &out);
    let lines = results(&out);
    assert!(lines.iter().all(|r| r["outcome"] != "failed"), "no failed episode");
    // The loop audited the detector against the sensor-visible ideal objects.
    let arm = summary_arm(&out, "py-detector");
    let s_match = arm["s_match"].as_f64().unwrap();
    assert!(s_match > 0.1 && s_match < 1.0, "a real detector matches some objects, not all: {s_match}");
    // On the plugin path as a plugin file: `plugins check` finds it by name and runs the suite.
    let plugins = dir.0.join("plugins");
    std::fs::create_dir_all(&plugins).unwrap();
    let script: PathBuf = repo().join("examples/python-detector/detector.py");
    let toml = format!("command = [{:?}, {:?}]\n", python.display().to_string(), script.display().to_string());
    std::fs::write(plugins.join("py-detector.plugin.toml"), toml).unwrap();
    let o =
        Command::new(bin()).args(["plugins", "check", "py-detector", "--plugin-dir"]).arg(&plugins).output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "conformance: {text}");
    assert!(text.contains("py-detector"), "{text}");
}
