//! Choosing the neighbour to move to when no box skill applies.

use std::f64::consts::{FRAC_PI_2, PI};

use vlnbound_core::{Candidate, PlannerInput};

use super::super::instruction::{Turn, Vertical};
use super::super::label_ids::LabelIds;
use super::LandmarkConfig;
use super::plan::{InstructionPlan, PlanClause};

/// The turn a direction word asks for, radians (clockwise positive).
pub fn turn_angle(t: Turn) -> f64 {
    match t {
        Turn::Left => -FRAC_PI_2,
        Turn::Right => FRAC_PI_2,
        Turn::Around => PI,
        Turn::Straight => 0.0,
    }
}

/// Where the planner stands in the clause chain, for scoring.
pub struct Position<'a> {
    /// The instruction.
    pub plan: &'a InstructionPlan,
    /// Index of the current clause.
    pub clause: usize,
    /// Moves made in the current clause.
    pub used: u32,
}

/// The best-scoring candidate (first on ties), `None` when there is none.
///
/// Score: `direction_weight * cos(relative heading - desired turn)`, the desired turn being the
/// clause's direction word on its first move (half of it when the word only says where a
/// landmark lies) and straight on afterwards; plus landmark bonuses for objects listed in the
/// candidate's direction (current clause, the next two, the goal clause), minus `away_weight`
/// for what the clause leaves behind; up/down agreement from the candidate's rise; minus
/// `visited_penalty` for a viewpoint already visited.
pub fn best_candidate<'a>(
    input: &'a PlannerInput,
    at: &Position<'_>,
    cfg: &LandmarkConfig,
    labels: &mut LabelIds,
) -> Option<&'a Candidate> {
    best_candidate_where(input, at, cfg, labels, |_| true)
}

/// [`best_candidate`] among the candidates `keep` accepts.
pub fn best_candidate_where<'a>(
    input: &'a PlannerInput,
    at: &Position<'_>,
    cfg: &LandmarkConfig,
    labels: &mut LabelIds,
    keep: impl Fn(&Candidate) -> bool,
) -> Option<&'a Candidate> {
    let c: &PlanClause = &at.plan.clauses[at.clause];
    let next = at.plan.clauses.get(at.clause + 1);
    let after = at.plan.clauses.get(at.clause + 2);
    let goal = at.plan.goal_clause.filter(|&g| g > at.clause + 2).map(|g| &at.plan.clauses[g]);
    let desired = match c.clause.turn {
        Some(t) if at.used == 0 && c.clause.turn_explicit => turn_angle(t),
        Some(t) if at.used == 0 => 0.5 * turn_angle(t),
        _ => 0.0,
    };
    let mut best: Option<(&Candidate, f64)> = None;
    for cand in input.candidates.iter().filter(|c| keep(c)) {
        let rel = cand.heading_rad - input.heading_rad;
        let mut s = cfg.direction_weight * (rel - desired).cos();
        let (mut here, mut leaving, mut soon, mut later, mut end) = (false, false, false, false, false);
        for o in &cand.objects {
            let id = labels.id(o);
            here |= c.toward.matches(id, labels);
            leaving |= c.away.matches(id, labels);
            soon |= next.is_some_and(|n| n.toward.matches(id, labels));
            later |= after.is_some_and(|n| n.toward.matches(id, labels));
            end |= goal.is_some_and(|g| g.toward.matches(id, labels));
        }
        let bonus = |on: bool, w: f64| if on { w } else { 0.0 };
        s += bonus(here, cfg.landmark_weight)
            + bonus(soon, cfg.next_landmark_weight)
            + bonus(later, 0.5 * cfg.next_landmark_weight)
            + bonus(end, cfg.goal_weight)
            - bonus(leaving, cfg.away_weight);
        let rise = (cand.rise_m / 0.5).clamp(-1.0, 1.0);
        match c.clause.vertical {
            Some(Vertical::Up) => s += cfg.vertical_weight * rise,
            Some(Vertical::Down) => s -= cfg.vertical_weight * rise,
            None if !at.plan.uses_stairs && cand.rise_m.abs() > 0.5 => s -= cfg.floor_change_penalty,
            None => {}
        }
        if input.visited.contains(&cand.viewpoint) {
            s -= cfg.visited_penalty;
        }
        if best.is_none_or(|(_, bs)| s > bs) {
            best = Some((cand, s));
        }
    }
    best.map(|b| b.0)
}
