//! The OpenAI-compatible chat-completions client: cache, retries, token accounting.

use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use reqwest::StatusCode;
use reqwest::blocking::Client;
use serde::{Deserialize, Serialize};

use crate::backoff::{RetryPolicy, parse_retry_after};
use crate::cache::ResponseCache;
use crate::config::LlmConfig;
use crate::error::LlmError;
use crate::wire::{ChatMessage, OutputConstraint, ParsedResponse, TokenUsage, parse_response, request_body};

/// Counters of everything the client did, since it was built.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ClientStats {
    /// HTTP requests sent (attempts, retries included).
    pub requests: u64,
    /// Requests that produced an answer.
    pub answered: u64,
    /// Retries made.
    pub retries: u64,
    /// Attempts that timed out.
    pub timeouts: u64,
    /// Attempts that failed to connect or to read the body.
    pub connection_errors: u64,
    /// Attempts answered 429.
    pub status_429: u64,
    /// Attempts answered 5xx.
    pub status_5xx: u64,
    /// Attempts answered 200 with a body that is not a chat completion.
    pub bad_bodies: u64,
    /// Answers served from the cache.
    pub cache_hits: u64,
    /// Total time slept between attempts, seconds.
    pub backoff_s: f64,
}

/// One completed chat call.
#[derive(Debug, Clone, PartialEq)]
pub struct Completion {
    /// The assistant's text.
    pub content: String,
    /// `finish_reason` of the first choice.
    pub finish_reason: Option<String>,
    /// Tokens reported by the server (as recorded in the cache on a hit).
    pub usage: TokenUsage,
    /// Whether the answer came from the cache (no request was sent).
    pub from_cache: bool,
    /// HTTP attempts made (0 on a cache hit).
    pub attempts: u32,
    /// Wall time of the call, retries and backoff included.
    pub latency: Duration,
}

/// An API key read from the environment; never printed.
struct Secret(String);

impl std::fmt::Debug for Secret {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("<redacted>")
    }
}

/// A chat-completions client over any OpenAI-compatible endpoint.
#[derive(Debug)]
pub struct ChatClient {
    config: LlmConfig,
    url: String,
    http: Client,
    api_key: Option<Secret>,
    cache: Option<ResponseCache>,
    namespace: Option<String>,
    policy: RetryPolicy,
    rng: ChaCha8Rng,
    stats: ClientStats,
}

/// Why one attempt failed.
enum AttemptError {
    /// Worth retrying; the server may have said when.
    Retry { why: String, retry_after: Option<Duration> },
    /// Retrying cannot help.
    Fatal(LlmError),
}

impl ChatClient {
    /// Validates `config`, reads the API key from the variable it names, builds the client.
    pub fn new(config: LlmConfig) -> Result<Self, LlmError> {
        config.validate()?;
        let api_key = match &config.api_key_env {
            None => None,
            Some(var) => Some(Secret(std::env::var(var).map_err(|_| LlmError::MissingApiKey { var: var.clone() })?)),
        };
        let http = Client::builder()
            .timeout(Duration::from_secs_f64(config.timeout_s))
            .connect_timeout(Duration::from_secs_f64(config.timeout_s.min(10.0)))
            .build()
            .map_err(|e| LlmError::Client(e.to_string()))?;
        let url = format!("{}/chat/completions", config.base_url.trim().trim_end_matches('/'));
        Ok(Self {
            url,
            http,
            api_key,
            cache: config.cache_dir.clone().map(ResponseCache::new),
            namespace: None,
            policy: RetryPolicy::of(&config),
            rng: ChaCha8Rng::seed_from_u64(config.jitter_seed),
            stats: ClientStats::default(),
            config,
        })
    }

    /// The (validated) configuration.
    pub fn config(&self) -> &LlmConfig {
        &self.config
    }

    /// The endpoint requests go to.
    pub fn url(&self) -> &str {
        &self.url
    }

    /// Sets the response-cache namespace ([`ResponseCache::key_in`]); `None` (the default)
    /// keeps the plain keys.
    pub fn set_cache_namespace(&mut self, namespace: Option<String>) {
        self.namespace = namespace;
    }

    /// The response-cache namespace.
    pub fn cache_namespace(&self) -> Option<&str> {
        self.namespace.as_deref()
    }

    /// The cache key of a request for `messages` under `constraint` (whether or not a cache is
    /// configured).
    pub fn cache_key(&self, messages: &[ChatMessage], constraint: &OutputConstraint) -> String {
        ResponseCache::key_in(self.namespace.as_deref(), &request_body(&self.config, messages, constraint))
    }

    /// Counters since the client was built.
    pub fn stats(&self) -> ClientStats {
        self.stats
    }

