use nalgebra::{Matrix3, Point3, Rotation3, Vector3};
use serde::{Deserialize, Serialize};

use crate::CoreError;

/// An axis-aligned box in the world frame, by its minimum and maximum corners (metres).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Aabb {
    /// Minimum corner.
    pub min: Point3<f64>,
    /// Maximum corner.
    pub max: Point3<f64>,
}

impl Aabb {
    /// The box spanning `min..max`; corners are sorted per axis.
    pub fn new(a: Point3<f64>, b: Point3<f64>) -> Self {
        Self { min: a.inf(&b), max: a.sup(&b) }
    }

    /// Volume in cubic metres.
    pub fn volume(&self) -> f64 {
        let e = self.max - self.min;
        e.x.max(0.0) * e.y.max(0.0) * e.z.max(0.0)
    }

    /// Closed-form IoU of two axis-aligned boxes; 0 when both are degenerate.
    pub fn iou(&self, other: &Aabb) -> f64 {
        let lo = self.min.sup(&other.min);
        let hi = self.max.inf(&other.max);
        let e = hi - lo;
        let inter = e.x.max(0.0) * e.y.max(0.0) * e.z.max(0.0);
        let union = self.volume() + other.volume() - inter;
        if union <= 0.0 { 0.0 } else { (inter / union).clamp(0.0, 1.0) }
    }

    /// Whether `p` lies inside or on the boundary.
    pub fn contains(&self, p: &Point3<f64>) -> bool {
        (0..3).all(|i| p[i] >= self.min[i] && p[i] <= self.max[i])
    }

    /// The same box as an [`OrientedBox`] with identity rotation.
    pub fn to_oriented(&self) -> OrientedBox {
        OrientedBox {
            center: nalgebra::center(&self.min, &self.max),
            size: self.max - self.min,
            rotation: Rotation3::identity(),
        }
    }
}

/// An oriented box: centre in the world frame, full extents along the box axes, and the
/// rotation `world_from_box` (metres, right-handed).
///
/// Serialized as `{"center": [x, y, z], "size": [sx, sy, sz], "rotation": [[r00, r01, r02], ...]}`
/// with the rotation written row by row.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OrientedBox {
    /// Centre in the world frame.
    pub center: Point3<f64>,
    /// Full extents along the box's own axes x, y, z (not half-sizes).
    pub size: Vector3<f64>,
    /// `world_from_box`: column `j` is box axis `j` expressed in the world frame.
    #[serde(with = "rotation_rows")]
    pub rotation: Rotation3<f64>,
}

impl OrientedBox {
    /// A box rotated about the world z axis by `yaw_rad` (counter-clockwise seen from above).
    pub fn from_yaw(center: Point3<f64>, size: Vector3<f64>, yaw_rad: f64) -> Self {
        Self { center, size, rotation: Rotation3::from_axis_angle(&Vector3::z_axis(), yaw_rad) }
    }

    /// An axis-aligned box as an oriented box.
    pub fn axis_aligned(center: Point3<f64>, size: Vector3<f64>) -> Self {
        Self { center, size, rotation: Rotation3::identity() }
    }

    /// Checks that every coordinate is finite, sizes are non-negative and the rotation is proper.
    pub fn validate(&self) -> Result<(), CoreError> {
        let finite = self.center.iter().chain(self.size.iter()).all(|v| v.is_finite())
            && self.rotation.matrix().iter().all(|v| v.is_finite());
        if !finite {
            return Err(CoreError::Invalid { what: "box".into(), detail: "non-finite coordinate".into() });
        }
        if self.size.iter().any(|s| *s < 0.0) {
            return Err(CoreError::Invalid { what: "box".into(), detail: format!("negative size {:?}", self.size) });
        }
        let m = self.rotation.matrix();
        let ortho = (m.transpose() * m - Matrix3::identity()).norm();
        if ortho > 1e-6 || (m.determinant() - 1.0).abs() > 1e-6 {
            return Err(CoreError::Invalid {
                what: "box".into(),
                detail: "rotation is not a proper rotation matrix".into(),
            });
        }
        Ok(())
    }

    /// Half extents along the box axes.
    pub fn half_size(&self) -> Vector3<f64> {
        self.size * 0.5
    }

    /// Volume in cubic metres.
    pub fn volume(&self) -> f64 {
        self.size.x * self.size.y * self.size.z
    }

    /// Box axis `j` in the world frame (`R[:, j]`).
    pub fn axis(&self, j: usize) -> Vector3<f64> {
        self.rotation.matrix().column(j).into_owned()
    }

    /// The eight corners in the world frame; corner `k` has sign `(-1)^bit` per axis bit of `k`.
    pub fn corners(&self) -> [Point3<f64>; 8] {
        let h = self.half_size();
        std::array::from_fn(|k| {
            let local = Vector3::new(
                if k & 1 == 0 { -h.x } else { h.x },
                if k & 2 == 0 { -h.y } else { h.y },
                if k & 4 == 0 { -h.z } else { h.z },
            );
            self.center + self.rotation * local
        })
    }

