//! The `llm` planner: SFCo-Nav's slow planner over an OpenAI-compatible chat endpoint.
//!
//! Each call offers the candidates, box skills on the observed objects and, when it is due,
//! stop (see [`crate::options`] and [`crate::progress`]), constrains the answer to those
//! options, and parses it strictly. At `max_moves` the planner stops without a call. A
//! malformed answer is re-asked once (the bad answer and a correction appended to the
//! conversation, so the re-ask is a new request and a new cache entry); a second failure
//! gives a logged fallback decision flagged `PlanUsage::fallback`. Transport failures that
//! outlast the retries are errors (the episode fails visibly rather than drifting on
//! fallbacks).
//!
//! In the grounded mode (`grounded = true`, the paper's) the options are only moves towards
//! observed objects ([`crate::options::grounded_options`]), described by the objects alone; with
//! none the planner stops without a call, a lone option is taken without one, and the fallback
//! is the first grounded option. Its requests are cached under [`GROUNDED_CACHE_NAMESPACE`].

use serde::{Deserialize, Serialize};
use vlnbound_core::heading::angle_between;
use vlnbound_core::modules::{PlanOutput, PlanUsage};
use vlnbound_core::{Decision, EpisodeContext, ModuleError, Planner, PlannerInput, Skill, Subgoal};

use crate::answer::{AnswerOptions, OptionAction};
use crate::client::{ChatClient, ClientStats};
use crate::config::{ConstraintMode, LlmPlannerConfig, StopPolicy};
use crate::error::LlmError;
use crate::options::{grounded_options, options_with_cue};
use crate::progress::{Progress, StopCue};
use crate::prompt::{
    REASK_BARE_PROMPT, REASK_PROMPT, direction_word, messages, move_target, progress_messages, stop_question,
};
use crate::wire::ChatMessage;

/// The response-cache namespace of the grounded mode (the default mode has none, so its keys
/// are those of earlier runs).
pub const GROUNDED_CACHE_NAMESPACE: &str = "llm-planner-mode=grounded";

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
    progress: Progress,
    /// Decisions taken at the current step (re-plans there exclude them).
    chosen: Vec<(u32, Decision)>,
    episode: EpisodeUsage,
    fallbacks: Vec<FallbackRecord>,
}

impl LlmPlanner {
    /// Validates `config` and builds the client.
    pub fn new(config: LlmPlannerConfig) -> Result<Self, LlmError> {
        config.validate()?;
        let mut client = ChatClient::new(config.client.clone())?;
        if config.grounded {
            // A grounded run never reads a default-mode answer, whatever the prompts.
            client.set_cache_namespace(Some(GROUNDED_CACHE_NAMESPACE.into()));
        }
        Ok(Self {
            config,
            client,
            ctx: None,
            progress: Progress::default(),
            chosen: Vec::new(),
            episode: EpisodeUsage::default(),
            fallbacks: Vec::new(),
        })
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

    /// The response-cache namespace of this planner's requests (`None` in the default mode:
    /// the plain keys; [`GROUNDED_CACHE_NAMESPACE`] in the grounded mode).
    pub fn cache_namespace(&self) -> Option<&str> {
        self.client.cache_namespace()
    }

    /// Every fallback decision taken so far (all episodes).
    pub fn fallbacks(&self) -> &[FallbackRecord] {
        &self.fallbacks
    }

    fn instruction(&self) -> &str {
        self.ctx.as_ref().map_or("", |c| c.instruction.as_str())
    }
}

/// The outcome of one question: the parsed action, or the errors and raw answers of two
/// malformed ones.
type Asked = Result<OptionAction, (Vec<String>, Vec<String>)>;

impl LlmPlanner {
    /// Whether answers are bare option texts (grammar or no constraint) rather than JSON.
    fn bare(&self) -> bool {
        self.config.bare_answers && self.config.client.constraint != ConstraintMode::JsonSchema
    }

