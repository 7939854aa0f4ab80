//! The offline `landmark` planner: follows the instruction's clause chain, matching landmarks to
//! observed labels, and falls back on direction words and exploration.
//!
//! Each call works on the current clause:
//! 1. **Progress.** A clause is done when its box subgoal completes (the navigator reports
//!    `SubgoalDone`), or when it has used its share of moves: `expected_moves` (an R2R path has
//!    4 to 6 edges) spread over the clauses that move, at least one each. A stop clause is never
//!    done by moves. When a distinctive landmark of one of the next `lookahead` clauses is
//!    observed, the planner skips ahead to that clause.
//! 2. **Goal.** After `goal_min_moves` moves, an observed distinctive landmark of the goal
//!    clause (the last stop clause that names one) makes that clause current.
//! 3. **Stop.** After `max_moves` moves, when the chain is exhausted, or at a stop clause whose
//!    landmark is not seen (or that has none) once it has searched `stop_search_moves` moves.
//! 4. **Box skills.** A stop clause whose landmark is observed: Approach it (Through for a door)
//!    with `stop_after`. A Through clause with an observed door: Through. An Approach clause
//!    with its landmark observed: Approach.
//! 5. **Otherwise MoveTo** the best neighbour ([`score::best_candidate`]); in the paper's
//!    `grounded` mode, Approach an object observed in the direction of the best neighbour that
//!    shows one (and when that Approach ends where it started, MoveTo that neighbour, naming the
//!    object), or stop when no direction shows one: every move is grounded in an observed object.
//!
//! **Order.** Decisions do not depend on the order of the detections or of a candidate's
//! objects: where several labels qualify, the least (by string order) is taken, which is the
//! first in the order the episode loop hands them on ([`crate::order`]).
//!
//! Landmark phrases are mapped through the vocabulary mapper (vocabulary `"instruction"`);
//! a label matches a clause when it equals a mapped phrase or shares its canonical head word
//! ([`super::lexicon::canonical_head`]); room words also match the objects that signal the room.
//! The parse is cached per `instr_id`.

pub mod plan;
pub mod score;

use std::sync::Arc;

use serde::{Deserialize, Serialize};
use vlnbound_core::modules::{PlanOutput, PlanReason};
use vlnbound_core::{Decision, EpisodeContext, ModuleError, Planner, PlannerInput, Skill, Subgoal, VocabularyMapper};

use super::baselines::{move_to, offline};
use super::instruction::Action;
use crate::AgentError;
pub use plan::{INSTRUCTION_VOCABULARY, InstructionPlan, PlanClause, TermSet, Vocabulary};
use score::{Position, best_candidate, best_candidate_where};
use vlnbound_core::hash::FnvMap;

/// Parameters of the [`LandmarkPlanner`].
///
/// The defaults were chosen on R2R train (14,039 episodes, ideal perception; never on
/// val_unseen): skipping ahead on observed later landmarks (`lookahead`) shortened the walks and
/// lowered SR, so it is off; stairs (`vertical_weight`) mattered most.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LandmarkConfig {
    /// Moves an episode is expected to take (R2R paths have 4 to 6 edges, 5 on average).
    pub expected_moves: u32,
    /// Hard limit on moves.
    pub max_moves: u32,
    /// Moves a stop clause may search for its landmark before stopping.
    pub stop_search_moves: u32,
    /// How many clauses ahead an observed distinctive landmark may move the planner (0: never).
    pub lookahead: u32,
    /// Moves before an observed goal landmark may end the episode.
    pub goal_min_moves: u32,
    /// Through only a door listed in the direction of the best-scoring neighbour.
    pub through_ahead_only: bool,
    /// Weight of heading agreement (cosine of the heading error).
    pub direction_weight: f64,
    /// Bonus for a candidate whose direction shows a landmark of the current clause.
    pub landmark_weight: f64,
    /// Bonus for a landmark of the next clause (half of it for the clause after).
    pub next_landmark_weight: f64,
    /// Bonus for a landmark of the goal clause.
    pub goal_weight: f64,
    /// Penalty for a candidate towards what the clause leaves ("exit the bedroom": a bed).
    pub away_weight: f64,
    /// Weight of the up/down agreement.
    pub vertical_weight: f64,
    /// Penalty for changing floors when no clause mentions stairs.
    pub floor_change_penalty: f64,
    /// Penalty for a visited candidate.
    pub visited_penalty: f64,
    /// The paper's mode: every move is grounded in an observed object. Where the default mode
    /// walks to the best-scoring neighbour (`MoveTo`, on direction words alone), this mode
    /// Approaches an object observed in that neighbour's direction, and stops when nothing is
    /// observed: without perception it cannot move (the paper's SR is 0 at rho = 0).
    pub grounded: bool,
}

