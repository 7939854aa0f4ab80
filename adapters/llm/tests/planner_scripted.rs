//! The `llm` planner against a scripted server: decisions, re-ask and fallback, token
//! accounting, the cache and the API key.

mod support;

use support::{Reply, ScriptedServer, context, files_under, planner_input, temp_dir};
use vlnbound_core::{Decision, Planner, Skill};
use vlnbound_llm::{ConstraintMode, LlmConfig, LlmPlanner, LlmPlannerConfig, StopPolicy};

fn planner(server: &ScriptedServer, f: impl FnOnce(&mut LlmConfig)) -> LlmPlanner {
    let mut client = LlmConfig {
        base_url: server.base_url.clone(),
        model: "scripted".into(),
        timeout_s: 2.0,
        max_retries: 1,
        backoff_initial_s: 0.01,
        backoff_max_s: 0.02,
        ..LlmConfig::default()
    };
    f(&mut client);
    // Every option offered at every call (the `offered` policy), so each kind of answer maps,
    // as JSON; the cued stop path and bare answers are tests/stop_scripted.rs.
    let cfg = LlmPlannerConfig {
        client,
        stop_policy: StopPolicy::Offered,
        bare_answers: false,
        offer_visited: true,
        ..LlmPlannerConfig::default()
    };
    let mut p = LlmPlanner::new(cfg).unwrap();
    p.reset(&context()).unwrap();
    p
}

#[test]
fn a_valid_answer_maps_to_the_decision_and_counts_tokens() {
    // Directions are listed unvisited first, straight ahead first: `go 0` is vp3 (0.1 rad
    // off the heading), `go 1` vp4, `go 2` the visited vp1.
    let server = ScriptedServer::start(vec![
        Reply::choice("go 0"),
        Reply::choice("through door"),
        Reply::choice("stop at table"),
        Reply::choice("stop"),
    ]);
    let mut p = planner(&server, |_| {});
    let input = planner_input();
    let out = p.plan(&input).unwrap();
    match &out.decision {
        Decision::Go(sg) => {
            assert_eq!(sg.skill, Skill::MoveTo);
            assert_eq!(sg.target_viewpoint.as_deref(), Some("vp3"));
            assert!(!sg.stop_after);
        }
        d => panic!("{d:?}"),
    }
    assert_eq!((out.usage.llm_calls, out.usage.prompt_tokens, out.usage.completion_tokens), (1, 100, 8));
    assert!(!out.usage.fallback);
    let Decision::Go(sg) = p.plan(&input).unwrap().decision else { panic!() };
    assert_eq!((sg.skill, sg.target_label.as_deref(), sg.stop_after), (Skill::Through, Some("door"), false));
    let Decision::Go(sg) = p.plan(&input).unwrap().decision else { panic!() };
    assert_eq!((sg.skill, sg.target_label.as_deref(), sg.stop_after), (Skill::Approach, Some("table"), true));
    assert_eq!(p.plan(&input).unwrap().decision, Decision::Stop);
    let e = p.episode_usage();
    assert_eq!((e.plans, e.llm_calls, e.prompt_tokens, e.completion_tokens, e.fallbacks), (4, 4, 400, 32, 0));
    // The schema offered exactly the options of the prompt.
    let body = &server.received()[0].body;
    let options = body["response_format"]["json_schema"]["schema"]["properties"]["choice"]["enum"].clone();
    let prompt = body["messages"][1]["content"].as_str().unwrap().to_string();
    for o in options.as_array().unwrap() {
        assert!(prompt.contains(o.as_str().unwrap()), "option {o} not in the prompt:\n{prompt}");
    }
    assert_eq!(options[0], "go 0");
    assert_eq!(options.as_array().unwrap().last().unwrap(), "stop");
    p.reset(&context()).unwrap();
    assert_eq!(p.episode_usage().plans, 0, "reset clears the episode totals");
}

#[test]
fn a_malformed_answer_is_reasked_once() {
    let server = ScriptedServer::start(vec![Reply::answer("I think go 1", 90, 5), Reply::choice("go 1")]);
    let mut p = planner(&server, |_| {});
    let out = p.plan(&planner_input()).unwrap();
    let Decision::Go(sg) = out.decision else { panic!() };
    assert_eq!(sg.target_viewpoint.as_deref(), Some("vp4"));
    assert!(!out.usage.fallback);
    assert_eq!((out.usage.llm_calls, out.usage.prompt_tokens, out.usage.completion_tokens), (2, 190, 13));
    let received = server.received();
    assert_eq!(received.len(), 2);
    let msgs = received[1].body["messages"].as_array().unwrap();
    assert_eq!(msgs.len(), 4, "original two messages + the bad answer + the correction");
    assert_eq!(msgs[2]["role"], "assistant");
    assert_eq!(msgs[2]["content"], "I think go 1");
    assert!(msgs[3]["content"].as_str().unwrap().contains("not a valid answer"));
    assert_eq!(p.episode_usage().reasks, 1);
    assert!(p.fallbacks().is_empty());
}

