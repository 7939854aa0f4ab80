//! Axis-aligned boxes, their IoU, and the paper's instance box IoU.

use serde::{Deserialize, Serialize};

/// An axis-aligned 3D box, `min` corner and `max` corner (metres).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AxisBox {
    /// Smallest x, y, z.
    pub min: [f64; 3],
    /// Largest x, y, z.
    pub max: [f64; 3],
}

impl AxisBox {
    /// From `[x1, y1, z1, x2, y2, z2]` (the predictions file's `bbox`).
    pub fn from_corners(b: [f64; 6]) -> Self {
        AxisBox { min: [b[0], b[1], b[2]], max: [b[3], b[4], b[5]] }
    }

    /// The tightest box around `points`; `None` when there are none.
    pub fn around(points: impl IntoIterator<Item = [f64; 3]>) -> Option<Self> {
        let mut it = points.into_iter();
        let first = it.next()?;
        let mut b = AxisBox { min: first, max: first };
        for p in it {
            for (k, v) in p.into_iter().enumerate() {
                b.min[k] = b.min[k].min(v);
                b.max[k] = b.max[k].max(v);
            }
        }
        Some(b)
    }

    /// Volume (0 for a flat box).
    pub fn volume(&self) -> f64 {
        (self.max[0] - self.min[0]) * (self.max[1] - self.min[1]) * (self.max[2] - self.min[2])
    }
}

/// 3D IoU of two axis-aligned boxes, in f64, with the union clamped at 1e-8 as mmdet3d's
/// `BaseInstance3DBoxes.overlaps` does (so two flat boxes give 0, not NaN).
///
/// mmdet3d itself gets the BEV overlap from mmcv's rotated-box IoU in float32; for
/// axis-aligned boxes that is the same quantity up to float32 rounding.
pub fn box_iou(a: &AxisBox, b: &AxisBox) -> f64 {
    let mut inter = 1.0;
    for k in 0..3 {
        inter *= (a.max[k].min(b.max[k]) - a.min[k].max(b.min[k])).max(0.0);
    }
    inter / (a.volume() + b.volume() - inter).max(1e-8)
}

/// One GT instance's box and class slot, for the box metrics.
#[derive(Debug, Clone)]
pub(crate) struct GtBox {
    pub(crate) class: usize,
    pub(crate) bbox: AxisBox,
}

/// One predicted box and class slot.
#[derive(Debug, Clone)]
pub(crate) struct PredBox {
    pub(crate) class: usize,
    pub(crate) score: f64,
    pub(crate) bbox: AxisBox,
}

/// The paper's instance box IoU: for every GT instance, the best IoU with a predicted box of
/// the same class in its scene (0 if none); the mean over all instances (NaN without any).
pub(crate) fn mean_instance_iou(scenes: &[(Vec<GtBox>, Vec<PredBox>)]) -> f64 {
    let mut sum = 0.0;
    let mut count = 0usize;
    for (gts, preds) in scenes {
        for gt in gts {
            let best =
                preds.iter().filter(|p| p.class == gt.class).map(|p| box_iou(&gt.bbox, &p.bbox)).fold(0.0, f64::max);
            sum += best;
            count += 1;
        }
    }
    sum / count as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_at(x: f64) -> AxisBox {
        AxisBox::from_corners([x, 0.0, 0.0, x + 1.0, 1.0, 1.0])
    }

    #[test]
    fn iou_of_half_shifted_cubes_is_one_third() {
        assert!((box_iou(&unit_at(0.0), &unit_at(0.5)) - 1.0 / 3.0).abs() < 1e-15);
        assert_eq!(box_iou(&unit_at(0.0), &unit_at(0.0)), 1.0);
        assert_eq!(box_iou(&unit_at(0.0), &unit_at(2.0)), 0.0);
    }

    #[test]
    fn flat_boxes_give_zero_not_nan() {
        let flat = AxisBox::around([[1.0, 1.0, 1.0]]).unwrap();
        assert_eq!(box_iou(&flat, &flat), 0.0);
    }

    #[test]
    fn around_takes_min_and_max_per_axis() {
        let b = AxisBox::around([[1.0, 5.0, -1.0], [2.0, 3.0, 0.0]]).unwrap();
        assert_eq!(b, AxisBox { min: [1.0, 3.0, -1.0], max: [2.0, 5.0, 0.0] });
        assert!(AxisBox::around(std::iter::empty()).is_none());
    }

    #[test]
    fn instance_iou_uses_same_class_best_and_zero_for_unmatched() {
        let gts = vec![GtBox { class: 0, bbox: unit_at(0.0) }, GtBox { class: 1, bbox: unit_at(5.0) }];
        let preds = vec![
            PredBox { class: 0, score: 0.1, bbox: unit_at(0.5) },
            PredBox { class: 0, score: 0.9, bbox: unit_at(0.0) },
            PredBox { class: 0, score: 0.9, bbox: unit_at(5.0) }, // wrong class for the second GT
        ];
        assert_eq!(mean_instance_iou(&[(gts, preds)]), 0.5);
        assert!(mean_instance_iou(&[]).is_nan());
    }
}
