//! The synthetic world as a source of episodes and scenes for the harness.

use vlnbound_agent::Scene;
use vlnbound_core::{Episode, Split};
use vlnbound_synth::{SynthConfig, World};

use crate::HarnessError;

/// A generated world, ready to hand out scenes.
pub struct SyntheticWorld {
    world: World,
}

/// Generates the world of `seed` with `houses` houses (other settings at their defaults).
pub fn generate(seed: u64, houses: usize) -> Result<SyntheticWorld, HarnessError> {
    let config = SynthConfig { seed, houses: houses as u32, ..SynthConfig::default() };
    let world = World::generate(&config)
        .map_err(|e| HarnessError::Other(format!("synthetic world (seed {seed}, {houses} houses): {e}")))?;
    Ok(SyntheticWorld { world })
}

impl SyntheticWorld {
    /// The episodes of a split, in canonical order.
    pub fn episodes(&self, split: Split) -> Vec<Episode> {
        self.world.episodes(split)
    }

    /// The house of `scan` (its geometry, for the sensor).
    pub fn house(&self, scan: &str) -> Option<&vlnbound_synth::House> {
        self.world.house(scan)
    }

    /// The scene of a house. Its objects carry Matterport-style raw names.
    pub fn scene(&self, scan: &str) -> Result<Scene, HarnessError> {
        let missing = || HarnessError::Other(format!("synthetic world has no house `{scan}`"));
        let graph = self.world.graph(scan).ok_or_else(missing)?.clone();
        let objects = self.world.objects(scan).ok_or_else(missing)?.clone();
        Scene::new(graph, objects).map_err(|e| HarnessError::Other(format!("house `{scan}`: {e}")))
    }
}