#[test]
fn two_malformed_answers_give_a_logged_flagged_fallback() {
    let server =
        ScriptedServer::start(vec![Reply::answer("{\"choice\": \"fly\"}", 90, 5), Reply::answer("stop", 95, 1)]);
    let mut p = planner(&server, |_| {});
    let input = planner_input();
    let out = p.plan(&input).unwrap();
    assert!(out.usage.fallback);
    assert_eq!(out.usage.llm_calls, 2);
    // Fallback: the unvisited candidate closest to straight ahead (heading 0.3): vp3 at 0.4.
    let Decision::Go(sg) = &out.decision else { panic!() };
    assert_eq!((sg.skill, sg.target_viewpoint.as_deref()), (Skill::MoveTo, Some("vp3")));
    assert_eq!(server.request_count(), 2, "re-asked once, not more");
    let log = p.fallbacks();
    assert_eq!(log.len(), 1);
    assert_eq!(log[0].instr_id, "synthetic_0");
    assert_eq!(log[0].t, 2);
    assert_eq!(log[0].answers, vec!["{\"choice\": \"fly\"}".to_string(), "stop".to_string()]);
    assert!(log[0].errors[0].contains("not an offered option"), "{:?}", log[0].errors);
    assert!(log[0].errors[1].contains("not JSON"), "{:?}", log[0].errors);
    assert_eq!(log[0].decision, out.decision);
    assert_eq!(p.episode_usage().fallbacks, 1);
}

#[test]
fn transport_failure_is_an_error_not_a_fallback() {
    let server = ScriptedServer::start(vec![Reply::status(500, "down"), Reply::status(500, "down")]);
    let mut p = planner(&server, |_| {});
    let e = p.plan(&planner_input()).unwrap_err();
    assert!(e.message.contains("gave up after 2 attempts"), "{}", e.message);
    assert!(p.fallbacks().is_empty());
}

#[test]
fn grammar_mode_sends_a_gbnf_grammar() {
    let server = ScriptedServer::start(vec![Reply::choice("stop")]);
    let mut p = planner(&server, |c| c.constraint = ConstraintMode::Grammar);
    assert_eq!(p.plan(&planner_input()).unwrap().decision, Decision::Stop);
    let body = &server.received()[0].body;
    assert!(body.get("response_format").is_none());
    let g = body["grammar"].as_str().unwrap();
    assert!(g.starts_with("root ::= "), "{g}");
    assert!(g.contains(r#""\"go 2\"""#) && g.contains(r#""\"through door\"""#), "{g}");
}

#[test]
fn a_rerun_hits_the_cache_with_zero_requests_and_the_key_never_lands_on_disk() {
    const VAR: &str = "VLNBOUND_TEST_LLM_KEY_H5";
    const SECRET: &str = "sk-test-7f3a9c-very-secret";
    // SAFETY: this variable is used by this test only; no other thread reads it.
    unsafe { std::env::set_var(VAR, SECRET) };
    let cache = temp_dir("cache-rerun");
    let script = vec![Reply::choice("go 1"), Reply::answer("nonsense", 80, 3), Reply::choice("approach sofa")];
    let inputs = {
        let mut second = planner_input();
        second.t = 3;
        second.visited.push("vp3".into());
        vec![planner_input(), second]
    };
    let run = |server: &ScriptedServer| {
        let mut p = planner(server, |c| {
            c.api_key_env = Some(VAR.into());
            c.cache_dir = Some(cache.clone());
        });
        let outs: Vec<_> = inputs.iter().map(|i| p.plan(i).unwrap()).collect();
        (outs, p.episode_usage(), format!("{p:?}"))
    };
    let first = ScriptedServer::start(script);
    let (outs1, usage1, debug1) = run(&first);
    assert_eq!(first.request_count(), 3, "one answer, then a malformed one and its re-ask");
    assert_eq!(first.received()[0].header("authorization"), Some(format!("Bearer {SECRET}").as_str()));
    assert_eq!((usage1.llm_calls, usage1.cache_hits, usage1.reasks), (3, 0, 1));
    assert_eq!(usage1.prompt_tokens, 100 + 80 + 100);

    let second = ScriptedServer::start(vec![]);
    let (outs2, usage2, debug2) = run(&second);
    assert_eq!(second.request_count(), 0, "a re-run sends no request");
    let decisions =
        |o: &Vec<vlnbound_core::modules::PlanOutput>| o.iter().map(|x| x.decision.clone()).collect::<Vec<_>>();
    assert_eq!(decisions(&outs1), decisions(&outs2));
    assert_eq!((usage2.llm_calls, usage2.cache_hits, usage2.prompt_tokens, usage2.completion_tokens), (0, 3, 0, 0));
    assert_eq!(usage2.reasks, 1, "the cached malformed answer is re-asked from the cache too");

    let files = files_under(&cache);
    assert_eq!(files.len(), 3, "{files:?}");
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        assert!(!text.contains(SECRET) && !text.contains("7f3a9c"), "key found in {}", f.display());
        assert!(f.extension().is_some_and(|e| e == "json"), "stray file {}", f.display());
    }
    for d in [&debug1, &debug2] {
        assert!(!d.contains(SECRET), "key in Debug output");
    }
    let _ = std::fs::remove_dir_all(&cache);
}
