//! Placing furniture in a room: against walls, beside, on top of, facing or around other
//! items, or free-standing, always inside the room, clear of door approaches, and without
//! interpenetrating anything placed before.

use nalgebra::{Point2, Point3, Vector2, Vector3};
use vlnbound_core::OrientedBox;

use crate::SynthError;
use crate::geometry::{Door, Room, frame};
use crate::overlap::boxes_overlap;
use crate::rng::{SynthRng, chance, index, q, uniform};
use crate::sizes;

/// Depth of the keep-clear zone in front of a door, metres.
pub(crate) const DOOR_CLEARANCE_M: f64 = 1.15;
/// Floor depth a wall item must leave free in front of it, metres (a viewpoint needs 0.35 m
/// from a wall and 0.3 m from furniture).
const WALKWAY_M: f64 = 0.75;
/// Scales tried for an item that does not fit at its drawn size (furniture comes in sizes).
const FIT_SCALES: [f64; 3] = [1.0, 0.92, 0.85];
/// Overlap tolerance: boxes may touch, not interpenetrate.
pub(crate) const OVERLAP_TOL_M: f64 = 1e-6;

/// `b` with its centre and size rounded to the written precision (rotations are exact).
pub(crate) fn quantised(b: &OrientedBox) -> OrientedBox {
    OrientedBox { center: b.center.map(q), size: b.size.map(q), rotation: b.rotation }
}

/// How an item stands against a wall: side index, position of its centre along the side, and
/// its extent along the side.
#[derive(Debug, Clone, Copy)]
pub(crate) struct WallPose {
    pub side: usize,
    pub u: f64,
    pub along: f64,
}

/// A placed object (doors included).
#[derive(Debug, Clone)]
pub(crate) struct Item {
    pub raw_name: &'static str,
    pub bbox: OrientedBox,
    /// The room it stands in (`None` for doors, which join two rooms).
    pub room: Option<usize>,
    pub pose: Option<WallPose>,
}

/// One wall of a room, seen from inside: `origin + t * u + n * v` for `u` in `0..len` along the
/// wall and `v >= 0` into the room.
#[derive(Debug, Clone)]
struct Side {
    origin: Point2<f64>,
    t: Vector2<f64>,
    n: Vector2<f64>,
    len: f64,
    /// Room extent along `n`.
    depth: f64,
    /// Door openings on this side, as `u` intervals.
    openings: Vec<(f64, f64)>,
}

/// Options of [`Placer::wall`].
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct WallOpts {
    /// Long side into the room (a bed's head against the wall).
    pub perpendicular: bool,
    /// Mount at this height of the box centre instead of standing on the floor.
    pub z_center: Option<f64>,
    /// Only this side.
    pub side: Option<usize>,
    /// Only this position along the side.
    pub u: Option<f64>,
    /// Push into a corner.
    pub corner: bool,
}

/// Places the items of one room.
pub(crate) struct Placer<'a> {
    pub rng: &'a mut SynthRng,
    pub room_index: usize,
    room: Room,
    sides: [Side; 4],
    keepouts: Vec<OrientedBox>,
    pub items: &'a mut Vec<Item>,
    ceiling_m: f64,
}

impl<'a> Placer<'a> {
    /// A placer for `room`, aware of its doors.
    pub fn new(
        rng: &'a mut SynthRng,
        room_index: usize,
        room: &Room,
        doors: &[Door],
        items: &'a mut Vec<Item>,
        ceiling_m: f64,
    ) -> Self {
        let (x0, y0, x1, y1) = (room.min_xy.x, room.min_xy.y, room.max_xy.x, room.max_xy.y);
        let (w, d) = (x1 - x0, y1 - y0);
        let mk = |ox: f64, oy: f64, tx: f64, ty: f64, len: f64, depth: f64| Side {
            origin: Point2::new(ox, oy),
            t: Vector2::new(tx, ty),
            n: Vector2::new(-ty, tx),
            len,
            depth,
            openings: Vec::new(),
        };
        // South, east, north, west; the opposite of side s is (s + 2) % 4.
        let mut sides = [
            mk(x0, y0, 1.0, 0.0, w, d),
            mk(x1, y0, 0.0, 1.0, d, w),
            mk(x1, y1, -1.0, 0.0, w, d),
            mk(x0, y1, 0.0, -1.0, d, w),
        ];
        let mut keepouts = Vec::new();
        for door in doors.iter().filter(|dr| dr.rooms.contains(&room_index)) {
            let c = door.center_xy;
            let Some(s) = (0..4).min_by(|&a, &b| {
                let da = (c - sides[a].origin).dot(&sides[a].n).abs();
                let db = (c - sides[b].origin).dot(&sides[b].n).abs();
                da.total_cmp(&db)
            }) else {
                continue;
            };
            let u = (c - sides[s].origin).dot(&sides[s].t);
            let half = door.width_m / 2.0;
            sides[s].openings.push((u - half, u + half));
            let side = &sides[s];
            let zone_w = door.width_m + 0.4;
            let p = side.origin + side.t * u + side.n * (DOOR_CLEARANCE_M / 2.0);
            keepouts.push(OrientedBox {
                center: Point3::new(p.x, p.y, 1.5),
                size: Vector3::new(zone_w, DOOR_CLEARANCE_M, 3.0),
                rotation: frame(side.t.x, side.t.y),
            });
        }
        Self { rng, room_index, room: room.clone(), sides, keepouts, items, ceiling_m }
    }

