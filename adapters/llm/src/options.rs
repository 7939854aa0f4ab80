//! The options of one planner call: candidate directions (`go <i>`, multi-hop), box skills on
//! the observed objects, and the stop options when the stop policy offers them.
//!
//! Under [`StopPolicy::Cued`] (the default) stop is offered only when it is due
//! ([`StopCue`]): `stop at <label>` for an observed goal landmark, plain `stop` once the
//! expected moves are used up, and listed FIRST (a small constrained model takes the first
//! option far more often than its share; see [`crate::progress`]). Under
//! [`StopPolicy::Offered`] (the earlier behaviour) `stop` and `stop at <mentioned label>` are
//! always offered, last.
//!
//! In the paper's grounded mode ([`grounded_options`], `grounded = true`) every move option
//! targets an observed object: `go <k>` only towards a neighbour whose direction shows one
//! (MoveTo that neighbour, naming the object), and the box skills on the observed objects.

use std::collections::BTreeSet;

use vlnbound_core::heading::wrap_deg;
use vlnbound_core::{Candidate, PlannerInput};

use crate::answer::{AnswerOptions, OptionAction};
use crate::config::{LlmPlannerConfig, StopPolicy};
use crate::progress::{ClauseText, StopCue};

/// The options of one call under `config.stop_policy`; `cue` is only read by
/// [`StopPolicy::Cued`]. With `clause` (and `config.clause_order`) the directions are listed
/// in order of agreement with the clause under way ([`clause_order`]).
pub fn options_with_cue(
    input: &PlannerInput,
    instruction: &str,
    config: &LlmPlannerConfig,
    cue: &StopCue,
    clause: Option<&ClauseText>,
) -> AnswerOptions {
    let targets = box_targets(input, instruction, config.max_box_targets);
    let mut actions = cued_stops(cue, config);
    let mut order = match clause.filter(|_| config.clause_order) {
        Some(c) => clause_order(input, config.max_move_hops, c),
        None => direction_order(input, config.max_move_hops),
    };
    let visited = |i: &usize| input.visited.iter().any(|v| v == &input.candidates[*i].viewpoint);
    if !config.offer_visited && order.iter().any(|i| !visited(i)) {
        // Going back is rarely right in R2R, and each line costs a dozen prompt tokens.
        order.retain(|i| !visited(i));
    }
    actions.extend(order.into_iter().enumerate().map(|(label, candidate)| OptionAction::Move { label, candidate }));
    finish_options(actions, &targets, input, config)
}

/// The options of one call in the grounded mode (`config.grounded`): the stop options as
/// [`options_with_cue`] gives them, then one `go <k>` ([`OptionAction::Toward`]) per
/// neighbour whose direction shows an observed object (visited ones only when no other is
/// left, unless `offer_visited`), ordered by [`grounded_order`], then the box skills on the
/// observed objects. Nothing here reads a heading as text or the instruction's turn and
/// stairs words; with nothing observed the list holds no move (and then only `stop`).
pub fn grounded_options(
    input: &PlannerInput,
    instruction: &str,
    config: &LlmPlannerConfig,
    cue: &StopCue,
    clause: Option<&ClauseText>,
    goal: Option<&ClauseText>,
) -> AnswerOptions {
    let targets = box_targets(input, instruction, config.max_box_targets);
    let mut actions = cued_stops(cue, config);
    let rank = MentionRank::new(instruction, clause, goal);
    let mut order = grounded_order(input, config.max_move_hops, &rank);
    let visited = |i: &usize| input.visited.iter().any(|v| v == &input.candidates[*i].viewpoint);
    if !config.offer_visited && order.iter().any(|i| !visited(i)) {
        order.retain(|i| !visited(i));
    }
    for (label, candidate) in order.into_iter().enumerate() {
        let objects = grounded_objects(&input.candidates[candidate], &rank, config.max_objects_per_candidate.max(1));
        if let Some(object) = objects.first() {
            actions.push(OptionAction::Toward { label, candidate, object: object.to_string() });
        }
    }
    finish_options(actions, &targets, input, config)
}

/// The stop options both modes begin with under [`StopPolicy::Cued`]: `stop at <label>` for a
/// goal landmark in sight, `stop` when the expected moves are used.
fn cued_stops(cue: &StopCue, config: &LlmPlannerConfig) -> Vec<OptionAction> {
    match (config.stop_policy, cue) {
        (StopPolicy::Cued, StopCue::GoalSeen(labels)) => {
            labels.iter().map(|l| OptionAction::StopAt(l.clone())).collect()
        }
        (StopPolicy::Cued, StopCue::Budget) => vec![OptionAction::Stop],
        _ => Vec::new(),
    }
}

