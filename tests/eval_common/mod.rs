//! Shared helpers of the `eval_*` and `data_*` integration tests: the data directory, scratch
//! directories, submission generators, and running `vlnbound` and the Python reference.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};
use vlnbound_core::NavGraph;
use vlnbound_core::graph::NodeIdx;
use vlnbound_r2r::Dataset;

#[allow(unused_imports)]
pub use vlnbound_testkit::data_dir;

/// A fresh empty directory under the system temp dir, unique to this test.
pub fn scratch_dir(name: &str) -> PathBuf {
    vlnbound_testkit::scratch_dir("cli", name)
}

/// `vlnbound` with `args`, `VLNBOUND_DATA` removed from its environment.
pub fn vlnbound(args: &[&str]) -> Command {
    let mut c = Command::new(vlnbound_testkit::vlnbound_bin!());
    c.args(args).env_remove("VLNBOUND_DATA");
    c
}

/// Runs `vlnbound eval` and returns its output.
pub fn run_eval(data: &Path, split: &str, preds: &Path, json_out: Option<&Path>) -> Output {
    let mut c = vlnbound(&["eval", "--split", split]);
    c.arg("--preds").arg(preds).arg("--data").arg(data);
    if let Some(j) = json_out {
        c.arg("--json").arg(j);
    }
    c.output().unwrap()
}

/// Runs the Python reference evaluator (shortest paths on first use when `lazy`).
pub fn run_reference(data: &Path, split: &str, preds: &Path, lazy: bool) -> Output {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/reference/r2r_eval.py");
    let mut c = Command::new("python3");
    c.arg(script).args(["--split", split]).arg("--preds").arg(preds).arg("--data").arg(data);
    if lazy {
        c.arg("--lazy");
    }
    c.output().expect("python3 must be installed to run the reference evaluator")
}

/// Kinds of generated trajectories.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// The reference path.
    Reference,
    /// One shortest path start -> goal.
    Shortest,
    /// Only the start.
    StopAtStart,
    /// A random walk along edges of `0..=max` moves, with random stays in place.
    RandomWalk(usize),
    /// The reference path, then 1-3 random moves on.
    Overshoot,
    /// The reference path, back one viewpoint and forward again, with a stay.
    LoopBack,
}

/// A trajectory of `kind` for a reference path (node indices of `g`).
pub fn trajectory(g: &NavGraph, reference: &[NodeIdx], kind: Kind, rng: &mut ChaCha8Rng) -> Vec<NodeIdx> {
    let (start, goal) = (reference[0], reference[reference.len() - 1]);
    let walk = |from: Vec<NodeIdx>, moves: usize, rng: &mut ChaCha8Rng| {
        let mut t = from;
        for _ in 0..moves {
            let here = *t.last().unwrap();
            if rng.random_bool(0.2) {
                t.push(here); // turn in place
                continue;
            }
            let nbrs = g.neighbors(here);
            if nbrs.is_empty() {
                break;
            }
            t.push(nbrs[rng.random_range(0..nbrs.len())].0);
        }
        t
    };
    match kind {
        Kind::Reference => reference.to_vec(),
        Kind::Shortest => g.path(start, goal).unwrap(),
        Kind::StopAtStart => vec![start],
        Kind::RandomWalk(max) => {
            let moves = rng.random_range(0..=max);
            walk(vec![start], moves, rng)
        }
        Kind::Overshoot => {
            let moves = rng.random_range(1..=3);
            walk(reference.to_vec(), moves, rng)
        }
        Kind::LoopBack => {
            let mut t = reference.to_vec();
            if reference.len() >= 2 {
                t.push(reference[reference.len() - 2]);
                t.push(reference[reference.len() - 2]);
                t.push(goal);
            }
            t
        }
    }
}

/// A submission entry with random heading and elevation values.
pub fn entry(g: &NavGraph, instr_id: &str, nodes: &[NodeIdx], rng: &mut ChaCha8Rng) -> Value {
    let points: Vec<Value> = nodes
        .iter()
        .map(|&v| json!([g.id(v), rng.random_range(0.0..std::f64::consts::TAU), rng.random_range(-0.5..0.5)]))
        .collect();
    json!({"instr_id": instr_id, "trajectory": points})
}

/// A whole-split submission: each episode gets a trajectory of `kind_of(rng)`.
pub fn submission(dataset: &Dataset, seed: u64, kind_of: impl Fn(&mut ChaCha8Rng) -> Kind) -> Vec<Value> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    dataset
        .episodes()
        .iter()
        .enumerate()
        .map(|(i, e)| {
            let g = dataset.graph(&e.scan).unwrap();
            let kind = kind_of(&mut rng);
            let nodes = trajectory(g, dataset.reference(i), kind, &mut rng);
            entry(g, &e.instr_id, &nodes, &mut rng)
        })
        .collect()
}

/// Writes a submission to `dir/name` and returns the path.
pub fn write_submission(dir: &Path, name: &str, entries: &[Value]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, serde_json::to_string(entries).unwrap()).unwrap();
    p
}

/// Writes a minimal crafted world (scan `mini`: a - b - c, 2 m apart; one val_unseen path
/// a, b, c with 3 instructions; a test split) into a fresh scratch directory.
pub fn mini_world(name: &str) -> PathBuf {
    let dir = scratch_dir(name);
    let pose = |x: f64| json!([1, 0, 0, x, 0, 1, 0, 0, 0, 0, 1, 1.5, 0, 0, 0, 1]);
    let conn = json!([
        {"image_id": "a", "pose": pose(0.0), "included": true, "unobstructed": [false, true, false]},
        {"image_id": "b", "pose": pose(2.0), "included": true, "unobstructed": [true, false, true]},
        {"image_id": "c", "pose": pose(4.0), "included": true, "unobstructed": [false, true, false]},
    ]);
    let path = |id: u64, p: Vec<&str>, distance: Option<f64>| {
        let mut v =
            json!({"path_id": id, "scan": "mini", "heading": 0.0, "path": p, "instructions": ["go", "walk", "move"]});
        if let Some(d) = distance {
            v["distance"] = json!(d);
        }
        v
    };
    let write = |rel: &str, v: &Value| {
        let p = dir.join(rel);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, serde_json::to_string_pretty(v).unwrap()).unwrap();
    };
    write("mp3d/connectivity/mini_connectivity.json", &conn);
    write("r2r/R2R_val_unseen.json", &json!([path(1, vec!["a", "b", "c"], Some(4.0))]));
    write("r2r/R2R_test.json", &json!([path(2, vec!["a"], None)]));
    dir
}

/// A submission for `mini_world`'s val_unseen: every instruction walks `trajectory`.
pub fn mini_submission(dir: &Path, trajectory: &[&str]) -> PathBuf {
    let entries: Vec<Value> = (0..3)
        .map(|k| json!({"instr_id": format!("1_{k}"), "trajectory": trajectory.iter().map(|v| json!([v, 0.0, 0.0])).collect::<Vec<_>>()}))
        .collect();
    write_submission(dir, "mini_preds.json", &entries)
}
