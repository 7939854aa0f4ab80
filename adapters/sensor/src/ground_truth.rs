//! Ground truth for the perception metrics, fused from a turn's instance images, and
//! predictions made from a perception module's detections.
//!
//! - Points: every pixel with a clean-depth return is back-projected to the world and keeps its
//!   instance id ([`fuse_turn`]); a scan fuses many turns ([`fuse_turns`]). With a voxel size the
//!   points are merged per voxel (ESAM's 2 cm, [`DEFAULT_VOXEL_M`]), because the frames of a turn
//!   overlap and would otherwise count a surface several times; a voxel keeps its majority
//!   instance (ties: lowest id) at the centroid of that instance's points, so a point never
//!   leaves its object's surface.
//! - Classes ([`ClassTable`]): the object table's names, normalised ([`normalize_label`]), by
//!   raw name (what the ideal modules label with) or by mpcat40 category. Openings (doors) are
//!   never solids and so never GT; structure (walls, floors, ceilings) is void (id 0).
//! - GT ids ([`GtViewpoint`]): `1000 * class + k`, class ids from 1 (0 stays void) and `k` a
//!   per-scene rank of the object (1..=999), as mmdet3d's `rename_gt` writes them.
//! - Predictions ([`predictions_from_detections`]): the axis-aligned box of each detection's
//!   oriented box, its score, its label mapped into the class table (labels without a class are
//!   counted, never silently dropped), and a *mask from box*: the indices of the GT points inside
//!   the oriented box grown by [`MASK_MARGIN_M`] (detections carry no masks, and the sensor's
//!   points lie on box faces, which float rounding puts a hair outside).

use std::collections::BTreeMap;

use rayon::slice::ParallelSliceMut;

use vlnbound_core::text::normalize_label;
use vlnbound_core::{Detection, ObjectTable, OrientedBox};
use vlnbound_perception_eval::{ClassEntry, GtScene, PredInstance, PredScene};

use crate::{PinholeIntrinsics, SensorError, Turn, is_open_class};

/// ESAM's voxel size (its sparse U-Net uses 2 cm voxels), metres.
pub const DEFAULT_VOXEL_M: f64 = 0.02;
/// How far outside a detection's box a GT point may lie and still be in its mask, metres.
pub const MASK_MARGIN_M: f64 = 0.01;
/// Largest per-scene instance rank: `1000 * class + k` must not reach the next class.
const MAX_RANK: usize = 999;

/// A fused point set: world points and, per point, the instance id of the sensor's instance
/// images (object-table index below `object_count`, structure above).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FusedPoints {
    /// World points, metres.
    pub points: Vec<[f64; 3]>,
    /// Instance id per point (never `NO_RETURN`).
    pub instance: Vec<i32>,
    /// Instance ids below this are object-table indices.
    pub object_count: u32,
}

/// Back-projects every pixel of `turn` with a clean-depth return (the ground truth's depth, not
/// the noisy frames'), optionally merged into voxels of `voxel_m` metres.
pub fn fuse_turn(turn: &Turn, voxel_m: Option<f64>) -> Result<FusedPoints, SensorError> {
    fuse_turns(std::slice::from_ref(turn), voxel_m)
}

/// [`fuse_turn`] over several turns of one scan (a per-scan point set); the turns must share
/// the object table (`object_count`).
pub fn fuse_turns(turns: &[Turn], voxel_m: Option<f64>) -> Result<FusedPoints, SensorError> {
    let object_count = turns.first().map_or(0, |t| t.object_count);
    let mut out = FusedPoints { object_count, ..FusedPoints::default() };
    for turn in turns {
        if turn.object_count != object_count || turn.frames.len() != turn.truth.len() {
            return Err(SensorError::Data(format!(
                "turn at `{}`: {} frames, {} truths, {} objects (expected {object_count})",
                turn.viewpoint_id,
                turn.frames.len(),
                turn.truth.len(),
                turn.object_count
            )));
        }
        for (frame, truth) in turn.frames.iter().zip(&turn.truth) {
            let k = PinholeIntrinsics::of_frame(frame);
            let pixels = frame.width as usize * frame.height as usize;
            if truth.depth_m.len() != pixels || truth.instance.len() != pixels {
                return Err(SensorError::Data(format!("turn at `{}`: truth size mismatch", turn.viewpoint_id)));
            }
            let m = frame.world_from_camera.rotation.to_rotation_matrix();
            let t = frame.world_from_camera.translation.vector;
            for (i, (&z, &id)) in truth.depth_m.iter().zip(&truth.instance).enumerate() {
                if z > 0.0 && z.is_finite() && id >= 0 {
                    let (u, v) = ((i % frame.width as usize) as u32, (i / frame.width as usize) as u32);
                    let p = m * (k.ray_in_camera(u, v) * f64::from(z)) + t;
                    out.points.push([p.x, p.y, p.z]);
                    out.instance.push(id);
                }
            }
        }
    }
    match voxel_m {
        Some(v) if !(v.is_finite() && v >= 0.0) => Err(SensorError::Data(format!("voxel size {v} m is not >= 0"))),
        Some(v) if v > 0.0 => Ok(voxel_merge(&out, v)),
        _ => Ok(out),
    }
}

