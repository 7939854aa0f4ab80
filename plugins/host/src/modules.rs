//! Loaded plugins behind the core traits, so the agent and the harness treat in-process and
//! plugin modules alike.
//!
//! Each wrapper offers `try_*` methods returning [`HostError`] (which tells a timeout from a
//! panic from a module error), and implements the core trait by converting that error into a
//! [`ModuleError`] whose message names the plugin and the method.
//!
//! The perception wrapper caches inputs: the ideal objects are most of a [`PerceptionInput`]
//! and repeat on every visit of a viewpoint; decoding them (dozens of strings) would dominate
//! the cost of a call. So the wrapper sends them once per viewpoint (`Store`), keeps its own
//! copy, and on the next visit sends only the fields that change (`Cached`) after checking that
//! the ideal objects are still equal. The plugin rebuilds the identical input either way.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};

use vlnbound_core::modules::{NavigatorInput, NavigatorOutput, PlanOutput};
use vlnbound_core::{
    EpisodeContext, ModuleError, Navigator, Observation, Perception, PerceptionInput, Planner, PlannerInput, SceneObject,
    VocabularyMapper,
};
use vlnbound_plugin_sdk::PluginKind;
use vlnbound_plugin_sdk::abi::Method;
use vlnbound_plugin_sdk::wire::{MapRequest, ObserveRequestRef};

use crate::instance::{InstanceOptions, RawInstance};
use crate::{HostError, PluginLibrary};

/// Defines a wrapper for a stateful kind whose requests are sent whole: `reset` plus one `&mut self` method.
macro_rules! stateful_wrapper {
    (
        $(#[$doc:meta])* $name:ident, $kind:ident, $trait:ident,
        $method:ident, $try_fn:ident, $fn:ident, $input:ty, $output:ty
    ) => {
        $(#[$doc])*
        pub struct $name {
            inner: RawInstance,
        }

        impl $name {
            /// Creates an instance of `library` (which must be of this kind) from its
            /// parameter table, validated strictly by the plugin.
            pub fn new(library: &PluginLibrary, params: &serde_json::Value, options: &InstanceOptions) -> Result<Self, HostError> {
                library.require_kind(PluginKind::$kind)?;
                Ok(Self { inner: RawInstance::create(library, params, options)? })
            }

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

            #[doc = concat!("Calls `", stringify!($fn), "`.")]
            pub fn $try_fn(&mut self, input: &$input) -> Result<$output, HostError> {
                self.inner.call(Method::$method, input)
            }
        }

        impl $trait for $name {
            fn reset(&mut self, ctx: &EpisodeContext) -> Result<(), ModuleError> {
                Ok(self.try_reset(ctx)?)
            }

            fn $fn(&mut self, input: &$input) -> Result<$output, ModuleError> {
                Ok(self.$try_fn(input)?)
            }
        }
    };
}

stateful_wrapper!(
    /// A planner plugin behind [`Planner`].
    PluginPlanner, Planner, Planner, Plan, try_plan, plan, PlannerInput, PlanOutput
);
stateful_wrapper!(
    /// A navigator plugin behind [`Navigator`].
    PluginNavigator, Navigator, Navigator, Step, try_step, step, NavigatorInput, NavigatorOutput
);

/// Cache slots per instance; past that, inputs are sent whole.
const MAX_SLOTS: usize = 4096;

/// A perception plugin behind [`Perception`].
pub struct PluginPerception {
    inner: RawInstance,
    cache: InputCache,
}

/// What the plugin holds in its cache slots (mirrored): the ideal objects stored per viewpoint
/// of the current scan.
#[derive(Default)]
struct InputCache {
    scan: String,
    slot_of_viewpoint: BTreeMap<String, u32>,
    stored: Vec<Vec<SceneObject>>,
}

impl InputCache {
    fn start_scan(&mut self, scan: &str) {
        // Slots are reused from 0: every later `Store` overwrites the plugin's copy.
        self.scan = scan.to_string();
        self.slot_of_viewpoint.clear();
        self.stored.clear();
    }
}

impl PluginPerception {
    /// Creates an instance of `library` (which must be a perception plugin) from its parameter
    /// table, validated strictly by the plugin.
    pub fn new(library: &PluginLibrary, params: &serde_json::Value, options: &InstanceOptions) -> Result<Self, HostError> {
        library.require_kind(PluginKind::Perception)?;
        Ok(Self { inner: RawInstance::create(library, params, options)?, cache: InputCache::default() })
    }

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

    /// Observes the scene at one viewpoint.
    pub fn try_observe(&mut self, input: &PerceptionInput) -> Result<Observation, HostError> {
        if self.cache.scan != input.scan {
            self.cache.start_scan(&input.scan);
        }
        let cached = self.cache.slot_of_viewpoint.get(&input.viewpoint).copied();
        let (request, storing) = match cached {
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
            None if self.cache.stored.len() < MAX_SLOTS => {
                let slot = self.cache.stored.len() as u32;
                (ObserveRequestRef::Store { slot, input }, Some(slot))
            }
            None => (ObserveRequestRef::Full(input), None),
        };
        let result = self.inner.call(Method::Observe, &request);
        match (storing, &result) {
            (Some(slot), Ok(_)) => {
                let i = slot as usize;
                if i == self.cache.stored.len() {
                    self.cache.stored.push(input.ideal.clone());
                } else {
                    self.cache.stored[i] = input.ideal.clone();
                }
                self.cache.slot_of_viewpoint.insert(input.viewpoint.clone(), slot);
            }
            // Whether the plugin kept the input is unknown: send it whole next time.
            (_, Err(_)) => {
                self.cache.slot_of_viewpoint.remove(&input.viewpoint);
            }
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
    pub fn new(library: &PluginLibrary, params: &serde_json::Value, options: &InstanceOptions) -> Result<Self, HostError> {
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
