//! vlnbound plugin: ideal-drift.