impl Default for LandmarkConfig {
    fn default() -> Self {
        Self {
            expected_moves: 5,
            max_moves: 7,
            stop_search_moves: 1,
            lookahead: 0,
            goal_min_moves: 4,
            through_ahead_only: true,
            direction_weight: 1.0,
            landmark_weight: 0.6,
            next_landmark_weight: 0.3,
            goal_weight: 0.3,
            away_weight: 0.6,
            vertical_weight: 3.0,
            floor_change_penalty: 0.8,
            visited_penalty: 1.5,
            grounded: false,
        }
    }
}

impl LandmarkConfig {
    /// Checks the values.
    pub fn validate(&self) -> Result<(), AgentError> {
        if self.max_moves == 0 {
            return Err(AgentError::bad("landmark planner", "max_moves", "must be at least 1"));
        }
        for (key, v) in [
            ("direction_weight", self.direction_weight),
            ("landmark_weight", self.landmark_weight),
            ("next_landmark_weight", self.next_landmark_weight),
            ("goal_weight", self.goal_weight),
            ("away_weight", self.away_weight),
            ("vertical_weight", self.vertical_weight),
            ("floor_change_penalty", self.floor_change_penalty),
            ("visited_penalty", self.visited_penalty),
        ] {
            if !v.is_finite() {
                return Err(AgentError::bad("landmark planner", key, format!("{v} is not finite")));
            }
        }
        Ok(())
    }
}

#[derive(Debug, Clone)]
struct Progress {
    plan: Arc<InstructionPlan>,
    clause: usize,
    clause_start: u32,
    box_clause: Option<usize>,
    /// The current clause's box subgoal failed (target lost, infeasible) or is done: walk on.
    box_failed: bool,
    /// Grounded mode: the move count and the labels approached at it, the last one with the
    /// neighbour it lies towards.
    tried: (u32, Vec<String>),
    /// Grounded mode: the last Approach (move count, label, neighbour towards it).
    approached: Option<(u32, String, String)>,
}

impl Progress {
    fn enter(&mut self, clause: usize, moves: u32) {
        self.clause = clause;
        self.clause_start = moves;
        self.box_failed = false;
        self.box_clause = None;
    }
}

/// The offline landmark planner (see the module docs).
pub struct LandmarkPlanner {
    config: LandmarkConfig,
    vocabulary: Vocabulary,
    /// The plan of the last episode, bound to this planner's ids (seeds of one episode run
    /// back to back reuse it).
    last: Option<(String, Arc<InstructionPlan>)>,
    shared: PlanCache,
    detection_ids: Vec<u32>,
    progress: Option<Progress>,
}

/// Instruction plans by `instr_id`, shared between planners and threads.
#[derive(Clone, Default)]
pub struct PlanCache(Arc<std::sync::Mutex<FnvMap<String, Arc<InstructionPlan>>>>);

impl PlanCache {
    fn get(&self, instr_id: &str) -> Option<Arc<InstructionPlan>> {
        self.0.lock().unwrap_or_else(|p| p.into_inner()).get(instr_id).cloned()
    }

    fn len(&self) -> usize {
        self.0.lock().map_or(0, |m| m.len())
    }

    fn insert(&self, instr_id: &str, plan: Arc<InstructionPlan>) {
        self.0.lock().unwrap_or_else(|p| p.into_inner()).insert(instr_id.to_string(), plan);
    }
}

impl std::fmt::Debug for PlanCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("PlanCache")
    }
}

impl std::fmt::Debug for LandmarkPlanner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LandmarkPlanner")
            .field("config", &self.config)
            .field("cached_plans", &self.cached_plans())
            .finish()
    }
}

impl LandmarkPlanner {
    /// A planner mapping instruction words with `mapper`.
    pub fn new(config: LandmarkConfig, mapper: Arc<dyn VocabularyMapper>) -> Result<Self, AgentError> {
        config.validate()?;
        Self::with_plan_cache(config, mapper, PlanCache::default())
    }