    /// Asks once, and once more after a malformed answer (the bad answer and a correction
    /// appended, so the re-ask is a new request and a new cache entry).
    fn ask(
        &mut self,
        mut msgs: Vec<ChatMessage>,
        options: &AnswerOptions,
        usage: &mut PlanUsage,
        t: u32,
    ) -> Result<Asked, ModuleError> {
        let bare = self.bare();
        let constraint = options.constraint_for(self.config.client.constraint, bare);
        let mut errors = Vec::new();
        let mut answers = Vec::new();
        for attempt in 0..2 {
            let c = self.client.complete(&msgs, &constraint)?;
            if c.from_cache {
                usage.cache_hits += 1;
            } else {
                usage.llm_calls += 1;
                usage.prompt_tokens += c.usage.prompt_tokens;
                usage.completion_tokens += c.usage.completion_tokens;
            }
            self.episode.latency_s += c.latency.as_secs_f64();
            let parsed = if bare { options.parse_bare(&c.content) } else { options.parse(&c.content) };
            match parsed {
                Ok(action) => return Ok(Ok(action.clone())),
                Err(why) => {
                    tracing::warn!(t, answer = %c.content, "llm planner: malformed answer ({why})");
                    errors.push(why);
                    answers.push(c.content.clone());
                    if attempt == 0 {
                        self.episode.reasks += 1;
                        msgs.push(ChatMessage::assistant(c.content));
                        msgs.push(ChatMessage::user(if bare { REASK_BARE_PROMPT } else { REASK_PROMPT }));
                    }
                }
            }
        }
        Ok(Err((errors, answers)))
    }

    /// The stop question, when the stop is due and not yet asked at this step: `Some` decision
    /// on `yes`, `None` on `no` (or two malformed answers: then the walk goes on).
    fn stop_decision(
        &mut self,
        input: &PlannerInput,
        cue: &StopCue,
        usage: &mut PlanUsage,
    ) -> Result<Option<Decision>, ModuleError> {
        let decision = match cue {
            StopCue::None => return Ok(None),
            StopCue::GoalSeen(labels) => match labels.first() {
                Some(l) => to_decision(&OptionAction::StopAt(l.clone()), input, self.config.max_move_hops),
                None => return Ok(None),
            },
            StopCue::Budget => Decision::Stop,
        };
        if self.chosen.iter().any(|(t, d)| *t == input.t && *d == decision) {
            // Already tried here (an Approach that arrived without ending): ask for a move.
            return Ok(None);
        }
        let options = AnswerOptions::new([OptionAction::Yes, OptionAction::No]);
        let msgs = stop_question(input, &self.progress, cue, self.bare(), &self.config);
        Ok(match self.ask(msgs, &options, usage, input.t)? {
            Ok(OptionAction::Yes) => Some(decision),
            _ => None,
        })
    }
}

impl Planner for LlmPlanner {
    fn reset(&mut self, ctx: &EpisodeContext) -> Result<(), ModuleError> {
        self.ctx = Some(ctx.clone());
        self.progress = Progress::new(&ctx.instruction);
        self.chosen.clear();
        self.episode = EpisodeUsage::default();
        Ok(())
    }

    fn plan(&mut self, input: &PlannerInput) -> Result<PlanOutput, ModuleError> {
        let instruction = self.instruction().to_string();
        let cued = self.config.stop_policy == StopPolicy::Cued;
        let mut usage = PlanUsage::default();
        if cued && self.config.max_moves > 0 && input.t >= self.config.max_moves {
            // The move budget is spent: stop here, without a call.
            self.episode.plans += 1;
            return Ok(PlanOutput { decision: Decision::Stop, usage });
        }
        self.progress.update(input, self.config.expected_moves);
        if self.config.grounded
            && !self.offered(input, &instruction, &StopCue::None).actions().iter().any(OptionAction::moves)
        {
            // Grounded: nothing observed that a move could target (or every such move was
            // tried here). Without perception the planner cannot move: stop, without a call.
            return Ok(self.record(input, Decision::Stop, usage));
        }
        let mut cue = if cued { self.progress.stop_cue(input, &self.config) } else { StopCue::None };
        let mut decided = None;
        if self.config.stop_question && cue != StopCue::None {
            decided = self.stop_decision(input, &cue, &mut usage)?;
            // Asked and answered: the options that follow carry no stop.
            cue = StopCue::None;
        }
        let decision = match decided {
            Some(d) => d,
            None => {
                let options = self.offered(input, &instruction, &cue);
                match options.actions() {
                    // Grounded: one option left is no choice; take it without a call.
                    [only] if self.config.grounded => to_decision(only, input, self.config.max_move_hops),
                    [] if self.config.grounded => Decision::Stop,
                    _ => self.ask_options(input, &instruction, &options, &mut usage)?,
                }
            }
        };
        Ok(self.record(input, decision, usage))
    }
}

impl LlmPlanner {
    /// The options of this call in the configured mode, less the decisions already taken at
    /// this step (a re-plan there must not repeat one that led back here: the same prompt
    /// gives the same answer, a loop until the loop calls it stuck).
    fn offered(&self, input: &PlannerInput, instruction: &str, cue: &StopCue) -> AnswerOptions {
        let options = if self.config.grounded {
            grounded_options(input, instruction, &self.config, cue, self.progress.current(), self.progress.goal())
        } else {
            options_with_cue(input, instruction, &self.config, cue, self.progress.current())
        };
        AnswerOptions::new(
            options
                .actions()
                .iter()
                .filter(|a| {
                    let d = to_decision(a, input, self.config.max_move_hops);
                    !self.chosen.iter().any(|(t, c)| *t == input.t && *c == d)
                })
                .cloned(),
        )
    }

