//! Tests of the exact oriented-box IoU: Monte Carlo agreement, the axis-aligned closed form,
//! degenerate inputs, and properties (symmetry, range, self-IoU, rigid-motion invariance).

use nalgebra::{Isometry3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{Aabb, OrientedBox, intersection_volume, iou};

const SAMPLES: u64 = 1_000_000;

fn obb(center: [f64; 3], size: [f64; 3], rotation: Rotation3<f64>) -> OrientedBox {
    OrientedBox { center: Point3::from(center), size: Vector3::from(size), rotation }
}

fn unit_f64(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Draws `SAMPLES` points uniformly in `a` and counts those inside `b`.
fn hits_in_b(a: &OrientedBox, b: &OrientedBox, seed: u64) -> u64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // b_from_a, as plain arrays: the loop runs unoptimised in a debug build.
    let rb_t = b.rotation.matrix().transpose();
    let m = rb_t * a.rotation.matrix();
    let t = rb_t * (a.center - b.center);
    let m: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]));
    let (ha, hb) = (a.half_size(), b.half_size());
    let mut hits = 0;
    for _ in 0..SAMPLES {
        let u = [
            (2.0 * unit_f64(&mut rng) - 1.0) * ha.x,
            (2.0 * unit_f64(&mut rng) - 1.0) * ha.y,
            (2.0 * unit_f64(&mut rng) - 1.0) * ha.z,
        ];
        let inside = (0..3).all(|i| (m[i][0] * u[0] + m[i][1] * u[1] + m[i][2] * u[2] + t[i]).abs() <= hb[i]);
        hits += u64::from(inside);
    }
    hits
}

/// Checks the exact IoU against a Monte Carlo estimate within 3 sigma.
///
/// Estimator: `I_hat = V_a * k / n` with `k ~ Binomial(n, p)`, `p = I / V_a` taken from the
/// exact value under test (the null hypothesis), so `sd(I_hat) = V_a sqrt(p (1 - p) / n)`.
/// The IoU estimate `f(I_hat) = I_hat / (V_a + V_b - I_hat)` has
/// `f'(I) = (V_a + V_b) / (V_a + V_b - I)^2`, so `sd(IoU_hat) = f'(I) sd(I_hat)` (delta method).
/// When `p` is 0 or 1 the estimate must match exactly.
fn check_monte_carlo(name: &str, a: &OrientedBox, b: &OrientedBox, seed: u64) {
    let exact_i = intersection_volume(a, b);
    let exact_iou = iou(a, b);
    let (va, vb) = (a.volume(), b.volume());
    let n = SAMPLES as f64;
    let k = hits_in_b(a, b, seed) as f64;
    let p = (exact_i / va).clamp(0.0, 1.0);
    let sd_i = va * (p * (1.0 - p) / n).sqrt();
    let i_hat = va * k / n;
    let sd_iou = (va + vb) / (va + vb - exact_i).powi(2) * sd_i;
    let iou_hat = i_hat / (va + vb - i_hat);
    eprintln!("{name}: exact IoU {exact_iou:.6}, MC {iou_hat:.6} +- {sd_iou:.2e}");
    assert!((i_hat - exact_i).abs() <= 3.0 * sd_i + 1e-12 * va, "{name}: I exact {exact_i}, MC {i_hat} (sd {sd_i})");
    assert!(
        (iou_hat - exact_iou).abs() <= 3.0 * sd_iou + 1e-12,
        "{name}: IoU exact {exact_iou}, MC {iou_hat} (sd {sd_iou})"
    );
}

fn yaw(rad: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::z_axis(), rad)
}

#[test]
fn monte_carlo_identical() {
    let a = obb([1.0, 2.0, 0.5], [1.2, 0.8, 2.0], Rotation3::from_euler_angles(0.4, -0.3, 1.0));
    check_monte_carlo("identical", &a, &a, 1);
    assert!((iou(&a, &a) - 1.0).abs() < 1e-12);
}

#[test]
fn monte_carlo_contained() {
    let outer = obb([0.0, 0.0, 0.0], [3.0, 2.0, 2.5], yaw(0.3));
    let inner = obb([0.2, -0.1, 0.3], [1.0, 0.5, 0.8], Rotation3::from_euler_angles(0.5, 0.2, -0.7));
    check_monte_carlo("contained", &inner, &outer, 2);
    let expected = inner.volume() / outer.volume();
    assert!((iou(&inner, &outer) - expected).abs() < 1e-12);
}

#[test]
fn monte_carlo_disjoint() {
    let a = obb([0.0, 0.0, 0.0], [1.0, 1.0, 1.0], yaw(0.7));
    let b = obb([2.5, 0.3, 0.0], [1.0, 2.0, 1.0], Rotation3::from_euler_angles(0.3, 0.3, 0.3));
    check_monte_carlo("disjoint", &a, &b, 3);
    assert_eq!(iou(&a, &b), 0.0);
}

