//! One synthetic house: geometry, objects, navigation graph, observations and paths.

use nalgebra::{Point3, Vector3};
use vlnbound_core::{BoxProvenance, NavGraph, ObjectTable, SceneObject, Split};

use crate::build::from_plan;
use crate::catalog;
use crate::furnish::{Item, Placer};
use crate::geometry::{Colliders, HouseGeometry};
use crate::navgraph::{self, CORRIDOR_TOP_M};
use crate::observe::{mutual_visibility, observations};
use crate::paths::{self, HouseView, SynthPath};
use crate::rng::{Purpose, SynthRng, hex_id, q, shuffle, stream, uniform};
use crate::{SynthConfig, SynthError, layout, sizes};

/// Layout attempts per house before giving up. About half of all drawn plans are rejected
/// (a mid-depth hallway leaves no room for the living/kitchen split), and 12 attempts left about
/// one house in 300 without a plan; every attempt has its own stream, so raising the limit
/// changes no house that an earlier limit could build.
const LAYOUT_ATTEMPTS: u32 = 256;
/// Furnishing attempts per layout.
const FURNISH_ATTEMPTS: u32 = 4;
/// Nominal camera height above the floor, metres (Matterport's `height`).
pub const CAMERA_HEIGHT_M: f64 = 1.5;

/// A viewpoint of a house.
#[derive(Debug, Clone, PartialEq)]
pub struct Viewpoint {
    /// Viewpoint id (32 hex digits, like Matterport's).
    pub id: String,
    /// Camera position in the world frame.
    pub position_in_world: Point3<f64>,
    /// Camera height above the floor, metres.
    pub height_m: f64,
    /// Index of the room it stands in.
    pub room: usize,
}

/// What a ray hit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Surface {
    /// A wall slab (index into [`HouseGeometry::walls`]).
    Wall(usize),
    /// An object (index into the object table; doors are open and never hit).
    Object(usize),
    /// The floor.
    Floor,
    /// The ceiling.
    Ceiling,
}

/// The first surface along a ray.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayHit {
    /// Distance from the ray's origin, metres.
    pub distance_m: f64,
    /// The surface.
    pub surface: Surface,
}

/// One generated house (one scan).
#[derive(Debug)]
pub struct House {
    pub(crate) index: u32,
    pub(crate) scan: String,
    pub(crate) unseen: bool,
    pub(crate) geometry: HouseGeometry,
    pub(crate) viewpoints: Vec<Viewpoint>,
    pub(crate) graph: NavGraph,
    pub(crate) objects: ObjectTable,
    pub(crate) object_rooms: Vec<Option<usize>>,
    pub(crate) visible: Vec<Vec<bool>>,
    pub(crate) paths: Vec<SynthPath>,
    walls: Colliders,
    solids: Colliders,
    solid_objects: Vec<usize>,
}

impl House {
    /// The house's index in its world.
    pub fn index(&self) -> u32 {
        self.index
    }
    /// The scan id.
    pub fn scan(&self) -> &str {
        &self.scan
    }
    /// Whether the house belongs to `val_unseen` (otherwise to `train` and `val_seen`).
    pub fn is_unseen(&self) -> bool {
        self.unseen
    }
    /// Rooms, walls and doors.
    pub fn geometry(&self) -> &HouseGeometry {
        &self.geometry
    }
    /// Viewpoints in graph index order.
    pub fn viewpoints(&self) -> &[Viewpoint] {
        &self.viewpoints
    }
    /// The navigation graph.
    pub fn graph(&self) -> &NavGraph {
        &self.graph
    }
    /// The object table (ideal observations).
    pub fn objects(&self) -> &ObjectTable {
        &self.objects
    }
    /// The room of object `i` (`None` for doors, which join two rooms).
    pub fn object_room(&self, i: usize) -> Option<usize> {
        self.object_rooms.get(i).copied().flatten()
    }
    /// Whether viewpoints `a` and `b` (graph indices) see each other (Matterport's `visible`).
    pub fn mutually_visible(&self, a: usize, b: usize) -> bool {
        self.visible[a][b]
    }
    /// The house's R2R paths.
    pub fn paths(&self) -> &[SynthPath] {
        &self.paths
    }

