//! Which boxes a pixel's ray must test: per viewpoint, the boxes in range; per frame, screen-space
//! bins of those boxes.
//!
//! Every ray of a frame starts at the camera, so a frame is closer to rasterisation than to
//! general ray tracing: each box is clipped against the near plane and projected, and its pixel
//! rectangle is added to the 16 x 16 pixel tiles it overlaps, with its nearest z-depth. A pixel
//! tests its tile's boxes nearest first and stops when the next box's nearest z-depth is beyond
//! the best hit, so it usually tests one to three boxes. (A median-split BVH over the same boxes
//! ran at 3.5 M rays/s on a synthetic house; these bins are several times faster.) Boxes out of
//! range or containing the camera are culled per viewpoint (a camera inside an annotated box,
//! such as a rug's or a region's, would otherwise see only the box's inside).

use nalgebra::{Matrix3, Point3, Vector3};

use crate::camera::PinholeIntrinsics;
use crate::scene::Solid;

/// Tile side, pixels.
const TILE_PX: u32 = 16;
/// Near plane for clipping, metres of z-depth.
const NEAR_M: f64 = 1e-4;
/// The 12 edges of a box, as corner index pairs (corner `k` has bit `j` set for `+half[j]`).
const EDGES: [(usize, usize); 12] =
    [(0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (4, 6), (5, 7), (0, 4), (1, 5), (2, 6), (3, 7)];

/// One box, ready for slab tests from the camera.
#[derive(Debug, Clone, Copy)]
struct Prim {
    /// `box_from_world` rows.
    rows: [[f64; 3]; 3],
    /// The camera position in the box frame.
    origin_in_box: [f64; 3],
    half: [f64; 3],
    /// Corners minus the camera position, world frame.
    corners: [Vector3<f64>; 8],
    /// Index into the scene's solids.
    solid: u32,
}

/// The first box along a ray.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BoxHit {
    /// Ray parameter of the hit (z-depth, for camera rays with unit forward component).
    pub t: f64,
    /// Index into the scene's solids.
    pub solid: u32,
    /// The box axis of the entered face.
    pub axis: u8,
    /// `+1` or `-1`: the sign of that axis on the outward normal.
    pub sign: f64,
}

/// The boxes one viewpoint can see.
#[derive(Debug, Clone)]
pub(crate) struct ViewBoxes {
    prims: Vec<Prim>,
}

/// Per tile of one frame: `(nearest z-depth, prim index)`, nearest first.
#[derive(Debug, Clone)]
pub(crate) struct FrameBins {
    tiles_x: u32,
    tiles: Vec<Vec<(f64, u32)>>,
}

impl ViewBoxes {
    /// Boxes of `solids` within `range_m` of `camera` (nearest point) and not containing it.
    pub(crate) fn build(solids: &[Solid], camera: &Point3<f64>, range_m: f64) -> Self {
        let mut prims = Vec::new();
        for (i, s) in solids.iter().enumerate() {
            let b = &s.bbox;
            let local = b.rotation.inverse() * (camera - b.center);
            let h = b.half_size();
            let outside = Vector3::from_fn(|k, _| (local[k].abs() - h[k]).max(0.0));
            if outside.norm() > range_m || outside == Vector3::zeros() {
                continue;
            }
            let m = b.rotation.matrix();
            let rows = [
                [m[(0, 0)], m[(1, 0)], m[(2, 0)]],
                [m[(0, 1)], m[(1, 1)], m[(2, 1)]],
                [m[(0, 2)], m[(1, 2)], m[(2, 2)]],
            ];
            let corners = std::array::from_fn(|k| {
                let sign = |j: usize| if k >> j & 1 == 1 { 1.0 } else { -1.0 };
                b.center + m * Vector3::new(sign(0) * h.x, sign(1) * h.y, sign(2) * h.z) - camera
            });
            prims.push(Prim {
                rows,
                origin_in_box: [local.x, local.y, local.z],
                half: [h.x, h.y, h.z],
                corners,
                solid: i as u32,
            });
        }
        Self { prims }
    }

    /// Number of boxes kept.
    pub(crate) fn len(&self) -> usize {
        self.prims.len()
    }

