//! The navigation graph: viewpoints about 2 m apart on free floor (and one on each side of
//! every door), joined where a 0.4 m wide, 1.9 m tall corridor between them is clear of walls
//! and furniture (tested with parry3d), as in Matterport's `unobstructed` flags.

use nalgebra::{Point2, Point3, Vector2, Vector3};
use vlnbound_core::OrientedBox;

use crate::geometry::{Colliders, HouseGeometry, frame};
use crate::rng::{SynthRng, q, uniform};

/// Longest edge, metres (Matterport's edges reach about 4.7 m; most are under 3 m).
pub const MAX_EDGE_M: f64 = 3.2;
/// Half width of the corridor an edge must keep clear, metres.
pub const CORRIDOR_HALF_WIDTH_M: f64 = 0.2;
/// Top of the corridor an edge must keep clear, metres above the floor.
pub const CORRIDOR_TOP_M: f64 = 1.9;
/// Free radius around a viewpoint, metres.
pub const VIEWPOINT_CLEARANCE_M: f64 = 0.3;
/// Distance of a door viewpoint from the wall's centre line, metres.
pub const DOOR_VIEWPOINT_OFFSET_M: f64 = 0.75;
/// Grid spacing of viewpoints inside a room, metres.
const SPACING_M: f64 = 2.0;
/// Margin of the viewpoint grid from the walls, metres.
const GRID_MARGIN_M: f64 = 0.55;

/// A viewpoint on the floor before it gets an id and a camera height.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FloorPoint {
    pub xy: Point2<f64>,
    pub room: usize,
}

/// The corridor an edge from `a` to `b` must keep clear.
pub(crate) fn corridor(a: &Point2<f64>, b: &Point2<f64>, floor_z: f64) -> OrientedBox {
    let d = b - a;
    let len = d.norm();
    let dir = if len > 0.0 { d / len } else { Vector2::x() };
    let mid = nalgebra::center(a, b);
    OrientedBox {
        center: Point3::new(mid.x, mid.y, floor_z + 0.05 + (CORRIDOR_TOP_M - 0.05) / 2.0),
        size: Vector3::new(len, 2.0 * CORRIDOR_HALF_WIDTH_M, CORRIDOR_TOP_M - 0.05),
        rotation: frame(dir.x, dir.y),
    }
}

fn free(geom: &HouseGeometry, obstacles: &Colliders, room: usize, p: &Point2<f64>) -> bool {
    let r = &geom.rooms[room];
    if !r.contains_xy(p.x, p.y, 0.35) {
        return false;
    }
    let s = 2.0 * VIEWPOINT_CLEARANCE_M;
    let probe = OrientedBox::axis_aligned(
        Point3::new(p.x, p.y, geom.floor_z_m + (0.05 + CORRIDOR_TOP_M) / 2.0),
        Vector3::new(s, s, CORRIDOR_TOP_M - 0.05),
    );
    !obstacles.intersects(&probe)
}

/// Evenly spaced positions over `lo..hi`, at most about `SPACING_M` apart.
fn grid_1d(lo: f64, hi: f64) -> Vec<f64> {
    let len = hi - lo;
    if len <= 0.0 {
        return vec![(lo + hi) / 2.0];
    }
    let n = (len / SPACING_M).round() as usize + 1;
    if n == 1 {
        return vec![(lo + hi) / 2.0];
    }
    (0..n).map(|i| lo + len * i as f64 / (n - 1) as f64).collect()
}

/// Samples the viewpoints of a house: door viewpoints first, then a jittered grid per room,
/// each grid point nudged off furniture or dropped.
pub(crate) fn sample_viewpoints(rng: &mut SynthRng, geom: &HouseGeometry, obstacles: &Colliders) -> Vec<FloorPoint> {
    let mut out: Vec<FloorPoint> = Vec::new();
    for door in &geom.doors {
        for (k, &room) in door.rooms.iter().enumerate() {
            let sign = if k == 0 { -1.0 } else { 1.0 };
            let xy = (door.center_xy + door.normal_xy * (sign * DOOR_VIEWPOINT_OFFSET_M)).map(q);
            let too_close = out.iter().any(|q| q.room == room && (q.xy - xy).norm() < 0.5);
            if !too_close && free(geom, obstacles, room, &xy) {
                out.push(FloorPoint { xy, room });
            }
        }
    }
    let n_door = out.len();
    for (ri, r) in geom.rooms.iter().enumerate() {
        let xs = grid_1d(r.min_xy.x + GRID_MARGIN_M, r.max_xy.x - GRID_MARGIN_M);
        let ys = grid_1d(r.min_xy.y + GRID_MARGIN_M, r.max_xy.y - GRID_MARGIN_M);
        for &y in &ys {
            for &x in &xs {
                let base = Point2::new(x + uniform(rng, -0.12, 0.12), y + uniform(rng, -0.12, 0.12));
                let spot = nudge(geom, obstacles, ri, &base);
                let Some(xy) = spot.map(|p| p.map(q)) else { continue };
                let near = |q: &FloorPoint, r: f64| q.room == ri && (q.xy - xy).norm() < r;
                let crowded = out[..n_door].iter().any(|q| near(q, 1.0)) || out[n_door..].iter().any(|q| near(q, 0.9));
                if !crowded {
                    out.push(FloorPoint { xy, room: ri });
                }
            }
        }
    }
    out
}

/// The nearest free spot to `p` on rings of 0.2, 0.4 and 0.6 m, or `p` itself.
fn nudge(geom: &HouseGeometry, obstacles: &Colliders, room: usize, p: &Point2<f64>) -> Option<Point2<f64>> {
    if free(geom, obstacles, room, p) {
        return Some(*p);
    }
    let r = std::f64::consts::FRAC_1_SQRT_2;
    let compass = [(1.0, 0.0), (r, r), (0.0, 1.0), (-r, r), (-1.0, 0.0), (-r, -r), (0.0, -1.0), (r, -r)];
    for ring in [0.2, 0.4, 0.6] {
        for (dx, dy) in compass {
            let q = Point2::new(p.x + ring * dx, p.y + ring * dy);
            if free(geom, obstacles, room, &q) {
                return Some(q);
            }
        }
    }
    None
}

/// Edges between viewpoints whose corridor is clear of `walls` and `obstacles`.
pub(crate) fn edges(points: &[FloorPoint], floor_z: f64, walls: &Colliders, obstacles: &Colliders) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for i in 0..points.len() {
        for j in i + 1..points.len() {
            let (a, b) = (&points[i].xy, &points[j].xy);
            if (b - a).norm() > MAX_EDGE_M {
                continue;
            }
            let c = corridor(a, b, floor_z);
            if !walls.intersects(&c) && !obstacles.intersects(&c) {
                out.push((i as u32, j as u32));
            }
        }
    }
    out
}

/// Connected components of `n` nodes under `edges`: the component id of every node.
pub(crate) fn components(n: usize, edges: &[(u32, u32)]) -> Vec<usize> {
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for &(a, b) in edges {
        let (ra, rb) = (find(&mut parent, a as usize), find(&mut parent, b as usize));
        if ra != rb {
            parent[ra.max(rb)] = ra.min(rb);
        }
    }
    (0..n).map(|i| find(&mut parent, i)).collect()
}