#[test]
fn monte_carlo_touching_face_to_face() {
    let r = Rotation3::from_euler_angles(0.9, -0.4, 2.1);
    let a = obb([0.0, 0.0, 0.0], [1.0, 1.0, 1.0], r);
    // b shares a's +x face: centre moved by (0.5 + 0.75) along a's x axis, same orientation.
    let b = OrientedBox {
        center: a.center + r * Vector3::new(1.25, 0.2, -0.1),
        size: Vector3::new(1.5, 1.0, 1.0),
        rotation: r,
    };
    check_monte_carlo("touching", &a, &b, 4);
    // Exactly zero, not a sliver: vertices within the plane tolerance count as on the plane.
    assert_eq!(intersection_volume(&a, &b), 0.0);
    assert_eq!(intersection_volume(&b, &a), 0.0);
    let aa = obb([0.0, 0.0, 0.0], [1.0, 1.0, 1.0], Rotation3::identity());
    let bb = obb([1.0, 0.0, 0.0], [1.0, 1.0, 1.0], Rotation3::identity());
    assert_eq!(iou(&aa, &bb), 0.0);
}

#[test]
fn monte_carlo_shifted() {
    let a = obb([0.0, 0.0, 0.0], [2.0, 1.0, 1.5], Rotation3::identity());
    let b = obb([0.6, 0.3, -0.4], [2.0, 1.0, 1.5], Rotation3::identity());
    check_monte_carlo("shifted", &a, &b, 5);
    let expected_i = 1.4 * 0.7 * 1.1;
    assert!((intersection_volume(&a, &b) - expected_i).abs() < 1e-12);
}

#[test]
fn monte_carlo_yaw_45() {
    let a = obb([0.0, 0.0, 0.0], [2.0, 2.0, 1.0], Rotation3::identity());
    let b = obb([0.0, 0.0, 0.0], [2.0, 2.0, 1.0], yaw(std::f64::consts::FRAC_PI_4));
    check_monte_carlo("yaw 45", &a, &b, 6);
    // Two concentric squares turned 45 degrees overlap in a regular octagon of inradius 1:
    // area 8 (sqrt 2 - 1), so IoU = 8 (sqrt 2 - 1) / (8 - 8 (sqrt 2 - 1)).
    let octagon = 8.0 * (2f64.sqrt() - 1.0);
    assert!((iou(&a, &b) - octagon / (8.0 - octagon)).abs() < 1e-12);
}

#[test]
fn monte_carlo_yaw_30_vs_minus_15() {
    let a = obb([0.1, -0.2, 0.0], [2.0, 1.0, 1.2], yaw(30f64.to_radians()));
    let b = obb([0.4, 0.1, 0.2], [1.5, 1.5, 1.0], yaw(-15f64.to_radians()));
    check_monte_carlo("yaw 30 vs -15", &a, &b, 7);
}

#[test]
fn monte_carlo_full_rotations() {
    let cases = [
        (
            obb([0.0, 0.0, 0.0], [1.0, 2.0, 3.0], Rotation3::from_euler_angles(0.3, 0.8, -1.2)),
            obb([0.3, -0.2, 0.4], [2.0, 1.0, 1.5], Rotation3::from_euler_angles(-1.1, 0.4, 2.5)),
        ),
        (
            obb([0.0, 0.0, 0.0], [0.5, 0.5, 4.0], Rotation3::from_euler_angles(1.2, 0.0, 0.0)),
            obb([0.0, 0.1, 0.0], [0.5, 0.5, 4.0], Rotation3::from_euler_angles(0.0, 1.2, 0.0)),
        ),
        (
            obb([1.0, 1.0, 1.0], [1.0, 1.0, 1.0], Rotation3::from_euler_angles(0.6, 0.6, 0.6)),
            obb([1.2, 1.3, 0.9], [0.8, 1.4, 0.6], Rotation3::from_euler_angles(2.0, -0.5, 0.1)),
        ),
        (
            obb([0.0, 0.0, 0.0], [3.0, 0.2, 1.0], Rotation3::from_euler_angles(0.1, 0.2, 0.3)),
            obb([0.5, 0.0, 0.0], [0.3, 3.0, 1.0], Rotation3::from_euler_angles(-0.2, 0.1, 0.9)),
        ),
    ];
    for (i, (a, b)) in cases.iter().enumerate() {
        assert!(iou(a, b) > 0.0, "case {i} should overlap");
        check_monte_carlo(&format!("3D rotation {i}"), a, b, 10 + i as u64);
    }
}

