//! From a centimetre floor plan to metric geometry: rooms, wall slabs, door openings and door
//! objects.

use nalgebra::{Point2, Point3, Vector2, Vector3};
use vlnbound_core::OrientedBox;

use crate::furnish::{Item, quantised};
use crate::geometry::{Door, HouseGeometry, Room, frame};
use crate::layout::{self, PlanCm};
use crate::rng::q;

fn m(cm: i64) -> f64 {
    q(cm as f64 / 100.0)
}

/// A box on a wall line: `vertical` lines run along y. `a0..a1` along the line, `c` across.
fn on_line(vertical: bool, c: i64, a0: i64, a1: i64, thickness_m: f64, z0: f64, height_m: f64) -> OrientedBox {
    let mid = q((m(a0) + m(a1)) / 2.0);
    let (x, y) = if vertical { (m(c), mid) } else { (mid, m(c)) };
    let rotation = if vertical { frame(0.0, 1.0) } else { frame(1.0, 0.0) };
    quantised(&OrientedBox {
        center: Point3::new(x, y, z0 + height_m / 2.0),
        size: Vector3::new(m(a1 - a0), thickness_m, height_m),
        rotation,
    })
}

/// The geometry of a plan and its door objects (door `j` is item `j`). `door_thickness_m` and
/// `door_height_m` size the door boxes.
pub(crate) fn from_plan(plan: &PlanCm, door_thickness_m: f64, door_height_m: f64) -> (HouseGeometry, Vec<Item>) {
    let t = plan.wall_thickness_cm;
    let half = t / 2;
    let ceiling = m(plan.wall_height_cm);
    let rooms: Vec<Room> = plan
        .rooms
        .iter()
        .map(|(kind, r)| Room {
            kind: *kind,
            min_xy: Point2::new(m(r.x0 + half), m(r.y0 + half)),
            max_xy: Point2::new(m(r.x1 - half), m(r.y1 - half)),
        })
        .collect();
    let walls: Vec<OrientedBox> =
        layout::walls(plan).iter().map(|w| on_line(w.vertical, w.c, w.a0, w.a1, m(t), 0.0, ceiling)).collect();
    let mut doors = Vec::new();
    let mut items = Vec::new();
    let door_h = door_height_m.min(ceiling - 0.1);
    for (j, d) in plan.doors.iter().enumerate() {
        let bbox = on_line(d.vertical, d.c, d.a0, d.a1, door_thickness_m, 0.0, door_h);
        let center_xy = Point2::new(bbox.center.x, bbox.center.y);
        // Normal across the wall, oriented from rooms[0] to rooms[1].
        let c0 = rooms[d.rooms[0]].center_xy();
        let mut normal_xy = if d.vertical { Vector2::x() } else { Vector2::y() };
        if (center_xy - c0).dot(&normal_xy) < 0.0 {
            normal_xy = -normal_xy;
        }
        doors.push(Door { object: j, rooms: d.rooms, center_xy, width_m: m(d.a1 - d.a0), normal_xy });
        items.push(Item { raw_name: "door", bbox, room: None, pose: None });
    }
    (HouseGeometry { rooms, walls, doors, floor_z_m: 0.0, ceiling_z_m: ceiling, wall_thickness_m: m(t) }, items)
}
