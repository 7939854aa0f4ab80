//! The chat client against a scripted server: timeouts, 429 (with and without Retry-After),
//! 5xx, garbage bodies, slow answers, fatal statuses.

mod support;

use std::time::{Duration, Instant};

use support::{Reply, ScriptedServer};
use vlnbound_llm::{ChatClient, ChatMessage, LlmConfig, LlmError, OutputConstraint};

fn config(server: &ScriptedServer) -> LlmConfig {
    LlmConfig {
        base_url: server.base_url.clone(),
        model: "scripted".into(),
        timeout_s: 0.5,
        max_retries: 3,
        backoff_initial_s: 0.02,
        backoff_max_s: 0.1,
        ..LlmConfig::default()
    }
}

fn ask(client: &mut ChatClient) -> Result<vlnbound_llm::Completion, LlmError> {
    client.complete(&[ChatMessage::user("hello")], &OutputConstraint::None)
}

#[test]
fn a_timeout_is_retried() {
    let server = ScriptedServer::start(vec![
        Reply::answer("late", 1, 1).delayed(Duration::from_millis(1500)),
        Reply::answer("on time", 11, 3),
    ]);
    let mut client = ChatClient::new(config(&server)).unwrap();
    let c = ask(&mut client).unwrap();
    assert_eq!(c.content, "on time");
    assert_eq!(c.attempts, 2);
    assert_eq!((c.usage.prompt_tokens, c.usage.completion_tokens), (11, 3));
    let s = client.stats();
    assert_eq!((s.requests, s.retries, s.timeouts, s.answered), (2, 1, 1, 1));
    assert_eq!(server.request_count(), 2);
}

#[test]
fn a_slow_answer_within_the_timeout_is_not_retried() {
    let server = ScriptedServer::start(vec![Reply::answer("slow", 5, 2).delayed(Duration::from_millis(250))]);
    let mut client = ChatClient::new(LlmConfig { timeout_s: 3.0, ..config(&server) }).unwrap();
    let c = ask(&mut client).unwrap();
    assert_eq!(c.content, "slow");
    assert!(c.latency >= Duration::from_millis(250), "{:?}", c.latency);
    let s = client.stats();
    assert_eq!((s.requests, s.retries, s.timeouts), (1, 0, 0));
}

#[test]
fn retry_after_is_honoured() {
    let server =
        ScriptedServer::start(vec![Reply::status(429, "{}").header("Retry-After", "1"), Reply::answer("ok", 1, 1)]);
    let mut client = ChatClient::new(config(&server)).unwrap();
    let start = Instant::now();
    let c = ask(&mut client).unwrap();
    assert_eq!(c.content, "ok");
    // The backoff alone would have waited at most 0.1 s.
    assert!(start.elapsed() >= Duration::from_secs(1), "{:?}", start.elapsed());
    let s = client.stats();
    assert_eq!((s.status_429, s.retries), (1, 1));
    assert!((s.backoff_s - 1.0).abs() < 1e-9, "{}", s.backoff_s);
}

#[test]
fn a_429_without_retry_after_backs_off_exponentially() {
    let server = ScriptedServer::start(vec![
        Reply::status(429, "slow down"),
        Reply::status(429, "slow down"),
        Reply::answer("ok", 1, 1),
    ]);
    let mut client =
        ChatClient::new(LlmConfig { backoff_initial_s: 0.05, backoff_max_s: 1.0, ..config(&server) }).unwrap();
    assert_eq!(ask(&mut client).unwrap().content, "ok");
    let s = client.stats();
    assert_eq!((s.status_429, s.retries, s.requests), (2, 2, 3));
    // Delays 0.05 * [0.5, 1] and 0.1 * [0.5, 1].
    assert!(s.backoff_s >= 0.075 - 1e-9 && s.backoff_s <= 0.15 + 1e-9, "{}", s.backoff_s);
}

#[test]
fn server_errors_are_retried_until_max_retries() {
    let server = ScriptedServer::start(vec![Reply::status(500, "boom"); 5]);
    let mut client = ChatClient::new(LlmConfig { max_retries: 2, ..config(&server) }).unwrap();
    match ask(&mut client) {
        Err(LlmError::RetriesExhausted { attempts, last, .. }) => {
            assert_eq!(attempts, 3);
            assert!(last.contains("500"), "{last}");
        }
        other => panic!("expected RetriesExhausted, got {other:?}"),
    }
    assert_eq!(server.request_count(), 3);
    let s = client.stats();
    assert_eq!((s.status_5xx, s.retries, s.answered), (3, 2, 0));
}

#[test]
fn a_503_then_success() {
    let server = ScriptedServer::start(vec![Reply::status(503, "loading model"), Reply::answer("ok", 2, 2)]);
    let mut client = ChatClient::new(config(&server)).unwrap();
    assert_eq!(ask(&mut client).unwrap().attempts, 2);
    assert_eq!(client.stats().status_5xx, 1);
}

