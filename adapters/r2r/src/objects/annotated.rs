//! VLA-3D's annotated oriented boxes (`vla3d/Matterport/<scan>/<scan>_object_result.csv`) and
//! the per-category box sizes measured on them.
//!
//! `object_bbox_heading` is a counter-clockwise yaw (radians, seen from above) of the box's x
//! axis from world +x: `world_from_box = Rz(heading)`, box x extent `object_bbox_xlength`. This
//! reproduces the 8 corners of `<scan>_objects.json` to 1e-14 m for all 336 objects listed
//! there, while the clockwise reading misses by 0.1 m (median) to 5 m.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use nalgebra::{Point3, Vector3};
use vlnbound_core::text::normalize_label;
use vlnbound_core::{BoxProvenance, OrientedBox, SceneObject};

use super::sources::Camera;
use crate::R2rError;
use crate::labels::MatterportLabels;

/// The object CSV of an annotated Matterport scan.
pub fn vla3d_csv_path(data_dir: &Path, scan: &str) -> PathBuf {
    data_dir.join("vla3d").join("Matterport").join(scan).join(format!("{scan}_object_result.csv"))
}

/// One annotated object.
#[derive(Debug, Clone, PartialEq)]
pub struct AnnotatedObject {
    /// Matterport object id (equal to REVERIE's).
    pub id: String,
    /// VLA-3D's raw label.
    pub raw_label: String,
    /// The oriented box, world frame.
    pub bbox: OrientedBox,
}

/// Reads a VLA-3D object CSV (plain comma-separated, no quoting; rows may lack trailing columns).
pub fn read_vla3d_objects(path: &Path) -> Result<Vec<AnnotatedObject>, R2rError> {
    let text = std::fs::read_to_string(path).map_err(|e| R2rError::io(path, e))?;
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l.trim_end_matches('\r')));
    let header: Vec<&str> = lines.next().map(|(_, l)| l.split(',').collect()).unwrap_or_default();
    let names = [
        "object_id",
        "raw_label",
        "object_bbox_cx",
        "object_bbox_cy",
        "object_bbox_cz",
        "object_bbox_xlength",
        "object_bbox_ylength",
        "object_bbox_zlength",
        "object_bbox_heading",
    ];
    let mut cols = [0usize; 9];
    for (c, name) in cols.iter_mut().zip(names) {
        *c = header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| R2rError::invalid(path, format!("line 1: the header has no column `{name}`")))?;
    }
    let mut out = Vec::new();
    for (line, l) in lines {
        if l.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = l.split(',').collect();
        // Trailing colour columns are missing on some rows; the box columns must be there.
        let needed = cols.iter().max().map_or(0, |m| m + 1);
        if fields.len() > header.len() || fields.len() < needed {
            return Err(R2rError::invalid(
                path,
                format!(
                    "line {line}: {} fields, but the header has {} and the box needs the first {needed}",
                    fields.len(),
                    header.len()
                ),
            ));
        }
        let num = |k: usize| -> Result<f64, R2rError> {
            let s = fields[cols[k]];
            s.trim().parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| {
                R2rError::invalid(path, format!("line {line}: column `{}`: `{s}` is not a finite number", names[k]))
            })
        };
        let center = Point3::new(num(2)?, num(3)?, num(4)?);
        let size = Vector3::new(num(5)?, num(6)?, num(7)?);
        if size.iter().any(|s| *s < 0.0) {
            return Err(R2rError::invalid(path, format!("line {line}: negative box size {size:?}")));
        }
        out.push(AnnotatedObject {
            id: fields[cols[0]].trim().to_string(),
            raw_label: fields[cols[1]].trim().to_string(),
            bbox: OrientedBox::from_yaw(center, size, num(8)?),
        });
    }
    Ok(out)
}

/// How far from a camera an unlisted annotated object may be to count as seen: REVERIE's
/// effective range (99.98% of NavGPT's camera-to-object distances are below 2.0 m).
pub const UNLISTED_RANGE_M: f64 = 2.0;

/// mpcat40 categories too generic to be landmarks when REVERIE has not vouched for the object.
const GENERIC_CATEGORIES: [&str; 4] = ["objects", "misc", "unlabeled", "void"];

