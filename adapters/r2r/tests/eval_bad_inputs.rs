//! Every class of bad input on a small crafted world: each error names the file and the item
//! (scan, viewpoint, instr_id), and JSON errors carry line and column.

mod eval_support;

use std::path::Path;

use eval_support::*;
use serde_json::json;
use vlnbound_core::Split;
use vlnbound_r2r::{Dataset, R2rError, evaluate, read_submission, resolve_data_dir};

/// Loads the crafted val_unseen and scores `preds_text`.
fn score(dir: &Path, preds_text: &str) -> Result<vlnbound_r2r::Evaluation, R2rError> {
    let dataset = Dataset::load(dir, Split::ValUnseen)?;
    let preds = write(dir, "preds.json", preds_text);
    let submission = read_submission(&preds)?;
    evaluate(&dataset, &preds, &submission)
}

fn reference_with(id: &str, trajectory: Vec<&'static str>) -> String {
    let mut entries = tiny_reference_entries();
    entries.iter_mut().find(|e| e.0 == id).unwrap().1 = trajectory;
    submission_owned(&entries)
}

#[test]
fn crafted_world_loads_and_scores() {
    let dir = tiny_world("loads");
    let dataset = Dataset::load(&dir, Split::ValUnseen).unwrap();
    assert_eq!(dataset.episodes().len(), 6);
    let g = dataset.graph("tiny").unwrap();
    // a, b, c, d, f are included; b-e goes to an excluded viewpoint.
    assert_eq!((g.len(), g.edge_count()), (5, 3));
    let ev = score(&dir, &submission_owned(&tiny_reference_entries())).unwrap();
    assert_eq!(ev.summary.episodes, 6);
    assert_eq!((ev.summary.sr, ev.summary.spl, ev.summary.nav_error_m), (1.0, 1.0, 0.0));
    assert!((ev.summary.trajectory_length_m - 5.5).abs() < 1e-12, "{}", ev.summary.trajectory_length_m);
}

#[test]
fn unknown_scan_names_split_file_scan_and_path() {
    let dir = scratch_dir("unknown-scan");
    let mut paths = tiny_paths();
    paths.push(path_record(7, "ghost", &["a", "b"], 3, Some(2.0)));
    write_world(&dir, &tiny_connectivity(), &paths);
    let e = Dataset::load(&dir, Split::ValUnseen).unwrap_err();
    assert!(matches!(e, R2rError::UnknownScan { .. }), "{e:?}");
    let m = e.to_string();
    assert!(m.contains("R2R_val_unseen.json") && m.contains("`ghost`") && m.contains("path_id 7"), "{m}");
    assert!(m.contains("ghost_connectivity.json"), "{m}");
}

#[test]
fn unknown_viewpoint_in_a_reference_path_names_path_and_viewpoint() {
    let dir = scratch_dir("unknown-vp-split");
    let mut paths = tiny_paths();
    paths[1]["path"] = json!(["a", "b", "zz"]);
    write_world(&dir, &tiny_connectivity(), &paths);
    let m = Dataset::load(&dir, Split::ValUnseen).unwrap_err().to_string();
    assert!(
        m.contains("R2R_val_unseen.json") && m.contains("path_id 2") && m.contains("`zz`") && m.contains("`tiny`"),
        "{m}"
    );
}

#[test]
fn unknown_or_excluded_viewpoint_in_a_trajectory_names_instr_id() {
    let dir = tiny_world("unknown-vp-preds");
    for (bad, vp) in [(vec!["a", "b", "zz"], "zz"), (vec!["a", "b", "e"], "e")] {
        let e = score(&dir, &reference_with("2_1", bad)).unwrap_err();
        assert!(matches!(e, R2rError::UnknownViewpoint { .. }), "{e:?}");
        let m = e.to_string();
        assert!(m.contains("preds.json") && m.contains("2_1") && m.contains(&format!("`{vp}`")), "{m}");
    }
}

#[test]
fn missing_instr_ids_are_counted_and_listed() {
    let dir = tiny_world("missing");
    let mut entries = tiny_reference_entries();
    entries.retain(|e| e.0 != "1_2" && e.0 != "2_0");
    let e = score(&dir, &submission_owned(&entries)).unwrap_err();
    let m = e.to_string();
    assert!(matches!(e, R2rError::MissingInstrIds { missing: 2, total: 6, .. }), "{m}");
    assert!(m.contains("preds.json") && m.contains("1_2") && m.contains("2_0") && m.contains("2 of 6"), "{m}");
}

