//! The synthetic world as a source of episodes and scenes for the harness: one generated world,
//! or several replicate worlds (`dataset.world_seeds`) whose houses and episodes run together.

use vlnbound_agent::Scene;
use vlnbound_core::{Episode, Split};
use vlnbound_synth::{SynthConfig, World};

use crate::HarnessError;

/// One or more generated worlds, ready to hand out scenes. Scan ids carry their world's seed
/// (`synth-s<seed>-h<k>`), so a scan names its world without ambiguity.
pub struct SyntheticWorld {
    worlds: Vec<(u64, World)>,
    /// Whether instruction ids carry their world (`w<seed>-<id>`): replicate worlds share ids.
    prefixed: bool,
}

/// Generates the world of `seed` with `houses` houses (other settings at their defaults).
pub fn generate(seed: u64, houses: usize) -> Result<SyntheticWorld, HarnessError> {
    Ok(SyntheticWorld { worlds: vec![(seed, one_world(seed, houses)?)], prefixed: false })
}

/// Generates replicate worlds, one per seed, `houses` houses each; their instruction ids are
/// prefixed with their world (`w<seed>-`).
pub fn generate_replicates(seeds: &[u64], houses: usize) -> Result<SyntheticWorld, HarnessError> {
    let worlds = seeds.iter().map(|&s| Ok((s, one_world(s, houses)?))).collect::<Result<_, HarnessError>>()?;
    Ok(SyntheticWorld { worlds, prefixed: true })
}

fn one_world(seed: u64, houses: usize) -> Result<World, HarnessError> {
    let config = SynthConfig { seed, houses: houses as u32, ..SynthConfig::default() };
    World::generate(&config)
        .map_err(|e| HarnessError::Other(format!("synthetic world (seed {seed}, {houses} houses): {e}")))
}

/// The world seed of a synthetic scan id (`synth-s<seed>-h<k>`), `None` for other scans.
pub fn world_of_scan(scan: &str) -> Option<u64> {
    let rest = scan.strip_prefix("synth-s")?;
    let (seed, house) = rest.split_once("-h")?;
    house.parse::<u32>().ok()?;
    seed.parse().ok()
}

impl SyntheticWorld {
    /// The episodes of a split, in canonical order: world by world in seed-list order.
    pub fn episodes(&self, split: Split) -> Vec<Episode> {
        let mut out = Vec::new();
        for (seed, w) in &self.worlds {
            for mut e in w.episodes(split) {
                if self.prefixed {
                    e.instr_id = format!("w{seed}-{}", e.instr_id);
                }
                out.push(e);
            }
        }
        out
    }

    fn world_of(&self, scan: &str) -> Option<&World> {
        let seed = world_of_scan(scan)?;
        self.worlds.iter().find(|(s, _)| *s == seed).map(|(_, w)| w)
    }

    /// The house of `scan` (its geometry, for the sensor).
    pub fn house(&self, scan: &str) -> Option<&vlnbound_synth::House> {
        self.world_of(scan)?.house(scan)
    }

    /// The scene of a house. Its objects carry Matterport-style raw names.
    pub fn scene(&self, scan: &str) -> Result<Scene, HarnessError> {
        let missing = || HarnessError::Other(format!("synthetic world has no house `{scan}`"));
        let world = self.world_of(scan).ok_or_else(missing)?;
        let graph = world.graph(scan).ok_or_else(missing)?.clone();
        let objects = world.objects(scan).ok_or_else(missing)?.clone();
        Scene::new(graph, objects).map_err(|e| HarnessError::Other(format!("house `{scan}`: {e}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn world_of_scan_reads_the_seed_and_refuses_other_scans() {
        assert_eq!(world_of_scan("synth-s7-h003"), Some(7));
        assert_eq!(world_of_scan("synth-s424242-h120"), Some(424242));
        assert_eq!(world_of_scan("5q7pvUzZiYa"), None);
        assert_eq!(world_of_scan("synth-sx-h003"), None);
    }

    #[test]
    fn replicate_worlds_keep_their_houses_and_distinct_ids() {
        let w = generate_replicates(&[7, 11], 4).expect("worlds");
        let eps = w.episodes(Split::ValUnseen);
        let ids: std::collections::BTreeSet<&str> = eps.iter().map(|e| e.instr_id.as_str()).collect();
        assert_eq!(ids.len(), eps.len(), "instruction ids collide across worlds");
        assert!(
            eps.iter().any(|e| e.instr_id.starts_with("w7-")) && eps.iter().any(|e| e.instr_id.starts_with("w11-"))
        );
        for e in &eps {
            assert!(w.scene(&e.scan).is_ok(), "no scene for {}", e.scan);
            let prefix = format!("w{}-", world_of_scan(&e.scan).expect("a synthetic scan"));
            assert!(e.instr_id.starts_with(&prefix), "{} in {}", e.instr_id, e.scan);
        }
    }
}
