//! Phase two: semantic checks and sweep expansion.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::time::Duration;

use toml::Spanned;
use vlnbound_core::Split;

use super::raw::{RawArm, RawDataset, RawExperiment, RawModule};
use super::{
    ArmSpec, ConfigError, DatasetSpec, Experiment, Location, ModuleSource, ModuleSpec, PairedSettings, Placement, Role,
    StageSpec,
};
use vlnbound_plugin_host::Isolation;

/// Built-in planners.
pub const BUILTIN_PLANNERS: [&str; 4] = ["landmark", "llm", "random-walk", "oracle"];
/// The default deadline of one plugin call (`experiment.call_timeout_s`). A perception call
/// takes microseconds (ideal plugins) to ~50 ms (the ONNX detector over a viewpoint's 40
/// frames, 2 cores), creation under a second (loading a model), so 10 s is two hundred times the
/// slowest shipped call while a hanging plugin costs each episode 10 s, not 30. A planner
/// plugin that asks a slow LLM should raise it.
pub const DEFAULT_CALL_TIMEOUT: Duration = Duration::from_secs(10);

/// The default circuit breaker (`experiment.max_consecutive_failures`): five failed episode
/// runs in a row are a broken module or a dead endpoint, not bad luck (a healthy arm's
/// failures are rare and scattered), and stopping there costs five episodes' retries, not a
/// sweep's.
pub const DEFAULT_MAX_CONSECUTIVE_FAILURES: u32 = 5;

/// Built-in navigators.
pub const BUILTIN_NAVIGATORS: [&str; 1] = ["skills"];
/// Built-in vocabulary mappers.
pub const BUILTIN_VOCABULARIES: [&str; 1] = ["normalizing"];
/// The quantities the analyses draw curves over, by the keys `measured` takes (the curve keys
/// of [`crate::analysis::controls`]; which plugin parameter sets each is the plugin's own
/// declaration).
pub const CONTROLS: [&str; 2] = [crate::analysis::RETENTION, crate::analysis::DRIFT];

struct Ctx<'a> {
    file: &'a Path,
    source: &'a str,
}

impl Ctx<'_> {
    fn at<T>(&self, spanned: &Spanned<T>, key_path: impl Into<String>, message: impl Into<String>) -> ConfigError {
        ConfigError {
            file: self.file.to_path_buf(),
            location: Some(Location::of_offset(self.source, spanned.span().start)),
            key_path: key_path.into(),
            message: message.into(),
        }
    }

    fn plain(&self, key_path: impl Into<String>, message: impl Into<String>) -> ConfigError {
        ConfigError {
            file: self.file.to_path_buf(),
            location: None,
            key_path: key_path.into(),
            message: message.into(),
        }
    }

    fn loc<T>(&self, spanned: &Spanned<T>) -> Option<Location> {
        Some(Location::of_offset(self.source, spanned.span().start))
    }
}

