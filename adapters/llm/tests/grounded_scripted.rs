//! The `llm` planner's grounded mode (`grounded = true`, the paper's) against a scripted
//! server: with nothing observed it stops without a request; every option it offers names an
//! observed object and the grammar allows exactly those; a lone option is taken without a
//! call; its answers are cached apart from the default mode's.

mod support;

use support::episode::first_val_unseen;
use support::{Reply, ScriptedServer, context, files_under, planner_input, temp_dir};
use vlnbound_agent::episode::StopBy;
use vlnbound_agent::{EpisodeOutcome, LoopConfig, NormalizingMapper, SkillNavigator, run_episode};
use vlnbound_core::{Decision, ModuleError, Observation, Perception, PerceptionInput, Planner, Skill, Subgoal};
use vlnbound_llm::planner::GROUNDED_CACHE_NAMESPACE;
use vlnbound_llm::{ConstraintMode, LlmConfig, LlmPlanner, LlmPlannerConfig, ResponseCache};

fn config(server: &ScriptedServer, grounded: bool) -> LlmPlannerConfig {
    let client = LlmConfig {
        base_url: server.base_url.clone(),
        model: "scripted".into(),
        timeout_s: 2.0,
        max_retries: 0,
        constraint: ConstraintMode::Grammar,
        ..LlmConfig::default()
    };
    LlmPlannerConfig { client, grounded, ..LlmPlannerConfig::default() }
}

fn grammar(server: &ScriptedServer, i: usize) -> String {
    server.received()[i].body["grammar"].as_str().unwrap().to_string()
}

fn prompt(server: &ScriptedServer, i: usize) -> String {
    server.received()[i].body["messages"][1]["content"].as_str().unwrap().to_string()
}

/// Perception at rho = 0: nothing, anywhere.
struct Blind;

impl Perception for Blind {
    fn observe(&mut self, _input: &PerceptionInput) -> Result<Observation, ModuleError> {
        Ok(Observation { vocabulary: "nav".into(), detections: Vec::new() })
    }
}

#[test]
fn with_nothing_observed_the_grounded_planner_stops_without_a_request() {
    let mut input = planner_input();
    input.detections.clear();
    input.candidates.iter_mut().for_each(|c| c.objects.clear());
    let server = ScriptedServer::start(vec![Reply::answer("go 0", 80, 2)]);
    let mut p = LlmPlanner::new(config(&server, true)).unwrap();
    p.reset(&context()).unwrap();
    let out = p.plan(&input).unwrap();
    assert_eq!(out.decision, Decision::Stop);
    assert_eq!((out.usage.llm_calls, out.usage.cache_hits, out.usage.fallback), (0, 0, false));
    assert_eq!(server.request_count(), 0);
    let usage = p.episode_usage();
    assert_eq!((usage.plans, usage.llm_calls, usage.prompt_tokens), (1, 0, 0), "recorded like any decision");
    // The default mode walks on the directions alone.
    let mut d = LlmPlanner::new(config(&server, false)).unwrap();
    d.reset(&context()).unwrap();
    assert!(matches!(d.plan(&input).unwrap().decision, Decision::Go(Subgoal { skill: Skill::MoveTo, .. })));
    assert_eq!(server.request_count(), 1);
}

#[test]
fn a_blind_episode_ends_at_the_start_without_a_request() {
    let (ctx, scene, _) = first_val_unseen();
    let server = ScriptedServer::start(vec![Reply::answer("go 0", 80, 2); 40]);
    let mut planner = LlmPlanner::new(config(&server, true)).unwrap();
    let run = |planner: &mut dyn Planner| {
        run_episode(
            &ctx,
            &scene,
            &mut Blind,
            &NormalizingMapper,
            planner,
            &mut SkillNavigator::default(),
            &LoopConfig::default(),
        )
    };
    let rec = run(&mut planner);
    assert_eq!(rec.outcome, EpisodeOutcome::Stopped(StopBy::Planner), "{:?}", rec.outcome);
    assert_eq!(rec.trajectory.len(), 1, "no move without perception");
    assert_eq!((rec.planner_calls, server.request_count()), (1, 0));
    // The default mode moves on the instruction's direction words.
    let mut default = LlmPlanner::new(config(&server, false)).unwrap();
    let rec = run(&mut default);
    assert!(rec.trajectory.len() > 1, "{:?}", rec.outcome);
    assert!(server.request_count() > 0);
}

