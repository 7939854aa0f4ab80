//! Verifying a whole data directory (`vlnbound data check`): every problem is collected, none
//! stops the check.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use serde::Serialize;
use vlnbound_core::{BoxProvenance, NavGraph, Split};

use crate::connectivity::{connectivity_path, load_graph};
use crate::episodes::{read_split, split_path};
use crate::objects::{ObjectSources, TableOptions, read_table_file, table_path};
use vlnbound_io::par;

/// The label files every data directory must have (under `labels/`).
pub const LABEL_FILES: [&str; 7] = [
    "mpcat40.tsv",
    "matterport_category_mappings.tsv",
    "scannetv2-labels.combined.tsv",
    "scannet_20_benchmark_classes.txt",
    "nyu_40_classes_enumerated.txt",
    "label_lists.json",
    "esam_scannet_label_lists.json",
];

/// The one Matterport scan with VLA-3D boxes.
pub const VLA3D_SCAN: &str = "5q7pvUzZiYa";

/// Tolerance between a split's `distance` and the length of its reference path (the field is
/// rounded to centimetres).
pub const DISTANCE_TOLERANCE_M: f64 = 0.01;

/// What a data directory holds.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct DataCounts {
    /// Scans whose connectivity loaded.
    pub scans: usize,
    /// Included viewpoints over those scans.
    pub viewpoints: usize,
    /// Undirected edges over those scans.
    pub edges: usize,
    /// Paths per split present.
    pub paths: BTreeMap<String, usize>,
    /// Episodes (instructions) per split present.
    pub episodes: BTreeMap<String, usize>,
    /// Reference paths longer than the shortest path, per split.
    pub detour_paths: BTreeMap<String, usize>,
    /// Object tables that loaded (one per scan of the R2R splits).
    pub object_tables: usize,
    /// Objects over those tables.
    pub objects: usize,
    /// Objects with an annotated box (VLA-3D).
    pub annotated_boxes: usize,
    /// Objects with an estimated box (REVERIE + NavGPT).
    pub estimated_boxes: usize,
    /// Objects of a synthetic world (exact boxes).
    pub synthetic_boxes: usize,
}

/// Which kind of directory is checked.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Layout {
    /// The real data: object tables are built from REVERIE, NavGPT, VLA-3D and the label tables.
    #[default]
    Real,
    /// A world in vlnbound's own format (the synthetic world): `objects/<scan>.json` tables
    /// instead of the REVERIE / NavGPT / VLA-3D / label files.
    OwnTables,
}

impl Layout {
    /// `OwnTables` when the directory has `objects/` and no `reverie_bbox/`.
    pub fn of(data_dir: &Path) -> Self {
        if data_dir.join("objects").is_dir() && !data_dir.join("reverie_bbox").exists() {
            Layout::OwnTables
        } else {
            Layout::Real
        }
    }
}

/// The outcome of a check: counts and every problem found.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct CheckReport {
    /// The directory checked.
    pub data_dir: PathBuf,
    /// Its layout.
    pub layout: Layout,
    /// Counts.
    pub counts: DataCounts,
    /// Problems, each naming the file and the item.
    pub problems: Vec<String>,
}

impl CheckReport {
    /// Whether no problem was found.
    pub fn is_ok(&self) -> bool {
        self.problems.is_empty()
    }
}