    /// The bins of a frame whose `world_from_camera` rotation is `camera_axes_in_world`.
    pub(crate) fn bin(&self, camera_axes_in_world: &Matrix3<f64>, k: &PinholeIntrinsics) -> FrameBins {
        let camera_from_world = camera_axes_in_world.transpose();
        let tiles_x = k.width.div_ceil(TILE_PX);
        let tiles_y = k.height.div_ceil(TILE_PX);
        let mut tiles = vec![Vec::new(); (tiles_x * tiles_y) as usize];
        for (index, p) in self.prims.iter().enumerate() {
            let corners: [Vector3<f64>; 8] = std::array::from_fn(|c| camera_from_world * p.corners[c]);
            let (mut u0, mut u1, mut v0, mut v1, mut z_min) =
                (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY);
            let mut add = |q: &Vector3<f64>| {
                let (u, v) = (k.fx * q.x / q.z + k.cx, k.fy * q.y / q.z + k.cy);
                u0 = u0.min(u);
                u1 = u1.max(u);
                v0 = v0.min(v);
                v1 = v1.max(v);
                z_min = z_min.min(q.z);
            };
            // The part of the box in front of the near plane is the hull of its corners there and
            // of the points where its edges cross the plane.
            for q in corners.iter().filter(|q| q.z >= NEAR_M) {
                add(q);
            }
            for (a, b) in EDGES {
                let (qa, qb) = (corners[a], corners[b]);
                if (qa.z >= NEAR_M) != (qb.z >= NEAR_M) {
                    let s = (NEAR_M - qa.z) / (qb.z - qa.z);
                    add(&(qa + (qb - qa) * s));
                }
            }
            if !z_min.is_finite() {
                continue;
            }
            // Pixel u's ray passes through u + 0.5; one pixel of margin absorbs rounding.
            let px = |lo: f64, hi: f64, n: u32| -> Option<(u32, u32)> {
                let a = (lo - 1.5).ceil().max(0.0);
                let b = (hi + 0.5).floor().min(f64::from(n) - 1.0);
                (a <= b).then_some((a as u32, b as u32))
            };
            let (Some((ua, ub)), Some((va, vb))) = (px(u0, u1, k.width), px(v0, v1, k.height)) else { continue };
            for ty in va / TILE_PX..=vb / TILE_PX {
                for tx in ua / TILE_PX..=ub / TILE_PX {
                    tiles[(ty * tiles_x + tx) as usize].push((z_min, index as u32));
                }
            }
        }
        for t in &mut tiles {
            t.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        }
        FrameBins { tiles_x, tiles }
    }

    /// The first box along `t * d` (from the camera) with `t < t_max`, testing the boxes of pixel
    /// `(u, v)`'s tile. `d` has unit z in the camera frame, so `t` is z-depth.
    pub(crate) fn first_hit(&self, bins: &FrameBins, (u, v): (u32, u32), d: &[f64; 3], t_max: f64) -> Option<BoxHit> {
        let tile = &bins.tiles[((v / TILE_PX) * bins.tiles_x + u / TILE_PX) as usize];
        let mut best: Option<BoxHit> = None;
        let mut t_best = t_max;
        for &(z_min, index) in tile {
            if z_min >= t_best {
                break;
            }
            let p = &self.prims[index as usize];
            if let Some((t, axis, sign)) = hit_box(p, d, t_best) {
                t_best = t;
                best = Some(BoxHit { t, solid: p.solid, axis, sign });
            }
        }
        best
    }
}

/// The slab test of one box; `Some` if the ray enters it at `0 < t < t_max`.
#[inline(always)]
fn hit_box(p: &Prim, d: &[f64; 3], t_max: f64) -> Option<(f64, u8, f64)> {
    let (mut t0, mut t1) = (0.0f64, t_max);
    let (mut axis, mut sign) = (u8::MAX, 0.0);
    for k in 0..3 {
        let dk = p.rows[k][0] * d[0] + p.rows[k][1] * d[1] + p.rows[k][2] * d[2];
        let o = p.origin_in_box[k];
        let h = p.half[k];
        if dk == 0.0 {
            if o.abs() > h {
                return None;
            }
            continue;
        }
        let inv = 1.0 / dk;
        let (near, far) = if dk > 0.0 { ((-h - o) * inv, (h - o) * inv) } else { ((h - o) * inv, (-h - o) * inv) };
        if near > t0 {
            t0 = near;
            axis = k as u8;
            sign = if dk > 0.0 { -1.0 } else { 1.0 };
        }
        t1 = t1.min(far);
        if t0 > t1 {
            return None;
        }
    }
    // The camera is never inside a kept box, so some face is entered at t0 > 0.
    (axis != u8::MAX && t0 < t_max).then_some((t0, axis, sign))
}
