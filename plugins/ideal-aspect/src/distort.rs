//! The volume-keeping distortion of a box's proportions, and the factor that gives a target IoU.
//!
//! Axis `j` of the box is scaled by `f`, the other two by `1 / sqrt(f)`, so the volume `V` is
//! kept; centre and rotation are kept too. Two boxes with one centre and one rotation overlap
//! in the box of the smaller extent per axis, so
//!
//! ```text
//! I = prod_i min(s_i, s'_i) = V min(f, 1/f),    IoU = g / (2 - g),    g = min(f, 1/f),
//! ```
//!
//! whatever the box's size. The target IoU `phi` therefore fixes `g = 2 phi / (1 + phi)` and the
//! factor in closed form: `f = 1 / g = (1 + phi) / (2 phi)` to stretch, `f = g` to shrink. No
//! iteration is needed; the tests check the result against the core's general clipping IoU.

use nalgebra::Vector3;
use vlnbound_plugin_sdk::core::OrientedBox;

use crate::params::{AspectAxis, Direction};

/// A distorted box and how it was made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DistortedBox {
    /// The box with new proportions (same centre, rotation and, up to rounding, volume).
    pub bbox: OrientedBox,
    /// The box axis scaled by the factor (0, 1 or 2).
    pub axis: usize,
    /// The factor applied to that axis (1 when the box was left alone).
    pub factor: f64,
    /// IoU against the input box from the closed form; `None` when undefined (a zero-volume or
    /// non-finite box, which is left as it is).
    pub achieved_iou: Option<f64>,
}

/// The factor for target IoU `target_iou` in `(0, 1]`: `(1 + phi) / (2 phi)` to stretch,
/// `2 phi / (1 + phi)` to shrink (1 at `phi = 1` either way).
pub fn factor_for_iou(target_iou: f64, direction: Direction) -> f64 {
    let g = 2.0 * target_iou / (1.0 + target_iou);
    match direction {
        Direction::Stretch => 1.0 / g,
        Direction::Shrink => g,
    }
}

/// The IoU of a box with its distortion by `factor` (any size): `g / (2 - g)`, `g = min(f, 1/f)`.
pub fn iou_of_factor(factor: f64) -> f64 {
    let g = factor.min(1.0 / factor);
    g / (2.0 - g)
}

/// `size_m` with axis `axis` scaled by `factor` and the other two by `1 / sqrt(factor)`.
pub fn distorted_size(size_m: &Vector3<f64>, axis: usize, factor: f64) -> Vector3<f64> {
    let others = 1.0 / factor.sqrt();
    Vector3::from_fn(|i, _| if i == axis { size_m[i] * factor } else { size_m[i] * others })
}

/// Exact IoU of two boxes that share centre and rotation, from their sizes: `I / (V_a + V_b - I)`
/// with `I = prod_i min(a_i, b_i)`; `None` when the union has no volume.
pub fn co_centred_iou(a_m: &Vector3<f64>, b_m: &Vector3<f64>) -> Option<f64> {
    let inter: f64 = a_m.iter().zip(b_m.iter()).map(|(a, b)| a.min(*b).max(0.0)).product();
    let union = a_m.product() + b_m.product() - inter;
    (union > 0.0 && union.is_finite()).then(|| (inter / union).clamp(0.0, 1.0))
}

/// The box axis `axis` names for a box of size `size_m`; `random` supplies the draw for
/// [`AspectAxis::Random`] (called only then). Ties go to the lowest index.
pub fn axis_index(size_m: &Vector3<f64>, axis: AspectAxis, random: impl FnOnce() -> usize) -> usize {
    let by =
        |better: fn(f64, f64) -> bool| (1..3).fold(0, |best, i| if better(size_m[i], size_m[best]) { i } else { best });
    match axis {
        AspectAxis::Thinnest => by(|a, b| a < b),
        AspectAxis::Longest => by(|a, b| a > b),
        AspectAxis::X => 0,
        AspectAxis::Y => 1,
        AspectAxis::Z => 2,
        AspectAxis::Random => random() % 3,
    }
}

