//! Phase one: the experiment file exactly as written. Every struct denies unknown fields, so
//! a misspelt key is an error that names it; semantic checks live in `validate.rs`.

use std::collections::BTreeMap;
use std::path::PathBuf;

use schemars::JsonSchema;
use serde::Deserialize;
use toml::Spanned;

/// A whole experiment file.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawExperiment {
    /// Name, outputs and run-wide settings.
    pub experiment: RawMeta,
    /// Which episodes to run.
    pub dataset: RawDataset,
    /// The slow planner (default: the offline `landmark` planner).
    #[serde(default)]
    pub planner: Option<RawModule>,
    /// The fast navigator (default: the built-in `skills` navigator).
    #[serde(default)]
    pub navigator: Option<RawModule>,
    /// The vocabulary mapper (default: the `vocab-mapper` plugin).
    #[serde(default)]
    pub vocabulary: Option<RawModule>,
    /// Perception arms; every arm runs on the identical episode list.
    pub arms: Vec<RawArm>,
    /// Analysis settings.
    #[serde(default)]
    pub analysis: Option<RawAnalysis>,
    /// The ray-cast sensor, for arms whose perception reads frames (the keys of
    /// `vlnbound_sensor::SensorConfig`, plus `cache_mb`); defaults when absent.
    #[serde(default)]
    #[schemars(with = "Option<serde_json::Map<String, serde_json::Value>>")]
    pub sensor: Option<Spanned<toml::Table>>,
}

/// `[experiment]`.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawMeta {
    /// Experiment name; also the default output directory `runs/<name>`.
    #[schemars(with = "String")]
    pub name: Spanned<String>,
    /// One paragraph on what the experiment measures.
    #[serde(default)]
    pub description: Option<String>,
    /// Output directory (relative paths: from the current directory; default `runs/<name>`).
    #[serde(default)]
    pub output_dir: Option<PathBuf>,
    /// Seeds; each arm runs once per seed (default `[0]`).
    #[serde(default)]
    #[schemars(with = "Option<Vec<u64>>")]
    pub seeds: Option<Spanned<Vec<u64>>>,
    /// Step budget per episode (default 15).
    #[serde(default)]
    #[schemars(with = "Option<u32>")]
    pub max_steps: Option<Spanned<u32>>,
    /// Weight of S_obj in S_match (default 0.5).
    #[serde(default)]
    #[schemars(with = "Option<f64>")]
    pub lambda: Option<Spanned<f64>>,
    /// Extra directories searched for plugins (relative paths: from the experiment file).
    #[serde(default)]
    pub plugin_dirs: Vec<PathBuf>,
    /// Per plugin call deadline in seconds (default 10; 0 disables it). A call past it fails
    /// its episode and abandons the instance.
    #[serde(default)]
    #[schemars(with = "Option<f64>")]
    pub call_timeout_s: Option<Spanned<f64>>,
    /// An arm stops after this many of its episode runs failed in a row (default 5; 0: never),
    /// instead of failing every episode of a sweep against a dead endpoint for hours: its
    /// remaining runs are recorded as not run, and `--resume` runs them.
    #[serde(default)]
    #[schemars(with = "Option<u32>")]
    pub max_consecutive_failures: Option<Spanned<u32>>,
    /// Worker threads (default: all cores).
    #[serde(default)]
    #[schemars(with = "Option<usize>")]
    pub workers: Option<Spanned<usize>>,
    /// At most this many LLM requests in flight (default 4).
    #[serde(default)]
    #[schemars(with = "Option<usize>")]
    pub max_concurrent_llm: Option<Spanned<usize>>,
    /// Record every step of every episode in `steps.jsonl` (default false).
    #[serde(default)]
    pub record_steps: bool,
    /// Audit every arm's perception against the ideal observation (default: real arms only).
    #[serde(default)]
    pub audit_perception: bool,
}

