//! Loaded plugins behind the core traits, so the agent and the harness treat in-process and
//! plugin modules alike.
//!
//! Each wrapper offers `try_*` methods returning [`HostError`] (which tells a timeout from a
//! panic from a module error), and implements the core trait by converting that error into a
//! [`ModuleError`] whose message names the plugin and the method.
//!
//! Planners and navigators send each request whole and share one generic wrapper,
//! [`PluginModule`], told apart by a [`StatefulKind`] marker; perception (which caches its
//! inputs) and vocabulary (which is called through `&self`) have wrappers of their own.
//!
//! The perception wrapper caches inputs: the ideal objects are most of a [`PerceptionInput`]
//! and repeat on every visit of a viewpoint; decoding them (dozens of strings) would dominate
//! the cost of a call. So the wrapper sends them once per viewpoint (`Store`), keeps its own
//! copy, and on the next visit sends only the fields that change (`Cached`) after checking that
//! the ideal objects are still equal. The plugin rebuilds the identical input either way.

use std::sync::atomic::{AtomicU64, Ordering};

use std::marker::PhantomData;

use serde::Serialize;
use serde::de::DeserializeOwned;
use vlnbound_core::modules::{NavigatorInput, NavigatorOutput, PlanOutput};
use vlnbound_core::{
    EpisodeContext, ModuleError, Navigator, Observation, Perception, PerceptionInput, Planner, PlannerInput,
    VocabularyMapper,
};
use vlnbound_plugin_sdk::PluginKind;
use vlnbound_plugin_sdk::abi::Method;
use vlnbound_plugin_sdk::wire::{CachedFramesRef, MapRequest, ObserveRequestRef};

use crate::input_cache::{InputCache, Plan};
use crate::instance::InstanceOptions;
use crate::transport::Instance;
use crate::{HostError, PluginLibrary};

/// The accessors every wrapper has over its `inner: Instance`.
macro_rules! instance_accessors {
    () => {
        /// The plugin's name.
        pub fn name(&self) -> &str {
            self.inner.plugin()
        }

        /// The library the instance lives in.
        pub fn library(&self) -> &PluginLibrary {
            self.inner.library()
        }

        /// Starts an episode.
        pub fn try_reset(&mut self, ctx: &EpisodeContext) -> Result<(), HostError> {
            self.inner.call(Method::Reset, ctx)
        }
    };
}

/// A plugin kind whose instances keep state across calls and receive each request whole: a
/// `reset` per episode plus one method. Implemented by the markers [`PlannerCalls`] and
/// [`NavigatorCalls`]; the wrapper [`PluginModule`] is written once for all of them.
pub trait StatefulKind {
    /// The kind a library must export to be wrapped as this.
    const KIND: PluginKind;
    /// The ABI method of the one call.
    const METHOD: Method;
    /// What the call sends.
    type Input: Serialize;
    /// What the call answers.
    type Output: DeserializeOwned;
}

/// Planner plugins: [`Method::Plan`], `PlannerInput -> PlanOutput`.
#[derive(Debug, Clone, Copy)]
pub enum PlannerCalls {}

impl StatefulKind for PlannerCalls {
    const KIND: PluginKind = PluginKind::Planner;
    const METHOD: Method = Method::Plan;
    type Input = PlannerInput;
    type Output = PlanOutput;
}

/// Navigator plugins: [`Method::Step`], `NavigatorInput -> NavigatorOutput`.
#[derive(Debug, Clone, Copy)]
pub enum NavigatorCalls {}

impl StatefulKind for NavigatorCalls {
    const KIND: PluginKind = PluginKind::Navigator;
    const METHOD: Method = Method::Step;
    type Input = NavigatorInput;
    type Output = NavigatorOutput;
}

/// A loaded instance of a [`StatefulKind`] plugin; see [`PluginPlanner`] and
/// [`PluginNavigator`] for the two there are.
pub struct PluginModule<K: StatefulKind> {
    inner: Instance,
    // The marker is never held: `fn() -> K` keeps the wrapper `Send` whatever `K` is.
    kind: PhantomData<fn() -> K>,
}

/// A planner plugin behind [`Planner`].
pub type PluginPlanner = PluginModule<PlannerCalls>;

/// A navigator plugin behind [`Navigator`].
pub type PluginNavigator = PluginModule<NavigatorCalls>;

impl<K: StatefulKind> PluginModule<K> {
    /// Creates an instance of `library` (which must be of kind `K::KIND`) from its parameter
    /// table, validated strictly by the plugin.
    pub fn new(
        library: &PluginLibrary,
        params: &serde_json::Value,
        options: &InstanceOptions,
    ) -> Result<Self, HostError> {
        library.require_kind(K::KIND)?;
        Ok(Self { inner: Instance::create(library, params, options)?, kind: PhantomData })
    }

    instance_accessors!();

    /// Makes the kind's one call (`plan` or `step`).
    pub fn try_call(&mut self, input: &K::Input) -> Result<K::Output, HostError> {
        self.inner.call(K::METHOD, input)
    }
}

impl PluginPlanner {
    /// Calls `plan`.
    pub fn try_plan(&mut self, input: &PlannerInput) -> Result<PlanOutput, HostError> {
        self.try_call(input)
    }
}

impl PluginNavigator {
    /// Calls `step`.
    pub fn try_step(&mut self, input: &NavigatorInput) -> Result<NavigatorOutput, HostError> {
        self.try_call(input)
    }
}

impl Planner for PluginPlanner {
    fn reset(&mut self, ctx: &EpisodeContext) -> Result<(), ModuleError> {
        Ok(self.try_reset(ctx)?)
    }

