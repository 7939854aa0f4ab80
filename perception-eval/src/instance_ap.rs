//! ScanNet instance AP over associated scenes, as mmdet3d's `evaluate_matches` and
//! `compute_averages` compute it.

use crate::instance_match::SceneMatches;
use crate::numpy::{mean_f64, nanmean};

/// Number of overlap thresholds: nine from 0.5 and 0.25 last.
pub(crate) const N_THRESHOLDS: usize = 10;

/// The overlap thresholds bit for bit as `np.append(np.arange(0.5, 0.95, 0.05), 0.25)`:
/// numpy fills a float range as `start + i * (x1 - start)` with `x1 = start + step`, so the
/// values are 0.5, 0.55, 0.6000000000000001, ..., 0.9000000000000004, then 0.25. A match
/// needs an overlap strictly above the threshold, so the rounding is visible (3/5 misses 0.6).
pub fn overlap_thresholds() -> [f64; N_THRESHOLDS] {
    let start = 0.5f64;
    let delta = (start + 0.05) - start;
    let mut t = [0.0; N_THRESHOLDS];
    for (i, v) in t.iter_mut().take(9).enumerate() {
        *v = if i == 0 {
            start
        } else if i == 1 {
            start + 0.05
        } else {
            start + i as f64 * delta
        };
    }
    t[9] = 0.25;
    t
}

/// One score entry of a class's precision/recall curve.
#[derive(Debug, Clone, Copy)]
struct Entry {
    positive: bool,
    score: f64,
}

/// AP per class slot and threshold (`ap[class][threshold]`); NaN for a class without GT.
pub(crate) fn evaluate_matches(
    scenes: &[SceneMatches],
    n_classes: usize,
    min_region_size: usize,
) -> Vec<[f64; N_THRESHOLDS]> {
    let thresholds = overlap_thresholds();
    let mut ap = vec![[f64::NAN; N_THRESHOLDS]; n_classes];
    for (ti, &th) in thresholds.iter().enumerate() {
        // mmdet3d keys this table by prediction file name and resets it per threshold only.
        let mut visited: Vec<Vec<bool>> = scenes.iter().map(|s| vec![false; s.preds.len()]).collect();
        for (class, row) in ap.iter_mut().enumerate() {
            let mut entries = Vec::new();
            let mut hard_false_negatives = 0usize;
            let (mut has_gt, mut has_pred) = (false, false);
            for (scene, seen) in scenes.iter().zip(visited.iter_mut()) {
                hard_false_negatives +=
                    class_in_scene(scene, seen, class, th, min_region_size, &mut entries, &mut has_gt, &mut has_pred);
            }
            row[ti] = if has_gt && has_pred {
                curve_ap(&entries, hard_false_negatives)
            } else if has_gt {
                0.0
            } else {
                f64::NAN
            };
        }
    }
    ap
}

fn overlap(intersection: usize, gt_count: usize, pred_count: usize) -> f64 {
    intersection as f64 / (gt_count + pred_count - intersection) as f64
}