    /// One chat call: from the cache when the same request was answered before, otherwise
    /// over HTTP with retries; a successful answer is cached.
    pub fn complete(
        &mut self,
        messages: &[ChatMessage],
        constraint: &OutputConstraint,
    ) -> Result<Completion, LlmError> {
        let start = Instant::now();
        let body = request_body(&self.config, messages, constraint);
        let key = ResponseCache::key_in(self.namespace.as_deref(), &body);
        // One identical request in flight at a time, so all of them get the first one's answer.
        let _claim = self.cache.as_ref().map(|c| c.claim(&key));
        if let Some(cache) = &self.cache
            && let Some(raw) = cache.get(&key)
            && let Ok(parsed) = parse_response(&raw)
        {
            self.stats.cache_hits += 1;
            return Ok(completion(parsed, true, 0, start));
        }
        let payload = body.to_string();
        let mut attempts = 0u32;
        loop {
            attempts += 1;
            self.stats.requests += 1;
            match self.attempt(&payload) {
                Ok((raw, parsed)) => {
                    self.stats.answered += 1;
                    if let Some(cache) = &self.cache {
                        cache.put(&key, &raw)?;
                    }
                    return Ok(completion(parsed, false, attempts, start));
                }
                Err(AttemptError::Fatal(e)) => return Err(e),
                Err(AttemptError::Retry { why, retry_after }) => {
                    let retry = attempts - 1;
                    if retry >= self.policy.max_retries {
                        return Err(LlmError::RetriesExhausted { url: self.url.clone(), attempts, last: why });
                    }
                    let delay = self.policy.delay(retry, retry_after, &mut self.rng);
                    tracing::warn!(url = %self.url, attempt = attempts, delay_s = delay.as_secs_f64(), "llm request failed ({why}); retrying");
                    self.stats.retries += 1;
                    self.stats.backoff_s += delay.as_secs_f64();
                    std::thread::sleep(delay);
                }
            }
        }
    }

    fn attempt(&mut self, payload: &str) -> Result<(String, ParsedResponse), AttemptError> {
        let mut req = self.http.post(&self.url).header("content-type", "application/json").body(payload.to_owned());
        if let Some(Secret(key)) = &self.api_key {
            req = req.bearer_auth(key);
        }
        let resp = match req.send() {
            Ok(r) => r,
            Err(e) => return Err(self.transport_error(&e)),
        };
        let status = resp.status();
        let retry_after = resp.headers().get("retry-after").and_then(|v| v.to_str().ok()).and_then(parse_retry_after);
        let text = match resp.text() {
            // Everything below may store or log the body (errors, the cache): a server that
            // echoes the key (a 401 quoting the Authorization header) must not leak it.
            Ok(t) => self.redact(t),
            Err(e) => return Err(self.transport_error(&e)),
        };
        if status == StatusCode::TOO_MANY_REQUESTS {
            self.stats.status_429 += 1;
            return Err(AttemptError::Retry { why: "HTTP 429".into(), retry_after });
        }
        if status.is_server_error() {
            self.stats.status_5xx += 1;
            return Err(AttemptError::Retry { why: format!("HTTP {}", status.as_u16()), retry_after });
        }
        if !status.is_success() {
            return Err(AttemptError::Fatal(LlmError::Status {
                url: self.url.clone(),
                status: status.as_u16(),
                body: snippet(&text),
            }));
        }
        match parse_response(&text) {
            Ok(parsed) => Ok((text, parsed)),
            Err(why) => {
                self.stats.bad_bodies += 1;
                Err(AttemptError::Retry { why: format!("unusable body: {why}"), retry_after: None })
            }
        }
    }

    fn transport_error(&mut self, e: &reqwest::Error) -> AttemptError {
        if e.is_timeout() {
            self.stats.timeouts += 1;
            AttemptError::Retry { why: format!("timed out after {} s", self.config.timeout_s), retry_after: None }
        } else {
            self.stats.connection_errors += 1;
            // reqwest's message names the URL, never the headers; redacted all the same.
            AttemptError::Retry { why: self.redact(format!("transport error: {e}")), retry_after: None }
        }
    }

    /// `text` with every occurrence of the API key's value replaced by `<redacted>`.
    fn redact(&self, text: String) -> String {
        match &self.api_key {
            Some(Secret(key)) if !key.is_empty() && text.contains(key.as_str()) => {
                text.replace(key.as_str(), "<redacted>")
            }
            _ => text,
        }
    }
}

fn completion(p: ParsedResponse, from_cache: bool, attempts: u32, start: Instant) -> Completion {
    Completion {
        content: p.content,
        finish_reason: p.finish_reason,
        usage: p.usage,
        from_cache,
        attempts,
        latency: start.elapsed(),
    }
}

fn snippet(text: &str) -> String {
    let s: String = text.chars().take(300).collect();
    if s.len() < text.len() { format!("{s}...") } else { s }
}
