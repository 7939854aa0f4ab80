//! Per-viewpoint predictions, cached by what determines them: the model file, the parameters
//! that change predictions, the scan and viewpoint, and the frames themselves (every depth
//! value and pose, a sample of the colour), so a changed sensor setting never hits a stale
//! entry.

use std::path::PathBuf;

use sha2::{Digest, Sha256};
use vlnbound_plugin_sdk::core::SensorFrame;

use crate::instances::Instance;

/// The cache key of one viewpoint's predictions.
pub fn fingerprint(prefix: &str, scan: &str, viewpoint: &str, frames: &[SensorFrame]) -> u64 {
    let mut h = Mix::default();
    for f in frames {
        h.word(u64::from(f.width) << 32 | u64::from(f.height));
        h.word(f.vfov_rad.to_bits());
        let iso = f.world_from_camera;
        for x in iso.translation.vector.iter().chain(iso.rotation.coords.iter()) {
            h.word(x.to_bits());
        }
        for pair in f.depth_m.chunks(2) {
            let lo = u64::from(pair[0].to_bits());
            let hi = pair.get(1).map_or(0, |x| u64::from(x.to_bits()));
            h.word(lo | hi << 32);
        }
        // Colour follows from the scene and the pose the depth already pins down; every 16th
        // 8-byte word still catches a colour-only change, at a sixteenth of the cost.
        match &f.rgb {
            Some(rgb) => {
                h.word(rgb.len() as u64);
                for chunk in rgb.chunks(8).step_by(16) {
                    let mut b = [0u8; 8];
                    b[..chunk.len()].copy_from_slice(chunk);
                    h.word(u64::from_le_bytes(b));
                }
            }
            None => h.word(u64::MAX),
        }
    }
    let digest = Sha256::digest(format!("{prefix}\n{scan}\n{viewpoint}\n{:016x}", h.0).as_bytes());
    u64::from_le_bytes([digest[0], digest[1], digest[2], digest[3], digest[4], digest[5], digest[6], digest[7]])
}

/// A fast 64-bit mix over words (multiply-rotate); collisions only cost a wrong cache hit
/// when scan, viewpoint and model also agree, and the sha256 above folds it with them.
#[derive(Debug)]
struct Mix(u64);

impl Default for Mix {
    fn default() -> Self {
        Mix(0x243f_6a88_85a3_08d3)
    }
}

impl Mix {
    fn word(&mut self, w: u64) {
        self.0 = (self.0 ^ w).wrapping_mul(0x9e37_79b9_7f4a_7c15).rotate_left(29);
    }
}

/// Predictions on disk, one postcard file per viewpoint key; written atomically (a temporary
/// file renamed into place), so a killed run never leaves a torn entry.
#[derive(Debug, Clone)]
pub struct DiskCache {
    dir: PathBuf,
}

impl DiskCache {
    /// Creates the directory if needed; the error names it.
    pub fn open(dir: PathBuf) -> Result<Self, String> {
        std::fs::create_dir_all(&dir)
            .map_err(|e| format!("cannot create the cache directory {}: {e}", dir.display()))?;
        Ok(Self { dir })
    }

    fn path(&self, key: u64) -> PathBuf {
        self.dir.join(format!("{key:016x}.bin"))
    }

    /// The entry of `key`; an unreadable or undecodable entry is a miss (it is rewritten).
    pub fn get(&self, key: u64) -> Option<Vec<Instance>> {
        let bytes = std::fs::read(self.path(key)).ok()?;
        postcard::from_bytes(&bytes).ok()
    }

    /// Stores `value` under `key`.
    pub fn put(&self, key: u64, value: &[Instance]) -> Result<(), String> {
        let bytes = postcard::to_stdvec(value).map_err(|e| e.to_string())?;
        let path = self.path(key);
        let tmp = self.dir.join(format!(".{key:016x}.{}.tmp", std::process::id()));
        std::fs::write(&tmp, &bytes).map_err(|e| format!("cannot write {}: {e}", tmp.display()))?;
        std::fs::rename(&tmp, &path).map_err(|e| format!("cannot write {}: {e}", path.display()))
    }
}