    /// Asks for one of `options` and maps the answer (or, after two malformed answers, the
    /// logged fallback) to a decision.
    fn ask_options(
        &mut self,
        input: &PlannerInput,
        instruction: &str,
        options: &AnswerOptions,
        usage: &mut PlanUsage,
    ) -> Result<Decision, ModuleError> {
        let msgs = if self.config.progress_prompt {
            progress_messages(input, &self.progress, options, self.bare(), &self.config)
        } else {
            messages(input, instruction, options, &self.config)
        };
        Ok(match self.ask(msgs, options, usage, input.t)? {
            Ok(action) => to_decision(&action, input, self.config.max_move_hops),
            Err((errors, answers)) => {
                let d = if self.config.grounded {
                    grounded_fallback_decision(options, input)
                } else {
                    fallback_decision(input, self.config.max_move_hops)
                };
                tracing::warn!(t = input.t, decision = ?d, "llm planner: two malformed answers; fallback decision");
                usage.fallback = true;
                self.episode.fallbacks += 1;
                let instr_id = self.ctx.as_ref().map_or_else(String::new, |c| c.instr_id.clone());
                self.fallbacks.push(FallbackRecord { instr_id, t: input.t, errors, answers, decision: d.clone() });
                d
            }
        })
    }

    /// Records `decision` as taken at this step and adds `usage` to the episode's totals.
    fn record(&mut self, input: &PlannerInput, decision: Decision, usage: PlanUsage) -> PlanOutput {
        self.chosen.retain(|(t, _)| *t == input.t);
        self.chosen.push((input.t, decision.clone()));
        self.episode.plans += 1;
        self.episode.llm_calls += usage.llm_calls;
        self.episode.cache_hits += usage.cache_hits;
        self.episode.prompt_tokens += usage.prompt_tokens;
        self.episode.completion_tokens += usage.completion_tokens;
        PlanOutput { decision, usage }
    }
}

/// Maps an option to the core decision; `go <i>` targets [`move_target`] of candidate `i`
/// within `max_move_hops` (a grounded `go`, [`OptionAction::Toward`], the neighbour itself).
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
        // Grounded: one hop to the neighbour the object lies towards, naming the object (as the
        // landmark planner's grounded mode walks on after an Approach that did not move).
        OptionAction::Toward { candidate, object, .. } => match input.candidates.get(*candidate) {
            Some(c) => Decision::Go(Subgoal {
                skill: Skill::MoveTo,
                target_label: Some(object.clone()),
                target_viewpoint: Some(c.viewpoint.clone()),
                stop_after: false,
            }),
            None => Decision::Stop,
        },
        OptionAction::Approach(l) => sg(Skill::Approach, l, false),
        OptionAction::Through(l) => sg(Skill::Through, l, false),
        OptionAction::StopAt(l) => sg(Skill::Approach, l, true),
        // Yes and No answer the stop question, which maps them itself.
        OptionAction::Stop | OptionAction::Yes | OptionAction::No => Decision::Stop,
    }
}

/// The grounded mode's fallback: the first offered option that moves towards an observed
/// object (`go`, Approach or Through); Stop when there is none.
pub fn grounded_fallback_decision(options: &AnswerOptions, input: &PlannerInput) -> Decision {
    options.actions().iter().find(|a| a.moves()).map_or(Decision::Stop, |a| to_decision(a, input, 1))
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