/// The annotated objects REVERIE does not list (ids not in `listed`), as table objects: only
/// landmarks (not structure, not a generic mpcat40 category such as `objects`), seen from the
/// included viewpoints whose camera lies within [`UNLISTED_RANGE_M`] of the box (nearest point;
/// there is no occlusion test). On 5q7pvUzZiYa these are mostly doors and door frames, which
/// REVERIE never lists. Objects no camera is near are left out.
pub fn unlisted_objects(
    annotated: &[AnnotatedObject],
    listed: &BTreeSet<&str>,
    cameras: &BTreeMap<String, Camera>,
    labels: &MatterportLabels,
) -> Vec<SceneObject> {
    let mut out = Vec::new();
    for o in annotated {
        let category = labels.mpcat40_of(&o.raw_label);
        if listed.contains(o.id.as_str())
            || labels.is_structural(&o.raw_label)
            || GENERIC_CATEGORIES.contains(&category)
        {
            continue;
        }
        let visible_from: Vec<String> = cameras
            .iter()
            .filter(|(_, c)| c.included && o.bbox.distance_to(&c.position) <= UNLISTED_RANGE_M)
            .map(|(id, _)| id.clone())
            .collect();
        if visible_from.is_empty() {
            continue;
        }
        out.push(SceneObject {
            id: o.id.clone(),
            raw_name: o.raw_label.clone(),
            category: category.to_string(),
            nyu40: labels.get(&o.raw_label).and_then(|l| l.nyu40.clone()),
            bbox: o.bbox,
            provenance: BoxProvenance::Annotated,
            visible_from,
        });
    }
    out
}

/// Box size (long horizontal side, short horizontal side, height; metres) of an estimated box.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SizePriors {
    by_name: BTreeMap<String, Vector3<f64>>,
    by_category: BTreeMap<String, Vector3<f64>>,
    global: Vector3<f64>,
}

/// A raw name or category needs this many annotated boxes before its median is used.
pub const MIN_SIZE_SAMPLES: usize = 3;

impl SizePriors {
    /// Median sizes of annotated boxes: per normalised raw name and per mpcat40 category with at
    /// least [`MIN_SIZE_SAMPLES`] boxes, and a global median over the non-structural boxes.
    /// Each dimension's median is taken separately over (long side, short side, height).
    pub fn from_annotated(objects: &[AnnotatedObject], labels: &MatterportLabels) -> Self {
        let mut by_name: BTreeMap<String, Vec<Vector3<f64>>> = BTreeMap::new();
        let mut by_category: BTreeMap<String, Vec<Vector3<f64>>> = BTreeMap::new();
        let mut global = Vec::new();
        for o in objects {
            let s = o.bbox.size;
            let dims = Vector3::new(s.x.max(s.y), s.x.min(s.y), s.z);
            let category = labels.mpcat40_of(&o.raw_label).to_string();
            if !labels.is_structural(&o.raw_label) {
                global.push(dims);
            }
            by_name.entry(normalize_label(&o.raw_label)).or_default().push(dims);
            by_category.entry(category).or_default().push(dims);
        }
        let medians = |m: BTreeMap<String, Vec<Vector3<f64>>>| {
            m.into_iter().filter(|(_, v)| v.len() >= MIN_SIZE_SAMPLES).map(|(k, v)| (k, median_dims(&v))).collect()
        };
        let global = if global.is_empty() { Vector3::new(0.5, 0.5, 0.5) } else { median_dims(&global) };
        Self { by_name: medians(by_name), by_category: medians(by_category), global }
    }

    /// The size for an object: its raw name's median, else its category's, else the global one.
    pub fn size_of(&self, raw_name: &str, category: &str) -> Vector3<f64> {
        self.by_name
            .get(&normalize_label(raw_name))
            .or_else(|| self.by_category.get(category))
            .copied()
            .unwrap_or(self.global)
    }

    /// The global median size.
    pub fn global(&self) -> Vector3<f64> {
        self.global
    }
}

fn median_dims(v: &[Vector3<f64>]) -> Vector3<f64> {
    Vector3::from_fn(|i, _| median(v.iter().map(|d| d[i]).collect()))
}

/// Median of a non-empty list (mean of the two middle values for an even count).
pub(crate) fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_to_a_rotated_box() {
        // 2 m x 0.2 m box rotated by 90 degrees: its long side runs along world y.
        let b =
            OrientedBox::from_yaw(Point3::new(1.0, 1.0, 0.0), Vector3::new(2.0, 0.2, 1.0), std::f64::consts::FRAC_PI_2);
        assert_eq!(b.distance_to(&Point3::new(1.0, 1.9, 0.0)), 0.0);
        assert!((b.distance_to(&Point3::new(1.5, 1.0, 0.0)) - 0.4).abs() < 1e-12);
        assert!((b.distance_to(&Point3::new(1.0, 3.0, 0.0)) - 1.0).abs() < 1e-12);
        assert!((b.distance_to(&Point3::new(1.4, 2.3, 0.5)) - (0.3f64 * 0.3 + 0.3 * 0.3).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn median_of_even_and_odd_lists() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(vec![4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(Vec::new()).is_nan());
    }
}
