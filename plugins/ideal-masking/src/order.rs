//! The fixed ordering of a viewpoint's ideal objects, and how many of them are kept.
//!
//! Every order is a total order that does not depend on the order objects arrive in (ties are
//! broken by object id, then by input position for duplicate ids), and none depends on the
//! retention ratio, so truncating it gives the nested-subset property
//! `rho_1 < rho_2 => O(rho_1)` is a prefix of `O(rho_2)`.

use std::cmp::Ordering;

use nalgebra::Point3;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use vlnbound_plugin_sdk::core::SceneObject;
use vlnbound_plugin_sdk::core::hash::stable_hash;
use vlnbound_plugin_sdk::core::text::{contains_phrase, contains_tokens, normalize_label, singular_tokens};

/// Category names that describe nothing, so an instruction word never "mentions" them.
const NON_DESCRIPTIVE_CATEGORIES: [&str; 5] = ["unknown", "void", "misc", "objects", "unlabeled"];

/// Relative nudge applied to `rho * N` before rounding, so that products that should be exact
/// halves or integers (`0.35 * 10 = 3.4999999999999996`) round as a person computes by hand.
const ROUNDING_NUDGE: f64 = 1e-9;

/// `K = round(rho * N)`, halves rounded away from zero (up), clamped to `[0, N]`.
///
/// The product is nudged up by a relative `1e-9` first, so `rho` written as a short decimal
/// gives the hand-computed `K` (`0.35 * 10 -> 4`, `0.29 * 100 -> 29`); a `rho` given to more
/// than ~9 significant digits may differ from exact rational rounding. NaN or `rho <= 0`
/// keeps nothing.
pub fn kept_count(retention: f64, n: usize) -> usize {
    if n == 0 || retention.is_nan() || retention <= 0.0 {
        return 0;
    }
    let x = retention * n as f64;
    let k = (x + x * ROUNDING_NUDGE).round();
    if k >= n as f64 { n } else { k as usize }
}

/// Whether the instruction (as [`singular_tokens`](vlnbound_plugin_sdk::core::text::singular_tokens))
/// mentions the object by raw name or by category, compared as normalised singular phrases.
pub fn mentioned(object: &SceneObject, instruction_tokens: &[String]) -> bool {
    if contains_phrase(instruction_tokens, &normalize_label(&object.raw_name)) {
        return true;
    }
    let category = normalize_label(&object.category);
    !NON_DESCRIPTIVE_CATEGORIES.contains(&category.as_str()) && contains_phrase(instruction_tokens, &category)
}

/// The singular tokens of a raw name as [`mentioned`] compares it (normalised first).
pub fn name_tokens(raw_name: &str) -> Vec<String> {
    singular_tokens(&normalize_label(raw_name))
}

/// The singular tokens of a category as [`mentioned`] compares it: empty (never mentioned)
/// for the non-descriptive categories.
pub fn category_tokens(category: &str) -> Vec<String> {
    let c = normalize_label(category);
    if NON_DESCRIPTIVE_CATEGORIES.contains(&c.as_str()) { Vec::new() } else { singular_tokens(&c) }
}

/// [`mentioned`] with the object's name and category tokenised by [`name_tokens`] and
/// [`category_tokens`].
pub fn mentioned_tokens(name_tokens: &[String], category_tokens: &[String], instruction_tokens: &[String]) -> bool {
    contains_tokens(instruction_tokens, name_tokens) || contains_tokens(instruction_tokens, category_tokens)
}

/// Indices of `objects` by Euclidean distance from `camera_in_world` to the box centre,
/// ties by id.
pub fn distance_order(objects: &[SceneObject], camera_in_world: &Point3<f64>) -> Vec<usize> {
    let distance: Vec<f64> = objects.iter().map(|o| (o.bbox.center - camera_in_world).norm()).collect();
    sorted_indices(objects, |a, b| distance[a].total_cmp(&distance[b]))
}

/// Indices of `objects`: those the instruction mentions first, then the rest, each group by
/// distance, ties by id.
pub fn instruction_first_order(
    objects: &[SceneObject],
    camera_in_world: &Point3<f64>,
    instruction_tokens: &[String],
) -> Vec<usize> {
    instruction_first_order_by(objects, camera_in_world, |o| mentioned(o, instruction_tokens))
}