#[test]
fn offered_options_name_observed_objects_and_the_grammar_lists_only_them() {
    // t = 2 of "Walk past the sofa, go through the door and stop next to the table": the table
    // in sight moves the clause pointer to the goal clause. vp1 (picture) is visited.
    let server = ScriptedServer::start(vec![Reply::answer("go 0", 80, 2)]);
    let mut p = LlmPlanner::new(config(&server, true)).unwrap();
    p.reset(&context()).unwrap();
    let input = planner_input();
    let out = p.plan(&input).unwrap();
    // `go 0` is vp4's direction, where the table (the goal clause's) and the chair are seen.
    assert_eq!(
        out.decision,
        Decision::Go(Subgoal {
            skill: Skill::MoveTo,
            target_label: Some("table".into()),
            target_viewpoint: Some("vp4".into()),
            stop_after: false,
        })
    );
    let g = grammar(&server, 0);
    assert_eq!(
        g,
        "root ::= \"go 0\" | \"go 1\" | \"through door\" | \"approach door\" | \"approach sofa\" | \
         \"approach table\" | \"approach chair\"\n"
    );
    let u = prompt(&server, 0);
    assert_eq!(
        u,
        "Move 2. Now (3/3): stop next to the table\nSee: chair, door, sofa, table\n\
         go 0: table, chair\ngo 1: door\nthrough door\napproach door\napproach sofa\napproach table\napproach chair\n"
    );
    // Every option line names an observed object, and only observed objects.
    let seen: Vec<&str> = input.detections.iter().map(|d| d.label.as_str()).collect();
    let option_lines: Vec<&str> = u.lines().skip(2).collect();
    assert_eq!(option_lines.len(), g.matches(" | ").count() + 1, "one line per grammar alternative");
    for line in option_lines {
        let names: Vec<&str> = match line.split_once(": ") {
            Some((_, objs)) => objs.split(", ").collect(),
            None => vec![line.split_once(' ').unwrap().1],
        };
        assert!(names.iter().all(|n| seen.contains(n)), "{line}: not all observed");
    }
}

#[test]
fn a_lone_option_is_taken_without_a_call_and_a_bad_answer_falls_back_on_an_observed_object() {
    let server = ScriptedServer::start(vec![Reply::answer("left", 80, 2), Reply::answer("ahead", 80, 2)]);
    let mut p = LlmPlanner::new(config(&server, true)).unwrap();
    p.reset(&context()).unwrap();
    // Only a sofa seen, towards no neighbour: `approach sofa` is the one option.
    let mut input = planner_input();
    input.detections.retain(|d| d.label == "sofa");
    input.candidates.iter_mut().for_each(|c| c.objects.clear());
    let Decision::Go(sg) = p.plan(&input).unwrap().decision else { panic!("not a subgoal") };
    assert_eq!((sg.skill, sg.target_label.as_deref()), (Skill::Approach, Some("sofa")));
    assert_eq!(server.request_count(), 0);
    // The approach arrived without moving: asked again at the same step, it is not repeated,
    // nothing else is grounded, so the planner stops (still without a call).
    input.reason = vlnbound_core::modules::PlanReason::SubgoalDone;
    assert_eq!(p.plan(&input).unwrap().decision, Decision::Stop);
    assert_eq!(server.request_count(), 0);
    // Two malformed answers: the fallback is the first grounded option, not straight ahead.
    let out = p.plan(&planner_input()).unwrap();
    assert!(out.usage.fallback);
    assert_eq!(server.request_count(), 2);
    let Decision::Go(sg) = out.decision else { panic!("not a subgoal") };
    assert_eq!((sg.target_label.as_deref(), sg.target_viewpoint.as_deref()), (Some("table"), Some("vp4")));
}