/// The options both modes end with: the box skills on `targets` (Through for traversable
/// labels, then Approach), the offered stops of `StopPolicy::Offered`, and `stop` alone when
/// nothing else is possible.
fn finish_options(
    mut actions: Vec<OptionAction>,
    targets: &[(String, bool)],
    input: &PlannerInput,
    config: &LlmPlannerConfig,
) -> AnswerOptions {
    for (label, _) in targets {
        if config.through_labels.iter().any(|t| t == label) {
            actions.push(OptionAction::Through(label.clone()));
        }
        actions.push(OptionAction::Approach(label.clone()));
    }
    if config.stop_policy == StopPolicy::Offered {
        for (label, mentioned) in targets {
            if *mentioned {
                actions.push(OptionAction::StopAt(label.clone()));
            }
        }
        // Before the first move `stop` only when asked for, or when nothing else is possible.
        if input.t > 0 || config.stop_at_start {
            actions.push(OptionAction::Stop);
        }
    }
    if actions.is_empty() {
        actions.push(OptionAction::Stop);
    }
    AnswerOptions::new(actions)
}

/// How strongly the instruction points at an observed label, for the grounded mode's order:
/// 0 when the clause under way mentions it, 1 the goal clause, 2 anywhere in the instruction,
/// 3 not at all. Perception decides what is listed; this only orders it.
#[derive(Debug, Clone)]
pub struct MentionRank {
    clause: String,
    goal: String,
    instruction: String,
}

impl MentionRank {
    /// The rank of labels against `instruction` and its clause under way and goal clause.
    pub fn new(instruction: &str, clause: Option<&ClauseText>, goal: Option<&ClauseText>) -> Self {
        let text = |c: Option<&ClauseText>| c.map(|c| c.text.to_lowercase()).unwrap_or_default();
        Self { clause: text(clause), goal: text(goal), instruction: instruction.to_lowercase() }
    }

    /// The rank of one label (0 best, 3 unmentioned).
    pub fn of(&self, label: &str) -> u8 {
        if label.is_empty() {
            3
        } else if mentions(&self.clause, label) {
            0
        } else if mentions(&self.goal, label) {
            1
        } else if mentions(&self.instruction, label) {
            2
        } else {
            3
        }
    }
}

/// The objects observed in candidate `c`'s direction as the grounded prompt names them: the
/// best-ranked first (stable), distinct, non-empty, at most `max`.
pub fn grounded_objects<'a>(c: &'a Candidate, rank: &MentionRank, max: usize) -> Vec<&'a str> {
    let mut out: Vec<&str> = Vec::new();
    for o in c.objects.iter().map(String::as_str).filter(|o| !o.trim().is_empty()) {
        if !out.contains(&o) {
            out.push(o);
        }
    }
    out.sort_by_key(|o| rank.of(o));
    out.truncate(max);
    out
}

/// The grounded mode's candidates, in prompt order: only those whose direction shows an
/// observed object; unvisited first, then by the best [`MentionRank`] of their objects, then
/// in [`direction_order`] (the agent's own heading, never the instruction's direction words).
pub fn grounded_order(input: &PlannerInput, max_move_hops: usize, rank: &MentionRank) -> Vec<usize> {
    let mut order = direction_order(input, max_move_hops);
    order.retain(|&i| input.candidates[i].objects.iter().any(|o| !o.trim().is_empty()));
    let key = |i: usize| {
        let c = &input.candidates[i];
        let visited = input.visited.iter().any(|v| v == &c.viewpoint);
        (visited, c.objects.iter().map(|o| rank.of(o)).min().unwrap_or(3))
    };
    order.sort_by_key(|&i| key(i));
    order
}

/// The options of one call as [`StopPolicy::Offered`] lists them, whatever the configured
/// policy: every candidate, box skills on the observed objects, stop (at `t > 0`).
pub fn options_for(input: &PlannerInput, instruction: &str, config: &LlmPlannerConfig) -> AnswerOptions {
    let offered = LlmPlannerConfig { stop_policy: StopPolicy::Offered, offer_visited: true, ..config.clone() };
    options_with_cue(input, instruction, &offered, &StopCue::None, None)
}

