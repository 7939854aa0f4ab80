//! Building the modules of each arm: plugins found on the search path and built-in planners
//! and navigators, with parameters checked up front so that a bad value is reported with its
//! place in the experiment file before any episode runs.

use std::collections::BTreeMap;
use std::sync::{Arc, Condvar, Mutex};

use serde::de::DeserializeOwned;
use vlnbound_agent::planner::{
    LandmarkConfig, LandmarkPlanner, OraclePlanner, PlanCache, RandomWalkConfig, RandomWalkPlanner,
};
use vlnbound_agent::{NavigatorConfig, NormalizingMapper, PerceptionChain, SkillNavigator};
use vlnbound_core::modules::PlanOutput;
use vlnbound_core::{
    Episode, EpisodeContext, FrameSource, ModuleError, Navigator, Perception, Planner, PlannerInput, VocabularyMapper,
};
use vlnbound_llm::{LlmPlanner, LlmPlannerConfig};
use vlnbound_plugin_host::{
    CommandSpec, DESCRIBE_TIMEOUT, HostError, InstanceOptions, PluginLibrary, PluginNavigator, PluginPerception,
    PluginPlanner, PluginVocabulary, SearchPath,
};

use crate::HarnessError;
use crate::config::{Experiment, ModuleSource, ModuleSpec, Placement, StageSpec};

/// How to make one arm's planner.
#[derive(Clone)]
enum PlannerKind {
    /// The parse cache is shared by every arm using this planner spec.
    Landmark(LandmarkConfig, PlanCache),
    RandomWalk(RandomWalkConfig),
    Oracle,
    Llm(Box<LlmPlannerConfig>),
    Plugin(PluginLibrary, serde_json::Value),
}

#[derive(Clone)]
enum NavigatorKind {
    Skills(NavigatorConfig),
    Plugin(PluginLibrary, serde_json::Value),
}

struct ArmPlan {
    stages: Vec<(PluginLibrary, serde_json::Value)>,
    planner: PlannerKind,
    /// The first stage's plugin that reads sensor frames, if any: the arm's chain gets frames.
    frames_for: Option<String>,
    /// The arm's own vocabulary mapper for its detections, if it has one.
    mapper: Option<Arc<dyn VocabularyMapper>>,
}

/// The modules of one arm, created per worker and reused across its episodes.
pub struct ArmModules {
    /// The perception chain.
    pub perception: PerceptionChain,
    /// The planner (the oracle is rebuilt per episode).
    pub planner: Box<dyn Planner>,
    /// The navigator.
    pub navigator: Box<dyn Navigator>,
}

/// The checked recipe of every arm's modules, with the plugin libraries loaded: what a worker
/// instantiates an arm's [`ArmModules`] from (built once per run, shared by every worker).
pub struct ModuleFactory {
    arms: Vec<ArmPlan>,
    navigator: NavigatorKind,
    mapper: Arc<dyn VocabularyMapper>,
    options: InstanceOptions,
    llm_gate: Arc<Gate>,
    libraries: BTreeMap<String, PluginLibrary>,
    frames: Option<Arc<dyn FrameSource>>,
}

