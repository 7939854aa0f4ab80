//! The perception audit: how a real detector's output compares with the ideal observation at the
//! same viewpoint, in the two quantities the simulated studies control.
//!
//! The paper places its ESAM variants on the retention axis by AP@0.25 (missed detections, loose
//! localisation) and on the drift axis by the instance-level box IoU (for each ground-truth
//! instance, the largest IoU with a prediction of the same class, averaged over instances). The
//! audit measures, per time node and with labels of both sides mapped to the navigation vocabulary:
//! - `matched_25`: ideal objects matched one-to-one (greedily, highest IoU first) by a detection
//!   of the same label with IoU >= 0.25. `matched_25 / ideal` is the measured retention (recall at
//!   0.25; for `ideal-masking` it is `rho` up to rounding), `matched_25 / detections` the
//!   precision, which shows the false positives that retention does not model;
//! - `iou_sum`: the paper's instance IoU summed over the ideal objects (0 for one never matched);
//!   `iou_sum / ideal` is the measured IoU (`phi` for `ideal-drift` with every object kept);
//! - `aspect_log_sum`: over the matched pairs, the shape error [`aspect_log_ratio`] (0 for the
//!   same proportions, whatever the scale); `aspect_log_sum / matched_25` is the mean, and
//!   [`aspect_factor`] turns it into the one-axis stretch at fixed volume that `ideal-aspect`
//!   applies, so the audit of that plugin recovers its factor;
//! - `unmapped`: detections the vocabulary mapper gave no navigation term (a label it drops or
//!   does not know), by label, so a detector whose label set the mapper does not cover shows up
//!   instead of silently losing its detections.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use vlnbound_core::geometry::iou;
use vlnbound_core::{Detection, OrientedBox};

/// The IoU a detection needs to count as retaining an ideal object (the paper's AP@0.25 threshold).
pub const MATCH_IOU: f64 = 0.25;

/// Audit counts, of one time node or summed over an episode.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PerceptionAudit {
    /// Ideal objects whose label the vocabulary maps.
    pub ideal: u32,
    /// Detections after vocabulary mapping.
    pub detections: u32,
    /// Ideal objects matched one-to-one by a same-label detection with IoU >= [`MATCH_IOU`].
    pub matched_25: u32,
    /// Sum over the ideal objects of the largest IoU with a same-label detection.
    pub iou_sum: f64,
    /// Sum over the matched pairs of [`aspect_log_ratio`]. Absent (0) in records written
    /// before it was measured.
    #[serde(default)]
    pub aspect_log_sum: f64,
    /// Detections the vocabulary mapper dropped (no navigation term for their label), by the
    /// label as perception gave it. Absent in records written before it was counted.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub unmapped: BTreeMap<String, u32>,
}

impl PerceptionAudit {
    /// Adds another audit's counts.
    pub fn add(&mut self, other: &PerceptionAudit) {
        self.ideal += other.ideal;
        self.detections += other.detections;
        self.matched_25 += other.matched_25;
        self.iou_sum += other.iou_sum;
        self.aspect_log_sum += other.aspect_log_sum;
        for (label, n) in &other.unmapped {
            *self.unmapped.entry(label.clone()).or_default() += n;
        }
    }

    /// Detections the mapper dropped, over every label.
    pub fn unmapped_total(&self) -> u64 {
        self.unmapped.values().map(|&n| u64::from(n)).sum()
    }

    /// Audits `detections` against `ideal` (label, box) pairs, labels already mapped.
    pub fn of(ideal: &[(&str, &OrientedBox)], detections: &[Detection]) -> Self {
        let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
        let mut iou_sum = 0.0;
        for (i, (label, bbox)) in ideal.iter().enumerate() {
            let mut best = 0.0f64;
            for (j, d) in detections.iter().enumerate() {
                if d.label != *label {
                    continue;
                }
                let v = iou(bbox, &d.bbox);
                best = best.max(v);
                if v >= MATCH_IOU {
                    pairs.push((v, i, j));
                }
            }
            iou_sum += best;
        }
        // Highest IoU first; indices break ties so the result never depends on sort stability.
        pairs.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
        let (mut ideal_used, mut det_used) = (vec![false; ideal.len()], vec![false; detections.len()]);
        let mut matched = 0u32;
        let mut aspect_log_sum = 0.0;
        for (_, i, j) in pairs {
            if !ideal_used[i] && !det_used[j] {
                ideal_used[i] = true;
                det_used[j] = true;
                matched += 1;
                aspect_log_sum += aspect_log_ratio(ideal[i].1, &detections[j].bbox);
            }
        }
        PerceptionAudit {
            ideal: ideal.len() as u32,
            detections: detections.len() as u32,
            matched_25: matched,
            iou_sum,
            aspect_log_sum,
            unmapped: BTreeMap::new(),
        }
    }

    /// False positives: detections that matched no ideal object.
    pub fn false_positives(&self) -> u32 {
        self.detections.saturating_sub(self.matched_25)
    }

    /// Mean [`aspect_log_ratio`] of the matched pairs (0 without a match).
    pub fn mean_aspect_log_ratio(&self) -> f64 {
        if self.matched_25 == 0 { 0.0 } else { self.aspect_log_sum / f64::from(self.matched_25) }
    }
}