    /// The first wall, object, floor or ceiling along `origin + s * direction` within `max_m`.
    /// Doors are open (never hit); the depth sensor sees through them into the next room.
    pub fn cast_ray(&self, origin: &Point3<f64>, direction: &Vector3<f64>, max_m: f64) -> Option<RayHit> {
        let len = direction.norm();
        if len <= 0.0 || !len.is_finite() {
            return None;
        }
        let d = direction / len;
        let mut best: Option<RayHit> = None;
        let mut offer = |distance_m: f64, surface: Surface| {
            if distance_m >= 0.0 && distance_m <= max_m && best.is_none_or(|b| distance_m < b.distance_m) {
                best = Some(RayHit { distance_m, surface });
            }
        };
        if let Some((i, t)) = self.walls.first_hit(origin, &d, max_m) {
            offer(t, Surface::Wall(i));
        }
        if let Some((i, t)) = self.solids.first_hit(origin, &d, max_m) {
            offer(t, Surface::Object(self.solid_objects[i]));
        }
        if d.z < 0.0 {
            offer((self.geometry.floor_z_m - origin.z) / d.z, Surface::Floor);
        } else if d.z > 0.0 {
            offer((self.geometry.ceiling_z_m - origin.z) / d.z, Surface::Ceiling);
        }
        best
    }
}

/// Generates house `k` of the world `cfg`.
pub(crate) fn generate(cfg: &SynthConfig, k: u32) -> Result<House, SynthError> {
    let scan = cfg.scan_id(k);
    let door = sizes::entry("door")?;
    let (w_lo, w_hi) = ((door.length_m.p25 * 100.0).clamp(80.0, 95.0), (door.length_m.p75 * 100.0).clamp(85.0, 100.0));
    for attempt in 0..LAYOUT_ATTEMPTS {
        let mut rng = stream(cfg.seed, k, Purpose::Layout, attempt);
        let mut door_width = |r: &mut SynthRng| uniform(r, w_lo, w_hi).round() as i64;
        let Some(plan) = layout::plan(&mut rng, &mut door_width) else { continue };
        let thickness = uniform(&mut rng, door.depth_m.p25, door.depth_m.p75);
        let height = uniform(&mut rng, door.height_m.p25, door.height_m.p75);
        let (geometry, door_items) = from_plan(&plan, thickness, height);
        for f in 0..FURNISH_ATTEMPTS {
            let sub = attempt * FURNISH_ATTEMPTS + f;
            let mut frng = stream(cfg.seed, k, Purpose::Furnish, sub);
            let mut items = door_items.clone();
            for (ri, room) in geometry.rooms.iter().enumerate() {
                let mut placer = Placer::new(&mut frng, ri, room, &geometry.doors, &mut items, geometry.ceiling_z_m);
                catalog::furnish(&mut placer, room.kind)?;
            }
            if let Some(house) = assemble(cfg, k, &scan, &geometry, items, sub)? {
                return Ok(house);
            }
        }
    }
    Err(SynthError::generation(
        &scan,
        format!("no layout gave a connected graph reaching every room in {LAYOUT_ATTEMPTS} attempts"),
    ))
}