#[test]
fn a_garbage_body_is_retried() {
    let server = ScriptedServer::start(vec![
        Reply::status(200, "<html>proxy error</html>"),
        Reply::status(200, r#"{"choices": []}"#),
        Reply::answer("ok", 3, 1),
    ]);
    let mut client = ChatClient::new(config(&server)).unwrap();
    let c = ask(&mut client).unwrap();
    assert_eq!((c.content.as_str(), c.attempts), ("ok", 3));
    assert_eq!(client.stats().bad_bodies, 2);
}

#[test]
fn a_client_error_fails_at_once() {
    let server =
        ScriptedServer::start(vec![Reply::status(400, r#"{"error": "bad grammar"}"#), Reply::answer("never", 1, 1)]);
    let mut client = ChatClient::new(config(&server)).unwrap();
    match ask(&mut client) {
        Err(LlmError::Status { status, body, .. }) => {
            assert_eq!(status, 400);
            assert!(body.contains("bad grammar"));
        }
        other => panic!("expected Status, got {other:?}"),
    }
    assert_eq!(server.request_count(), 1);
    assert_eq!(client.stats().retries, 0);
}

#[test]
fn a_dead_endpoint_exhausts_retries_with_connection_errors() {
    // Bind and drop: nothing listens on that port now.
    let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    let cfg = LlmConfig {
        base_url: format!("http://127.0.0.1:{port}/v1"),
        max_retries: 1,
        backoff_initial_s: 0.01,
        ..LlmConfig::default()
    };
    let mut client = ChatClient::new(cfg).unwrap();
    assert!(matches!(ask(&mut client), Err(LlmError::RetriesExhausted { attempts: 2, .. })));
    assert_eq!(client.stats().connection_errors, 2);
}

#[test]
fn the_request_is_openai_shaped() {
    let server = ScriptedServer::start(vec![Reply::answer("ok", 1, 1)]);
    let mut client =
        ChatClient::new(LlmConfig { temperature: 0.2, max_tokens: 17, seed: Some(5), ..config(&server) }).unwrap();
    let schema = serde_json::json!({"type": "object"});
    client
        .complete(
            &[ChatMessage::system("s"), ChatMessage::user("u")],
            &OutputConstraint::JsonSchema { name: "decision".into(), schema: schema.clone() },
        )
        .unwrap();
    let r = &server.received()[0];
    assert_eq!(r.path, "/v1/chat/completions");
    assert!(r.header("authorization").is_none(), "no key configured, no header");
    assert_eq!(r.body["model"], "scripted");
    assert_eq!(r.body["messages"][1]["content"], "u");
    assert_eq!(r.body["temperature"], 0.2);
    assert_eq!(r.body["max_tokens"], 17);
    assert_eq!(r.body["seed"], 5);
    assert_eq!(r.body["response_format"]["json_schema"]["schema"], schema);
}

#[test]
fn a_missing_key_variable_is_named() {
    let cfg = LlmConfig { api_key_env: Some("VLNBOUND_TEST_UNSET_KEY_VAR_H5".into()), ..LlmConfig::default() };
    let e = ChatClient::new(cfg).unwrap_err();
    assert!(e.to_string().contains("VLNBOUND_TEST_UNSET_KEY_VAR_H5"), "{e}");
}

#[test]
fn an_error_body_echoing_the_api_key_is_redacted() {
    const VAR: &str = "VLNBOUND_TEST_LLM_KEY_ECHO";
    const SECRET: &str = "sk-echo-5d1e-do-not-store";
    // SAFETY: this variable is used by this test only; no other thread reads it.
    unsafe { std::env::set_var(VAR, SECRET) };
    let echo = format!(r#"{{"error": "invalid key Bearer {SECRET}"}}"#);
    // A 401 that quotes the key, and a 5xx that does too (retried, then exhausted).
    let server = ScriptedServer::start(vec![Reply::status(401, &echo)]);
    let mut client = ChatClient::new(LlmConfig { api_key_env: Some(VAR.into()), ..config(&server) }).unwrap();
    let e = ask(&mut client).unwrap_err();
    let (shown, debug) = (e.to_string(), format!("{e:?}"));
    assert!(shown.contains("401") && shown.contains("<redacted>"), "{shown}");
    assert!(!shown.contains(SECRET) && !debug.contains(SECRET), "{shown} / {debug}");
    let server = ScriptedServer::start(vec![Reply::status(503, &echo), Reply::status(200, &echo)]);
    let mut client =
        ChatClient::new(LlmConfig { api_key_env: Some(VAR.into()), max_retries: 1, ..config(&server) }).unwrap();
    let e = ask(&mut client).unwrap_err();
    assert!(!e.to_string().contains(SECRET) && !format!("{e:?}").contains(SECRET), "{e}");
}
