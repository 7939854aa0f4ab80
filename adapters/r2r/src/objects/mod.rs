//! Per-scan object tables: the ideal observations of the real scans.
//!
//! A table holds the objects REVERIE lists around the scan's viewpoints, each with its raw
//! Matterport name, mpcat40 category (`unknown` when the label table does not map the name),
//! NYU40 class, a 3D box and the viewpoints that see it.
//!
//! - **Which objects.** REVERIE's objects: those whose centre lies within about 2 m of a
//!   viewpoint's camera (REVERIE says 3 m; 99.98% of NavGPT's distances are below 2.0 m) and
//!   that are visible in at least one of the viewpoint's 36 views. REVERIE leaves out walls,
//!   floors, ceilings, and also doors and door frames (only `doorway`, `arch` and `sliding door`
//!   appear), so the tables have no structural objects to filter; structural categories are
//!   still recognisable with [`MatterportLabels::is_structural`] for tables from other sources.
//!   On the annotated scan, [`TableOptions::unlisted_annotated`] adds the annotated landmarks
//!   REVERIE leaves out (39 doors and door frames among 85 objects), seen by a range rule.
//! - **`visible_from`.** The viewpoints whose REVERIE listing of the object has a non-empty
//!   `visible_pos`, sorted. A listing with an empty `visible_pos` (in range, but occluded in every
//!   view; 27% of all listings) does not make the viewpoint see the object, and an object with
//!   no visible listing at all is left out of the table ([`TableStats::never_visible`]).
//! - **Boxes.** `annotated` where the scan has VLA-3D boxes (5q7pvUzZiYa; object ids equal
//!   REVERIE's), else `estimated`: the centroid from REVERIE's 2D boxes (bearing) and NavGPT's
//!   distances, averaged over the viewpoints that see the object; the size is the median of
//!   the annotated boxes of the same raw name, else of the same mpcat40 category, else of all
//!   non-structural boxes (on 5q7pvUzZiYa); the box is upright with its long side across the
//!   mean line of sight (see [`estimate`]).
//! - **Synthetic data.** `<data_dir>/objects/<scan>.json` (the serde form of [`ObjectTable`]),
//!   when present, is read instead, so the synthetic world uses the same code path.
//!
//! Conventions (checked on 5q7pvUzZiYa by `scripts/explore_object_conventions.py`): headings
//! are absolute, clockwise from world +y, for REVERIE's views and NavGPT's entries alike; see
//! [`views`], [`estimate`] and [`annotated`].

pub mod annotated;
mod build;
pub mod estimate;
pub mod sources;
pub mod views;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use vlnbound_core::ObjectTable;

use crate::R2rError;
use crate::connectivity::connectivity_path;
use crate::labels::MatterportLabels;
use annotated::{SizePriors, read_vla3d_objects, vla3d_csv_path};
use build::{ScanInputs, build_table};
use sources::{navgpt_path, read_cameras, read_navgpt, read_reverie, reverie_path};
use vlnbound_io::read_json;

/// The Matterport scan with annotated 3D boxes; its boxes also give the size priors.
pub const ANNOTATED_SCAN: &str = "5q7pvUzZiYa";

/// `<data_dir>/objects/<scan>.json`: a table in vlnbound's own format.
pub fn table_path(data_dir: &Path, scan: &str) -> PathBuf {
    data_dir.join("objects").join(format!("{scan}.json"))
}

/// How to build tables from the real data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TableOptions {
    /// Use annotated boxes where a scan has them (default). `false` estimates every box, which
    /// is how the estimator is checked against the annotations.
    pub annotated_boxes: bool,
    /// Also take the annotated objects REVERIE does not list (default `false`): on
    /// 5q7pvUzZiYa its doors and door frames, among others; see
    /// [`annotated::unlisted_objects`]. Their `visible_from` is a range rule without occlusion,
    /// so they are off by default to keep every scan on REVERIE's rule.
    pub unlisted_annotated: bool,
}

impl Default for TableOptions {
    fn default() -> Self {
        Self { annotated_boxes: true, unlisted_annotated: false }
    }
}

/// What went into one scan's table.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TableStats {
    /// The scan.
    pub scan: String,
    /// Objects in the table.
    pub objects: usize,
    /// Objects with an annotated box.
    pub annotated: usize,
    /// Objects with an estimated box.
    pub estimated: usize,
    /// Objects whose raw name the label table does not map.
    pub unknown_category: usize,
    /// Annotated objects added that REVERIE does not list ([`TableOptions::unlisted_annotated`]).
    pub unlisted_annotated: usize,
    /// REVERIE objects left out because no viewpoint sees them.
    pub never_visible: usize,
    /// (object, viewpoint) sightings.
    pub sightings: usize,
    /// Sightings without a NavGPT distance (the scan's median distance was used).
    pub sightings_without_distance: usize,
    /// Whether the table was read from `objects/<scan>.json`.
    pub from_table_file: bool,
}

/// The scan-independent inputs (label table and size priors), loaded once for many scans.
#[derive(Debug, Clone)]
pub struct ObjectSources {
    labels: MatterportLabels,
    sizes: SizePriors,
}

impl ObjectSources {
    /// Loads the Matterport label table and the size priors of [`ANNOTATED_SCAN`].
    pub fn load(data_dir: &Path) -> Result<Self, R2rError> {
        let labels = MatterportLabels::load(data_dir)?;
        let annotated = read_vla3d_objects(&vla3d_csv_path(data_dir, ANNOTATED_SCAN))?;
        let sizes = SizePriors::from_annotated(&annotated, &labels);
        Ok(Self { labels, sizes })
    }

