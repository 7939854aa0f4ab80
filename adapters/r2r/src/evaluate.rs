//! Scoring a submission against a split, with the semantics of the official R2R evaluation
//! (Anderson et al. 2018, Matterport3DSimulator `tasks/R2R/eval.py`):
//!
//! - the instructions scored are `<path_id>_0 .. <path_id>_2` of every path (the official
//!   evaluation generates exactly three ids per path; a path's fourth instruction, which a few
//!   train / val_seen paths have, is not scored and its entry is ignored like any unknown id);
//! - every scored instruction must have an entry, else [`R2rError::MissingInstrIds`];
//! - entries with an instr_id outside that set are ignored, and so are repeated entries after
//!   the first (both are counted and reported, never fatal);
//! - a scored trajectory must start at the episode's start and move only along graph edges
//!   between consecutive distinct viewpoints; the first bad one (in file order) fails;
//! - metrics per episode come from [`vlnbound_core::metrics::score_episode`] and the means from
//!   [`Summary`].

use std::path::Path;

use serde::Serialize;
use vlnbound_core::metrics::{EpisodeMetrics, Summary, score_episode, validate_trajectory};
use vlnbound_core::{Episode, Split};

use crate::R2rError;
use crate::dataset::Dataset;
use crate::episodes::parse_instr_id;
use crate::predictions::{Submission, SubmittedTrajectory};
use vlnbound_io::par;

/// Instructions per path that the official evaluation scores.
pub const OFFICIAL_INSTRUCTIONS_PER_PATH: usize = 3;

/// How many example ids an error or a warning lists.
const EXAMPLES: usize = 10;

/// The metrics of one scored episode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EpisodeResult {
    /// Instruction id.
    pub instr_id: String,
    /// Path id.
    pub path_id: u64,
    /// Scan id.
    pub scan: String,
    /// The trajectory's last viewpoint.
    pub final_viewpoint: String,
    /// The metrics.
    #[serde(flatten)]
    pub metrics: EpisodeMetrics,
}

/// Entries of a submission that were not scored, with a few of their ids.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Ignored {
    /// How many entries.
    pub count: usize,
    /// The first few instr_ids, in file order (`<not a string>` for a non-string id).
    pub examples: Vec<String>,
}

impl Ignored {
    fn push(&mut self, id: &str) {
        self.count += 1;
        if self.examples.len() < EXAMPLES {
            self.examples.push(id.to_string());
        }
    }
}

/// The result of scoring a submission.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// The split scored against.
    pub split: Split,
    /// Means over the scored episodes.
    pub summary: Summary,
    /// Per-episode metrics, in split order.
    pub episodes: Vec<EpisodeResult>,
    /// Entries whose instr_id is not a scored instruction of the split.
    pub ignored_unknown: Ignored,
    /// Entries repeating an instr_id already scored.
    pub ignored_duplicates: Ignored,
    /// Instructions of the split beyond the third of their path (not scored officially).
    pub unscored_instructions: usize,
}

/// Whether the official evaluation scores this episode.
pub fn is_scored(episode: &Episode) -> bool {
    parse_instr_id(&episode.instr_id).is_some_and(|(_, k)| k < OFFICIAL_INSTRUCTIONS_PER_PATH)
}

/// Scores `submission` (read from `preds_path`, which errors name) against `dataset`.
pub fn evaluate(dataset: &Dataset, preds_path: &Path, submission: &Submission) -> Result<Evaluation, R2rError> {
    let split = dataset.split();
    if split == Split::Test {
        return Err(R2rError::NoGoals { split: split.to_string() });
    }
    let episodes = dataset.episodes();
    let scored: Vec<bool> = episodes.iter().map(is_scored).collect();
    let scored_index = |id: &str| dataset.episode_index(id).filter(|&i| scored[i]);
    dataset.warm_shortest_paths((0..episodes.len()).filter(|&i| scored[i]));
    let mut ignored_unknown = Ignored::default();
    let mut ignored_duplicates = Ignored::default();
    // Which entry scores which episode is decided in file order (the first entry of an id);
    // the scoring itself runs in parallel, and the first failure in file order is reported.
    let mut taken = vec![false; episodes.len()];
    let mut chosen: Vec<(usize, &SubmittedTrajectory)> = Vec::with_capacity(episodes.len());
    for entry in &submission.entries {
        let Some(id) = entry.instr_id.as_deref() else {
            ignored_unknown.push("<not a string>");
            continue;
        };
        let Some(i) = scored_index(id) else {
            ignored_unknown.push(id);
            continue;
        };
        if std::mem::replace(&mut taken[i], true) {
            ignored_duplicates.push(id);
            continue;
        }
        chosen.push((i, &entry.trajectory));
    }
    let mut slots: Vec<Option<EpisodeResult>> = vec![None; episodes.len()];
    let scored_entries =
        par::map_chunked(&chosen, 64, |&(i, trajectory)| score_entry(dataset, preds_path, i, trajectory));
    for (&(i, _), result) in chosen.iter().zip(scored_entries) {
        slots[i] = Some(result?);
    }
    let total = scored.iter().filter(|&&s| s).count();
    let missing: Vec<&str> = (0..episodes.len())
        .filter(|&i| scored[i] && slots[i].is_none())
        .map(|i| episodes[i].instr_id.as_str())
        .collect();
    if !missing.is_empty() {
        return Err(R2rError::MissingInstrIds {
            path: preds_path.to_path_buf(),
            split: split.to_string(),
            missing: missing.len(),
            total,
            examples: missing.iter().take(EXAMPLES).map(|s| s.to_string()).collect(),
        });
    }
    let results: Vec<EpisodeResult> = slots.into_iter().flatten().collect();
    Ok(Evaluation {
        split,
        summary: Summary::of(results.iter().map(|r| &r.metrics)),
        episodes: results,
        ignored_unknown,
        ignored_duplicates,
        unscored_instructions: episodes.len() - total,
    })
}

/// Validates and scores one entry's trajectory against its episode.
fn score_entry(
    dataset: &Dataset,
    preds_path: &Path,
    index: usize,
    trajectory: &SubmittedTrajectory,
) -> Result<EpisodeResult, R2rError> {
    let episode = &dataset.episodes()[index];
    let viewpoints = match trajectory {
        SubmittedTrajectory::Points(p) => p,
        SubmittedTrajectory::Malformed(why) => {
            return Err(R2rError::invalid(preds_path, format!("instr_id {}: trajectory {why}", episode.instr_id)));
        }
        SubmittedTrajectory::Missing => {
            return Err(R2rError::invalid(
                preds_path,
                format!("instr_id {}: entry has no `trajectory`", episode.instr_id),
            ));
        }
    };
    let graph = dataset.graph_of(episode)?;
    let reference = dataset.reference(index);
    let nodes = viewpoints
        .iter()
        .map(|vp| {
            graph.index_of(vp).ok_or_else(|| R2rError::UnknownViewpoint {
                path: preds_path.to_path_buf(),
                item: format!("instr_id {}", episode.instr_id),
                scan: episode.scan.clone(),
                viewpoint: vp.clone(),
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    validate_trajectory(graph, &episode.instr_id, reference, &nodes)
        .map_err(|error| R2rError::Trajectory { path: preds_path.to_path_buf(), error })?;
    Ok(EpisodeResult {
        instr_id: episode.instr_id.clone(),
        path_id: episode.path_id,
        scan: episode.scan.clone(),
        final_viewpoint: viewpoints[viewpoints.len() - 1].clone(),
        metrics: score_episode(graph, reference, &nodes),
    })
}
