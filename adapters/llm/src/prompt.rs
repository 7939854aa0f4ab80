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

use vlnbound_core::PlannerInput;
use vlnbound_core::heading::wrap_deg;

use crate::answer::{AnswerOptions, OptionAction};
use crate::config::LlmPlannerConfig;
use crate::progress::{Progress, StopCue};
use crate::wire::ChatMessage;

pub use crate::options::{box_targets, direction_order, move_target, options_for};

/// The system message.
pub const SYSTEM_PROMPT: &str = "You guide a robot through a house by following a navigation instruction. \
Pick the single best next option. Answer only with JSON {\"choice\": \"<option>\"}.";

/// The message that re-asks after a malformed answer.
pub const REASK_PROMPT: &str =
    "That is not a valid answer. Reply with only {\"choice\": \"<option>\"}, the option copied exactly from the list.";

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
    let system = if config.grounded { GROUNDED_SYSTEM_PROMPT } else { SYSTEM_PROMPT };
    vec![ChatMessage::system(system), ChatMessage::user(user_text(input, instruction, options, config))]
}

/// The system message of the progress prompt (shorter: every call pays for it).
pub const PROGRESS_SYSTEM_PROMPT: &str =
    "You guide a robot along an instruction. Pick the best option. Answer JSON {\"choice\": \"<option>\"}.";

/// The system message of the progress prompt with bare answers.
pub const BARE_SYSTEM_PROMPT: &str = "Guide a robot. Reply with one option.";

/// The re-ask after a malformed bare answer.
pub const REASK_BARE_PROMPT: &str = "Not valid. Reply with one option from the list, copied exactly.";

/// The system message of the grounded mode's progress prompt with bare answers (another text
/// than the default mode's, so the two modes never share a request).
pub const GROUNDED_BARE_SYSTEM_PROMPT: &str = "Guide a robot to objects it sees. Reply with one option.";

/// The system message of the grounded mode's progress prompt with JSON answers.
pub const GROUNDED_PROGRESS_SYSTEM_PROMPT: &str = "You guide a robot along an instruction, only towards objects it \
sees. Pick the best option. Answer JSON {\"choice\": \"<option>\"}.";

/// The system message of the grounded mode's full prompt.
pub const GROUNDED_SYSTEM_PROMPT: &str = "You guide a robot through a house by following a navigation instruction; \
it can only move towards objects it sees. Pick the single best next option. Answer only with JSON \
{\"choice\": \"<option>\"}.";

fn system(bare: bool, grounded: bool) -> ChatMessage {
    ChatMessage::system(match (bare, grounded) {
        (true, false) => BARE_SYSTEM_PROMPT,
        (false, false) => PROGRESS_SYSTEM_PROMPT,
        (true, true) => GROUNDED_BARE_SYSTEM_PROMPT,
        (false, true) => GROUNDED_PROGRESS_SYSTEM_PROMPT,
    })
}

/// The stop question, asked when the stop is due ([`StopCue`]): the goal clause, the moves
/// made, why the stop is due, and `yes` / `no`.
pub fn stop_question(
    input: &PlannerInput,
    progress: &Progress,
    cue: &StopCue,
    bare: bool,
    config: &LlmPlannerConfig,
) -> Vec<ChatMessage> {
    let mut s = String::new();
    if let Some(g) = progress.goal() {
        let _ = writeln!(s, "Goal: {}", g.text);
    }
    match cue {
        StopCue::GoalSeen(labels) => {
            let _ = writeln!(s, "Move {}. In sight: {}", input.t, labels.join(", "));
        }
        _ => {
            let _ = writeln!(s, "Move {} of about {}.", input.t, config.expected_moves);
        }
    }
    s.push_str("Is the robot at the goal?\nyes\nno\n");
    vec![system(bare, config.grounded), ChatMessage::user(s)]
}

/// The messages of one call with the progress prompt: the clause under way and the goal
/// clause in place of the whole instruction, the moves made, what is visible, the options.
pub fn progress_messages(
    input: &PlannerInput,
    progress: &Progress,
    options: &AnswerOptions,
    bare: bool,
    config: &LlmPlannerConfig,
) -> Vec<ChatMessage> {
    let mut s = String::new();
    let n = progress.clauses().len();
    if let Some(c) = progress.current() {
        let _ = writeln!(s, "Move {}. Now ({}/{n}): {}", input.t, progress.reached() + 1, c.text);
    }
    if let Some(g) = progress.goal().filter(|_| progress.reached() + 1 < n) {
        let _ = writeln!(s, "Goal: {}", g.text);
    }
    history(&mut s, input, config);
    let _ = writeln!(s, "See: {}", visible(input));
    option_lines(&mut s, input, options, config, false);
    vec![system(bare, config.grounded), ChatMessage::user(s)]
}

fn user_text(input: &PlannerInput, instruction: &str, options: &AnswerOptions, config: &LlmPlannerConfig) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "Instruction: {}", instruction.trim());
    history(&mut s, input, config);
    let _ = writeln!(s, "Step {}. Visible now: {}", input.t, visible(input));
    let _ = writeln!(s, "Options:");
    option_lines(&mut s, input, options, config, true);
    s
}

