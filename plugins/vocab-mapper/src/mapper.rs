//! The [`VocabMapper`]: labels of a named vocabulary onto the navigation vocabulary.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use vlnbound_plugin_sdk::core::{ModuleError, VocabularyMapper};
use vlnbound_plugin_sdk::{Manifest, PluginInfo, parse_params};

use crate::tables::{Tables, Verdict, key};

/// The plugin's name in manifests, experiment files and error messages.
pub const PLUGIN_NAME: &str = "vocab-mapper";

/// The vocabularies with a table of their own; [`VOCABULARIES`] adds `instruction` and `nav`.
pub const TABLE_VOCABULARIES: [&str; 5] = ["scannet20", "scannet200", "nyu40", "mpcat40", "matterport-raw"];

/// Every vocabulary name the mapper knows.
pub const VOCABULARIES: [&str; 7] =
    ["scannet20", "scannet200", "nyu40", "mpcat40", "matterport-raw", "instruction", "nav"];

/// What to do with a label no table or alias rule knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Unknown {
    /// Drop it (`None`): only navigation terms come out.
    #[default]
    Drop,
    /// Pass it through, normalised (`"Gizmo_2"` -> `"gizmo"`). Explicitly dropped labels
    /// (walls, floors, catch-alls) stay dropped.
    Pass,
}

/// The parameter table; the manifest's parameter list is derived from it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// Labels no table or alias knows: "drop" them or "pass" them through normalised.
    #[serde(default)]
    pub unknown: Unknown,
    /// Keep only the K navigation terms R2R train instructions mention most (the core
    /// vocabulary, `data/nav_term_ranking.tsv`); detections of other terms are dropped.
    /// Instruction words are mapped as always. Absent: every term.
    #[serde(default)]
    pub core_k: Option<usize>,
}

/// The manifest: name, version, description and the parameters of [`Params`].
pub fn manifest() -> Manifest {
    Manifest::new(
        PLUGIN_NAME,
        env!("CARGO_PKG_VERSION"),
        "Maps detector vocabularies (ScanNet20/200, NYU40, mpcat40, raw Matterport) and instruction words onto the navigation vocabulary.",
    )
    .params_from::<Params>()
}

/// Maps labels onto the navigation vocabulary with the embedded tables.
///
/// `map(vocabulary, label)`:
/// 1. the label's key (normalised, singular) is looked up; empty labels and explicitly dropped
///    labels (walls, floors, door knobs, `otherprop`, ...) give `None`;
/// 2. `nav`: a navigation term maps to itself; `instruction`: a term or alias (`couch` ->
///    `sofa`), else the longest trailing run of words that is one (`white couch` -> `sofa`);
///    a table vocabulary (`scannet20`, `scannet200`, `nyu40`, `mpcat40`, `matterport-raw`):
///    the table's row, else the alias rules as for `instruction`; a vocabulary name not in
///    [`VOCABULARIES`]: the alias rules;
/// 3. a label nothing knows follows the `unknown` parameter.
///
/// Vocabulary names are compared case-insensitively, with `_` for `-`.
#[derive(Debug, Clone)]
pub struct VocabMapper {
    params: Params,
    tables: &'static Tables,
    /// With `core_k`: the terms kept for detector vocabularies.
    core: Option<&'static std::collections::HashSet<&'static str>>,
}

impl VocabMapper {
    /// A mapper with the given parameters.
    pub fn new(params: Params) -> Result<Self, ModuleError> {
        let tables = Tables::embedded()
            .map_err(|e| ModuleError::failed(format!("plugin `{PLUGIN_NAME}`: embedded table: {e}")))?;
        let core = match params.core_k {
            None => None,
            Some(k) => Some(core_set(k).map_err(|why| {
                ModuleError::bad_parameters(format!("plugin `{PLUGIN_NAME}`: parameter `core_k`: {why}"))
            })?),
        };
        Ok(Self { params, tables, core })
    }

    /// The parameters.
    pub fn params(&self) -> Params {
        self.params
    }

    /// The embedded tables.
    pub fn tables(&self) -> &'static Tables {
        self.tables
    }

    /// Whether `vocabulary` is one of [`VOCABULARIES`].
    pub fn knows_vocabulary(vocabulary: &str) -> bool {
        VOCABULARIES.contains(&canonical_vocabulary(vocabulary).as_str())
    }

    /// The verdict of the tables and alias rules, before the `unknown` policy: `None` when
    /// nothing knows the label.
    pub fn lookup(&self, vocabulary: &str, label: &str) -> Option<Verdict<'static>> {
        let k = key(label);
        if k.is_empty() || self.tables.is_dropped(&k) {
            return Some(Verdict::Dropped);
        }
        match canonical_vocabulary(vocabulary).as_str() {
            "nav" => self.tables.term(&k).map(Verdict::Term),
            "instruction" => self.tables.by_alias(&k),
            v => self.tables.in_table(v, &k).or_else(|| self.tables.by_alias(&k)),
        }
    }
}

fn canonical_vocabulary(vocabulary: &str) -> String {
    vocabulary.trim().to_ascii_lowercase().replace('_', "-")
}

/// The core set of `k` terms, built once per `k` per process (mappers are built per worker).
fn core_set(k: usize) -> Result<&'static std::collections::HashSet<&'static str>, String> {
    use std::collections::{BTreeMap, HashSet};
    use std::sync::Mutex;
    static SETS: Mutex<BTreeMap<usize, &'static HashSet<&'static str>>> = Mutex::new(BTreeMap::new());
    let mut sets = SETS.lock().unwrap_or_else(|p| p.into_inner());
    if let Some(set) = sets.get(&k) {
        return Ok(set);
    }
    // At most one leaked set per distinct K in a process (a sweep has a handful).
    let set: &'static HashSet<&'static str> = Box::leak(Box::new(crate::core_vocabulary::core_terms(k)?));
    sets.insert(k, set);
    Ok(set)
}

impl VocabularyMapper for VocabMapper {
    fn map(&self, vocabulary: &str, label: &str) -> Option<String> {
        match self.lookup(vocabulary, label) {
            // The core vocabulary limits what a detector reports, not what instructions say.
            Some(Verdict::Term(t))
                if self.core.is_some_and(|core| !core.contains(t))
                    && canonical_vocabulary(vocabulary) != "instruction" =>
            {
                None
            }
            Some(Verdict::Term(t)) => Some(t.to_string()),
            Some(Verdict::Dropped) => None,
            None => match self.params.unknown {
                Unknown::Drop => None,
                Unknown::Pass => Some(key(label)),
            },
        }
    }
}

impl PluginInfo for VocabMapper {
    fn manifest() -> Manifest {
        manifest()
    }

    fn from_params(params: &serde_json::Value) -> Result<Self, ModuleError> {
        Self::new(parse_params(PLUGIN_NAME, params)?)
    }
}
