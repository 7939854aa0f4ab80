//! The pinhole camera: intrinsics, the pose of a turn's frames, and back-projection of depth
//! to world points.
//!
//! Camera frame: looks along +z, x right, y down. Pixel `(u, v)` covers `[u, u + 1) x [v, v + 1)`
//! and its ray passes through its centre; the principal point is the image centre and pixels are
//! square.

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use vlnbound_core::SensorFrame;

use crate::SensorError;

/// Pinhole intrinsics in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinholeIntrinsics {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Focal length along x, pixels.
    pub fx: f64,
    /// Focal length along y, pixels.
    pub fy: f64,
    /// Principal point x, pixels.
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
}

impl PinholeIntrinsics {
    /// Square pixels with the given horizontal field of view: `fx = fy = (width / 2) / tan(hfov / 2)`.
    pub fn from_hfov(width: u32, height: u32, hfov_rad: f64) -> Self {
        let fx = 0.5 * f64::from(width) / (0.5 * hfov_rad).tan();
        Self { width, height, fx, fy: fx, cx: 0.5 * f64::from(width), cy: 0.5 * f64::from(height) }
    }

    /// The intrinsics a [`SensorFrame`] implies (square pixels, centred principal point, its
    /// vertical field of view).
    pub fn of_frame(frame: &SensorFrame) -> Self {
        let fy = 0.5 * f64::from(frame.height) / (0.5 * frame.vfov_rad).tan();
        Self {
            width: frame.width,
            height: frame.height,
            fx: fy,
            fy,
            cx: 0.5 * f64::from(frame.width),
            cy: 0.5 * f64::from(frame.height),
        }
    }

    /// Vertical field of view, radians.
    pub fn vfov_rad(&self) -> f64 {
        2.0 * (0.5 * f64::from(self.height) / self.fy).atan()
    }

    /// The ray through the centre of pixel `(u, v)`, camera frame, scaled to unit z: a point at
    /// z-depth `z` along it is `z * ray`.
    pub fn ray_in_camera(&self, u: u32, v: u32) -> Vector3<f64> {
        Vector3::new((f64::from(u) + 0.5 - self.cx) / self.fx, (f64::from(v) + 0.5 - self.cy) / self.fy, 1.0)
    }

    /// The 3x3 camera matrix `K`.
    pub fn matrix(&self) -> Matrix3<f64> {
        Matrix3::new(self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0)
    }
}

/// `world_from_camera` of a camera at `position_in_world` looking at `heading_rad` (clockwise from
/// world +y, the Matterport convention) and `elevation_rad` (up positive), without roll.
pub fn world_from_camera(position_in_world: &Point3<f64>, heading_rad: f64, elevation_rad: f64) -> Isometry3<f64> {
    let (sh, ch) = heading_rad.sin_cos();
    let (se, ce) = elevation_rad.sin_cos();
    let forward = Vector3::new(sh * ce, ch * ce, se);
    let right = Vector3::new(ch, -sh, 0.0);
    let down = forward.cross(&right);
    let rotation = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[right, down, forward]));
    Isometry3::from_parts(Translation3::from(position_in_world.coords), UnitQuaternion::from_rotation_matrix(&rotation))
}

/// One back-projected depth pixel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BackprojectedPoint {
    /// Pixel column.
    pub u: u32,
    /// Pixel row.
    pub v: u32,
    /// The surface point, world frame, metres.
    pub point_in_world: Point3<f64>,
}

/// The world points of every pixel of `frame` with a return (depth > 0), row-major. The frame's
/// depth is z-depth along the optical axis; the ray passes through the pixel's centre.
pub fn backproject(frame: &SensorFrame) -> Result<Vec<BackprojectedPoint>, SensorError> {
    let (w, h) = (frame.width, frame.height);
    if frame.depth_m.len() != w as usize * h as usize {
        return Err(SensorError::Data(format!("frame depth has {} values for {w} x {h} pixels", frame.depth_m.len())));
    }
    let k = PinholeIntrinsics::of_frame(frame);
    let m = frame.world_from_camera.rotation.to_rotation_matrix();
    let t = frame.world_from_camera.translation.vector;
    let mut out = Vec::new();
    for v in 0..h {
        for u in 0..w {
            let z = frame.depth_m[(v * w + u) as usize];
            if z > 0.0 && z.is_finite() {
                let p = k.ray_in_camera(u, v) * f64::from(z);
                out.push(BackprojectedPoint { u, v, point_in_world: Point3::from(m * p + t) });
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heading_zero_looks_along_plus_y_and_ninety_along_plus_x() {
        let p = Point3::new(1.0, 2.0, 1.5);
        let f0 = world_from_camera(&p, 0.0, 0.0) * Vector3::z();
        assert!((f0 - Vector3::y()).norm() < 1e-12);
        let f90 = world_from_camera(&p, std::f64::consts::FRAC_PI_2, 0.0) * Vector3::z();
        assert!((f90 - Vector3::x()).norm() < 1e-12);
        // Image y (down) points to world -z at zero elevation.
        let down = world_from_camera(&p, 0.3, 0.0) * Vector3::y();
        assert!((down + Vector3::z()).norm() < 1e-12);
        let up = world_from_camera(&p, 0.0, 0.5) * Vector3::z();
        assert!(up.z > 0.4);
    }

    #[test]
    fn default_intrinsics_have_fx_half_width() {
        let k = PinholeIntrinsics::from_hfov(160, 120, 90f64.to_radians());
        assert!((k.fx - 80.0).abs() < 1e-9);
        assert!((k.vfov_rad() - 2.0 * (60.0f64 / 80.0).atan()).abs() < 1e-12);
    }
}
