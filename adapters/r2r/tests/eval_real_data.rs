//! Real-data checks of the loaders and the evaluation (need `VLNBOUND_DATA`; see the brief's
//! VLNBOUND_REQUIRE_DATA rule in `eval_support::data_dir`).

mod eval_support;

use std::collections::BTreeSet;
use std::path::Path;

use eval_support::*;
use vlnbound_core::{Prediction, Split, TrajectoryPoint};
use vlnbound_r2r::check::check_data_dir;
use vlnbound_r2r::connectivity::connectivity_path;
use vlnbound_r2r::{Dataset, Submission, evaluate};

/// Per path of a split: (path_id, reference length, shortest-path distance, `distance` field).
fn path_lengths(dataset: &Dataset) -> Vec<(u64, f64, f64, f64)> {
    let mut seen = BTreeSet::new();
    let mut out = Vec::new();
    for (i, e) in dataset.episodes().iter().enumerate() {
        if !seen.insert(e.path_id) {
            continue;
        }
        let g = dataset.graph(&e.scan).unwrap();
        let r = dataset.reference(i);
        let length: f64 = r.windows(2).map(|w| g.edge_length(w[0], w[1]).expect("reference paths follow edges")).sum();
        out.push((e.path_id, length, g.distance(r[0], r[r.len() - 1]), e.distance_m.unwrap()));
    }
    out
}

#[test]
fn distance_field_agrees_with_shortest_paths_in_every_split() {
    let Some(data) = data_dir() else { return };
    for split in [Split::Train, Split::ValSeen, Split::ValUnseen] {
        let dataset = Dataset::load(&data, split).unwrap();
        let lengths = path_lengths(&dataset);
        let mut detours = Vec::new();
        let mut worst_shortest = 0.0f64;
        for &(path_id, length, shortest, distance) in &lengths {
            // The field is the reference path length, rounded to centimetres.
            assert!(
                (distance - length).abs() <= 0.01,
                "{split} path_id {path_id}: distance {distance} vs length {length}"
            );
            if length - shortest > 1e-6 {
                detours.push(length - shortest);
            } else {
                assert!((distance - shortest).abs() <= 0.01, "{split} path_id {path_id}: {distance} vs {shortest}");
                worst_shortest = worst_shortest.max((distance - shortest).abs());
            }
        }
        let longest = detours.iter().copied().fold(0.0, f64::max);
        println!(
            "{split}: {} paths; `distance` within {worst_shortest:.4} m of the shortest path on the {} shortest \
             reference paths; {} reference paths are longer than the shortest path (by up to {longest:.2} m)",
            lengths.len(),
            lengths.len() - detours.len(),
            detours.len()
        );
        if split == Split::ValUnseen {
            // The data README: 8 of 783 val_unseen reference paths are longer, by up to 3.71 m.
            assert_eq!((lengths.len(), detours.len()), (783, 8));
            assert!((longest - 3.71).abs() < 0.005, "{longest}");
        }
    }
}

#[test]
fn val_unseen_has_the_documented_size() {
    let Some(data) = data_dir() else { return };
    let dataset = Dataset::load(&data, Split::ValUnseen).unwrap();
    assert_eq!(dataset.episodes().len(), 2349);
    assert_eq!(dataset.graphs().len(), 11);
    assert!(
        dataset
            .episodes()
            .iter()
            .all(|e| e.instr_id == format!("{}_{}", e.path_id, &e.instr_id[e.instr_id.len() - 1..]))
    );
}

fn predictions(dataset: &Dataset, trajectory: impl Fn(usize) -> Vec<String>) -> Vec<Prediction> {
    (0..dataset.episodes().len())
        .map(|i| Prediction {
            instr_id: dataset.episodes()[i].instr_id.clone(),
            trajectory: trajectory(i).into_iter().map(TrajectoryPoint::at).collect(),
        })
        .collect()
}

#[test]
fn reference_path_agent_succeeds_everywhere_on_val_unseen() {
    let Some(data) = data_dir() else { return };
    let dataset = Dataset::load(&data, Split::ValUnseen).unwrap();
    let preds = predictions(&dataset, |i| dataset.episodes()[i].path.clone());
    let ev = evaluate(&dataset, Path::new("reference.json"), &Submission::from_predictions(&preds)).unwrap();
    let s = ev.summary;
    assert_eq!((s.episodes, s.sr, s.osr, s.nav_error_m, s.oracle_error_m), (2349, 1.0, 1.0, 0.0, 0.0));
    assert_eq!((s.spl_ref, s.ndtw, s.sdtw, s.cls), (1.0, 1.0, 1.0, 1.0));
    // Official SPL divides by the shortest path: it is 1 exactly where the reference path is a
    // shortest path, and d / L on the 8 detour paths (24 episodes).
    let mut expected_spl = 0.0;
    let mut below_one = 0;
    for r in &ev.episodes {
        let m = &r.metrics;
        let spl = m.shortest_path_m / m.trajectory_length_m;
        assert!((m.spl - spl.min(1.0)).abs() < 1e-12, "{}", r.instr_id);
        below_one += (m.spl < 1.0 - 1e-12) as usize;
        expected_spl += spl.min(1.0);
    }
    assert_eq!(below_one, 24);
    assert!((s.spl - expected_spl / 2349.0).abs() < 1e-12);
}