/// `[dataset]`: a real R2R split (`kind = "r2r"`) or the synthetic world
/// (`kind = "synthetic"`). Keys that do not apply to the kind are rejected in phase two.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawDataset {
    /// `r2r` or `synthetic`.
    #[schemars(with = "String")]
    pub kind: Spanned<String>,
    /// `train`, `val_seen`, `val_unseen` (synthetic default: `val_unseen`).
    #[serde(default)]
    #[schemars(with = "Option<String>")]
    pub split: Option<Spanned<String>>,
    /// r2r: data directory (default: `$VLNBOUND_DATA`; relative paths: from the experiment file).
    #[serde(default)]
    #[schemars(with = "Option<PathBuf>")]
    pub data: Option<Spanned<PathBuf>>,
    /// r2r: keep only these scans.
    #[serde(default)]
    #[schemars(with = "Option<Vec<String>>")]
    pub scans: Option<Spanned<Vec<String>>>,
    /// Keep only these instruction ids.
    #[serde(default)]
    pub episodes: Vec<String>,
    /// Seeded sample of this many episodes (after filters).
    #[serde(default)]
    #[schemars(with = "Option<usize>")]
    pub sample: Option<Spanned<usize>>,
    /// Seed of the sample (default 0).
    #[serde(default)]
    pub sample_seed: u64,
    /// synthetic: world seed.
    #[serde(default)]
    #[schemars(with = "Option<u64>")]
    pub seed: Option<Spanned<u64>>,
    /// synthetic: replicate worlds, one seed each (instead of `seed`): every arm runs on the
    /// episodes of each world; results are analysed per world and pooled.
    #[serde(default)]
    #[schemars(with = "Option<Vec<u64>>")]
    pub world_seeds: Option<Spanned<Vec<u64>>>,
    /// synthetic: number of houses.
    #[serde(default)]
    #[schemars(with = "Option<usize>")]
    pub houses: Option<Spanned<usize>>,
    /// The ideal observation of a viewpoint: `"table"` (the object table's visible set: REVERIE's
    /// radius on real scans, range and line of sight on synthetic ones; the default) or
    /// `"sensor"` (the objects the `[sensor]` turn at the viewpoint actually sees).
    #[serde(default)]
    #[schemars(with = "Option<String>")]
    pub ideal: Option<Spanned<String>>,
    /// With `ideal = "sensor"`: instance pixels over the turn an object needs (default 20).
    #[serde(default)]
    #[schemars(with = "Option<u64>")]
    pub ideal_min_pixels: Option<Spanned<u64>>,
}

/// A planner, navigator or vocabulary module: built in (`kind`), a plugin (`plugin`) or a
/// program speaking the process protocol (`command`).
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawModule {
    /// A built-in module (`landmark`, `llm`, `random-walk`, `oracle`; `skills`).
    #[serde(default)]
    #[schemars(with = "Option<String>")]
    pub kind: Option<Spanned<String>>,
    /// A plugin, by manifest name or path.
    #[serde(default)]
    #[schemars(with = "Option<String>")]
    pub plugin: Option<Spanned<String>>,
    /// A plugin that is a program speaking the process protocol (`plugins/PROTOCOL.md`), instead
    /// of `plugin`: `command = ["python3", "my_planner.py"]`, relative to this file's directory.
    #[serde(default)]
    #[schemars(with = "Option<Vec<String>>")]
    pub command: Option<Spanned<Vec<String>>>,
    /// Where a library plugin's instances run: `in-process` (the default) or `process` (a
    /// worker child per instance: a crash fails the episode, not the run).
    #[serde(default)]
    #[schemars(with = "Option<String>")]
    pub isolation: Option<Spanned<String>>,
    /// The address-space limit of the module's process, MiB (with `isolation = "process"` or
    /// `command`).
    #[serde(default)]
    #[schemars(with = "Option<u64>")]
    pub memory_limit_mb: Option<Spanned<u64>>,
    /// Parameters, validated strictly by the module.
    #[serde(default)]
    #[schemars(with = "Option<serde_json::Map<String, serde_json::Value>>")]
    pub params: Option<Spanned<toml::Table>>,
    /// Swept parameters, as for a perception stage: only in an arm's `planner` or
    /// `vocabulary` (`sweep = { grounded = [false, true] }`, `sweep = { core_k = [5, 10] }`).
    #[serde(default)]
    #[schemars(with = "Option<BTreeMap<String, Vec<serde_json::Value>>>")]
    pub sweep: Option<Spanned<BTreeMap<String, Vec<toml::Value>>>>,
}

