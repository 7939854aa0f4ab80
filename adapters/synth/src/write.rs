//! Writes a world in the real data's layout, so every loader reads it unchanged:
//! `mp3d/connectivity/<scan>_connectivity.json` and `scans.txt`, `r2r/R2R_<split>.json`,
//! `objects/<scan>.json`. Output is byte-identical for one config: coordinates are rounded to
//! 1e-6 when generated, serde_json prints floats by the shortest round-trip rule, and nothing
//! is written in hash order.

use std::path::{Path, PathBuf};

use serde::Serialize;
use vlnbound_core::Split;

use crate::house::House;
use crate::{SynthError, World};

/// One viewpoint of a connectivity file, in Matterport's field order.
#[derive(Serialize)]
struct ConnectivityRecord<'a> {
    image_id: &'a str,
    /// Row-major `world_from_camera`; the rotation is the identity (cameras are not modelled).
    pose: [f64; 16],
    included: bool,
    visible: Vec<bool>,
    unobstructed: Vec<bool>,
    height: f64,
}

/// One path of an R2R file, in the original release's field order.
#[derive(Serialize)]
struct R2rRecord<'a> {
    distance: f64,
    scan: &'a str,
    path_id: u64,
    path: &'a [String],
    heading: f64,
    instructions: &'a [String],
}

/// The splits a world writes (`test` has no reference paths and is not generated).
pub const WRITTEN_SPLITS: [Split; 3] = [Split::Train, Split::ValSeen, Split::ValUnseen];

fn write_file(path: &Path, bytes: &[u8]) -> Result<(), SynthError> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|error| SynthError::Io { path: dir.to_path_buf(), error })?;
    }
    std::fs::write(path, bytes).map_err(|error| SynthError::Io { path: path.to_path_buf(), error })
}

fn json<T: Serialize>(path: &Path, value: &T) -> Result<Vec<u8>, SynthError> {
    let mut bytes = serde_json::to_vec(value).map_err(|error| SynthError::Json { path: path.to_path_buf(), error })?;
    bytes.push(b'\n');
    Ok(bytes)
}

fn connectivity(house: &House) -> Vec<ConnectivityRecord<'_>> {
    let g = house.graph();
    let n = g.len();
    house
        .viewpoints()
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let p = v.position_in_world;
            let pose = [1.0, 0.0, 0.0, p.x, 0.0, 1.0, 0.0, p.y, 0.0, 0.0, 1.0, p.z, 0.0, 0.0, 0.0, 1.0];
            ConnectivityRecord {
                image_id: &v.id,
                pose,
                included: true,
                visible: (0..n).map(|j| house.mutually_visible(i, j)).collect(),
                unobstructed: (0..n).map(|j| g.has_edge(i as u32, j as u32)).collect(),
                height: v.height_m,
            }
        })
        .collect()
}

impl World {
    /// Writes the world under `dir` (created if needed); returns the files written, sorted.
    pub fn write(&self, dir: &Path) -> Result<Vec<PathBuf>, SynthError> {
        let mut written = Vec::new();
        let conn_dir = dir.join("mp3d").join("connectivity");
        for house in self.houses() {
            let path = conn_dir.join(format!("{}_connectivity.json", house.scan()));
            write_file(&path, &json(&path, &connectivity(house))?)?;
            written.push(path);
            let path = dir.join("objects").join(format!("{}.json", house.scan()));
            write_file(&path, &json(&path, house.objects())?)?;
            written.push(path);
        }
        let scans: String = self.scans().map(|s| format!("{s}\n")).collect();
        let path = conn_dir.join("scans.txt");
        write_file(&path, scans.as_bytes())?;
        written.push(path);
        for split in WRITTEN_SPLITS {
            let path = dir.join("r2r").join(split.file_name());
            let records: Vec<R2rRecord<'_>> = self
                .paths(split)
                .map(|p| R2rRecord {
                    distance: p.distance_m,
                    scan: &p.scan,
                    path_id: p.path_id,
                    path: &p.path,
                    heading: p.heading_rad,
                    instructions: &p.instructions,
                })
                .collect();
            write_file(&path, &json(&path, &records)?)?;
            written.push(path);
        }
        written.sort();
        Ok(written)
    }
}
