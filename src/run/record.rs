//! The per-episode result of a run, as one JSON line of `results.jsonl`.
//!
//! Architecture Invariant: a result line holds deterministic data only; latencies go to
//! `timing.jsonl`. Two runs of one config and seed give byte-identical `results.jsonl`.

use serde::{Deserialize, Deserializer, Serialize, Serializer};
use vlnbound_agent::episode::ModuleRole;
use vlnbound_agent::episode::audit::PerceptionAudit;
use vlnbound_agent::{EpisodeOutcome, EpisodeRecord};
use vlnbound_core::metrics::EpisodeMetrics;
use vlnbound_core::modules::PlanUsage;
use vlnbound_core::{MatchScores, ModuleError, Prediction, Trajectory};

/// Identifies one episode run: arm, seed and instruction.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct RunKey {
    /// Arm name (sweep values included).
    pub arm: String,
    /// Seed.
    pub seed: u64,
    /// Instruction id.
    pub instr_id: String,
}

/// One line of `results.jsonl`.
///
/// `outcome` is written as one word (`stopped:planner`, `stopped:navigator`, `stopped:subgoal`,
/// `max_steps`, `stuck`, `failed`) and the reason of a failure as the text `failure`; reading a
/// line back rebuilds a failed outcome from that text (see [`failed_outcome`]), so a record
/// read back writes the same bytes. (The serde impls below wrap the derived ones, declared with
/// `remote = "Self"`, for that rebuilding step.)
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(remote = "Self")]
pub struct ResultRecord {
    /// Arm name.
    pub arm: String,
    /// Seed.
    pub seed: u64,
    /// Instruction id.
    pub instr_id: String,
    /// Scan id.
    pub scan: String,
    /// How the episode ended. A failure's module and message are the loop's when it reported
    /// them (the error's kind is not written, so a record read back has kind `failed`).
    #[serde(with = "outcome_word")]
    pub outcome: EpisodeOutcome,
    /// Why the episode failed, as written: `module: message` for a failure the loop reported,
    /// the harness's reason otherwise (instantiation, invalid trajectory, a timed-out job).
    pub failure: Option<String>,
    /// Every viewpoint passed.
    pub trajectory: Trajectory,
    /// R2R metrics of the trajectory.
    pub metrics: EpisodeMetrics,
    /// Matching scores of the degraded graph against the ideal graph.
    pub scores: MatchScores,
    /// Time nodes (perception steps).
    pub time_nodes: u32,
    /// Detections summed over time nodes (after vocabulary mapping).
    pub detections: u32,
    /// Ideal objects summed over time nodes.
    pub ideal_objects: u32,
    /// Planner calls.
    pub planner_calls: u32,
    /// Planner usage (LLM calls, tokens, cache hits, fallback).
    pub usage: PlanUsage,
    /// Planner calls that were logged fallbacks.
    pub fallbacks: u32,
    /// The perception audit summed over the time nodes (real-perception arms, or every arm
    /// with `audit_perception`); absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub perception: Option<PerceptionAudit>,
}

/// One line of `timing.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimingRecord {
    /// Arm name.
    pub arm: String,
    /// Seed.
    pub seed: u64,
    /// Instruction id.
    pub instr_id: String,
    /// Wall time of the episode, milliseconds.
    pub wall_ms: f64,
    /// Perception time, milliseconds.
    pub perception_ms: f64,
    /// Planner time, milliseconds.
    pub planner_ms: f64,
    /// Navigator time, milliseconds.
    pub navigator_ms: f64,
}

impl ResultRecord {
    /// The key of this record.
    pub fn key(&self) -> RunKey {
        RunKey { arm: self.arm.clone(), seed: self.seed, instr_id: self.instr_id.clone() }
    }

    /// The trajectory as an R2R prediction.
    pub fn prediction(&self) -> Prediction {
        Prediction { instr_id: self.instr_id.clone(), trajectory: self.trajectory.clone() }
    }

