//! Sensor-visible objects: per-instance pixel counts over a turn, and the objects seen with at
//! least a given number of pixels (the sensor's "ideal observation").

use std::collections::BTreeMap;

use crate::Turn;

/// Pixels of one instance over a turn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InstancePixels {
    /// The instance id.
    pub instance: i32,
    /// The object-table index, when the instance is an object.
    pub object_index: Option<u32>,
    /// Pixels over all frames of the turn.
    pub pixels: u64,
}

/// Per-instance pixel counts of the ground-truth instance images over all frames, by instance
/// id (pixels without a return are not counted).
pub fn instance_pixel_counts(turn: &Turn) -> Vec<InstancePixels> {
    let mut counts: BTreeMap<i32, u64> = BTreeMap::new();
    for t in &turn.truth {
        for &id in &t.instance {
            if id >= 0 {
                *counts.entry(id).or_insert(0) += 1;
            }
        }
    }
    counts
        .into_iter()
        .map(|(instance, pixels)| InstancePixels {
            instance,
            object_index: u32::try_from(instance).ok().filter(|i| *i < turn.object_count),
            pixels,
        })
        .collect()
}

/// The object-table indices seen with at least `min_pixels` instance pixels over all frames of
/// the turn, ascending (the object table's order). Structure never appears.
pub fn visible_objects(turn: &Turn, min_pixels: u64) -> Vec<u32> {
    instance_pixel_counts(turn).into_iter().filter(|c| c.pixels >= min_pixels).filter_map(|c| c.object_index).collect()
}
