//! vlnbound plugin: ideal-masking.
