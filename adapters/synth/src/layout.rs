//! Floor plans in integer centimetres: rooms, doors and the walls between them.
//!
//! A plan is a public zone (living room, kitchen, maybe a dining room) beside a private zone
//! (a hallway with bedrooms, bathrooms, an office or a stairs landing on one or both sides, and
//! maybe a room closing the hallway's end). Integer centimetres keep shared walls exact; the
//! whole plan is then turned or mirrored (one of 8 symmetries) and shifted, so houses differ in
//! orientation as well as in shape.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::rng::{SynthRng, chance, int, uniform};

/// The kind of a room.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RoomKind {
    /// A bedroom.
    Bedroom,
    /// A bathroom.
    Bathroom,
    /// A kitchen.
    Kitchen,
    /// A living room.
    LivingRoom,
    /// A dining room.
    DiningRoom,
    /// A hallway.
    Hallway,
    /// An office (study).
    Office,
    /// A stairs landing (the stairs lead to a floor that is not modelled).
    StairsLanding,
}

impl RoomKind {
    /// The room's name as instructions use it (`"living room"`).
    pub fn name(self) -> &'static str {
        match self {
            RoomKind::Bedroom => "bedroom",
            RoomKind::Bathroom => "bathroom",
            RoomKind::Kitchen => "kitchen",
            RoomKind::LivingRoom => "living room",
            RoomKind::DiningRoom => "dining room",
            RoomKind::Hallway => "hallway",
            RoomKind::Office => "office",
            RoomKind::StairsLanding => "stairs landing",
        }
    }
}

/// An axis-aligned rectangle in centimetres, on wall centre lines.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct RectCm {
    pub x0: i64,
    pub y0: i64,
    pub x1: i64,
    pub y1: i64,
}

impl RectCm {
    fn new(x0: i64, y0: i64, x1: i64, y1: i64) -> Self {
        Self { x0: x0.min(x1), y0: y0.min(y1), x1: x0.max(x1), y1: y0.max(y1) }
    }
    pub fn area(&self) -> i64 {
        (self.x1 - self.x0) * (self.y1 - self.y0)
    }
}

/// A door opening in centimetres: on the wall line `x = c` (`vertical`) or `y = c`, spanning
/// `a0..a1` along the line, between two rooms.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct DoorCm {
    pub vertical: bool,
    pub c: i64,
    pub a0: i64,
    pub a1: i64,
    pub rooms: [usize; 2],
}

/// A straight wall piece in centimetres (same convention as [`DoorCm`]), ends included.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct WallCm {
    pub vertical: bool,
    pub c: i64,
    pub a0: i64,
    pub a1: i64,
}

/// A floor plan.
#[derive(Debug, Clone)]
pub(crate) struct PlanCm {
    pub rooms: Vec<(RoomKind, RectCm)>,
    pub doors: Vec<DoorCm>,
    pub wall_height_cm: i64,
    pub wall_thickness_cm: i64,
}

fn round10(v: f64) -> i64 {
    (v / 10.0).round() as i64 * 10
}

/// Splits `lo..hi` into about `(hi - lo) / target` parts of at least `min` each (one part
/// when even that does not fit).
fn partition(rng: &mut SynthRng, lo: i64, hi: i64, target: i64, min: i64) -> Vec<i64> {
    let len = hi - lo;
    let mut n = ((len as f64 / target as f64).round() as i64).max(1);
    while n > 1 && len < n * min {
        n -= 1;
    }
    let extra = (len - n * min).max(0);
    let weights: Vec<f64> = (0..n).map(|_| uniform(rng, 0.75, 1.25)).collect();
    let total: f64 = weights.iter().sum();
    let mut cuts = vec![lo];
    let mut acc = 0.0;
    // Cumulative rounding keeps every part at least `min` wide.
    for (k, w) in weights[..weights.len() - 1].iter().enumerate() {
        acc += w;
        cuts.push(lo + (k as i64 + 1) * min + round10(extra as f64 * acc / total).min(extra));
    }
    cuts.push(hi);
    cuts
}

