//! A split loaded with the navigation graphs of its scans, and where the data lives.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use vlnbound_core::graph::NodeIdx;
use vlnbound_core::{Episode, NavGraph, Split};

use crate::R2rError;
use crate::connectivity::{connectivity_path, load_graph};
use crate::episodes::{read_split, scans_of, split_path};
use vlnbound_io::par;

/// The environment variable naming the data directory.
pub const DATA_ENV: &str = "VLNBOUND_DATA";

/// The data directory: `cli` (`--data`) if given, else `$VLNBOUND_DATA`, else
/// [`R2rError::NoDataDir`] (whose message says how to get the data).
pub fn resolve_data_dir(cli: Option<&Path>) -> Result<PathBuf, R2rError> {
    if let Some(dir) = cli {
        return Ok(dir.to_path_buf());
    }
    match std::env::var_os(DATA_ENV) {
        Some(v) if !v.is_empty() => Ok(PathBuf::from(v)),
        _ => Err(R2rError::NoDataDir),
    }
}

/// One split with the graphs of exactly the scans it uses.
///
/// Works on the real data and on any directory in the same layout (the synthetic world):
/// `r2r/R2R_<split>.json` and `mp3d/connectivity/<scan>_connectivity.json`.
#[derive(Debug)]
pub struct Dataset {
    data_dir: PathBuf,
    split: Split,
    split_file: PathBuf,
    episodes: Vec<Episode>,
    by_instr_id: HashMap<String, usize>,
    graphs: BTreeMap<String, NavGraph>,
    references: Vec<Vec<NodeIdx>>,
}

impl Dataset {
    /// Loads `split` from `data_dir` with the graphs of its scans (only those). Every viewpoint
    /// of every reference path must be an included viewpoint of its scan; errors name the
    /// split file and the path_id.
    pub fn load(data_dir: &Path, split: Split) -> Result<Self, R2rError> {
        let split_file = split_path(data_dir, split);
        let episodes = read_split(&split_file)?;
        Self::from_episodes(data_dir, split, split_file, episodes)
    }

    /// A chosen subset of a split (`episodes`, read from `split_file` and filtered by the
    /// caller) with the graphs of exactly the scans it uses; the same checks as [`Dataset::load`].
    pub fn from_episodes(
        data_dir: &Path,
        split: Split,
        split_file: PathBuf,
        episodes: Vec<Episode>,
    ) -> Result<Self, R2rError> {
        let scans: Vec<String> = scans_of(&episodes).into_iter().collect();
        for scan in &scans {
            let connectivity = connectivity_path(data_dir, scan);
            if !connectivity.is_file() {
                let first = episodes.iter().find(|e| &e.scan == scan).map(|e| e.path_id).unwrap_or_default();
                return Err(R2rError::UnknownScan {
                    path: split_file,
                    scan: scan.clone(),
                    item: format!("path_id {first}"),
                    connectivity,
                });
            }
        }
        // Scans load in parallel; the first error in scan order is reported.
        let loaded = par::map(&scans, |scan| load_graph(data_dir, scan));
        let mut graphs = BTreeMap::new();
        for (scan, graph) in scans.into_iter().zip(loaded) {
            graphs.insert(scan, graph?);
        }
        let by_instr_id = episodes.iter().enumerate().map(|(i, e)| (e.instr_id.clone(), i)).collect();
        let mut dataset = Self {
            data_dir: data_dir.to_path_buf(),
            split,
            split_file,
            episodes,
            by_instr_id,
            graphs,
            references: Vec::new(),
        };
        dataset.references = dataset.episodes.iter().map(|e| dataset.resolve_path(e)).collect::<Result<_, _>>()?;
        Ok(dataset)
    }

    /// The data directory it was loaded from.
    pub fn data_dir(&self) -> &Path {
        &self.data_dir
    }

    /// The split.
    pub fn split(&self) -> Split {
        self.split
    }

    /// The split file.
    pub fn split_file(&self) -> &Path {
        &self.split_file
    }

    /// All episodes, in file order.
    pub fn episodes(&self) -> &[Episode] {
        &self.episodes
    }

    /// The episode with this instr_id.
    pub fn episode(&self, instr_id: &str) -> Option<&Episode> {
        self.episode_index(instr_id).map(|i| &self.episodes[i])
    }

    /// The position of the episode with this instr_id in [`Dataset::episodes`].
    pub fn episode_index(&self, instr_id: &str) -> Option<usize> {
        self.by_instr_id.get(instr_id).copied()
    }

    /// The reference path of episode `i` (an index into [`Dataset::episodes`]) as node indices
    /// of its scan's graph.
    pub fn reference(&self, i: usize) -> &[NodeIdx] {
        &self.references[i]
    }

    /// The graphs of the split's scans, by scan id, taken out of the dataset.
    pub fn into_graphs(self) -> BTreeMap<String, NavGraph> {
        self.graphs
    }

    /// The graphs of the split's scans, by scan id.
    pub fn graphs(&self) -> &BTreeMap<String, NavGraph> {
        &self.graphs
    }

    /// The graph of `scan`, if the split uses it.
    pub fn graph(&self, scan: &str) -> Option<&NavGraph> {
        self.graphs.get(scan)
    }

    /// The graph of an episode's scan.
    pub fn graph_of(&self, episode: &Episode) -> Result<&NavGraph, R2rError> {
        self.graphs.get(&episode.scan).ok_or_else(|| R2rError::UnknownScan {
            path: self.split_file.clone(),
            scan: episode.scan.clone(),
            item: format!("instr_id {}", episode.instr_id),
            connectivity: connectivity_path(&self.data_dir, &episode.scan),
        })
    }

    /// Computes (and caches in the graphs) the shortest paths from every viewpoint of the
    /// reference paths of `episodes` (indices into [`Dataset::episodes`]), scans in parallel:
    /// these are all the sources that scoring those episodes needs.
    pub fn warm_shortest_paths(&self, episodes: impl IntoIterator<Item = usize>) {
        let mut sources: BTreeMap<&str, Vec<NodeIdx>> = BTreeMap::new();
        for i in episodes {
            sources.entry(self.episodes[i].scan.as_str()).or_default().extend_from_slice(&self.references[i]);
        }
        // Chunks of a few sources balance the threads across scans of very different sizes.
        let mut work: Vec<(&NavGraph, Vec<NodeIdx>)> = Vec::new();
        for (scan, mut nodes) in sources {
            nodes.sort_unstable();
            nodes.dedup();
            if let Some(graph) = self.graphs.get(scan) {
                work.extend(nodes.chunks(32).map(|c| (graph, c.to_vec())));
            }
        }
        par::map(&work, |(graph, nodes)| {
            for &n in nodes {
                graph.shortest_paths(n);
            }
        });
    }

    /// Maps an episode's reference path to node indices of its scan's graph.
    fn resolve_path(&self, episode: &Episode) -> Result<Vec<NodeIdx>, R2rError> {
        let graph = self.graph_of(episode)?;
        episode
            .path
            .iter()
            .map(|vp| {
                graph.index_of(vp).ok_or_else(|| R2rError::UnknownViewpoint {
                    path: self.split_file.clone(),
                    item: format!("path_id {}", episode.path_id),
                    scan: episode.scan.clone(),
                    viewpoint: vp.clone(),
                })
            })
            .collect()
    }
}