pub(super) fn validate(file: &Path, source: &str, raw: RawExperiment) -> Result<Experiment, ConfigError> {
    let cx = Ctx { file, source };
    let meta = &raw.experiment;
    let name = meta.name.get_ref().clone();
    if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c)) {
        return Err(cx.at(
            &meta.name,
            "experiment.name",
            "expected a non-empty name of letters, digits, `_`, `-` or `.`",
        ));
    }
    let seeds = match &meta.seeds {
        None => vec![0],
        Some(s) => {
            let v = s.get_ref().clone();
            let unique: BTreeSet<u64> = v.iter().copied().collect();
            if v.is_empty() || unique.len() != v.len() {
                return Err(cx.at(s, "experiment.seeds", "expected a non-empty list of distinct seeds"));
            }
            v
        }
    };
    let max_steps =
        setting(&cx, &meta.max_steps, "experiment.max_steps", 15, "expected an integer in 1..=1000", |v| {
            (1..=1000).contains(&v).then_some(v)
        })?;
    let lambda = setting(&cx, &meta.lambda, "experiment.lambda", 0.5, "expected a number in [0, 1]", |v| {
        (0.0..=1.0).contains(&v).then_some(v)
    })?;
    let call_timeout = setting(
        &cx,
        &meta.call_timeout_s,
        "experiment.call_timeout_s",
        Some(DEFAULT_CALL_TIMEOUT),
        "expected seconds > 0, or 0 to disable the timeout",
        |v| {
            // `try_from` refuses what no `Duration` holds (1e300 s): `from_secs_f64` would panic.
            if v == 0.0 {
                Some(None)
            } else {
                (v > 0.0).then(|| Duration::try_from_secs_f64(v).ok()).flatten().map(Some)
            }
        },
    )?;
    let max_consecutive_failures = setting(
        &cx,
        &meta.max_consecutive_failures,
        "experiment.max_consecutive_failures",
        DEFAULT_MAX_CONSECUTIVE_FAILURES,
        "expected a count (0: never stop an arm)",
        Some,
    )?;
    let workers =
        setting(&cx, &meta.workers, "experiment.workers", 0, "expected at least 1 worker", |v| (v >= 1).then_some(v))?;
    let max_concurrent_llm =
        setting(&cx, &meta.max_concurrent_llm, "experiment.max_concurrent_llm", 4, "expected at least 1", |v| {
            (v >= 1).then_some(v)
        })?;
    let output_dir = meta.output_dir.clone().unwrap_or_else(|| PathBuf::from("runs").join(&name));
    let dataset = dataset(&cx, &raw.dataset)?;
    let planner = module(&cx, raw.planner.as_ref(), "planner", "landmark", &BUILTIN_PLANNERS)?;
    let navigator = module(&cx, raw.navigator.as_ref(), "navigator", "skills", &BUILTIN_NAVIGATORS)?;
    let vocabulary = match raw.vocabulary.as_ref() {
        None => ModuleSpec {
            source: ModuleSource::Plugin("vocab-mapper".into()),
            placement: Placement::default(),
            params: serde_json::json!({}),
            key_path: "vocabulary".into(),
            location: None,
        },
        Some(m) => module(&cx, Some(m), "vocabulary", "normalizing", &BUILTIN_VOCABULARIES)?,
    };
    if raw.arms.is_empty() {
        return Err(cx.plain("arms", "expected at least one `[[arms]]` table"));
    }
    let mut arms = Vec::new();
    let mut bases = BTreeSet::new();
    for (i, arm) in raw.arms.iter().enumerate() {
        if !bases.insert(arm.name.get_ref().clone()) {
            return Err(cx.at(
                &arm.name,
                format!("arms[{i}].name"),
                format!("arm name `{}` is used twice", arm.name.get_ref()),
            ));
        }
        arms.extend(expand_arm(&cx, i, arm, MAX_ARMS - arms.len())?);
    }
    let mut names = BTreeSet::new();
    let mut files: BTreeMap<String, &str> = BTreeMap::new();
    for a in &arms {
        if !names.insert(a.name.clone()) {
            return Err(cx.plain("arms", format!("two arms expand to the same name `{}`", a.name)));
        }
        // Predictions are written per arm under a file-safe name: two names must not share one.
        let file = crate::run::output::file_safe(&a.name);
        if let Some(other) = files.insert(file.clone(), &a.name) {
            let i = raw.arms.iter().position(|r| r.name.get_ref() == &a.base).unwrap_or(0);
            return Err(cx.at(
                &raw.arms[i].name,
                format!("arms[{i}].name"),
                format!("arms `{other}` and `{}` would write the same file name `{file}`: rename one", a.name),
            ));
        }
    }
    let smatch_buckets = match raw.analysis.as_ref().and_then(|a| a.smatch_buckets.as_ref()) {
        None => vec![0.0, 0.2, 0.4, 0.6, 0.8, 1.0],
        Some(b) => {
            let v = b.get_ref().clone();
            let ok = v.len() >= 2 && v.windows(2).all(|w| w[0] < w[1]) && v.iter().all(|x| (0.0..=1.0).contains(x));
            if !ok {
                return Err(cx.at(
                    b,
                    "analysis.smatch_buckets",
                    "expected at least two strictly increasing edges in [0, 1]",
                ));
            }
            v
        }
    };
    let paired = paired_settings(&cx, raw.analysis.as_ref())?;
    Ok(Experiment {
        source: file.to_path_buf(),
        name,
        description: meta.description.clone().unwrap_or_default(),
        output_dir,
        seeds,
        max_steps,
        lambda,
        plugin_dirs: meta.plugin_dirs.iter().map(|d| relative_to_file(file, d)).collect(),
        call_timeout,
        max_consecutive_failures,
        workers,
        max_concurrent_llm,
        record_steps: meta.record_steps,
        audit_perception: meta.audit_perception,
        dataset,
        planner,
        navigator,
        vocabulary,
        arms,
        smatch_buckets,
        paired,
        sensor: raw.sensor.as_ref().map(|t| super::sensor::validate(file, source, t)).transpose()?,
        sensor_visible_min_pixels: ideal_source(&cx, &raw.dataset)?,
    })
}

