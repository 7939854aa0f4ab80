//! R2R-style paths: shortest paths of 4-7 viewpoints and 5-20 m between two rooms, each with
//! three instructions.

use std::collections::BTreeSet;

use nalgebra::{Point2, Point3};
use serde::{Deserialize, Serialize};
use vlnbound_core::{Episode, NavGraph, ObjectTable, Split};

use crate::geometry::HouseGeometry;
use crate::instruct::{self, NodeFacts, PathFacts};
use crate::rng::{SynthRng, index, q, uniform};

/// Fewest viewpoints on a path.
pub const MIN_PATH_VIEWPOINTS: usize = 4;
/// Most viewpoints on a path.
pub const MAX_PATH_VIEWPOINTS: usize = 7;
/// Shortest path length, metres.
pub const MIN_PATH_M: f64 = 5.0;
/// Longest path length, metres.
pub const MAX_PATH_M: f64 = 20.0;
/// How close (horizontally, to its box) a landmark must be to the viewpoint it is named at.
const LANDMARK_RANGE_M: f64 = 2.0;

/// One R2R path record: a reference path and its three instructions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SynthPath {
    /// Path id, unique in the world (`house * 1000 + j + 1`).
    pub path_id: u64,
    /// Scan id.
    pub scan: String,
    /// The split the path belongs to.
    pub split: Split,
    /// Start heading, radians (Matterport convention).
    pub heading_rad: f64,
    /// Viewpoint ids from start to goal: a shortest path of the house's graph.
    pub path: Vec<String>,
    /// Three instructions.
    pub instructions: Vec<String>,
    /// Path length, metres.
    pub distance_m: f64,
}

impl SynthPath {
    /// One episode per instruction (`instr_id = "<path_id>_<k>"`), as the R2R loader expands them.
    pub fn episodes(&self) -> Vec<Episode> {
        self.instructions
            .iter()
            .enumerate()
            .map(|(k, text)| Episode {
                instr_id: format!("{}_{k}", self.path_id),
                path_id: self.path_id,
                scan: self.scan.clone(),
                instruction: text.clone(),
                heading_rad: self.heading_rad,
                path: self.path.clone(),
                distance_m: Some(self.distance_m),
            })
            .collect()
    }
}

/// What path sampling reads of a house.
pub(crate) struct HouseView<'a> {
    pub scan: &'a str,
    pub graph: &'a NavGraph,
    pub geometry: &'a HouseGeometry,
    pub vp_rooms: &'a [usize],
    pub objects: &'a ObjectTable,
    pub object_rooms: &'a [Option<usize>],
}

/// The best landmark seen from viewpoint `v` in its own room within `LANDMARK_RANGE_M`: names
/// unique in the room first, then the nearest. Returns (object index, in front of its face).
fn landmark_at(h: &HouseView<'_>, v: u32, exclude: Option<&str>) -> Option<(usize, bool)> {
    let room = h.vp_rooms[v as usize];
    let p = h.graph.position(v);
    let here = Point3::new(p.x, p.y, 0.0);
    let objs = h.objects.objects();
    let mut best: Option<(bool, f64, usize, bool)> = None;
    for &i in h.objects.visible_indices(h.graph.id(v)) {
        let i = i as usize;
        let o = &objs[i];
        if h.object_rooms[i] != Some(room) || o.category == "door" || Some(o.raw_name.as_str()) == exclude {
            continue;
        }
        let flat = vlnbound_core::OrientedBox { center: Point3::new(o.bbox.center.x, o.bbox.center.y, 0.0), ..o.bbox };
        let d = (flat.closest_point(&here) - here).norm();
        if d > LANDMARK_RANGE_M {
            continue;
        }
        let unique = objs
            .iter()
            .enumerate()
            .filter(|(j, x)| h.object_rooms[*j] == Some(room) && x.raw_name == o.raw_name)
            .count()
            == 1;
        let local = o.bbox.rotation.inverse() * (here - flat.center);
        let front = local.y > o.bbox.size.y / 2.0 && local.x.abs() <= o.bbox.size.x / 2.0 + 0.3;
        let better = match best {
            None => true,
            Some((bu, bd, _, _)) => (unique && !bu) || (unique == bu && d < bd),
        };
        if better {
            best = Some((unique, d, i, front));
        }
    }
    best.map(|b| (b.2, b.3))
}

/// Samples up to `count` distinct paths; `split_of(j)` gives the split of the `j`-th.
pub(crate) fn sample(
    rng: &mut SynthRng,
    h: &HouseView<'_>,
    house_index: u32,
    count: u32,
    split_of: impl Fn(u32) -> Split,
) -> Vec<SynthPath> {
    let n = h.graph.len();
    let mut out = Vec::new();
    let mut used: BTreeSet<(u32, u32)> = BTreeSet::new();
    let objs = h.objects.objects();
    for _ in 0..count.saturating_mul(60) {
        if out.len() as u32 >= count || n < 2 {
            break;
        }
        let (s, g) = (index(rng, n) as u32, index(rng, n) as u32);
        if h.vp_rooms[s as usize] == h.vp_rooms[g as usize] || used.contains(&(s, g)) {
            continue;
        }
        let d = h.graph.distance(s, g);
        if !(MIN_PATH_M..=MAX_PATH_M).contains(&d) {
            continue;
        }
        let Some(path) = h.graph.path(s, g) else { continue };
        if !(MIN_PATH_VIEWPOINTS..=MAX_PATH_VIEWPOINTS).contains(&path.len()) {
            continue;
        }
        let Some((stop, stop_in_front)) = landmark_at(h, g, None) else { continue };
        let stop_name = objs[stop].raw_name.as_str();
        let nodes: Vec<NodeFacts> = path
            .iter()
            .enumerate()
            .map(|(k, &v)| {
                let p = h.graph.position(v);
                let room = h.vp_rooms[v as usize];
                let door_after = k + 1 < path.len() && h.vp_rooms[path[k + 1] as usize] != room;
                let landmark = if k == 0 || k + 1 == path.len() {
                    None
                } else {
                    landmark_at(h, v, Some(stop_name)).map(|(i, _)| objs[i].raw_name.as_str())
                };
                NodeFacts { xy: Point2::new(p.x, p.y), room: h.geometry.rooms[room].kind, door_after, landmark }
            })
            .collect();
        let heading_rad = q(uniform(rng, 0.0, std::f64::consts::TAU));
        let facts = PathFacts { nodes, heading_rad, stop: stop_name, stop_in_front };
        let Some(instructions) = instruct::render(rng, &facts) else { continue };
        used.insert((s, g));
        let j = out.len() as u32;
        out.push(SynthPath {
            path_id: u64::from(house_index) * 1000 + u64::from(j) + 1,
            scan: h.scan.to_string(),
            split: split_of(j),
            heading_rad,
            path: path.iter().map(|&v| h.graph.id(v).to_string()).collect(),
            instructions: instructions.to_vec(),
            distance_m: q(d),
        });
    }
    out
}
