//! Matterport3D connectivity graphs (`mp3d/connectivity/<scan>_connectivity.json`).
//!
//! Each file lists the scan's viewpoints with a row-major 4x4 `pose` (translation at indices
//! 3, 7, 11), an `included` flag, and `unobstructed` flags towards every other viewpoint. The
//! graph keeps included viewpoints only and joins two of them where `unobstructed` holds,
//! which must be symmetric. This is the graph of the official R2R evaluation.

use std::path::{Path, PathBuf};

use nalgebra::Point3;
use serde::{Deserialize, Serialize};
use vlnbound_core::NavGraph;

use crate::R2rError;

/// One viewpoint record of a connectivity file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ViewpointRecord {
    /// Viewpoint id.
    pub image_id: String,
    /// Row-major 4x4 camera pose `world_from_camera`.
    pub pose: Vec<f64>,
    /// Whether the viewpoint belongs to the navigation graph.
    pub included: bool,
    /// Visibility flags towards every viewpoint of the file, in file order.
    pub visible: Vec<bool>,
    /// Traversability flags towards every viewpoint of the file, in file order.
    pub unobstructed: Vec<bool>,
    /// Camera height above the floor, metres.
    #[serde(default)]
    pub height: Option<f64>,
}

impl ViewpointRecord {
    /// The camera position in the world frame.
    pub fn position(&self) -> Point3<f64> {
        Point3::new(self.pose[3], self.pose[7], self.pose[11])
    }
}

/// The path of a scan's connectivity file under a data directory.
pub fn connectivity_path(data_dir: &Path, scan: &str) -> PathBuf {
    data_dir.join("mp3d").join("connectivity").join(format!("{scan}_connectivity.json"))
}

/// Reads and checks the raw records of a connectivity file.
pub fn read_records(path: &Path) -> Result<Vec<ViewpointRecord>, R2rError> {
    let bytes = std::fs::read(path).map_err(|e| R2rError::io(path, e))?;
    let records: Vec<ViewpointRecord> = serde_json::from_slice(&bytes).map_err(|e| R2rError::json(path, e))?;
    let n = records.len();
    for r in &records {
        if r.pose.len() != 16 {
            return Err(R2rError::invalid(path, format!("viewpoint `{}`: pose has {} values, expected 16", r.image_id, r.pose.len())));
        }
        if !r.pose.iter().all(|v| v.is_finite()) {
            return Err(R2rError::invalid(path, format!("viewpoint `{}`: pose has a non-finite value (NaN or infinity)", r.image_id)));
        }
        if r.unobstructed.len() != n {
            return Err(R2rError::invalid(
                path,
                format!("viewpoint `{}`: `unobstructed` has {} flags for {} viewpoints", r.image_id, r.unobstructed.len(), n),
            ));
        }
    }
    Ok(records)
}

/// Builds the navigation graph of a scan from its connectivity records.
pub fn graph_from_records(scan: &str, path: &Path, records: &[ViewpointRecord]) -> Result<NavGraph, R2rError> {
    let mut index = vec![u32::MAX; records.len()];
    let mut viewpoints = Vec::new();
    for (i, r) in records.iter().enumerate() {
        if r.included {
            index[i] = viewpoints.len() as u32;
            viewpoints.push((r.image_id.clone(), r.position()));
        }
    }
    let mut edges = Vec::new();
    for (i, r) in records.iter().enumerate() {
        if !r.included {
            continue;
        }
        for (j, &open) in r.unobstructed.iter().enumerate() {
            if !open || !records[j].included || j <= i {
                continue;
            }
            if !records[j].unobstructed[i] {
                return Err(R2rError::invalid(
                    path,
                    format!(
                        "`unobstructed` is not symmetric: `{}` -> `{}` is open but `{}` -> `{}` is not",
                        r.image_id, records[j].image_id, records[j].image_id, r.image_id
                    ),
                ));
            }
            edges.push((index[i], index[j]));
        }
        // The reverse direction is checked when its own row is scanned (j < i above).
        for (j, &open) in r.unobstructed.iter().enumerate().take(i) {
            if open && records[j].included && !records[j].unobstructed[i] {
                return Err(R2rError::invalid(
                    path,
                    format!(
                        "`unobstructed` is not symmetric: `{}` -> `{}` is open but `{}` -> `{}` is not",
                        r.image_id, records[j].image_id, records[j].image_id, r.image_id
                    ),
                ));
            }
        }
    }
    NavGraph::new(scan, viewpoints, edges).map_err(|e| R2rError::invalid(path, e.to_string()))
}

/// Loads the navigation graph of `scan` from `data_dir`.
pub fn load_graph(data_dir: &Path, scan: &str) -> Result<NavGraph, R2rError> {
    let path = connectivity_path(data_dir, scan);
    let records = read_records(&path)?;
    graph_from_records(scan, &path, &records)
}
