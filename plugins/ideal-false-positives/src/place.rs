//! Sizes and places of false-positive boxes: plausible sizes (those of real objects, or a size
//! table), upright boxes at a random yaw, standing on the floor near the camera or next to or on
//! top of a real object, never overlapping a real object enough to be matched as one.

use std::f64::consts::TAU;

use nalgebra::{Point3, Vector3};
use rand::Rng;
use vlnbound_plugin_sdk::core::geometry::iou;
use vlnbound_plugin_sdk::core::{Aabb, OrientedBox, SceneObject};

use crate::draw::pick;
use crate::params::{SizeSource, Support};
use crate::tables::SizeTable;

/// The perception audit's match threshold (`agent::episode::audit::MATCH_IOU`, AP@0.25): a false
/// positive always stays below it against every input object, so the audit counts it unmatched.
pub const MATCH_IOU: f64 = 0.25;

/// The size of a false positive when nothing gives one (no input objects, no table row).
pub const FALLBACK_SIZE_M: [f64; 3] = [0.5, 0.5, 0.5];

/// Candidate positions tried before the least overlapping one is taken (and lifted if needed).
const PLACEMENT_TRIES: usize = 8;

/// Gap between a false positive and the object it stands next to, metres.
const NEXT_TO_GAP_M: [f64; 2] = [0.05, 0.3];

/// Where one false positive goes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Spot<'a> {
    /// On the floor, at a horizontal distance from the camera.
    Floor,
    /// Beside this box, standing at its bottom height.
    NextTo(&'a OrientedBox),
    /// On this box's top.
    OnTop(&'a OrientedBox),
}

/// The upright size of a box, `(horizontal, horizontal, height)`: the box axis closest to the
/// world's z is the height, whatever the box's rotation.
pub fn upright_size(b: &OrientedBox) -> Vector3<f64> {
    let m = b.rotation.matrix();
    let up = (0..3).fold(0, |best, j| if m[(2, j)].abs() > m[(2, best)].abs() { j } else { best });
    let mut sides = (0..3).filter(|j| *j != up).map(|j| b.size[j]);
    let (a, c) = (sides.next().unwrap_or(0.0), sides.next().unwrap_or(0.0));
    Vector3::new(a, c, b.size[up])
}

/// The (unjittered) size of a false positive labelled `label`, per `source`: a size-table row
/// (`table`; the label's, else `*`), else an input object of the label (not for `any`), else any
/// input object, else [`FALLBACK_SIZE_M`].
pub fn base_size(
    rng: &mut impl Rng,
    source: SizeSource,
    table: Option<&SizeTable>,
    label: &str,
    objects: &[SceneObject],
) -> Vector3<f64> {
    if source == SizeSource::Table
        && let Some(size_m) = table.and_then(|t| t.get(label))
    {
        return size_m;
    }
    if source != SizeSource::Any {
        let same: Vec<&SceneObject> = objects.iter().filter(|o| o.raw_name == label).collect();
        if let Some(i) = pick(rng, same.len()) {
            return upright_size(&same[i].bbox);
        }
    }
    match pick(rng, objects.len()) {
        Some(i) => upright_size(&objects[i].bbox),
        None => Vector3::from(FALLBACK_SIZE_M),
    }
}

/// `size_m` with each side scaled by a uniform factor in `[1 - jitter, 1 + jitter]`.
pub fn jittered(rng: &mut impl Rng, size_m: Vector3<f64>, jitter: f64) -> Vector3<f64> {
    if jitter <= 0.0 {
        return size_m;
    }
    size_m.map(|s| s * rng.random_range(1.0 - jitter..=1.0 + jitter))
}

/// Where a false positive stands, per `support`, given its anchor (or, without one, any input
/// box for `objects`); the floor when there is no box to stand by.
pub fn spot<'a>(
    rng: &mut impl Rng,
    support: Support,
    anchor: Option<&'a OrientedBox>,
    boxes: &'a [OrientedBox],
) -> Spot<'a> {
    let on_floor = match support {
        Support::Floor => true,
        Support::Objects => false,
        Support::Mixed => rng.random_bool(0.5),
    };
    if on_floor {
        return Spot::Floor;
    }
    match anchor.or_else(|| pick(rng, boxes.len()).map(|i| &boxes[i])) {
        Some(b) if rng.random_bool(0.5) => Spot::NextTo(b),
        Some(b) => Spot::OnTop(b),
        None => Spot::Floor,
    }
}

