//! Convex polyhedra clipped by axis-aligned half-spaces, and their volume.
//!
//! This is the engine behind the exact oriented-box IoU: one box is expressed in the frame of
//! the other, where the other's six faces become the half-spaces `±x_k <= h_k`. Each cut
//! clips every face polygon (Sutherland-Hodgman) and closes the hole with a cap polygon, the
//! convex hull of the points left on the cutting plane. The volume comes from the divergence
//! theorem over the (consistently oriented) faces.
//!
//! Robustness: vertices within `eps` of a cutting plane count as *on* it and are snapped onto
//! it, so coplanar, touching and identical faces never produce slivers of spurious volume. A
//! cut whose vertices are all on the inner side (or on the plane) changes nothing; one whose
//! vertices are all on the outer side (or on the plane) empties the polyhedron.

use nalgebra::{Matrix3, Point3, Vector3};

/// A convex polyhedron as planar faces; each face's vertices run counter-clockwise seen from
/// outside, so that the divergence-theorem volume is positive.
#[derive(Debug, Clone, Default)]
pub(crate) struct Polyhedron {
    faces: Vec<Vec<Point3<f64>>>,
}

impl Polyhedron {
    /// The box with centre `center`, half extents `half` along the columns of `axes`.
    ///
    /// `axes` should be a rotation; if it is a reflection (determinant < 0) the faces are
    /// reversed so that they still face outwards.
    pub(crate) fn from_box(center: Point3<f64>, half: Vector3<f64>, axes: &Matrix3<f64>) -> Self {
        let col = |j: usize| axes.column(j).into_owned() * half[j];
        let reflect = axes.determinant() < 0.0;
        let mut faces = Vec::with_capacity(6);
        for k in 0..3 {
            for sign in [1.0, -1.0] {
                // (u, v, n) right-handed: e_{k+1} x e_{k+2} = e_k; swapping u and v flips n.
                let (mut iu, mut iv) = ((k + 1) % 3, (k + 2) % 3);
                if sign < 0.0 {
                    std::mem::swap(&mut iu, &mut iv);
                }
                let (n, u, v) = (col(k) * sign, col(iu), col(iv));
                let c = center + n;
                let mut face = vec![c - u - v, c + u - v, c + u + v, c - u + v];
                if reflect {
                    face.reverse();
                }
                faces.push(face);
            }
        }
        Self { faces }
    }

    /// Whether nothing is left.
    pub(crate) fn is_empty(&self) -> bool {
        self.faces.is_empty()
    }

    /// Keeps the part with `sign * x[axis] <= bound` (`sign` is +1 or -1). Vertices within
    /// `eps` of the plane count as on it.
    pub(crate) fn clip(&mut self, axis: usize, sign: f64, bound: f64, eps: f64) {
        let raw = |p: &Point3<f64>| sign * p[axis] - bound;
        let (mut any_out, mut any_in) = (false, false);
        for p in self.faces.iter().flatten() {
            let d = raw(p);
            any_out |= d > eps;
            any_in |= d < -eps;
        }
        if !any_out {
            return;
        }
        if !any_in {
            self.faces.clear();
            return;
        }
        let dist = |p: &Point3<f64>| {
            let d = raw(p);
            if d.abs() <= eps { 0.0 } else { d }
        };
        let on_plane = sign * bound;
        let mut cap_points: Vec<Point3<f64>> = Vec::new();
        let mut kept = Vec::with_capacity(self.faces.len() + 1);
        for face in &self.faces {
            let mut out = Vec::with_capacity(face.len() + 1);
            for (i, p) in face.iter().enumerate() {
                let q = &face[(i + 1) % face.len()];
                let (dp, dq) = (dist(p), dist(q));
                if dp <= 0.0 {
                    let mut p = *p;
                    if dp == 0.0 {
                        p[axis] = on_plane;
                        cap_points.push(p);
                    }
                    out.push(p);
                }
                if (dp < 0.0 && dq > 0.0) || (dp > 0.0 && dq < 0.0) {
                    // Always interpolate from the inner end, so that the two faces sharing
                    // this edge compute bit-identical points.
                    let (a, da, b, db) = if dp < 0.0 { (p, dp, q, dq) } else { (q, dq, p, dp) };
                    let mut x = a + (b - a) * (da / (da - db));
                    x[axis] = on_plane;
                    out.push(x);
                    cap_points.push(x);
                }
            }
            // A face lying in the cutting plane is replaced by the cap below.
            if out.len() >= 3 && !out.iter().all(|p| p[axis] == on_plane) {
                kept.push(out);
            }
        }
        let (mut iu, mut iv) = ((axis + 1) % 3, (axis + 2) % 3);
        if sign < 0.0 {
            std::mem::swap(&mut iu, &mut iv);
        }
        let cap = convex_hull_ccw(&cap_points, iu, iv);
        if cap.len() >= 3 {
            kept.push(cap);
        }
        self.faces = kept;
    }

