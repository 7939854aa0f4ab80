//! A synthetic world: houses generated from one config.

use vlnbound_core::{Episode, NavGraph, ObjectTable, Split};

use crate::house::{self, House};
use crate::paths::SynthPath;
use crate::{SynthConfig, SynthError};

/// A generated world: houses with their graphs, objects and R2R paths.
#[derive(Debug)]
pub struct World {
    config: SynthConfig,
    houses: Vec<House>,
}

impl World {
    /// Generates the world of `config`. The same config always gives the same world.
    pub fn generate(config: &SynthConfig) -> Result<World, SynthError> {
        config.validate()?;
        let houses = (0..config.houses).map(|k| house::generate(config, k)).collect::<Result<Vec<_>, _>>()?;
        Ok(World { config: config.clone(), houses })
    }

    /// Generates house `k` of the world `config` alone (the same house as in the whole world;
    /// `config.houses` need not cover `k`).
    pub fn generate_house(config: &SynthConfig, k: u32) -> Result<House, SynthError> {
        SynthConfig { houses: config.houses.max(k.saturating_add(1)), ..config.clone() }.validate()?;
        house::generate(config, k)
    }

    /// The config the world was generated from.
    pub fn config(&self) -> &SynthConfig {
        &self.config
    }

    /// All houses, by index.
    pub fn houses(&self) -> &[House] {
        &self.houses
    }

    /// The house of `scan`.
    pub fn house(&self, scan: &str) -> Option<&House> {
        self.houses.iter().find(|h| h.scan() == scan)
    }

    /// Scan ids, by house index.
    pub fn scans(&self) -> impl Iterator<Item = &str> {
        self.houses.iter().map(House::scan)
    }

    /// The navigation graph of `scan`.
    pub fn graph(&self, scan: &str) -> Option<&NavGraph> {
        self.house(scan).map(House::graph)
    }

    /// The object table of `scan`.
    pub fn objects(&self, scan: &str) -> Option<&ObjectTable> {
        self.house(scan).map(House::objects)
    }

    /// The R2R path records of `split`, in house then path order.
    pub fn paths(&self, split: Split) -> impl Iterator<Item = &SynthPath> {
        self.houses.iter().flat_map(|h| h.paths().iter()).filter(move |p| p.split == split)
    }

    /// The episodes of `split` (one per instruction), in path order.
    pub fn episodes(&self, split: Split) -> Vec<Episode> {
        self.paths(split).flat_map(SynthPath::episodes).collect()
    }

    /// The episode with instruction id `instr_id`, in any split.
    pub fn episode(&self, instr_id: &str) -> Option<Episode> {
        let (path_id, _) = instr_id.split_once('_')?;
        let path_id: u64 = path_id.parse().ok()?;
        self.houses
            .iter()
            .flat_map(|h| h.paths())
            .find(|p| p.path_id == path_id)?
            .episodes()
            .into_iter()
            .find(|e| e.instr_id == instr_id)
    }
}