#[test]
fn trajectory_not_starting_at_the_start_names_both_viewpoints() {
    let dir = tiny_world("wrong-start");
    let m = score(&dir, &reference_with("1_0", vec!["b", "c"])).unwrap_err().to_string();
    assert!(m.contains("preds.json") && m.contains("1_0") && m.contains("`a`") && m.contains("`b`"), "{m}");
}

#[test]
fn move_without_an_edge_names_the_pair() {
    let dir = tiny_world("no-edge");
    let m = score(&dir, &reference_with("2_2", vec!["a", "c", "d"])).unwrap_err().to_string();
    assert!(m.contains("preds.json") && m.contains("2_2") && m.contains("`a`") && m.contains("`c`"), "{m}");
    assert!(m.contains("no edge"), "{m}");
    // Standing still (a repeated viewpoint) is not a move.
    assert!(score(&dir, &reference_with("2_2", vec!["a", "a", "b", "b", "c", "d"])).is_ok());
}

#[test]
fn empty_or_malformed_trajectories_name_the_instr_id() {
    let dir = tiny_world("malformed-trajectory");
    let m = score(&dir, &reference_with("1_1", vec![])).unwrap_err().to_string();
    assert!(m.contains("1_1") && m.contains("empty"), "{m}");
    let text = submission_owned(&tiny_reference_entries()).replacen("[\n        \"a\"", "[\n        17", 1);
    let m = score(&dir, &text).unwrap_err().to_string();
    assert!(m.contains("preds.json") && m.contains("1_0") && m.contains("point 0"), "{m}");
}

#[test]
fn nan_or_null_pose_names_file_and_viewpoint() {
    let dir = scratch_dir("nan-pose");
    let text = serde_json::to_string(&tiny_connectivity()).unwrap();
    // The translation x of `c` (4.0): Python's json writes NaN for a float('nan').
    let broken = text.replacen("\"pose\":[1.0,0.0,0.0,4.0", "\"pose\":[1.0,0.0,0.0,NaN", 1);
    assert_ne!(broken, text);
    write_world(&dir, &tiny_connectivity(), &tiny_paths());
    write(&dir, "mp3d/connectivity/tiny_connectivity.json", &broken);
    let m = Dataset::load(&dir, Split::ValUnseen).unwrap_err().to_string();
    assert!(m.contains("tiny_connectivity.json") && m.contains("`c`") && m.contains("pose value 3"), "{m}");
    write(
        &dir,
        "mp3d/connectivity/tiny_connectivity.json",
        &text.replacen("\"pose\":[1.0,0.0,0.0,4.0", "\"pose\":[1.0,0.0,0.0,null", 1),
    );
    let m = Dataset::load(&dir, Split::ValUnseen).unwrap_err().to_string();
    assert!(m.contains("tiny_connectivity.json") && m.contains("`c`"), "{m}");
}

#[test]
fn asymmetric_unobstructed_names_both_viewpoints() {
    let dir = scratch_dir("asymmetric");
    let mut conn = tiny_connectivity();
    conn[2]["unobstructed"][3] = json!(false); // c -> d closed, d -> c open
    write_world(&dir, &conn, &tiny_paths());
    let m = Dataset::load(&dir, Split::ValUnseen).unwrap_err().to_string();
    assert!(m.contains("tiny_connectivity.json") && m.contains("`d` -> `c` is open"), "{m}");
}

