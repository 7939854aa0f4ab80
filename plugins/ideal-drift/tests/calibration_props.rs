//! The drift hits its target IoU, checked against the general clipping IoU of the core.

use nalgebra::{Point3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use vlnbound_ideal_drift::{DriftAxes, drift_box};
use vlnbound_plugin_sdk::core::OrientedBox;
use vlnbound_plugin_sdk::core::geometry::iou;

const PHI_GRID: [f64; 7] = [0.05, 0.2, 0.4, 0.6, 0.8, 0.95, 1.0];

fn arb_box() -> impl Strategy<Value = OrientedBox> {
    (prop::array::uniform3(-20.0f64..20.0), prop::array::uniform3(0.05f64..5.0), prop::array::uniform4(-1.0f64..1.0))
        .prop_map(|(c, s, q)| {
            let rotation = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0] + 1e-3, q[1], q[2], q[3]))
                .to_rotation_matrix();
            OrientedBox { center: Point3::from(c), size: Vector3::from(s), rotation }
        })
}

fn arb_signs() -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(any::<bool>()).prop_map(|b| Vector3::from_fn(|i, _| if b[i] { 1.0 } else { -1.0 }))
}

/// Checks one drift: target met by the general IoU, closed form equal to it, size and
/// rotation kept, and the translation pointing along the sign vector.
fn check(ideal: &OrientedBox, signs: &Vector3<f64>, axes: DriftAxes, phi: f64) -> Result<(), TestCaseError> {
    let d = drift_box(ideal, signs, axes, phi);
    let general = iou(&d.bbox, ideal);
    let achieved = d.achieved_iou.ok_or_else(|| TestCaseError::fail("no achieved IoU"))?;
    prop_assert!((general - phi).abs() <= 1e-6, "{:?} phi {}: general IoU {}", axes, phi, general);
    prop_assert!(
        (achieved - general).abs() <= 1e-9,
        "{:?} phi {}: closed form {} vs general {}",
        axes,
        phi,
        achieved,
        general
    );
    prop_assert_eq!(d.bbox.size, ideal.size);
    prop_assert_eq!(d.bbox.rotation, ideal.rotation);
    let along = match axes {
        DriftAxes::World => *signs,
        DriftAxes::Box => ideal.rotation * signs,
    };
    // delta = t * along with t >= 0.
    let t = d.delta_in_world.dot(&along) / along.norm_squared();
    prop_assert!(t >= 0.0 && (d.delta_in_world - along * t).norm() <= 1e-12 * (1.0 + t));
    prop_assert!(
        (d.bbox.center - ideal.center - d.delta_in_world).norm() <= 1e-12 * (1.0 + ideal.center.coords.norm())
    );
    if phi == 1.0 {
        prop_assert_eq!(d.delta_in_world, Vector3::zeros());
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn drift_meets_target_on_phi_grid(ideal in arb_box(), signs in arb_signs()) {
        for axes in [DriftAxes::World, DriftAxes::Box] {
            for phi in PHI_GRID {
                check(&ideal, &signs, axes, phi)?;
            }
        }
    }

    #[test]
    fn drift_meets_random_target(ideal in arb_box(), signs in arb_signs(), phi in 1e-4f64..1.0) {
        check(&ideal, &signs, DriftAxes::World, phi)?;
        check(&ideal, &signs, DriftAxes::Box, phi)?;
    }

    #[test]
    fn zero_target_just_touches(ideal in arb_box(), signs in arb_signs()) {
        for axes in [DriftAxes::World, DriftAxes::Box] {
            let touching = drift_box(&ideal, &signs, axes, 0.0);
            prop_assert_eq!(touching.achieved_iou, Some(0.0));
            prop_assert!(iou(&touching.bbox, &ideal) <= 1e-9);
            // Any smaller drift still overlaps: phi = 0 is the smallest drift with IoU 0.
            let shy = ideal.translated(&(touching.delta_in_world * (1.0 - 1e-6)));
            prop_assert!(iou(&shy, &ideal) > 0.0, "{:?}", axes);
        }
    }
}