impl ModuleFactory {
    /// Finds every plugin, parses every built-in module's parameters and instantiates every
    /// perception stage once, so that bad parameters fail here, naming the place in the file.
    pub fn new(exp: &Experiment) -> Result<Self, HarnessError> {
        // A command plugin answers hello and describe within the call deadline (issue 25: a
        // silent one held the run for a hard-coded minute whatever `call_timeout_s` said).
        let search = SearchPath::standard(&exp.plugin_dirs).with_describe_timeout(describe_timeout(exp));
        let options = InstanceOptions {
            call_timeout: exp.call_timeout.unwrap_or(std::time::Duration::from_secs(u32::MAX as u64)),
            ..InstanceOptions::default()
        };
        let mut libraries: BTreeMap<String, PluginLibrary> = BTreeMap::new();
        // Each plugin (or command) is opened once; each module gets its own placement.
        let mut opened: BTreeMap<Vec<String>, PluginLibrary> = BTreeMap::new();
        let mut find =
            |wanted: Wanted<'_>, placement: Placement, where_: &str| -> Result<PluginLibrary, HarnessError> {
                let key = wanted.key();
                let lib = match opened.get(&key) {
                    Some(l) => l.clone(),
                    None => {
                        let lib = open(&search, exp, wanted)
                            .map_err(|e| HarnessError::Plugin(format!("{}: {where_}: {e}", exp.source.display())))?;
                        opened.insert(key, lib.clone());
                        libraries.insert(lib.name().to_string(), lib.clone());
                        lib
                    }
                };
                Ok(lib.isolated(placement.isolation, placement.memory_limit_mb.map(|mb| mb << 20)))
            };
        let mut build_mapper = |spec: &ModuleSpec| -> Result<Arc<dyn VocabularyMapper>, HarnessError> {
            Ok(match &spec.source {
                ModuleSource::Builtin(_) => Arc::new(NormalizingMapper),
                ModuleSource::Plugin(_) | ModuleSource::Command(_) => {
                    let lib = find(Wanted::of(&spec.source), spec.placement, &spec.key_path)?;
                    let v = PluginVocabulary::new(&lib, &expanded(exp, spec)?, &options)
                        .map_err(|e| module_error(exp, spec, &e.to_string()))?;
                    Arc::new(v)
                }
            })
        };
        let mapper = build_mapper(&exp.vocabulary)?;
        // Arms with their own vocabulary (a core-vocabulary sweep): one mapper per distinct
        // source and parameters, shared by the arms that name it.
        let mut arm_mappers: Vec<Option<Arc<dyn VocabularyMapper>>> = Vec::with_capacity(exp.arms.len());
        let mut built: Vec<(&ModuleSpec, Arc<dyn VocabularyMapper>)> = Vec::new();
        for arm in &exp.arms {
            let Some(spec) = &arm.vocabulary else {
                arm_mappers.push(None);
                continue;
            };
            let same =
                |(s, _): &&(&ModuleSpec, Arc<dyn VocabularyMapper>)| s.source == spec.source && s.params == spec.params;
            let m = match built.iter().find(same) {
                Some((_, m)) => Arc::clone(m),
                None => {
                    let m = build_mapper(spec)?;
                    built.push((spec, Arc::clone(&m)));
                    m
                }
            };
            arm_mappers.push(Some(m));
        }
        let navigator = match &exp.navigator.source {
            ModuleSource::Builtin(_) => {
                let cfg: NavigatorConfig = parse_params(exp, &exp.navigator)?;
                SkillNavigator::new(cfg).map_err(|e| module_error(exp, &exp.navigator, &e.to_string()))?;
                NavigatorKind::Skills(cfg)
            }
            ModuleSource::Plugin(_) | ModuleSource::Command(_) => {
                let lib = find(Wanted::of(&exp.navigator.source), exp.navigator.placement, &exp.navigator.key_path)?;
                let params = expanded(exp, &exp.navigator)?;
                PluginNavigator::new(&lib, &params, &options)
                    .map_err(|e| module_error(exp, &exp.navigator, &e.to_string()))?;
                NavigatorKind::Plugin(lib, params)
            }
        };
        let default_planner = planner_kind(exp, &exp.planner, &mapper, &options, &mut find)?;
        let mut arms = Vec::with_capacity(exp.arms.len());
        for arm in &exp.arms {
            let planner = match &arm.planner {
                Some(spec) => planner_kind(exp, spec, &mapper, &options, &mut find)?,
                None => default_planner.clone(),
            };
            let mut stages = Vec::new();
            for st in &arm.stages {
                let lib = find(Wanted::of_stage(st), st.placement, &st.key_path)?;
                let loc = st.location.map(|l| format!(":{}:{}", l.line, l.column)).unwrap_or_default();
                let params = super::envexpand::expand(&st.params, &st.key_path)
                    .map_err(|e| HarnessError::Plugin(format!("{}{loc}: {e}", exp.source.display())))?;
                PluginPerception::new(&lib, &params, &options).map_err(|e| {
                    let loc = st.location.map(|l| format!(":{}:{}", l.line, l.column)).unwrap_or_default();
                    HarnessError::Plugin(format!(
                        "{}{loc}: `{}` (arm `{}`): {e}",
                        exp.source.display(),
                        st.key_path,
                        arm.name
                    ))
                })?;
                stages.push((lib, params));
            }
            let frames_for =
                stages.iter().find(|(lib, _)| lib.inputs().needs_frames()).map(|(lib, _)| lib.name().to_string());
            let mapper = arm_mappers[arms.len()].clone();
            arms.push(ArmPlan { stages, planner, frames_for, mapper });
        }
        Ok(Self {
            arms,
            navigator,
            mapper,
            options,
            llm_gate: Arc::new(Gate::new(exp.max_concurrent_llm)),
            libraries,
            frames: None,
        })
    }

    /// The arms whose perception reads sensor frames, with the plugin that does: `(arm index,
    /// plugin name)`. Frames are rendered for these arms only.
    pub fn frame_users(&self) -> Vec<(usize, &str)> {
        self.arms.iter().enumerate().filter_map(|(i, a)| Some((i, a.frames_for.as_deref()?))).collect()
    }

    /// Gives the arms that read frames their source (before the factory is shared).
    pub fn attach_frames(&mut self, source: Arc<dyn FrameSource>) {
        self.frames = Some(source);
    }

    /// The shared vocabulary mapper (instruction words, and the detections of every arm
    /// without a vocabulary of its own).
    pub fn mapper(&self) -> &Arc<dyn VocabularyMapper> {
        &self.mapper
    }

    /// The mapper of arm `arm`'s detections: its own vocabulary, else the shared one.
    pub fn mapper_of(&self, arm: usize) -> &Arc<dyn VocabularyMapper> {
        self.arms.get(arm).and_then(|a| a.mapper.as_ref()).unwrap_or(&self.mapper)
    }

    /// The plugin libraries in use, by the name the file gives them.
    pub fn libraries(&self) -> &BTreeMap<String, PluginLibrary> {
        &self.libraries
    }

    /// Whether arm `arm`'s planner must be rebuilt for every episode (the oracle).
    pub fn per_episode_planner(&self, arm: usize) -> bool {
        matches!(self.arms[arm].planner, PlannerKind::Oracle)
    }

    /// Instantiates arm `arm`'s modules (for `episode`, which only the oracle uses).
    pub fn instantiate(&self, arm: usize, episode: &Episode) -> Result<ArmModules, ModuleError> {
        let plan = &self.arms[arm];
        let mut stages: Vec<Box<dyn Perception>> = Vec::with_capacity(plan.stages.len());
        for (lib, params) in &plan.stages {
            stages.push(Box::new(PluginPerception::new(lib, params, &self.options)?));
        }
        let mut perception = PerceptionChain::new(stages)?;
        if let Some(plugin) = &plan.frames_for {
            let source = self.frames.clone().ok_or_else(|| {
                ModuleError::incompatible(format!("plugin `{plugin}` needs sensor frames, and this run renders none"))
            })?;
            perception = perception.with_frames(source);
        }
        let navigator: Box<dyn Navigator> = match &self.navigator {
            NavigatorKind::Skills(cfg) => {
                Box::new(SkillNavigator::new(*cfg).map_err(|e| ModuleError::bad_parameters(e.to_string()))?)
            }
            NavigatorKind::Plugin(lib, params) => Box::new(PluginNavigator::new(lib, params, &self.options)?),
        };
        Ok(ArmModules { perception, planner: self.planner(arm, episode)?, navigator })
    }

    /// A fresh planner of arm `arm` for `episode`.
    pub fn planner(&self, arm: usize, episode: &Episode) -> Result<Box<dyn Planner>, ModuleError> {
        Ok(match &self.arms[arm].planner {
            PlannerKind::Landmark(cfg, cache) => Box::new(
                LandmarkPlanner::with_plan_cache(*cfg, self.mapper.clone(), cache.clone())
                    .map_err(|e| ModuleError::bad_parameters(e.to_string()))?,
            ),
            PlannerKind::RandomWalk(cfg) => Box::new(RandomWalkPlanner::new(*cfg)),
            PlannerKind::Oracle => Box::new(OraclePlanner::new(episode.path.clone())),
            PlannerKind::Llm(cfg) => {
                let p = LlmPlanner::new((**cfg).clone()).map_err(|e| ModuleError::bad_parameters(e.to_string()))?;
                Box::new(Gated { inner: p, gate: self.llm_gate.clone() })
            }
            PlannerKind::Plugin(lib, params) => Box::new(PluginPlanner::new(lib, params, &self.options)?),
        })
    }
}

