//! A perception plugin behind [`Perception`], with the input cache of the observe protocol.
//!
//! The ideal objects are most of a [`PerceptionInput`] and repeat on every visit of a
//! viewpoint; decoding them (dozens of strings) would dominate the cost of a call. So the
//! wrapper sends them once per viewpoint (`Store`), keeps its own copy, and on the next visit
//! sends only the fields that change (`Cached`) after checking that the ideal objects are
//! still equal. The plugin rebuilds the identical input either way.

use std::collections::BTreeMap;

use vlnbound_core::{EpisodeContext, ModuleError, Observation, Perception, PerceptionInput, SceneObject};
use vlnbound_plugin_sdk::PluginKind;
use vlnbound_plugin_sdk::abi::Method;
use vlnbound_plugin_sdk::wire::ObserveRequestRef;

use crate::instance::{InstanceOptions, RawInstance};
use crate::{HostError, PluginLibrary};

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