    /// Builds the record of an episode from the loop's record and its scores.
    pub fn from_episode(
        arm: &str,
        seed: u64,
        rec: &EpisodeRecord,
        metrics: EpisodeMetrics,
        scores: MatchScores,
    ) -> Self {
        let failure = match &rec.outcome {
            EpisodeOutcome::Failed { role, error } => Some(format!("{}: {}", role_name(*role), error.message)),
            _ => None,
        };
        Self {
            arm: arm.to_string(),
            seed,
            instr_id: rec.instr_id.clone(),
            scan: rec.scan.clone(),
            outcome: rec.outcome.clone(),
            failure,
            trajectory: rec.trajectory.clone(),
            metrics,
            scores,
            time_nodes: rec.steps.len() as u32,
            detections: rec.steps.iter().map(|s| s.mapped).sum(),
            ideal_objects: rec.steps.iter().map(|s| s.ideal).sum(),
            planner_calls: rec.planner_calls,
            usage: rec.usage,
            fallbacks: rec.steps.iter().flat_map(|s| &s.plans).filter(|p| p.usage.fallback).count() as u32,
            perception: rec.audit.clone(),
        }
    }

    /// Whether the episode failed because a module failed.
    pub fn failed(&self) -> bool {
        matches!(self.outcome, EpisodeOutcome::Failed { .. })
    }

    /// Whether the episode was not run because its arm's circuit breaker had stopped it (a
    /// failed record whose reason starts with [`NOT_RUN`]); `--resume` runs it.
    pub fn not_run(&self) -> bool {
        self.failed() && self.failure.as_deref().is_some_and(|f| f.starts_with(NOT_RUN))
    }
}

/// How the failure text of a run the circuit breaker skipped begins.
pub const NOT_RUN: &str = "not run: ";

impl Serialize for ResultRecord {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        // The derived impl (inherent, from `remote = "Self"`).
        ResultRecord::serialize(self, serializer)
    }
}

impl<'de> Deserialize<'de> for ResultRecord {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let mut record = ResultRecord::deserialize(deserializer)?;
        // `outcome_word` reads `failed` without its reason, which is the `failure` text.
        if record.failed() {
            record.outcome = failed_outcome(record.failure.as_deref().unwrap_or_default());
        }
        Ok(record)
    }
}

/// The failed outcome a `failure` text stands for: `module: message` names the module when it
/// is one of the loop's roles; any other text is the harness's own reason, a loop failure.
pub fn failed_outcome(failure: &str) -> EpisodeOutcome {
    const ROLES: [ModuleRole; 4] =
        [ModuleRole::Perception, ModuleRole::Planner, ModuleRole::Navigator, ModuleRole::Loop];
    let named = ROLES.into_iter().find_map(|role| {
        let message = failure.strip_prefix(role_name(role))?.strip_prefix(": ")?;
        Some((role, message))
    });
    let (role, message) = named.unwrap_or((ModuleRole::Loop, failure));
    EpisodeOutcome::Failed { role, error: ModuleError::failed(message) }
}

/// `ResultRecord::outcome` as one word (the agent's own serde form, a tagged enum with the
/// error inside, stays what its records write).
mod outcome_word {
    use serde::{Deserialize, Deserializer, Serializer};
    use vlnbound_agent::EpisodeOutcome;
    use vlnbound_agent::episode::{ModuleRole, StopBy};
    use vlnbound_core::ModuleError;

    pub fn serialize<S: Serializer>(outcome: &EpisodeOutcome, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(match outcome {
            EpisodeOutcome::Stopped(StopBy::Planner) => "stopped:planner",
            EpisodeOutcome::Stopped(StopBy::Navigator) => "stopped:navigator",
            EpisodeOutcome::Stopped(StopBy::Subgoal) => "stopped:subgoal",
            EpisodeOutcome::MaxSteps => "max_steps",
            EpisodeOutcome::Stuck => "stuck",
            EpisodeOutcome::Failed { .. } => "failed",
        })
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<EpisodeOutcome, D::Error> {
        let word = <std::borrow::Cow<'de, str>>::deserialize(deserializer)?;
        Ok(match word.as_ref() {
            "stopped:planner" => EpisodeOutcome::Stopped(StopBy::Planner),
            "stopped:navigator" => EpisodeOutcome::Stopped(StopBy::Navigator),
            "stopped:subgoal" => EpisodeOutcome::Stopped(StopBy::Subgoal),
            "max_steps" => EpisodeOutcome::MaxSteps,
            "stuck" => EpisodeOutcome::Stuck,
            // The reason is filled in from `failure` once the whole record is read.
            "failed" => EpisodeOutcome::Failed { role: ModuleRole::Loop, error: ModuleError::failed("") },
            other => {
                return Err(serde::de::Error::unknown_variant(
                    other,
                    &["stopped:planner", "stopped:navigator", "stopped:subgoal", "max_steps", "stuck", "failed"],
                ));
            }
        })
    }
}

impl TimingRecord {
    /// The timing of an episode record.
    pub fn from_episode(arm: &str, seed: u64, rec: &EpisodeRecord) -> Self {
        let ms = |ns: u64| ns as f64 / 1e6;
        let sum = |f: fn(&vlnbound_agent::episode::StepTiming) -> u64| ms(rec.timing.steps.iter().map(f).sum());
        Self {
            arm: arm.to_string(),
            seed,
            instr_id: rec.instr_id.clone(),
            wall_ms: ms(rec.timing.total_ns),
            perception_ms: sum(|s| s.perception_ns),
            planner_ms: sum(|s| s.planner_ns),
            navigator_ms: sum(|s| s.navigator_ns),
        }
    }
}

fn role_name(role: ModuleRole) -> &'static str {
    match role {
        ModuleRole::Perception => "perception",
        ModuleRole::Planner => "planner",
        ModuleRole::Navigator => "navigator",
        ModuleRole::Loop => "loop",
    }
}

