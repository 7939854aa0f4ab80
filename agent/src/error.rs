use thiserror::Error;
use vlnbound_core::ModuleError;

/// Errors of the agent crate: invalid configurations, named by their key.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum AgentError {
    /// A configuration value outside its valid domain.
    #[error("invalid {component} parameter `{key}`: {detail}")]
    BadParameter {
        /// The component (`loop`, `navigator`, `landmark planner`, ...).
        component: &'static str,
        /// The key at fault.
        key: &'static str,
        /// Why it is invalid.
        detail: String,
    },
    /// A navigation graph and an object table of different scans were put into one scene.
    #[error("scene mismatch: navigation graph of scan `{graph_scan}` with object table of scan `{objects_scan}`")]
    SceneMismatch {
        /// Scan of the graph.
        graph_scan: String,
        /// Scan of the object table.
        objects_scan: String,
    },
}

impl AgentError {
    pub(crate) fn bad(component: &'static str, key: &'static str, detail: impl Into<String>) -> Self {
        AgentError::BadParameter { component, key, detail: detail.into() }
    }
}

impl From<AgentError> for ModuleError {
    fn from(e: AgentError) -> Self {
        ModuleError::bad_parameters(e.to_string())
    }
}
