use thiserror::Error;

/// Errors of the core model. Messages name the item at fault (scan, viewpoint, instr_id).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum CoreError {
    /// A viewpoint id that the scan's navigation graph does not contain.
    #[error("unknown viewpoint `{viewpoint}` in scan `{scan}`")]
    UnknownViewpoint {
        /// Scan id.
        scan: String,
        /// Viewpoint id.
        viewpoint: String,
    },
    /// Two consecutive distinct viewpoints of a trajectory that share no graph edge.
    #[error("{instr_id}: trajectory moves from `{from}` to `{to}` but scan `{scan}` has no edge between them")]
    NoEdge {
        /// Instruction id.
        instr_id: String,
        /// Scan id.
        scan: String,
        /// Source viewpoint.
        from: String,
        /// Target viewpoint.
        to: String,
    },
    /// A trajectory that does not begin at the episode's start viewpoint.
    #[error("{instr_id}: trajectory starts at `{found}` but the episode starts at `{expected}`")]
    WrongStart {
        /// Instruction id.
        instr_id: String,
        /// The episode's start viewpoint.
        expected: String,
        /// The trajectory's first viewpoint.
        found: String,
    },
    /// An empty trajectory.
    #[error("{instr_id}: trajectory is empty")]
    EmptyTrajectory {
        /// Instruction id.
        instr_id: String,
    },
    /// Two viewpoints that are not connected in the graph.
    #[error("scan `{scan}`: no path from `{from}` to `{to}`")]
    Unreachable {
        /// Scan id.
        scan: String,
        /// Source viewpoint.
        from: String,
        /// Target viewpoint.
        to: String,
    },
    /// A value outside its valid domain (NaN pose, negative size, ratio outside [0, 1], ...).
    #[error("invalid {what}: {detail}")]
    Invalid {
        /// What was invalid.
        what: String,
        /// Why.
        detail: String,
    },
}