/// A door of width `width` on the shared interval `s0..s1` of a wall line, keeping `margin` to
/// both ends; often near one end, as real doors are.
fn place_door(rng: &mut SynthRng, s0: i64, s1: i64, width: i64, margin: i64) -> Option<(i64, i64)> {
    let lo = s0 + margin;
    let hi = s1 - margin - width;
    if hi < lo {
        return None;
    }
    let a0 = if chance(rng, 0.6) { if chance(rng, 0.5) { lo } else { hi } } else { int(rng, lo, hi) };
    Some((a0, a0 + width))
}

/// Draws a floor plan.
pub(crate) fn plan(rng: &mut SynthRng, door_width_cm: &mut dyn FnMut(&mut SynthRng) -> i64) -> Option<PlanCm> {
    let t = 14;
    let w = round10(uniform(rng, 950.0, 1500.0));
    let d = round10(uniform(rng, 720.0, 1080.0));
    let xs = round10(w as f64 * uniform(rng, 0.36, 0.46)).max(400);
    let hw = round10(uniform(rng, 130.0, 160.0));
    let mut rooms: Vec<(RoomKind, RectCm)> = Vec::new();
    let mut doors = Vec::new();
    let margin = t / 2 + 12;

    // The hallway: between two bands of rooms, or along one side of a single band.
    let two_bands = d >= 660 && chance(rng, 0.8);
    let hy0 = if two_bands {
        round10(uniform(rng, 260.0, (d - 260 - hw) as f64))
    } else if chance(rng, 0.5) {
        0
    } else {
        d - hw
    };
    let end_room = w - xs >= 880 && chance(rng, 0.5);
    let hall_x1 = if end_room { w - round10(uniform(rng, 300.0, 400.0)) } else { w };
    let hall = rooms.len();
    rooms.push((RoomKind::Hallway, RectCm::new(xs, hy0, hall_x1, hy0 + hw)));
    let mut slots: Vec<usize> = Vec::new();
    let bands: Vec<(i64, i64, i64)> = if two_bands {
        vec![(0, hy0, hy0), (hy0 + hw, d, hy0 + hw)]
    } else if hy0 == 0 {
        vec![(hw, d, hw)]
    } else {
        vec![(0, hy0, hy0)]
    };
    for &(y0, y1, door_y) in &bands {
        let target = round10(uniform(rng, 290.0, 380.0));
        let mut cuts = partition(rng, xs, hall_x1, target, 270);
        if !two_bands && cuts.len() < 3 {
            cuts = vec![xs, round10((xs + hall_x1) as f64 / 2.0), hall_x1];
        }
        for pair in cuts.windows(2) {
            let idx = rooms.len();
            rooms.push((RoomKind::Bedroom, RectCm::new(pair[0], y0, pair[1], y1)));
            slots.push(idx);
            let (a0, a1) = {
                let dw = door_width_cm(rng);
                place_door(rng, pair[0], pair[1], dw, margin)?
            };
            doors.push(DoorCm { vertical: false, c: door_y, a0, a1, rooms: [idx, hall] });
        }
    }
    if end_room {
        let idx = rooms.len();
        rooms.push((RoomKind::Bedroom, RectCm::new(hall_x1, 0, w, d)));
        slots.push(idx);
        let dw = door_width_cm(rng).min(hw - 2 * margin);
        let a0 = hy0 + (hw - dw) / 2;
        doors.push(DoorCm { vertical: true, c: hall_x1, a0, a1: a0 + dw, rooms: [idx, hall] });
    }

    // The public zone: a living room and a kitchen (maybe with a dining room) stacked along y;
    // the hallway opens into whichever of them spans its whole width.
    let (h0, h1) = (hy0, hy0 + hw);
    let mut ly = 0;
    for _ in 0..20 {
        let cand = round10(d as f64 * uniform(rng, 0.42, 0.62));
        if cand + 110 <= h0 || cand >= h1 + 110 {
            ly = cand;
            break;
        }
    }
    if ly == 0 {
        return None;
    }
    let living_low = chance(rng, 0.5);
    let (liv_y0, liv_y1, kit_y0, kit_y1) = if living_low { (0, ly, ly, d) } else { (ly, d, 0, ly) };
    let living = rooms.len();
    rooms.push((RoomKind::LivingRoom, RectCm::new(0, liv_y0, xs, liv_y1)));
    // A dining room needs about 3 m each way for a table with chairs around it.
    let mut with_dining = xs >= 540 && (kit_y1 - kit_y0).abs() >= 290 && chance(rng, 0.8);
    let kx = if with_dining { round10(xs as f64 * uniform(rng, 0.45, 0.52)) } else { xs };
    if xs - kx < 270 {
        with_dining = false;
    }
    let kx = if with_dining { kx } else { xs };
    let kitchen = rooms.len();
    rooms.push((RoomKind::Kitchen, RectCm::new(0, kit_y0, kx, kit_y1)));
    let (a0, a1) = {
        let dw = door_width_cm(rng);
        place_door(rng, 0, kx, dw, margin)?
    };
    doors.push(DoorCm { vertical: false, c: ly, a0, a1, rooms: [living, kitchen] });
    if with_dining {
        let dining = rooms.len();
        rooms.push((RoomKind::DiningRoom, RectCm::new(kx, kit_y0, xs, kit_y1)));
        let (a0, a1) = {
            let dw = door_width_cm(rng);
            place_door(rng, kx, xs, dw, margin)?
        };
        doors.push(DoorCm { vertical: false, c: ly, a0, a1, rooms: [living, dining] });
        if chance(rng, 0.5) {
            let (a0, a1) = {
                let dw = door_width_cm(rng);
                place_door(rng, kit_y0.min(kit_y1), kit_y0.max(kit_y1), dw, margin)?
            };
            doors.push(DoorCm { vertical: true, c: kx, a0, a1, rooms: [kitchen, dining] });
        }
    }
    let hall_side = if (liv_y0..=liv_y1).contains(&h0) && (liv_y0..=liv_y1).contains(&h1) {
        living
    } else if with_dining {
        rooms.len() - 1
    } else {
        kitchen
    };
    let dw = door_width_cm(rng).min(hw - 2 * margin);
    let a0 = h0 + (hw - dw) / 2;
    doors.push(DoorCm { vertical: true, c: xs, a0, a1: a0 + dw, rooms: [hall_side, hall] });

    assign_private_kinds(rng, &mut rooms, &slots);
    let wall_height_cm = round10(uniform(rng, 250.0, 280.0));
    let mut plan = PlanCm { rooms, doors, wall_height_cm, wall_thickness_cm: t };
    transform(rng, &mut plan, w, d);
    Some(plan)
}

