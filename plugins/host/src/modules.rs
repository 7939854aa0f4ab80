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

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};

use std::marker::PhantomData;

use serde::Serialize;
use serde::de::DeserializeOwned;
use vlnbound_core::modules::{NavigatorInput, NavigatorOutput, PlanOutput};
use vlnbound_core::{
    EpisodeContext, ModuleError, Navigator, Observation, Perception, PerceptionInput, Planner, PlannerInput,
    SceneObject, VocabularyMapper,
};
use vlnbound_plugin_sdk::PluginKind;
use vlnbound_plugin_sdk::abi::Method;
use vlnbound_plugin_sdk::wire::{MapRequest, ObserveRequestRef};

use crate::instance::{InstanceOptions, RawInstance};
use crate::{HostError, PluginLibrary};

/// The accessors every wrapper has over its `inner: RawInstance`.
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
    inner: RawInstance,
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
        Ok(Self { inner: RawInstance::create(library, params, options)?, kind: PhantomData })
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

/// Cache slots per instance: each holds one viewpoint's ideal objects, on both sides of the
/// boundary (about 4 KB per side for 10 objects, so at most a few MB per instance); when they
/// are all used, the cache starts over.
const MAX_SLOTS: usize = 1024;

/// A perception plugin behind [`Perception`].
pub struct PluginPerception {
    inner: RawInstance,
    cache: InputCache,
}

/// The host's mirror of the plugin's cache slots: which slot holds which viewpoint (of which
/// scan), and the ideal objects stored there. Keyed by scan too, because episodes of different
/// scans may alternate on one instance.
#[derive(Default)]
struct InputCache {
    slot_of: BTreeMap<String, BTreeMap<String, u32>>,
    stored: Vec<Vec<SceneObject>>,
}

impl InputCache {
    fn slot_of(&self, input: &PerceptionInput) -> Option<u32> {
        self.slot_of.get(&input.scan)?.get(&input.viewpoint).copied()
    }

    /// The slot for a new viewpoint, starting over when every slot is used (every later `Store`
    /// overwrites the plugin's copy, and only stored slots are ever sent as `Cached`).
    fn next_slot(&mut self) -> u32 {
        if self.stored.len() >= MAX_SLOTS {
            self.slot_of.clear();
            self.stored.clear();
        }
        self.stored.len() as u32
    }

    fn record(&mut self, slot: u32, input: &PerceptionInput) {
        let i = slot as usize;
        if i == self.stored.len() {
            self.stored.push(input.ideal.clone());
        } else {
            self.stored[i] = input.ideal.clone();
        }
        self.slot_of.entry(input.scan.clone()).or_default().insert(input.viewpoint.clone(), slot);
    }

    fn forget(&mut self, input: &PerceptionInput) {
        if let Some(m) = self.slot_of.get_mut(&input.scan) {
            m.remove(&input.viewpoint);
        }
    }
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
        Ok(Self { inner: RawInstance::create(library, params, options)?, cache: InputCache::default() })
    }

    instance_accessors!();

    /// Observes the scene at one viewpoint.
    pub fn try_observe(&mut self, input: &PerceptionInput) -> Result<Observation, HostError> {
        let (request, storing) = match self.cache.slot_of(input) {
            Some(slot) if self.cache.stored[slot as usize] == input.ideal => {
                let request = ObserveRequestRef::Cached {
                    slot,
                    t: input.t,
                    position_in_world: &input.position_in_world,
                    heading_rad: input.heading_rad,
                    frames: &input.frames,
                };
                (request, None)
            }
            Some(slot) => (ObserveRequestRef::Store { slot, input }, Some(slot)),
            None => {
                let slot = self.cache.next_slot();
                (ObserveRequestRef::Store { slot, input }, Some(slot))
            }
        };
        let result = self.inner.call(Method::Observe, &request);
        match (storing, &result) {
            (Some(slot), Ok(_)) => self.cache.record(slot, input),
            // Whether the plugin kept the input is unknown: send it whole next time.
            (_, Err(_)) => self.cache.forget(input),
            (None, Ok(_)) => {}
        }
        result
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
    inner: RawInstance,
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
        Ok(Self { inner: RawInstance::create(library, params, options)?, failures: AtomicU64::new(0) })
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