    /// Whether `b` may be placed: inside the room, below the ceiling, clear of door approaches
    /// (items reaching below 1.2 m) and of every item placed so far.
    fn fits(&self, b: &OrientedBox) -> bool {
        let a = b.aabb();
        let r = &self.room;
        // Tolerances cover the rounding of coordinates to 1e-6.
        let eps = 1e-5;
        let inside = a.min.x >= r.min_xy.x - eps
            && a.max.x <= r.max_xy.x + eps
            && a.min.y >= r.min_xy.y - eps
            && a.max.y <= r.max_xy.y + eps;
        if !inside || a.max.z > self.ceiling_m - 0.02 || a.min.z < -eps {
            return false;
        }
        if a.min.z < 1.2 && self.keepouts.iter().any(|k| boxes_overlap(k, b, OVERLAP_TOL_M)) {
            return false;
        }
        !self.items.iter().any(|it| boxes_overlap(&it.bbox, b, OVERLAP_TOL_M))
    }

    /// Places `bbox` (rounded to the written precision first, so the checked box is the stored
    /// one) if it fits.
    fn try_place(&mut self, raw_name: &'static str, bbox: &OrientedBox, pose: Option<WallPose>) -> Option<usize> {
        let bbox = quantised(bbox);
        if !self.fits(&bbox) {
            return None;
        }
        self.items.push(Item { raw_name, bbox, room: Some(self.room_index), pose });
        Some(self.items.len() - 1)
    }

    fn size(&mut self, raw_name: &str) -> Result<(f64, f64, f64), SynthError> {
        let (l, d, h) = sizes::sample(self.rng, raw_name)?;
        Ok((l, d, h.min(self.ceiling_m - 0.05)))
    }

    /// An item against a wall, with probability `p`. Returns its index.
    pub fn wall(&mut self, raw_name: &'static str, p: f64, o: WallOpts) -> Result<Option<usize>, SynthError> {
        if !chance(self.rng, p) {
            return Ok(None);
        }
        let (l, d, h) = self.size(raw_name)?;
        Ok(FIT_SCALES.iter().find_map(|&k| self.wall_sized(raw_name, (l * k, d * k, h), o)))
    }

    /// An item against a wall at a scaled size: `kl` of its drawn long side, `kd` of its short
    /// side (a single bed is a double bed at about half the width).
    pub fn wall_scaled(
        &mut self,
        raw_name: &'static str,
        o: WallOpts,
        kl: f64,
        kd: f64,
    ) -> Result<Option<usize>, SynthError> {
        let (l, d, h) = self.size(raw_name)?;
        Ok(self.wall_sized(raw_name, (l * kl, d * kd, h), o))
    }

    fn wall_sized(&mut self, raw_name: &'static str, (l, d, h): (f64, f64, f64), o: WallOpts) -> Option<usize> {
        let (along, into) = if o.perpendicular { (d, l) } else { (l, d) };
        let floor = o.z_center.is_none();
        for _ in 0..40 {
            let s = o.side.unwrap_or_else(|| index(self.rng, 4));
            let side = self.sides[s].clone();
            if along > side.len - 0.02 || (floor && into > side.depth - WALKWAY_M) {
                continue;
            }
            let (lo, hi) = (along / 2.0 + 0.01, side.len - along / 2.0 - 0.01);
            let u = match (o.u, o.corner) {
                (Some(u), _) => u.clamp(lo, hi),
                (None, true) if chance(self.rng, 0.5) => lo,
                (None, true) => hi,
                (None, false) => uniform(self.rng, lo, hi),
            };
            // Nothing hangs or stands in front of an opening.
            if side.openings.iter().any(|&(a, b)| u + along / 2.0 > a - 0.1 && u - along / 2.0 < b + 0.1) {
                continue;
            }
            let gap = if floor { 0.02 } else { 0.005 };
            let p2 = side.origin + side.t * u + side.n * (gap + into / 2.0);
            let z = o.z_center.unwrap_or(h / 2.0);
            let bbox = OrientedBox {
                center: Point3::new(p2.x, p2.y, z),
                size: Vector3::new(along, into, h),
                rotation: frame(side.t.x, side.t.y),
            };
            if let Some(i) = self.try_place(raw_name, &bbox, Some(WallPose { side: s, u, along })) {
                return Some(i);
            }
            if o.u.is_some() && o.side.is_some() {
                return None; // fully constrained: another try would test the same box
            }
        }
        None
    }

