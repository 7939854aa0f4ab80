//! The planner's prompt: instruction, the temporal-object graph so far, what is visible now,
//! and the options. Kept small on purpose (target: at most 350 prompt tokens per call with
//! the chat template included): recent time nodes only, a few names each, directions as
//! words relative to the agent's heading.
//!
//! A `go <i>` option is a multi-hop subgoal: it targets the farthest viewpoint of candidate
//! `i`'s direction within `max_move_hops` ([`move_target`]), shown with its hop count, so one
//! call covers several moves ("go that way"); the navigator walks there and asks again only
//! once it has arrived or cannot go on.

use std::collections::BTreeSet;
use std::fmt::Write;

use vlnbound_core::heading::wrap_deg;
use vlnbound_core::{Candidate, PlannerInput};

use crate::answer::{AnswerOptions, OptionAction};
use crate::config::LlmPlannerConfig;
use crate::wire::ChatMessage;

/// The system message.
pub const SYSTEM_PROMPT: &str = "You guide a robot through a house by following a navigation instruction. \
Pick the single best next option. Answer only with JSON {\"choice\": \"<option>\"}.";

/// The message that re-asks after a malformed answer.
pub const REASK_PROMPT: &str =
    "That is not a valid answer. Reply with only {\"choice\": \"<option>\"}, the option copied exactly from the list.";

