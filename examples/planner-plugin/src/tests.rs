//! Parsing, the choice of candidates, and strict parameters.

use serde_json::json;
use vlnbound_plugin_sdk::core::modules::PlanReason;
use vlnbound_plugin_sdk::core::{Candidate, Decision, EpisodeContext, Planner, PlannerInput, TemporalObjectGraph};
use vlnbound_plugin_sdk::{ParamType, PluginInfo};

use super::*;

fn ctx(instruction: &str) -> EpisodeContext {
    EpisodeContext {
        instr_id: "1_0".into(),
        scan: "s".into(),
        instruction: instruction.into(),
        start_viewpoint: "o".into(),
        heading_rad: 0.0,
        seed: 0,
    }
}

fn cand(id: &str, heading_deg: f64, further: &[&str]) -> Candidate {
    Candidate {
        viewpoint: id.into(),
        heading_rad: heading_deg.to_radians(),
        distance_m: 2.0,
        rise_m: 0.0,
        objects: vec![],
        further: further.iter().map(|s| s.to_string()).collect(),
    }
}

/// At "o" facing `heading_deg`: north (0), east (90), south (180) and west (-90) neighbours;
/// north and east lead further.
fn input(heading_deg: f64, visited: &[&str]) -> PlannerInput {
    PlannerInput {
        t: 1,
        viewpoint: "o".into(),
        heading_rad: heading_deg.to_radians(),
        graph: TemporalObjectGraph::new(),
        detections: vec![],
        candidates: vec![
            cand("n", 0.0, &["n2", "n3", "n4"]),
            cand("e", 90.0, &["e2"]),
            cand("s", 180.0, &[]),
            cand("w", -90.0, &[]),
        ],
        visited: visited.iter().map(|s| s.to_string()).collect(),
        reason: PlanReason::SubgoalDone,
    }
}

fn target(d: &Decision) -> &str {
    match d {
        Decision::Go(sg) => sg.target_viewpoint.as_deref().unwrap_or("-"),
        Decision::Stop => "stop",
    }
}

fn planner(params: serde_json::Value) -> FollowDirections {
    FollowDirections::from_params(&params).unwrap()
}

#[test]
fn direction_words_in_order_without_locations() {
    use Direction::*;
    let d = directions(
        "Walk forward past the sofa. Turn left, then right at the door on your left. Turn around; the lamp is to the right of the bed.",
    );
    assert_eq!(d, [Straight, Left, Right, Around]);
    assert!(directions("Stop at the table.").is_empty());
}

#[test]
fn one_multi_hop_subgoal_per_word_then_straight_then_stop() {
    let mut p = planner(json!({}));
    p.reset(&ctx("Turn right and walk to the kitchen.")).unwrap();
    // Facing north: "right" is east, which leads one more hop (e2).
    let out = p.plan(&input(0.0, &["o"])).unwrap();
    assert_eq!(target(&out.decision), "e2");
    assert_eq!(out.usage, PlanUsage::default(), "an offline planner costs nothing");
    // Words used up: one subgoal straight on (facing east now: "e"), then stop.
    assert_eq!(target(&p.plan(&input(90.0, &["o"])).unwrap().decision), "e2");
    assert_eq!(target(&p.plan(&input(90.0, &["o"])).unwrap().decision), "stop");
    // `max_hops` bounds the reach: north with 2 hops goes to n2, not n4.
    let mut p = planner(json!({"max_hops": 2}));
    p.reset(&ctx("Go straight.")).unwrap();
    assert_eq!(target(&p.plan(&input(0.0, &["o"])).unwrap().decision), "n2");
    let mut p = planner(json!({"max_hops": 8}));
    p.reset(&ctx("Go straight.")).unwrap();
    assert_eq!(target(&p.plan(&input(0.0, &["o"])).unwrap().decision), "n4");
}

#[test]
fn a_word_with_no_candidate_that_way_waits_then_takes_the_closest() {
    let mut p = planner(json!({"max_turn_error_deg": 30.0, "straight_after": 0}));
    p.reset(&ctx("Turn left.")).unwrap();
    // Facing north-east (45), left is north-west: n and w are 45 degrees off it, and straight
    // on (north-east) n and e are 45 off, so nothing is within 30. The planner takes the
    // closest to the word (n: first of the tie; 3 hops: n3) and keeps the word.
    let i = input(45.0, &["o"]);
    assert_eq!(target(&p.plan(&i).unwrap().decision), "n3");
    assert_eq!(target(&p.plan(&i).unwrap().decision), "n3");
    // Kept twice: the third call spends the word on the closest, so the words are done.
    assert_eq!(target(&p.plan(&i).unwrap().decision), "n3");
    assert_eq!(target(&p.plan(&i).unwrap().decision), "stop");
}

#[test]
fn unvisited_candidates_come_first_unless_told_otherwise() {
    // Facing north, "right": e is exactly east but visited, ne (60) is 30 off and unvisited.
    let mut i = input(0.0, &["o", "e"]);
    i.candidates.push(cand("ne", 60.0, &[]));
    let mut p = planner(json!({}));
    p.reset(&ctx("Turn right.")).unwrap();
    assert_eq!(target(&p.plan(&i).unwrap().decision), "ne");
    let mut p = planner(json!({"prefer_unvisited": false}));
    p.reset(&ctx("Turn right.")).unwrap();
    assert_eq!(target(&p.plan(&i).unwrap().decision), "e2");
    // A visited candidate is still taken when it is the only one that way.
    let mut p = planner(json!({}));
    p.reset(&ctx("Turn around.")).unwrap();
    assert_eq!(target(&p.plan(&input(0.0, &["o", "s"])).unwrap().decision), "s");
}

#[test]
fn parameters_are_strict_and_documented() {
    let err = FollowDirections::from_params(&json!({"max_hop": 2})).unwrap_err();
    assert!(err.message.contains("plugin `follow-directions`") && err.message.contains("max_hop"), "{}", err.message);
    let err = FollowDirections::from_params(&json!({"max_hops": 0})).unwrap_err();
    assert!(err.message.contains("max_hops"), "{}", err.message);
    let err = FollowDirections::from_params(&json!({"max_turn_error_deg": 200.0})).unwrap_err();
    assert!(err.message.contains("max_turn_error_deg"), "{}", err.message);
    assert!(FollowDirections::from_params(&json!({"max_hops": "3"})).is_err());
    let m = FollowDirections::manifest();
    let names: Vec<&str> = m.params.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["max_hops", "max_turn_error_deg", "straight_after", "prefer_unvisited"]);
    assert_eq!(m.params[0].ty, ParamType::Integer);
    // The documented defaults are the ones used.
    assert_eq!(
        FollowDirections::from_params(&serde_json::Value::Null).unwrap().params,
        planner(json!(m.defaults())).params
    );
}

#[test]
fn plan_before_reset_is_an_error() {
    let mut p = planner(json!({}));
    assert!(p.plan(&input(0.0, &[])).unwrap_err().message.contains("before reset"));
}
