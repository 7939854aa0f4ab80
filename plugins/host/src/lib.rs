//! The plugin host: finds, loads and calls plugins through the C ABI, never crashing on a bad one.