/// One point per occupied voxel: the majority instance (ties: lowest id) at the centroid of its
/// points. Sorting (not hashing) keeps the output order deterministic: voxels ascending.
fn voxel_merge(fused: &FusedPoints, voxel_m: f64) -> FusedPoints {
    // Keys computed once; (voxel, instance, index) is unique, so an unstable sort is deterministic.
    let mut keyed: Vec<([i64; 3], i32, usize)> = (fused.points.iter().zip(&fused.instance).enumerate())
        .map(|(i, (p, &id))| (p.map(|c| (c / voxel_m).floor() as i64), id, i))
        .collect();
    // In parallel: a default turn has 768k points and the sort is most of the fusion's time.
    keyed.par_sort_unstable();
    let mut out = FusedPoints { object_count: fused.object_count, ..FusedPoints::default() };
    for voxel in keyed.chunk_by(|a, b| a.0 == b.0) {
        // Runs of one instance inside the voxel, sorted by id: the first longest run wins.
        let Some(run) = voxel.chunk_by(|a, b| a.1 == b.1).reduce(|best, r| if r.len() > best.len() { r } else { best })
        else {
            continue;
        };
        let mut c = [0.0; 3];
        for &(_, _, i) in run {
            (0..3).for_each(|a| c[a] += fused.points[i][a]);
        }
        out.points.push(c.map(|v| v / run.len() as f64));
        out.instance.push(run[0].1);
    }
    out
}

/// Which object-table names make the GT classes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ClassVocabulary {
    /// Raw names (`matterport-raw`, what the ideal modules label with): a detection's label
    /// must be one of them.
    #[default]
    RawName,
    /// mpcat40 categories (`unknown` and `void` are no class); a label is a category or a raw
    /// name of the table, which is mapped to its object's category.
    Category,
}

impl ClassVocabulary {
    /// The class of an object with this raw name and category (`None`: no class).
    pub fn class_of(self, raw: &str, category: &str) -> Option<String> {
        match self {
            ClassVocabulary::RawName => Some(normalize_label(raw)),
            ClassVocabulary::Category => {
                Some(normalize_label(category)).filter(|c| !c.is_empty() && c != "unknown" && c != "void")
            }
        }
    }
}

/// The evaluated classes of a scan and the class of each object-table entry.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassTable {
    names: Vec<String>,
    object_class: Vec<Option<u32>>,
    raw_to_class: BTreeMap<String, u32>,
}

impl ClassTable {
    /// The classes of `table`'s solid objects (openings never reach the sensor), sorted by
    /// normalised name; class ids start at 1.
    pub fn from_objects(table: &ObjectTable, vocabulary: ClassVocabulary) -> Self {
        Self::from_objects_with(table, |raw, category| vocabulary.class_of(raw, category))
    }

    /// The classes `name_of(raw name, category)` gives `table`'s solid objects (`None`: no
    /// class), sorted by name; class ids start at 1. A detector vocabulary's GT comes from a
    /// mapping of raw names into it (the detector models' `synth_labels.tsv`, say).
    pub fn from_objects_with(table: &ObjectTable, name_of: impl Fn(&str, &str) -> Option<String>) -> Self {
        let names = Self::names_of(std::slice::from_ref(table), &name_of);
        Self::from_objects_in(table, names, name_of)
    }

    /// The sorted, unique class names `name_of` gives the solid objects of `tables`: one class
    /// list for several scans, so a class has one id in all of them.
    pub fn names_of(tables: &[ObjectTable], name_of: &impl Fn(&str, &str) -> Option<String>) -> Vec<String> {
        let mut names: Vec<String> = tables
            .iter()
            .flat_map(|t| t.objects())
            .filter(|o| !is_open_class(&o.raw_name))
            .filter_map(|o| name_of(&o.raw_name, &o.category))
            .collect();
        names.sort();
        names.dedup();
        names
    }