    /// A planner that shares instruction parses through `shared` with every planner given
    /// the same cache (the harness gives one to all arms with the same planner parameters and
    /// mapper, so an instruction is parsed once per run, not once per arm). A shared plan is
    /// rebound to this planner's label ids, so planners never see each other's ids.
    pub fn with_plan_cache(
        config: LandmarkConfig,
        mapper: Arc<dyn VocabularyMapper>,
        shared: PlanCache,
    ) -> Result<Self, AgentError> {
        config.validate()?;
        Ok(Self {
            config,
            vocabulary: Vocabulary::new(mapper),
            last: None,
            shared,
            detection_ids: Vec::new(),
            progress: None,
        })
    }

    /// The parameters.
    pub fn config(&self) -> &LandmarkConfig {
        &self.config
    }

    /// Number of instructions parsed and cached.
    pub fn cached_plans(&self) -> usize {
        self.shared.len()
    }

    /// Parses and maps an instruction (uncached).
    pub fn prepare(&mut self, instruction: &str) -> InstructionPlan {
        self.vocabulary.prepare(instruction, self.config.expected_moves)
    }

    fn decide(&mut self, input: &PlannerInput) -> Decision {
        let cfg = self.config;
        let Some(p) = self.progress.as_mut() else { return Decision::Stop };
        let labels = &mut self.vocabulary.labels;
        let det = &mut self.detection_ids;
        det.clear();
        det.extend(input.detections.iter().map(|d| labels.id(&d.label)));
        let moves = input.visited.len().saturating_sub(1) as u32;
        match input.reason {
            PlanReason::SubgoalDone => {
                // A Through done on a moving clause: the clause walks on for the rest of its
                // moves (not through the same door again).
                if p.box_clause.take() == Some(p.clause) {
                    p.box_failed = true;
                }
            }
            PlanReason::TargetLost | PlanReason::Infeasible => {
                p.box_clause = None;
                p.box_failed = true;
            }
            PlanReason::Start => {}
        }
        if moves >= cfg.max_moves {
            return Decision::Stop;
        }
        let plan = Arc::clone(&p.plan);
        let observed = |c: &PlanClause, distinctive: bool| {
            det.iter().any(|&l| c.toward.matches(l, labels) && !(distinctive && labels.is_ubiquitous(l)))
        };
        // A distinctive landmark of a later clause, observed here, moves the planner on.
        let last_ahead = (p.clause + cfg.lookahead as usize).min(plan.clauses.len().saturating_sub(1));
        if let Some(j) = (p.clause + 1..=last_ahead).rev().find(|&j| observed(&plan.clauses[j], true)) {
            p.enter(j, moves);
        }
        if let Some(g) = plan.goal_clause
            && g > p.clause
            && moves >= cfg.goal_min_moves
            && observed(&plan.clauses[g], true)
        {
            p.enter(g, moves);
        }
        loop {
            let Some(c) = plan.clauses.get(p.clause) else { return Decision::Stop };
            let used = moves - p.clause_start;
            // A moving clause is done when it has used its moves. Its landmarks only steer: observed
            // objects lie within a few metres, so approaching one would end the clause without
            // moving (measured on R2R train: shorter walks, lower SR).
            if !c.clause.stop && used >= c.budget {
                p.enter(p.clause + 1, moves);
                continue;
            }
            // The least matching label (not the first in input order): the choice must not depend
            // on the order of the detections. The loop hands them on sorted by label, so there
            // the two agree.
            let seen = |door: bool| {
                det.iter()
                    .zip(&input.detections)
                    .filter(
                        |&(&l, _)| if door { c.toward.matches_door(l, labels) } else { c.toward.matches(l, labels) },
                    )
                    .map(|(_, d)| d.label.as_str())
                    .min()
            };
            let box_target = if p.box_failed {
                None
            } else if c.clause.stop {
                let door = if c.clause.action == Action::Through { seen(true) } else { None };
                door.map(|l| (Skill::Through, l)).or_else(|| seen(false).map(|l| (Skill::Approach, l)))
            } else if c.clause.action == Action::Through {
                seen(true).map(|l| (Skill::Through, l))
            } else {
                None
            };
            if box_target.is_none() && c.clause.stop && (c.toward.is_empty() || used >= cfg.stop_search_moves) {
                return Decision::Stop;
            }
            // The neighbour the clause points to: the move, or the box skill's direction hint
            // (the navigator picks, among same-label objects, the one in that direction).
            let at = Position { plan: &plan, clause: p.clause, used };
            let best_cand = best_candidate(input, &at, &cfg, labels);
            let best = best_cand.map(|cand| cand.viewpoint.as_str());
            // Through only a door in the direction the clause goes: with several doors in view,
            // the nearest may lead off the path.
            let box_target = match box_target {
                Some((Skill::Through, label))
                    if cfg.through_ahead_only && !best_cand.is_some_and(|b| b.objects.iter().any(|o| o == label)) =>
                {
                    None
                }
                other => other,
            };
            if box_target.is_none() && c.clause.stop && (c.toward.is_empty() || used >= cfg.stop_search_moves) {
                return Decision::Stop;
            }
            return match (box_target, best) {
                (Some((skill, label)), hint) => {
                    p.box_clause = Some(p.clause);
                    Decision::Go(Subgoal {
                        skill,
                        target_label: Some(label.to_string()),
                        target_viewpoint: hint.map(str::to_string),
                        stop_after: c.clause.stop,
                    })
                }
                (None, _) if cfg.grounded => {
                    // An Approach that ended where it started (R2R lists objects within 3 m of
                    // their viewpoint, so the approach point is often nearest this one): walk to
                    // the neighbour the object lies towards, still a move grounded in it.
                    if let Some((at_moves, label, toward)) = p.approached.take()
                        && at_moves == moves
                        && input.reason == PlanReason::SubgoalDone
                        && input.detections.iter().any(|d| d.label == label)
                    {
                        return Decision::Go(Subgoal {
                            skill: Skill::MoveTo,
                            target_label: Some(label),
                            target_viewpoint: Some(toward),
                            stop_after: false,
                        });
                    }
                    if p.tried.0 != moves {
                        p.tried = (moves, Vec::new());
                    }
                    let tried = &p.tried.1;
                    let usable = |cand: &vlnbound_core::Candidate| cand.objects.iter().any(|o| !tried.contains(o));
                    let Some(cand) = best_candidate_where(input, &at, &cfg, labels, usable) else {
                        return Decision::Stop;
                    };
                    // The clause's own landmark when it lies that way, else another object there;
                    // the least label in either case, whatever the order of `objects` (the
                    // loop lists them by label, so this is the first).
                    let fresh = || cand.objects.iter().filter(|o| !tried.contains(*o));
                    let label = fresh()
                        .filter(|o| {
                            let id = labels.id(o);
                            c.toward.matches(id, labels)
                        })
                        .min()
                        .or_else(|| fresh().min());
                    let Some(label) = label.cloned() else { return Decision::Stop };
                    p.tried.1.push(label.clone());
                    p.approached = Some((moves, label.clone(), cand.viewpoint.clone()));
                    Decision::Go(Subgoal {
                        skill: Skill::Approach,
                        target_label: Some(label),
                        target_viewpoint: Some(cand.viewpoint.clone()),
                        stop_after: false,
                    })
                }
                (None, Some(v)) => move_to(v, false),
                (None, None) => Decision::Stop,
            };
        }
    }
}

