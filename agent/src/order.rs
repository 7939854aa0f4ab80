//! The canonical order of detections: the one order the agent's modules see and break ties in.
//!
//! Perception modules return their detections in whatever order suits them (ideal masking in its
//! instruction-first or random order, drift in the object table's, a detector in its own), and
//! that order used to reach the planners' and the navigator's tie-breaks: two arms observing
//! exactly the same objects (masking at rho = 1, drift at phi = 1) walked different paths. The
//! episode loop therefore sorts the mapped detections of every time node into this order before
//! anything reads them ([`canonicalize`]), and the built-in planners and the navigator break
//! their own ties with the same key ([`cmp_detections`]), so they stay invariant to the order of
//! their inputs even when called outside the loop.
//!
//! The key, compared in turn: the (mapped) label; the box centre x, y, z; the box size x, y, z;
//! the nine entries of the box rotation; the object id (`None` first); the score; the achieved
//! IoU (`None` first). Numbers compare with `total_cmp`, so the order is total (NaN and signed
//! zeros included) and two detections that compare equal are equal in every field.

use std::cmp::Ordering;

use vlnbound_core::{Detection, OrientedBox};

/// The canonical order of two detections (see the [module docs](self) for the key).
pub fn cmp_detections(a: &Detection, b: &Detection) -> Ordering {
    a.label
        .cmp(&b.label)
        .then_with(|| cmp_boxes(&a.bbox, &b.bbox))
        .then_with(|| a.object_id.cmp(&b.object_id))
        .then_with(|| a.score.total_cmp(&b.score))
        .then_with(|| cmp_optional(a.achieved_iou, b.achieved_iou))
}

/// Sorts `detections` into the canonical order.
pub fn canonicalize(detections: &mut [Detection]) {
    // Unstable sort is enough: the key covers every field, so equal elements are identical.
    detections.sort_unstable_by(cmp_detections);
}

/// Boxes by centre, then size, then rotation, each coordinate with `total_cmp`.
fn cmp_boxes(a: &OrientedBox, b: &OrientedBox) -> Ordering {
    let (ca, cb) = (box_coordinates(a), box_coordinates(b));
    ca.iter().zip(&cb).map(|(x, y)| x.total_cmp(y)).find(|o| o.is_ne()).unwrap_or(Ordering::Equal)
}

/// Centre, size and the rotation's entries (column-major), in the order they are compared.
fn box_coordinates(b: &OrientedBox) -> [f64; 15] {
    let mut out = [0.0; 15];
    out[..3].copy_from_slice(b.center.coords.as_slice());
    out[3..6].copy_from_slice(b.size.as_slice());
    out[6..].copy_from_slice(b.rotation.matrix().as_slice());
    out
}

fn cmp_optional(a: Option<f64>, b: Option<f64>) -> Ordering {
    match (a, b) {
        (Some(x), Some(y)) => x.total_cmp(&y),
        (x, y) => x.is_some().cmp(&y.is_some()),
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Point3, Vector3};

    use super::*;

    fn det(label: &str, x: f64, id: Option<&str>) -> Detection {
        Detection {
            object_id: id.map(str::to_string),
            label: label.into(),
            score: 1.0,
            bbox: OrientedBox::axis_aligned(Point3::new(x, 0.0, 0.0), Vector3::new(1.0, 1.0, 1.0)),
            achieved_iou: None,
        }
    }

    #[test]
    fn label_first_then_geometry_then_id() {
        let mut v = vec![
            det("table", 0.0, Some("1")),
            det("chair", 2.0, Some("2")),
            det("chair", -1.0, Some("9")),
            det("chair", 2.0, None),
            det("chair", -0.0, Some("3")),
        ];
        canonicalize(&mut v);
        let got: Vec<(&str, f64, Option<&str>)> =
            v.iter().map(|d| (d.label.as_str(), d.bbox.center.x, d.object_id.as_deref())).collect();
        // -0.0 sorts before 0.0 under total_cmp, and before every positive coordinate.
        assert_eq!(
            got,
            [
                ("chair", -1.0, Some("9")),
                ("chair", -0.0, Some("3")),
                ("chair", 2.0, None),
                ("chair", 2.0, Some("2")),
                ("table", 0.0, Some("1"))
            ]
        );
    }

    #[test]
    fn every_permutation_sorts_to_the_same_sequence() {
        let base = vec![
            det("door", 1.0, Some("a")),
            det("door", 1.0, Some("b")),
            Detection { achieved_iou: Some(0.5), ..det("door", 1.0, Some("b")) },
            Detection { score: 0.5, ..det("door", 1.0, Some("b")) },
            det("bed", 3.0, None),
        ];
        let mut want = base.clone();
        canonicalize(&mut want);
        // All 120 orders of five elements.
        let mut idx: Vec<usize> = (0..base.len()).collect();
        let mut count = 0;
        permutations(&mut idx, 0, &mut |p| {
            let mut v: Vec<Detection> = p.iter().map(|&i| base[i].clone()).collect();
            canonicalize(&mut v);
            assert_eq!(v, want, "order {p:?}");
            count += 1;
        });
        assert_eq!(count, 120);
    }

    fn permutations(v: &mut Vec<usize>, k: usize, f: &mut impl FnMut(&[usize])) {
        if k == v.len() {
            f(v);
            return;
        }
        for i in k..v.len() {
            v.swap(k, i);
            permutations(v, k + 1, f);
            v.swap(k, i);
        }
    }
}
