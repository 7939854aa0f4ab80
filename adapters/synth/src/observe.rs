//! Ideal observations: which objects and which other viewpoints a viewpoint sees.
//!
//! REVERIE's rule for real scans lists the objects within 3 m of a viewpoint; here an object is
//! seen when the closest point of its box is within [`OBSERVATION_RANGE_M`] of the camera and a
//! line of sight to it (to its centre, or to just inside its closest point) is not blocked by a
//! wall. Door openings let sight through; furniture does not block sight.

use nalgebra::Point3;
use vlnbound_core::OrientedBox;

use crate::geometry::Colliders;

/// Range of the ideal observation, metres (REVERIE's 3 m).
pub const OBSERVATION_RANGE_M: f64 = 3.0;

/// Whether the camera at `camera` sees the object box `b` under the rule above.
pub fn sees(walls: &Colliders, camera: &Point3<f64>, b: &OrientedBox) -> bool {
    let near = b.closest_point(camera);
    if (near - camera).norm() > OBSERVATION_RANGE_M {
        return false;
    }
    // Just inside the closest point, so a line of sight does not graze the box's own face.
    let inside = near + (b.center - near) * 0.05;
    !walls.segment_blocked(camera, &b.center) || !walls.segment_blocked(camera, &inside)
}

/// For every camera, the indices of the boxes it sees, ascending.
pub fn observations(walls: &Colliders, cameras: &[Point3<f64>], boxes: &[OrientedBox]) -> Vec<Vec<usize>> {
    cameras.iter().map(|c| (0..boxes.len()).filter(|&i| sees(walls, c, &boxes[i])).collect()).collect()
}

/// Symmetric camera-to-camera visibility (line of sight not blocked by a wall).
pub fn mutual_visibility(walls: &Colliders, cameras: &[Point3<f64>]) -> Vec<Vec<bool>> {
    let n = cameras.len();
    let mut vis = vec![vec![false; n]; n];
    for i in 0..n {
        vis[i][i] = true;
        for j in i + 1..n {
            let v = !walls.segment_blocked(&cameras[i], &cameras[j]);
            vis[i][j] = v;
            vis[j][i] = v;
        }
    }
    vis
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn walls_block_sight_and_range_limits_it() {
        let wall = OrientedBox::axis_aligned(Point3::new(1.0, 0.0, 1.3), Vector3::new(0.14, 6.0, 2.6));
        let walls = Colliders::new(&[wall]);
        let cam = Point3::new(0.0, 0.0, 1.5);
        let chair = |x: f64, y: f64| OrientedBox::axis_aligned(Point3::new(x, y, 0.45), Vector3::new(0.5, 0.5, 0.9));
        assert!(sees(&walls, &cam, &chair(0.6, 0.0)));
        assert!(!sees(&walls, &cam, &chair(1.6, 0.0)), "behind the wall");
        // The chair's closest point (0.35, 0, 0.9) is 2.62 m from x = -2.2 and 3.40 m from x = -3.
        assert!(sees(&walls, &Point3::new(-2.2, 0.0, 1.5), &chair(0.6, 0.0)));
        assert!(!sees(&walls, &Point3::new(-3.0, 0.0, 1.5), &chair(0.6, 0.0)), "out of range");
        let vis = mutual_visibility(&walls, &[cam, Point3::new(0.0, 2.0, 1.5), Point3::new(2.0, 0.0, 1.5)]);
        assert!(vis[0][1] && vis[1][0] && !vis[0][2] && !vis[2][1]);
    }

    #[test]
    fn closest_point_of_rotated_box() {
        let b = OrientedBox::from_yaw(Point3::origin(), Vector3::new(2.0, 1.0, 1.0), std::f64::consts::FRAC_PI_2);
        let p = b.closest_point(&Point3::new(5.0, 0.0, 0.0));
        assert!((p - Point3::new(0.5, 0.0, 0.0)).norm() < 1e-9);
    }
}