/// `analysis.alpha` and `analysis.saturation_tolerance` (SR points in the file, a rate here).
fn paired_settings(cx: &Ctx<'_>, raw: Option<&super::raw::RawAnalysis>) -> Result<PairedSettings, ConfigError> {
    let mut out = PairedSettings::default();
    if let Some(a) = raw.and_then(|r| r.alpha.as_ref()) {
        let v = *a.get_ref();
        if !(v > 0.0 && v < 1.0) {
            return Err(cx.at(a, "analysis.alpha", format!("expected a level in (0, 1), got {v}")));
        }
        out.alpha = v;
    }
    if let Some(t) = raw.and_then(|r| r.saturation_tolerance.as_ref()) {
        let v = *t.get_ref();
        if !(v > 0.0 && v <= 100.0) {
            return Err(cx.at(t, "analysis.saturation_tolerance", format!("expected SR points in (0, 100], got {v}")));
        }
        out.tolerance = v / 100.0;
    }
    Ok(out)
}

/// `dataset.ideal` and `dataset.ideal_min_pixels`: the pixel threshold when the ideal
/// observation comes from the sensor, `None` for the object table's sets.
fn ideal_source(cx: &Ctx<'_>, raw: &RawDataset) -> Result<Option<u64>, ConfigError> {
    let sensor = match &raw.ideal {
        None => false,
        Some(s) => match s.get_ref().as_str() {
            "table" => false,
            "sensor" => true,
            _ => return Err(cx.at(s, "dataset.ideal", "expected `\"table\"` or `\"sensor\"`")),
        },
    };
    match (&raw.ideal_min_pixels, sensor) {
        (Some(n), false) => Err(cx.at(n, "dataset.ideal_min_pixels", "only applies with `ideal = \"sensor\"`")),
        (Some(n), true) if *n.get_ref() == 0 => Err(cx.at(n, "dataset.ideal_min_pixels", "expected at least 1 pixel")),
        (Some(n), true) => Ok(Some(*n.get_ref())),
        (None, true) => Ok(Some(DEFAULT_MIN_PIXELS)),
        (None, false) => Ok(None),
    }
}

/// Instance pixels over a turn that make an object sensor-visible, by default.
pub const DEFAULT_MIN_PIXELS: u64 = 20;

