//! Exact intersection volume and IoU of two oriented boxes.
//!
//! One box is written in the frame of the other and clipped, as a convex polyhedron, by the
//! other's six face planes (see `clip.rs`); the volume of what is left is the intersection.
//! There is deliberately no shortcut for boxes that share an orientation: the ideal-drift
//! plugin checks its closed form against this general path.
//!
//! Conventions:
//! - A box with a non-positive or non-finite volume, or any non-finite coordinate, has
//!   intersection 0 with everything, so its IoU is 0 (never NaN, never a panic).
//! - Touching boxes (a shared face, edge or corner) have intersection 0.
//! - The result is exactly symmetric: the two boxes are put in a canonical order first.

use std::cmp::Ordering;

use nalgebra::Matrix3;

use super::OrientedBox;
use super::clip::Polyhedron;

/// Relative tolerance for "on the plane", in units of the problem's length scale. Rotations
/// carry errors of ~1e-16; this is far above that and far below anything that matters.
const PLANE_EPS: f64 = 1e-12;

/// The volume (m^3) of the intersection of `a` and `b`, exact up to rounding.
///
/// Returns 0 for disjoint or touching boxes and for degenerate or non-finite boxes.
pub fn intersection_volume(a: &OrientedBox, b: &OrientedBox) -> f64 {
    let (va, vb) = (a.volume(), b.volume());
    if !(usable(a) && usable(b) && va > 0.0 && vb > 0.0) {
        return 0.0;
    }
    // Clip the first box of the canonical order in the frame of the second.
    let (clipped, frame) = if canonical_cmp(a, b) == Ordering::Greater { (b, a) } else { (a, b) };
    let frame_from_world = frame.rotation.matrix().transpose();
    let axes: Matrix3<f64> = frame_from_world * clipped.rotation.matrix();
    let center = nalgebra::Point3::from(frame_from_world * (clipped.center - frame.center));
    let (h_clip, h_frame) = (clipped.half_size(), frame.half_size());
    let scale = center.coords.amax().max(h_clip.max()).max(h_frame.max());
    let eps = PLANE_EPS * scale;
    if separated(&axes, &center.coords, &h_clip, &h_frame, eps) {
        return 0.0;
    }
    let mut poly = Polyhedron::from_box(center, h_clip, &axes);
    for k in 0..3 {
        for sign in [1.0, -1.0] {
            poly.clip(k, sign, h_frame[k], eps);
            if poly.is_empty() {
                return 0.0;
            }
        }
    }
    poly.volume().clamp(0.0, va.min(vb))
}

/// Intersection over union of `a` and `b`, in `[0, 1]`; 0 when the union has no volume.
pub fn iou(a: &OrientedBox, b: &OrientedBox) -> f64 {
    let inter = intersection_volume(a, b);
    if inter <= 0.0 {
        return 0.0;
    }
    let union = a.volume() + b.volume() - inter;
    if union > 0.0 { (inter / union).clamp(0.0, 1.0) } else { 0.0 }
}

/// Finite centre, size and rotation.
fn usable(b: &OrientedBox) -> bool {
    b.center.iter().chain(b.size.iter()).chain(b.rotation.matrix().iter()).all(|v| v.is_finite())
}

/// A total order on boxes (volume, then centre, size and rotation entries), so that
/// `iou(a, b)` and `iou(b, a)` run the same computation.
fn canonical_cmp(a: &OrientedBox, b: &OrientedBox) -> Ordering {
    let key = |x: &OrientedBox| {
        let mut k = [0.0; 16];
        k[0] = x.volume();
        for (slot, v) in k[1..].iter_mut().zip(x.center.iter().chain(x.size.iter()).chain(x.rotation.matrix().iter())) {
            *slot = *v;
        }
        k
    };
    let (ka, kb) = (key(a), key(b));
    ka.iter().zip(&kb).map(|(x, y)| x.total_cmp(y)).find(|o| o.is_ne()).unwrap_or(Ordering::Equal)
}

/// Separating-axis test (15 axes) in the frame of the second box, which is axis-aligned there
/// with half extents `h_b`; the first box has centre `t`, axes the columns of `r` and half
/// extents `h_a`. Conservative: reports separation only with a margin of `eps`, so touching
/// or nearly touching boxes go on to the exact clipping.
fn separated(
    r: &Matrix3<f64>,
    t: &nalgebra::Vector3<f64>,
    h_a: &nalgebra::Vector3<f64>,
    h_b: &nalgebra::Vector3<f64>,
    eps: f64,
) -> bool {
    // r[(i, j)] = e_i . a_j. The 1e-12 keeps near-parallel edge pairs from creating a
    // spurious separating axis out of a nearly zero cross product.
    let abs_r = r.map(|v| v.abs() + 1e-12);
    // Axes of the frame box.
    for i in 0..3 {
        let ra = (0..3).map(|j| h_a[j] * abs_r[(i, j)]).sum::<f64>();
        if t[i].abs() > ra + h_b[i] + eps {
            return true;
        }
    }
    // Axes of the clipped box.
    for j in 0..3 {
        let proj = (0..3).map(|i| t[i] * r[(i, j)]).sum::<f64>();
        let rb = (0..3).map(|i| h_b[i] * abs_r[(i, j)]).sum::<f64>();
        if proj.abs() > h_a[j] + rb + eps {
            return true;
        }
    }
    // Cross products e_i x a_j.
    for i in 0..3 {
        let (i1, i2) = ((i + 1) % 3, (i + 2) % 3);
        for j in 0..3 {
            let (j1, j2) = ((j + 1) % 3, (j + 2) % 3);
            let proj = t[i2] * r[(i1, j)] - t[i1] * r[(i2, j)];
            let rb = h_b[i1] * abs_r[(i2, j)] + h_b[i2] * abs_r[(i1, j)];
            let ra = h_a[j1] * abs_r[(i, j2)] + h_a[j2] * abs_r[(i, j1)];
            if proj.abs() > ra + rb + eps {
                return true;
            }
        }
    }
    false
}