impl Planner for LandmarkPlanner {
    fn reset(&mut self, ctx: &EpisodeContext) -> Result<(), ModuleError> {
        let cached = self
            .last
            .as_ref()
            .filter(|(id, p)| *id == ctx.instr_id && p.instruction == ctx.instruction)
            .map(|(_, p)| Arc::clone(p));
        let plan = match cached {
            Some(p) => p,
            None => {
                let shared = self.shared.get(&ctx.instr_id).filter(|p| p.instruction == ctx.instruction);
                let p = match shared {
                    Some(s) => Arc::new(s.rebind(&mut self.vocabulary.labels)),
                    None => {
                        let p = Arc::new(self.prepare(&ctx.instruction));
                        self.shared.insert(&ctx.instr_id, Arc::clone(&p));
                        p
                    }
                };
                self.last = Some((ctx.instr_id.clone(), Arc::clone(&p)));
                p
            }
        };
        self.progress = Some(Progress {
            plan,
            clause: 0,
            clause_start: 0,
            box_clause: None,
            box_failed: false,
            tried: (0, Vec::new()),
            approached: None,
        });
        Ok(())
    }

    fn plan(&mut self, input: &PlannerInput) -> Result<PlanOutput, ModuleError> {
        if self.progress.is_none() {
            return Err(ModuleError::failed("landmark planner: plan() called before reset()"));
        }
        Ok(offline(self.decide(input)))
    }
}

#[cfg(test)]
mod tests;