/// [`direction_order`], re-sorted (stably) for the clause under way: unvisited first, then
/// candidates that go up or down as the clause says, then by how far their heading is from
/// the turn the clause asks for. A clause without turn or stairs keeps the plain order.
pub fn clause_order(input: &PlannerInput, max_move_hops: usize, clause: &ClauseText) -> Vec<usize> {
    let mut order = direction_order(input, max_move_hops);
    if clause.turn_rad.is_none() && clause.vertical.is_none() {
        return order;
    }
    let key = |i: usize| {
        let c = &input.candidates[i];
        let visited = input.visited.iter().any(|v| v == &c.viewpoint);
        let stairs = match clause.vertical {
            Some(v) => !((v > 0 && c.rise_m > 0.5) || (v < 0 && c.rise_m < -0.5)),
            None => false,
        };
        let want = input.heading_rad + clause.turn_rad.unwrap_or(0.0);
        // 45-degree sectors, so near-ties keep the plain order.
        let off = (vlnbound_core::heading::angle_between(c.heading_rad, want).to_degrees() / 45.0).round() as u32;
        (visited, stairs, if clause.turn_rad.is_some() { off } else { 0 })
    };
    order.sort_by_key(|&i| key(i));
    order
}

/// The candidates in the order the prompt lists them: unvisited before visited, then by the
/// direction word (ahead, ahead-left/right, left/right, ...: 45-degree sectors of the turn from
/// the current heading), then the longest reach (hops of [`move_target`]) first, then the
/// smallest turn, then by index.
pub fn direction_order(input: &PlannerInput, max_move_hops: usize) -> Vec<usize> {
    let key = |i: usize| {
        let c = &input.candidates[i];
        let turn_deg = wrap_deg((c.heading_rad - input.heading_rad).to_degrees()).abs();
        let sector = ((turn_deg + 22.5) / 45.0).floor() as u32;
        let reach = move_target(c, max_move_hops).1;
        (input.visited.iter().any(|v| v == &c.viewpoint), sector, std::cmp::Reverse(reach), turn_deg, i)
    };
    let mut order: Vec<usize> = (0..input.candidates.len()).collect();
    order.sort_by(|&a, &b| key(a).partial_cmp(&key(b)).unwrap_or(std::cmp::Ordering::Equal));
    order
}

/// Where `go` to candidate `c` leads: the farthest of its viewpoints further that way within
/// `max_hops` (the candidate itself when it has none), and the hops to it.
pub fn move_target(c: &Candidate, max_hops: usize) -> (&str, usize) {
    let further = &c.further[..c.further.len().min(max_hops.saturating_sub(1))];
    match further.last() {
        Some(v) => (v.as_str(), further.len() + 1),
        None => (c.viewpoint.as_str(), 1),
    }
}

/// Distinct observed labels offered as box-skill targets, at most `max`: those the
/// instruction mentions first, then the rest, each group alphabetical. The flag says whether
/// the instruction mentions the label.
pub fn box_targets(input: &PlannerInput, instruction: &str, max: usize) -> Vec<(String, bool)> {
    let text = instruction.to_lowercase();
    let labels: BTreeSet<&str> = input.detections.iter().map(|d| d.label.as_str()).filter(|l| !l.is_empty()).collect();
    let mut out: Vec<(String, bool)> = labels.iter().map(|l| (l.to_string(), mentions(&text, l))).collect();
    // Stable sort: mentioned first, alphabetical within each group (BTreeSet order).
    out.sort_by_key(|(_, m)| !*m);
    out.truncate(max);
    out
}

/// Whether `text` (lower case) mentions `label`, or the head (last word) of a multi-word
/// label ("kitchen counter": "counter"), as a whole word or phrase (plural `s` allowed).
pub fn mentions(text: &str, label: &str) -> bool {
    let label = label.trim();
    mentions_exactly(text, label)
        || label.rsplit_once(' ').is_some_and(|(_, head)| head.len() > 2 && mentions_exactly(text, head))
}