/// An optional `[experiment]` setting: `default` when absent; else what `accept` makes of the
/// value, or the error `expected` at the value's position when `accept` refuses it.
fn setting<T: Copy, U>(
    cx: &Ctx<'_>,
    value: &Option<Spanned<T>>,
    key: &str,
    default: U,
    expected: &str,
    accept: impl FnOnce(T) -> Option<U>,
) -> Result<U, ConfigError> {
    match value {
        None => Ok(default),
        Some(s) => accept(*s.get_ref()).ok_or_else(|| cx.at(s, key, expected)),
    }
}

fn split(cx: &Ctx<'_>, s: &Spanned<String>, key: &str) -> Result<Split, ConfigError> {
    let split: Split = s
        .get_ref()
        .parse()
        .map_err(|_| cx.at(s, key, format!("expected one of train, val_seen, val_unseen; got `{}`", s.get_ref())))?;
    if split == Split::Test {
        return Err(cx.at(s, key, "the test split has no goals to score; expected train, val_seen or val_unseen"));
    }
    Ok(split)
}

fn sample(cx: &Ctx<'_>, s: &Option<Spanned<usize>>) -> Result<Option<usize>, ConfigError> {
    match s {
        Some(v) if *v.get_ref() == 0 => Err(cx.at(v, "dataset.sample", "expected a sample size of at least 1")),
        Some(v) => Ok(Some(*v.get_ref())),
        None => Ok(None),
    }
}

fn dataset(cx: &Ctx<'_>, raw: &RawDataset) -> Result<DatasetSpec, ConfigError> {
    let kind = raw.kind.get_ref().as_str();
    let split_of = |default: Option<Split>| -> Result<Split, ConfigError> {
        match (&raw.split, default) {
            (Some(s), _) => split(cx, s, "dataset.split"),
            (None, Some(d)) => Ok(d),
            (None, None) => {
                Err(cx.at(&raw.kind, "dataset.split", "expected `split = \"val_unseen\"` (or train, val_seen)"))
            }
        }
    };
    match kind {
        "r2r" => {
            if let Some(s) = &raw.seed {
                return Err(cx.at(
                    s,
                    "dataset.seed",
                    "`seed` applies to `kind = \"synthetic\"`; for r2r use `sample_seed`",
                ));
            }
            if let Some(h) = &raw.houses {
                return Err(cx.at(h, "dataset.houses", "`houses` applies to `kind = \"synthetic\"`"));
            }
            if let Some(w) = &raw.world_seeds {
                return Err(cx.at(w, "dataset.world_seeds", "`world_seeds` applies to `kind = \"synthetic\"`"));
            }
            Ok(DatasetSpec::R2r {
                split: split_of(None)?,
                data: raw.data.as_ref().map(|d| relative_to_file(cx.file, d.get_ref())),
                scans: raw.scans.as_ref().map(|s| s.get_ref().clone()).unwrap_or_default(),
                episodes: raw.episodes.clone(),
                sample: sample(cx, &raw.sample)?,
                sample_seed: raw.sample_seed,
            })
        }
        "synthetic" => {
            if let Some(d) = &raw.data {
                return Err(cx.at(
                    d,
                    "dataset.data",
                    "`data` applies to `kind = \"r2r\"`; the synthetic world needs none",
                ));
            }
            if let Some(s) = &raw.scans {
                return Err(cx.at(s, "dataset.scans", "`scans` applies to `kind = \"r2r\"`"));
            }
            let Some(houses) = &raw.houses else {
                return Err(cx.at(&raw.kind, "dataset.houses", "expected `houses = N` for the synthetic world"));
            };
            if !(1..=10_000).contains(houses.get_ref()) {
                return Err(cx.at(houses, "dataset.houses", "expected 1..=10000 houses"));
            }
            let world_seeds = match &raw.world_seeds {
                None => Vec::new(),
                Some(w) => {
                    if let Some(s) = &raw.seed {
                        return Err(cx.at(s, "dataset.seed", "give either `seed` or `world_seeds`, not both"));
                    }
                    let v = w.get_ref().clone();
                    let distinct: std::collections::BTreeSet<u64> = v.iter().copied().collect();
                    if v.is_empty() || distinct.len() != v.len() {
                        return Err(cx.at(w, "dataset.world_seeds", "expected a non-empty list of distinct seeds"));
                    }
                    v
                }
            };
            Ok(DatasetSpec::Synthetic {
                seed: world_seeds.first().copied().unwrap_or_else(|| raw.seed.as_ref().map_or(0, |s| *s.get_ref())),
                world_seeds,
                houses: *houses.get_ref(),
                split: split_of(Some(Split::ValUnseen))?,
                episodes: raw.episodes.clone(),
                sample: sample(cx, &raw.sample)?,
                sample_seed: raw.sample_seed,
            })
        }
        other => Err(cx.at(
            &raw.kind,
            "dataset.kind",
            format!("unknown dataset kind `{other}`; expected `r2r` or `synthetic`"),
        )),
    }
}