/// `[[arms]]`: one perception configuration (a chain of stages) and its sweeps.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawArm {
    /// Arm name (sweep values are appended: `masking[retention=0.2]`).
    #[schemars(with = "String")]
    pub name: Spanned<String>,
    /// `bound` for simulated perception (curves), `real` for detectors (points), `floor` for
    /// the language-only floor (a planner that needs no perception; a dashed line).
    #[serde(default)]
    #[schemars(with = "Option<String>")]
    pub role: Option<Spanned<String>>,
    /// Perception stages, run in order (drift may stack after masking).
    #[schemars(with = "Vec<RawStage>")]
    pub perception: Spanned<Vec<RawStage>>,
    /// For real-perception arms: proxies that override the in-loop audit's placement on the
    /// plots (`retention`, `target_iou`).
    #[serde(default)]
    pub measured: BTreeMap<String, f64>,
    /// For real-perception arms: the model card's offline proxies (`retention` = AP@25,
    /// `target_iou` = instance box IoU, the paper's), drawn as secondary markers joined to the
    /// arm's audited placement.
    #[serde(default)]
    pub card: BTreeMap<String, f64>,
    /// A planner for this arm only.
    #[serde(default)]
    pub planner: Option<RawModule>,
    /// A vocabulary mapper for this arm's detections only (the planner still maps instruction
    /// words with the experiment's), e.g. the vocab-mapper's core vocabulary (`core_k`).
    #[serde(default)]
    pub vocabulary: Option<RawModule>,
}

/// One perception stage.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
// `command`, `isolation` and `memory_limit_mb` repeat `RawModule`'s: serde's `flatten` would
// switch off `deny_unknown_fields`, and an unknown key must stay an error with its place.
pub struct RawStage {
    /// Plugin name or path (or `command`).
    #[serde(default)]
    #[schemars(with = "Option<String>")]
    pub plugin: Option<Spanned<String>>,
    /// A plugin that is a program speaking the process protocol (`plugins/PROTOCOL.md`), instead
    /// of `plugin`: `command = ["python3", "my_planner.py"]`, relative to this file's directory.
    #[serde(default)]
    #[schemars(with = "Option<Vec<String>>")]
    pub command: Option<Spanned<Vec<String>>>,
    /// Where a library plugin's instances run: `in-process` (the default) or `process` (a
    /// worker child per instance: a crash fails the episode, not the run).
    #[serde(default)]
    #[schemars(with = "Option<String>")]
    pub isolation: Option<Spanned<String>>,
    /// The address-space limit of the module's process, MiB (with `isolation = "process"` or
    /// `command`).
    #[serde(default)]
    #[schemars(with = "Option<u64>")]
    pub memory_limit_mb: Option<Spanned<u64>>,
    /// Fixed parameters.
    #[serde(default)]
    #[schemars(with = "Option<serde_json::Map<String, serde_json::Value>>")]
    pub params: Option<Spanned<toml::Table>>,
    /// Swept parameters: each key takes every listed value (cartesian product over keys and
    /// over the stages of the arm).
    #[serde(default)]
    #[schemars(with = "Option<BTreeMap<String, Vec<serde_json::Value>>>")]
    pub sweep: Option<Spanned<BTreeMap<String, Vec<toml::Value>>>>,
}

/// `[analysis]`.
#[derive(Debug, Deserialize, JsonSchema, Default)]
#[serde(deny_unknown_fields)]
pub struct RawAnalysis {
    /// Bucket edges of S_match for the S_match -> SR analysis (default 0, 0.2, ..., 1).
    #[serde(default)]
    #[schemars(with = "Option<Vec<f64>>")]
    pub smatch_buckets: Option<Spanned<Vec<f64>>>,
    /// The equivalence tolerance of the saturation verdict, SR points (default 3): a sweep
    /// value saturates only when its paired SR difference interval to the best lies within it.
    #[serde(default)]
    #[schemars(with = "Option<f64>")]
    pub saturation_tolerance: Option<Spanned<f64>>,
    /// The significance level of the paired tests (default 0.05).
    #[serde(default)]
    #[schemars(with = "Option<f64>")]
    pub alpha: Option<Spanned<f64>>,
}
