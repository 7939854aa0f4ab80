//! Per-scan object tables: the ideal observations.
//!
//! Every object carries where its box came from ([`BoxProvenance`]), because only one
//! Matterport scan (5q7pvUzZiYa) has annotated 3D boxes; the others are estimated from
//! per-view observations and are therefore less trustworthy for the fast-navigator study.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::geometry::OrientedBox;

/// Where an object's 3D box comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoxProvenance {
    /// A human-annotated oriented box (VLA-3D, scan 5q7pvUzZiYa).
    Annotated,
    /// Estimated from per-view observations (NavGPT heading/distance, REVERIE 2D boxes);
    /// size from per-category medians; upright.
    Estimated,
    /// Generated geometry of the synthetic world: exact by construction.
    Synthetic,
}

/// One object of a scan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneObject {
    /// Object id, unique within the scan (Matterport object ids for real scans).
    pub id: String,
    /// Raw name as annotated (`"sliding door"`; REVERIE's `#` replaced by spaces).
    pub raw_name: String,
    /// Mapped category in the mpcat40 vocabulary (`"door"`), `"unknown"` if unmapped.
    pub category: String,
    /// NYU40 class name, if the label tables map the raw name.
    pub nyu40: Option<String>,
    /// The object's box in the world frame.
    pub bbox: OrientedBox,
    /// Where the box comes from.
    pub provenance: BoxProvenance,
    /// Viewpoints that see the object (REVERIE's rule: within 3 m and visible), sorted.
    pub visible_from: Vec<String>,
}

/// The objects of one scan and, for each viewpoint, the objects it sees.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(into = "TableFile", try_from = "TableFile")]
pub struct ObjectTable {
    scan: String,
    objects: Vec<SceneObject>,
    by_viewpoint: BTreeMap<String, Vec<u32>>,
}

/// The on-disk form of an object table (`objects/<scan>.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TableFile {
    scan: String,
    objects: Vec<SceneObject>,
}

impl From<ObjectTable> for TableFile {
    fn from(t: ObjectTable) -> Self {
        TableFile { scan: t.scan, objects: t.objects }
    }
}

impl TryFrom<TableFile> for ObjectTable {
    type Error = String;
    fn try_from(f: TableFile) -> Result<Self, String> {
        for o in &f.objects {
            o.bbox.validate().map_err(|e| format!("object `{}` of scan `{}`: {e}", o.id, f.scan))?;
        }
        Ok(ObjectTable::new(f.scan, f.objects))
    }
}

impl ObjectTable {
    /// Builds the table and its per-viewpoint index. Objects are kept in the given order.
    pub fn new(scan: impl Into<String>, objects: Vec<SceneObject>) -> Self {
        let mut by_viewpoint: BTreeMap<String, Vec<u32>> = BTreeMap::new();
        for (i, o) in objects.iter().enumerate() {
            for v in &o.visible_from {
                by_viewpoint.entry(v.clone()).or_default().push(i as u32);
            }
        }
        Self { scan: scan.into(), objects, by_viewpoint }
    }

    /// The scan id.
    pub fn scan(&self) -> &str {
        &self.scan
    }

    /// All objects.
    pub fn objects(&self) -> &[SceneObject] {
        &self.objects
    }

    /// Indices (into [`Self::objects`]) of the objects visible from `viewpoint`, in table order.
    pub fn visible_indices(&self, viewpoint: &str) -> &[u32] {
        self.by_viewpoint.get(viewpoint).map_or(&[], Vec::as_slice)
    }

    /// The objects visible from `viewpoint`, in table order.
    pub fn visible_from(&self, viewpoint: &str) -> impl Iterator<Item = &SceneObject> {
        self.visible_indices(viewpoint).iter().map(|&i| &self.objects[i as usize])
    }

    /// Viewpoints that see at least one object.
    pub fn viewpoints(&self) -> impl Iterator<Item = &str> {
        self.by_viewpoint.keys().map(String::as_str)
    }

    /// Number of objects with the given provenance.
    pub fn count(&self, provenance: BoxProvenance) -> usize {
        self.objects.iter().filter(|o| o.provenance == provenance).count()
    }
}
