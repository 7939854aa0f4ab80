//! The raw geometry of a house in metres: rooms, wall slabs, door openings, and parry3d
//! colliders for clearance tests and ray casts.

use nalgebra::{Isometry3, Matrix3, Point2, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use parry3d::query::{Ray, RayCast, intersection_test};
use parry3d::shape::Cuboid;
use vlnbound_core::OrientedBox;

use crate::layout::RoomKind;

/// `world_from_box` whose x axis is the horizontal unit vector `(tx, ty)`, y axis its left
/// normal `(-ty, tx)` and z axis up. Built from the components, so quarter turns are exact.
pub(crate) fn frame(tx: f64, ty: f64) -> Rotation3<f64> {
    // `+ 0.0` clears negative zeros, which would print as `-0.0`.
    let (tx, ty) = (tx + 0.0, ty + 0.0);
    Rotation3::from_matrix_unchecked(Matrix3::new(tx, -ty + 0.0, 0.0, ty, tx, 0.0, 0.0, 0.0, 1.0))
}

/// One room: its kind and its floor, between the wall faces.
#[derive(Debug, Clone, PartialEq)]
pub struct Room {
    /// The room's kind.
    pub kind: RoomKind,
    /// Minimum corner of the floor (x, y), metres.
    pub min_xy: Point2<f64>,
    /// Maximum corner of the floor (x, y), metres.
    pub max_xy: Point2<f64>,
}

impl Room {
    /// Whether `(x, y)` lies on the floor at least `margin` from every wall face.
    pub fn contains_xy(&self, x: f64, y: f64, margin: f64) -> bool {
        x >= self.min_xy.x + margin
            && x <= self.max_xy.x - margin
            && y >= self.min_xy.y + margin
            && y <= self.max_xy.y - margin
    }

    /// The floor's centre.
    pub fn center_xy(&self) -> Point2<f64> {
        nalgebra::center(&self.min_xy, &self.max_xy)
    }

    /// Floor area in square metres.
    pub fn area_m2(&self) -> f64 {
        (self.max_xy.x - self.min_xy.x) * (self.max_xy.y - self.min_xy.y)
    }
}

/// A door opening between two rooms. The door itself is an object of the house's object table
/// (`object`), whose box fills the opening and is thinnest across the wall.
#[derive(Debug, Clone, PartialEq)]
pub struct Door {
    /// Index of the door object in the house's object table.
    pub object: usize,
    /// The two rooms the door joins.
    pub rooms: [usize; 2],
    /// Centre of the opening on the wall's centre line, at floor height.
    pub center_xy: Point2<f64>,
    /// Width of the opening, metres.
    pub width_m: f64,
    /// Unit horizontal normal of the wall, pointing from `rooms[0]` into `rooms[1]`.
    pub normal_xy: nalgebra::Vector2<f64>,
}

/// The raw geometry of one house.
#[derive(Debug, Clone, PartialEq)]
pub struct HouseGeometry {
    /// Rooms, indexed by room index.
    pub rooms: Vec<Room>,
    /// Solid wall slabs, floor to ceiling (door openings are gaps between slabs).
    pub walls: Vec<OrientedBox>,
    /// Door openings.
    pub doors: Vec<Door>,
    /// Height of the floor, metres (world z).
    pub floor_z_m: f64,
    /// Height of the ceiling, metres (world z).
    pub ceiling_z_m: f64,
    /// Wall thickness, metres.
    pub wall_thickness_m: f64,
}

impl HouseGeometry {
    /// The room whose floor contains `(x, y)`, if any.
    pub fn room_at(&self, x: f64, y: f64) -> Option<usize> {
        self.rooms.iter().position(|r| r.contains_xy(x, y, 0.0))
    }
}

/// One box collider with its axis-aligned bounds for a cheap first test.
#[derive(Debug, Clone)]
struct Collider {
    iso: Isometry3<f32>,
    shape: Cuboid,
    min: Point3<f64>,
    max: Point3<f64>,
}

/// A set of box colliders (walls, furniture) for clearance tests and ray casts. parry3d works
/// in `f32`; centimetre-scale tolerances are far above its precision at house scale.
#[derive(Debug, Clone, Default)]
pub struct Colliders {
    items: Vec<Collider>,
}

fn to_parry(b: &OrientedBox, shrink: f64) -> (Isometry3<f32>, Cuboid) {
    let q = UnitQuaternion::from_rotation_matrix(&b.rotation).cast::<f32>();
    let t = Translation3::new(b.center.x as f32, b.center.y as f32, b.center.z as f32);
    let h = b.half_size().map(|v| (v - shrink).max(1e-4) as f32);
    (Isometry3::from_parts(t, q), Cuboid::new(h))
}

impl Colliders {
    /// Colliders for `boxes`, in order (hit indices refer to it).
    pub fn new(boxes: &[OrientedBox]) -> Self {
        let items = boxes
            .iter()
            .map(|b| {
                let (iso, shape) = to_parry(b, 0.0);
                let a = b.aabb();
                Collider { iso, shape, min: a.min, max: a.max }
            })
            .collect();
        Self { items }
    }

    /// Number of colliders.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// Whether `probe` intersects any collider.
    pub fn intersects(&self, probe: &OrientedBox) -> bool {
        let a = probe.aabb();
        let (iso, shape) = to_parry(probe, 0.0);
        self.items.iter().any(|c| {
            (0..3).all(|i| a.min[i] <= c.max[i] && a.max[i] >= c.min[i])
                && intersection_test(&iso, &shape, &c.iso, &c.shape).unwrap_or(true)
        })
    }

    /// The first collider hit by the ray `origin + s * direction` (`direction` need not be
    /// unit) with `s * |direction|` at most `max_m`: (collider index, distance in metres).
    pub fn first_hit(&self, origin: &Point3<f64>, direction: &Vector3<f64>, max_m: f64) -> Option<(usize, f64)> {
        let len = direction.norm();
        if len <= 0.0 || !len.is_finite() {
            return None;
        }
        let d = direction / len;
        let ray = Ray::new(origin.cast::<f32>(), d.cast::<f32>());
        let mut best: Option<(usize, f64)> = None;
        for (i, c) in self.items.iter().enumerate() {
            if !slab_hits(origin, &d, max_m, &c.min, &c.max) {
                continue;
            }
            if let Some(toi) = c.shape.cast_ray(&c.iso, &ray, max_m as f32, true) {
                let toi = f64::from(toi);
                if best.is_none_or(|(_, b)| toi < b) {
                    best = Some((i, toi));
                }
            }
        }
        best
    }

    /// Whether the open segment `a`-`b` (its last 1 mm excluded) hits a collider.
    pub fn segment_blocked(&self, a: &Point3<f64>, b: &Point3<f64>) -> bool {
        let d = b - a;
        let len = d.norm();
        len > 1e-3 && self.first_hit(a, &d, len - 1e-3).is_some()
    }
}

/// Ray versus axis-aligned box (slab test), a cheap conservative filter before parry.
fn slab_hits(o: &Point3<f64>, d: &Vector3<f64>, max_m: f64, min: &Point3<f64>, max: &Point3<f64>) -> bool {
    let (mut t0, mut t1) = (0.0f64, max_m);
    for i in 0..3 {
        if d[i].abs() < 1e-12 {
            if o[i] < min[i] - 1e-6 || o[i] > max[i] + 1e-6 {
                return false;
            }
        } else {
            let inv = 1.0 / d[i];
            let (mut a, mut b) = ((min[i] - o[i]) * inv, (max[i] - o[i]) * inv);
            if a > b {
                std::mem::swap(&mut a, &mut b);
            }
            t0 = t0.max(a - 1e-6);
            t1 = t1.min(b + 1e-6);
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_is_exact_for_quarter_turns() {
        let r = frame(0.0, 1.0);
        assert_eq!(r * Vector3::x(), Vector3::y());
        assert_eq!(r * Vector3::y(), -Vector3::x());
        let b = OrientedBox { center: Point3::origin(), size: Vector3::new(1.0, 0.1, 2.0), rotation: frame(-1.0, 0.0) };
        assert!(b.validate().is_ok());
    }

    #[test]
    fn rays_and_probes_see_a_wall() {
        let wall = OrientedBox::axis_aligned(Point3::new(2.0, 0.0, 1.3), Vector3::new(0.14, 4.0, 2.6));
        let c = Colliders::new(&[wall]);
        let hit = c.first_hit(&Point3::new(0.0, 0.0, 1.5), &Vector3::new(1.0, 0.0, 0.0), 10.0).unwrap();
        assert!((hit.1 - 1.93).abs() < 1e-4);
        assert!(c.first_hit(&Point3::new(0.0, 0.0, 1.5), &Vector3::new(-1.0, 0.0, 0.0), 10.0).is_none());
        assert!(c.segment_blocked(&Point3::new(0.0, 0.0, 1.5), &Point3::new(3.0, 1.0, 1.5)));
        assert!(!c.segment_blocked(&Point3::new(0.0, 0.0, 1.5), &Point3::new(1.5, 1.0, 1.5)));
        let probe = OrientedBox::axis_aligned(Point3::new(1.8, 0.0, 1.0), Vector3::new(0.3, 0.3, 0.3));
        assert!(c.intersects(&probe));
        assert!(!c.intersects(&probe.translated(&Vector3::new(-0.2, 0.0, 0.0))));
    }
}