    /// Whether the world point `p` lies inside or on the boundary.
    pub fn contains(&self, p: &Point3<f64>) -> bool {
        let local = self.rotation.inverse() * (p - self.center);
        let h = self.half_size();
        (0..3).all(|i| local[i].abs() <= h[i])
    }

    /// The point of the box (inside or on its boundary) closest to the world point `p`.
    pub fn closest_point(&self, p: &Point3<f64>) -> Point3<f64> {
        let local = self.rotation.inverse() * (p - self.center);
        let h = self.half_size();
        let clamped = local.zip_map(&h, |v, hv| v.clamp(-hv, hv));
        self.center + self.rotation * clamped
    }

    /// Distance from the world point `p` to the nearest point of the box (0 inside), computed in
    /// the box frame (per-axis excess over the half size).
    pub fn distance_to(&self, p: &Point3<f64>) -> f64 {
        let local = self.rotation.inverse() * (p - self.center);
        let h = self.half_size();
        Vector3::from_fn(|i, _| (local[i].abs() - h[i]).max(0.0)).norm()
    }

    /// The smallest axis-aligned box that contains this box.
    pub fn aabb(&self) -> Aabb {
        let m = self.rotation.matrix().abs();
        let e = m * self.half_size();
        Aabb { min: self.center - e, max: self.center + e }
    }

    /// The same box translated by `delta` (world frame).
    pub fn translated(&self, delta: &Vector3<f64>) -> Self {
        Self { center: self.center + delta, ..*self }
    }

    /// Exact intersection over union with `other` (see [`crate::geometry::iou()`]): 0 for disjoint,
    /// touching or degenerate boxes.
    pub fn iou(&self, other: &OrientedBox) -> f64 {
        super::iou::iou(self, other)
    }

    /// Radius of the vertical cylinder used for collision: half the horizontal diagonal of the
    /// box's footprint, measured in the world x-y plane.
    pub fn horizontal_radius(&self) -> f64 {
        let a = self.aabb();
        let e = a.max - a.min;
        0.5 * (e.x * e.x + e.y * e.y).sqrt()
    }
}

/// Serializes a rotation as three rows, which reads naturally in JSON.
mod rotation_rows {
    use nalgebra::{Matrix3, Rotation3};
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(r: &Rotation3<f64>, s: S) -> Result<S::Ok, S::Error> {
        let m = r.matrix();
        let rows: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]));
        rows.serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Rotation3<f64>, D::Error> {
        let rows = <[[f64; 3]; 3]>::deserialize(d)?;
        let m = Matrix3::from_fn(|i, j| rows[i][j]);
        Ok(Rotation3::from_matrix_unchecked(m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closest_point_and_distance_of_a_rotated_box() {
        let b = OrientedBox::from_yaw(Point3::origin(), Vector3::new(2.0, 1.0, 1.0), std::f64::consts::FRAC_PI_2);
        // Rotated a quarter turn: the long side lies along world y, the half width along x is 0.5.
        let p = Point3::new(5.0, 0.0, 0.0);
        assert!((b.closest_point(&p) - Point3::new(0.5, 0.0, 0.0)).norm() < 1e-12);
        assert!((b.distance_to(&p) - 4.5).abs() < 1e-12);
        let inside = Point3::new(0.1, 0.6, 0.2);
        assert!((b.closest_point(&inside) - inside).norm() < 1e-12);
        assert_eq!(b.distance_to(&inside), 0.0);
        let corner = Point3::new(1.5, 2.0, 1.5);
        assert!((b.distance_to(&corner) - (b.closest_point(&corner) - corner).norm()).abs() < 1e-12);
    }

    #[test]
    fn aabb_of_yawed_box_grows() {
        let b = OrientedBox::from_yaw(Point3::origin(), Vector3::new(2.0, 0.0, 1.0), std::f64::consts::FRAC_PI_4);
        let a = b.aabb();
        assert!((a.max.x - 2f64.sqrt() / 2.0).abs() < 1e-12);
        assert!((a.max.z - 0.5).abs() < 1e-12);
    }

    #[test]
    fn json_round_trip_keeps_rotation() {
        let b = OrientedBox::from_yaw(Point3::new(1.0, 2.0, 3.0), Vector3::new(1.0, 2.0, 0.5), 0.3);
        let s = serde_json::to_string(&b).unwrap();
        let back: OrientedBox = serde_json::from_str(&s).unwrap();
        assert!((back.rotation.matrix() - b.rotation.matrix()).norm() < 1e-15);
        assert!(s.contains("\"rotation\":[["));
    }

    #[test]
    fn validate_rejects_nan_and_reflection() {
        let mut b = OrientedBox::axis_aligned(Point3::origin(), Vector3::new(1.0, 1.0, 1.0));
        assert!(b.validate().is_ok());
        b.center.x = f64::NAN;
        assert!(b.validate().is_err());
        let r = OrientedBox {
            rotation: Rotation3::from_matrix_unchecked(Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0))),
            ..OrientedBox::axis_aligned(Point3::origin(), Vector3::new(1.0, 1.0, 1.0))
        };
        assert!(r.validate().is_err());
    }
}