#[cfg(test)]
mod tests {
    use vlnbound_agent::episode::StopBy;

    use super::*;

    /// A line as `results.jsonl` holds it (key order and words as written before `outcome`
    /// was typed), with `outcome` and `failure` spliced in.
    fn line(outcome: &str, failure: &str) -> String {
        format!(
            concat!(
                r#"{{"arm":"a","seed":0,"instr_id":"1_0","scan":"s","outcome":"{}","failure":{},"#,
                r#""trajectory":[["v",0.5,0.0]],"#,
                r#""metrics":{{"nav_error_m":1.5,"oracle_error_m":0.25,"success":true,"oracle_success":true,"#,
                r#""trajectory_length_m":4.0,"shortest_path_m":4.0,"reference_length_m":4.0,"spl":1.0,"#,
                r#""spl_ref":1.0,"ndtw":0.5,"sdtw":0.5,"cls":0.5,"steps":2}},"#,
                r#""scores":{{"s_obj":0.1,"s_edge":0.2,"s_match":0.3}},"time_nodes":3,"detections":4,"#,
                r#""ideal_objects":5,"planner_calls":1,"usage":{{"llm_calls":0,"cache_hits":0,"prompt_tokens":0,"#,
                r#""completion_tokens":0,"fallback":false}},"fallbacks":0}}"#
            ),
            outcome, failure
        )
    }

    #[test]
    fn every_outcome_reads_back_and_writes_the_same_bytes() {
        let cases = [
            ("stopped:planner", "null", EpisodeOutcome::Stopped(StopBy::Planner)),
            ("stopped:navigator", "null", EpisodeOutcome::Stopped(StopBy::Navigator)),
            ("stopped:subgoal", "null", EpisodeOutcome::Stopped(StopBy::Subgoal)),
            ("max_steps", "null", EpisodeOutcome::MaxSteps),
            ("stuck", "null", EpisodeOutcome::Stuck),
            (
                "failed",
                r#""planner: no: reply""#,
                EpisodeOutcome::Failed { role: ModuleRole::Planner, error: ModuleError::failed("no: reply") },
            ),
            (
                "failed",
                r#""cannot instantiate modules: x""#,
                EpisodeOutcome::Failed {
                    role: ModuleRole::Loop,
                    error: ModuleError::failed("cannot instantiate modules: x"),
                },
            ),
        ];
        for (word, failure, outcome) in cases {
            let text = line(word, failure);
            let record: ResultRecord = serde_json::from_str(&text).unwrap();
            assert_eq!(record.outcome, outcome, "{word}");
            assert_eq!(serde_json::to_string(&record).unwrap(), text, "{word}");
        }
        assert!(serde_json::from_str::<ResultRecord>(&line("lost", "null")).is_err());
    }

    #[test]
    fn a_failure_read_back_names_its_module() {
        let text = line("failed", r#""perception: boom""#);
        let record: ResultRecord = serde_json::from_str(&text).unwrap();
        assert!(record.failed());
        let EpisodeOutcome::Failed { role, error } = &record.outcome else { panic!("{:?}", record.outcome) };
        assert_eq!((*role, error.message.as_str()), (ModuleRole::Perception, "boom"));
    }
}
