//! What a plugin says about itself (JSON): the hello handshake, its kind and its manifest
//! (parameters, see [`crate::params`], and the control variable the analyses sweep).

use schemars::JsonSchema;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::abi::ABI_VERSION;
use crate::params::{ParamSpec, param_specs};

/// The features this SDK implements; the other side tolerates names it does not know.
pub const SDK_FEATURES: &[&str] = &["postcard-calls", "log-callback", "strict-params"];

/// The kind of module a plugin provides, one per core trait.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PluginKind {
    /// [`crate::core::Perception`].
    Perception,
    /// [`crate::core::Planner`].
    Planner,
    /// [`crate::core::Navigator`].
    Navigator,
    /// [`crate::core::VocabularyMapper`].
    Vocabulary,
}

impl PluginKind {
    /// The kind's name as written in manifests (`"perception"`).
    pub fn name(self) -> &'static str {
        match self {
            PluginKind::Perception => "perception",
            PluginKind::Planner => "planner",
            PluginKind::Navigator => "navigator",
            PluginKind::Vocabulary => "vocabulary",
        }
    }
}

impl std::fmt::Display for PluginKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What a plugin author writes about the plugin (see [`crate::PluginInfo::manifest`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Unique name by which experiment files and the CLI refer to the plugin (`"ideal-drift"`).
    pub name: String,
    /// The plugin's version (usually `env!("CARGO_PKG_VERSION")`).
    pub version: String,
    /// One-sentence description.
    pub description: String,
    /// Parameters, in the order they are documented.
    pub params: Vec<ParamSpec>,
    /// The parameter that sets a quantity the analyses draw curves over, if any. Left out of
    /// the JSON when absent, so manifests without one read as before.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub control: Option<Control>,
    /// What a perception plugin reads from its input: the harness renders sensor frames only
    /// for arms whose plugins need them. Left out of the JSON when `ideal` (the default).
    #[serde(default, skip_serializing_if = "Inputs::is_ideal")]
    pub inputs: Inputs,
}

/// What a perception plugin reads from its [`PerceptionInput`](crate::core::PerceptionInput).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Inputs {
    /// The ideal objects only (simulated perception); no frames are rendered for it.
    #[default]
    Ideal,
    /// Sensor frames only (a detector).
    Frames,
    /// Both (a detector that also reads the ideal objects, e.g. to label or to audit).
    Both,
}

impl Inputs {
    /// Whether sensor frames must be rendered for this plugin.
    pub fn needs_frames(self) -> bool {
        matches!(self, Inputs::Frames | Inputs::Both)
    }

    fn is_ideal(&self) -> bool {
        *self == Inputs::Ideal
    }
}

/// A quantity of perception quality the paper's curves are drawn over.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    /// The fraction of the ideal objects kept (missed detections), in `[0, 1]`.
    Retention,
    /// The IoU of each box with its ideal box (localisation error), in `[0, 1]`.
    Iou,
}

impl Quantity {
    /// Every quantity, in declaration order.
    pub const ALL: [Quantity; 2] = [Quantity::Retention, Quantity::Iou];
}

/// A plugin's control variable: which parameter sets which quantity. The harness reads an
/// arm's value of the quantity from that parameter, whatever the parameter is called.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Control {
    /// Key of the parameter (one of the manifest's parameters).
    pub param: String,
    /// What the parameter sets.
    pub quantity: Quantity,
}

impl Manifest {
    /// A manifest without parameters.
    pub fn new(name: &str, version: &str, description: &str) -> Self {
        Self {
            name: name.into(),
            version: version.into(),
            description: description.into(),
            params: Vec::new(),
            control: None,
            inputs: Inputs::Ideal,
        }
    }

    /// Sets the parameters to those of the parameter struct `P` (see [`param_specs`]): names,
    /// types, required keys and docs from its JSON Schema, defaults from `P::default()`.
    pub fn params_from<P: JsonSchema + Default + Serialize + DeserializeOwned>(mut self) -> Self {
        self.params = param_specs::<P>();
        self
    }

    /// Declares parameter `param` the control variable, setting `quantity`.
    pub fn control(mut self, param: &str, quantity: Quantity) -> Self {
        self.control = Some(Control { param: param.into(), quantity });
        self
    }

    /// Declares what the plugin reads (default: the ideal objects only).
    pub fn inputs(mut self, inputs: Inputs) -> Self {
        self.inputs = inputs;
        self
    }

    /// The parameter table made of the declared defaults (required parameters left out).
    pub fn defaults(&self) -> serde_json::Map<String, serde_json::Value> {
        self.params.iter().filter_map(|p| Some((p.name.clone(), p.default.clone()?))).collect()
    }
}

/// The first thing each side says: versions and features (unknown features are tolerated).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Hello {
    /// ABI version spoken.
    pub abi_version: u32,
    /// Version of the SDK (plugin side) or of the host crate (host side).
    pub version: String,
    /// Optional features implemented.
    #[serde(default)]
    pub features: Vec<String>,
}

impl Hello {
    /// The hello of this SDK.
    pub fn sdk() -> Self {
        Self {
            abi_version: ABI_VERSION,
            version: env!("CARGO_PKG_VERSION").into(),
            features: SDK_FEATURES.iter().map(|s| s.to_string()).collect(),
        }
    }
}

/// What `describe` returns: the plugin's hello, its kind and its manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PluginDescriptor {
    /// The plugin side of the handshake.
    pub hello: Hello,
    /// The kind the library exports (set by the export macro, not by the author).
    pub kind: PluginKind,
    /// The author's manifest.
    pub manifest: Manifest,
}

/// What `create` receives (JSON): the host's hello and the parameter table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CreateRequest {
    /// The host side of the handshake.
    pub host: Hello,
    /// The parameter table (a JSON object; the host converts the experiment file's TOML).
    pub params: serde_json::Value,
}