/// The floor and camera a viewpoint places against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ground {
    /// Camera position in the world frame, metres.
    pub camera_in_world: Point3<f64>,
    /// Height of the floor in the world frame, metres.
    pub floor_z_m: f64,
    /// `[min, max]` horizontal distance of floor placements from the camera, metres.
    pub floor_distance_m: [f64; 2],
}

/// One candidate box of size `size_m` at `spot`, at a uniform yaw.
fn candidate(rng: &mut impl Rng, spot: Spot, size_m: &Vector3<f64>, ground: &Ground) -> OrientedBox {
    let yaw = rng.random_range(0.0..TAU);
    let half_height = 0.5 * size_m.z;
    let radius = 0.5 * size_m.x.hypot(size_m.y);
    let center = match spot {
        Spot::Floor => {
            let [near, far] = ground.floor_distance_m;
            let r = if far > near { rng.random_range(near..=far) } else { near };
            let theta = rng.random_range(0.0..TAU);
            let c = ground.camera_in_world;
            Point3::new(c.x + r * theta.cos(), c.y + r * theta.sin(), ground.floor_z_m + half_height)
        }
        Spot::NextTo(b) => {
            // Circumscribed radii plus a gap: the two footprints cannot overlap.
            let [lo, hi] = NEXT_TO_GAP_M;
            let d = b.horizontal_radius() + radius + rng.random_range(lo..=hi);
            let theta = rng.random_range(0.0..TAU);
            Point3::new(b.center.x + d * theta.cos(), b.center.y + d * theta.sin(), b.aabb().min.z + half_height)
        }
        Spot::OnTop(b) => {
            let a = b.aabb();
            let e = a.max - a.min;
            let (dx, dy) = (rng.random_range(-0.25..=0.25) * e.x, rng.random_range(-0.25..=0.25) * e.y);
            Point3::new(b.center.x + dx, b.center.y + dy, a.max.z + half_height)
        }
    };
    OrientedBox::from_yaw(center, *size_m, yaw)
}

/// Overlaps thinner than this count as touching, metres: a box placed on another's top face
/// meets it up to rounding.
const TOUCH_M: f64 = 1e-9;

/// Whether two AABBs overlap (strictly).
fn aabbs_meet(a: &Aabb, b: &Aabb) -> bool {
    (0..3).all(|i| a.min[i] < b.max[i] && b.min[i] < a.max[i])
}

/// Boxes a false positive must keep clear of, with their AABBs computed once.
#[derive(Debug, Clone, Default)]
pub struct Obstacles {
    boxes: Vec<OrientedBox>,
    aabbs: Vec<Aabb>,
}

impl Obstacles {
    /// Obstacles of `boxes`.
    pub fn new(boxes: impl IntoIterator<Item = OrientedBox>) -> Self {
        let boxes: Vec<OrientedBox> = boxes.into_iter().collect();
        let aabbs = boxes.iter().map(OrientedBox::aabb).collect();
        Self { boxes, aabbs }
    }

    /// Adds one.
    pub fn push(&mut self, b: OrientedBox) {
        self.aabbs.push(b.aabb());
        self.boxes.push(b);
    }

    /// The boxes, in order.
    pub fn boxes(&self) -> &[OrientedBox] {
        &self.boxes
    }