#[test]
fn grounded_answers_are_cached_apart_from_the_default_modes() {
    let dir = temp_dir("grounded_cache");
    let server = ScriptedServer::start(vec![Reply::answer("go 0", 80, 2), Reply::answer("go 0", 80, 2)]);
    let mut runs = Vec::new();
    for grounded in [false, true] {
        let mut cfg = config(&server, grounded);
        cfg.client.cache_dir = Some(dir.clone());
        let mut p = LlmPlanner::new(cfg).unwrap();
        assert_eq!(p.cache_namespace(), grounded.then_some(GROUNDED_CACHE_NAMESPACE));
        p.reset(&context()).unwrap();
        runs.push(p.plan(&planner_input()).unwrap());
    }
    assert_eq!(server.request_count(), 2, "the grounded run did not read the default run's answer");
    assert!(runs.iter().all(|o| o.usage.cache_hits == 0));
    let received = server.received();
    let default_key = ResponseCache::key(&received[0].body);
    let grounded_key = ResponseCache::key_in(Some(GROUNDED_CACHE_NAMESPACE), &received[1].body);
    let cache = ResponseCache::new(&dir);
    assert!(cache.path_of(&default_key).is_file(), "the default mode keeps its plain keys");
    assert!(cache.path_of(&grounded_key).is_file());
    assert!(!cache.path_of(&ResponseCache::key(&received[1].body)).exists());
    assert_ne!(ResponseCache::key_in(Some(GROUNDED_CACHE_NAMESPACE), &received[0].body), default_key);
    assert_eq!(files_under(&dir).len(), 2);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn along_a_whole_episode_every_option_names_only_what_is_seen() {
    let (ctx, scene, _) = first_val_unseen();
    let server = ScriptedServer::start(vec![Reply::answer("go 0", 80, 2); 40]);
    let mut planner = LlmPlanner::new(config(&server, true)).unwrap();
    let rec = support::episode::run_ideal(&ctx, &scene, &mut planner, &LoopConfig::default());
    assert!(!rec.failed(), "{:?}", rec.outcome);
    assert!(rec.trajectory.len() > 1, "ideal perception lets it move");
    let received = server.received();
    assert!(!received.is_empty());
    let directions = ["ahead", "left", "right", "behind", "hop", " up", "down", "visited"];
    for (i, r) in received.iter().enumerate() {
        let u = r.body["messages"][1]["content"].as_str().unwrap();
        if i == 0 {
            eprintln!("first grounded prompt:\n{u}");
        }
        if u.contains("Is the robot at the goal?") {
            continue;
        }
        let seen: Vec<&str> =
            u.lines().find_map(|l| l.strip_prefix("See: ")).expect("a See line").split(", ").collect();
        let options: Vec<&str> =
            u.lines().filter(|l| ["go ", "approach ", "through "].iter().any(|p| l.starts_with(p))).collect();
        let g = r.body["grammar"].as_str().unwrap();
        assert_eq!(options.len(), g.matches(" | ").count() + 1, "request {i}: one option line per alternative: {u}");
        for line in options {
            let (text, names) = match line.split_once(": ") {
                Some((t, objs)) => (t, objs.split(", ").collect::<Vec<_>>()),
                None => (line, vec![line.split_once(' ').unwrap().1]),
            };
            assert!(g.contains(&format!("\"{text}\"")), "request {i}: `{text}` not in the grammar {g}");
            assert!(names.iter().all(|n| seen.contains(n)), "request {i}: `{line}` names what is not seen: {u}");
            assert!(!directions.iter().any(|d| line.contains(d)), "request {i}: `{line}` has a direction");
        }
    }
}
