//! R2R split files (`r2r/R2R_<split>.json`): one [`Episode`] per instruction.
//!
//! A split file is a list of paths, each with `path_id`, `scan`, `heading`, `path` (viewpoint
//! ids from start to goal), `instructions` and, except in the test split, `distance` (the
//! reference path length in metres, rounded to centimetres). Instruction `k` of path `p`
//! becomes the episode `"<p>_<k>"`.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use vlnbound_core::{Episode, Split};

use crate::R2rError;

/// The path of a split file under a data directory.
pub fn split_path(data_dir: &Path, split: Split) -> PathBuf {
    data_dir.join("r2r").join(split.file_name())
}

/// One path record of a split file.
#[derive(Debug, Clone, Deserialize)]
struct PathRecord {
    path_id: u64,
    scan: String,
    heading: f64,
    path: Vec<String>,
    instructions: Vec<String>,
    #[serde(default)]
    distance: Option<f64>,
}

/// The instruction id of instruction `k` of path `path_id`.
pub fn instr_id(path_id: u64, k: usize) -> String {
    format!("{path_id}_{k}")
}

/// Splits `"<path_id>_<k>"` into its parts, if it has that form.
pub fn parse_instr_id(instr_id: &str) -> Option<(u64, usize)> {
    let (p, k) = instr_id.split_once('_')?;
    Some((p.parse().ok()?, k.parse().ok()?))
}

/// Reads a split file into episodes, in file order (path by path, instruction by instruction).
/// Errors name the file and the path_id: an empty `path`, no instructions, a path_id listed
/// twice, a non-finite heading or distance.
pub fn read_split(path: &Path) -> Result<Vec<Episode>, R2rError> {
    let records: Vec<PathRecord> = vlnbound_io::json::read_json(path)?;
    let mut seen = BTreeSet::new();
    let mut episodes = Vec::with_capacity(records.len() * 3);
    for r in records {
        let item = format!("path_id {}", r.path_id);
        if !seen.insert(r.path_id) {
            return Err(R2rError::invalid(path, format!("{item} is listed twice")));
        }
        if r.path.is_empty() {
            return Err(R2rError::invalid(path, format!("{item} (scan `{}`) has an empty `path`", r.scan)));
        }
        if r.instructions.is_empty() {
            return Err(R2rError::invalid(path, format!("{item} (scan `{}`) has no instructions", r.scan)));
        }
        if !r.heading.is_finite() || r.distance.is_some_and(|d| !d.is_finite() || d < 0.0) {
            return Err(R2rError::invalid(
                path,
                format!("{item}: heading and distance must be finite and distance >= 0"),
            ));
        }
        for (k, instruction) in r.instructions.into_iter().enumerate() {
            episodes.push(Episode {
                instr_id: instr_id(r.path_id, k),
                path_id: r.path_id,
                scan: r.scan.clone(),
                instruction,
                heading_rad: r.heading,
                path: r.path.clone(),
                distance_m: r.distance,
            });
        }
    }
    Ok(episodes)
}

/// The scans named by `episodes`, sorted.
pub fn scans_of(episodes: &[Episode]) -> BTreeSet<String> {
    episodes.iter().map(|e| e.scan.clone()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn instr_ids_round_trip() {
        assert_eq!(instr_id(4332, 2), "4332_2");
        assert_eq!(parse_instr_id("4332_2"), Some((4332, 2)));
        assert_eq!(parse_instr_id("4332"), None);
        assert_eq!(parse_instr_id("x_1"), None);
    }
}