/// How far `detected`'s proportions are from `ideal`'s, scale aside: with `r_k` the ratio of
/// the sizes along matching axes, `ln(max r / min r)`. Axes match by direction (a detector's
/// box axes need not be numbered as the ideal box's): the pairing of the two boxes' axes that
/// aligns them best, and among equally aligned pairings (an axis-aligned box against one turned
/// 45 degrees) the one with the smallest error. 0 for the same shape at any scale; a box
/// stretched by `f` along one axis and shrunk by `1/sqrt(f)` along the others (same volume, as
/// `ideal-aspect` does) gives `1.5 ln f`.
pub fn aspect_log_ratio(ideal: &OrientedBox, detected: &OrientedBox) -> f64 {
    const PERMUTATIONS: [[usize; 3]; 6] = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];
    let (a, b) = (ideal.size, detected.size);
    if a.iter().chain(b.iter()).any(|s| !s.is_finite() || *s <= 0.0) {
        return 0.0;
    }
    let (ra, rb) = (ideal.rotation.matrix(), detected.rotation.matrix());
    let scored: Vec<(f64, f64)> = PERMUTATIONS
        .iter()
        .map(|p| {
            let alignment: f64 = (0..3).map(|i| ra.column(i).dot(&rb.column(p[i])).abs()).sum();
            let r = [b[p[0]] / a[0], b[p[1]] / a[1], b[p[2]] / a[2]];
            let (lo, hi) = r.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &x| (lo.min(x), hi.max(x)));
            (alignment, (hi / lo).ln())
        })
        .collect();
    let best = scored.iter().map(|s| s.0).fold(0.0, f64::max);
    scored.iter().filter(|s| s.0 >= best - 1e-6).map(|s| s.1).fold(f64::INFINITY, f64::min)
}

/// The one-axis stretch factor `f >= 1` at fixed volume whose [`aspect_log_ratio`] is
/// `log_ratio` (`exp(2/3 * log_ratio)`): the audit's aspect error in `ideal-aspect`'s terms.
pub fn aspect_factor(log_ratio: f64) -> f64 {
    (2.0 / 3.0 * log_ratio).exp()
}

#[cfg(test)]
mod tests {
    use nalgebra::{Point3, Vector3};

    use super::*;

    fn cube(x: f64) -> OrientedBox {
        OrientedBox::axis_aligned(Point3::new(x, 0.0, 0.0), Vector3::new(1.0, 1.0, 1.0))
    }

    fn det(label: &str, b: OrientedBox) -> Detection {
        Detection { object_id: None, label: label.into(), score: 1.0, bbox: b, achieved_iou: None }
    }

    #[test]
    fn counts_by_hand() {
        let (a, b, c) = (cube(0.0), cube(5.0), cube(10.0));
        let ideal = [("chair", &a), ("chair", &b), ("table", &c)];
        // A chair shifted by 0.5 m along x: IoU = 0.5 / 1.5 = 1/3 with `a`. A second detection
        // on `a` (a duplicate) is a false positive; a table labelled "sofa" matches nothing.
        let dets = [det("chair", cube(0.5)), det("chair", cube(0.4)), det("sofa", c)];
        let got = PerceptionAudit::of(&ideal, &dets);
        assert_eq!((got.ideal, got.detections, got.matched_25), (3, 3, 1));
        // Best IoU for `a` is the 0.4 m shift: 0.6 / 1.4.
        assert!((got.iou_sum - 0.6 / 1.4).abs() < 1e-9, "{got:?}");
    }

    #[test]
    fn aspect_error_is_zero_for_a_scaled_copy_and_recovers_a_one_axis_stretch() {
        let a = OrientedBox::axis_aligned(Point3::origin(), Vector3::new(0.2, 1.0, 2.0));
        let scaled = OrientedBox::axis_aligned(Point3::origin(), Vector3::new(0.4, 2.0, 4.0));
        assert!(aspect_log_ratio(&a, &scaled).abs() < 1e-12);
        // The same box with its axes numbered otherwise (box x along world z, y along x, z
        // along y): the same shape.
        let cycle = nalgebra::Rotation3::from_matrix_unchecked(nalgebra::Matrix3::new(
            0.0, 1.0, 0.0, //
            0.0, 0.0, 1.0, //
            1.0, 0.0, 0.0,
        ));
        let renumbered = OrientedBox { center: Point3::origin(), size: Vector3::new(2.0, 0.2, 1.0), rotation: cycle };
        assert!(aspect_log_ratio(&a, &renumbered).abs() < 1e-12);
        // The same proportions turned 90 degrees about z are a different box, not a shape error
        // of this one: its axes align with the other pairing.
        let turned = OrientedBox::axis_aligned(Point3::origin(), Vector3::new(1.0, 0.2, 2.0));
        assert!(aspect_log_ratio(&a, &turned) > 1.0);
        for f in [1.5, 2.0, 3.0] {
            let s = f64::sqrt(f);
            let stretched = OrientedBox::axis_aligned(Point3::origin(), Vector3::new(0.2 * f, 1.0 / s, 2.0 / s));
            let got = aspect_factor(aspect_log_ratio(&a, &stretched));
            assert!((got - f).abs() < 1e-9, "factor {f}: recovered {got}");
        }
        let audit = PerceptionAudit::of(&[("door", &a)], &[det("door", a)]);
        assert_eq!((audit.matched_25, audit.false_positives()), (1, 0));
        assert!(audit.mean_aspect_log_ratio().abs() < 1e-12);
    }

    #[test]
    fn below_the_threshold_counts_iou_but_no_match() {
        let a = cube(0.0);
        // Shift 0.7 m: IoU = 0.3 / 1.7 < 0.25.
        let got = PerceptionAudit::of(&[("bed", &a)], &[det("bed", cube(0.7))]);
        assert_eq!(got.matched_25, 0);
        assert!((got.iou_sum - 0.3 / 1.7).abs() < 1e-9);
        let empty = PerceptionAudit::of(&[], &[]);
        assert_eq!(empty, PerceptionAudit::default());
    }
}
