//! The `ideal-masking` perception module.

use std::cell::RefCell;
use std::collections::HashMap;

use vlnbound_plugin_sdk::core::text::singular_tokens;
use vlnbound_plugin_sdk::core::{Detection, EpisodeContext, ModuleError, Observation, Perception, PerceptionInput};
use vlnbound_plugin_sdk::{Manifest, PluginInfo};

use crate::order::{
    category_tokens, distance_order, instruction_first_order_by, kept_count, mentioned_tokens, name_tokens, random_key,
    random_order,
};
use crate::params::{MaskOrder, MaskingParams};

/// Ideal perception with missed detections.
///
/// At each viewpoint the objects of [`PerceptionInput::ideal`] are put in the fixed order of
/// [`MaskingParams::order`] and the first `K = round(rho * N)` are kept, as ideal detections
/// (`matterport-raw` labels) in that order. The instruction (for `instruction-first`) and the
/// episode seed (for `random`) come from [`Perception::reset`]; before any reset the
/// instruction is empty and the episode seed 0.
#[derive(Debug, Clone)]
pub struct IdealMasking {
    params: MaskingParams,
    instruction_tokens: Vec<String>,
    episode_seed: u64,
    /// Whether the instruction mentions each object, by object id; an episode stays in one
    /// scan, so ids are unique here, and the cache is cleared on reset.
    mentions: RefCell<HashMap<String, bool>>,
    /// Tokens of each raw name and of each category seen so far (kept across episodes: they
    /// do not depend on the instruction).
    tokens: RefCell<(TokenCache, TokenCache)>,
}

/// Tokens by the text they were computed from.
type TokenCache = HashMap<String, Vec<String>>;

impl IdealMasking {
    /// A module with checked parameters.
    pub fn new(params: MaskingParams) -> Result<Self, ModuleError> {
        params.validate()?;
        Ok(Self {
            params,
            instruction_tokens: Vec::new(),
            episode_seed: 0,
            mentions: RefCell::new(HashMap::new()),
            tokens: RefCell::new((HashMap::new(), HashMap::new())),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &MaskingParams {
        &self.params
    }

    /// The full fixed order of `input.ideal` (indices), before truncation.
    pub fn fixed_order(&self, input: &PerceptionInput) -> Vec<usize> {
        match self.params.order {
            MaskOrder::InstructionFirst => {
                let mut cache = self.mentions.borrow_mut();
                let mut tokens = self.tokens.borrow_mut();
                let (names, categories) = &mut *tokens;
                instruction_first_order_by(&input.ideal, &input.position_in_world, |o| {
                    if let Some(&m) = cache.get(o.id.as_str()) {
                        return m;
                    }
                    if !names.contains_key(&o.raw_name) {
                        names.insert(o.raw_name.clone(), name_tokens(&o.raw_name));
                    }
                    if !categories.contains_key(&o.category) {
                        categories.insert(o.category.clone(), category_tokens(&o.category));
                    }
                    let m = mentioned_tokens(&names[&o.raw_name], &categories[&o.category], &self.instruction_tokens);
                    cache.insert(o.id.clone(), m);
                    m
                })
            }
            MaskOrder::Distance => distance_order(&input.ideal, &input.position_in_world),
            MaskOrder::Random => random_order(
                &input.ideal,
                random_key(&input.scan, &input.viewpoint, self.params.seed, self.episode_seed),
            ),
        }
    }

    /// The indices of the kept objects, in the fixed order.
    pub fn kept(&self, input: &PerceptionInput) -> Vec<usize> {
        let mut order = self.fixed_order(input);
        order.truncate(kept_count(self.params.retention, order.len()));
        order
    }
}

impl Perception for IdealMasking {
    fn reset(&mut self, ctx: &EpisodeContext) -> Result<(), ModuleError> {
        self.instruction_tokens = singular_tokens(&ctx.instruction);
        self.episode_seed = ctx.seed;
        self.mentions.get_mut().clear();
        Ok(())
    }

    fn observe(&mut self, input: &PerceptionInput) -> Result<Observation, ModuleError> {
        let detections = self.kept(input).into_iter().map(|i| Detection::ideal(&input.ideal[i])).collect();
        Ok(Observation { vocabulary: "matterport-raw".into(), detections })
    }
}

impl PluginInfo for IdealMasking {
    fn manifest() -> Manifest {
        crate::params::manifest()
    }

    fn from_params(params: &serde_json::Value) -> Result<Self, ModuleError> {
        Self::new(MaskingParams::from_table(params)?)
    }
}
