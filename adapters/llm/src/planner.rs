//! The `llm` planner: SFCo-Nav's slow planner over an OpenAI-compatible chat endpoint.
//!
//! Each call offers the candidates, box skills on the observed objects and stop (see
//! [`crate::prompt`]), constrains the answer to those options, and parses it strictly. A
//! malformed answer is re-asked once (the bad answer and a correction appended to the
//! conversation, so the re-ask is a new request and a new cache entry); a second failure
//! gives a logged fallback decision flagged `PlanUsage::fallback`. Transport failures that
//! outlast the retries are errors (the episode fails visibly rather than drifting on
//! fallbacks).

use serde::{Deserialize, Serialize};
use vlnbound_core::heading::angle_between;
use vlnbound_core::modules::{PlanOutput, PlanUsage};
use vlnbound_core::{Decision, EpisodeContext, ModuleError, Planner, PlannerInput, Skill, Subgoal};

use crate::answer::{AnswerOptions, OptionAction};
use crate::client::{ChatClient, ClientStats, Completion};
use crate::config::LlmPlannerConfig;
use crate::error::LlmError;
use crate::prompt::{REASK_PROMPT, direction_word, messages, move_target, options_for};
use crate::wire::ChatMessage;

/// Totals of one episode (reset by [`Planner::reset`]).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct EpisodeUsage {
    /// Planner calls.
    pub plans: u32,
    /// Requests answered by the server (re-asks included, cache hits not).
    pub llm_calls: u32,
    /// Answers served from the cache.
    pub cache_hits: u32,
    /// Prompt tokens reported by the server (cache hits add nothing).
    pub prompt_tokens: u64,
    /// Completion tokens reported by the server (cache hits add nothing).
    pub completion_tokens: u64,
    /// Re-asks after a malformed answer.
    pub reasks: u32,
    /// Fallback decisions.
    pub fallbacks: u32,
    /// Wall time spent in chat calls, seconds.
    pub latency_s: f64,
}

/// A fallback decision, as logged.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FallbackRecord {
    /// Instruction id of the episode.
    pub instr_id: String,
    /// Time step.
    pub t: u32,
    /// Why the answers were rejected (first, then second).
    pub errors: Vec<String>,
    /// The raw answers.
    pub answers: Vec<String>,
    /// The decision taken instead.
    pub decision: Decision,
}

/// The `llm` planner.
#[derive(Debug)]
pub struct LlmPlanner {
    config: LlmPlannerConfig,
    client: ChatClient,
    ctx: Option<EpisodeContext>,
    episode: EpisodeUsage,
    fallbacks: Vec<FallbackRecord>,
}

impl LlmPlanner {
    /// Validates `config` and builds the client.
    pub fn new(config: LlmPlannerConfig) -> Result<Self, LlmError> {
        config.validate()?;
        let client = ChatClient::new(config.client.clone())?;
        Ok(Self { config, client, ctx: None, episode: EpisodeUsage::default(), fallbacks: Vec::new() })
    }

    /// The configuration.
    pub fn config(&self) -> &LlmPlannerConfig {
        &self.config
    }

    /// Totals of the current episode.
    pub fn episode_usage(&self) -> EpisodeUsage {
        self.episode
    }

    /// The client's counters (retries, timeouts, ...), over the planner's lifetime.
    pub fn client_stats(&self) -> ClientStats {
        self.client.stats()
    }

    /// Every fallback decision taken so far (all episodes).
    pub fn fallbacks(&self) -> &[FallbackRecord] {
        &self.fallbacks
    }

    fn instruction(&self) -> &str {
        self.ctx.as_ref().map_or("", |c| c.instruction.as_str())
    }

    fn call(
        &mut self,
        msgs: &[ChatMessage],
        options: &AnswerOptions,
        usage: &mut PlanUsage,
    ) -> Result<Completion, ModuleError> {
        let c = self.client.complete(msgs, &options.constraint(self.config.client.constraint))?;
        if c.from_cache {
            usage.cache_hits += 1;
        } else {
            usage.llm_calls += 1;
            usage.prompt_tokens += c.usage.prompt_tokens;
            usage.completion_tokens += c.usage.completion_tokens;
        }
        self.episode.latency_s += c.latency.as_secs_f64();
        Ok(c)
    }
}

