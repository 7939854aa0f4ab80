//! VLA-3D's annotated oriented boxes (`vla3d/Matterport/<scan>/<scan>_object_result.csv`) and
//! the per-category box sizes measured on them.
//!
//! `object_bbox_heading` is a counter-clockwise yaw (radians, seen from above) of the box's x
//! axis from world +x: `world_from_box = Rz(heading)`, box x extent `object_bbox_xlength`. This
//! reproduces the 8 corners of `<scan>_objects.json` to 1e-14 m for all 336 objects listed
//! there, while the clockwise reading misses by 0.1 m (median) to 5 m.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::{Point3, Vector3};
use vlnbound_core::OrientedBox;
use vlnbound_core::text::normalize_label;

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
                format!("line {line}: {} fields, but the header has {} and the box needs the first {needed}", fields.len(), header.len()),
            ));
        }
        let num = |k: usize| -> Result<f64, R2rError> {
            let s = fields[cols[k]];
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| R2rError::invalid(path, format!("line {line}: column `{}`: `{s}` is not a finite number", names[k])))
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
        self.by_name.get(&normalize_label(raw_name)).or_else(|| self.by_category.get(category)).copied().unwrap_or(self.global)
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