/// History: earlier time nodes only (the current one is what is visible now).
fn history(s: &mut String, input: &PlannerInput, config: &LlmPlannerConfig) {
    let earlier: Vec<_> = input.graph.nodes().iter().filter(|n| n.t < input.t).collect();
    if earlier.is_empty() || config.max_graph_nodes == 0 {
        return;
    }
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

/// The distinct labels detected now, alphabetical, or `nothing`.
fn visible(input: &PlannerInput) -> String {
    let now: BTreeSet<&str> = input.detections.iter().map(|d| d.label.as_str()).collect();
    if now.is_empty() { "nothing".into() } else { now.into_iter().collect::<Vec<_>>().join(", ") }
}

/// One line per option; `hops` adds the reach of a `go` (the progress prompt leaves it out:
/// three tokens a line that a small model does not use). A grounded `go` ([`OptionAction::Toward`])
/// is described by the observed objects in its direction only: its object first, then the
/// others, at most `max_objects_per_candidate`.
fn option_lines(s: &mut String, input: &PlannerInput, options: &AnswerOptions, config: &LlmPlannerConfig, hops: bool) {
    for (action, text) in options.actions().iter().zip(options.texts()) {
        match action {
            OptionAction::Toward { candidate, object, .. } => {
                let Some(c) = input.candidates.get(*candidate) else { continue };
                let mut objs: Vec<&str> = vec![object.as_str()];
                for o in c.objects.iter().map(String::as_str) {
                    if objs.len() >= config.max_objects_per_candidate.max(1) {
                        break;
                    }
                    if !o.trim().is_empty() && !objs.contains(&o) {
                        objs.push(o);
                    }
                }
                let _ = writeln!(s, "{text}: {}", objs.join(", "));
            }
            OptionAction::Move { candidate, .. } => {
                let Some(c) = input.candidates.get(*candidate) else { continue };
                let dir = direction_word(c.heading_rad - input.heading_rad);
                let _ = write!(s, "{text}: {dir}");
                if hops {
                    let (_, n) = move_target(c, config.max_move_hops);
                    let _ = write!(s, ", {n} hop{}", if n == 1 { "" } else { "s" });
                }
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
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::options::mentions;
    use nalgebra::{Point3, Vector3};
    use vlnbound_core::modules::PlanReason;
    use vlnbound_core::{Candidate, Detection, OrientedBox, TemporalObjectGraph};

    pub(crate) fn det(label: &str) -> Detection {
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
        let cfg = LlmPlannerConfig { max_graph_nodes: 4, max_objects_per_candidate: 3, ..LlmPlannerConfig::default() };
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
    fn the_progress_prompt_is_short_and_says_where_the_agent_is() {
        let input = sample_input();
        let cfg = LlmPlannerConfig::default();
        let instr = "Walk past the sofa and turn left. Stop at the table.";
        let mut p = Progress::new(instr);
        p.update(&input, cfg.expected_moves);
        let o = crate::options::options_with_cue(&input, instr, &cfg, &StopCue::None, p.current());
        let msgs = progress_messages(&input, &p, &o, true, &cfg);
        assert_eq!(msgs[0].content, BARE_SYSTEM_PROMPT);
        let u = &msgs[1].content;
        // The table in sight: the goal clause is under way (no separate goal line); the
        // visited direction is left out.
        assert_eq!(
            u,
            "Move 2. Now (3/3): stop at the table\nSee: door, sofa, table\n\
             go 0: ahead-right, up, sofa, door\napproach sofa\napproach table\nthrough door\napproach door\n"
        );
        let q = stop_question(&input, &p, &StopCue::Budget, true, &cfg);
        assert_eq!(q[1].content, "Goal: stop at the table\nMove 2 of about 5.\nIs the robot at the goal?\nyes\nno\n");
    }

    #[test]
    fn the_grounded_prompt_describes_directions_by_their_objects_only() {
        let input = sample_input();
        let cfg = LlmPlannerConfig { grounded: true, ..LlmPlannerConfig::default() };
        let instr = "Walk past the sofa and turn left. Stop at the table.";
        let mut p = Progress::new(instr);
        p.update(&input, cfg.expected_moves);
        let o = crate::options::grounded_options(&input, instr, &cfg, &StopCue::None, p.current(), p.goal());
        let msgs = progress_messages(&input, &p, &o, true, &cfg);
        assert_eq!(msgs[0].content, GROUNDED_BARE_SYSTEM_PROMPT);
        // The default mode's line is `go 0: ahead-right, up, sofa, door`.
        assert_eq!(
            msgs[1].content,
            "Move 2. Now (3/3): stop at the table\nSee: door, sofa, table\n\
             go 0: sofa, door\napproach sofa\napproach table\nthrough door\napproach door\n"
        );
        let full = messages(&input, instr, &o, &LlmPlannerConfig { max_graph_nodes: 4, ..cfg.clone() });
        assert_eq!(full[0].content, GROUNDED_SYSTEM_PROMPT);
        let u = &full[1].content;
        assert!(u.contains("Options:\ngo 0: sofa, door\napproach sofa\n"), "{u}");
        for word in ["ahead", "right", "behind", "hop", "up", "visited"] {
            assert!(!u.lines().any(|l| l.starts_with("go ") && l.contains(word)), "{word} in {u}");
        }
        let q = stop_question(&input, &p, &StopCue::Budget, true, &cfg);
        assert_eq!(q[0].content, GROUNDED_BARE_SYSTEM_PROMPT);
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
        let cfg = LlmPlannerConfig { max_graph_nodes: 4, ..LlmPlannerConfig::default() };
        let o = options_for(&input, "x", &cfg);
        let u = &messages(&input, "x", &o, &cfg)[1].content;
        assert!(u.contains("Seen before: (5 older steps)\nt5: "), "{u}");
        assert!(u.contains("t8: chair, lamp, picture, plant, rug, shelf\n"), "{u}");
    }
}