    /// Volume by the divergence theorem: a sum of signed tetrahedra from the origin over a
    /// triangle fan of every face. Exact for closed, outward-oriented polyhedra; callers keep
    /// coordinates near the origin so the sum does not cancel badly.
    pub(crate) fn volume(&self) -> f64 {
        let mut six_v = 0.0;
        for face in &self.faces {
            let p0 = face[0].coords;
            for w in face[1..].windows(2) {
                six_v += p0.dot(&w[0].coords.cross(&w[1].coords));
            }
        }
        six_v / 6.0
    }
}

/// Andrew's monotone chain on the coordinates `(p[iu], p[iv])`: the hull counter-clockwise in
/// that plane, collinear and duplicate points dropped.
fn convex_hull_ccw(points: &[Point3<f64>], iu: usize, iv: usize) -> Vec<Point3<f64>> {
    let mut pts: Vec<Point3<f64>> = points.to_vec();
    pts.sort_by(|a, b| a[iu].total_cmp(&b[iu]).then(a[iv].total_cmp(&b[iv])));
    pts.dedup_by(|a, b| a[iu] == b[iu] && a[iv] == b[iv]);
    if pts.len() < 3 {
        return Vec::new();
    }
    let cross = |o: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>| {
        (a[iu] - o[iu]) * (b[iv] - o[iv]) - (a[iv] - o[iv]) * (b[iu] - o[iu])
    };
    let chain = |iter: &mut dyn Iterator<Item = &Point3<f64>>| {
        let mut out: Vec<Point3<f64>> = Vec::with_capacity(pts.len());
        for p in iter {
            while out.len() >= 2 && cross(&out[out.len() - 2], &out[out.len() - 1], p) <= 0.0 {
                out.pop();
            }
            out.push(*p);
        }
        // The last point of each chain is the first of the other.
        out.pop();
        out
    };
    let mut hull = chain(&mut pts.iter());
    hull.extend(chain(&mut pts.iter().rev()));
    hull
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_cube() -> Polyhedron {
        Polyhedron::from_box(Point3::origin(), Vector3::new(0.5, 0.5, 0.5), &Matrix3::identity())
    }

    #[test]
    fn box_volume_is_product_of_sizes() {
        let axes = *nalgebra::Rotation3::from_euler_angles(0.3, -0.7, 1.1).matrix();
        let p = Polyhedron::from_box(Point3::new(3.0, -2.0, 1.0), Vector3::new(0.5, 1.0, 1.5), &axes);
        assert!((p.volume() - 6.0).abs() < 1e-12, "{}", p.volume());
        let r = Polyhedron::from_box(Point3::origin(), Vector3::new(0.5, 1.0, 1.5), &(-Matrix3::identity()));
        assert!((r.volume() - 6.0).abs() < 1e-12, "reflected box: {}", r.volume());
    }

    #[test]
    fn clipping_a_cube_in_half_halves_its_volume() {
        let mut p = unit_cube();
        p.clip(0, 1.0, 0.0, 1e-12);
        assert!((p.volume() - 0.5).abs() < 1e-15);
        p.clip(1, -1.0, 0.25, 1e-12);
        assert!((p.volume() - 0.5 * 0.75).abs() < 1e-15);
    }

    #[test]
    fn clipping_on_a_face_plane_keeps_or_empties() {
        let mut keep = unit_cube();
        keep.clip(2, 1.0, 0.5, 1e-12);
        assert!((keep.volume() - 1.0).abs() < 1e-15);
        let mut gone = unit_cube();
        gone.clip(2, -1.0, -0.5, 1e-12);
        assert!(gone.is_empty());
    }

    #[test]
    fn corner_cut_makes_a_tetrahedron() {
        // A unit cube turned 45 degrees about z: its x extent is +-sqrt(1/2).
        let axes = *nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_4).matrix();
        let mut p = Polyhedron::from_box(Point3::origin(), Vector3::new(0.5, 0.5, 0.5), &axes);
        p.clip(0, 1.0, 0.0, 1e-12);
        assert!((p.volume() - 0.5).abs() < 1e-14);
        // Cut off the corner at x >= sqrt(2)/2 - 0.1: a triangular prism of area 0.1^2, depth 1.
        let mut q = Polyhedron::from_box(Point3::origin(), Vector3::new(0.5, 0.5, 0.5), &axes);
        q.clip(0, -1.0, -(0.5f64.sqrt() - 0.1), 1e-12);
        assert!((q.volume() - 0.01).abs() < 1e-14, "{}", q.volume());
    }
}
