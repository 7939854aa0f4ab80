//! The plugin SDK: the versioned C ABI, serialization across it, and the export macro.