/// Checks `data_dir`: split files, connectivity of every scan (listed in `scans.txt`, present,
/// or named by a split), reference paths, the presence of the label, REVERIE, NavGPT and
/// VLA-3D files (or, for [`Layout::OwnTables`], of `objects/<scan>.json`), and the object table
/// of every R2R scan.
pub fn check_data_dir(data_dir: &Path) -> CheckReport {
    let mut report =
        CheckReport { data_dir: data_dir.to_path_buf(), layout: Layout::of(data_dir), ..Default::default() };
    let problems = &mut report.problems;
    if !data_dir.is_dir() {
        problems.push(format!("{}: not a directory", data_dir.display()));
        return report;
    }
    let mut scans = listed_scans(data_dir, problems);
    let mut splits = Vec::new();
    for split in Split::ALL {
        let path = split_path(data_dir, split);
        if split == Split::Test && !path.exists() {
            continue; // R2R's test split is optional: it cannot be scored locally.
        }
        match read_split(&path) {
            Ok(episodes) => {
                scans.extend(episodes.iter().map(|e| e.scan.clone()));
                splits.push((split, path, episodes));
            }
            Err(e) => problems.push(e.to_string()),
        }
    }
    let mut graphs: BTreeMap<String, NavGraph> = BTreeMap::new();
    let scans: Vec<String> = scans.into_iter().collect();
    let loaded =
        par::map(&scans, |scan| connectivity_path(data_dir, scan).is_file().then(|| load_graph(data_dir, scan)));
    for (scan, result) in scans.iter().zip(loaded) {
        let Some(result) = result else {
            let path = connectivity_path(data_dir, scan);
            problems.push(format!("{}: missing (connectivity of scan `{scan}`)", path.display()));
            continue;
        };
        match result {
            Ok(g) => {
                report.counts.viewpoints += g.len();
                report.counts.edges += g.edge_count();
                graphs.insert(scan.clone(), g);
            }
            Err(e) => problems.push(e.to_string()),
        }
    }
    report.counts.scans = graphs.len();
    let mut r2r_scans = BTreeSet::new();
    for (split, path, episodes) in &splits {
        let name = split.to_string();
        report.counts.episodes.insert(name.clone(), episodes.len());
        let mut paths = 0;
        let mut detours = 0;
        let mut last_path_id = None;
        for e in episodes {
            if last_path_id == Some(e.path_id) {
                continue; // instructions of one path share it
            }
            last_path_id = Some(e.path_id);
            paths += 1;
            r2r_scans.insert(e.scan.clone());
            let Some(graph) = graphs.get(&e.scan) else {
                if connectivity_path(data_dir, &e.scan).is_file() {
                    continue; // its connectivity failed to load: reported above
                }
                problems.push(format!(
                    "{}: path_id {} is in scan `{}`, which has no connectivity file",
                    path.display(),
                    e.path_id,
                    e.scan
                ));
                continue;
            };
            match check_reference_path(graph, &e.path, *split != Split::Test) {
                Ok((length_m, shortest_m)) => {
                    if length_m > shortest_m + 1e-6 {
                        detours += 1;
                    }
                    if let Some(d) = e.distance_m.filter(|d| (d - length_m).abs() > DISTANCE_TOLERANCE_M) {
                        problems.push(format!(
                            "{}: path_id {}: `distance` {d} m differs from the reference path length {length_m:.4} m",
                            path.display(),
                            e.path_id
                        ));
                    }
                }
                Err(why) => {
                    problems.push(format!("{}: path_id {} (scan `{}`): {why}", path.display(), e.path_id, e.scan))
                }
            }
        }
        report.counts.paths.insert(name.clone(), paths);
        report.counts.detour_paths.insert(name, detours);
    }
    match report.layout {
        Layout::Real => check_side_files(data_dir, &r2r_scans, problems),
        Layout::OwnTables => {
            for scan in &r2r_scans {
                let p = table_path(data_dir, scan);
                if !p.is_file() {
                    problems.push(format!("{}: missing (object table of an R2R scan)", p.display()));
                }
            }
        }
    }
    count_objects(data_dir, &r2r_scans, &mut report.counts, problems);
    report
}

/// Loads the object table of every R2R scan (from `objects/<scan>.json` or built from the real
/// data), counting objects by box provenance; every failing scan is a problem.
fn count_objects(data_dir: &Path, scans: &BTreeSet<String>, counts: &mut DataCounts, problems: &mut Vec<String>) {
    let needs_sources = scans.iter().any(|s| !table_path(data_dir, s).is_file());
    let sources = if needs_sources {
        match ObjectSources::load(data_dir) {
            Ok(s) => Some(s),
            Err(e) => {
                problems.push(format!("object tables cannot be built: {e}"));
                None
            }
        }
    } else {
        None
    };
    let scans: Vec<&String> = scans.iter().collect();
    let options = TableOptions::default();
    let tables = par::map(&scans, |scan| match (read_table_file(data_dir, scan), &sources) {
        (Ok(Some(t)), _) => Some(Ok(t)),
        (Ok(None), Some(s)) => Some(s.build(data_dir, scan, &options).map(|(t, _)| t)),
        (Ok(None), None) => None, // reported above: missing files or unloadable sources
        (Err(e), _) => Some(Err(e)),
    });
    for table in tables.into_iter().flatten() {
        match table {
            Ok(t) => {
                counts.object_tables += 1;
                counts.objects += t.objects().len();
                counts.annotated_boxes += t.count(BoxProvenance::Annotated);
                counts.estimated_boxes += t.count(BoxProvenance::Estimated);
                counts.synthetic_boxes += t.count(BoxProvenance::Synthetic);
            }
            Err(e) => problems.push(e.to_string()),
        }
    }
}

