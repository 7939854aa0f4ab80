//! Test support: modules, contexts, objects and generated rooms.

#![allow(dead_code)]

use std::path::PathBuf;

use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vlnbound_ideal_false_positives::IdealFalsePositives;
use vlnbound_plugin_sdk::PluginInfo;
use vlnbound_plugin_sdk::core::{BoxProvenance, EpisodeContext, OrientedBox, PerceptionInput, SceneObject};

/// Labels of the generated rooms: (raw name, category, upright size in metres).
pub const KINDS: [(&str, &str, [f64; 3]); 5] = [
    ("chair", "chair", [0.68, 0.43, 0.85]),
    ("door", "door", [1.06, 0.19, 2.36]),
    ("dining table", "table", [2.47, 1.17, 0.8]),
    ("lamp", "lighting", [0.3, 0.3, 0.5]),
    ("couch", "sofa", [2.32, 1.0, 0.74]),
];

/// A file of this crate's `data/` directory.
pub fn data_file(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data").join(name)
}

pub fn module(table: serde_json::Value) -> IdealFalsePositives {
    IdealFalsePositives::from_params(&table).unwrap_or_else(|e| panic!("{table}: {}", e.message))
}

pub fn ctx(seed: u64) -> EpisodeContext {
    EpisodeContext {
        instr_id: "1_0".into(),
        scan: "s".into(),
        instruction: "walk past the chair".into(),
        start_viewpoint: "v0".into(),
        heading_rad: 0.0,
        seed,
    }
}

pub fn object(id: &str, raw_name: &str, category: &str, bbox: OrientedBox) -> SceneObject {
    SceneObject {
        id: id.into(),
        raw_name: raw_name.into(),
        category: category.into(),
        nyu40: None,
        bbox,
        provenance: BoxProvenance::Synthetic,
        visible_from: Vec::new(),
    }
}

/// The input at `viewpoint` with the camera at `camera` (1.5 m above the floor z = 0).
pub fn input(viewpoint: &str, camera: Point3<f64>, objects: Vec<SceneObject>) -> PerceptionInput {
    PerceptionInput {
        scan: "s".into(),
        viewpoint: viewpoint.into(),
        t: 0,
        position_in_world: camera,
        heading_rad: 0.0,
        ideal: objects,
        frames: Default::default(),
    }
}

/// A room with `counts[k]` objects of `KINDS[k]`, standing on the floor (z = 0) on a 3 m grid
/// (so they never touch), at yaws drawn from `seed`; the camera at the room's centre.
pub fn room(viewpoint: &str, counts: &[usize], seed: u64) -> PerceptionInput {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut objects = Vec::new();
    for (k, n) in counts.iter().enumerate() {
        let (name, category, size) = KINDS[k];
        for _ in 0..*n {
            let i = objects.len();
            let centre = Point3::new(3.0 * (i % 5) as f64, 3.0 * (i / 5) as f64, 0.5 * size[2]);
            let bbox = OrientedBox::from_yaw(centre, Vector3::from(size), rng.random_range(0.0..std::f64::consts::TAU));
            objects.push(object(&format!("o{i}"), name, category, bbox));
        }
    }
    let rows = objects.len().div_ceil(5).max(1);
    input(viewpoint, Point3::new(6.0, 1.5 * (rows - 1) as f64, 1.5), objects)
}

/// Rooms of 1 to `max_objects` objects with label counts drawn from `seed`, one per viewpoint id.
pub fn rooms(n: usize, max_objects: usize, seed: u64) -> Vec<PerceptionInput> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|v| {
            let total = rng.random_range(1..=max_objects);
            let mut counts = [0usize; KINDS.len()];
            for _ in 0..total {
                counts[rng.random_range(0..KINDS.len())] += 1;
            }
            room(&format!("vp{v}"), &counts, rng.random())
        })
        .collect()
}

/// The detections without an object id (the false positives).
pub fn invented(obs: &vlnbound_plugin_sdk::core::Observation) -> Vec<&vlnbound_plugin_sdk::core::Detection> {
    obs.detections.iter().filter(|d| d.object_id.is_none()).collect()
}
