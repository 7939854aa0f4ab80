//! # vlnbound-llm
//!
//! LLM backends for the slow planner:
//!
//! - [`client`]: an OpenAI-compatible chat-completions client ([`ChatClient`]) with per-request
//!   timeouts, retries (exponential backoff with jitter, `Retry-After` honoured) on timeouts,
//!   429 and 5xx, token accounting from the server's `usage`, and the [`cache`].
//! - [`cache`]: a content-addressed on-disk response cache (sha256 of the request body; the
//!   API key is never part of it).
//! - [`answer`]: the offered options, their JSON-schema / GBNF constraint and the strict parser.
//! - [`options`]: the options of one call (directions, box skills, stop when due; in the
//!   paper's grounded mode only moves towards observed objects).
//! - [`progress`]: the instruction as a clause chain and how far along it the agent is.
//! - [`prompt`]: the compact planner prompt.
//! - [`planner`]: the `llm` planner ([`LlmPlanner`], a [`vlnbound_core::Planner`]).
//! - [`config`] and [`validate`](mod@validate): configuration and its checks.
//!
//! The API key is read from the environment variable that `api_key_env` names; it is sent as
//! a header and never written to results, logs, errors or cache files.
#![deny(missing_docs)]

pub mod answer;
pub mod backoff;
pub mod cache;
pub mod client;
pub mod config;
mod error;
pub mod options;
pub mod planner;
pub mod progress;
pub mod prompt;
pub mod validate;
pub mod wire;

pub use answer::{AnswerOptions, OptionAction};
pub use cache::ResponseCache;
pub use client::{ChatClient, ClientStats, Completion};
pub use config::{ConstraintMode, LlmConfig, LlmPlannerConfig, StopPolicy};
pub use error::LlmError;
pub use planner::{EpisodeUsage, FallbackRecord, LlmPlanner};
pub use wire::{ChatMessage, OutputConstraint, TokenUsage};
