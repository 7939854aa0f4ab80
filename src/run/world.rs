//! The episodes of an experiment and the scenes they run in, from the real data or from the
//! synthetic world, through the same types.
//!
//! Architecture Invariant: every arm runs on the identical, canonically ordered episode list;
//! its hash is written with the results.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use rand::SeedableRng;
use rand::seq::index::sample;
use rand_chacha::ChaCha8Rng;
use sha2::{Digest, Sha256};
use vlnbound_agent::Scene;
use vlnbound_core::graph::NodeIdx;
use vlnbound_core::{Episode, Split};
use vlnbound_r2r::R2rError;
use vlnbound_r2r::objects::{ObjectSources, TableOptions, read_table_file};

use crate::HarnessError;
use crate::config::DatasetSpec;

/// The episodes of a run and their scenes.
pub struct ExperimentEpisodes {
    /// Where the episodes come from, for reports (`r2r val_unseen`, `synthetic seed 7 x 12`).
    pub source: String,
    /// The split.
    pub split: Split,
    /// Scenes by scan id.
    pub scenes: BTreeMap<String, Arc<Scene>>,
    /// Episodes in canonical order.
    pub episodes: Vec<Episode>,
    /// Reference paths as viewpoint indices of their scene's graph, aligned with `episodes`.
    pub references: Vec<Vec<NodeIdx>>,
    /// Where the scenes' solid geometry comes from, for the sensor.
    pub geometry: Geometry,
}

/// The source of the scenes' solid geometry (what the ray-cast sensor renders).
pub enum Geometry {
    /// The generated houses.
    Synthetic(Arc<crate::run::synthetic::SyntheticWorld>),
    /// A data directory: only scans with annotated boxes (VLA-3D) have geometry.
    Data(PathBuf),
}

impl ExperimentEpisodes {
    /// Loads the world a dataset spec names; `data_dir` overrides the spec's directory.
    pub fn load(spec: &DatasetSpec, data_dir: Option<&Path>) -> Result<Self, HarnessError> {
        match spec {
            DatasetSpec::R2r { split, data, scans, episodes, sample: n, sample_seed } => {
                let dir = vlnbound_r2r::resolve_data_dir(data_dir.or(data.as_deref()))?;
                let split_file = vlnbound_r2r::episodes::split_path(&dir, *split);
                let all = vlnbound_r2r::episodes::read_split(&split_file)?;
                let chosen = select(&split_file, all, scans, episodes, *n, *sample_seed)?;
                let source = format!("r2r {split} ({})", dir.display());
                let mut built = Self::from_dir(source, *split, &dir, &split_file, chosen)?;
                built.geometry = Geometry::Data(dir);
                Ok(built)
            }
            DatasetSpec::Synthetic { seed, world_seeds, houses, split, episodes, sample: n, sample_seed } => {
                let (world, label, source) = if world_seeds.is_empty() {
                    (
                        crate::run::synthetic::generate(*seed, *houses)?,
                        format!("<synthetic seed {seed}, {houses} houses>"),
                        format!("synthetic seed {seed} x {houses} houses, {split}"),
                    )
                } else {
                    let seeds: Vec<String> = world_seeds.iter().map(u64::to_string).collect();
                    (
                        crate::run::synthetic::generate_replicates(world_seeds, *houses)?,
                        format!("<synthetic worlds {}, {houses} houses each>", seeds.join(", ")),
                        format!("synthetic worlds {} x {houses} houses, {split}", seeds.join(", ")),
                    )
                };
                let world = Arc::new(world);
                let label = PathBuf::from(label);
                let all = world.episodes(*split);
                let chosen = select(&label, all, &[], episodes, *n, *sample_seed)?;
                let mut built = Self::from_parts(source, *split, &label, chosen, |scan| world.scene(scan))?;
                built.geometry = Geometry::Synthetic(world);
                Ok(built)
            }
        }
    }

    /// The R2R path: the split's loader (`vlnbound_r2r::Dataset`) checks the chosen episodes and
    /// loads their scans' graphs; the object tables come from the data directory.
    fn from_dir(
        source: String,
        split: Split,
        dir: &Path,
        split_file: &Path,
        episodes: Vec<Episode>,
    ) -> Result<Self, HarnessError> {
        let mut graphs =
            vlnbound_r2r::Dataset::from_episodes(dir, split, split_file.to_path_buf(), episodes.clone())?.into_graphs();
        let mut sources: Option<ObjectSources> = None;
        Self::from_parts(source, split, split_file, episodes, |scan| {
            let graph = graphs
                .remove(scan)
                .ok_or_else(|| HarnessError::Other(format!("scan `{scan}`: no graph was loaded for it")))?;
            let table = match read_table_file(dir, scan)? {
                Some(t) => t,
                None => {
                    let s = match &sources {
                        Some(s) => s,
                        None => sources.insert(ObjectSources::load(dir)?),
                    };
                    s.build(dir, scan, &TableOptions::default())?.0
                }
            };
            Scene::new(graph, table).map_err(|e| HarnessError::Other(format!("scan `{scan}`: {e}")))
        })
    }

