//! `vlnbound eval` as a command: where the data comes from, what it prints and writes, and
//! its errors.

mod eval_common;

use eval_common::*;
use serde_json::Value;

#[test]
fn without_a_data_directory_the_error_says_how_to_get_one() {
    let dir = mini_world("cli-no-data");
    let preds = mini_submission(&dir, &["a", "b", "c"]);
    let out = vlnbound(&["eval", "--preds"]).arg(&preds).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--data") && err.contains("VLNBOUND_DATA") && err.contains("synthetic world needs no data"),
        "{err}"
    );
}

#[test]
fn the_data_directory_comes_from_the_environment_or_the_flag() {
    let dir = mini_world("cli-env");
    let preds = mini_submission(&dir, &["a", "b", "c"]);
    let out = vlnbound(&["eval", "--preds"]).arg(&preds).env("VLNBOUND_DATA", &dir).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // --data wins over the environment.
    let out = vlnbound(&["eval", "--preds"])
        .arg(&preds)
        .arg("--data")
        .arg(&dir)
        .env("VLNBOUND_DATA", "/nonexistent")
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn prints_the_table_and_writes_json_atomically() {
    let dir = mini_world("cli-table");
    // Overshoot and come back: a b c b c (TL 8 m, shortest 4 m).
    let preds = mini_submission(&dir, &["a", "b", "c", "b", "c"]);
    let json_out = dir.join("out").join("eval.json");
    std::fs::create_dir_all(json_out.parent().unwrap()).unwrap();
    let out = run_eval(&dir, "val_unseen", &preds, Some(&json_out));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let table = String::from_utf8_lossy(&out.stdout);
    for row in [
        "SR (%)",
        "OSR (%)",
        "SPL (%)",
        "NE (m)",
        "oracle error (m)",
        "TL (m)",
        "nDTW (%)",
        "SDTW (%)",
        "CLS (%)",
        "steps",
        "episodes",
    ] {
        assert!(table.contains(row), "{row} missing from\n{table}");
    }
    let row = |name: &str| {
        table.lines().find(|l| l.trim_start().starts_with(name)).unwrap().split_whitespace().last().unwrap().to_string()
    };
    assert_eq!(row("SR (%)"), "100.00");
    assert_eq!(row("SPL (%)"), "50.00");
    assert_eq!(row("TL (m)"), "8.000");
    assert_eq!(row("steps"), "4.00");
    assert_eq!(row("episodes"), "3");
    let v: Value = serde_json::from_slice(&std::fs::read(&json_out).unwrap()).unwrap();
    assert_eq!(v["summary"]["episodes"], 3);
    assert_eq!(v["summary"]["spl"], 0.5);
    assert_eq!(v["episodes"].as_array().unwrap().len(), 3);
    assert_eq!(v["episodes"][0]["instr_id"], "1_0");
    assert_eq!(v["episodes"][0]["trajectory_length_m"], 8.0);
    // Only the output itself is left in its directory (the temporary file was renamed).
    assert_eq!(std::fs::read_dir(json_out.parent().unwrap()).unwrap().count(), 1);
}

#[test]
fn the_test_split_cannot_be_scored() {
    let dir = mini_world("cli-test-split");
    let preds = mini_submission(&dir, &["a"]);
    let out = run_eval(&dir, "test", &preds, None);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("`test` has no goal"), "{err}");
}

#[test]
fn errors_name_the_file_and_the_instruction() {
    let dir = mini_world("cli-errors");
    let preds = mini_submission(&dir, &["a", "c"]);
    let out = run_eval(&dir, "val_unseen", &preds, None);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("mini_preds.json") && err.contains("1_0") && err.contains("no edge"), "{err}");
    let out = run_eval(&dir, "nonsense", &preds, None);
    assert!(String::from_utf8_lossy(&out.stderr).contains("`nonsense` is not one of"));
}

#[test]
fn reference_paths_score_perfectly_on_val_unseen() {
    let Some(data) = data_dir() else { return };
    let dataset = vlnbound_r2r::Dataset::load(&data, vlnbound_core::Split::ValUnseen).unwrap();
    let dir = scratch_dir("cli-reference");
    let preds = write_submission(&dir, "reference.json", &submission(&dataset, 11, |_| Kind::Reference));
    let json_out = dir.join("eval.json");
    let out = run_eval(&data, "val_unseen", &preds, Some(&json_out));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s = &serde_json::from_slice::<Value>(&std::fs::read(&json_out).unwrap()).unwrap()["summary"];
    assert_eq!((s["sr"].as_f64(), s["osr"].as_f64(), s["ne_m"].as_f64()), (Some(1.0), Some(1.0), Some(0.0)));
    assert_eq!((s["spl_ref"].as_f64(), s["episodes"].as_u64()), (Some(1.0), Some(2349)));
    // Official SPL is below 1 on the 8 reference paths that are longer than the shortest path.
    let spl = s["spl"].as_f64().unwrap();
    assert!(spl < 1.0 && spl > 0.99, "{spl}");
}