    /// The obstacles that share volume with `b` (whose AABB is `b_aabb`).
    fn meeting<'s>(&'s self, b: &'s OrientedBox, b_aabb: &'s Aabb) -> impl Iterator<Item = &'s OrientedBox> + 's {
        self.boxes
            .iter()
            .zip(&self.aabbs)
            .filter(move |(o, oa)| aabbs_meet(b_aabb, oa) && overlaps(b, o))
            .map(|(o, _)| o)
    }

    /// The largest exact IoU of `b` with an obstacle.
    fn max_iou(&self, b: &OrientedBox) -> f64 {
        let a = b.aabb();
        self.meeting(b, &a).map(|o| iou(b, o)).fold(0.0, f64::max)
    }
}

/// Whether two boxes share volume (more than 1 nm deep), by the separating-axis test:
/// the 3 + 3 face normals and the 9 edge cross products. Much cheaper than the clipping IoU,
/// which only the fallback of [`place`] needs.
pub fn overlaps(a: &OrientedBox, b: &OrientedBox) -> bool {
    let (ra, rb) = (a.rotation.matrix(), b.rotation.matrix());
    let (ha, hb) = (a.half_size(), b.half_size());
    let t = b.center - a.center;
    let faces = (0..3).map(|i| ra.column(i).into_owned()).chain((0..3).map(|j| rb.column(j).into_owned()));
    let edges = (0..9).map(|k| ra.column(k / 3).cross(&rb.column(k % 3)));
    for l in faces.chain(edges) {
        let norm = l.norm();
        if norm < 1e-9 {
            continue; // parallel edges: their cross product is no axis
        }
        let n = l / norm;
        let reach: f64 = (0..3).map(|i| ha[i] * ra.column(i).dot(&n).abs() + hb[i] * rb.column(i).dot(&n).abs()).sum();
        if t.dot(&n).abs() >= reach - TOUCH_M {
            return false;
        }
    }
    true
}

/// The largest IoU of `b` with any of `boxes` (exact clipping IoU behind cheaper tests).
pub fn max_overlap(b: &OrientedBox, boxes: &[OrientedBox]) -> f64 {
    Obstacles::new(boxes.iter().copied()).max_iou(b)
}

/// `b` raised until its bottom is at the highest top of the `boxes` whose footprints (AABBs)
/// meet its own: it then overlaps none of them.
fn lifted(b: &OrientedBox, boxes: &Obstacles) -> OrientedBox {
    let a = b.aabb();
    let top = boxes
        .aabbs
        .iter()
        .filter(|o| (0..2).all(|i| a.min[i] <= o.max[i] && o.min[i] <= a.max[i]))
        .map(|o| o.max.z)
        .fold(f64::NEG_INFINITY, f64::max);
    if top > a.min.z { b.translated(&Vector3::new(0.0, 0.0, top - a.min.z)) } else { *b }
}

/// A false-positive box of size `size_m` at `spot`: the first of 8
/// candidates that shares no volume with the `true_boxes` and the false positives placed
/// before it (`invented`); else the candidate of least IoU with the true boxes, raised on top
/// of the true boxes it meets unless that IoU is already below [`MATCH_IOU`]. Either way its
/// IoU with every true box stays below [`MATCH_IOU`].
pub fn place(
    rng: &mut impl Rng,
    spot: Spot,
    size_m: &Vector3<f64>,
    ground: &Ground,
    true_boxes: &Obstacles,
    invented: &Obstacles,
) -> OrientedBox {
    let mut tried = Vec::with_capacity(PLACEMENT_TRIES);
    for _ in 0..PLACEMENT_TRIES {
        let b = candidate(rng, spot, size_m, ground);
        let a = b.aabb();
        if true_boxes.meeting(&b, &a).next().is_none() && invented.meeting(&b, &a).next().is_none() {
            return b;
        }
        tried.push(b);
    }
    // Every try met something: the exact IoUs (clipping, the costly part) only now.
    let least = tried.into_iter().map(|b| (true_boxes.max_iou(&b), b)).min_by(|x, y| x.0.total_cmp(&y.0));
    match least {
        Some((overlap, b)) if overlap < MATCH_IOU => b,
        Some((_, b)) => lifted(&b, true_boxes),
        None => candidate(rng, spot, size_m, ground),
    }
}