#[test]
fn malformed_json_reports_file_line_and_column() {
    let dir = tiny_world("malformed-json");
    // Split file: a trailing comma on line 2.
    write(&dir, "r2r/R2R_val_unseen.json", "[\n  {\"path_id\": 1,, \"scan\": \"tiny\"}\n]");
    let e = Dataset::load(&dir, Split::ValUnseen).unwrap_err();
    assert!(matches!(e, R2rError::Json { line: 2, column: 17, .. }), "{e:?}");
    assert!(e.to_string().contains("R2R_val_unseen.json:2:17"), "{e}");
    // Predictions: truncated.
    let dir = tiny_world("malformed-preds");
    let text = submission_owned(&tiny_reference_entries());
    let e = score(&dir, &text[..text.len() / 2]).unwrap_err();
    assert!(matches!(e, R2rError::Json { .. }) && e.to_string().contains("preds.json:"), "{e}");
    // Connectivity: a field of the wrong type names its place.
    let dir = tiny_world("malformed-conn");
    write(&dir, "mp3d/connectivity/tiny_connectivity.json", "[{\"image_id\": \"a\",\n \"included\": \"yes\"}]");
    let e = Dataset::load(&dir, Split::ValUnseen).unwrap_err();
    assert!(e.to_string().contains("tiny_connectivity.json:2:"), "{e}");
}

#[test]
fn test_split_loads_without_distance_but_cannot_be_scored() {
    let dir = tiny_world("test-split");
    let dataset = Dataset::load(&dir, Split::Test).unwrap();
    assert_eq!(dataset.episodes().len(), 3);
    assert_eq!(dataset.episodes()[0].distance_m, None);
    let preds = write(&dir, "preds.json", &submission(&[("9_0", &["a"]), ("9_1", &["a"]), ("9_2", &["a"])]));
    let e = evaluate(&dataset, &preds, &read_submission(&preds).unwrap()).unwrap_err();
    assert!(matches!(e, R2rError::NoGoals { .. }) && e.to_string().contains("test"), "{e}");
}

#[test]
fn unknown_and_repeated_entries_are_ignored_not_fatal() {
    let dir = tiny_world("ignored");
    let mut entries = tiny_reference_entries();
    // A repeat of 1_0 with an invalid trajectory, and unknown ids with garbage trajectories.
    entries.push(("1_0".into(), vec!["d"]));
    entries.push(("99_0".into(), vec!["zz"]));
    let mut text = submission_owned(&entries);
    text.insert_str(1, "{\"instr_id\": 5, \"trajectory\": 3},{\"instr_id\": \"1_9\"},");
    let ev = score(&dir, &text).unwrap();
    assert_eq!(ev.summary.episodes, 6);
    assert_eq!(ev.summary.sr, 1.0);
    assert_eq!(ev.ignored_duplicates.count, 1);
    assert_eq!(ev.ignored_duplicates.examples, vec!["1_0"]);
    assert_eq!(ev.ignored_unknown.count, 3);
    assert!(ev.ignored_unknown.examples.contains(&"99_0".to_string()));
}

#[test]
fn python_style_nan_headings_are_accepted() {
    let dir = tiny_world("nan-heading");
    let text = submission_owned(&tiny_reference_entries()).replace("0.5", "NaN").replacen("0.0", "-Infinity", 1);
    assert!(text.contains("NaN"));
    let ev = score(&dir, &text).unwrap();
    assert_eq!((ev.summary.episodes, ev.summary.sr), (6, 1.0));
}

#[test]
fn a_fourth_instruction_is_not_scored_as_in_the_official_evaluation() {
    let dir = scratch_dir("fourth");
    let mut paths = tiny_paths();
    paths[0] = path_record(1, "tiny", &["a", "b", "c"], 4, Some(4.0));
    write_world(&dir, &tiny_connectivity(), &paths);
    assert_eq!(Dataset::load(&dir, Split::ValUnseen).unwrap().episodes().len(), 7);
    let ev = score(&dir, &submission_owned(&tiny_reference_entries())).unwrap();
    assert_eq!((ev.summary.episodes, ev.unscored_instructions), (6, 1));
    let mut entries = tiny_reference_entries();
    entries.push(("1_3".into(), vec!["f"]));
    let ev = score(&dir, &submission_owned(&entries)).unwrap();
    assert_eq!((ev.summary.episodes, ev.ignored_unknown.count), (6, 1));
}

#[test]
fn data_dir_comes_from_the_flag_else_the_environment() {
    assert_eq!(resolve_data_dir(Some(Path::new("/x/y"))).unwrap(), Path::new("/x/y"));
    let m = R2rError::NoDataDir.to_string();
    assert!(m.contains("--data") && m.contains("VLNBOUND_DATA") && m.contains("synthetic"), "{m}");
}