/// One class in one scene at one threshold: appends its curve entries, returns its hard FNs.
#[allow(clippy::too_many_arguments)] // mirrors one loop body of evaluate_matches
fn class_in_scene(
    scene: &SceneMatches,
    visited: &mut [bool],
    class: usize,
    th: f64,
    min_region_size: usize,
    entries: &mut Vec<Entry>,
    has_gt: &mut bool,
    has_pred: &mut bool,
) -> usize {
    let is_gt =
        |g: &&crate::instance_match::GtEntry| g.class == class && g.id >= 1000 && g.vert_count >= min_region_size;
    let gts: Vec<_> = scene.gts.iter().filter(is_gt).collect();
    let preds: Vec<_> = scene.preds.iter().filter(|p| p.class == class).collect();
    *has_gt |= !gts.is_empty();
    *has_pred |= !preds.is_empty();
    let mut hard_false_negatives = 0;
    for gt in &gts {
        // (score, matched) of this GT; a second prediction above th is a false positive with the
        // lower score, and it is not marked used, so a later GT may still take it.
        let mut current: Option<f64> = None;
        for &(p, intersection) in &gt.matched_pred {
            let pred = &scene.preds[p];
            if visited[p] || overlap(intersection, gt.vert_count, pred.vert_count) <= th {
                continue;
            }
            match current {
                Some(score) => {
                    current = Some(score.max(pred.score));
                    entries.push(Entry { positive: false, score: score.min(pred.score) });
                }
                None => {
                    current = Some(pred.score);
                    visited[p] = true;
                }
            }
        }
        match current {
            Some(score) => entries.push(Entry { positive: true, score }),
            None => hard_false_negatives += 1,
        }
    }
    for pred in &preds {
        // Any GT of the class above th (used or not, small or group) excuses the prediction.
        let found = pred.matched_gt.iter().any(|&(g, n)| overlap(n, scene.gts[g].vert_count, pred.vert_count) > th);
        if found {
            continue;
        }
        let mut ignored = pred.void_intersection;
        for &(g, n) in &pred.matched_gt {
            let gt = &scene.gts[g];
            // Both rules can apply to one GT: a small group counts twice, as in mmdet3d.
            if gt.id < 1000 {
                ignored += n;
            }
            if gt.vert_count < min_region_size {
                ignored += n;
            }
        }
        if ignored as f64 / pred.vert_count as f64 <= th {
            entries.push(Entry { positive: false, score: pred.score });
        }
    }
    hard_false_negatives
}

/// mmdet3d's curve: at each distinct score t (ascending), precision and recall over the
/// entries scoring >= t, then the artificial point (p = 1, r = 0); AP = sum p_i (r_{i-1} -
/// r_{i+1}) / 2 with r_{-1} = r_0 and r_n = 0. No precision envelope.
fn curve_ap(entries: &[Entry], hard_false_negatives: usize) -> f64 {
    let mut sorted = entries.to_vec();
    sorted.sort_by(|a, b| a.score.total_cmp(&b.score));
    let total = sorted.len();
    let total_true = sorted.iter().filter(|e| e.positive).count();
    let mut precision = Vec::new();
    let mut recall = Vec::new();
    let mut true_below = 0usize;
    let mut i = 0;
    while i < total {
        let tp = total_true - true_below;
        let fp = total - i - tp;
        let fn_ = true_below + hard_false_negatives;
        precision.push(tp as f64 / (tp + fp) as f64);
        recall.push(tp as f64 / (tp + fn_) as f64);
        let score = sorted[i].score;
        // np.unique groups equal values (so 0.0 and -0.0 together), hence == and not total_cmp.
        while i < total && sorted[i].score == score {
            true_below += usize::from(sorted[i].positive);
            i += 1;
        }
    }
    precision.push(1.0);
    recall.push(0.0);
    let n = recall.len();
    let r = |k: isize| -> f64 {
        if k < 0 {
            recall[0]
        } else if k as usize >= n {
            0.0
        } else {
            recall[k as usize]
        }
    };
    (0..n).map(|k| precision[k] * (0.5 * r(k as isize - 1) - 0.5 * r(k as isize + 1))).sum()
}

/// AP, AP@50, AP@25 of one class: plain means (NaN stays NaN), as `compute_averages`.
pub(crate) fn class_averages(row: &[f64; N_THRESHOLDS]) -> (f64, f64, f64) {
    (mean_f64(&row[..9]), row[0], row[9])
}

/// Overall AP (over classes and the nine thresholds from 0.5), AP@50, AP@25: nanmeans.
pub(crate) fn overall_averages(ap: &[[f64; N_THRESHOLDS]]) -> (f64, f64, f64) {
    let all: Vec<f64> = ap.iter().flat_map(|row| row[..9].iter().copied()).collect();
    let at50: Vec<f64> = ap.iter().map(|row| row[0]).collect();
    let at25: Vec<f64> = ap.iter().map(|row| row[9]).collect();
    (nanmean(&all), nanmean(&at50), nanmean(&at25))
}
