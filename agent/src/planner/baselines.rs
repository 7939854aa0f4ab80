//! Baseline planners: a seeded random walk and the reference-path oracle.

use std::collections::HashMap;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use vlnbound_core::modules::{PlanOutput, PlanUsage};
use vlnbound_core::{Decision, EpisodeContext, ModuleError, Planner, PlannerInput, Skill, Subgoal};

use crate::AgentError;
use vlnbound_core::hash::fnv1a;

/// A MoveTo subgoal.
pub(crate) fn move_to(viewpoint: &str, stop_after: bool) -> Decision {
    Decision::Go(Subgoal {
        skill: Skill::MoveTo,
        target_label: None,
        target_viewpoint: Some(viewpoint.to_string()),
        stop_after,
    })
}

pub(crate) fn offline(decision: Decision) -> PlanOutput {
    PlanOutput { decision, usage: PlanUsage::default() }
}

/// Parameters of the [`RandomWalkPlanner`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RandomWalkConfig {
    /// Moves before stopping (R2R paths have 4 to 6 edges; the R2R paper's random agent makes 5).
    pub moves: u32,
    /// Prefer neighbours not visited yet (a walk without immediate backtracking).
    pub prefer_unvisited: bool,
}

impl Default for RandomWalkConfig {
    fn default() -> Self {
        Self { moves: 5, prefer_unvisited: true }
    }
}

/// Walks to uniformly random neighbours and stops after `moves` moves. The random stream of an
/// episode is seeded from the episode's seed and its `instr_id`, so it does not depend on
/// which other episodes the same instance ran before.
#[derive(Debug, Clone)]
pub struct RandomWalkPlanner {
    config: RandomWalkConfig,
    rng: ChaCha8Rng,
}

impl RandomWalkPlanner {
    /// A random-walk planner.
    pub fn new(config: RandomWalkConfig) -> Self {
        Self { config, rng: ChaCha8Rng::seed_from_u64(0) }
    }
}

impl Default for RandomWalkPlanner {
    fn default() -> Self {
        Self::new(RandomWalkConfig::default())
    }
}

impl Planner for RandomWalkPlanner {
    fn reset(&mut self, ctx: &EpisodeContext) -> Result<(), ModuleError> {
        self.rng = ChaCha8Rng::seed_from_u64(ctx.seed ^ fnv1a(ctx.instr_id.as_bytes()));
        Ok(())
    }

    fn plan(&mut self, input: &PlannerInput) -> Result<PlanOutput, ModuleError> {
        let moves = input.visited.len().saturating_sub(1) as u32;
        if moves >= self.config.moves || input.candidates.is_empty() {
            return Ok(offline(Decision::Stop));
        }
        let unvisited: Vec<usize> = (0..input.candidates.len())
            .filter(|&k| !input.visited.iter().any(|v| *v == input.candidates[k].viewpoint))
            .collect();
        let pool: Vec<usize> = if self.config.prefer_unvisited && !unvisited.is_empty() {
            unvisited
        } else {
            (0..input.candidates.len()).collect()
        };
        let k = pool[self.rng.random_range(0..pool.len())];
        Ok(offline(move_to(&input.candidates[k].viewpoint, moves + 1 >= self.config.moves)))
    }
}

/// Follows the episode's reference path: always MoveTo the path viewpoint after the current one,
/// stopping at the goal. An upper reference for the loop and the navigator, not an agent.
#[derive(Debug, Clone, Default)]
pub struct OraclePlanner {
    paths: HashMap<String, Vec<String>>,
    current: Vec<String>,
    progress: usize,
    instr_id: String,
}

impl OraclePlanner {
    /// An oracle for one episode with reference path `path` (viewpoint ids, start first).
    pub fn new(path: Vec<String>) -> Self {
        Self { paths: HashMap::new(), current: path, progress: 0, instr_id: String::new() }
    }

    /// An oracle for many episodes: reference paths by `instr_id`.
    pub fn with_paths(paths: HashMap<String, Vec<String>>) -> Self {
        Self { paths, current: Vec::new(), progress: 0, instr_id: String::new() }
    }

    /// Checks that every path is non-empty.
    pub fn validate(&self) -> Result<(), AgentError> {
        match self.paths.iter().find(|(_, p)| p.is_empty()) {
            Some((id, _)) => {
                Err(AgentError::bad("oracle planner", "paths", format!("reference path of `{id}` is empty")))
            }
            None => Ok(()),
        }
    }
}

impl Planner for OraclePlanner {
    fn reset(&mut self, ctx: &EpisodeContext) -> Result<(), ModuleError> {
        if !self.paths.is_empty() {
            match self.paths.get(&ctx.instr_id) {
                Some(p) => self.current.clone_from(p),
                None => {
                    return Err(ModuleError::bad_parameters(format!(
                        "oracle planner: no reference path for `{}`",
                        ctx.instr_id
                    )));
                }
            }
        }
        if self.current.first() != Some(&ctx.start_viewpoint) {
            return Err(ModuleError::incompatible(format!(
                "oracle planner: the reference path of `{}` does not start at `{}`",
                ctx.instr_id, ctx.start_viewpoint
            )));
        }
        self.instr_id.clone_from(&ctx.instr_id);
        self.progress = 0;
        Ok(())
    }