fn mentions_exactly(text: &str, label: &str) -> bool {
    let label = label.to_lowercase();
    if label.is_empty() {
        return false;
    }
    text.match_indices(&label).any(|(i, _)| {
        let before = text[..i].chars().next_back();
        let mut after = text[i + label.len()..].chars();
        let next = match after.next() {
            Some('s') => after.next(),
            c => c,
        };
        !before.is_some_and(char::is_alphanumeric) && !next.is_some_and(char::is_alphanumeric)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prompt::tests::sample_input;

    #[test]
    fn cued_stop_comes_first_and_only_when_due() {
        let input = sample_input();
        let cfg = LlmPlannerConfig::default();
        let instr = "Walk past the sofa and stop at the table.";
        let none = options_with_cue(&input, instr, &cfg, &StopCue::None, None);
        assert!(!none.texts().iter().any(|t| t.starts_with("stop")), "{:?}", none.texts());
        let goal = options_with_cue(&input, instr, &cfg, &StopCue::GoalSeen(vec!["table".into()]), None);
        assert_eq!(goal.texts()[..2], ["stop at table", "go 0"]);
        let budget = options_with_cue(&input, instr, &cfg, &StopCue::Budget, None);
        assert_eq!(budget.texts()[..2], ["stop", "go 0"]);
        let mut empty = sample_input();
        empty.candidates.clear();
        empty.detections.clear();
        assert_eq!(options_with_cue(&empty, instr, &cfg, &StopCue::None, None).texts(), ["stop"]);
    }

    #[test]
    fn grounded_moves_each_target_an_observed_object() {
        let input = sample_input();
        let cfg = LlmPlannerConfig { grounded: true, ..LlmPlannerConfig::default() };
        let instr = "Walk past the sofa and stop at the table.";
        let o = grounded_options(&input, instr, &cfg, &StopCue::None, None, None);
        // vp1 (behind, visited) is left out; vp3 shows the sofa (mentioned) and a door.
        assert_eq!(
            o.texts(),
            ["go 0", "approach sofa", "approach table", "through door", "approach door"],
            "{:?}",
            o.actions()
        );
        assert_eq!(o.actions()[0], OptionAction::Toward { label: 0, candidate: 1, object: "sofa".into() });
        let seen: Vec<&str> = input.detections.iter().map(|d| d.label.as_str()).collect();
        for a in o.actions() {
            let object = match a {
                OptionAction::Toward { object, .. } => object,
                OptionAction::Approach(l) | OptionAction::Through(l) => l,
                other => panic!("not a grounded move: {other:?}"),
            };
            assert!(seen.contains(&object.as_str()), "{object} is not observed");
        }
        // A direction showing nothing is never offered; with nothing observed only stop is left.
        let mut bare = sample_input();
        bare.candidates.iter_mut().for_each(|c| c.objects.clear());
        let o = grounded_options(&bare, instr, &cfg, &StopCue::None, None, None);
        assert!(!o.actions().iter().any(|a| matches!(a, OptionAction::Toward { .. } | OptionAction::Move { .. })));
        assert_eq!(o.texts()[0], "approach sofa");
        bare.detections.clear();
        assert_eq!(grounded_options(&bare, instr, &cfg, &StopCue::None, None, None).texts(), ["stop"]);
        // The stop options of the cue come first, as in the default mode.
        let goal = grounded_options(&input, instr, &cfg, &StopCue::GoalSeen(vec!["table".into()]), None, None);
        assert_eq!(goal.texts()[..2], ["stop at table", "go 0"]);
    }

    #[test]
    fn grounded_order_follows_the_instructions_objects_not_its_turn_words() {
        let mut input = sample_input();
        input.visited.clear();
        let cfg = LlmPlannerConfig { grounded: true, ..LlmPlannerConfig::default() };
        let clause =
            ClauseText { text: "turn right to the table".into(), stop: false, turn_rad: Some(1.57), vertical: None };
        // Default order: vp3 (ahead-right) before vp1 (behind). The clause names the table, seen
        // towards vp1: grounded, vp1 comes first; its turn word plays no part.
        let o = grounded_options(&input, "turn right to the table", &cfg, &StopCue::None, Some(&clause), None);
        assert_eq!(o.actions()[0], OptionAction::Toward { label: 0, candidate: 0, object: "table".into() });
        assert_eq!(o.actions()[1], OptionAction::Toward { label: 1, candidate: 1, object: "sofa".into() });
        let plain = ClauseText { text: "go on".into(), ..clause };
        let o = grounded_options(&input, "go on", &cfg, &StopCue::None, Some(&plain), None);
        assert_eq!(o.actions()[0], OptionAction::Toward { label: 0, candidate: 1, object: "sofa".into() });
    }
}
