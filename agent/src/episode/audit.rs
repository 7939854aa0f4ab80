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
//!   `iou_sum / ideal` is the measured IoU (`phi` for `ideal-drift` with every object kept).

use serde::{Deserialize, Serialize};
use vlnbound_core::geometry::iou;
use vlnbound_core::{Detection, OrientedBox};

/// The IoU a detection needs to count as retaining an ideal object (the paper's AP@0.25 threshold).
pub const MATCH_IOU: f64 = 0.25;

/// Audit counts, of one time node or summed over an episode.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PerceptionAudit {
    /// Ideal objects whose label the vocabulary maps.
    pub ideal: u32,
    /// Detections after vocabulary mapping.
    pub detections: u32,
    /// Ideal objects matched one-to-one by a same-label detection with IoU >= [`MATCH_IOU`].
    pub matched_25: u32,
    /// Sum over the ideal objects of the largest IoU with a same-label detection.
    pub iou_sum: f64,
}

impl PerceptionAudit {
    /// Adds another audit's counts.
    pub fn add(&mut self, other: &PerceptionAudit) {
        self.ideal += other.ideal;
        self.detections += other.detections;
        self.matched_25 += other.matched_25;
        self.iou_sum += other.iou_sum;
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
        for (_, i, j) in pairs {
            if !ideal_used[i] && !det_used[j] {
                ideal_used[i] = true;
                det_used[j] = true;
                matched += 1;
            }
        }
        PerceptionAudit { ideal: ideal.len() as u32, detections: detections.len() as u32, matched_25: matched, iou_sum }
    }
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
