//! The stop path of the `llm` planner against a scripted server: stop is offered when it is
//! due and first, a `stop` answer ends the episode at once, `stop at <landmark>` walks to the
//! landmark (Approach) and ends the episode there, and `max_moves` stops without a call.

mod support;

use support::episode::{first_val_unseen, run_ideal};
use support::{Reply, ScriptedServer, context, planner_input};
use vlnbound_agent::episode::StopBy;
use vlnbound_agent::planner::{RandomWalkConfig, RandomWalkPlanner};
use vlnbound_agent::{EpisodeOutcome, LoopConfig, Scene};
use vlnbound_core::metrics::validate_trajectory;
use vlnbound_core::{Decision, EpisodeContext, Planner, Skill};
use vlnbound_llm::{LlmConfig, LlmPlanner, LlmPlannerConfig};

fn config(server: &ScriptedServer) -> LlmPlannerConfig {
    let client = LlmConfig {
        base_url: server.base_url.clone(),
        model: "scripted".into(),
        timeout_s: 2.0,
        max_retries: 0,
        ..LlmConfig::default()
    };
    // The goal landmark counts from the second move (planner_input is at t = 2).
    LlmPlannerConfig { client, goal_min_moves: 2, ..LlmPlannerConfig::default() }
}

fn choices(server: &ScriptedServer, i: usize) -> Vec<String> {
    let body = &server.received()[i].body;
    body["response_format"]["json_schema"]["schema"]["properties"]["choice"]["enum"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect()
}

#[test]
fn the_stop_question_is_asked_when_due_and_a_yes_is_obeyed_at_once() {
    // t = 2, the table of "stop next to the table" in sight: the question comes first.
    let server = ScriptedServer::start(vec![Reply::choice("yes"), Reply::choice("yes")]);
    let mut p = LlmPlanner::new(config(&server)).unwrap();
    p.reset(&context()).unwrap();
    let Decision::Go(sg) = p.plan(&planner_input()).unwrap().decision else { panic!("not a subgoal") };
    assert_eq!((sg.skill, sg.target_label.as_deref(), sg.stop_after), (Skill::Approach, Some("table"), true));
    assert_eq!(choices(&server, 0), ["yes", "no"]);
    let q = server.received()[0].body["messages"][1]["content"].as_str().unwrap().to_string();
    assert!(q.contains("In sight: table"), "{q}");
    // The move budget used up, no goal landmark in sight: `yes` is a plain stop.
    let mut input = planner_input();
    input.t = LlmPlannerConfig::default().expected_moves;
    input.detections.retain(|d| d.label != "table");
    assert_eq!(p.plan(&input).unwrap().decision, Decision::Stop);
    assert_eq!(server.request_count(), 2, "a yes is obeyed without another call");
    // Without the question the stop options lead the list of moves.
    let server = ScriptedServer::start(vec![Reply::choice("stop at table")]);
    let mut p = LlmPlanner::new(LlmPlannerConfig { stop_question: false, ..config(&server) }).unwrap();
    p.reset(&context()).unwrap();
    let Decision::Go(sg) = p.plan(&planner_input()).unwrap().decision else { panic!("not a subgoal") };
    assert!(sg.stop_after);
    assert_eq!(choices(&server, 0)[..2], ["stop at table", "go 0"]);
    assert!(!choices(&server, 0).contains(&"stop".to_string()), "plain stop waits for the move budget");
    // Before the first move nothing offers stop.
    let mut first = planner_input();
    first.t = 0;
    let server = ScriptedServer::start(vec![Reply::choice("go 0")]);
    let mut p = LlmPlanner::new(config(&server)).unwrap();
    p.reset(&context()).unwrap();
    p.plan(&first).unwrap();
    assert!(choices(&server, 0).iter().all(|c| !c.starts_with("stop")), "{:?}", choices(&server, 0));
    // At max_moves the planner stops without asking.
    let mut last = planner_input();
    last.t = LlmPlannerConfig::default().max_moves;
    assert_eq!(p.plan(&last).unwrap().decision, Decision::Stop);
    assert_eq!(server.request_count(), 1);
    assert_eq!(p.episode_usage().llm_calls, 1);
}

#[test]
fn grammar_mode_asks_for_bare_answers() {
    // The default with a grammar: the answer is the option text alone (about 4 tokens, not 11).
    let server = ScriptedServer::start(vec![Reply::answer("yes", 60, 2), Reply::answer(" go 1\n", 90, 3)]);
    let mut cfg = config(&server);
    cfg.client.constraint = vlnbound_llm::ConstraintMode::Grammar;
    let mut p = LlmPlanner::new(cfg.clone()).unwrap();
    p.reset(&context()).unwrap();
    let Decision::Go(sg) = p.plan(&planner_input()).unwrap().decision else { panic!() };
    assert_eq!((sg.skill, sg.target_label.as_deref(), sg.stop_after), (Skill::Approach, Some("table"), true));
    let g = server.received()[0].body["grammar"].as_str().unwrap().to_string();
    assert_eq!(g, "root ::= \"yes\" | \"no\"\n");
    let q = server.received()[0].body["messages"][1]["content"].as_str().unwrap().to_string();
    assert!(q.contains("Goal: stop next to the table\n") && q.ends_with("Is the robot at the goal?\nyes\nno\n"), "{q}");
    // `no` to the question: the moves follow, without stop options.
    let server = ScriptedServer::start(vec![Reply::answer("no", 60, 2), Reply::answer("go 1", 90, 3)]);
    cfg.client.base_url = server.base_url.clone();
    let mut p = LlmPlanner::new(cfg).unwrap();
    p.reset(&context()).unwrap();
    let Decision::Go(sg) = p.plan(&planner_input()).unwrap().decision else { panic!() };
    assert_eq!(sg.skill, Skill::MoveTo);
    let g = server.received()[1].body["grammar"].as_str().unwrap().to_string();
    assert!(g.starts_with("root ::= \"go 0\" | \"go 1\""), "{g}");
    assert!(!g.contains("stop"), "{g}");
}

/// The first synthetic val_unseen episode, its scene, and the labels seen at its start.
fn synthetic_episode() -> (EpisodeContext, Scene, Vec<String>, Vec<String>) {
    let (ctx, scene, path) = first_val_unseen();
    // A zero-step run records what the agent sees at the start.
    let mut walker = RandomWalkPlanner::new(RandomWalkConfig::default());
    let probe = LoopConfig { max_steps: 0, ..LoopConfig::default() };
    let rec = run_ideal(&ctx, &scene, &mut walker, &probe);
    let seen = rec.graph.nodes()[0].names.iter().cloned().collect();
    (ctx, scene, seen, path)
}

#[test]
fn stop_at_an_observed_goal_ends_the_episode_there() {
    let (mut ctx, scene, seen, path) = synthetic_episode();
    let label = seen.first().expect("something is visible at the start").clone();
    ctx.instruction = format!("Walk ahead and stop at the {label}.");
    let server = ScriptedServer::start(vec![Reply::choice("yes"); 4]);
    let cfg = LlmPlannerConfig { goal_min_moves: 0, ..config(&server) };
    let mut planner = LlmPlanner::new(cfg).unwrap();
    let rec = run_ideal(&ctx, &scene, &mut planner, &LoopConfig::default());
    assert_eq!(rec.outcome, EpisodeOutcome::Stopped(StopBy::Subgoal), "{:?}", rec.outcome);
    assert_eq!(server.request_count(), 1, "one decision: approach the {label}, then stop");
    assert_eq!(choices(&server, 0), ["yes", "no"]);
    assert_eq!(planner.episode_usage().fallbacks, 0);
    let graph = scene.graph();
    let reference: Vec<_> = path.iter().map(|v| graph.require(v).unwrap()).collect();
    validate_trajectory(graph, &ctx.instr_id, &reference, &rec.trajectory_nodes(graph).unwrap()).unwrap();
}

#[test]
fn a_stop_answer_ends_an_episode_at_once() {
    let (ctx, scene, _, _) = synthetic_episode();
    // Stop due from the first move on, never by a goal landmark: `go 0`, then stop, either as
    // `yes` to the question or as the `stop` option that leads the list without it.
    for (question, answer) in [(true, "yes"), (false, "stop")] {
        let server = ScriptedServer::start(vec![Reply::choice("go 0"), Reply::choice(answer)]);
        let cfg =
            LlmPlannerConfig { expected_moves: 1, goal_min_moves: 50, stop_question: question, ..config(&server) };
        let mut planner = LlmPlanner::new(cfg).unwrap();
        let rec = run_ideal(&ctx, &scene, &mut planner, &LoopConfig::default());
        assert_eq!(rec.outcome, EpisodeOutcome::Stopped(StopBy::Planner), "{:?}", rec.outcome);
        assert_eq!((server.request_count(), rec.planner_calls), (2, 2));
        assert_eq!(choices(&server, 1)[0], if question { "yes" } else { "stop" });
        let last = rec.steps.last().unwrap();
        assert_eq!(last.plans.last().map(|p| p.decision.clone()), Some(Decision::Stop), "the stop ends that step");
    }
}
