//! The offline `landmark` planner: follows the instruction's clause chain, matching landmarks to
//! observed labels, and falls back on direction words and exploration.
//!
//! Each call works on the current clause:
//! 1. **Progress.** A clause is done when its box subgoal completes (the navigator reports
//!    `SubgoalDone`), or when it has used its share of moves: the `expected_moves` of an R2R path
//!    spread over the clauses that move, at least one each. A stop clause is never done by moves.
//! 2. **Stop.** After `max_moves` moves, when the chain is exhausted, or at a stop clause whose
//!    landmark is not seen (or that has none) once it has searched `stop_search_moves` moves.
//! 3. **Box skills.** A stop clause whose landmark is observed: Approach it (Through for a door)
//!    with `stop_after`. A Through clause with an observed door: Through. An Approach clause
//!    with its landmark observed: Approach.
//! 4. **Otherwise MoveTo** the best neighbour, scoring heading agreement with the clause's
//!    direction word (on its first move; straight on later moves), landmarks of this clause and
//!    the next listed in that direction, up/down from the candidate's rise, and unvisited
//!    viewpoints.
//!
//! Landmark phrases are mapped through the vocabulary mapper (vocabulary `"instruction"`);
//! a label matches a clause when it equals a mapped phrase or shares its canonical head word
//! ([`lexicon::canonical_head`]); room words also match the objects that signal the room.
//! The parse is cached per `instr_id`.

use std::f64::consts::{FRAC_PI_2, PI};
use std::sync::Arc;

use serde::{Deserialize, Serialize};
use vlnbound_core::modules::{PlanOutput, PlanReason};
use vlnbound_core::{Candidate, Decision, EpisodeContext, ModuleError, Planner, PlannerInput, Skill, Subgoal, VocabularyMapper};

use super::baselines::{move_to, offline};
use super::instruction::{Action, Clause, Turn, Vertical, parse};
use super::label_ids::LabelIds;
use super::lexicon::room_cues;
use crate::AgentError;
use crate::fasthash::FnvMap;

/// The vocabulary instruction words are mapped from.
pub const INSTRUCTION_VOCABULARY: &str = "instruction";

/// Parameters of the [`LandmarkPlanner`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LandmarkConfig {
    /// Moves an episode is expected to take (R2R paths have 4 to 6 edges, 5 on average).
    pub expected_moves: u32,
    /// Hard limit on moves.
    pub max_moves: u32,
    /// Moves a stop clause may search for its landmark before stopping.
    pub stop_search_moves: u32,
    /// Weight of heading agreement (cosine of the heading error).
    pub direction_weight: f64,
    /// Bonus for a candidate whose direction shows a landmark of the current clause.
    pub landmark_weight: f64,
    /// Bonus for a landmark of the next clause.
    pub next_landmark_weight: f64,
    /// Weight of the up/down agreement.
    pub vertical_weight: f64,
    /// Penalty for changing floors when no clause mentions stairs.
    pub floor_change_penalty: f64,
    /// Penalty for a visited candidate.
    pub visited_penalty: f64,
}

impl Default for LandmarkConfig {
    fn default() -> Self {
        Self {
            expected_moves: 5,
            max_moves: 7,
            stop_search_moves: 1,
            direction_weight: 1.0,
            landmark_weight: 0.6,
            next_landmark_weight: 0.3,
            vertical_weight: 1.0,
            floor_change_penalty: 0.8,
            visited_penalty: 1.5,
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

/// A clause with its landmarks in the navigation vocabulary.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanClause {
    /// The parsed clause.
    pub clause: Clause,
    /// Mapped landmark phrases and room cues.
    pub terms: Vec<String>,
    /// Label ids of `terms`.
    pub term_ids: Vec<u32>,
    /// Label ids of the canonical head words of `terms`.
    pub head_ids: Vec<u32>,
    /// Moves this clause may use before the next one begins (0 for a stop clause without a
    /// landmark).
    pub budget: u32,
}

impl PlanClause {
    /// Whether an observed (mapped) label, by id, is one of this clause's landmarks: one of its
    /// terms, or sharing a term's canonical head.
    pub fn matches(&self, label: u32, ids: &LabelIds) -> bool {
        self.term_ids.contains(&label) || self.head_ids.contains(&ids.canon(label))
    }

    /// Whether an observed label is a door-like landmark of this clause.
    pub fn matches_door(&self, label: u32, ids: &LabelIds) -> bool {
        let door = ids.door();
        ids.canon(label) == door && self.head_ids.contains(&door)
    }
}

/// An instruction prepared for execution.
#[derive(Debug, Clone, PartialEq)]
pub struct InstructionPlan {
    /// The instruction text it was made from.
    pub instruction: String,
    /// The clauses in order.
    pub clauses: Vec<PlanClause>,
    /// Whether any clause goes up or down stairs.
    pub uses_stairs: bool,
}

#[derive(Debug, Clone)]
struct Progress {
    plan: Arc<InstructionPlan>,
    clause: usize,
    clause_start: u32,
    box_clause: Option<usize>,
    box_failed: bool,
}

/// The offline landmark planner (see the module docs).
pub struct LandmarkPlanner {
    config: LandmarkConfig,
    mapper: Arc<dyn VocabularyMapper>,
    plans: FnvMap<String, Arc<InstructionPlan>>,
    terms: FnvMap<String, Option<String>>,
    labels: LabelIds,
    detection_ids: Vec<u32>,
    progress: Option<Progress>,
}

impl std::fmt::Debug for LandmarkPlanner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LandmarkPlanner").field("config", &self.config).field("cached_plans", &self.plans.len()).finish()
    }
}