    fn plan(&mut self, input: &PlannerInput) -> Result<PlanOutput, ModuleError> {
        // Search from the progress made so far: a path may pass a viewpoint twice.
        let Some(k) =
            self.current.iter().skip(self.progress).position(|v| *v == input.viewpoint).map(|k| k + self.progress)
        else {
            return Err(ModuleError::failed(format!(
                "oracle planner: `{}` left its reference path at `{}`",
                self.instr_id, input.viewpoint
            )));
        };
        self.progress = k;
        match self.current.get(k + 1) {
            None => Ok(offline(Decision::Stop)),
            Some(next) => Ok(offline(move_to(next, k + 2 == self.current.len()))),
        }
    }
}

#[cfg(test)]
mod tests {
    use vlnbound_core::modules::PlanReason;
    use vlnbound_core::{Candidate, TemporalObjectGraph};

    use super::*;

    fn ctx(instr_id: &str, seed: u64, start: &str) -> EpisodeContext {
        EpisodeContext {
            instr_id: instr_id.into(),
            scan: "s".into(),
            instruction: String::new(),
            start_viewpoint: start.into(),
            heading_rad: 0.0,
            seed,
        }
    }

    fn input(at: &str, visited: &[&str], candidates: &[&str]) -> PlannerInput {
        PlannerInput {
            t: 0,
            viewpoint: at.into(),
            heading_rad: 0.0,
            graph: TemporalObjectGraph::new(),
            detections: vec![],
            candidates: candidates
                .iter()
                .map(|c| Candidate {
                    viewpoint: c.to_string(),
                    heading_rad: 0.0,
                    distance_m: 1.0,
                    rise_m: 0.0,
                    objects: vec![],
                    further: vec![],
                })
                .collect(),
            visited: visited.iter().map(|s| s.to_string()).collect(),
            reason: PlanReason::Start,
        }
    }

    fn target(d: &Decision) -> Option<String> {
        match d {
            Decision::Go(Subgoal { target_viewpoint, .. }) => target_viewpoint.clone(),
            Decision::Stop => None,
        }
    }

    #[test]
    fn random_walk_is_seeded_by_seed_and_instr_id() {
        let cands = ["a", "b", "c", "d", "e", "f", "g", "h"];
        let walk = |instr: &str, seed: u64| {
            let mut p = RandomWalkPlanner::default();
            p.reset(&ctx(instr, seed, "s")).unwrap();
            (0..6).map(|_| target(&p.plan(&input("s", &["s"], &cands)).unwrap().decision)).collect::<Vec<_>>()
        };
        assert_eq!(walk("1_0", 7), walk("1_0", 7));
        assert_ne!(walk("1_0", 7), walk("1_1", 7));
        assert_ne!(walk("1_0", 7), walk("1_0", 8));
    }

    #[test]
    fn random_walk_prefers_unvisited_and_stops_after_its_moves() {
        let mut p = RandomWalkPlanner::new(RandomWalkConfig { moves: 3, prefer_unvisited: true });
        p.reset(&ctx("1_0", 0, "s")).unwrap();
        for _ in 0..20 {
            let d = p.plan(&input("b", &["s", "a", "b"], &["a", "s", "c"])).unwrap().decision;
            assert_eq!(target(&d).as_deref(), Some("c"));
            // Move 3 of 3 stops on arrival.
            assert!(matches!(d, Decision::Go(Subgoal { stop_after: true, .. })));
        }
        let d = p.plan(&input("c", &["s", "a", "b", "c"], &["b"])).unwrap().decision;
        assert_eq!(d, Decision::Stop);
        let d = p.plan(&input("s", &["s"], &[])).unwrap().decision;
        assert_eq!(d, Decision::Stop);
    }

    #[test]
    fn oracle_walks_the_reference_and_checks_it() {
        let path: Vec<String> = ["s", "a", "b"].iter().map(|s| s.to_string()).collect();
        let mut p = OraclePlanner::new(path.clone());
        p.reset(&ctx("1_0", 0, "s")).unwrap();
        let d = p.plan(&input("s", &["s"], &["a"])).unwrap().decision;
        assert_eq!(d, move_to("a", false));
        let d = p.plan(&input("a", &["s", "a"], &["s", "b"])).unwrap().decision;
        assert_eq!(d, move_to("b", true));
        assert_eq!(p.plan(&input("b", &["s", "a", "b"], &["a"])).unwrap().decision, Decision::Stop);
        assert!(p.plan(&input("zz", &["s", "zz"], &[])).unwrap_err().message.contains("left its reference path"));
        // Wrong start, unknown instr_id, empty path: errors naming the episode.
        assert!(p.reset(&ctx("1_0", 0, "a")).unwrap_err().message.contains("does not start at `a`"));
        let mut many = OraclePlanner::with_paths([("1_0".to_string(), path)].into_iter().collect());
        assert!(many.validate().is_ok());
        assert!(many.reset(&ctx("2_0", 0, "s")).unwrap_err().message.contains("`2_0`"));
        let empty = OraclePlanner::with_paths([("3_0".to_string(), vec![])].into_iter().collect());
        assert!(empty.validate().unwrap_err().to_string().contains("`3_0`"));
    }
}
