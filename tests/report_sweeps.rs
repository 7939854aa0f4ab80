//! Sweeps beyond retention and drift, and the explained gap, through `vlnbound run` and
//! `vlnbound report` on small synthetic runs: a base with two swept keys gets its SR table and
//! figure, one swept key (the core vocabulary's `core_k`) an "SR vs" table, and a real arm that
//! is one of the grid's configurations is predicted at that cell's SR, within its interval.
//! Needs the cdylibs: `cargo build --workspace`.

mod harness_common;

use std::path::{Path, PathBuf};
use std::process::Command;

use harness_common::bin;
use serde_json::Value;

fn require_plugins() {
    let dir = bin().parent().unwrap().to_path_buf();
    for lib in ["ideal_masking", "ideal_false_positives", "vocab_mapper"] {
        let lib = format!("libvlnbound_{lib}.so");
        assert!(dir.join(&lib).exists(), "{lib} missing in {}: run `cargo build --workspace` first", dir.display());
    }
}

/// Runs and reports `toml` in a scratch directory; the report directory and its JSON.
fn run_and_report(name: &str, toml: &str) -> (PathBuf, Value) {
    require_plugins();
    let d = vlnbound_testkit::scratch_dir("report-sweeps", name);
    let exp = d.join("exp.toml");
    std::fs::write(&exp, toml).unwrap();
    let out = d.join("run");
    harness_common::run(&exp, &out);
    let report = d.join("report");
    let o = Command::new(bin())
        .args(["report", &out.to_string_lossy(), "--out", &report.to_string_lossy()])
        .output()
        .unwrap();
    assert!(o.status.success(), "vlnbound report failed:\n{}", String::from_utf8_lossy(&o.stderr));
    let json = serde_json::from_slice(&std::fs::read(report.join("report.json")).unwrap()).unwrap();
    (report, json)
}

const GRID: &str = r#"
[experiment]
name = "sweeps-test"
seeds = [0]
audit_perception = true
[dataset]
kind = "synthetic"
seed = 5
houses = 6
split = "val_unseen"
[planner]
kind = "landmark"
params = { grounded = true }
[[arms]]
name = "grid"
[[arms.perception]]
plugin = "ideal-masking"
sweep = { retention = [0.25, 1.0] }
[[arms.perception]]
plugin = "ideal-false-positives"
sweep = { mean_per_viewpoint = [0.0, 3.0] }
[[arms]]
name = "twin"
role = "real"
[[arms.perception]]
plugin = "ideal-masking"
params = { retention = 1.0 }
[[arms.perception]]
plugin = "ideal-false-positives"
params = { mean_per_viewpoint = 3.0 }
"#;

fn sr(cell: &Value) -> f64 {
    cell["sr"]["value"].as_f64().unwrap()
}

#[test]
fn two_swept_keys_give_a_table_and_a_figure_and_a_twin_is_explained() {
    let (report, json) = run_and_report("grid", GRID);
    let grid = &json["grids"].as_array().unwrap()[0];
    assert_eq!((grid["base"].as_str(), grid["x_key"].as_str()), (Some("grid"), Some("retention")));
    assert_eq!(grid["y_key"], "mean_per_viewpoint");
    let cells = grid["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 4);
    let xy: Vec<(f64, f64)> = cells.iter().map(|c| (c["x"].as_f64().unwrap(), c["y"].as_f64().unwrap())).collect();
    assert_eq!(xy, vec![(0.25, 0.0), (1.0, 0.0), (0.25, 3.0), (1.0, 3.0)]);
    let readme = std::fs::read_to_string(report.join("README.md")).unwrap();
    assert!(readme.contains("## SR over retention x mean_per_viewpoint (`grid`)"), "{readme}");
    assert!(readme.contains("| mean_per_viewpoint | retention = 0.25 | retention = 1 |"), "{readme}");
    // Every cell's SR [CI] is in its row.
    for (row, y) in [("| 0 |", 0.0), ("| 3 |", 3.0)] {
        let line = readme.lines().find(|l| l.starts_with(row)).unwrap_or_else(|| panic!("no row {row}"));
        for c in cells.iter().filter(|c| c["y"].as_f64() == Some(y)) {
            let v = c["sr"]["value"].as_f64().unwrap();
            assert!(line.contains(&format!("{:.1} [", 100.0 * v)), "{line}");
        }
    }
    for ext in ["png", "svg"] {
        assert!(report.join(format!("fig_grid_grid.{ext}")).exists());
        assert!(report.join(format!("fig_explained_gap.{ext}")).exists());
    }
    assert!(readme.contains("![fig_grid_grid](fig_grid_grid.png)"));
    // The grid shares rho across cells: it is not a retention curve.
    assert!(json["retention"].as_array().unwrap().iter().all(|c| c["base"] != "grid"));
    // The twin runs the grid's (1.0, 3.0) configuration: predicted at that cell, within its interval.
    let gap = &json["gap"];
    assert_eq!(gap["grid_base"], "grid");
    let row = &gap["rows"].as_array().unwrap()[0];
    assert_eq!(row["arm"], "twin");
    let cell = cells.iter().find(|c| c["x"].as_f64() == Some(1.0) && c["y"].as_f64() == Some(3.0)).unwrap();
    let measured = row["sr"]["value"].as_f64().unwrap();
    assert_eq!(measured, sr(cell), "the twin is the same configuration on the same episodes");
    let p = &row["predicted"];
    let (v, lo, hi) = (p["value"].as_f64().unwrap(), p["lo"].as_f64().unwrap(), p["hi"].as_f64().unwrap());
    assert!((v - sr(cell)).abs() < 1e-6, "{row}");
    assert!(lo <= measured && measured <= hi && lo < hi, "{row}");
    assert!(row["clamped"].as_array().unwrap().is_empty(), "{row}");
    assert!(readme.contains("## Explained gap") && readme.contains("| twin |"), "{readme}");
}

#[test]
fn the_core_vocabulary_sweep_reports_sr_vs_core_k() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/paper_core_vocabulary_synthetic.toml");
    let toml = std::fs::read_to_string(path).unwrap().replace("houses = 40", "houses = 4");
    let (report, json) = run_and_report("core-k", &toml);
    let sweeps = json["sweeps"].as_array().unwrap();
    let bases: Vec<&str> = sweeps.iter().map(|c| c["base"].as_str().unwrap()).collect();
    assert_eq!(bases, ["default", "grounded"]);
    for c in sweeps {
        assert_eq!(c["key"], "core_k");
        let xs: Vec<f64> = c["points"].as_array().unwrap().iter().map(|p| p["x"].as_f64().unwrap()).collect();
        assert_eq!(xs, [5.0, 10.0, 20.0, 40.0, 100.0]);
    }
    let readme = std::fs::read_to_string(report.join("README.md")).unwrap();
    assert!(readme.contains("## SR vs core_k"), "{readme}");
    assert!(
        readme.contains("| core_k | default (`landmark`) | grounded (`landmark {\"grounded\":true}`) |"),
        "{readme}"
    );
    assert!(readme.lines().any(|l| l.starts_with("| 100 | ")), "{readme}");
    assert!(report.join("fig_sweep_core_k.png").exists());
    // Retention is fixed at 1 in every arm: no retention curve of repeated points.
    assert!(json["retention"].as_array().unwrap().is_empty(), "{}", json["retention"]);
}