#[test]
fn shortest_path_agent_has_spl_one_on_val_unseen() {
    let Some(data) = data_dir() else { return };
    let dataset = Dataset::load(&data, Split::ValUnseen).unwrap();
    let preds = predictions(&dataset, |i| {
        let g = dataset.graph(&dataset.episodes()[i].scan).unwrap();
        let r = dataset.reference(i);
        g.path(r[0], r[r.len() - 1]).unwrap().into_iter().map(|v| g.id(v).to_string()).collect()
    });
    let ev = evaluate(&dataset, Path::new("shortest.json"), &Submission::from_predictions(&preds)).unwrap();
    let s = ev.summary;
    assert_eq!((s.sr, s.osr, s.nav_error_m), (1.0, 1.0, 0.0));
    assert!((s.spl - 1.0).abs() < 1e-12, "{}", s.spl);
}

/// A scratch copy of the data layout for val_unseen: symlinks to the real files, except
/// those the caller then overwrites.
fn linked_copy(data: &Path, name: &str) -> std::path::PathBuf {
    let dir = scratch_dir(name);
    std::fs::create_dir_all(dir.join("r2r")).unwrap();
    std::fs::create_dir_all(dir.join("mp3d/connectivity")).unwrap();
    std::os::unix::fs::symlink(data.join("r2r/R2R_val_unseen.json"), dir.join("r2r/R2R_val_unseen.json")).unwrap();
    let dataset = Dataset::load(data, Split::ValUnseen).unwrap();
    for scan in dataset.graphs().keys() {
        std::os::unix::fs::symlink(connectivity_path(data, scan), connectivity_path(&dir, scan)).unwrap();
    }
    dir
}

#[test]
fn modified_copies_of_real_files_are_rejected_naming_the_item() {
    let Some(data) = data_dir() else { return };
    // A reference path through a viewpoint that does not exist.
    let dir = linked_copy(&data, "real-bad-split");
    let text = std::fs::read_to_string(data.join("r2r/R2R_val_unseen.json")).unwrap();
    let broken = text.replacen("\"f33c718aaf2c41469389a87944442c62\"", "\"0000feedface\"", 1);
    assert_ne!(broken, text);
    std::fs::remove_file(dir.join("r2r/R2R_val_unseen.json")).unwrap();
    write(&dir, "r2r/R2R_val_unseen.json", &broken);
    let m = Dataset::load(&dir, Split::ValUnseen).unwrap_err().to_string();
    assert!(m.contains("R2R_val_unseen.json") && m.contains("path_id 4332") && m.contains("`0000feedface`"), "{m}");

    // A NaN in the pose of a real viewpoint.
    let dir = linked_copy(&data, "real-nan-pose");
    let conn = connectivity_path(&data, "8194nk5LbLH");
    let text = std::fs::read_to_string(&conn).unwrap();
    let records: Vec<serde_json::Value> = serde_json::from_str(&text).unwrap();
    let victim = records[1]["image_id"].as_str().unwrap().to_string();
    let translation_x = records[1]["pose"][3].to_string();
    let at = text.find(&format!("\"{victim}\"")).unwrap();
    let broken = format!("{}{}", &text[..at], text[at..].replacen(&format!(",{translation_x},"), ",NaN,", 1));
    assert_ne!(broken, text);
    std::fs::remove_file(connectivity_path(&dir, "8194nk5LbLH")).unwrap();
    std::fs::write(connectivity_path(&dir, "8194nk5LbLH"), broken).unwrap();
    let m = Dataset::load(&dir, Split::ValUnseen).unwrap_err().to_string();
    assert!(m.contains("8194nk5LbLH_connectivity.json") && m.contains(&format!("`{victim}`")), "{m}");
}

#[test]
fn data_check_passes_on_the_real_data() {
    let Some(data) = data_dir() else { return };
    let report = check_data_dir(&data);
    assert!(report.is_ok(), "{:#?}", report.problems);
    let c = &report.counts;
    println!("{c:?}");
    assert_eq!(c.scans, 90);
    assert_eq!(c.paths.get("val_unseen"), Some(&783));
    assert_eq!(c.episodes.get("val_unseen"), Some(&2349));
    assert_eq!(c.detour_paths.get("val_unseen"), Some(&8));
    assert!(c.viewpoints > 10_000 && c.edges > c.viewpoints, "{c:?}");
}
