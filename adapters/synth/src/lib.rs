//! The embedded synthetic world: procedural houses, navigation graphs and R2R-style episodes.
