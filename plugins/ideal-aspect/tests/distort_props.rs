//! The distortion hits its target IoU exactly (the core's general clipping IoU, 1e-6), keeps
//! centre, rotation and volume, and gives the set proportions in factor mode.

use nalgebra::{Point3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use vlnbound_ideal_aspect::distort::{co_centred_iou, factor_for_iou, iou_of_factor};
use vlnbound_ideal_aspect::{Direction, distort_box};
use vlnbound_plugin_sdk::core::OrientedBox;
use vlnbound_plugin_sdk::core::geometry::iou;

const PHI_GRID: [f64; 8] = [0.01, 0.05, 0.2, 0.4, 0.6, 0.8, 0.95, 1.0];

fn arb_box() -> impl Strategy<Value = OrientedBox> {
    (prop::array::uniform3(-20.0f64..20.0), prop::array::uniform3(0.02f64..5.0), prop::array::uniform4(-1.0f64..1.0))
        .prop_map(|(c, s, q)| {
            let rotation = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0] + 1e-3, q[1], q[2], q[3]))
                .to_rotation_matrix();
            OrientedBox { center: Point3::from(c), size: Vector3::from(s), rotation }
        })
}

/// One distortion: the general IoU equals the closed form, centre and rotation are the input's,
/// the volume is kept, axis `axis` is scaled by `factor` and the two others by `1/sqrt(factor)`.
fn check(ideal: &OrientedBox, axis: usize, factor: f64) -> Result<f64, TestCaseError> {
    let d = distort_box(ideal, axis, factor);
    let achieved = d.achieved_iou.ok_or_else(|| TestCaseError::fail("no achieved IoU"))?;
    let general = iou(&d.bbox, ideal);
    prop_assert!((general - achieved).abs() <= 1e-9, "closed form {} vs general {}", achieved, general);
    prop_assert!((achieved - iou_of_factor(factor)).abs() <= 1e-12);
    prop_assert_eq!(d.bbox.center, ideal.center);
    prop_assert_eq!(d.bbox.rotation, ideal.rotation);
    prop_assert!((d.bbox.volume() - ideal.volume()).abs() <= 1e-12 * ideal.volume());
    for i in 0..3 {
        let expected = if i == axis { factor } else { 1.0 / factor.sqrt() };
        prop_assert!((d.bbox.size[i] / ideal.size[i] - expected).abs() <= 1e-12 * expected.max(1.0));
    }
    Ok(general)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn target_iou_is_met_exactly_on_the_grid(ideal in arb_box(), axis in 0usize..3) {
        for phi in PHI_GRID {
            for direction in [Direction::Stretch, Direction::Shrink] {
                let general = check(&ideal, axis, factor_for_iou(phi, direction))?;
                prop_assert!((general - phi).abs() <= 1e-6, "phi {} {:?}: general IoU {}", phi, direction, general);
            }
        }
    }

    #[test]
    fn random_targets_and_factors(ideal in arb_box(), axis in 0usize..3, phi in 0.01f64..1.0, f in 0.01f64..100.0) {
        let general = check(&ideal, axis, factor_for_iou(phi, Direction::Stretch))?;
        prop_assert!((general - phi).abs() <= 1e-6);
        check(&ideal, axis, f)?;
    }

    #[test]
    fn co_centred_iou_is_the_clipping_iou(a in arb_box(), s in prop::array::uniform3(0.02f64..5.0)) {
        let b = OrientedBox { size: Vector3::from(s), ..a };
        let closed = co_centred_iou(&a.size, &b.size).unwrap();
        prop_assert!((closed - iou(&a, &b)).abs() <= 1e-9);
    }
}