    fn from_parts(
        source: String,
        split: Split,
        origin: &Path,
        episodes: Vec<Episode>,
        mut scene_of: impl FnMut(&str) -> Result<Scene, HarnessError>,
    ) -> Result<Self, HarnessError> {
        let scans: BTreeSet<&str> = episodes.iter().map(|e| e.scan.as_str()).collect();
        let mut scenes = BTreeMap::new();
        for scan in scans {
            scenes.insert(scan.to_string(), Arc::new(scene_of(scan)?));
        }
        let mut references = Vec::with_capacity(episodes.len());
        for e in &episodes {
            let g = scenes[e.scan.as_str()].graph();
            let path: Result<Vec<NodeIdx>, _> = e.path.iter().map(|v| g.require(v)).collect();
            let path =
                path.map_err(|err| HarnessError::Data(R2rError::invalid(origin, format!("{}: {err}", e.instr_id))))?;
            // A path with a missing edge has an unreachable goal, so its metrics would be NaN
            // (CLS, nDTW): refused here, before anything runs, as `data check` refuses it.
            vlnbound_r2r::check::check_reference_path(g, &e.path, split != Split::Test).map_err(|why| {
                HarnessError::Data(R2rError::invalid(
                    origin,
                    format!("instr_id {} (scan `{}`): {why}", e.instr_id, e.scan),
                ))
            })?;
            references.push(path);
        }
        Ok(Self { source, split, scenes, episodes, references, geometry: Geometry::Data(PathBuf::new()) })
    }

    /// SHA-256 of the split and the ordered instruction ids.
    pub fn episode_hash(&self) -> String {
        episode_hash(self.split, &self.episodes)
    }

    /// The scene of an episode.
    pub fn scene_of(&self, e: &Episode) -> &Arc<Scene> {
        &self.scenes[e.scan.as_str()]
    }
}

/// SHA-256 (hex) of the split name and the ordered instruction ids, one per line.
pub fn episode_hash(split: Split, episodes: &[Episode]) -> String {
    let mut h = Sha256::new();
    h.update(split.as_str().as_bytes());
    h.update(b"\n");
    for e in episodes {
        h.update(e.instr_id.as_bytes());
        h.update(b"\n");
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// Applies the scan and episode filters, then the seeded sample; keeps the file order.
fn select(
    origin: &Path,
    all: Vec<Episode>,
    scans: &[String],
    ids: &[String],
    n: Option<usize>,
    seed: u64,
) -> Result<Vec<Episode>, HarnessError> {
    let bad = |m: String| HarnessError::Data(R2rError::invalid(origin, m));
    if !scans.is_empty() {
        let present: BTreeSet<&str> = all.iter().map(|e| e.scan.as_str()).collect();
        if let Some(missing) = scans.iter().find(|s| !present.contains(s.as_str())) {
            return Err(bad(format!("dataset.scans: scan `{missing}` has no episode in this split")));
        }
    }
    let mut chosen: Vec<Episode> = all.into_iter().filter(|e| scans.is_empty() || scans.contains(&e.scan)).collect();
    if !ids.is_empty() {
        let wanted: BTreeSet<&str> = ids.iter().map(String::as_str).collect();
        let present: BTreeSet<&str> = chosen.iter().map(|e| e.instr_id.as_str()).collect();
        let missing: Vec<&&str> = wanted.iter().filter(|w| !present.contains(**w)).collect();
        if !missing.is_empty() {
            return Err(bad(format!(
                "dataset.episodes: {} instruction id(s) not in the split (after the scan filter), e.g. `{}`",
                missing.len(),
                missing[0]
            )));
        }
        chosen.retain(|e| wanted.contains(e.instr_id.as_str()));
    }
    if let Some(n) = n {
        if n > chosen.len() {
            return Err(bad(format!("dataset.sample = {n}, but only {} episodes match the filters", chosen.len())));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut keep: Vec<usize> = sample(&mut rng, chosen.len(), n).into_vec();
        keep.sort_unstable();
        let mut it = keep.into_iter().peekable();
        chosen = chosen.into_iter().enumerate().filter(|(i, _)| it.next_if_eq(i).is_some()).map(|(_, e)| e).collect();
    }
    if chosen.is_empty() {
        return Err(bad("no episode matches the dataset filters".into()));
    }
    Ok(chosen)
}
