//! What goes over the wire: chat messages, the request body and the parsed answer.

use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::config::LlmConfig;

/// One chat message.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ChatMessage {
    /// `system`, `user` or `assistant`.
    pub role: String,
    /// The text.
    pub content: String,
}

impl ChatMessage {
    /// A system message.
    pub fn system(content: impl Into<String>) -> Self {
        Self { role: "system".into(), content: content.into() }
    }
    /// A user message.
    pub fn user(content: impl Into<String>) -> Self {
        Self { role: "user".into(), content: content.into() }
    }
    /// An assistant message.
    pub fn assistant(content: impl Into<String>) -> Self {
        Self { role: "assistant".into(), content: content.into() }
    }
}

/// The constraint attached to one request.
#[derive(Debug, Clone, PartialEq)]
pub enum OutputConstraint {
    /// No constraint.
    None,
    /// `response_format: {"type": "json_schema", "json_schema": {name, strict, schema}}`.
    JsonSchema {
        /// Schema name.
        name: String,
        /// The JSON schema.
        schema: Value,
    },
    /// A GBNF grammar (llama.cpp's `grammar` field).
    Grammar(String),
}

/// Token counts reported by the server's `usage`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct TokenUsage {
    /// Prompt tokens.
    pub prompt_tokens: u64,
    /// Completion tokens.
    pub completion_tokens: u64,
}

/// The request body: everything that determines the answer, and nothing else (the API key
/// travels in a header). Its canonical serialisation is also the cache key's input.
pub fn request_body(config: &LlmConfig, messages: &[ChatMessage], constraint: &OutputConstraint) -> Value {
    let mut body = json!({
        "model": config.model,
        "messages": messages,
        "temperature": config.temperature,
        "max_tokens": config.max_tokens,
        "stream": false,
    });
    if let Some(seed) = config.seed {
        body["seed"] = json!(seed);
    }
    match constraint {
        OutputConstraint::None => {}
        OutputConstraint::JsonSchema { name, schema } => {
            body["response_format"] =
                json!({"type": "json_schema", "json_schema": {"name": name, "strict": true, "schema": schema}});
        }
        OutputConstraint::Grammar(g) => body["grammar"] = json!(g),
    }
    body
}

/// The parts of a chat-completions response the client uses.
#[derive(Debug, Clone, PartialEq)]
pub struct ParsedResponse {
    /// `choices[0].message.content`.
    pub content: String,
    /// `choices[0].finish_reason`.
    pub finish_reason: Option<String>,
    /// `usage` (zeros when the server sends none).
    pub usage: TokenUsage,
}

/// Parses a response body; `Err` says what is missing.
pub fn parse_response(body: &str) -> Result<ParsedResponse, String> {
    let v: Value = serde_json::from_str(body).map_err(|e| format!("body is not JSON ({e})"))?;
    let choice = v.get("choices").and_then(|c| c.get(0)).ok_or("no choices[0] in the response")?;
    let content = choice
        .get("message")
        .and_then(|m| m.get("content"))
        .and_then(Value::as_str)
        .ok_or("no choices[0].message.content string in the response")?
        .to_string();
    let finish_reason = choice.get("finish_reason").and_then(Value::as_str).map(String::from);
    let u = v.get("usage");
    let count = |k: &str| u.and_then(|u| u.get(k)).and_then(Value::as_u64).unwrap_or(0);
    Ok(ParsedResponse {
        content,
        finish_reason,
        usage: TokenUsage { prompt_tokens: count("prompt_tokens"), completion_tokens: count("completion_tokens") },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_content_and_usage() {
        let body = r#"{"choices":[{"index":0,"message":{"role":"assistant","content":"{\"choice\":\"stop\"}"},
            "finish_reason":"stop"}],"usage":{"prompt_tokens":120,"completion_tokens":7,"total_tokens":127}}"#;
        let r = parse_response(body).unwrap();
        assert_eq!(r.content, r#"{"choice":"stop"}"#);
        assert_eq!(r.usage, TokenUsage { prompt_tokens: 120, completion_tokens: 7 });
        assert_eq!(r.finish_reason.as_deref(), Some("stop"));
    }

    #[test]
    fn rejects_bodies_without_content() {
        assert!(parse_response("<html>bad gateway</html>").unwrap_err().contains("not JSON"));
        assert!(parse_response(r#"{"choices":[]}"#).unwrap_err().contains("choices[0]"));
        assert!(parse_response(r#"{"choices":[{"message":{"content":null}}]}"#).unwrap_err().contains("content"));
    }

    #[test]
    fn body_carries_the_constraint() {
        let cfg = LlmConfig::default();
        let msgs = [ChatMessage::user("hi")];
        let schema = json!({"type": "object"});
        let b = request_body(&cfg, &msgs, &OutputConstraint::JsonSchema { name: "d".into(), schema: schema.clone() });
        assert_eq!(b["response_format"]["type"], "json_schema");
        assert_eq!(b["response_format"]["json_schema"]["schema"], schema);
        assert!(b.get("grammar").is_none());
        let b = request_body(&cfg, &msgs, &OutputConstraint::Grammar("root ::= \"x\"".into()));
        assert_eq!(b["grammar"], "root ::= \"x\"");
        assert!(b.get("response_format").is_none());
        let b = request_body(&cfg, &msgs, &OutputConstraint::None);
        assert!(b.get("grammar").is_none() && b.get("response_format").is_none());
        assert_eq!(b["seed"], 0);
    }
}