/// Bathrooms go to the smallest slots, then maybe a stairs landing and an office; the rest
/// are bedrooms.
fn assign_private_kinds(rng: &mut SynthRng, rooms: &mut [(RoomKind, RectCm)], slots: &[usize]) {
    let mut by_area: Vec<usize> = slots.to_vec();
    by_area.sort_by_key(|&i| (rooms[i].1.area(), i));
    let mut free: Vec<usize> = by_area.clone();
    let take = |k: usize, kind: RoomKind, rooms: &mut [(RoomKind, RectCm)], free: &mut Vec<usize>| {
        if k < free.len() {
            rooms[free.remove(k)].0 = kind;
        }
    };
    take(0, RoomKind::Bathroom, rooms, &mut free);
    if slots.len() >= 5 && chance(rng, 0.5) {
        take(0, RoomKind::Bathroom, rooms, &mut free);
    }
    if slots.len() >= 4 && chance(rng, 0.45) {
        let k = int(rng, 0, (free.len() as i64 - 2).max(0)) as usize;
        take(k, RoomKind::StairsLanding, rooms, &mut free);
    }
    if slots.len() >= 3 && free.len() >= 2 && chance(rng, 0.55) {
        let k = int(rng, 0, free.len() as i64 - 2) as usize;
        take(k, RoomKind::Office, rooms, &mut free);
    }
}