fn module(
    cx: &Ctx<'_>,
    raw: Option<&RawModule>,
    key: &str,
    default: &str,
    builtins: &[&str],
) -> Result<ModuleSpec, ConfigError> {
    let Some(m) = raw else {
        return Ok(ModuleSpec {
            source: ModuleSource::Builtin(default.to_string()),
            params: serde_json::json!({}),
            key_path: key.to_string(),
            location: None,
            placement: Placement::default(),
        });
    };
    if let Some(sweep) = &m.sweep {
        return Err(cx.at(sweep, format!("{key}.sweep"), "only an arm's `planner` or `vocabulary` can be swept"));
    }
    let placement = placement(cx, key, m.command.as_ref(), m.isolation.as_ref(), m.memory_limit_mb.as_ref())?;
    let source = match (&m.kind, &m.plugin, &m.command) {
        (None, None, Some(c)) => ModuleSource::Command(command(cx, key, c)?),
        (Some(k), _, Some(_)) | (_, Some(k), Some(_)) => {
            return Err(cx.at(k, key, "expected one of `kind`, `plugin` or `command`, not several"));
        }
        (Some(k), None, None) => {
            if m.isolation.is_some() || m.memory_limit_mb.is_some() {
                return Err(cx.at(
                    k,
                    key,
                    "`isolation` and `memory_limit_mb` are for plugins; a built-in runs in vlnbound",
                ));
            }
            if !builtins.contains(&k.get_ref().as_str()) {
                return Err(cx.at(
                    k,
                    format!("{key}.kind"),
                    format!("unknown built-in `{}`; expected one of {}", k.get_ref(), builtins.join(", ")),
                ));
            }
            ModuleSource::Builtin(k.get_ref().clone())
        }
        (None, Some(p), None) => ModuleSource::Plugin(p.get_ref().clone()),
        (Some(k), Some(_), None) => {
            return Err(cx.at(k, key, "expected either `kind` (built in) or `plugin`, not both"));
        }
        (None, None, None) => {
            return Err(
                cx.plain(key, "expected `kind = \"...\"` (built in), `plugin = \"...\"` or `command = [\"...\"]`")
            );
        }
    };
    Ok(ModuleSpec {
        source,
        params: table_json(m.params.as_ref()),
        key_path: format!("{key}.params"),
        location: m.params.as_ref().and_then(|p| cx.loc(p)),
        placement,
    })
}

/// A command line: a non-empty program.
fn command(cx: &Ctx<'_>, key: &str, c: &Spanned<Vec<String>>) -> Result<Vec<String>, ConfigError> {
    match c.get_ref().first() {
        Some(p) if !p.trim().is_empty() => Ok(c.get_ref().clone()),
        _ => Err(cx.at(c, format!("{key}.command"), "must name a program: `command = [\"python3\", \"plugin.py\"]`")),
    }
}