    /// [`ClassTable::from_objects_with`] with a given class list (see [`ClassTable::names_of`]);
    /// an object whose name is not in `names` has no class.
    pub fn from_objects_in(
        table: &ObjectTable,
        mut names: Vec<String>,
        name_of: impl Fn(&str, &str) -> Option<String>,
    ) -> Self {
        let solid = |raw: &str| !is_open_class(raw);
        names.sort();
        names.dedup();
        let id_of = |name: &str| names.binary_search_by(|n| n.as_str().cmp(name)).ok().map(|i| i as u32 + 1);
        let object_class = table
            .objects()
            .iter()
            .map(|o| if solid(&o.raw_name) { name_of(&o.raw_name, &o.category).and_then(|n| id_of(&n)) } else { None })
            .collect();
        let mut raw_to_class = BTreeMap::new();
        for o in table.objects() {
            if let Some(c) = name_of(&o.raw_name, &o.category).and_then(|n| id_of(&n)) {
                raw_to_class.entry(normalize_label(&o.raw_name)).or_insert(c);
            }
        }
        Self { names, object_class, raw_to_class }
    }

    /// The class table for perception-eval's ground truth (`id` from 1, in name order).
    pub fn entries(&self) -> Vec<ClassEntry> {
        self.names.iter().enumerate().map(|(i, n)| ClassEntry { id: i as u32 + 1, name: n.clone() }).collect()
    }

    /// The class id of object-table entry `index`, if it has one.
    pub fn class_of_object(&self, index: u32) -> Option<u32> {
        self.object_class.get(index as usize).copied().flatten()
    }

    /// The class name a detection label maps to: the label itself (normalised) when it is a
    /// class, else (categories) the class of the raw name it is.
    pub fn class_of_label(&self, label: &str) -> Option<&str> {
        let l = normalize_label(label);
        let id = match self.names.binary_search(&l) {
            Ok(i) => i as u32 + 1,
            Err(_) => *self.raw_to_class.get(&l)?,
        };
        self.names.get(id as usize - 1).map(String::as_str)
    }
}

/// One GT scene and which object each GT instance is.
#[derive(Debug, Clone, PartialEq)]
pub struct GtViewpoint {
    /// The scene for perception-eval (with points).
    pub scene: GtScene,
    /// Per GT instance, ascending GT id: `(gt id, object-table index, points)`.
    pub instances: Vec<(u32, u32, usize)>,
}

/// The GT scene of a fused point set: objects with a class get `1000 * class + k` (`k` the
/// object's rank among the scene's objects, from 1), everything else is void (0).
pub fn gt_scene(scene_id: &str, fused: &FusedPoints, classes: &ClassTable) -> Result<GtViewpoint, SensorError> {
    let object_of = |id: i32| u32::try_from(id).ok().filter(|i| *i < fused.object_count);
    let mut present: BTreeMap<u32, usize> = BTreeMap::new();
    for &id in &fused.instance {
        if let Some(o) = object_of(id).filter(|o| classes.class_of_object(*o).is_some()) {
            *present.entry(o).or_insert(0) += 1;
        }
    }
    if present.len() > MAX_RANK {
        let n = present.len();
        return Err(SensorError::Data(format!("scene `{scene_id}`: {n} objects, at most {MAX_RANK} per GT scene")));
    }
    let gt_id: BTreeMap<u32, u32> = present
        .keys()
        .enumerate()
        .filter_map(|(k, &o)| Some((o, 1000 * classes.class_of_object(o)? + k as u32 + 1)))
        .collect();
    let instance_ids = fused.instance.iter().map(|&id| object_of(id).and_then(|o| gt_id.get(&o)).map_or(0, |g| *g));
    let mut instances: Vec<(u32, u32, usize)> =
        present.iter().filter_map(|(o, &n)| Some((*gt_id.get(o)?, *o, n))).collect();
    instances.sort_unstable();
    let scene = GtScene {
        scene_id: scene_id.to_string(),
        num_points: fused.points.len(),
        instance_ids: instance_ids.collect(),
        points: Some(fused.points.clone()),
    };
    Ok(GtViewpoint { scene, instances })
}

/// A scene's predictions and the labels that have no class.
#[derive(Debug, Clone, PartialEq)]
pub struct ConvertedPredictions {
    /// The predictions (detections with a class, in detection order).
    pub scene: PredScene,
    /// Detections left out because their label has no class, by label.
    pub unmapped: BTreeMap<String, usize>,
}

/// Predictions for `gt` from `detections`: axis-aligned boxes of the oriented boxes, scores,
/// labels mapped by `classes`, and masks from boxes (see the module docs).
pub fn predictions_from_detections(
    detections: &[Detection],
    gt: &GtScene,
    classes: &ClassTable,
) -> ConvertedPredictions {
    let points = gt.points.as_deref().unwrap_or(&[]);
    let mut unmapped = BTreeMap::new();
    let mut instances = Vec::new();
    for d in detections {
        let Some(label) = classes.class_of_label(&d.label) else {
            *unmapped.entry(d.label.clone()).or_insert(0) += 1;
            continue;
        };
        let b = d.bbox.aabb();
        instances.push(PredInstance {
            label: label.to_string(),
            score: f64::from(d.score),
            bbox: [b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z],
            mask: Some(mask_from_box(&d.bbox, points, MASK_MARGIN_M)),
        });
    }
    ConvertedPredictions { scene: PredScene { scene_id: gt.scene_id.clone(), instances }, unmapped }
}

