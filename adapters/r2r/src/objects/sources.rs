//! Reading the per-scan observation files: REVERIE's objects per viewpoint, NavGPT's object
//! lists, and the viewpoint positions of the connectivity file. Each reader checks what the
//! estimator relies on and names the file, viewpoint and object at fault.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::Point3;
use serde::Deserialize;

use super::views::VIEW_COUNT;
use crate::R2rError;
use vlnbound_io::read_json;

/// `reverie_bbox/<scan>.json`.
pub fn reverie_path(data_dir: &Path, scan: &str) -> PathBuf {
    data_dir.join("reverie_bbox").join(format!("{scan}.json"))
}

/// `navgpt/objects_list/<scan>.json`.
pub fn navgpt_path(data_dir: &Path, scan: &str) -> PathBuf {
    data_dir.join("navgpt").join("objects_list").join(format!("{scan}.json"))
}

/// One object as REVERIE lists it at one viewpoint.
#[derive(Debug, Clone, Deserialize)]
pub struct ReverieListing {
    /// Raw Matterport name, `#` for spaces.
    pub name: String,
    /// The views (0..36) in which the object is visible; empty when it is within range but in
    /// none of them.
    pub visible_pos: Vec<u32>,
    /// One `[x, y, w, h]` pixel box per entry of `visible_pos`.
    pub bbox2d: Vec<[f64; 4]>,
}

/// REVERIE's file: viewpoint -> object id -> listing.
pub type ReverieFile = BTreeMap<String, BTreeMap<String, ReverieListing>>;

/// Reads and checks a REVERIE file: view indices in range, one finite non-negative box per view.
pub fn read_reverie(path: &Path) -> Result<ReverieFile, R2rError> {
    let file: ReverieFile = read_json(path)?;
    for (vp, objects) in &file {
        for (id, o) in objects {
            let at = || format!("viewpoint `{vp}`, object `{id}` ({})", o.name);
            if o.visible_pos.len() != o.bbox2d.len() {
                return Err(R2rError::invalid(
                    path,
                    format!(
                        "{}: {} views in `visible_pos` but {} boxes in `bbox2d`",
                        at(),
                        o.visible_pos.len(),
                        o.bbox2d.len()
                    ),
                ));
            }
            if let Some(k) = o.visible_pos.iter().find(|&&k| k >= VIEW_COUNT) {
                return Err(R2rError::invalid(path, format!("{}: view index {k} is not in 0..{VIEW_COUNT}", at())));
            }
            if let Some(b) = o.bbox2d.iter().find(|b| b.iter().any(|v| !v.is_finite()) || b[2] < 0.0 || b[3] < 0.0) {
                return Err(R2rError::invalid(
                    path,
                    format!("{}: box {b:?} is not finite with non-negative size", at()),
                ));
            }
        }
    }
    Ok(file)
}

/// One NavGPT object entry: absolute heading (degrees, clockwise from +y) and distance (metres)
/// from the viewpoint's camera to the object.
#[derive(Debug, Clone, Copy, Deserialize)]
pub struct NavgptEntry {
    /// Degrees, clockwise from world +y; not wrapped (values below 0 occur).
    pub heading: f64,
    /// Metres from the camera position to the object's centre.
    pub distance: f64,
}

/// NavGPT's file: viewpoint -> heading sectors -> name (`suitcase_1`) -> entry.
pub type NavgptFile = BTreeMap<String, Vec<BTreeMap<String, NavgptEntry>>>;

/// Reads and checks a NavGPT object list: finite headings, finite positive distances.
pub fn read_navgpt(path: &Path) -> Result<NavgptFile, R2rError> {
    let file: NavgptFile = read_json(path)?;
    for (vp, sectors) in &file {
        for (k, sector) in sectors.iter().enumerate() {
            for (name, e) in sector {
                if !e.heading.is_finite() || !e.distance.is_finite() || e.distance <= 0.0 {
                    return Err(R2rError::invalid(
                        path,
                        format!(
                            "viewpoint `{vp}`, sector {k}, object `{name}`: heading {} / distance {} must be finite with a positive distance",
                            e.heading, e.distance
                        ),
                    ));
                }
            }
        }
    }
    Ok(file)
}

#[derive(Deserialize)]
struct PoseRecord {
    image_id: String,
    pose: Vec<f64>,
    included: bool,
}

/// A viewpoint's camera position (the pose translation) and whether it is in the navigation graph.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Camera position, world frame.
    pub position: Point3<f64>,
    /// The connectivity file's `included` flag.
    pub included: bool,
}

/// The cameras of every viewpoint of a connectivity file, included or not. Reads only
/// `image_id`, `pose` and `included`, which is several times faster than the full records.
pub fn read_cameras(path: &Path) -> Result<BTreeMap<String, Camera>, R2rError> {
    let records: Vec<PoseRecord> = read_json(path)?;
    let mut out = BTreeMap::new();
    for r in records {
        if r.pose.len() != 16 || r.pose.iter().any(|v| !v.is_finite()) {
            return Err(R2rError::invalid(path, format!("viewpoint `{}`: pose must be 16 finite numbers", r.image_id)));
        }
        out.insert(
            r.image_id,
            Camera { position: Point3::new(r.pose[3], r.pose[7], r.pose[11]), included: r.included },
        );
    }
    Ok(out)
}

/// The camera positions of [`read_cameras`].
pub fn read_positions(path: &Path) -> Result<BTreeMap<String, Point3<f64>>, R2rError> {
    Ok(read_cameras(path)?.into_iter().map(|(id, c)| (id, c.position)).collect())
}