/// `ideal` with axis `axis` scaled by `factor` and the others by `1 / sqrt(factor)`, at the
/// same centre and rotation. A box of zero volume, or with a non-finite coordinate, has no
/// defined IoU (0/0): it is returned as it is, with factor 1 and `achieved_iou = None`.
pub fn distort_box(ideal: &OrientedBox, axis: usize, factor: f64) -> DistortedBox {
    let unchanged = DistortedBox { bbox: *ideal, axis, factor: 1.0, achieved_iou: None };
    let finite =
        ideal.center.iter().chain(ideal.size.iter()).chain(ideal.rotation.matrix().iter()).all(|v| v.is_finite());
    if !finite || ideal.volume() <= 0.0 || !(factor > 0.0 && factor.is_finite()) || axis > 2 {
        return unchanged;
    }
    let size = distorted_size(&ideal.size, axis, factor);
    let achieved_iou = co_centred_iou(&ideal.size, &size);
    DistortedBox { bbox: OrientedBox { size, ..*ideal }, axis, factor, achieved_iou }
}

#[cfg(test)]
mod tests {
    use nalgebra::Point3;

    use super::*;

    #[test]
    fn factors_invert_the_closed_form() {
        for phi in [0.01, 0.05, 0.2, 1.0 / 3.0, 0.5, 0.8, 0.999, 1.0] {
            for direction in [Direction::Stretch, Direction::Shrink] {
                let f = factor_for_iou(phi, direction);
                assert!((iou_of_factor(f) - phi).abs() < 1e-15, "{phi} {direction:?}: {f}");
                assert_eq!(f >= 1.0, direction == Direction::Stretch || phi == 1.0);
            }
        }
        // IoU 1/3 is a factor of exactly 2 (I = V/2, U = 3V/2).
        assert!((factor_for_iou(1.0 / 3.0, Direction::Stretch) - 2.0).abs() < 1e-15);
    }

    #[test]
    fn distortion_keeps_volume_and_meets_the_closed_form() {
        let s = Vector3::new(0.9, 0.1, 2.1);
        for axis in 0..3 {
            for f in [0.05, 0.5, 1.0, 3.0, 40.0] {
                let d = distorted_size(&s, axis, f);
                assert!((d.product() - s.product()).abs() < 1e-14 * s.product());
                assert!((d[axis] / s[axis] - f).abs() < 1e-12 * f);
                let iou = co_centred_iou(&s, &d).unwrap();
                assert!((iou - iou_of_factor(f)).abs() < 1e-14, "axis {axis} f {f}: {iou}");
            }
        }
    }

    #[test]
    fn axes_are_chosen_by_name_and_ties_by_index() {
        let s = Vector3::new(0.9, 0.1, 2.1);
        assert_eq!(axis_index(&s, AspectAxis::Thinnest, || unreachable!()), 1);
        assert_eq!(axis_index(&s, AspectAxis::Longest, || unreachable!()), 2);
        assert_eq!(axis_index(&Vector3::repeat(1.0), AspectAxis::Thinnest, || 0), 0);
        assert_eq!(axis_index(&Vector3::repeat(1.0), AspectAxis::Longest, || 0), 0);
        assert_eq!(axis_index(&s, AspectAxis::Y, || 0), 1);
        assert_eq!(axis_index(&s, AspectAxis::Random, || 5), 2);
    }

    #[test]
    fn degenerate_boxes_are_left_alone() {
        let flat = OrientedBox::axis_aligned(Point3::new(1.0, 2.0, 0.5), Vector3::new(1.0, 0.0, 1.0));
        let d = distort_box(&flat, 1, 2.0);
        assert_eq!((d.bbox, d.factor, d.achieved_iou), (flat, 1.0, None));
        let mut nan = flat;
        nan.size = Vector3::new(1.0, f64::NAN, 1.0);
        assert_eq!(distort_box(&nan, 0, 2.0).achieved_iou, None);
        let cube = OrientedBox::axis_aligned(Point3::origin(), Vector3::repeat(1.0));
        assert_eq!(distort_box(&cube, 0, 1.0).achieved_iou, Some(1.0));
    }
}
