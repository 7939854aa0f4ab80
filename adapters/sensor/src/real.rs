//! Scenes of real scans: levels from the connectivity graph's camera heights, and the
//! annotated scan's structural boxes.
//!
//! An object table (REVERIE's objects) holds no walls, floors or ceilings. Floors and ceilings
//! come from the levels; walls are absent unless added from VLA-3D's annotation of the scan
//! ([`vla3d_structure`]; only 5q7pvUzZiYa has one), so a scene built from the table alone sees
//! through walls into neighbouring rooms up to the sensor's range.

use std::path::Path;

use vlnbound_core::{ObjectTable, OrientedBox};
use vlnbound_r2r::connectivity::{connectivity_path, read_records};
use vlnbound_r2r::objects::annotated::{read_vla3d_objects, vla3d_csv_path};
use vlnbound_r2r::objects::load_table;

use crate::{Level, SensorError, SensorScene};

/// Camera height above the floor where a connectivity record has none, metres (Matterport's
/// nominal tripod height).
pub const DEFAULT_CAMERA_HEIGHT_M: f64 = 1.5;
/// Floor-to-ceiling height of a level, metres, unless the next level's floor is lower.
/// Matterport homes measure 2.4-3.0 m (VLA-3D ceiling boxes of 5q7pvUzZiYa: 2.5-2.9 m).
pub const STOREY_HEIGHT_M: f64 = 2.7;
/// Floor heights closer than this (sorted neighbours) belong to one level, metres.
pub const LEVEL_GAP_M: f64 = 0.25;
/// A cluster of floor heights with fewer viewpoints is a staircase, not a level.
pub const MIN_LEVEL_VIEWPOINTS: usize = 3;
/// VLA-3D raw labels taken as walls by [`load_annotated_scene`].
pub const VLA3D_WALL_LABELS: [&str; 2] = ["wall", "shower wall"];

/// Levels from floor heights (camera heights minus the camera's height above the floor): sorted
/// heights are clustered by gaps over [`LEVEL_GAP_M`]; clusters of at least
/// [`MIN_LEVEL_VIEWPOINTS`] give a level at their median; each ceiling is [`STOREY_HEIGHT_M`]
/// above its floor, or 5 cm below the next floor if that is lower.
pub fn levels_from_floor_heights(floor_z_m: &[f64]) -> Vec<Level> {
    let mut z: Vec<f64> = floor_z_m.iter().copied().filter(|v| v.is_finite()).collect();
    z.sort_by(f64::total_cmp);
    let mut floors = Vec::new();
    let mut start = 0;
    for i in 1..=z.len() {
        if i == z.len() || z[i] - z[i - 1] > LEVEL_GAP_M {
            let cluster = &z[start..i];
            if cluster.len() >= MIN_LEVEL_VIEWPOINTS {
                floors.push(cluster[cluster.len() / 2]);
            }
            start = i;
        }
    }
    floors
        .iter()
        .enumerate()
        .map(|(k, &f)| {
            let cap = floors.get(k + 1).map_or(f64::INFINITY, |next| next - 0.05);
            Level { floor_z_m: f, ceiling_z_m: (f + STOREY_HEIGHT_M).min(cap) }
        })
        .collect()
}

/// The levels of a Matterport scan from its connectivity file (every record, included or not).
pub fn levels_from_connectivity(data_dir: &Path, scan: &str) -> Result<Vec<Level>, SensorError> {
    let path = connectivity_path(data_dir, scan);
    let records = read_records(&path)?;
    let floors: Vec<f64> =
        records.iter().map(|r| r.position().z - r.height.unwrap_or(DEFAULT_CAMERA_HEIGHT_M)).collect();
    let levels = levels_from_floor_heights(&floors);
    if levels.is_empty() {
        return Err(SensorError::Scene(format!("scan `{scan}`: no level has {MIN_LEVEL_VIEWPOINTS} viewpoints")));
    }
    Ok(levels)
}

/// VLA-3D's annotated boxes of `scan` whose raw label is one of `labels` (e.g. walls), with
/// their labels. Errors if the scan has no VLA-3D annotation.
pub fn vla3d_structure(
    data_dir: &Path,
    scan: &str,
    labels: &[&str],
) -> Result<Vec<(OrientedBox, String)>, SensorError> {
    let objects = read_vla3d_objects(&vla3d_csv_path(data_dir, scan))?;
    Ok(objects
        .into_iter()
        .filter(|o| labels.contains(&o.raw_label.trim()))
        .map(|o| (o.bbox, o.raw_label.trim().to_string()))
        .collect())
}

/// The scene of a real scan: its object table (as the harness loads it), levels from the
/// connectivity file and, when `walls` is set, VLA-3D's wall boxes ([`VLA3D_WALL_LABELS`], class
/// `wall`) as structure. Returns the table too, since instance ids index into it.
pub fn load_annotated_scene(
    data_dir: &Path,
    scan: &str,
    walls: bool,
) -> Result<(SensorScene, ObjectTable), SensorError> {
    let table = load_table(data_dir, scan)?;
    let levels = levels_from_connectivity(data_dir, scan)?;
    let mut scene = SensorScene::from_object_table(&table, &levels)?;
    if walls {
        let boxes = vla3d_structure(data_dir, scan, &VLA3D_WALL_LABELS)?;
        scene = scene.with_structure(boxes.iter().map(|(b, _)| (*b, "wall")))?;
    }
    Ok((scene, table))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_skip_stairs_and_cap_ceilings() {
        let mut z = vec![-3.55, -3.56, -3.54, -3.19, -2.31, -1.39, -0.02, 0.0, 0.01, 0.35, 3.18, 3.2, 3.17];
        z.reverse();
        let levels = levels_from_floor_heights(&z);
        assert_eq!(levels.len(), 3);
        assert_eq!(levels[0].floor_z_m, -3.55);
        assert_eq!(levels[1].floor_z_m, 0.0);
        assert!((levels[1].ceiling_z_m - STOREY_HEIGHT_M).abs() < 1e-12);
        assert_eq!(levels[2].floor_z_m, 3.18);
        assert!(levels_from_floor_heights(&[1.0, f64::NAN]).is_empty());
    }
}