/// Applies one of the 8 symmetries of the rectangle `w x d` and a shift.
fn transform(rng: &mut SynthRng, plan: &mut PlanCm, w: i64, d: i64) {
    let swap = chance(rng, 0.5);
    let (fx, fy) = (chance(rng, 0.5), chance(rng, 0.5));
    let (ox, oy) = (int(rng, -1500, 1500), int(rng, -1500, 1500));
    let (ew, ed) = if swap { (d, w) } else { (w, d) };
    let map = |x: i64, y: i64| -> (i64, i64) {
        let (mut x, mut y) = if swap { (y, x) } else { (x, y) };
        if fx {
            x = ew - x;
        }
        if fy {
            y = ed - y;
        }
        (x + ox, y + oy)
    };
    for (_, r) in &mut plan.rooms {
        let (x0, y0) = map(r.x0, r.y0);
        let (x1, y1) = map(r.x1, r.y1);
        *r = RectCm::new(x0, y0, x1, y1);
    }
    for door in &mut plan.doors {
        let (p0, p1) = if door.vertical {
            (map(door.c, door.a0), map(door.c, door.a1))
        } else {
            (map(door.a0, door.c), map(door.a1, door.c))
        };
        // The wall line is vertical (x = const) after the map when both ends share x.
        door.vertical = p0.0 == p1.0;
        if door.vertical {
            door.c = p0.0;
            door.a0 = p0.1.min(p1.1);
            door.a1 = p0.1.max(p1.1);
        } else {
            door.c = p0.1;
            door.a0 = p0.0.min(p1.0);
            door.a1 = p0.0.max(p1.0);
        }
    }
}

/// The solid wall pieces of a plan: every room edge, merged per line, extended by half a
/// thickness at real ends (to close corners) and cut at door openings.
pub(crate) fn walls(plan: &PlanCm) -> Vec<WallCm> {
    let mut lines: BTreeMap<(bool, i64), Vec<(i64, i64)>> = BTreeMap::new();
    for (_, r) in &plan.rooms {
        lines.entry((false, r.y0)).or_default().push((r.x0, r.x1));
        lines.entry((false, r.y1)).or_default().push((r.x0, r.x1));
        lines.entry((true, r.x0)).or_default().push((r.y0, r.y1));
        lines.entry((true, r.x1)).or_default().push((r.y0, r.y1));
    }
    let half = plan.wall_thickness_cm / 2;
    let mut out = Vec::new();
    for ((vertical, c), mut spans) in lines {
        spans.sort_unstable();
        let mut merged: Vec<(i64, i64)> = Vec::new();
        for (a, b) in spans {
            match merged.last_mut() {
                Some(last) if a <= last.1 => last.1 = last.1.max(b),
                _ => merged.push((a, b)),
            }
        }
        let mut cuts: Vec<(i64, i64)> =
            plan.doors.iter().filter(|dr| dr.vertical == vertical && dr.c == c).map(|dr| (dr.a0, dr.a1)).collect();
        cuts.sort_unstable();
        for (a, b) in merged {
            let mut start = a - half;
            for &(c0, c1) in &cuts {
                if c1 <= start || c0 >= b + half {
                    continue;
                }
                if c0 > start {
                    out.push(WallCm { vertical, c, a0: start, a1: c0 });
                }
                start = start.max(c1);
            }
            if b + half > start {
                out.push(WallCm { vertical, c, a0: start, a1: b + half });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{Purpose, stream};

    #[test]
    fn plans_tile_without_overlap_and_doors_sit_on_shared_walls() {
        for seed in 0..40 {
            let mut rng = stream(seed, 0, Purpose::Layout, 0);
            let Some(p) = plan(&mut rng, &mut |r| int(r, 80, 95)) else { continue };
            for (i, (_, a)) in p.rooms.iter().enumerate() {
                for (_, b) in &p.rooms[i + 1..] {
                    let ox = a.x1.min(b.x1) - a.x0.max(b.x0);
                    let oy = a.y1.min(b.y1) - a.y0.max(b.y0);
                    assert!(ox <= 0 || oy <= 0, "seed {seed}: rooms overlap");
                }
            }
            for door in &p.doors {
                for &ri in &door.rooms {
                    let r = p.rooms[ri].1;
                    let on_edge = if door.vertical {
                        (door.c == r.x0 || door.c == r.x1) && door.a0 > r.y0 && door.a1 < r.y1
                    } else {
                        (door.c == r.y0 || door.c == r.y1) && door.a0 > r.x0 && door.a1 < r.x1
                    };
                    assert!(on_edge, "seed {seed}: door {door:?} not on an edge of room {ri}");
                }
            }
            let kinds: Vec<RoomKind> = p.rooms.iter().map(|r| r.0).collect();
            assert!(
                kinds.contains(&RoomKind::Bathroom) && kinds.contains(&RoomKind::Kitchen),
                "seed {seed}: {kinds:?}"
            );
        }
    }
}