/// The options of one call: every candidate, box skills on the observed objects, stop.
pub fn options_for(input: &PlannerInput, instruction: &str, config: &LlmPlannerConfig) -> AnswerOptions {
    let targets = box_targets(input, instruction, config.max_box_targets);
    let mut actions: Vec<OptionAction> = direction_order(input, config.max_move_hops)
        .into_iter()
        .enumerate()
        .map(|(label, candidate)| OptionAction::Move { label, candidate })
        .collect();
    for (label, _) in &targets {
        if config.through_labels.iter().any(|t| t == label) {
            actions.push(OptionAction::Through(label.clone()));
        }
        actions.push(OptionAction::Approach(label.clone()));
    }
    for (label, mentioned) in &targets {
        if *mentioned {
            actions.push(OptionAction::StopAt(label.clone()));
        }
    }
    // Before the first move `stop` only when asked for, or when nothing else is possible.
    if input.t > 0 || config.stop_at_start || actions.is_empty() {
        actions.push(OptionAction::Stop);
    }
    AnswerOptions::new(actions)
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

/// Whether `text` (lower case) mentions `label` as a whole word or phrase (plural `s` allowed).
fn mentions(text: &str, label: &str) -> bool {
    let label = label.to_lowercase();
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

/// A direction relative to the agent's heading, as a word (8 sectors).
pub fn direction_word(relative_rad: f64) -> &'static str {
    let deg = wrap_deg(relative_rad.to_degrees());
    const WORDS: [&str; 8] =
        ["ahead", "ahead-right", "right", "back-right", "behind", "back-left", "left", "ahead-left"];
    let sector = (((deg + 22.5).rem_euclid(360.0)) / 45.0).floor() as usize % 8;
    WORDS[sector]
}

/// The messages of one call.
pub fn messages(
    input: &PlannerInput,
    instruction: &str,
    options: &AnswerOptions,
    config: &LlmPlannerConfig,
) -> Vec<ChatMessage> {
    vec![ChatMessage::system(SYSTEM_PROMPT), ChatMessage::user(user_text(input, instruction, options, config))]
}

fn user_text(input: &PlannerInput, instruction: &str, options: &AnswerOptions, config: &LlmPlannerConfig) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "Instruction: {}", instruction.trim());
    // History: earlier time nodes only (the current one is "Visible now").
    let earlier: Vec<_> = input.graph.nodes().iter().filter(|n| n.t < input.t).collect();
    if !earlier.is_empty() {
        let shown = &earlier[earlier.len().saturating_sub(config.max_graph_nodes)..];
        let _ = write!(s, "Seen before:");
        if shown.len() < earlier.len() {
            let _ = write!(s, " ({} older steps)", earlier.len() - shown.len());
        }
        s.push('\n');
        for n in shown {
            let names: Vec<&str> = n.names.iter().map(String::as_str).take(config.max_names_per_node).collect();
            let names = if names.is_empty() { "nothing".to_string() } else { names.join(", ") };
            let _ = writeln!(s, "t{}: {names}", n.t);
        }
    }
    let now: BTreeSet<&str> = input.detections.iter().map(|d| d.label.as_str()).collect();
    let now: Vec<&str> = now.into_iter().collect();
    let _ = writeln!(
        s,
        "Step {}. Visible now: {}",
        input.t,
        if now.is_empty() { "nothing".into() } else { now.join(", ") }
    );
    let _ = writeln!(s, "Options:");
    for (action, text) in options.actions().iter().zip(options.texts()) {
        match action {
            OptionAction::Move { candidate, .. } => {
                let Some(c) = input.candidates.get(*candidate) else { continue };
                let dir = direction_word(c.heading_rad - input.heading_rad);
                let (_, hops) = move_target(c, config.max_move_hops);
                let _ = write!(s, "{text}: {dir}, {hops} hop{}", if hops == 1 { "" } else { "s" });
                // Stairs: R2R instructions say "up" and "down"; a rise under half a metre is flat.
                if c.rise_m > 0.5 {
                    s.push_str(", up");
                } else if c.rise_m < -0.5 {
                    s.push_str(", down");
                }
                let objs: Vec<&str> =
                    c.objects.iter().map(String::as_str).take(config.max_objects_per_candidate).collect();
                if !objs.is_empty() {
                    let _ = write!(s, ", {}", objs.join(", "));
                }
                if input.visited.iter().any(|v| v == &c.viewpoint) {
                    s.push_str(", visited");
                }
                s.push('\n');
            }
            _ => {
                let _ = writeln!(s, "{text}");
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Point3, Vector3};
    use vlnbound_core::modules::PlanReason;
    use vlnbound_core::{Candidate, Detection, OrientedBox, TemporalObjectGraph};

    fn det(label: &str) -> Detection {
        Detection {
            object_id: None,
            label: label.into(),
            score: 1.0,
            bbox: OrientedBox::axis_aligned(Point3::origin(), Vector3::new(1.0, 1.0, 1.0)),
            achieved_iou: None,
        }
    }

    pub(crate) fn sample_input() -> PlannerInput {
        let mut graph = TemporalObjectGraph::new();
        graph.push("vp0", ["bed", "lamp"]);
        graph.push("vp1", ["door", "table"]);
        graph.push("vp2", ["door", "sofa", "table"]);
        PlannerInput {
            t: 2,
            viewpoint: "vp2".into(),
            heading_rad: 0.0,
            graph,
            detections: vec![det("table"), det("door"), det("sofa"), det("table")],
            candidates: vec![
                Candidate {
                    viewpoint: "vp1".into(),
                    heading_rad: std::f64::consts::PI,
                    distance_m: 2.04,
                    rise_m: 0.0,
                    objects: vec!["table".into()],
                    further: vec![],
                },
                Candidate {
                    viewpoint: "vp3".into(),
                    heading_rad: 0.5,
                    distance_m: 1.5,
                    rise_m: 1.2,
                    objects: vec!["sofa".into(), "door".into()],
                    further: vec!["vp5".into(), "vp6".into(), "vp7".into()],
                },
            ],
            visited: vec!["vp0".into(), "vp1".into(), "vp2".into()],
            reason: PlanReason::SubgoalDone,
        }
    }

    #[test]
    fn directions_are_relative_and_clockwise() {
        assert_eq!(direction_word(0.0), "ahead");
        assert_eq!(direction_word(90f64.to_radians()), "right");
        assert_eq!(direction_word(-90f64.to_radians()), "left");
        assert_eq!(direction_word(180f64.to_radians()), "behind");
        assert_eq!(direction_word(-179f64.to_radians()), "behind");
        assert_eq!(direction_word(40f64.to_radians()), "ahead-right");
        assert_eq!(direction_word((360f64 - 30.0).to_radians()), "ahead-left");
    }

    #[test]
    fn options_offer_candidates_box_skills_and_stop() {
        let input = sample_input();
        let cfg = LlmPlannerConfig::default();
        let o = options_for(&input, "Walk past the sofa and stop at the table.", &cfg);
        // Mentioned labels first (sofa, table), then door; door gets Through as well.
        assert_eq!(
            o.texts(),
            [
                "go 0",
                "go 1",
                "approach sofa",
                "approach table",
                "through door",
                "approach door",
                "stop at sofa",
                "stop at table",
                "stop"
            ]
        );
        let few = LlmPlannerConfig { max_box_targets: 1, ..cfg };
        let o = options_for(&input, "Go to the table.", &few);
        assert_eq!(o.texts(), ["go 0", "go 1", "approach table", "stop at table", "stop"]);
    }

    #[test]
    fn go_leads_as_far_as_max_move_hops_and_stop_waits_for_the_first_move() {
        let input = sample_input();
        assert_eq!(move_target(&input.candidates[0], 3), ("vp1", 1));
        assert_eq!(move_target(&input.candidates[1], 3), ("vp6", 3));
        assert_eq!(move_target(&input.candidates[1], 8), ("vp7", 4));
        assert_eq!(move_target(&input.candidates[1], 1), ("vp3", 1));
        let cfg = LlmPlannerConfig::default();
        let target =
            |max| match crate::planner::to_decision(&OptionAction::Move { label: 0, candidate: 1 }, &input, max) {
                vlnbound_core::Decision::Go(sg) => sg.target_viewpoint,
                d => panic!("{d:?}"),
            };
        assert_eq!(target(cfg.max_move_hops).as_deref(), Some("vp6"));
        assert_eq!(target(1).as_deref(), Some("vp3"));
        // At t = 0 there is no plain stop unless configured, or unless nothing else is offered.
        let mut first = sample_input();
        first.t = 0;
        assert!(!options_for(&first, "x", &cfg).texts().contains(&"stop".to_string()));
        let allow = LlmPlannerConfig { stop_at_start: true, ..cfg.clone() };
        assert!(options_for(&first, "x", &allow).texts().contains(&"stop".to_string()));
        first.candidates.clear();
        first.detections.clear();
        assert_eq!(options_for(&first, "x", &cfg).texts(), ["stop"]);
    }

    #[test]
    fn mentions_are_whole_words() {
        assert!(mentions("walk past the tables", "table"));
        assert!(mentions("stop at the door.", "door"));
        assert!(!mentions("go through the doorway", "door"));
        assert!(!mentions("the bedroom", "bed"));
        assert!(mentions("the bed", "bed"));
    }

    #[test]
    fn prompt_holds_history_now_and_options() {
        let input = sample_input();
        let cfg = LlmPlannerConfig::default();
        let instr = "Walk past the sofa and stop at the table.";
        let o = options_for(&input, instr, &cfg);
        let msgs = messages(&input, instr, &o, &cfg);
        assert_eq!(msgs.len(), 2);
        let u = &msgs[1].content;
        assert!(u.starts_with("Instruction: Walk past the sofa"), "{u}");
        assert!(u.contains("t0: bed, lamp\nt1: door, table\n"), "{u}");
        assert!(!u.contains("t2:"), "the current node is shown as 'Visible now': {u}");
        assert!(u.contains("Step 2. Visible now: door, sofa, table\n"), "{u}");
        // Unvisited directions first. Three viewpoints further that way; `max_move_hops` = 3
        // lets one go cover three hops.
        assert!(
            u.contains("Options:\ngo 0: ahead-right, 3 hops, up, sofa, door\ngo 1: behind, 1 hop, table, visited\n"),
            "{u}"
        );
        assert!(u.ends_with("stop at table\nstop\n"), "{u}");
        // A rough size check: a few hundred characters, not thousands.
        assert!(u.len() < 700, "{} chars", u.len());
    }

    #[test]
    fn long_histories_are_cut() {
        let mut input = sample_input();
        let mut g = TemporalObjectGraph::new();
        for i in 0..10 {
            g.push(format!("v{i}"), ["chair", "lamp", "rug", "plant", "tv", "shelf", "window", "picture"]);
        }
        input.graph = g;
        input.t = 9;
        let cfg = LlmPlannerConfig::default();
        let o = options_for(&input, "x", &cfg);
        let u = &messages(&input, "x", &o, &cfg)[1].content;
        assert!(u.contains("Seen before: (5 older steps)\nt5: "), "{u}");
        assert!(u.contains("t8: chair, lamp, picture, plant, rug, shelf\n"), "{u}");
    }
}