/// The placement keys of a plugin module or stage: `isolation` (`in-process` or `process`) and
/// `memory_limit_mb`, which needs a process (an isolated library or a command).
fn placement(
    cx: &Ctx<'_>,
    key: &str,
    command: Option<&Spanned<Vec<String>>>,
    isolation: Option<&Spanned<String>>,
    memory_limit_mb: Option<&Spanned<u64>>,
) -> Result<Placement, ConfigError> {
    let isolation = match isolation {
        None => Isolation::InProcess,
        Some(i) => match i.get_ref().as_str() {
            "in-process" if command.is_some() => {
                return Err(cx.at(i, format!("{key}.isolation"), "a command always runs in its own process"));
            }
            "in-process" => Isolation::InProcess,
            "process" => Isolation::Process,
            other => {
                return Err(cx.at(
                    i,
                    format!("{key}.isolation"),
                    format!("unknown isolation `{other}`; expected `in-process` or `process`"),
                ));
            }
        },
    };
    let in_process = isolation == Isolation::InProcess && command.is_none();
    let memory_limit_mb = match memory_limit_mb {
        None => None,
        Some(m) if in_process => {
            return Err(cx.at(
                m,
                format!("{key}.memory_limit_mb"),
                "a memory limit needs a process of its own: add `isolation = \"process\"`",
            ));
        }
        Some(m) if *m.get_ref() < 64 => {
            return Err(cx.at(m, format!("{key}.memory_limit_mb"), "must be at least 64 (MiB)"));
        }
        Some(m) => Some(*m.get_ref()),
    };
    Ok(Placement { isolation, memory_limit_mb })
}

/// Most arms an experiment may expand into. A few lines of sweeps can multiply into billions
/// of arms (ten stages of ten values are 10^10), which would hang the validator and then
/// exhaust memory; the paper's experiments have a few dozen.
pub const MAX_ARMS: usize = 10_000;

