//! Per-scene association of GT instances and predicted masks, as mmdet3d's
//! `assign_instances_for_scan` (+ `util_3d.get_instances`) builds it.

use std::collections::BTreeMap;

/// What a GT id means to the evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum GtRole {
    /// Not an evaluated class: the points count as void.
    Void,
    /// Id 0 when class 0 is in the table: neither an instance nor void (mmdet3d skips id 0).
    Background,
    /// An instance of class slot `class`; ids under 1000 are "groups" (only possible when
    /// class 0 is in the table), which never become GT but excuse false positives.
    Instance {
        /// Index into the evaluated classes.
        class: usize,
    },
}

/// A GT instance and the predictions that touch it (in prediction order).
#[derive(Debug, Clone)]
pub(crate) struct GtEntry {
    pub(crate) id: u32,
    pub(crate) class: usize,
    pub(crate) vert_count: usize,
    /// (prediction index in the scene's kept predictions, intersection).
    pub(crate) matched_pred: Vec<(usize, usize)>,
}

/// A kept prediction (label known, at least `min_region_size` points).
#[derive(Debug, Clone)]
pub(crate) struct PredEntry {
    pub(crate) class: usize,
    pub(crate) score: f64,
    pub(crate) vert_count: usize,
    pub(crate) void_intersection: usize,
    /// (GT index, intersection) over the GT instances of the prediction's class.
    pub(crate) matched_gt: Vec<(usize, usize)>,
}

/// One scene's association.
#[derive(Debug, Clone, Default)]
pub(crate) struct SceneMatches {
    /// GT instances in ascending id order (`np.unique`), groups and small ones included.
    pub(crate) gts: Vec<GtEntry>,
    pub(crate) preds: Vec<PredEntry>,
}

/// A predicted mask: class slot, score, sorted point indices.
#[derive(Debug, Clone)]
pub(crate) struct MaskPred<'a> {
    pub(crate) class: usize,
    pub(crate) score: f64,
    pub(crate) mask: &'a [u32],
}

const VOID: usize = usize::MAX;
const NOTHING: usize = usize::MAX - 1;

/// Associates one scene. `role` classifies each GT id; predictions under `min_region_size`
/// points are dropped before anything else, as mmdet3d does.
pub(crate) fn assign_scene(
    gt_ids: &[u32],
    preds: &[MaskPred<'_>],
    role: impl Fn(u32) -> GtRole,
    min_region_size: usize,
) -> SceneMatches {
    let mut counts: BTreeMap<u32, usize> = BTreeMap::new();
    for &id in gt_ids {
        *counts.entry(id).or_default() += 1;
    }
    let mut slot_of_id: BTreeMap<u32, usize> = BTreeMap::new();
    let mut scene = SceneMatches::default();
    for (&id, &vert_count) in &counts {
        match role(id) {
            GtRole::Void => {
                slot_of_id.insert(id, VOID);
            }
            GtRole::Background => {
                slot_of_id.insert(id, NOTHING);
            }
            GtRole::Instance { class } => {
                slot_of_id.insert(id, scene.gts.len());
                scene.gts.push(GtEntry { id, class, vert_count, matched_pred: Vec::new() });
            }
        }
    }
    let slot: Vec<usize> = gt_ids.iter().map(|id| slot_of_id.get(id).copied().unwrap_or(NOTHING)).collect();
    for pred in preds {
        if pred.mask.len() < min_region_size {
            continue;
        }
        let mut void_intersection = 0;
        let mut inter: BTreeMap<usize, usize> = BTreeMap::new();
        for &p in pred.mask {
            match slot.get(p as usize).copied().unwrap_or(NOTHING) {
                VOID => void_intersection += 1,
                NOTHING => {}
                g => *inter.entry(g).or_default() += 1,
            }
        }
        let pred_index = scene.preds.len();
        let mut matched_gt = Vec::new();
        for (g, n) in inter {
            if scene.gts[g].class == pred.class {
                matched_gt.push((g, n));
                scene.gts[g].matched_pred.push((pred_index, n));
            }
        }
        scene.preds.push(PredEntry {
            class: pred.class,
            score: pred.score,
            vert_count: pred.mask.len(),
            void_intersection,
            matched_gt,
        });
    }
    scene
}

#[cfg(test)]
mod tests {
    use super::*;

    fn role(id: u32) -> GtRole {
        match id / 1000 {
            3 => GtRole::Instance { class: 0 },
            4 => GtRole::Instance { class: 1 },
            _ => GtRole::Void,
        }
    }

    #[test]
    fn gts_sorted_by_id_and_only_same_class_links() {
        let ids = [4001, 4001, 3002, 3002, 3001, 0, 7000];
        let mask: Vec<u32> = (0..7).collect();
        let preds = [MaskPred { class: 0, score: 0.5, mask: &mask }];
        let s = assign_scene(&ids, &preds, role, 1);
        let order: Vec<u32> = s.gts.iter().map(|g| g.id).collect();
        assert_eq!(order, [3001, 3002, 4001]);
        assert_eq!(s.preds[0].matched_gt, [(0, 1), (1, 2)]);
        assert_eq!(s.preds[0].void_intersection, 2); // id 0 and class 7 are void
        assert!(s.gts[2].matched_pred.is_empty());
    }

    #[test]
    fn small_predictions_are_dropped_before_numbering() {
        let ids = [3001; 4];
        let (small, big) = ([0u32], [0u32, 1, 2]);
        let preds = [MaskPred { class: 0, score: 0.9, mask: &small }, MaskPred { class: 0, score: 0.1, mask: &big }];
        let s = assign_scene(&ids, &preds, role, 2);
        assert_eq!(s.preds.len(), 1);
        assert_eq!(s.gts[0].matched_pred, [(0, 3)]);
    }
}