impl LandmarkPlanner {
    /// A planner mapping instruction words with `mapper`.
    pub fn new(config: LandmarkConfig, mapper: Arc<dyn VocabularyMapper>) -> Result<Self, AgentError> {
        config.validate()?;
        Ok(Self {
            config,
            mapper,
            plans: FnvMap::default(),
            terms: FnvMap::default(),
            labels: LabelIds::new(),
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
        self.plans.len()
    }

    /// Parses and maps an instruction (uncached).
    pub fn prepare(&mut self, instruction: &str) -> InstructionPlan {
        let parsed = parse(instruction);
        let mut clauses: Vec<PlanClause> = parsed
            .clauses
            .into_iter()
            .map(|clause| {
                let mut terms: Vec<String> = Vec::new();
                for phrase in &clause.landmarks {
                    let mapped = self.map_term(phrase);
                    for cue in room_cues(phrase) {
                        if let Some(m) = self.map_term(cue) {
                            push_unique(&mut terms, m);
                        }
                    }
                    if let Some(m) = mapped {
                        push_unique(&mut terms, m);
                    }
                }
                let term_ids: Vec<u32> = terms.iter().map(|t| self.labels.id(t)).collect();
                let mut head_ids: Vec<u32> = Vec::new();
                for &t in &term_ids {
                    let h = self.labels.canon(t);
                    if !head_ids.contains(&h) {
                        head_ids.push(h);
                    }
                }
                PlanClause { clause, terms, term_ids, head_ids, budget: 0 }
            })
            .collect();
        assign_budgets(&mut clauses, self.config.expected_moves);
        let uses_stairs = clauses.iter().any(|c| c.clause.vertical.is_some());
        InstructionPlan { instruction: instruction.to_string(), clauses, uses_stairs }
    }

    fn map_term(&mut self, phrase: &str) -> Option<String> {
        if let Some(m) = self.terms.get(phrase) {
            return m.clone();
        }
        let m = self.mapper.map(INSTRUCTION_VOCABULARY, phrase);
        self.terms.insert(phrase.to_string(), m.clone());
        m
    }

    fn decide(&mut self, input: &PlannerInput) -> Decision {
        let cfg = self.config;
        let Some(p) = self.progress.as_mut() else { return Decision::Stop };
        let labels = &mut self.labels;
        let det_ids = &mut self.detection_ids;
        det_ids.clear();
        det_ids.extend(input.detections.iter().map(|d| labels.id(&d.label)));
        let moves = input.visited.len().saturating_sub(1) as u32;
        match input.reason {
            PlanReason::SubgoalDone => {
                if let Some(k) = p.box_clause.take()
                    && k == p.clause
                {
                    p.clause += 1;
                    p.clause_start = moves;
                    p.box_failed = false;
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
        // Clauses that have used their moves give way to the next.
        while let Some(c) = plan.clauses.get(p.clause) {
            if c.clause.stop || moves - p.clause_start < c.budget {
                break;
            }
            p.clause += 1;
            p.clause_start = moves;
            p.box_failed = false;
        }
        let Some(c) = plan.clauses.get(p.clause) else { return Decision::Stop };
        let used = moves - p.clause_start;
        let seen = |door: bool| {
            let k = det_ids.iter().position(|&l| if door { c.matches_door(l, labels) } else { c.matches(l, labels) })?;
            Some(input.detections[k].label.as_str())
        };
        if c.clause.stop {
            let door_first = if c.clause.action == Action::Through { seen(true) } else { None };
            if let Some(label) = door_first.or_else(|| seen(false)).filter(|_| !p.box_failed) {
                let skill = if door_first.is_some() { Skill::Through } else { Skill::Approach };
                p.box_clause = Some(p.clause);
                return Decision::Go(box_subgoal(skill, label, true));
            }
            if c.terms.is_empty() || used >= cfg.stop_search_moves {
                return Decision::Stop;
            }
        } else if !p.box_failed {
            let target = match c.clause.action {
                Action::Through => seen(true).map(|l| (Skill::Through, l)),
                Action::Approach => seen(false).map(|l| (Skill::Approach, l)),
                _ => None,
            };
            if let Some((skill, label)) = target {
                p.box_clause = Some(p.clause);
                return Decision::Go(box_subgoal(skill, label, false));
            }
        }
        let next = plan.clauses.get(p.clause + 1);
        match best_candidate(input, c, next, used, plan.uses_stairs, &cfg, labels) {
            Some(cand) => move_to(&cand.viewpoint, false),
            None => Decision::Stop,
        }
    }
}

fn push_unique(v: &mut Vec<String>, s: String) {
    if !v.contains(&s) {
        v.push(s);
    }
}

fn box_subgoal(skill: Skill, label: &str, stop_after: bool) -> Subgoal {
    Subgoal { skill, target_label: Some(label.to_string()), target_viewpoint: None, stop_after }
}

/// Spreads `expected` moves over the clauses that move: at least one each, the remainder to the
/// earliest landmark clauses. A stop clause gets its search budget from the config instead.
fn assign_budgets(clauses: &mut [PlanClause], expected: u32) {
    let moving: Vec<usize> = (0..clauses.len()).filter(|&k| !clauses[k].clause.stop).collect();
    if moving.is_empty() {
        return;
    }
    let n = moving.len() as u32;
    let base = (expected / n).max(1);
    let mut extra = expected.saturating_sub(base * n);
    for &k in &moving {
        clauses[k].budget = base;
    }
    for &k in &moving {
        if extra == 0 {
            break;
        }
        if !clauses[k].terms.is_empty() {
            clauses[k].budget += 1;
            extra -= 1;
        }
    }
}

/// The turn a direction word asks for, radians (clockwise positive).
fn turn_angle(t: Turn) -> f64 {
    match t {
        Turn::Left => -FRAC_PI_2,
        Turn::Right => FRAC_PI_2,
        Turn::Around => PI,
        Turn::Straight => 0.0,
    }
}

fn best_candidate<'a>(
    input: &'a PlannerInput,
    c: &PlanClause,
    next: Option<&PlanClause>,
    used: u32,
    uses_stairs: bool,
    cfg: &LandmarkConfig,
    labels: &mut LabelIds,
) -> Option<&'a Candidate> {
    let desired = match c.clause.turn {
        Some(t) if used == 0 && c.clause.turn_explicit => turn_angle(t),
        Some(t) if used == 0 => 0.5 * turn_angle(t),
        _ => 0.0,
    };
    let mut score = |cand: &Candidate| {
        let rel = cand.heading_rad - input.heading_rad;
        let mut s = cfg.direction_weight * (rel - desired).cos();
        let (mut here, mut after) = (false, false);
        for o in &cand.objects {
            let id = labels.id(o);
            here |= c.matches(id, labels);
            after |= next.is_some_and(|n| n.matches(id, labels));
        }
        if here {
            s += cfg.landmark_weight;
        }
        if after {
            s += cfg.next_landmark_weight;
        }
        match c.clause.vertical {
            Some(Vertical::Up) => s += cfg.vertical_weight * (cand.rise_m / 0.5).clamp(-1.0, 1.0),
            Some(Vertical::Down) => s -= cfg.vertical_weight * (cand.rise_m / 0.5).clamp(-1.0, 1.0),
            None if !uses_stairs && cand.rise_m.abs() > 0.5 => s -= cfg.floor_change_penalty,
            None => {}
        }
        if input.visited.contains(&cand.viewpoint) {
            s -= cfg.visited_penalty;
        }
        s
    };
    let mut best: Option<(&Candidate, f64)> = None;
    for cand in &input.candidates {
        let s = score(cand);
        if best.is_none_or(|(_, bs)| s > bs) {
            best = Some((cand, s));
        }
    }
    best.map(|b| b.0)
}

impl Planner for LandmarkPlanner {
    fn reset(&mut self, ctx: &EpisodeContext) -> Result<(), ModuleError> {
        let cached = self.plans.get(&ctx.instr_id).filter(|p| p.instruction == ctx.instruction).cloned();
        let plan = match cached {
            Some(p) => p,
            None => {
                let p = Arc::new(self.prepare(&ctx.instruction));
                self.plans.insert(ctx.instr_id.clone(), Arc::clone(&p));
                p
            }
        };
        self.progress = Some(Progress { plan, clause: 0, clause_start: 0, box_clause: None, box_failed: false });
        Ok(())
    }

    fn plan(&mut self, input: &PlannerInput) -> Result<PlanOutput, ModuleError> {
        if self.progress.is_none() {
            return Err(ModuleError::failed("landmark planner: plan() called before reset()"));
        }
        Ok(offline(self.decide(input)))
    }
}