#[test]
fn axis_aligned_matches_closed_form() {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let grid = |rng: &mut ChaCha8Rng| f64::from(rng.random_range(-8i32..=8)) * 0.25;
    for case in 0..2000 {
        // Quarter-metre grid coordinates make touching, identical and contained boxes common.
        let corner = |rng: &mut ChaCha8Rng| Point3::new(grid(rng), grid(rng), grid(rng));
        let a = Aabb::new(corner(&mut rng), corner(&mut rng));
        let b = if case % 7 == 0 { a } else { Aabb::new(corner(&mut rng), corner(&mut rng)) };
        let expected = a.iou(&b);
        let got = iou(&a.to_oriented(), &b.to_oriented());
        assert!((got - expected).abs() <= 1e-12, "case {case}: {a:?} {b:?}: clip {got} closed form {expected}");
    }
}

#[test]
fn degenerate_and_non_finite_boxes_give_zero() {
    let unit = obb([0.0, 0.0, 0.0], [1.0, 1.0, 1.0], yaw(0.2));
    let flat = obb([0.0, 0.0, 0.0], [1.0, 1.0, 0.0], yaw(0.2));
    let point = obb([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], Rotation3::identity());
    let mut nan = unit;
    nan.center.y = f64::NAN;
    let mut inf = unit;
    inf.size.x = f64::INFINITY;
    for (name, b) in [("flat", flat), ("point", point), ("nan", nan), ("inf", inf)] {
        for (x, y) in [(&unit, &b), (&b, &unit), (&b, &b)] {
            assert_eq!(iou(x, y), 0.0, "{name}");
            assert_eq!(intersection_volume(x, y), 0.0, "{name}");
        }
    }
}

#[test]
fn contained_face_and_shared_faces() {
    // b inside a with one face in a's face plane, turned about that face's normal.
    let a = obb([0.0, 0.0, 0.0], [2.0, 2.0, 2.0], Rotation3::identity());
    let b = obb([0.0, 0.0, 0.5], [1.0, 1.0, 1.0], yaw(0.6));
    assert!((iou(&a, &b) - 1.0 / 8.0).abs() < 1e-12);
    // Same-orientation boxes sharing three faces.
    let c = obb([0.5, 0.5, 0.5], [1.0, 1.0, 1.0], Rotation3::identity());
    assert!((iou(&a, &c) - 1.0 / 8.0).abs() < 1e-12);
}

fn arb_box() -> impl Strategy<Value = OrientedBox> {
    (prop::array::uniform3(-1.0f64..1.0), prop::array::uniform3(0.05f64..3.0), prop::array::uniform4(-1.0f64..1.0))
        .prop_map(|(c, s, q)| {
            let quat = nalgebra::Quaternion::new(q[0], q[1], q[2], q[3] + 1e-3);
            obb(c, s, UnitQuaternion::from_quaternion(quat).to_rotation_matrix())
        })
}

fn arb_motion() -> impl Strategy<Value = Isometry3<f64>> {
    (prop::array::uniform3(-50.0f64..50.0), prop::array::uniform4(-1.0f64..1.0)).prop_map(|(t, q)| {
        let quat = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0] + 1e-3, q[1], q[2], q[3]));
        Isometry3::from_parts(Translation3::from(Vector3::from(t)), quat)
    })
}

fn moved(m: &Isometry3<f64>, b: &OrientedBox) -> OrientedBox {
    OrientedBox { center: m * b.center, size: b.size, rotation: m.rotation.to_rotation_matrix() * b.rotation }
}

proptest! {
    #[test]
    fn prop_symmetric_and_in_range(a in arb_box(), b in arb_box()) {
        let (ab, ba) = (iou(&a, &b), iou(&b, &a));
        prop_assert_eq!(ab, ba);
        prop_assert!((0.0..=1.0).contains(&ab));
        let i = intersection_volume(&a, &b);
        prop_assert!(i >= 0.0 && i <= a.volume().min(b.volume()));
    }

    #[test]
    fn prop_self_iou_is_one(b in arb_box()) {
        prop_assert!((iou(&b, &b) - 1.0).abs() < 1e-12, "{}", iou(&b, &b));
    }

    #[test]
    fn prop_rigid_motion_invariant(a in arb_box(), b in arb_box(), m in arb_motion()) {
        let before = iou(&a, &b);
        let after = iou(&moved(&m, &a), &moved(&m, &b));
        prop_assert!((before - after).abs() < 1e-9, "{} vs {}", before, after);
    }

    #[test]
    fn prop_translate_along_own_axes_matches_product(b in arb_box(), f in prop::array::uniform3(-1.2f64..1.2)) {
        // A box and its translate by box-frame offset d overlap in prod(max(0, s_i - |d_i|)).
        let d = Vector3::new(f[0] * b.size.x, f[1] * b.size.y, f[2] * b.size.z);
        let moved = b.translated(&(b.rotation * d));
        let expected: f64 = (0..3).map(|i| (b.size[i] - d[i].abs()).max(0.0)).product();
        prop_assert!((intersection_volume(&b, &moved) - expected).abs() <= 1e-10 * b.volume());
    }
}