/// Expands one arm's sweeps (cartesian product over stages and keys, in file order) into at
/// most `budget` arms.
fn expand_arm(cx: &Ctx<'_>, i: usize, arm: &RawArm, budget: usize) -> Result<Vec<ArmSpec>, ConfigError> {
    let base = arm.name.get_ref().clone();
    // Control characters (a newline, a tab) would break the report's tables and the journals'
    // readers (issue 25); the brackets and slashes are the sweep label's and the file names'.
    if base.is_empty() || base.contains(['[', ']', '/', '\\']) || base.chars().any(char::is_control) {
        return Err(cx.at(
            &arm.name,
            format!("arms[{i}].name"),
            "expected a non-empty name without `[`, `]`, `/`, `\\` or control characters",
        ));
    }
    let role = match arm.role.as_ref().map(|r| r.get_ref().as_str()) {
        None | Some("bound") => Role::Bound,
        Some("real") => Role::Real,
        Some("floor") => Role::Floor,
        Some(other) => {
            let r = arm.role.as_ref().map_or_else(|| unreachable_span(&arm.name), |r| cx.loc(r));
            return Err(ConfigError {
                file: cx.file.to_path_buf(),
                location: r,
                key_path: format!("arms[{i}].role"),
                message: format!("expected `bound`, `real` or `floor`, got `{other}`"),
            });
        }
    };
    for (table, values) in [("measured", &arm.measured), ("card", &arm.card)] {
        for (key, v) in values {
            if !CONTROLS.contains(&key.as_str()) {
                return Err(cx.plain(
                    format!("arms[{i}].{table}.{key}"),
                    format!("unknown proxy; expected one of {}", CONTROLS.join(", ")),
                ));
            }
            if !(0.0..=1.0).contains(v) {
                return Err(
                    cx.plain(format!("arms[{i}].{table}.{key}"), format!("expected a value in [0, 1], got {v}"))
                );
            }
        }
        if !values.is_empty() && role != Role::Real {
            return Err(cx.plain(format!("arms[{i}].{table}"), "applies to `role = \"real\"` arms only"));
        }
    }
    let stages = arm.perception.get_ref();
    if stages.is_empty() {
        return Err(cx.at(&arm.perception, format!("arms[{i}].perception"), "expected at least one perception stage"));
    }
    // Each stage's plugin (or command) and placement, checked once for all sweep points.
    let mut stage_sources: Vec<(String, Option<Vec<String>>, Placement)> = Vec::with_capacity(stages.len());
    for (s, st) in stages.iter().enumerate() {
        let key = format!("arms[{i}].perception[{s}]");
        let placement = placement(cx, &key, st.command.as_ref(), st.isolation.as_ref(), st.memory_limit_mb.as_ref())?;
        stage_sources.push(match (&st.plugin, &st.command) {
            (Some(p), None) => (p.get_ref().clone(), None, placement),
            (None, Some(c)) => {
                let argv = command(cx, &key, c)?;
                (argv.join(" "), Some(argv), placement)
            }
            (Some(p), Some(_)) => return Err(cx.at(p, key, "expected `plugin` or `command`, not both")),
            (None, None) => {
                return Err(cx.at(&arm.perception, key, "expected `plugin = \"...\"` or `command = [\"...\"]`"));
            }
        });
    }
    // Axes of the sweep: (what it sets, key, values).
    let mut axes: Vec<(Swept, String, Vec<serde_json::Value>)> = Vec::new();
    let mut add_axes = |target: Swept,
                        prefix: String,
                        sweep: &Spanned<BTreeMap<String, Vec<toml::Value>>>,
                        fixed: Option<&Spanned<toml::Table>>|
     -> Result<(), ConfigError> {
        for (key, values) in sweep.get_ref() {
            let kp = format!("{prefix}.sweep.{key}");
            if values.is_empty() {
                return Err(cx.at(sweep, kp, "expected a non-empty list of values"));
            }
            if fixed.is_some_and(|p| p.get_ref().contains_key(key)) {
                return Err(cx.at(sweep, kp, format!("`{key}` is both a fixed parameter and swept; keep one")));
            }
            axes.push((target, key.clone(), values.iter().map(toml_to_json).collect()));
        }
        Ok(())
    };
    for (s, stage) in stages.iter().enumerate() {
        if let Some(sweep) = &stage.sweep {
            add_axes(Swept::Stage(s), format!("arms[{i}].perception[{s}]"), sweep, stage.params.as_ref())?;
        }
    }
    // An arm's planner and vocabulary may be swept too: take their sweeps out, then check
    // the rest as any module.
    let mut arm_module = |raw: Option<&RawModule>, target: Swept, what: &str, default: &str, builtins: &[&str]| {
        let Some(m) = raw else { return Ok(None) };
        let key = format!("arms[{i}].{what}");
        if let Some(sweep) = &m.sweep {
            add_axes(target, key.clone(), sweep, m.params.as_ref())?;
        }
        let unswept = RawModule {
            kind: m.kind.clone(),
            plugin: m.plugin.clone(),
            command: m.command.clone(),
            isolation: m.isolation.clone(),
            memory_limit_mb: m.memory_limit_mb.clone(),
            params: m.params.clone(),
            sweep: None,
        };
        module(cx, Some(&unswept), &key, default, builtins).map(Some)
    };
    let planner = arm_module(arm.planner.as_ref(), Swept::Planner, "planner", "landmark", &BUILTIN_PLANNERS)?;
    let vocabulary =
        arm_module(arm.vocabulary.as_ref(), Swept::Vocabulary, "vocabulary", "normalizing", &BUILTIN_VOCABULARIES)?;
    let total = axes.iter().try_fold(1usize, |n, a| n.checked_mul(a.2.len()).filter(|&n| n <= budget));
    let Some(total) = total else {
        return Err(cx.at(
            &arm.perception,
            format!("arms[{i}].perception"),
            format!("the sweeps expand into more than {MAX_ARMS} arms in all; sweep fewer values"),
        ));
    };
    let mut out = Vec::new();
    for combo in 0..total {
        let mut rest = combo;
        let mut picks = vec![0usize; axes.len()];
        for (k, axis) in axes.iter().enumerate().rev() {
            picks[k] = rest % axis.2.len();
            rest /= axis.2.len();
        }
        let mut specs: Vec<StageSpec> = stages
            .iter()
            .enumerate()
            .zip(&stage_sources)
            .map(|((s, st), (plugin, command, placement))| StageSpec {
                plugin: plugin.clone(),
                command: command.clone(),
                placement: *placement,
                params: table_json(st.params.as_ref()),
                key_path: format!("arms[{i}].perception[{s}].params"),
                location: st
                    .params
                    .as_ref()
                    .and_then(|p| cx.loc(p))
                    .or_else(|| st.plugin.as_ref().and_then(|p| cx.loc(p)))
                    .or_else(|| st.command.as_ref().and_then(|c| cx.loc(c))),
            })
            .collect();
        let mut swept = BTreeMap::new();
        let mut label = Vec::new();
        let (mut planner, mut vocabulary) = (planner.clone(), vocabulary.clone());
        for (k, (target, key, values)) in axes.iter().enumerate() {
            let v = values[picks[k]].clone();
            let params = match target {
                Swept::Stage(s) => Some(&mut specs[*s].params),
                Swept::Planner => planner.as_mut().map(|m| &mut m.params),
                Swept::Vocabulary => vocabulary.as_mut().map(|m| &mut m.params),
            };
            if let Some(obj) = params.and_then(serde_json::Value::as_object_mut) {
                obj.insert(key.clone(), v.clone());
            }
            label.push(format!("{key}={}", value_label(&v)));
            swept.insert(key.clone(), v);
        }
        let name = if label.is_empty() { base.clone() } else { format!("{base}[{}]", label.join(",")) };
        out.push(ArmSpec {
            name,
            base: base.clone(),
            role,
            stages: specs,
            swept,
            measured: arm.measured.clone(),
            card: arm.card.clone(),
            planner,
            vocabulary,
        });
    }
    Ok(out)
}

