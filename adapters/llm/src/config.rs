//! Configuration of the chat client and the `llm` planner (raw serde structs; the semantic
//! checks live in [`crate::validate`]).

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

/// How the answer is constrained to the offered options.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ConstraintMode {
    /// OpenAI-style `response_format: {"type": "json_schema", ...}` (also understood by
    /// llama.cpp's server, which compiles it to a grammar).
    #[default]
    JsonSchema,
    /// A GBNF `grammar` field (llama.cpp servers only).
    Grammar,
    /// No constraint: the answer is still parsed strictly.
    None,
}

/// When the planner offers the stop decision.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopPolicy {
    /// Only when it is due (see [`crate::progress::StopCue`]): `stop at <label>` once a label
    /// of the goal clause is observed (after `goal_min_moves`), plain `stop` once
    /// `expected_moves` are used up; listed first. `max_moves` ends the episode.
    #[default]
    Cued,
    /// Always (after the first move), listed last: the earlier behaviour, under which
    /// Gemma 3 270M never stopped.
    Offered,
}

/// Parameters of the OpenAI-compatible chat-completions client.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LlmConfig {
    /// Base URL of the API, up to and including the version: `http://127.0.0.1:8080/v1`.
    pub base_url: String,
    /// Model name sent with each request.
    pub model: String,
    /// Sampling temperature.
    pub temperature: f64,
    /// Completion token limit.
    pub max_tokens: u32,
    /// Sampling seed sent with each request (servers that support it are then repeatable).
    pub seed: Option<u64>,
    /// The NAME of the environment variable holding the API key (never the key itself).
    /// `None` sends no `Authorization` header (local servers).
    pub api_key_env: Option<String>,
    /// Per-request timeout (connect + answer), seconds.
    pub timeout_s: f64,
    /// Retries after the first attempt, on timeouts, connection errors, 429, 5xx and
    /// unreadable bodies.
    pub max_retries: u32,
    /// First backoff delay, seconds; doubled on every retry.
    pub backoff_initial_s: f64,
    /// Backoff ceiling, seconds.
    pub backoff_max_s: f64,
    /// Longest `Retry-After` honoured, seconds (longer values are cut to this).
    pub retry_after_max_s: f64,
    /// Seed of the backoff jitter (jitter changes timing only, never answers).
    pub jitter_seed: u64,
    /// How answers are constrained.
    pub constraint: ConstraintMode,
    /// Directory of the content-addressed response cache; `None` disables caching.
    pub cache_dir: Option<PathBuf>,
}

impl Default for LlmConfig {
    fn default() -> Self {
        Self {
            base_url: "http://127.0.0.1:8080/v1".into(),
            model: "gemma-3-270m-q4_k_m".into(),
            temperature: 0.0,
            max_tokens: 48,
            seed: Some(0),
            api_key_env: None,
            timeout_s: 60.0,
            max_retries: 4,
            backoff_initial_s: 0.5,
            backoff_max_s: 20.0,
            retry_after_max_s: 60.0,
            jitter_seed: 0,
            constraint: ConstraintMode::JsonSchema,
            cache_dir: None,
        }
    }
}

/// Parameters of the `llm` planner.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LlmPlannerConfig {
    /// The chat client.
    pub client: LlmConfig,
    /// Most recent time nodes of the temporal-object graph shown in the prompt (0: none; the
    /// graph still feeds the matching scores; four nodes cost about 40 prompt tokens a call
    /// and did not help Gemma 3 270M on R2R train).
    pub max_graph_nodes: usize,
    /// Object names shown per time node.
    pub max_names_per_node: usize,
    /// Object names shown per candidate direction.
    pub max_objects_per_candidate: usize,
    /// Observed objects offered as box-skill targets.
    pub max_box_targets: usize,
    /// Labels the Through skill is offered for (doors and other traversable openings).
    pub through_labels: Vec<String>,
    /// Graph hops one `go <i>` may cover: the MoveTo targets the farthest of the candidate's
    /// viewpoints further that way (`Candidate::further`) within this many hops, and the
    /// navigator walks there without asking again. 1: neighbours only.
    pub max_move_hops: usize,
    /// Whether `stop` is offered at the first step (an R2R path is never empty; `offered`
    /// policy only).
    pub stop_at_start: bool,
    /// When stop is offered.
    pub stop_policy: StopPolicy,
    /// Moves an episode is expected to take (R2R paths have 4 to 6 edges): paces the clause
    /// pointer, and plain `stop` is offered from here on (`cued` policy).
    pub expected_moves: u32,
    /// Moves before an observed goal landmark offers `stop at <label>` (`cued` policy).
    pub goal_min_moves: u32,
    /// At this many moves the planner stops without a call (`cued` policy; 0: never).
    pub max_moves: u32,
    /// The progress prompt (clause under way, goal clause, moves) instead of the whole
    /// instruction.
    pub progress_prompt: bool,
    /// List the directions in order of agreement with the clause under way (its turn and
    /// stairs words) rather than straight ahead first.
    pub clause_order: bool,
    /// When stop is due (`cued` policy), ask "is the robot at the goal? yes / no" first
    /// instead of listing the stop options among the moves.
    pub stop_question: bool,
    /// Answers are the bare option text (`go 0`, 2-4 tokens) instead of `{"choice": ...}`
    /// (about 11): with the `grammar` constraint or none; a JSON schema always asks for JSON.
    pub bare_answers: bool,
    /// Offer `go` towards visited viewpoints (only when every direction is visited
    /// otherwise).
    pub offer_visited: bool,
    /// The paper's mode (as the `landmark` planner's `grounded`): every move targets an
    /// observed object. The options are the neighbours whose direction shows an observed
    /// object (`go <k>`: a MoveTo to that neighbour, one hop, naming the object) and box skills
    /// on the observed objects; each is described only by the object names perception reports
    /// there (no direction words, stairs or hop counts), and the directions are not ordered by
    /// the instruction's turn words. With nothing observed the planner stops without a call:
    /// without perception it cannot move (the paper's SR is 0 at rho = 0). Answers are cached
    /// apart from the default mode's.
    pub grounded: bool,
}

impl Default for LlmPlannerConfig {
    fn default() -> Self {
        Self {
            client: LlmConfig::default(),
            max_graph_nodes: 0,
            max_names_per_node: 6,
            max_objects_per_candidate: 2,
            max_box_targets: 4,
            through_labels: ["door", "doorway", "archway", "arch", "entrance", "entryway", "opening", "gate"]
                .map(String::from)
                .to_vec(),
            max_move_hops: 3,
            stop_at_start: false,
            stop_policy: StopPolicy::Cued,
            expected_moves: 5,
            goal_min_moves: 4,
            max_moves: 8,
            progress_prompt: true,
            clause_order: true,
            stop_question: true,
            bare_answers: true,
            offer_visited: false,
            grounded: false,
        }
    }
}
