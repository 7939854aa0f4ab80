//! Per-category object sizes, measured on annotated scans (see `scripts/derive_synth_sizes.py`).

use std::collections::BTreeMap;
use std::sync::OnceLock;

use serde::Deserialize;

use crate::SynthError;
use crate::rng::{SynthRng, uniform};

/// The embedded size table, written by `scripts/derive_synth_sizes.py`.
const SIZES_JSON: &str = include_str!("../data/category_sizes.json");

/// Quartiles of one dimension, metres.
#[derive(Debug, Clone, Copy, Deserialize)]
pub struct Quartiles {
    /// 25th percentile.
    pub p25: f64,
    /// Median.
    pub median: f64,
    /// 75th percentile.
    pub p75: f64,
}

/// Size statistics and labels of one synthetic category (a Matterport raw label).
#[derive(Debug, Clone, Deserialize)]
pub struct CategorySize {
    /// The mpcat40 category the raw label maps to.
    pub mpcat40: String,
    /// The NYU40 class, if mapped.
    pub nyu40: Option<String>,
    /// Number of annotated boxes measured (0 for a prior).
    pub samples: u32,
    /// `measured`, `measured, partly prior` or `prior`.
    pub source: String,
    /// Long horizontal side.
    pub length_m: Quartiles,
    /// Short horizontal side.
    pub depth_m: Quartiles,
    /// Height.
    pub height_m: Quartiles,
}

#[derive(Deserialize)]
struct SizesFile {
    categories: BTreeMap<String, CategorySize>,
}

static TABLE: OnceLock<Result<BTreeMap<String, CategorySize>, String>> = OnceLock::new();

/// The size table of every synthetic category, keyed by raw label.
pub fn category_sizes() -> Result<&'static BTreeMap<String, CategorySize>, SynthError> {
    let t = TABLE.get_or_init(|| {
        serde_json::from_str::<SizesFile>(SIZES_JSON)
            .map(|f| f.categories)
            .map_err(|e| format!("{}:{}: {e}", e.line(), e.column()))
    });
    t.as_ref().map_err(|e| SynthError::Sizes(e.clone()))
}

/// The entry of `raw_name`, or an error naming it.
pub(crate) fn entry(raw_name: &str) -> Result<&'static CategorySize, SynthError> {
    category_sizes()?.get(raw_name).ok_or_else(|| SynthError::Sizes(format!("no category `{raw_name}`")))
}

/// Draws one dimension: uniform between the quartiles, widened to at least +-5 % of the median
/// so that categories measured once still vary.
fn draw(rng: &mut SynthRng, q: &Quartiles) -> f64 {
    let lo = q.p25.min(q.median * 0.95);
    let hi = q.p75.max(q.median * 1.05);
    uniform(rng, lo, hi)
}

/// A drawn size: (long horizontal side, short horizontal side, height), metres.
pub(crate) fn sample(rng: &mut SynthRng, raw_name: &str) -> Result<(f64, f64, f64), SynthError> {
    let e = entry(raw_name)?;
    let l = draw(rng, &e.length_m);
    let d = draw(rng, &e.depth_m);
    let h = draw(rng, &e.height_m);
    Ok((l.max(d), l.min(d), h))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_parses_and_maps_every_category() {
        let t = category_sizes().unwrap();
        assert!(t.len() >= 30);
        let door = &t["door"];
        assert_eq!(door.mpcat40, "door");
        // A door is thin across the wall: the short side is far below the long side and height.
        assert!(door.depth_m.median < 0.5 * door.length_m.median && door.depth_m.median < door.height_m.median);
        for (name, c) in t {
            assert!(c.length_m.median >= c.depth_m.median * 0.5, "{name}");
            assert!(c.height_m.median > 0.0 && c.height_m.median < 3.5, "{name}");
        }
    }
}
