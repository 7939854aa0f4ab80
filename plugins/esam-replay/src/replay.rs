//! The `esam-replay` perception module: per call, the detections recorded at the call's
//! (scan, viewpoint), filtered by score and capped per viewpoint.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use vlnbound_plugin_sdk::core::{Detection, ModuleError, Observation, Perception, PerceptionInput};
use vlnbound_plugin_sdk::{Manifest, PluginInfo};

use crate::ReplayError;
use crate::json::parse_json;
use crate::npz::{parse_npz, sidecar_path};
use crate::params::{MissingPolicy, ReplayParams};
use crate::record::ScanRecord;

/// Where a scan's recording lives, if anywhere: the JSON file, or the NPZ file and its sidecar.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RecordingFile {
    /// `<dir>/<scan>.json`.
    Json(PathBuf),
    /// `<dir>/<scan>.npz` and `<dir>/<scan>.npz.json`.
    Npz(PathBuf),
}

/// The recording of `scan` in `dir`: `None` when neither file exists, an error when both do or
/// when the scan id cannot be a file name.
pub fn locate(dir: &Path, scan: &str) -> Result<Option<RecordingFile>, ReplayError> {
    let plain = !scan.is_empty() && scan != "." && scan != ".." && !scan.contains(['/', '\\', '\0']);
    if !plain {
        return Err(ReplayError::BadScan { scan: scan.to_string() });
    }
    let json = dir.join(format!("{scan}.json"));
    let npz = dir.join(format!("{scan}.npz"));
    match (json.is_file(), npz.is_file()) {
        (true, true) => Err(ReplayError::Ambiguous { scan: scan.to_string(), json, npz }),
        (true, false) => Ok(Some(RecordingFile::Json(json))),
        (false, true) => Ok(Some(RecordingFile::Npz(npz))),
        (false, false) => Ok(None),
    }
}

fn read(path: &Path) -> Result<Vec<u8>, ReplayError> {
    std::fs::read(path).map_err(|error| ReplayError::Read { path: path.to_path_buf(), error })
}

/// Reads, parses and checks a scan's recording (its vocabulary against `vocabulary`).
pub fn load(file: &RecordingFile, vocabulary: &str) -> Result<ScanRecord, ReplayError> {
    let record = match file {
        RecordingFile::Json(path) => parse_json(path, &read(path)?)?,
        RecordingFile::Npz(path) => {
            let sidecar = sidecar_path(path);
            if !sidecar.is_file() {
                let detail = format!("the string tables {} do not exist", sidecar.display());
                return Err(ReplayError::invalid(path, "sidecar", detail));
            }
            parse_npz(path, &read(path)?, &sidecar, &read(&sidecar)?)?
        }
    };
    record.check_vocabulary(vocabulary)?;
    Ok(record)
}

/// Replays recorded detections (the paper's ESAM arm, or any detector run offline).
///
/// Each scan's file is parsed on first use and kept, as is a failure to parse it (every call
/// on that scan then fails with the same message). Output: the viewpoint's detections scoring
/// at least `score_threshold`, highest score first (ties in file order), at most `top_k`.
#[derive(Debug, Clone)]
pub struct EsamReplay {
    params: ReplayParams,
    scans: BTreeMap<String, Result<Option<ScanRecord>, ModuleError>>,
}

impl EsamReplay {
    /// A module with checked parameters (the directory must exist).
    pub fn new(params: ReplayParams) -> Result<Self, ModuleError> {
        params.validate()?;
        Ok(Self { params, scans: BTreeMap::new() })
    }

    /// The parameters.
    pub fn params(&self) -> &ReplayParams {
        &self.params
    }

    /// The recording of `scan`, parsed on first use; `None` when the scan has no file.
    pub fn scan(&mut self, scan: &str) -> Result<Option<&ScanRecord>, ModuleError> {
        if !self.scans.contains_key(scan) {
            let loaded = locate(&self.params.dir, scan)
                .and_then(|file| file.map(|f| load(&f, &self.params.vocabulary)).transpose())
                .map_err(ModuleError::from);
            self.scans.insert(scan.to_string(), loaded);
        }
        match self.scans.get(scan) {
            Some(Ok(record)) => Ok(record.as_ref()),
            Some(Err(e)) => Err(e.clone()),
            None => Ok(None),
        }
    }

    /// The detections replayed at `viewpoint` of `scan` (see the type's docs).
    pub fn detections(&mut self, scan: &str, viewpoint: &str) -> Result<Vec<Detection>, ModuleError> {
        let (threshold, top_k, policy) = (self.params.score_threshold, self.params.top_k, self.params.missing);
        let dir = self.params.dir.clone();
        let record = self.scan(scan)?;
        let Some(recorded) = record.and_then(|r| r.viewpoint(viewpoint)) else {
            if policy == MissingPolicy::Empty {
                return Ok(Vec::new());
            }
            let detail = match record {
                Some(r) => format!("{} has no entry for this viewpoint", r.path.display()),
                None => {
                    let (json, npz) = (dir.join(format!("{scan}.json")), dir.join(format!("{scan}.npz")));
                    format!("no recording: neither {} nor {} exists", json.display(), npz.display())
                }
            };
            let e = ReplayError::Missing { scan: scan.to_string(), viewpoint: viewpoint.to_string(), detail };
            return Err(e.into());
        };
        // Compared as f32, the type scores are kept in: a score of 0.7 in the file passes 0.7.
        let threshold = threshold as f32;
        let mut kept: Vec<_> = recorded.iter().filter(|r| r.score >= threshold).collect();
        // A stable sort: equal scores keep their file order.
        kept.sort_by(|a, b| b.score.total_cmp(&a.score));
        if top_k > 0 {
            kept.truncate(top_k);
        }
        Ok(kept.into_iter().map(|r| r.detection()).collect())
    }
}

impl Perception for EsamReplay {
    fn observe(&mut self, input: &PerceptionInput) -> Result<Observation, ModuleError> {
        let mut detections = self.detections(&input.scan, &input.viewpoint)?;
        // `object_id` names ground-truth objects: a recorded instance id is passed on only when
        // it is one of the viewpoint's objects (a recording matched to the scan's ids).
        for d in &mut detections {
            if d.object_id.as_ref().is_some_and(|id| !input.ideal.iter().any(|o| o.id == *id)) {
                d.object_id = None;
            }
        }
        Ok(Observation { vocabulary: self.params.vocabulary.clone(), detections })
    }
}

impl PluginInfo for EsamReplay {
    fn manifest() -> Manifest {
        crate::params::manifest()
    }

    fn from_params(params: &serde_json::Value) -> Result<Self, ModuleError> {
        Self::new(ReplayParams::from_table(params)?)
    }
}
