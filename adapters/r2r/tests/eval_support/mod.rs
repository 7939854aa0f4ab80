//! Shared helpers of the eval / data tests: the real data directory, scratch directories and a
//! small crafted world in the R2R layout.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use serde_json::{Value, json};

#[allow(unused_imports)]
pub use vlnbound_testkit::data_dir;

/// A fresh empty directory under the system temp dir, unique to this test.
pub fn scratch_dir(name: &str) -> PathBuf {
    vlnbound_testkit::scratch_dir("r2r-eval", name)
}

/// Writes `text` to `dir/rel`, creating parent directories; returns the path.
pub fn write(dir: &Path, rel: &str, text: &str) -> PathBuf {
    let p = dir.join(rel);
    std::fs::create_dir_all(p.parent().unwrap()).unwrap();
    std::fs::write(&p, text).unwrap();
    p
}

/// Viewpoints of the crafted scan `tiny`: id, position, included. `e` is excluded and `f`
/// has no edge.
pub const TINY: [(&str, [f64; 3], bool); 6] = [
    ("a", [0.0, 0.0, 1.5], true),
    ("b", [2.0, 0.0, 1.5], true),
    ("c", [4.0, 0.0, 1.5], true),
    ("d", [4.0, 3.0, 1.5], true),
    ("e", [9.0, 9.0, 1.5], false),
    ("f", [20.0, 0.0, 1.5], true),
];

/// Edges of `tiny` (a-b, b-c, c-d, and b-e to an excluded viewpoint).
pub const TINY_EDGES: [(usize, usize); 4] = [(0, 1), (1, 2), (2, 3), (1, 4)];

/// The connectivity records of `tiny` as JSON values.
pub fn tiny_connectivity() -> Vec<Value> {
    let n = TINY.len();
    TINY.iter()
        .enumerate()
        .map(|(i, (id, p, included))| {
            let mut pose = vec![0.0; 16];
            pose[0] = 1.0;
            pose[5] = 1.0;
            pose[10] = 1.0;
            pose[15] = 1.0;
            pose[3] = p[0];
            pose[7] = p[1];
            pose[11] = p[2];
            let unobstructed: Vec<bool> =
                (0..n).map(|j| TINY_EDGES.iter().any(|&(a, b)| (a, b) == (i, j) || (b, a) == (i, j))).collect();
            json!({"image_id": id, "pose": pose, "included": included, "visible": unobstructed.clone(),
                   "unobstructed": unobstructed, "height": 1.5})
        })
        .collect()
}

/// One path record of a split file.
pub fn path_record(path_id: u64, scan: &str, path: &[&str], instructions: usize, distance: Option<f64>) -> Value {
    let mut v = json!({
        "path_id": path_id, "scan": scan, "heading": 1.0, "path": path,
        "instructions": (0..instructions).map(|k| format!("instruction {k} of path {path_id}")).collect::<Vec<_>>(),
    });
    if let Some(d) = distance {
        v["distance"] = json!(d);
    }
    v
}

/// The paths of the crafted val_unseen split: 1 = a,b,c (4 m); 2 = a,b,c,d (7 m).
pub fn tiny_paths() -> Vec<Value> {
    vec![
        path_record(1, "tiny", &["a", "b", "c"], 3, Some(4.0)),
        path_record(2, "tiny", &["a", "b", "c", "d"], 3, Some(7.0)),
    ]
}

/// Writes the crafted world (connectivity of `tiny`, val_unseen and test splits) into a fresh
/// scratch directory and returns it.
pub fn tiny_world(name: &str) -> PathBuf {
    let dir = scratch_dir(name);
    write_world(&dir, &tiny_connectivity(), &tiny_paths());
    dir
}

/// Writes `tiny`'s connectivity and a val_unseen split of `paths` (and a test split).
pub fn write_world(dir: &Path, connectivity: &[Value], paths: &[Value]) {
    write(dir, "mp3d/connectivity/tiny_connectivity.json", &serde_json::to_string(connectivity).unwrap());
    write(dir, "r2r/R2R_val_unseen.json", &serde_json::to_string_pretty(paths).unwrap());
    let test = vec![path_record(9, "tiny", &["a"], 3, None)];
    write(dir, "r2r/R2R_test.json", &serde_json::to_string_pretty(&test).unwrap());
}

/// A submission: `(instr_id, viewpoints)` entries with heading 0.5 and elevation 0.
pub fn submission(entries: &[(&str, &[&str])]) -> String {
    let v: Vec<Value> = entries
        .iter()
        .map(|(id, vps)| json!({"instr_id": id, "trajectory": vps.iter().map(|vp| json!([vp, 0.5, 0.0])).collect::<Vec<_>>()}))
        .collect();
    serde_json::to_string_pretty(&v).unwrap()
}

/// The reference-path submission of the crafted val_unseen split.
pub fn tiny_reference_entries() -> Vec<(String, Vec<&'static str>)> {
    let mut out = Vec::new();
    for k in 0..3 {
        out.push((format!("1_{k}"), vec!["a", "b", "c"]));
        out.push((format!("2_{k}"), vec!["a", "b", "c", "d"]));
    }
    out
}

/// [`submission`] of owned entries.
pub fn submission_owned(entries: &[(String, Vec<&str>)]) -> String {
    let borrowed: Vec<(&str, &[&str])> = entries.iter().map(|(id, v)| (id.as_str(), v.as_slice())).collect();
    submission(&borrowed)
}