    /// An item against the same wall as `anchor`, to its left (`dir = -1`) or right (`+1`).
    pub fn beside(
        &mut self,
        anchor: usize,
        raw_name: &'static str,
        dir: f64,
        p: f64,
    ) -> Result<Option<usize>, SynthError> {
        let Some(pose) = self.items[anchor].pose else { return Ok(None) };
        if !chance(self.rng, p) {
            return Ok(None);
        }
        let size = self.size(raw_name)?;
        let u = pose.u + dir * (pose.along / 2.0 + 0.05 + size.0 / 2.0);
        Ok(self.wall_sized(raw_name, size, WallOpts { side: Some(pose.side), u: Some(u), ..WallOpts::default() }))
    }

    /// An item on the wall opposite `anchor`'s, centred in front of it.
    pub fn opposite(&mut self, anchor: usize, raw_name: &'static str, p: f64) -> Result<Option<usize>, SynthError> {
        let Some(pose) = self.items[anchor].pose else { return Ok(None) };
        let s = (pose.side + 2) % 4;
        let c = self.items[anchor].bbox.center;
        let side = &self.sides[s];
        let u = (Point2::new(c.x, c.y) - side.origin).dot(&side.t);
        self.wall(raw_name, p, WallOpts { side: Some(s), u: Some(u), ..WallOpts::default() })
    }

    /// A wall-mounted item (picture, mirror) above `anchor`, or on any wall when `anchor` is
    /// `None`, with its centre at `z_center`.
    pub fn mounted(
        &mut self,
        raw_name: &'static str,
        z_center: f64,
        anchor: Option<usize>,
        p: f64,
    ) -> Result<Option<usize>, SynthError> {
        let mut o = WallOpts { z_center: Some(z_center), ..WallOpts::default() };
        if let Some(a) = anchor {
            let Some(pose) = self.items[a].pose else { return Ok(None) };
            o.side = Some(pose.side);
            o.u = Some(pose.u);
        }
        self.wall(raw_name, p, o)
    }

    /// A small item standing on `anchor`, pushed to its back (wall side) when `back`.
    pub fn on_top(
        &mut self,
        anchor: usize,
        raw_name: &'static str,
        back: bool,
        p: f64,
    ) -> Result<Option<usize>, SynthError> {
        if !chance(self.rng, p) {
            return Ok(None);
        }
        let base = self.items[anchor].bbox;
        let (l, d, h) = self.size(raw_name)?;
        let (along, into) = (l.min(base.size.x - 0.04), d.min(base.size.y - 0.04));
        if along < 0.6 * l || into < 0.6 * d {
            return Ok(None);
        }
        let off = if back { -(base.size.y - into) / 2.0 + 0.02 } else { 0.0 };
        let slide = uniform(self.rng, -(base.size.x - along) / 2.0, (base.size.x - along) / 2.0) * 0.8;
        let center =
            base.center + base.axis(1) * off + base.axis(0) * slide + Vector3::z() * (base.size.z / 2.0 + h / 2.0);
        let bbox = OrientedBox { center, size: Vector3::new(along, into, h), rotation: base.rotation };
        Ok(self.try_place(raw_name, &bbox, None))
    }

    /// An item on the floor in front of `anchor` at `dist` metres, facing it when `face_back`.
    pub fn facing(
        &mut self,
        anchor: usize,
        raw_name: &'static str,
        dist: f64,
        face_back: bool,
        p: f64,
    ) -> Result<Option<usize>, SynthError> {
        if !chance(self.rng, p) {
            return Ok(None);
        }
        let base = self.items[anchor].bbox;
        let (l, d, h) = self.size(raw_name)?;
        let n = base.axis(1);
        let c = base.center + n * (base.size.y / 2.0 + dist + d / 2.0);
        let t = if face_back { -base.axis(0) } else { base.axis(0) };
        let bbox = OrientedBox {
            center: Point3::new(c.x, c.y, h / 2.0),
            size: Vector3::new(l, d, h),
            rotation: frame(t.x, t.y),
        };
        // A free-standing item keeps a passage to every wall.
        Ok(if self.passage(&bbox, 0.7) { self.try_place(raw_name, &bbox, None) } else { None })
    }