/// What a swept key sets in an arm.
#[derive(Debug, Clone, Copy)]
enum Swept {
    /// A parameter of perception stage `s`.
    Stage(usize),
    /// A parameter of the arm's planner.
    Planner,
    /// A parameter of the arm's vocabulary mapper.
    Vocabulary,
}

/// A path from the file, relative to the file's directory unless absolute.
fn relative_to_file(file: &Path, p: &Path) -> PathBuf {
    if p.is_absolute() { p.to_path_buf() } else { file.parent().unwrap_or(Path::new("")).join(p) }
}

fn table_json(t: Option<&Spanned<toml::Table>>) -> serde_json::Value {
    t.map_or_else(|| serde_json::json!({}), |t| toml_to_json(&toml::Value::Table(t.get_ref().clone())))
}

fn unreachable_span<T>(_: &Spanned<T>) -> Option<Location> {
    None
}

fn value_label(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Converts a TOML value to JSON (datetimes become strings).
pub fn toml_to_json(v: &toml::Value) -> serde_json::Value {
    match v {
        toml::Value::String(s) => serde_json::Value::String(s.clone()),
        toml::Value::Integer(i) => serde_json::Value::from(*i),
        toml::Value::Float(f) => {
            serde_json::Number::from_f64(*f).map_or(serde_json::Value::Null, serde_json::Value::Number)
        }
        toml::Value::Boolean(b) => serde_json::Value::Bool(*b),
        toml::Value::Datetime(d) => serde_json::Value::String(d.to_string()),
        toml::Value::Array(a) => serde_json::Value::Array(a.iter().map(toml_to_json).collect()),
        toml::Value::Table(t) => {
            serde_json::Value::Object(t.iter().map(|(k, v)| (k.clone(), toml_to_json(v))).collect())
        }
    }
}
