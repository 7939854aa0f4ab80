//! Matterport3D connectivity graphs (`mp3d/connectivity/<scan>_connectivity.json`).
//!
//! Each file lists the scan's viewpoints with a row-major 4x4 `pose` (translation at indices
//! 3, 7, 11), an `included` flag, and `unobstructed` flags towards every other viewpoint. The
//! graph keeps included viewpoints only and joins two of them where `unobstructed` holds,
//! which must be symmetric; edges are weighted by the Euclidean distance of the translations.
//! This is the graph of the official R2R evaluation (which additionally drops included
//! viewpoints without any edge; no trajectory can reach those, so scores are the same).

use std::path::{Path, PathBuf};

use nalgebra::Point3;
use serde::{Deserialize, Serialize};
use vlnbound_core::NavGraph;

use crate::R2rError;
use crate::json;

/// One viewpoint record of a connectivity file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ViewpointRecord {
    /// Viewpoint id.
    pub image_id: String,
    /// Row-major 4x4 camera pose `world_from_camera`.
    pub pose: Vec<f64>,
    /// Whether the viewpoint belongs to the navigation graph.
    pub included: bool,
    /// Visibility flags towards every viewpoint of the file, in file order (not used by the
    /// graph; a file without them still loads).
    #[serde(default)]
    pub visible: Vec<bool>,
    /// Traversability flags towards every viewpoint of the file, in file order.
    pub unobstructed: Vec<bool>,
    /// Camera height above the floor, metres.
    #[serde(default)]
    pub height: Option<f64>,
}

impl ViewpointRecord {
    /// The camera position in the world frame (the pose's translation).
    pub fn position(&self) -> Point3<f64> {
        Point3::new(self.pose[3], self.pose[7], self.pose[11])
    }
}

/// The path of a scan's connectivity file under a data directory.
pub fn connectivity_path(data_dir: &Path, scan: &str) -> PathBuf {
    data_dir.join("mp3d").join("connectivity").join(format!("{scan}_connectivity.json"))
}

/// Reads and checks the raw records of a connectivity file: 16 finite pose values and one
/// `unobstructed` flag per viewpoint for every record.
pub fn read_records(path: &Path) -> Result<Vec<ViewpointRecord>, R2rError> {
    let bytes = json::read_bytes(path)?;
    let records: Vec<ViewpointRecord> = match serde_json::from_slice(&bytes) {
        Ok(r) => r,
        Err(e) => return Err(diagnose_parse_failure(path, &bytes, e)),
    };
    let n = records.len();
    for r in &records {
        if r.pose.len() != 16 {
            return Err(R2rError::invalid(path, format!("viewpoint `{}`: pose has {} values, expected 16", r.image_id, r.pose.len())));
        }
        if let Some(k) = r.pose.iter().position(|v| !v.is_finite()) {
            return Err(R2rError::invalid(path, format!("viewpoint `{}`: pose value {k} is not finite", r.image_id)));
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

/// Turns a parse failure into the most useful error: a pose value that is `NaN`, `Infinity`
/// (Python writes these) or `null` is reported with its viewpoint; anything else keeps
/// serde_json's line and column.
fn diagnose_parse_failure(path: &Path, bytes: &[u8], original: serde_json::Error) -> R2rError {
    #[derive(Deserialize)]
    struct LenientRecord {
        image_id: String,
        pose: Vec<Option<f64>>,
    }
    let tokens = json::find_non_finite(bytes);
    let fixed = json::replace_non_finite(bytes, &tokens);
    if let Ok(records) = serde_json::from_slice::<Vec<LenientRecord>>(&fixed) {
        for r in records {
            if let Some(k) = r.pose.iter().position(Option::is_none) {
                let where_ = tokens.first().map(|t| format!(" (first non-finite token at line {}, column {})", t.line, t.column));
                return R2rError::invalid(
                    path,
                    format!(
                        "viewpoint `{}`: pose value {k} is NaN, infinite or null; poses must be finite{}",
                        r.image_id,
                        where_.unwrap_or_default()
                    ),
                );
            }
        }
    }
    R2rError::json(path, original)
}

/// Builds the navigation graph of a scan from its connectivity records: included viewpoints,
/// joined where `unobstructed` holds in both directions (an asymmetric pair is an error).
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
        for (j, other) in records.iter().enumerate().skip(i + 1) {
            if !other.included {
                continue;
            }
            let (forward, backward) = (r.unobstructed[j], other.unobstructed[i]);
            if forward != backward {
                let (from, to) = if forward { (r, other) } else { (other, r) };
                return Err(R2rError::invalid(
                    path,
                    format!(
                        "`unobstructed` is not symmetric: `{}` -> `{}` is open but `{}` -> `{}` is not",
                        from.image_id, to.image_id, to.image_id, from.image_id
                    ),
                ));
            }
            if forward {
                edges.push((index[i], index[j]));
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

#[cfg(test)]
mod tests {
    use super::*;

    fn record(id: &str, x: f64, included: bool, unobstructed: Vec<bool>) -> ViewpointRecord {
        let mut pose = vec![0.0; 16];
        pose[3] = x;
        pose[7] = 2.0 * x;
        pose[11] = 1.5;
        pose[15] = 1.0;
        ViewpointRecord { image_id: id.into(), pose, included, visible: vec![], unobstructed, height: None }
    }

    #[test]
    fn keeps_included_viewpoints_and_weighs_by_translation() {
        let recs = vec![
            record("a", 0.0, true, vec![false, true, true]),
            record("b", 1.0, true, vec![true, false, true]),
            record("x", 5.0, false, vec![true, true, false]),
        ];
        let g = graph_from_records("s", Path::new("s.json"), &recs).unwrap();
        assert_eq!(g.len(), 2);
        assert_eq!(g.edge_count(), 1);
        assert!(g.index_of("x").is_none());
        let (a, b) = (g.require("a").unwrap(), g.require("b").unwrap());
        assert!((g.edge_length(a, b).unwrap() - 5f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn asymmetric_pair_names_both_viewpoints() {
        let recs = vec![record("a", 0.0, true, vec![false, false]), record("b", 1.0, true, vec![true, false])];
        let e = graph_from_records("s", Path::new("s.json"), &recs).unwrap_err().to_string();
        assert!(e.contains("s.json") && e.contains("`b` -> `a` is open"), "{e}");
    }
}
