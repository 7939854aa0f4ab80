//! The NPZ format: `<dir>/<scan>.npz` as `np.savez` or `np.savez_compressed` writes it (a zip of
//! `.npy` arrays, stored or deflated, zip64 headers included), with the string tables in the
//! sidecar `<dir>/<scan>.npz.json`. See README.md for the arrays.

use std::collections::BTreeMap;
use std::io::{Cursor, Read};
use std::path::{Path, PathBuf};

// zip inflates `np.savez_compressed` archives through flate2; this crate depends on flate2
// only to select its pure-Rust backend (miniz_oxide).
use flate2 as _;
use serde::Deserialize;

use crate::ReplayError;
use crate::json::decode;
use crate::npy::{NpyArray, parse_npy};
use crate::record::{Recorded, ScanRecord, check_box, check_format, check_score};

/// The arrays a recording is made of; any other array in the archive is not read.
pub const ARRAYS: [&str; 5] = ["viewpoint", "pred_bbox", "labels", "scores", "instance"];

/// The sidecar: the string tables the arrays index into.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Sidecar {
    format: String,
    viewpoints: Vec<String>,
    classes: Vec<String>,
    #[serde(default)]
    vocabulary: Option<String>,
    /// Free text (which detector, which checkpoint); not read.
    #[serde(default, rename = "source")]
    _source: Option<String>,
}

/// The sidecar of an NPZ file: the same path with `.json` appended (`s.npz` -> `s.npz.json`).
pub fn sidecar_path(npz: &Path) -> PathBuf {
    let mut name = npz.as_os_str().to_os_string();
    name.push(".json");
    PathBuf::from(name)
}

/// The arrays of `names` found in the archive `bytes` (the content of `path`); a name the
/// archive lacks is absent from the map. Every other entry is left unread.
pub fn read_arrays(path: &Path, bytes: &[u8], names: &[&str]) -> Result<BTreeMap<String, NpyArray>, ReplayError> {
    let mut archive = zip::ZipArchive::new(Cursor::new(bytes))
        .map_err(|e| ReplayError::invalid(path, "zip archive", format!("not a readable .npz: {e}")))?;
    let mut arrays = BTreeMap::new();
    for name in names {
        let entry_name = format!("{name}.npy");
        let mut entry = match archive.by_name(&entry_name) {
            Ok(entry) => entry,
            Err(zip::result::ZipError::FileNotFound) => continue,
            Err(e) => return Err(ReplayError::invalid(path, format!("array `{name}`"), e.to_string())),
        };
        let mut content = Vec::new();
        entry
            .read_to_end(&mut content)
            .map_err(|e| ReplayError::invalid(path, format!("array `{name}`"), format!("cannot extract: {e}")))?;
        arrays.insert(name.to_string(), parse_npy(path, name, &content)?);
    }
    Ok(arrays)
}

/// The names of every entry in the archive, for messages about a missing array.
fn entry_names(bytes: &[u8]) -> String {
    let names: Vec<String> = zip::ZipArchive::new(Cursor::new(bytes))
        .map(|a| a.file_names().map(|n| n.trim_end_matches(".npy").to_string()).collect())
        .unwrap_or_default();
    if names.is_empty() { "none".into() } else { names.join(", ") }
}

/// Parses and checks an NPZ recording: `bytes` read from `path`, `sidecar` from `sidecar_path`.
pub fn parse_npz(path: &Path, bytes: &[u8], sidecar_path: &Path, sidecar: &[u8]) -> Result<ScanRecord, ReplayError> {
    let tables: Sidecar = decode(sidecar_path, sidecar)?;
    check_format(sidecar_path, "`format`", &tables.format)?;
    let mut viewpoints: BTreeMap<String, Vec<Recorded>> = BTreeMap::new();
    for (k, v) in tables.viewpoints.iter().enumerate() {
        if viewpoints.insert(v.clone(), Vec::new()).is_some() {
            return Err(ReplayError::invalid(
                sidecar_path,
                format!("viewpoints[{k}]"),
                format!("`{v}` is listed twice"),
            ));
        }
    }
    let arrays = read_arrays(path, bytes, &ARRAYS)?;
    let get = |name: &str| {
        arrays.get(name).ok_or_else(|| {
            let detail = format!("missing (the archive holds: {})", entry_names(bytes));
            ReplayError::invalid(path, format!("array `{name}`"), detail)
        })
    };
    let viewpoint = get("viewpoint")?;
    let n = match viewpoint.shape.as_slice() {
        [n] => *n,
        other => return Err(ReplayError::invalid(path, "array `viewpoint`", format!("shape {other:?}, expected [N]"))),
    };
    let shape = |name: &str, a: &NpyArray, expected: &[usize]| {
        if a.shape == expected {
            Ok(())
        } else {
            let detail = format!("shape {:?}, expected {expected:?} (N = {n} rows, from `viewpoint`)", a.shape);
            Err(ReplayError::invalid(path, format!("array `{name}`"), detail))
        }
    };
    let ints = |name: &str, a: &NpyArray| {
        a.ints().ok_or_else(|| {
            let detail = format!("dtype {}, expected an integer dtype (<i8 or <i4)", a.descr());
            ReplayError::invalid(path, format!("array `{name}`"), detail)
        })
    };
    let floats = |name: &str, a: &NpyArray| {
        a.floats().ok_or_else(|| {
            let detail = format!("dtype {}, expected a float dtype (<f4 or <f8)", a.descr());
            ReplayError::invalid(path, format!("array `{name}`"), detail)
        })
    };
    let (bbox, labels, scores) = (get("pred_bbox")?, get("labels")?, get("scores")?);
    shape("pred_bbox", bbox, &[n, 6])?;
    shape("labels", labels, &[n])?;
    shape("scores", scores, &[n])?;
    let instance = match arrays.get("instance") {
        Some(a) => {
            shape("instance", a, &[n])?;
            Some(ints("instance", a)?)
        }
        None => None,
    };
    let (vp_index, bbox, labels, scores) =
        (ints("viewpoint", viewpoint)?, floats("pred_bbox", bbox)?, ints("labels", labels)?, floats("scores", scores)?);
    for i in 0..n {
        let row = |name: &str| format!("array `{name}` row {i}");
        let vp = usize::try_from(vp_index[i]).ok().and_then(|k| tables.viewpoints.get(k)).ok_or_else(|| {
            let detail =
                format!("index {} outside the sidecar's {} `viewpoints`", vp_index[i], tables.viewpoints.len());
            ReplayError::invalid(path, row("viewpoint"), detail)
        })?;
        let label = usize::try_from(labels[i]).ok().and_then(|k| tables.classes.get(k)).ok_or_else(|| {
            let detail = format!("index {} outside the sidecar's {} `classes`", labels[i], tables.classes.len());
            ReplayError::invalid(path, row("labels"), detail)
        })?;
        let mut b = [0.0; 6];
        b.copy_from_slice(&bbox[6 * i..6 * i + 6]);
        let (min, max) = check_box(path, &row("pred_bbox"), b)?;
        let score = check_score(path, &row("scores"), scores[i])?;
        let record =
            // Arrays cannot hold "none": a negative instance id stands for it.
            Recorded { label: label.clone(), score, min, max, instance: instance.as_ref().map(|v| v[i]).filter(|id| *id >= 0).map(|id| id.to_string()) };
        viewpoints.entry(vp.clone()).or_default().push(record);
    }
    Ok(ScanRecord { path: path.to_path_buf(), vocabulary: tables.vocabulary, viewpoints })
}