/// Builds the graph, objects, observations and paths of a furnished house, or `None` when the
/// graph does not reach every room.
fn assemble(
    cfg: &SynthConfig,
    k: u32,
    scan: &str,
    geometry: &HouseGeometry,
    items: Vec<Item>,
    sub: u32,
) -> Result<Option<House>, SynthError> {
    let walls = Colliders::new(&geometry.walls);
    let is_obstacle = |it: &Item| it.raw_name != "door" && it.bbox.aabb().min.z < geometry.floor_z_m + CORRIDOR_TOP_M;
    let obstacle_boxes: Vec<_> = items.iter().filter(|it| is_obstacle(it)).map(|it| it.bbox).collect();
    let obstacles = Colliders::new(&obstacle_boxes);
    let mut grng = stream(cfg.seed, k, Purpose::Graph, sub);
    let points = navgraph::sample_viewpoints(&mut grng, geometry, &obstacles);
    let edges = navgraph::edges(&points, geometry.floor_z_m, &walls, &obstacles);
    let comp = navgraph::components(points.len(), &edges);
    let mut sizes_by_comp = std::collections::BTreeMap::new();
    for &c in &comp {
        *sizes_by_comp.entry(c).or_insert(0usize) += 1;
    }
    let Some((&main, _)) = sizes_by_comp.iter().max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0))) else { return Ok(None) };
    let reached: std::collections::BTreeSet<usize> =
        points.iter().zip(&comp).filter(|(_, c)| **c == main).map(|(p, _)| p.room).collect();
    if reached.len() != geometry.rooms.len() {
        return Ok(None);
    }
    // Keep the main component; renumber.
    let mut new_index = vec![u32::MAX; points.len()];
    let mut kept = Vec::new();
    for (i, p) in points.iter().enumerate() {
        if comp[i] == main {
            new_index[i] = kept.len() as u32;
            kept.push(*p);
        }
    }
    let kept_edges: Vec<(u32, u32)> = edges
        .iter()
        .filter(|(a, b)| new_index[*a as usize] != u32::MAX && new_index[*b as usize] != u32::MAX)
        .map(|(a, b)| (new_index[*a as usize], new_index[*b as usize]))
        .collect();

    let mut irng = stream(cfg.seed, k, Purpose::Ids, sub);
    let viewpoints: Vec<Viewpoint> = kept
        .iter()
        .map(|p| {
            let height_m = q(CAMERA_HEIGHT_M + uniform(&mut irng, -0.03, 0.03));
            Viewpoint {
                id: hex_id(&mut irng),
                position_in_world: Point3::new(p.xy.x, p.xy.y, q(geometry.floor_z_m + height_m)),
                height_m,
                room: p.room,
            }
        })
        .collect();
    let mut seen_ids = std::collections::BTreeSet::new();
    if !viewpoints.iter().all(|v| seen_ids.insert(v.id.clone())) {
        return Ok(None);
    }
    let graph =
        NavGraph::new(scan, viewpoints.iter().map(|v| (v.id.clone(), v.position_in_world)).collect(), kept_edges)
            .map_err(|e| SynthError::generation(scan, e.to_string()))?;

    // Object ids follow a shuffled order, so that the table order (the ideal observation's
    // fixed ordering) does not list doors or any room first.
    let mut order: Vec<usize> = (0..items.len()).collect();
    shuffle(&mut irng, &mut order);
    let mut new_of_old = vec![0usize; items.len()];
    for (new, &old) in order.iter().enumerate() {
        new_of_old[old] = new;
    }
    let items: Vec<Item> = order.iter().map(|&old| items[old].clone()).collect();
    let mut geometry = geometry.clone();
    for d in &mut geometry.doors {
        d.object = new_of_old[d.object];
    }
    let cameras: Vec<Point3<f64>> = viewpoints.iter().map(|v| v.position_in_world).collect();
    let boxes: Vec<_> = items.iter().map(|it| it.bbox).collect();
    let seen = observations(&walls, &cameras, &boxes);
    let mut visible_from: Vec<Vec<String>> = vec![Vec::new(); items.len()];
    for (v, objs) in seen.iter().enumerate() {
        for &o in objs {
            visible_from[o].push(viewpoints[v].id.clone());
        }
    }
    let mut objects = Vec::with_capacity(items.len());
    for (i, (it, mut vis)) in items.iter().zip(visible_from).enumerate() {
        vis.sort();
        let e = sizes::entry(it.raw_name)?;
        objects.push(SceneObject {
            id: i.to_string(),
            raw_name: it.raw_name.to_string(),
            category: e.mpcat40.clone(),
            nyu40: e.nyu40.clone(),
            bbox: it.bbox,
            provenance: BoxProvenance::Synthetic,
            visible_from: vis,
        });
    }
    let table = ObjectTable::new(scan, objects);
    let object_rooms: Vec<Option<usize>> = items.iter().map(|it| it.room).collect();
    let visible = mutual_visibility(&walls, &cameras);
    let vp_rooms: Vec<usize> = viewpoints.iter().map(|v| v.room).collect();
    let unseen = cfg.is_unseen(k);
    let view = HouseView {
        scan,
        graph: &graph,
        geometry: &geometry,
        vp_rooms: &vp_rooms,
        objects: &table,
        object_rooms: &object_rooms,
    };
    let mut erng = stream(cfg.seed, k, Purpose::Episodes, sub);
    let split_of = |j: u32| {
        if unseen {
            Split::ValUnseen
        } else if j % 5 == 4 {
            Split::ValSeen
        } else {
            Split::Train
        }
    };
    let paths = paths::sample(&mut erng, &view, k, cfg.paths_per_house, split_of);

    let solid_objects: Vec<usize> = (0..items.len()).filter(|&i| items[i].raw_name != "door").collect();
    let solids = Colliders::new(&solid_objects.iter().map(|&i| items[i].bbox).collect::<Vec<_>>());
    Ok(Some(House {
        index: k,
        scan: scan.to_string(),
        unseen,
        geometry,
        viewpoints,
        graph,
        objects: table,
        object_rooms,
        visible,
        paths,
        walls,
        solids,
        solid_objects,
    }))
}