/// Scans named in `mp3d/connectivity/scans.txt` plus those with a connectivity file.
fn listed_scans(data_dir: &Path, problems: &mut Vec<String>) -> BTreeSet<String> {
    let dir = data_dir.join("mp3d").join("connectivity");
    let mut scans = BTreeSet::new();
    let list = dir.join("scans.txt");
    match std::fs::read_to_string(&list) {
        Ok(text) => scans.extend(text.split_whitespace().map(str::to_string)),
        Err(e) => problems.push(format!("{}: {e}", list.display())),
    }
    match std::fs::read_dir(&dir) {
        Ok(entries) => {
            for entry in entries.flatten() {
                let name = entry.file_name().to_string_lossy().into_owned();
                if let Some(scan) = name.strip_suffix("_connectivity.json") {
                    scans.insert(scan.to_string());
                }
            }
        }
        Err(e) => problems.push(format!("{}: {e}", dir.display())),
    }
    scans
}

/// Checks that a reference path uses known viewpoints joined by edges (so its goal is
/// reachable from its start, and every path metric is finite); returns its length and the
/// shortest-path distance from its start to its goal. `data check` and `vlnbound run` both use
/// it, so a path one accepts the other accepts.
pub fn check_reference_path(graph: &NavGraph, path: &[String], needs_goal: bool) -> Result<(f64, f64), String> {
    let mut nodes = Vec::with_capacity(path.len());
    for vp in path {
        nodes.push(graph.index_of(vp).ok_or_else(|| format!("viewpoint `{vp}` is not an included viewpoint"))?);
    }
    if needs_goal && nodes.len() < 2 {
        return Err("the reference path has a single viewpoint".into());
    }
    let mut length_m = 0.0;
    for w in nodes.windows(2) {
        length_m += graph.edge_length(w[0], w[1]).ok_or_else(|| {
            format!("no edge between consecutive viewpoints `{}` and `{}`", graph.id(w[0]), graph.id(w[1]))
        })?;
    }
    let shortest_m = graph.distance(nodes[0], nodes[nodes.len() - 1]);
    Ok((length_m, shortest_m))
}

/// Presence of the label, REVERIE, NavGPT and VLA-3D files.
fn check_side_files(data_dir: &Path, r2r_scans: &BTreeSet<String>, problems: &mut Vec<String>) {
    let mut require = |p: PathBuf, what: &str| {
        if !p.is_file() {
            problems.push(format!("{}: missing ({what})", p.display()));
        }
    };
    for f in LABEL_FILES {
        require(data_dir.join("labels").join(f), "label table");
    }
    for scan in r2r_scans {
        require(data_dir.join("reverie_bbox").join(format!("{scan}.json")), "REVERIE objects of an R2R scan");
        require(
            data_dir.join("navgpt").join("objects_list").join(format!("{scan}.json")),
            "NavGPT object list of an R2R scan",
        );
        require(
            data_dir.join("navgpt").join("observations_summarized").join(format!("{scan}_summarized.json")),
            "NavGPT captions of an R2R scan",
        );
    }
    let vla = data_dir.join("vla3d").join("Matterport").join(VLA3D_SCAN);
    for suffix in ["object_result.csv", "region_result.csv", "objects.json"] {
        require(vla.join(format!("{VLA3D_SCAN}_{suffix}")), "VLA-3D boxes");
    }
}