fn planner_kind(
    exp: &Experiment,
    spec: &ModuleSpec,
    mapper: &Arc<dyn VocabularyMapper>,
    options: &InstanceOptions,
    find: &mut impl FnMut(Wanted<'_>, Placement, &str) -> Result<PluginLibrary, HarnessError>,
) -> Result<PlannerKind, HarnessError> {
    Ok(match &spec.source {
        ModuleSource::Builtin(kind) => match kind.as_str() {
            "landmark" => {
                let cfg: LandmarkConfig = parse_params(exp, spec)?;
                LandmarkPlanner::new(cfg, mapper.clone()).map_err(|e| module_error(exp, spec, &e.to_string()))?;
                PlannerKind::Landmark(cfg, PlanCache::default())
            }
            "random-walk" => PlannerKind::RandomWalk(parse_params(exp, spec)?),
            "oracle" => {
                let _: Empty = parse_params(exp, spec)?;
                PlannerKind::Oracle
            }
            "llm" => {
                let cfg: LlmPlannerConfig = parse_params(exp, spec)?;
                LlmPlanner::new(cfg.clone()).map_err(|e| module_error(exp, spec, &e.to_string()))?;
                PlannerKind::Llm(Box::new(cfg))
            }
            other => return Err(module_error(exp, spec, &format!("unknown built-in planner `{other}`"))),
        },
        ModuleSource::Plugin(_) | ModuleSource::Command(_) => {
            let lib = find(Wanted::of(&spec.source), spec.placement, &spec.key_path)?;
            let params = expanded(exp, spec)?;
            // Like every other plugin: bad parameters fail here, with their place in the file.
            PluginPlanner::new(&lib, &params, options).map_err(|e| module_error(exp, spec, &e.to_string()))?;
            PlannerKind::Plugin(lib, params)
        }
    })
}

/// A plugin as an experiment names it: by name or path, or by its command line.
#[derive(Debug, Clone, Copy)]
pub enum Wanted<'a> {
    /// A library or plugin file, by manifest name or path.
    Named(&'a str),
    /// A command plugin's command line.
    Command(&'a [String]),
}

impl<'a> Wanted<'a> {
    /// The plugin of a module spec (not a built-in).
    fn of(source: &'a ModuleSource) -> Self {
        match source {
            ModuleSource::Command(argv) => Wanted::Command(argv),
            ModuleSource::Plugin(name) | ModuleSource::Builtin(name) => Wanted::Named(name),
        }
    }

    /// The plugin of a perception stage.
    pub fn of_stage(stage: &'a StageSpec) -> Self {
        match &stage.command {
            Some(argv) => Wanted::Command(argv),
            None => Wanted::Named(&stage.plugin),
        }
    }

    fn key(self) -> Vec<String> {
        match self {
            Wanted::Named(n) => vec![n.to_string()],
            Wanted::Command(argv) => std::iter::once("\u{0}command".to_string()).chain(argv.iter().cloned()).collect(),
        }
    }
}

/// Opens a plugin: found on `search` by name or path, or a command started (once, to read its
/// manifest) in the experiment file's directory, its `${VAR}` references expanded.
pub fn open(search: &SearchPath, exp: &Experiment, wanted: Wanted<'_>) -> Result<PluginLibrary, HostError> {
    match wanted {
        Wanted::Named(name) => search.find(name),
        Wanted::Command(argv) => {
            // `${VAR}` and `${VAR:-default}` expand in a command as in parameters
            // (`command = ["${VLNBOUND_PYTHON:-python3}", "detector.py"]`).
            let argv = argv
                .iter()
                .map(|a| super::envexpand::expand(&serde_json::Value::String(a.clone()), "command"))
                .map(|v| match v {
                    Ok(serde_json::Value::String(s)) => Ok(s),
                    Ok(other) => Ok(other.to_string()),
                    Err(detail) => Err(HostError::BadPluginFile { path: exp.source.clone(), detail }),
                })
                .collect::<Result<Vec<String>, HostError>>()?;
            let spec = CommandSpec::new(argv, &exp.source)?;
            PluginLibrary::from_command(spec, None, describe_timeout(exp))
        }
    }
}

/// How long a command plugin may take to answer hello and describe in a run of `exp`: its call
/// deadline, or [`DESCRIBE_TIMEOUT`] when calls have none.
fn describe_timeout(exp: &Experiment) -> std::time::Duration {
    exp.call_timeout.unwrap_or(DESCRIBE_TIMEOUT)
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Empty {}

/// Parses a built-in module's parameters strictly; errors name the file, position and key.
fn parse_params<T: DeserializeOwned>(exp: &Experiment, spec: &ModuleSpec) -> Result<T, HarnessError> {
    let params = expanded(exp, spec)?;
    serde_path_to_error::deserialize(&params).map_err(|e| {
        let path = e.path().to_string();
        let key = if path == "." { spec.key_path.clone() } else { format!("{}.{path}", spec.key_path) };
        let loc = spec.location.map(|l| format!(":{}:{}", l.line, l.column)).unwrap_or_default();
        HarnessError::Plugin(format!("{}{loc}: `{key}`: {}", exp.source.display(), e.inner()))
    })
}

/// The module's parameters with `${VAR}` references expanded.
fn expanded(exp: &Experiment, spec: &ModuleSpec) -> Result<serde_json::Value, HarnessError> {
    super::envexpand::expand(&spec.params, &spec.key_path).map_err(|e| module_error(exp, spec, &e))
}

fn module_error(exp: &Experiment, spec: &ModuleSpec, message: &str) -> HarnessError {
    let loc = spec.location.map(|l| format!(":{}:{}", l.line, l.column)).unwrap_or_default();
    HarnessError::Plugin(format!("{}{loc}: `{}`: {message}", exp.source.display(), spec.key_path))
}

/// A counting semaphore bounding concurrent LLM requests across workers.
pub struct Gate {
    free: Mutex<usize>,
    cv: Condvar,
}

impl Gate {
    fn new(n: usize) -> Self {
        Self { free: Mutex::new(n.max(1)), cv: Condvar::new() }
    }

    fn acquire(&self) {
        let mut free = self.free.lock().unwrap_or_else(|p| p.into_inner());
        while *free == 0 {
            free = self.cv.wait(free).unwrap_or_else(|p| p.into_inner());
        }
        *free -= 1;
    }

    fn release(&self) {
        *self.free.lock().unwrap_or_else(|p| p.into_inner()) += 1;
        self.cv.notify_one();
    }
}

/// A planner whose calls hold one slot of the LLM gate.
struct Gated<P> {
    inner: P,
    gate: Arc<Gate>,
}

impl<P: Planner> Planner for Gated<P> {
    fn reset(&mut self, ctx: &EpisodeContext) -> Result<(), ModuleError> {
        self.inner.reset(ctx)
    }

    fn plan(&mut self, input: &PlannerInput) -> Result<PlanOutput, ModuleError> {
        self.gate.acquire();
        let out = self.inner.plan(input);
        self.gate.release();
        out
    }
}
