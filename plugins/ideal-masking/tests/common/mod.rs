//! Test support: modules, contexts, and the real scan 5q7pvUzZiYa assembled from public data
//! (VLA-3D boxes, REVERIE per-viewpoint object lists, Matterport poses, R2R instructions).

#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::{Point3, Vector3};
use vlnbound_ideal_masking::IdealMasking;
use vlnbound_plugin_sdk::PluginInfo;
use vlnbound_plugin_sdk::core::{BoxProvenance, EpisodeContext, OrientedBox, PerceptionInput, SceneObject};

/// The scan with annotated 3D boxes.
pub const SCAN: &str = "5q7pvUzZiYa";

pub fn module(table: serde_json::Value) -> IdealMasking {
    IdealMasking::from_params(&table).unwrap()
}

pub fn ctx(instruction: &str, seed: u64) -> EpisodeContext {
    EpisodeContext { instr_id: "1_0".into(), scan: SCAN.into(), instruction: instruction.into(), start_viewpoint: "v0".into(), heading_rad: 0.0, seed }
}

pub fn input(scan: &str, viewpoint: &str, position: Point3<f64>, objects: Vec<SceneObject>) -> PerceptionInput {
    PerceptionInput { scan: scan.into(), viewpoint: viewpoint.into(), t: 0, position_in_world: position, heading_rad: 0.0, ideal: objects, frames: Vec::new() }
}

pub fn object(id: &str, raw_name: &str, category: &str, center: Point3<f64>) -> SceneObject {
    let bbox = OrientedBox::axis_aligned(center, Vector3::new(0.5, 0.5, 0.5));
    SceneObject { id: id.into(), raw_name: raw_name.into(), category: category.into(), nyu40: None, bbox, provenance: BoxProvenance::Synthetic, visible_from: Vec::new() }
}

/// The data directory, or `None` (with a notice) when `VLNBOUND_DATA` is unset; a missing
/// directory fails the test when `VLNBOUND_REQUIRE_DATA=1`.
pub fn data_dir() -> Option<PathBuf> {
    match std::env::var_os("VLNBOUND_DATA") {
        Some(d) => Some(PathBuf::from(d)),
        None if std::env::var("VLNBOUND_REQUIRE_DATA").as_deref() == Ok("1") => panic!("VLNBOUND_REQUIRE_DATA=1 but VLNBOUND_DATA is unset"),
        None => {
            eprintln!("VLNBOUND_DATA is unset: skipping the real-data check");
            None
        }
    }
}

fn read_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// One viewpoint of the real scan: its id, camera position and visible objects.
pub struct RealViewpoint {
    pub id: String,
    pub position: Point3<f64>,
    pub objects: Vec<SceneObject>,
}

/// The real scan's viewpoints (those REVERIE lists objects for) and its R2R instructions.
pub fn real_scan(dir: &Path) -> (Vec<RealViewpoint>, Vec<String>) {
    let boxes = annotated_objects(dir);
    let poses = read_json(&dir.join(format!("mp3d/connectivity/{SCAN}_connectivity.json")));
    let position: BTreeMap<String, Point3<f64>> = poses
        .as_array()
        .unwrap()
        .iter()
        .map(|v| {
            let p: Vec<f64> = v["pose"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
            (v["image_id"].as_str().unwrap().to_string(), Point3::new(p[3], p[7], p[11]))
        })
        .collect();
    let reverie = read_json(&dir.join(format!("reverie_bbox/{SCAN}.json")));
    let viewpoints = reverie
        .as_object()
        .unwrap()
        .iter()
        .map(|(vp, objs)| RealViewpoint {
            id: vp.clone(),
            position: position[vp],
            objects: objs.as_object().unwrap().keys().map(|id| boxes.get(id).unwrap_or_else(|| panic!("object {id} has no VLA-3D box")).clone()).collect(),
        })
        .collect();
    let r2r = read_json(&dir.join("r2r/R2R_train.json"));
    let instructions = r2r
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["scan"] == SCAN)
        .flat_map(|e| e["instructions"].as_array().unwrap().iter().map(|i| i.as_str().unwrap().to_string()).collect::<Vec<_>>())
        .collect();
    (viewpoints, instructions)
}

/// The annotated objects (VLA-3D `object_result.csv`) by id; category = NYU40 label.
fn annotated_objects(dir: &Path) -> BTreeMap<String, SceneObject> {
    let path = dir.join(format!("vla3d/Matterport/{SCAN}/{SCAN}_object_result.csv"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("{}: no column {name}", path.display()));
    let (id, raw, category) = (col("object_id"), col("raw_label"), col("nyu40_label"));
    let (cx, cy, cz) = (col("object_bbox_cx"), col("object_bbox_cy"), col("object_bbox_cz"));
    lines
        .map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            let c = Point3::new(f[cx].parse().unwrap(), f[cy].parse().unwrap(), f[cz].parse().unwrap());
            (f[id].to_string(), object(f[id], f[raw], f[category], c))
        })
        .collect()
}