/// [`instruction_first_order`] with the mention test given as a function (so callers can
/// memoise it per object).
pub fn instruction_first_order_by(
    objects: &[SceneObject],
    camera_in_world: &Point3<f64>,
    mut is_mentioned: impl FnMut(&SceneObject) -> bool,
) -> Vec<usize> {
    let distance: Vec<f64> = objects.iter().map(|o| (o.bbox.center - camera_in_world).norm()).collect();
    let unmentioned: Vec<bool> = objects.iter().map(|o| !is_mentioned(o)).collect();
    sorted_indices(objects, |a, b| unmentioned[a].cmp(&unmentioned[b]).then(distance[a].total_cmp(&distance[b])))
}

/// Indices of `objects` in a fixed pseudo-random permutation: sorted by id, then shuffled
/// by a ChaCha8 RNG seeded with `key` (see [`random_key`]).
pub fn random_order(objects: &[SceneObject], key: u64) -> Vec<usize> {
    let mut order = sorted_indices(objects, |_, _| Ordering::Equal);
    order.shuffle(&mut ChaCha8Rng::seed_from_u64(key));
    order
}

/// The RNG seed of the random order at one viewpoint: a stable hash of the scan, the
/// viewpoint, the plugin's seed and the episode's seed.
pub fn random_key(scan: &str, viewpoint: &str, plugin_seed: u64, episode_seed: u64) -> u64 {
    stable_hash(&[
        b"ideal-masking",
        scan.as_bytes(),
        viewpoint.as_bytes(),
        &plugin_seed.to_le_bytes(),
        &episode_seed.to_le_bytes(),
    ])
}

/// Indices sorted by `primary`, then by object id, then by position.
fn sorted_indices(objects: &[SceneObject], primary: impl Fn(usize, usize) -> Ordering) -> Vec<usize> {
    let mut order: Vec<usize> = (0..objects.len()).collect();
    order.sort_by(|&a, &b| primary(a, b).then_with(|| objects[a].id.cmp(&objects[b].id)).then(a.cmp(&b)));
    order
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `round(i * n / d)` with halves up, in exact integer arithmetic.
    fn by_hand(i: usize, d: usize, n: usize) -> usize {
        (2 * i * n + d) / (2 * d)
    }

    #[test]
    fn kept_count_matches_hand_rounding() {
        let table = [
            (0.15, 10, 2),
            (0.35, 10, 4),
            (0.25, 10, 3),
            (0.45, 10, 5),
            (0.05, 10, 1),
            (0.29, 100, 29),
            (0.7, 10, 7),
            (0.1, 3, 0),
            (0.5, 1, 1),
            (0.5, 3, 2),
            (0.01, 50, 1),
            (0.0, 9, 0),
            (1.0, 9, 9),
            (0.3, 0, 0),
        ];
        for (rho, n, k) in table {
            assert_eq!(kept_count(rho, n), k, "rho {rho} N {n}");
        }
        assert_eq!(kept_count(f64::NAN, 5), 0);
    }

    #[test]
    fn kept_count_equals_exact_rational_rounding_on_decimal_grids() {
        for d in [10, 20, 100, 1000] {
            for i in 0..=d {
                // The decimal a person writes: "0.29" parses to the f64 nearest 29/100.
                let rho: f64 = format!("{}", i as f64 / d as f64).parse().unwrap();
                for n in 0..=300 {
                    assert_eq!(kept_count(rho, n), by_hand(i, d, n), "rho {rho} ({i}/{d}) N {n}");
                }
            }
        }
    }

    #[test]
    fn pre_tokenised_mention_test_agrees_with_mentioned() {
        use vlnbound_plugin_sdk::core::{BoxProvenance, OrientedBox};
        let instruction =
            singular_tokens("Walk past the sliding doors and the Kitchen Counter, then stop by the misc chairs.");
        let cases = [
            ("sliding#door", "door"),
            ("counter", "kitchen counter"),
            ("stool", "misc"),
            ("chair_2", "chair"),
            ("lamp", "lighting"),
            ("objects", "objects"),
        ];
        for (raw, category) in cases {
            let o = SceneObject {
                id: raw.into(),
                raw_name: raw.into(),
                category: category.into(),
                nyu40: None,
                bbox: OrientedBox::axis_aligned(Point3::origin(), nalgebra::Vector3::new(1.0, 1.0, 1.0)),
                provenance: BoxProvenance::Estimated,
                visible_from: Vec::new(),
            };
            assert_eq!(
                mentioned_tokens(&name_tokens(raw), &category_tokens(category), &instruction),
                mentioned(&o, &instruction),
                "{raw} / {category}"
            );
        }
    }
}