    /// A free-standing item near the room's centre, its long side along the room's, keeping
    /// `reserve` metres free to every wall (for chairs and a passage). Where the room is short
    /// its sides shrink, down to `min_l` by `min_d` (tables come in many sizes).
    pub fn center(
        &mut self,
        raw_name: &'static str,
        (min_l, min_d): (f64, f64),
        reserve: f64,
        p: f64,
    ) -> Result<Option<usize>, SynthError> {
        if !chance(self.rng, p) {
            return Ok(None);
        }
        let (l0, d0, h) = self.size(raw_name)?;
        let r = self.room.clone();
        let (w, dd) = (r.max_xy.x - r.min_xy.x, r.max_xy.y - r.min_xy.y);
        let along_x = w >= dd;
        let (long_room, short_room) = if along_x { (w, dd) } else { (dd, w) };
        let (l, d) = (l0.min(long_room - 2.0 * reserve), d0.min(short_room - 2.0 * reserve));
        if l < min_l || d < min_d {
            return Ok(None);
        }
        // Shrink (long side first) until it clears the door approaches too.
        for k in [1.0, 0.85, 0.7, 0.55, 0.4] {
            let (l, d) = ((l * k).max(min_l), (d * k.sqrt()).max(min_d));
            let (l, d) = (l.max(d), l.min(d));
            let (ex, ey) = if along_x { (l, d) } else { (d, l) };
            // Jitter within the slack the reserve leaves (none when the item just fits).
            let (jx, jy) = (((w - ex) / 2.0 - reserve).clamp(0.0, 0.4), ((dd - ey) / 2.0 - reserve).clamp(0.0, 0.4));
            for _ in 0..8 {
                let c = r.center_xy() + Vector2::new(uniform(self.rng, -jx, jx), uniform(self.rng, -jy, jy));
                let rot = if along_x { frame(1.0, 0.0) } else { frame(0.0, 1.0) };
                let bbox =
                    OrientedBox { center: Point3::new(c.x, c.y, h / 2.0), size: Vector3::new(l, d, h), rotation: rot };
                if self.passage(&bbox, reserve - 1e-5)
                    && let Some(i) = self.try_place(raw_name, &bbox, None)
                {
                    return Ok(Some(i));
                }
            }
        }
        Ok(None)
    }

    /// Chairs around a table: along both long sides (and at the ends with probability `ends`),
    /// each facing the table.
    pub fn around(&mut self, table: usize, raw_name: &'static str, ends: f64) -> Result<usize, SynthError> {
        let base = self.items[table].bbox;
        let (t, n) = (base.axis(0), base.axis(1));
        let per_side = ((base.size.x / 0.65).floor() as i64).clamp(1, 3);
        let mut spots: Vec<(Vector3<f64>, f64, Vector3<f64>)> = Vec::new();
        for k in 0..per_side {
            let u = (k as f64 + 0.5) / per_side as f64 * base.size.x - base.size.x / 2.0;
            spots.push((n, u, t));
            spots.push((-n, u, t));
        }
        if chance(self.rng, ends) {
            spots.push((t, 0.0, n));
            spots.push((-t, 0.0, n));
        }
        let mut placed = 0;
        for (out, u, along_dir) in spots {
            let (l, d, h) = self.size(raw_name)?;
            let reach = (if out.dot(&n).abs() > 0.5 { base.size.y } else { base.size.x }) / 2.0;
            let c = base.center + along_dir * u + out * (reach + 0.06 + d / 2.0);
            // The chair's front (its y axis) faces the table: y = -out.
            let m = -out;
            let bbox = OrientedBox {
                center: Point3::new(c.x, c.y, h / 2.0),
                size: Vector3::new(l, d, h),
                rotation: frame(m.y, -m.x),
            };
            // A chair keeps a passage behind it; where there is none the side stays free.
            if self.passage(&bbox, 0.45) && self.try_place(raw_name, &bbox, None).is_some() {
                placed += 1;
            }
        }
        Ok(placed)
    }
}

impl Placer<'_> {
    /// Whether `b` stays at least `gap` metres from every wall of the room.
    fn passage(&self, b: &OrientedBox, gap: f64) -> bool {
        let (a, r) = (b.aabb(), &self.room);
        a.min.x - r.min_xy.x >= gap
            && r.max_xy.x - a.max.x >= gap
            && a.min.y - r.min_xy.y >= gap
            && r.max_xy.y - a.max.y >= gap
    }

    /// Floor area of the room, square metres.
    pub fn room_area_m2(&self) -> f64 {
        self.room.area_m2()
    }

    /// True with probability `p`, from the placer's stream (for recipe choices).
    pub fn rng_chance(&mut self, p: f64) -> bool {
        chance(self.rng, p)
    }
}