    /// The Matterport label table.
    pub fn labels(&self) -> &MatterportLabels {
        &self.labels
    }

    /// The size priors of estimated boxes.
    pub fn sizes(&self) -> &SizePriors {
        &self.sizes
    }

    /// Builds the table of `scan` from the real data (ignores `objects/<scan>.json`).
    pub fn build(
        &self,
        data_dir: &Path,
        scan: &str,
        options: &TableOptions,
    ) -> Result<(ObjectTable, TableStats), R2rError> {
        let rpath = reverie_path(data_dir, scan);
        let reverie = read_reverie(&rpath)?;
        let npath = navgpt_path(data_dir, scan);
        let navgpt = if npath.exists() { Some(read_navgpt(&npath)?) } else { None };
        let cpath = connectivity_path(data_dir, scan);
        let cameras = read_cameras(&cpath)?;
        let apath = vla3d_csv_path(data_dir, scan);
        let annotated =
            if options.annotated_boxes && apath.exists() { Some(read_vla3d_objects(&apath)?) } else { None };
        build_table(&ScanInputs {
            scan,
            reverie_path: &rpath,
            reverie: &reverie,
            navgpt: navgpt.as_ref(),
            connectivity_path: &cpath,
            cameras: &cameras,
            annotated: annotated.as_deref(),
            unlisted: options.unlisted_annotated,
            labels: &self.labels,
            sizes: &self.sizes,
        })
    }

    /// The table of `scan`: `objects/<scan>.json` if present, else built from the real data.
    pub fn table(
        &self,
        data_dir: &Path,
        scan: &str,
        options: &TableOptions,
    ) -> Result<(ObjectTable, TableStats), R2rError> {
        match read_table_file(data_dir, scan)? {
            Some(t) => Ok(stats_of_file(t)),
            None => self.build(data_dir, scan, options),
        }
    }
}

/// Reads `objects/<scan>.json` if it exists, checking that it is the table of `scan`.
pub fn read_table_file(data_dir: &Path, scan: &str) -> Result<Option<ObjectTable>, R2rError> {
    let path = table_path(data_dir, scan);
    if !path.exists() {
        return Ok(None);
    }
    let table: ObjectTable = read_json(&path)?;
    if table.scan() != scan {
        return Err(R2rError::invalid(&path, format!("the table is of scan `{}`, expected `{scan}`", table.scan())));
    }
    Ok(Some(table))
}

fn stats_of_file(t: ObjectTable) -> (ObjectTable, TableStats) {
    let stats = TableStats {
        scan: t.scan().to_string(),
        objects: t.objects().len(),
        annotated: t.count(vlnbound_core::BoxProvenance::Annotated),
        estimated: t.count(vlnbound_core::BoxProvenance::Estimated),
        from_table_file: true,
        ..TableStats::default()
    };
    (t, stats)
}

/// The object table of one scan (see the module docs).
pub fn load_table(data_dir: &Path, scan: &str) -> Result<ObjectTable, R2rError> {
    if let Some(t) = read_table_file(data_dir, scan)? {
        return Ok(t);
    }
    Ok(ObjectSources::load(data_dir)?.build(data_dir, scan, &TableOptions::default())?.0)
}

/// The object tables of every scan, sorted by scan id, with their stats. Scans are loaded in
/// parallel (up to 8 threads); [`ObjectSources::build`] in a loop is the single-threaded path.
pub fn load_all_tables_with_stats(
    data_dir: &Path,
    options: &TableOptions,
) -> Result<Vec<(ObjectTable, TableStats)>, R2rError> {
    let scans = scan_ids(data_dir)?;
    let needs_sources = scans.iter().any(|s| !table_path(data_dir, s).exists());
    let sources = if needs_sources { Some(ObjectSources::load(data_dir)?) } else { None };
    vlnbound_io::par::map(&scans, |scan| match (read_table_file(data_dir, scan)?, &sources) {
        (Some(t), _) => Ok(stats_of_file(t)),
        (None, Some(s)) => s.build(data_dir, scan, options),
        (None, None) => Err(R2rError::invalid(table_path(data_dir, scan), "the table file disappeared while loading")),
    })
    .into_iter()
    .collect()
}

/// The object tables of every scan, sorted by scan id.
pub fn load_all_tables(data_dir: &Path) -> Result<Vec<ObjectTable>, R2rError> {
    Ok(load_all_tables_with_stats(data_dir, &TableOptions::default())?.into_iter().map(|(t, _)| t).collect())
}

/// The scans of a data directory: `mp3d/connectivity/scans.txt` if present, else every scan
/// with an `objects/<scan>.json` or a `reverie_bbox/<scan>.json`. Sorted, without duplicates.
pub fn scan_ids(data_dir: &Path) -> Result<Vec<String>, R2rError> {
    let list = data_dir.join("mp3d").join("connectivity").join("scans.txt");
    let mut scans: Vec<String> = if list.exists() {
        let text = std::fs::read_to_string(&list).map_err(|e| R2rError::io(&list, e))?;
        text.lines().map(str::trim).filter(|l| !l.is_empty()).map(str::to_string).collect()
    } else {
        let mut v = Vec::new();
        for dir in [data_dir.join("objects"), data_dir.join("reverie_bbox")] {
            let Ok(entries) = std::fs::read_dir(&dir) else { continue };
            for e in entries {
                let e = e.map_err(|err| R2rError::io(&dir, err))?;
                let name = e.file_name().to_string_lossy().into_owned();
                if let Some(stem) = name.strip_suffix(".json") {
                    v.push(stem.to_string());
                }
            }
        }
        v
    };
    scans.sort();
    scans.dedup();
    Ok(scans)
}
