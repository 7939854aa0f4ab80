//! Where the agent is in its instruction: the clause chain (parsed with the landmark planner's
//! public parser), the goal clause, and a monotone "clause reached" pointer.
//!
//! A small model cannot tell from the whole instruction and a list of moves when it is done
//! (Gemma 3 270M never chose `stop` in 661 answers: it always took the first `go`), so the
//! planner tells it: the prompt carries the current and the goal clause and the moves made,
//! and the stop decision is asked for when it is due ([`StopCue`]).

use vlnbound_agent::planner::instruction::{Turn, Vertical, parse};
use vlnbound_core::PlannerInput;

use crate::config::LlmPlannerConfig;
use crate::options::mentions;

/// One clause, as the prompt shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct ClauseText {
    /// The clause's words, lower case.
    pub text: String,
    /// Whether it tells the agent to stop.
    pub stop: bool,
    /// The turn it asks for, relative to the heading, radians (explicit turns only: "turn
    /// left", not "on your left").
    pub turn_rad: Option<f64>,
    /// Up (+1) or down (-1) stairs.
    pub vertical: Option<i8>,
}

/// Why the stop decision is on the table at this call.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum StopCue {
    /// Not due: no stop option is offered.
    None,
    /// A label the goal clause mentions is observed: `stop at <label>` is offered.
    GoalSeen(Vec<String>),
    /// The expected number of moves is used up: plain `stop` is offered.
    Budget,
}

/// The episode's instruction as a clause chain, and how far along it the agent is.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Progress {
    clauses: Vec<ClauseText>,
    goal: usize,
    reached: usize,
}

impl Progress {
    /// Parses `instruction`. The goal clause is the last stop clause, else the last clause.
    pub fn new(instruction: &str) -> Self {
        let clauses: Vec<ClauseText> = parse(instruction)
            .clauses
            .into_iter()
            .map(|c| ClauseText {
                turn_rad: c.turn.filter(|_| c.turn_explicit).map(|t| match t {
                    Turn::Left => -std::f64::consts::FRAC_PI_2,
                    Turn::Right => std::f64::consts::FRAC_PI_2,
                    Turn::Around => std::f64::consts::PI,
                    Turn::Straight => 0.0,
                }),
                vertical: c.vertical.map(|v| if v == Vertical::Up { 1 } else { -1 }),
                text: c.text,
                stop: c.stop,
            })
            .collect();
        let goal = clauses.iter().rposition(|c| c.stop).unwrap_or(clauses.len().saturating_sub(1));
        Self { clauses, goal, reached: 0 }
    }

    /// The clauses.
    pub fn clauses(&self) -> &[ClauseText] {
        &self.clauses
    }

    /// The clause the agent is working on.
    pub fn current(&self) -> Option<&ClauseText> {
        self.clauses.get(self.reached)
    }

    /// Index of the clause reached.
    pub fn reached(&self) -> usize {
        self.reached
    }

    /// The goal clause.
    pub fn goal(&self) -> Option<&ClauseText> {
        self.clauses.get(self.goal)
    }

    /// Advances the pointer (never back): by the share of `expected_moves` used, one clause
    /// per `expected_moves / n` moves, and to the latest clause at or after it whose own text
    /// mentions a label observed now (the landmark is in sight, so that clause is under way).
    pub fn update(&mut self, input: &PlannerInput, expected_moves: u32) {
        let n = self.clauses.len();
        if n == 0 {
            return;
        }
        let by_moves = (input.t as usize * n) / expected_moves.max(1) as usize;
        let mut k = self.reached.max(by_moves.min(n - 1));
        for (j, c) in self.clauses.iter().enumerate().skip(k + 1) {
            if input.detections.iter().any(|d| !d.label.is_empty() && mentions(&c.text, &d.label)) {
                k = j;
            }
        }
        self.reached = k;
    }

    /// Observed labels the goal clause mentions, distinct, in detection order.
    pub fn goal_labels(&self, input: &PlannerInput) -> Vec<String> {
        let Some(goal) = self.goal() else { return Vec::new() };
        let mut out: Vec<String> = Vec::new();
        for d in &input.detections {
            if !d.label.is_empty() && !out.contains(&d.label) && mentions(&goal.text, &d.label) {
                out.push(d.label.clone());
            }
        }
        out
    }

    /// Whether the stop decision is due at this call (see [`StopCue`]).
    pub fn stop_cue(&self, input: &PlannerInput, config: &LlmPlannerConfig) -> StopCue {
        let moves = input.t;
        if moves >= config.goal_min_moves {
            let seen = self.goal_labels(input);
            if !seen.is_empty() {
                return StopCue::GoalSeen(seen);
            }
        }
        if moves >= config.expected_moves { StopCue::Budget } else { StopCue::None }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prompt::tests::{det, sample_input};

    #[test]
    fn goal_is_the_last_stop_clause() {
        let p = Progress::new("Walk past the sofa and turn left. Stop at the table.");
        assert_eq!(p.clauses().len(), 3, "{:?}", p.clauses());
        assert_eq!(p.goal().map(|c| c.text.as_str()), Some("stop at the table"));
        let q = Progress::new("Go up the stairs and into the bedroom");
        assert_eq!(q.goal().map(|c| c.stop), Some(false));
        assert!(Progress::new("").goal().is_none());
    }

    #[test]
    fn the_pointer_follows_moves_and_landmarks_and_never_goes_back() {
        let mut p = Progress::new("Walk past the sofa and turn left. Walk down the hall. Stop at the table.");
        let mut input = sample_input();
        input.detections = vec![det("lamp")];
        input.t = 0;
        p.update(&input, 8);
        assert_eq!(p.reached(), 0);
        input.t = 4;
        p.update(&input, 8);
        assert_eq!(p.reached(), 2);
        input.t = 1;
        input.detections = vec![det("table")];
        p.update(&input, 8);
        assert_eq!(p.reached(), 3, "the goal landmark in sight");
        input.detections.clear();
        p.update(&input, 8);
        assert_eq!(p.reached(), 3);
    }

    #[test]
    fn stop_is_due_at_the_goal_or_the_budget() {
        let p = Progress::new("Walk past the sofa. Stop at the table.");
        let cfg = LlmPlannerConfig::default();
        let mut input = sample_input();
        input.t = cfg.goal_min_moves;
        assert_eq!(p.stop_cue(&input, &cfg), StopCue::GoalSeen(vec!["table".into()]));
        input.t = cfg.goal_min_moves.saturating_sub(1);
        assert_eq!(p.stop_cue(&input, &cfg), StopCue::None);
        input.detections = vec![det("door")];
        input.t = cfg.expected_moves;
        assert_eq!(p.stop_cue(&input, &cfg), StopCue::Budget);
    }
}