    fn plan(&mut self, input: &PlannerInput) -> Result<PlanOutput, ModuleError> {
        Ok(self.try_plan(input)?)
    }
}

impl Navigator for PluginNavigator {
    fn reset(&mut self, ctx: &EpisodeContext) -> Result<(), ModuleError> {
        Ok(self.try_reset(ctx)?)
    }

    fn step(&mut self, input: &NavigatorInput) -> Result<NavigatorOutput, ModuleError> {
        Ok(self.try_step(input)?)
    }
}

/// A perception plugin behind [`Perception`].
pub struct PluginPerception {
    inner: Instance,
    cache: InputCache,
}

impl PluginPerception {
    /// Creates an instance of `library` (which must be a perception plugin) from its parameter
    /// table, validated strictly by the plugin.
    pub fn new(
        library: &PluginLibrary,
        params: &serde_json::Value,
        options: &InstanceOptions,
    ) -> Result<Self, HostError> {
        library.require_kind(PluginKind::Perception)?;
        Ok(Self { inner: Instance::create(library, params, options)?, cache: InputCache::new(options.frame_slots) })
    }

    instance_accessors!();

    /// Observes the scene at one viewpoint. A revisit sends only what changed (see
    /// `input_cache`): neither the ideal objects nor the frames cross the boundary again.
    /// The output is checked ([`crate::output_check`]): an invalid detection is an error naming
    /// the plugin and the reason.
    pub fn try_observe(&mut self, input: &PerceptionInput) -> Result<Observation, HostError> {
        let obs = self.observe_unchecked(input)?;
        match crate::output_check::check_observation(input, &obs) {
            Ok(()) => Ok(obs),
            Err(reason) => Err(HostError::Module {
                plugin: self.inner.plugin().to_string(),
                method: "observe",
                error: ModuleError::failed(format!("invalid output: {reason}")),
            }),
        }
    }

    /// [`PluginPerception::try_observe`] without the output check: the conformance suite
    /// reports a bad output in its own check.
    pub(crate) fn observe_unchecked(&mut self, input: &PerceptionInput) -> Result<Observation, HostError> {
        let plan = self.cache.plan(input);
        let request = match plan {
            Plan::Cached { slot, frames_kept } => ObserveRequestRef::Cached {
                slot,
                t: input.t,
                position_in_world: &input.position_in_world,
                heading_rad: input.heading_rad,
                frames: if frames_kept { CachedFramesRef::Kept } else { CachedFramesRef::New(&input.frames) },
            },
            Plan::Store { slot } => ObserveRequestRef::Store { slot, input },
            Plan::Full => ObserveRequestRef::Full(input),
        };
        let result = self.inner.observe(&request);
        match (&plan, &result) {
            (Plan::Store { slot }, Ok(_)) => self.cache.stored(*slot, input),
            (Plan::Cached { slot, frames_kept: false }, Ok(_)) => self.cache.replaced_frames(*slot, &input.frames),
            // Whether the plugin kept the input is unknown: send it whole next time.
            (_, Err(_)) => self.cache.forget(input),
            _ => {}
        }
        result
    }

    /// Bytes of sensor-frame pixels this instance's plugin holds in its input cache.
    pub fn cached_frame_bytes(&self) -> usize {
        self.cache.frame_bytes()
    }
}

impl Perception for PluginPerception {
    fn reset(&mut self, ctx: &EpisodeContext) -> Result<(), ModuleError> {
        Ok(self.try_reset(ctx)?)
    }

    fn observe(&mut self, input: &PerceptionInput) -> Result<Observation, ModuleError> {
        Ok(self.try_observe(input)?)
    }
}

/// A vocabulary plugin behind [`VocabularyMapper`].
///
/// [`VocabularyMapper::map`] cannot return an error, so a failed call maps the label to `None`,
/// is logged, and counted in [`PluginVocabulary::failures`]; use [`PluginVocabulary::try_map`]
/// to see the error itself.
pub struct PluginVocabulary {
    inner: Instance,
    failures: AtomicU64,
}

// SAFETY: the vocabulary shim calls `map(&self)` on a `T: VocabularyMapper`, which is `Sync`;
// `call_shared` is the only entry point used.
unsafe impl Sync for PluginVocabulary {}

impl PluginVocabulary {
    /// Creates an instance of `library` (which must be a vocabulary plugin).
    pub fn new(
        library: &PluginLibrary,
        params: &serde_json::Value,
        options: &InstanceOptions,
    ) -> Result<Self, HostError> {
        library.require_kind(PluginKind::Vocabulary)?;
        Ok(Self { inner: Instance::create(library, params, options)?, failures: AtomicU64::new(0) })
    }

    /// The plugin's name.
    pub fn name(&self) -> &str {
        self.inner.plugin()
    }

    /// Maps `label` of `vocabulary`, or says why the call failed.
    pub fn try_map(&self, vocabulary: &str, label: &str) -> Result<Option<String>, HostError> {
        self.inner.call_shared(Method::Map, &MapRequest { vocabulary, label })
    }

    /// Number of `map` calls that failed (and answered `None`).
    pub fn failures(&self) -> u64 {
        self.failures.load(Ordering::Relaxed)
    }
}

impl VocabularyMapper for PluginVocabulary {
    fn map(&self, vocabulary: &str, label: &str) -> Option<String> {
        match self.try_map(vocabulary, label) {
            Ok(mapped) => mapped,
            Err(e) => {
                self.failures.fetch_add(1, Ordering::Relaxed);
                tracing::warn!("{e}");
                None
            }
        }
    }
}
