//! Test support: modules, contexts, generated objects, and real scans (object tables, graphs
//! and episodes read with the project's R2R adapter).

#![allow(dead_code)]

use std::path::Path;

use nalgebra::{Point3, Vector3};
use vlnbound_ideal_masking::IdealMasking;
use vlnbound_plugin_sdk::PluginInfo;
use vlnbound_plugin_sdk::core::{
    BoxProvenance, Episode, EpisodeContext, NavGraph, ObjectTable, OrientedBox, PerceptionInput, SceneObject, Split,
};
use vlnbound_r2r::connectivity::load_graph;
use vlnbound_r2r::episodes::{read_split, split_path};
use vlnbound_r2r::objects::load_table;

/// The scan with annotated 3D boxes.
pub const SCAN: &str = "5q7pvUzZiYa";

pub fn module(table: serde_json::Value) -> IdealMasking {
    IdealMasking::from_params(&table).unwrap()
}

pub fn ctx(instruction: &str, seed: u64) -> EpisodeContext {
    EpisodeContext {
        instr_id: "1_0".into(),
        scan: SCAN.into(),
        instruction: instruction.into(),
        start_viewpoint: "v0".into(),
        heading_rad: 0.0,
        seed,
    }
}

pub fn input(scan: &str, viewpoint: &str, position: Point3<f64>, objects: Vec<SceneObject>) -> PerceptionInput {
    PerceptionInput {
        scan: scan.into(),
        viewpoint: viewpoint.into(),
        t: 0,
        position_in_world: position,
        heading_rad: 0.0,
        ideal: objects,
        frames: Default::default(),
    }
}

pub fn object(id: &str, raw_name: &str, category: &str, center: Point3<f64>) -> SceneObject {
    let bbox = OrientedBox::axis_aligned(center, Vector3::new(0.5, 0.5, 0.5));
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

#[allow(unused_imports)]
pub use vlnbound_testkit::data_dir;

/// One real scan: its object table (the project's loader), navigation graph and the R2R
/// episodes on it (val_unseen, else val_seen, else train).
pub struct RealScan {
    pub table: ObjectTable,
    pub graph: NavGraph,
    pub episodes: Vec<Episode>,
}

/// Loads `scan` from the data directory.
pub fn real_scan(dir: &Path, scan: &str) -> RealScan {
    let table = load_table(dir, scan).unwrap_or_else(|e| panic!("{scan}: {e}"));
    let graph = load_graph(dir, scan).unwrap_or_else(|e| panic!("{scan}: {e}"));
    let mut episodes = Vec::new();
    for split in [Split::ValUnseen, Split::ValSeen, Split::Train] {
        if episodes.is_empty() {
            let all = read_split(&split_path(dir, split)).unwrap_or_else(|e| panic!("{split:?}: {e}"));
            episodes = all.into_iter().filter(|e| e.scan == scan).collect();
        }
    }
    RealScan { table, graph, episodes }
}

impl RealScan {
    /// The perception input at `viewpoint` (time step `t`), as the harness builds it.
    pub fn input(&self, viewpoint: &str, t: u32) -> PerceptionInput {
        let position = self
            .graph
            .index_of(viewpoint)
            .map(|i| self.graph.position(i))
            .unwrap_or_else(|| panic!("{viewpoint} not in the graph"));
        PerceptionInput {
            t,
            ..input(self.table.scan(), viewpoint, position, self.table.visible_from(viewpoint).cloned().collect())
        }
    }
}
