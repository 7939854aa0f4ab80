//! The options of one planner call: candidate directions (`go <i>`, multi-hop), box skills on
//! the observed objects, and the stop options when the stop policy offers them.
//!
//! Under [`StopPolicy::Cued`] (the default) stop is offered only when it is due
//! ([`StopCue`]): `stop at <label>` for an observed goal landmark, plain `stop` once the
//! expected moves are used up, and listed FIRST (a small constrained model takes the first
//! option far more often than its share; see [`crate::progress`]). Under
//! [`StopPolicy::Offered`] (the earlier behaviour) `stop` and `stop at <mentioned label>` are
//! always offered, last.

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
    let mut actions: Vec<OptionAction> = Vec::new();
    if config.stop_policy == StopPolicy::Cued {
        match cue {
            StopCue::GoalSeen(labels) => actions.extend(labels.iter().map(|l| OptionAction::StopAt(l.clone()))),
            StopCue::Budget => actions.push(OptionAction::Stop),
            StopCue::None => {}
        }
    }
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
    for (label, _) in &targets {
        if config.through_labels.iter().any(|t| t == label) {
            actions.push(OptionAction::Through(label.clone()));
        }
        actions.push(OptionAction::Approach(label.clone()));
    }
    if config.stop_policy == StopPolicy::Offered {
        for (label, mentioned) in &targets {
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
}
