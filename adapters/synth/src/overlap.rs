//! Exact overlap of oriented boxes by the separating-axis theorem (15 axes), in `f64`.

use nalgebra::Vector3;
use vlnbound_core::OrientedBox;

/// Whether two boxes interpenetrate by more than `tol` metres along every axis. Boxes that only
/// touch (a monitor standing on a desk) do not overlap.
pub fn boxes_overlap(a: &OrientedBox, b: &OrientedBox, tol: f64) -> bool {
    let ra = a.rotation.matrix();
    let rb = b.rotation.matrix();
    let ha = a.half_size();
    let hb = b.half_size();
    let t = b.center - a.center;
    let axes_a: [Vector3<f64>; 3] = std::array::from_fn(|i| ra.column(i).into_owned());
    let axes_b: [Vector3<f64>; 3] = std::array::from_fn(|i| rb.column(i).into_owned());
    let separated_on = |l: &Vector3<f64>| -> bool {
        let n = l.norm();
        if n < 1e-9 {
            return false; // parallel edges: the face axes decide
        }
        let l = l / n;
        let pa: f64 = (0..3).map(|i| ha[i] * axes_a[i].dot(&l).abs()).sum();
        let pb: f64 = (0..3).map(|i| hb[i] * axes_b[i].dot(&l).abs()).sum();
        t.dot(&l).abs() >= pa + pb - tol
    };
    for l in axes_a.iter().chain(axes_b.iter()) {
        if separated_on(l) {
            return false;
        }
    }
    for x in &axes_a {
        for y in &axes_b {
            if separated_on(&x.cross(y)) {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point3;

    fn cube(x: f64, y: f64, z: f64, yaw: f64) -> OrientedBox {
        OrientedBox::from_yaw(Point3::new(x, y, z), Vector3::new(1.0, 1.0, 1.0), yaw)
    }

    #[test]
    fn touching_is_not_overlapping_and_penetration_is() {
        assert!(!boxes_overlap(&cube(0.0, 0.0, 0.0, 0.0), &cube(1.0, 0.0, 0.0, 0.0), 1e-6));
        assert!(boxes_overlap(&cube(0.0, 0.0, 0.0, 0.0), &cube(0.99, 0.0, 0.0, 0.0), 1e-6));
        assert!(!boxes_overlap(&cube(0.0, 0.0, 0.0, 0.0), &cube(0.0, 0.0, 1.0, 0.3), 1e-6));
        // A 45-degree cube reaches sqrt(2)/2 from its centre along x.
        let r = std::f64::consts::FRAC_1_SQRT_2;
        assert!(boxes_overlap(
            &cube(0.0, 0.0, 0.0, 0.0),
            &cube(0.5 + r - 0.01, 0.0, 0.0, std::f64::consts::FRAC_PI_4),
            1e-6
        ));
        assert!(!boxes_overlap(
            &cube(0.0, 0.0, 0.0, 0.0),
            &cube(0.5 + r + 0.01, 0.0, 0.0, std::f64::consts::FRAC_PI_4),
            1e-6
        ));
        // Edge-edge separation: two 45-degree-tilted boxes whose faces' axes all overlap.
        let tilted = |x: f64| OrientedBox {
            center: Point3::new(x, 0.0, 0.0),
            size: Vector3::new(1.0, 1.0, 1.0),
            rotation: nalgebra::Rotation3::from_euler_angles(
                0.0,
                std::f64::consts::FRAC_PI_4,
                std::f64::consts::FRAC_PI_4,
            ),
        };
        assert!(boxes_overlap(&tilted(0.0), &tilted(0.5), 1e-6));
    }
}
