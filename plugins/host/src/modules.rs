//! Loaded plugins behind the core traits, so the agent and the harness treat in-process and
//! plugin modules alike.
//!
//! Each wrapper offers `try_*` methods returning [`HostError`] (which tells a timeout from a
//! panic from a module error), and implements the core trait by converting that error into a
//! [`ModuleError`] whose message names the plugin and the method. The perception wrapper is in
//! `perception.rs` (it caches inputs).

use std::sync::atomic::{AtomicU64, Ordering};

use vlnbound_core::modules::{NavigatorInput, NavigatorOutput, PlanOutput};
use vlnbound_core::{EpisodeContext, ModuleError, Navigator, Planner, PlannerInput, VocabularyMapper};
use vlnbound_plugin_sdk::PluginKind;
use vlnbound_plugin_sdk::abi::Method;
use vlnbound_plugin_sdk::wire::MapRequest;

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
