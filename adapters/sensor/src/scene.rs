//! The scene a sensor sees: solid oriented boxes with instance ids, classes and albedos, plus
//! horizontal floor and ceiling planes.
//!
//! Instance ids: `0..object_count` are indices into the scan's object table; ids from
//! `object_count` on are structural (walls, floors, ceilings, extra occluders); [`NO_RETURN`]
//! (`-1`) marks a pixel without a return.

use std::collections::BTreeSet;

use vlnbound_core::{ObjectTable, OrientedBox};
use vlnbound_synth::House;

use crate::SensorError;
use crate::color::albedo;

/// Instance (and class) id of a pixel without a return.
pub const NO_RETURN: i32 = -1;

/// Object names that are openings rather than solids: a doorway's box fills the opening, so it
/// is never hit and the sensor sees through it into the next room (as `House::cast_ray` does).
pub const OPEN_CLASSES: [&str; 6] = ["door", "doorway", "door frame", "doorframe", "arch", "sliding door"];

/// One level of a building: a floor plane and a ceiling plane above it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Level {
    /// Height of the floor, metres (world z).
    pub floor_z_m: f64,
    /// Height of the ceiling, metres (world z); above the floor.
    pub ceiling_z_m: f64,
}

/// What an instance id stands for.
#[derive(Debug, Clone, PartialEq)]
pub struct Instance {
    /// Index into the scene's class names.
    pub class_id: u32,
    /// The object-table index, for objects; `None` for structure.
    pub object_index: Option<u32>,
    /// Linear albedo in `[0, 1]` per channel.
    pub albedo: [f32; 3],
}

/// One solid box of the scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Solid {
    /// The box, world frame.
    pub bbox: OrientedBox,
    /// Its instance id (see the module docs).
    pub instance: u32,
}

/// An infinite horizontal plane (a floor or a ceiling).
///
/// A ray going up hits the lowest plane above the camera (a ceiling, or on stairs the next
/// level's floor seen from below); a ray going down hits the highest *floor* at least
/// [`MIN_CAMERA_HEIGHT_M`] below the camera. So a camera on a staircase, between levels, sees the
/// floor of the level below (scans have no stair geometry) and never a ceiling under its feet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HorizontalPlane {
    /// Height, metres (world z).
    pub z_m: f64,
    /// Its instance id.
    pub instance: u32,
    /// Whether it is a floor (seen from above); else a ceiling.
    pub is_floor: bool,
}

/// No camera stands closer than this above the floor it sees, metres (Matterport cameras stand
/// 1.2-1.6 m up).
pub const MIN_CAMERA_HEIGHT_M: f64 = 0.9;

/// Solid geometry for the ray caster. Build with [`SensorScene::from_synth_house`] or
/// [`SensorScene::from_object_table`], optionally [`SensorScene::with_structure`].
#[derive(Debug, Clone, PartialEq)]
pub struct SensorScene {
    scan: String,
    object_count: u32,
    class_names: Vec<String>,
    instances: Vec<Instance>,
    solids: Vec<Solid>,
    planes: Vec<HorizontalPlane>,
}

/// Collects instances before the class list is known (class ids are indices into the sorted names).
struct Draft {
    scan: String,
    object_count: u32,
    entries: Vec<(String, Option<u32>, String)>,
    solids: Vec<Solid>,
    planes: Vec<HorizontalPlane>,
}

impl Draft {
    fn new(scan: &str, object_count: usize) -> Result<Self, SensorError> {
        let object_count = u32::try_from(object_count)
            .ok()
            .filter(|n| *n < i32::MAX as u32 / 2)
            .ok_or_else(|| SensorError::Scene(format!("scan `{scan}`: too many objects ({object_count})")))?;
        // Object instances first, so that instance id == object-table index.
        let entries = Vec::new();
        Ok(Self { scan: scan.to_string(), object_count, entries, solids: Vec::new(), planes: Vec::new() })
    }

    fn object(&mut self, index: u32, class: &str) {
        self.entries.push((class.to_string(), Some(index), index.to_string()));
    }

    fn structure(&mut self, class: &str) -> u32 {
        let id = self.entries.len() as u32;
        self.entries.push((class.to_string(), None, format!("s{id}")));
        id
    }

    fn solid(&mut self, bbox: OrientedBox, instance: u32) -> Result<(), SensorError> {
        bbox.validate().map_err(|e| SensorError::Scene(format!("scan `{}`, instance {instance}: {e}", self.scan)))?;
        self.solids.push(Solid { bbox, instance });
        Ok(())
    }

    fn levels(&mut self, levels: &[Level]) -> Result<(), SensorError> {
        for (k, l) in levels.iter().enumerate() {
            if !(l.floor_z_m.is_finite() && l.ceiling_z_m.is_finite() && l.ceiling_z_m > l.floor_z_m) {
                return Err(SensorError::Scene(format!(
                    "scan `{}`: level {k} {l:?} is not a floor below a ceiling",
                    self.scan
                )));
            }
            let floor = self.structure("floor");
            self.planes.push(HorizontalPlane { z_m: l.floor_z_m, instance: floor, is_floor: true });
            let ceiling = self.structure("ceiling");
            self.planes.push(HorizontalPlane { z_m: l.ceiling_z_m, instance: ceiling, is_floor: false });
        }
        Ok(())
    }

