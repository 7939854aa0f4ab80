//! vlnbound plugin: vocab-mapper.
