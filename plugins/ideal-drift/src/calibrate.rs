//! The drift magnitude that gives a target IoU, in closed form plus a safeguarded Newton solve.
//!
//! A box and its own translate share orientation, so in the box frame their intersection is
//! again a box. With the translation `Delta = t * d` (world frame) and `a = R^T d` its
//! box-frame direction, the overlap along box axis `i` is `s_i - t |a_i|`, so
//!
//! ```text
//! I(t) = prod_i max(0, s_i - t |a_i|),    IoU(t) = I / (2V - I),    V = s_x s_y s_z.
//! ```
//!
//! Normalised, `g(t) = I(t) / V = prod_i (1 - k_i t)` with `k_i = |a_i| / s_i`, decreasing and
//! convex on `[0, t_touch]`, `t_touch = 1 / max_i k_i` (where the boxes just touch). The target
//! IoU `phi` corresponds to `g* = 2 phi / (1 + phi)`; we solve `g(t) = g*` by Newton's method
//! from `t = 0`, which on a convex decreasing function approaches the root monotonically from
//! the left; a bisection bracket guards against rounding anyway.

use nalgebra::Vector3;

/// Iteration cap; the solve normally stops after 3 to 8 steps (up to ~25 for `phi` < 1e-6).
const MAX_ITERATIONS: usize = 200;

/// The calibrated drift of one box along one direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibration {
    /// Drift magnitude `t` (the translation is `t * d`); metres when `d` is a unit vector.
    pub t: f64,
    /// The IoU achieved by that drift, from the closed form.
    pub achieved_iou: f64,
}

/// The drift `t >= 0` along direction `a_in_box` (the translation per unit `t`, in the box
/// frame) after which a box of full extents `size` has IoU `target_iou` with its original.
///
/// - `target_iou = 1` gives `t = 0`; values above 1 are treated as 1.
/// - `target_iou = 0` (or below) gives `t_touch`, the smallest drift at which the two boxes
///   only touch (IoU exactly 0).
/// - `None` when the IoU is undefined: a zero or non-finite size (zero volume), a zero or
///   non-finite direction, or a NaN target.
pub fn calibrate(size: &Vector3<f64>, a_in_box: &Vector3<f64>, target_iou: f64) -> Option<Calibration> {
    let finite = size.iter().chain(a_in_box.iter()).all(|v| v.is_finite());
    if !finite || target_iou.is_nan() || size.iter().any(|s| *s <= 0.0) {
        return None;
    }
    let k = Vector3::from_fn(|i, _| a_in_box[i].abs() / size[i]);
    let k_max = k.max();
    if !(k_max > 0.0 && k_max.is_finite()) {
        return None;
    }
    let t_touch = 1.0 / k_max;
    if target_iou >= 1.0 {
        return Some(Calibration { t: 0.0, achieved_iou: 1.0 });
    }
    if target_iou <= 0.0 {
        return Some(Calibration { t: t_touch, achieved_iou: 0.0 });
    }
    let target_g = 2.0 * target_iou / (1.0 + target_iou);
    let t = solve(&k, target_g, t_touch);
    Some(Calibration { t, achieved_iou: iou_after(&k, t) })
}

/// `g(t) = prod (1 - k_i t)_+`.
fn overlap_fraction(k: &Vector3<f64>, t: f64) -> f64 {
    k.iter().map(|ki| (1.0 - ki * t).max(0.0)).product()
}

/// The closed-form IoU of a box and its translate after drift `t`.
fn iou_after(k: &Vector3<f64>, t: f64) -> f64 {
    let g = overlap_fraction(k, t);
    (g / (2.0 - g)).clamp(0.0, 1.0)
}

/// Solves `g(t) = target_g` on `[0, t_touch]` (`0 < target_g < 1`).
fn solve(k: &Vector3<f64>, target_g: f64, t_touch: f64) -> f64 {
    // Invariant: g(lo) >= target_g >= g(hi).
    let (mut lo, mut hi) = (0.0, t_touch);
    let mut t = 0.0;
    for _ in 0..MAX_ITERATIONS {
        let factors = k.map(|ki| (1.0 - ki * t).max(0.0));
        let g = factors.x * factors.y * factors.z;
        let residual = g - target_g;
        if residual == 0.0 {
            return t;
        }
        if residual > 0.0 {
            lo = t;
        } else {
            hi = t;
        }
        // g'(t) = -sum_i k_i prod_{j != i} (1 - k_j t).
        let slope = -(k.x * factors.y * factors.z + k.y * factors.x * factors.z + k.z * factors.x * factors.y);
        let newton = t - residual / slope;
        let next = if slope < 0.0 && newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
        if (next - t).abs() <= 4.0 * f64::EPSILON * t_touch || hi - lo <= 4.0 * f64::EPSILON * t_touch {
            return next;
        }
        t = next;
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cube_along_one_axis_has_textbook_drift() {
        // Unit cube moved along x: I = 1 - t, IoU = (1 - t) / (1 + t) = 0.5 at t = 1/3.
        let c = calibrate(&Vector3::new(1.0, 1.0, 1.0), &Vector3::new(1.0, 0.0, 0.0), 0.5).unwrap();
        assert!((c.t - 1.0 / 3.0).abs() < 1e-14, "{}", c.t);
        assert!((c.achieved_iou - 0.5).abs() < 1e-14);
    }

    #[test]
    fn diagonal_drift_of_a_cube_solves_the_cubic() {
        // (1 - t)^3 = 2 phi / (1 + phi) for all three axes moving together.
        for phi in [0.05, 0.2, 0.5, 0.9, 0.999] {
            let c = calibrate(&Vector3::new(1.0, 1.0, 1.0), &Vector3::new(1.0, -1.0, 1.0), phi).unwrap();
            let expected = 1.0 - (2.0 * phi / (1.0 + phi)).cbrt();
            assert!((c.t - expected).abs() < 1e-12, "phi {phi}: {} vs {expected}", c.t);
            assert!((c.achieved_iou - phi).abs() < 1e-12);
        }
    }

    #[test]
    fn end_points_and_undefined_cases() {
        let s = Vector3::new(2.0, 1.0, 0.5);
        let d = Vector3::new(1.0, 1.0, 1.0);
        assert_eq!(calibrate(&s, &d, 1.0).unwrap(), Calibration { t: 0.0, achieved_iou: 1.0 });
        // Touching: the thinnest side relative to its direction component limits the drift.
        let zero = calibrate(&s, &d, 0.0).unwrap();
        assert_eq!(zero, Calibration { t: 0.5, achieved_iou: 0.0 });
        assert!(calibrate(&Vector3::new(1.0, 0.0, 1.0), &d, 0.5).is_none());
        assert!(calibrate(&s, &Vector3::zeros(), 0.5).is_none());
        assert!(calibrate(&s, &d, f64::NAN).is_none());
        assert!(calibrate(&Vector3::new(1.0, f64::INFINITY, 1.0), &d, 0.5).is_none());
        // A tiny target still converges to a drift just short of touching.
        let tiny = calibrate(&s, &d, 1e-12).unwrap();
        assert!(tiny.t < 0.5 && (tiny.achieved_iou - 1e-12).abs() < 1e-15, "{tiny:?}");
    }
}