    fn finish(self) -> SensorScene {
        let names: BTreeSet<&str> = self.entries.iter().map(|(c, _, _)| c.as_str()).collect();
        let class_names: Vec<String> = names.into_iter().map(str::to_string).collect();
        let instances = self
            .entries
            .iter()
            .map(|(class, object_index, key)| Instance {
                class_id: class_names.binary_search(class).map_or(0, |i| i as u32),
                object_index: *object_index,
                albedo: albedo(class, key),
            })
            .collect();
        SensorScene {
            scan: self.scan,
            object_count: self.object_count,
            class_names,
            instances,
            solids: self.solids,
            planes: self.planes,
        }
    }
}

/// Whether an object of this raw name is an opening (never a solid).
pub fn is_open_class(raw_name: &str) -> bool {
    OPEN_CLASSES.contains(&raw_name.trim().to_lowercase().as_str())
}

impl SensorScene {
    /// The scene of a synthetic house: its wall slabs (door openings are gaps), every object
    /// but the doors (open, never hit, as in `House::cast_ray`), its floor and ceiling.
    pub fn from_synth_house(house: &House) -> Result<Self, SensorError> {
        let table = house.objects();
        let mut draft = Draft::new(house.scan(), table.objects().len())?;
        for (i, o) in table.objects().iter().enumerate() {
            draft.object(i as u32, &o.raw_name);
        }
        for (i, o) in table.objects().iter().enumerate() {
            if !is_open_class(&o.raw_name) {
                draft.solid(o.bbox, i as u32)?;
            }
        }
        for wall in &house.geometry().walls {
            let id = draft.structure("wall");
            draft.solid(*wall, id)?;
        }
        let g = house.geometry();
        draft.levels(&[Level { floor_z_m: g.floor_z_m, ceiling_z_m: g.ceiling_z_m }])?;
        Ok(draft.finish())
    }

    /// The scene of an object table with real boxes (e.g. the annotated scan 5q7pvUzZiYa) and
    /// one floor/ceiling pair per level. Openings ([`OPEN_CLASSES`]) are not solids.
    ///
    /// An object table holds no walls (REVERIE lists none), so without
    /// [`SensorScene::with_structure`] the sensor sees through walls into other rooms, limited only
    /// by `range_m`; see [`crate::real::vla3d_structure`] for the scan's annotated wall boxes.
    pub fn from_object_table(table: &ObjectTable, levels: &[Level]) -> Result<Self, SensorError> {
        let mut draft = Draft::new(table.scan(), table.objects().len())?;
        for (i, o) in table.objects().iter().enumerate() {
            draft.object(i as u32, &o.raw_name);
        }
        for (i, o) in table.objects().iter().enumerate() {
            if !is_open_class(&o.raw_name) {
                draft.solid(o.bbox, i as u32)?;
            }
        }
        draft.levels(levels)?;
        Ok(draft.finish())
    }

    /// Adds structural solids (walls, columns, ...): each box becomes its own structural instance
    /// of class `class`. Class ids are renumbered (names stay sorted); object ids do not change.
    pub fn with_structure<'a>(
        self,
        boxes: impl IntoIterator<Item = (OrientedBox, &'a str)>,
    ) -> Result<Self, SensorError> {
        let mut draft = Draft {
            scan: self.scan,
            object_count: self.object_count,
            entries: Vec::new(),
            solids: self.solids,
            planes: self.planes,
        };
        for inst in &self.instances {
            let class = self.class_names.get(inst.class_id as usize).cloned().unwrap_or_default();
            let key = match inst.object_index {
                Some(i) => i.to_string(),
                None => format!("s{}", draft.entries.len()),
            };
            draft.entries.push((class, inst.object_index, key));
        }
        for (bbox, class) in boxes {
            let id = draft.structure(class);
            draft.solid(bbox, id)?;
        }
        Ok(draft.finish())
    }

    /// The scan id.
    pub fn scan(&self) -> &str {
        &self.scan
    }
    /// Number of object-table entries (instance ids below it are object indices).
    pub fn object_count(&self) -> u32 {
        self.object_count
    }
    /// Class names, sorted; class ids index into it.
    pub fn class_names(&self) -> &[String] {
        &self.class_names
    }
    /// Instances by id.
    pub fn instances(&self) -> &[Instance] {
        &self.instances
    }
    /// The solid boxes.
    pub fn solids(&self) -> &[Solid] {
        &self.solids
    }
    /// The floor and ceiling planes.
    pub fn planes(&self) -> &[HorizontalPlane] {
        &self.planes
    }
}