/// Indices of `points` inside `bbox` grown by `margin_m` on every side, ascending.
pub fn mask_from_box(bbox: &OrientedBox, points: &[[f64; 3]], margin_m: f64) -> Vec<u32> {
    let inverse = bbox.rotation.inverse();
    let h = bbox.half_size().add_scalar(margin_m);
    // Reject by the grown axis-aligned hull first: most points of a scene are far away.
    let hull = bbox.aabb();
    let (lo, hi) = (hull.min.coords.add_scalar(-margin_m), hull.max.coords.add_scalar(margin_m));
    (0..points.len())
        .filter(|&i| {
            let p = nalgebra::Point3::from(points[i]);
            (0..3).all(|a| p[a] >= lo[a] && p[a] <= hi[a]) && {
                let local = inverse * (p - bbox.center);
                (0..3).all(|a| local[a].abs() <= h[a])
            }
        })
        .map(|i| i as u32)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Sensor, SensorConfig, SensorScene};
    use vlnbound_synth::{SynthConfig, World};

    fn house_turn() -> (ObjectTable, Turn) {
        let world = World::generate(&SynthConfig { seed: 7, houses: 1, ..SynthConfig::default() }).unwrap();
        let house = &world.houses()[0];
        let scene = SensorScene::from_synth_house(house).unwrap();
        let config = SensorConfig { width: 64, height: 48, frames_per_turn: 12, ..SensorConfig::default() };
        let vp = &house.viewpoints()[0];
        let turn = Sensor::new(config).unwrap().render_turn(&scene, house.scan(), &vp.id, &vp.position_in_world);
        (house.objects().clone(), turn.unwrap())
    }

    #[test]
    fn voxels_merge_to_the_majority_instance() {
        let fused = FusedPoints {
            points: vec![[0.001, 0.0, 0.0], [0.002, 0.0, 0.0], [0.003, 0.0, 0.0], [0.5, 0.0, 0.0]],
            instance: vec![4, 2, 2, 9],
            object_count: 10,
        };
        let merged = voxel_merge(&fused, 0.02);
        assert_eq!(merged.instance, [2, 9]);
        assert!((merged.points[0][0] - 0.0025).abs() < 1e-12);
        let tie = voxel_merge(&FusedPoints { instance: vec![4, 2, 4, 2], ..fused }, 1.0);
        assert_eq!(tie.instance, [2]);
    }

    #[test]
    fn ideal_boxes_mask_their_own_points_and_ids_encode_class_and_rank() {
        let (table, turn) = house_turn();
        let raw = fuse_turn(&turn, None).unwrap();
        let fused = fuse_turn(&turn, Some(DEFAULT_VOXEL_M)).unwrap();
        assert!(!fused.points.is_empty() && fused.points.len() <= raw.points.len());
        let classes = ClassTable::from_objects(&table, ClassVocabulary::RawName);
        let gt = gt_scene("vp", &fused, &classes).unwrap();
        assert!(!gt.instances.is_empty());
        let mut ranks: Vec<u32> = gt.instances.iter().map(|(id, _, _)| id % 1000).collect();
        ranks.sort_unstable();
        assert_eq!(ranks, (1..=gt.instances.len() as u32).collect::<Vec<_>>());
        for &(id, object, n) in &gt.instances {
            assert_eq!(id / 1000, classes.class_of_object(object).unwrap());
            let o = &table.objects()[object as usize];
            let mask = mask_from_box(&o.bbox, gt.scene.points.as_deref().unwrap(), MASK_MARGIN_M);
            let own = mask.iter().filter(|&&i| gt.scene.instance_ids[i as usize] == id).count();
            assert_eq!(own, n, "object {object} ({}): every point of it lies in its box", o.raw_name);
        }
        let ideal: Vec<Detection> = table.objects().iter().map(Detection::ideal).collect();
        let preds = predictions_from_detections(&ideal, &gt.scene, &classes);
        // Only openings have no class under raw names.
        assert!(preds.unmapped.keys().all(|l| is_open_class(l)), "{:?}", preds.unmapped);
        assert_eq!(preds.scene.instances.len() + preds.unmapped.values().sum::<usize>(), ideal.len());
    }

    #[test]
    fn categories_map_raw_labels() {
        let (table, _) = house_turn();
        let classes = ClassTable::from_objects(&table, ClassVocabulary::Category);
        let o = table.objects().iter().find(|o| !is_open_class(&o.raw_name) && o.category != "unknown").unwrap();
        assert_eq!(classes.class_of_label(&o.raw_name), Some(normalize_label(&o.category).as_str()));
        assert_eq!(classes.class_of_label("no such thing"), None);
    }
}
