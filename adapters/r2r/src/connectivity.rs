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

/// The fields of a record that the graph needs; `visible` and `height` are skipped without
/// being stored (they are most of the file).
#[derive(Deserialize)]
struct GraphRecord {
    image_id: String,
    pose: Vec<f64>,
    included: bool,
    unobstructed: Vec<bool>,
}

/// A borrowed view of the fields of a record that the checks and the graph use.
#[derive(Clone, Copy)]
struct Row<'a> {
    id: &'a str,
    pose: &'a [f64],
    included: bool,
    unobstructed: &'a [bool],
}

/// Records that have a [`Row`] view.
trait AsRow {
    fn row(&self) -> Row<'_>;
}

impl AsRow for ViewpointRecord {
    fn row(&self) -> Row<'_> {
        Row { id: &self.image_id, pose: &self.pose, included: self.included, unobstructed: &self.unobstructed }
    }
}

impl AsRow for GraphRecord {
    fn row(&self) -> Row<'_> {
        Row { id: &self.image_id, pose: &self.pose, included: self.included, unobstructed: &self.unobstructed }
    }
}

/// Reads and checks the raw records of a connectivity file: 16 finite pose values and one
/// `unobstructed` flag per viewpoint for every record.
pub fn read_records(path: &Path) -> Result<Vec<ViewpointRecord>, R2rError> {
    parse_records(path)
}

fn parse_records<T: serde::de::DeserializeOwned + AsRow>(path: &Path) -> Result<Vec<T>, R2rError> {
    let bytes = vlnbound_io::json::read_bytes(path)?;
    let records: Vec<T> = match serde_json::from_slice(&bytes) {
        Ok(r) => r,
        Err(e) => return Err(diagnose_parse_failure(path, &bytes, e)),
    };
    check_records(path, &records)?;
    Ok(records)
}

fn check_records<T: AsRow>(path: &Path, records: &[T]) -> Result<(), R2rError> {
    let n = records.len();
    for r in records {
        let Row { id, pose, unobstructed, .. } = r.row();
        if pose.len() != 16 {
            return Err(R2rError::invalid(
                path,
                format!("viewpoint `{id}`: pose has {} values, expected 16", pose.len()),
            ));
        }
        if let Some(k) = pose.iter().position(|v| !v.is_finite()) {
            return Err(R2rError::invalid(path, format!("viewpoint `{id}`: pose value {k} is not finite")));
        }
        if unobstructed.len() != n {
            return Err(R2rError::invalid(
                path,
                format!("viewpoint `{id}`: `unobstructed` has {} flags for {n} viewpoints", unobstructed.len()),
            ));
        }
    }
    Ok(())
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
    let tokens = vlnbound_io::json::find_non_finite(bytes);
    let fixed = vlnbound_io::json::replace_non_finite(bytes, &tokens);
    if let Ok(records) = serde_json::from_slice::<Vec<LenientRecord>>(&fixed) {
        for r in records {
            if let Some(k) = r.pose.iter().position(Option::is_none) {
                let where_ = tokens
                    .first()
                    .map(|t| format!(" (first non-finite token at line {}, column {})", t.line, t.column));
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
    build_graph(scan, path, records)
}

/// The graph from records already checked by [`check_records`].
fn build_graph<T: AsRow>(scan: &str, path: &Path, records: &[T]) -> Result<NavGraph, R2rError> {
    let rows: Vec<Row<'_>> = records.iter().map(AsRow::row).collect();
    let mut index = vec![u32::MAX; rows.len()];
    let mut viewpoints = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        if r.included {
            index[i] = viewpoints.len() as u32;
            viewpoints.push((r.id.to_string(), Point3::new(r.pose[3], r.pose[7], r.pose[11])));
        }
    }
    let mut edges = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        if !r.included {
            continue;
        }
        for (j, other) in rows.iter().enumerate().skip(i + 1) {
            if !other.included {
                continue;
            }
            let (forward, backward) = (r.unobstructed[j], other.unobstructed[i]);
            if forward != backward {
                let (from, to) = if forward { (r.id, other.id) } else { (other.id, r.id) };
                return Err(R2rError::invalid(
                    path,
                    format!(
                        "`unobstructed` is not symmetric: `{from}` -> `{to}` is open but `{to}` -> `{from}` is not"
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
    let records: Vec<GraphRecord> = parse_records(&path)?;
    build_graph(scan, &path, &records)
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
