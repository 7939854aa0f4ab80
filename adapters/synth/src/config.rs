//! The settings of a synthetic world.

use serde::{Deserialize, Serialize};

use crate::SynthError;

/// How a synthetic world is generated. One config always gives the same world, byte for byte.
///
/// House `k` depends only on `seed` and `k`, so a world of 5 houses is a prefix of the world of
/// 50 houses with the same seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SynthConfig {
    /// The world's seed.
    pub seed: u64,
    /// Number of houses (scans).
    pub houses: u32,
    /// R2R-style paths sampled per house (each has three instructions, so three episodes).
    pub paths_per_house: u32,
    /// Every `unseen_every`-th house (house 0, `unseen_every`, ...) belongs to `val_unseen`; the
    /// paths of the other houses go to `train` and, one in five, to `val_seen`.
    pub unseen_every: u32,
}

impl Default for SynthConfig {
    fn default() -> Self {
        Self { seed: 0, houses: 10, paths_per_house: 12, unseen_every: 5 }
    }
}

/// Most houses one world may have (keeps the three-digit house suffix of scan ids).
pub const MAX_HOUSES: u32 = 1000;
/// Most paths one house may have (path ids are `house * 1000 + j + 1`).
pub const MAX_PATHS_PER_HOUSE: u32 = 999;

impl SynthConfig {
    /// Checks the settings' ranges.
    pub fn validate(&self) -> Result<(), SynthError> {
        if self.houses == 0 || self.houses > MAX_HOUSES {
            return Err(SynthError::Config {
                field: "houses",
                detail: format!("is {}, must be 1..={MAX_HOUSES}", self.houses),
            });
        }
        if self.paths_per_house > MAX_PATHS_PER_HOUSE {
            return Err(SynthError::Config {
                field: "paths_per_house",
                detail: format!("is {}, must be 0..={MAX_PATHS_PER_HOUSE}", self.paths_per_house),
            });
        }
        if self.unseen_every == 0 {
            return Err(SynthError::Config { field: "unseen_every", detail: "is 0, must be at least 1".into() });
        }
        Ok(())
    }

    /// The scan id of house `k`: `synth-s<seed>-h<kkk>`.
    pub fn scan_id(&self, k: u32) -> String {
        format!("synth-s{}-h{k:03}", self.seed)
    }

    /// Whether house `k` is a `val_unseen` house.
    #[allow(clippy::manual_is_multiple_of)] // `is_multiple_of` needs Rust 1.87; the MSRV is 1.85
    pub fn is_unseen(&self, k: u32) -> bool {
        k % self.unseen_every == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_out_of_range_settings_by_name() {
        let bad = SynthConfig { houses: 0, ..SynthConfig::default() };
        assert!(bad.validate().unwrap_err().to_string().contains("`houses`"));
        let bad = SynthConfig { unseen_every: 0, ..SynthConfig::default() };
        assert!(bad.validate().unwrap_err().to_string().contains("`unseen_every`"));
        let bad = SynthConfig { paths_per_house: 1000, ..SynthConfig::default() };
        assert!(bad.validate().unwrap_err().to_string().contains("`paths_per_house`"));
        assert!(SynthConfig::default().validate().is_ok());
    }

    #[test]
    fn unknown_keys_are_rejected() {
        let err = serde_json::from_str::<SynthConfig>(r#"{"seed": 1, "hoses": 3}"#).unwrap_err();
        assert!(err.to_string().contains("hoses"));
        let ok: SynthConfig = serde_json::from_str(r#"{"seed": 7}"#).unwrap();
        assert_eq!(ok.seed, 7);
        assert_eq!(ok.houses, SynthConfig::default().houses);
    }
}