impl Planner for LlmPlanner {
    fn reset(&mut self, ctx: &EpisodeContext) -> Result<(), ModuleError> {
        self.ctx = Some(ctx.clone());
        self.episode = EpisodeUsage::default();
        Ok(())
    }

    fn plan(&mut self, input: &PlannerInput) -> Result<PlanOutput, ModuleError> {
        let instruction = self.instruction().to_string();
        let options = options_for(input, &instruction, &self.config);
        let mut msgs = messages(input, &instruction, &options, &self.config);
        let mut usage = PlanUsage::default();
        let mut errors = Vec::new();
        let mut answers = Vec::new();
        let mut decision = None;
        for attempt in 0..2 {
            let c = self.call(&msgs, &options, &mut usage)?;
            match options.parse(&c.content) {
                Ok(action) => {
                    decision = Some(to_decision(action, input, self.config.max_move_hops));
                    break;
                }
                Err(why) => {
                    tracing::warn!(t = input.t, answer = %c.content, "llm planner: malformed answer ({why})");
                    errors.push(why);
                    answers.push(c.content.clone());
                    if attempt == 0 {
                        self.episode.reasks += 1;
                        msgs.push(ChatMessage::assistant(c.content));
                        msgs.push(ChatMessage::user(REASK_PROMPT));
                    }
                }
            }
        }
        let decision = match decision {
            Some(d) => d,
            None => {
                let d = fallback_decision(input, self.config.max_move_hops);
                tracing::warn!(t = input.t, decision = ?d, "llm planner: two malformed answers; fallback decision");
                usage.fallback = true;
                self.episode.fallbacks += 1;
                let instr_id = self.ctx.as_ref().map_or_else(String::new, |c| c.instr_id.clone());
                self.fallbacks.push(FallbackRecord { instr_id, t: input.t, errors, answers, decision: d.clone() });
                d
            }
        };
        self.episode.plans += 1;
        self.episode.llm_calls += usage.llm_calls;
        self.episode.cache_hits += usage.cache_hits;
        self.episode.prompt_tokens += usage.prompt_tokens;
        self.episode.completion_tokens += usage.completion_tokens;
        Ok(PlanOutput { decision, usage })
    }
}

/// Maps an option to the core decision; `go <i>` targets [`move_target`] of candidate `i`
/// within `max_move_hops`.
pub fn to_decision(action: &OptionAction, input: &PlannerInput, max_move_hops: usize) -> Decision {
    let sg = |skill, label: &str, stop_after| {
        Decision::Go(Subgoal { skill, target_label: Some(label.to_string()), target_viewpoint: None, stop_after })
    };
    match action {
        OptionAction::Move { candidate, .. } => match input.candidates.get(*candidate) {
            Some(c) => Decision::Go(Subgoal {
                skill: Skill::MoveTo,
                target_label: None,
                target_viewpoint: Some(move_target(c, max_move_hops).0.to_string()),
                stop_after: false,
            }),
            None => Decision::Stop,
        },
        OptionAction::Approach(l) => sg(Skill::Approach, l, false),
        OptionAction::Through(l) => sg(Skill::Through, l, false),
        OptionAction::StopAt(l) => sg(Skill::Approach, l, true),
        OptionAction::Stop => Decision::Stop,
    }
}

/// The fallback: `go` to the unvisited candidate closest to straight ahead (any candidate if
/// all were visited); Stop when there is none.
pub fn fallback_decision(input: &PlannerInput, max_move_hops: usize) -> Decision {
    let turn = |c: &vlnbound_core::Candidate| angle_between(c.heading_rad, input.heading_rad);
    let visited = |c: &vlnbound_core::Candidate| input.visited.iter().any(|v| v == &c.viewpoint);
    let best = input.candidates.iter().enumerate().min_by(|(ia, a), (ib, b)| {
        (visited(a), turn(a), *ia).partial_cmp(&(visited(b), turn(b), *ib)).unwrap_or(std::cmp::Ordering::Equal)
    });
    match best {
        Some((i, c)) => {
            tracing::debug!(
                candidate = i,
                direction = direction_word(c.heading_rad - input.heading_rad),
                "fallback candidate"
            );
            to_decision(&OptionAction::Move { label: 0, candidate: i }, input, max_move_hops)
        }
        None => Decision::Stop,
    }
}
