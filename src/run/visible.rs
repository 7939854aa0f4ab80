//! Sensor-visible ideal observations (`dataset.ideal = "sensor"`): a viewpoint's ideal objects
//! are those its `[sensor]` turn actually sees (at least `min_pixels` instance pixels over the
//! turn), as ideal perception in a simulator is defined, instead of the object table's radius
//! rule. The masking and drift plugins then degrade the same set a detector is measured on.
//!
//! Openings (doors, doorways, arches) are gaps the ray-cast sensor cannot hit: they keep the
//! table's visibility, so the Through skill still has its doors.

use std::collections::BTreeMap;
use std::sync::Arc;

use vlnbound_agent::Scene;
use vlnbound_core::{Frames, ObjectTable, SceneObject};
use vlnbound_sensor::{Sensor, SensorConfig, is_open_class, visible_objects};

use super::ExperimentEpisodes;
use super::frames::{SensorFrames, scene_of};
use crate::HarnessError;

/// How the sensor-visible sets compare with the table's, over all viewpoints of a run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VisibleComparison {
    /// Viewpoints rendered.
    pub viewpoints: usize,
    /// (viewpoint, object) pairs in the table's sets.
    pub table_pairs: usize,
    /// (viewpoint, object) pairs in the sensor's sets.
    pub sensor_pairs: usize,
    /// Pairs in both.
    pub common_pairs: usize,
    /// Camera-to-box distances (metres) of the table's pairs, sorted.
    pub table_distances_m: Vec<f64>,
    /// Camera-to-box distances (metres) of the sensor's pairs, sorted.
    pub sensor_distances_m: Vec<f64>,
}

impl ExperimentEpisodes {
    /// Replaces every scene's ideal observations with the sensor-visible ones; returns how the
    /// two compare. With `frames` (the run's frame source, same sensor settings), every turn
    /// rendered here is kept there too, so detector arms do not render it again.
    pub fn with_sensor_visible(
        mut self,
        config: &SensorConfig,
        min_pixels: u64,
        frames: Option<&SensorFrames>,
    ) -> Result<(Self, VisibleComparison), HarnessError> {
        let sensor = Sensor::new(config.clone()).map_err(|e| HarnessError::Other(format!("sensor: {e}")))?;
        let mut cmp = VisibleComparison::default();
        let mut scenes = BTreeMap::new();
        for (scan, scene) in &self.scenes {
            let rebuilt = sensor_visible_scene(&sensor, &self, scan, scene, min_pixels, frames, &mut cmp)?;
            scenes.insert(scan.clone(), Arc::new(rebuilt));
        }
        self.scenes = scenes;
        cmp.table_distances_m.sort_by(f64::total_cmp);
        cmp.sensor_distances_m.sort_by(f64::total_cmp);
        Ok((self, cmp))
    }
}

fn sensor_visible_scene(
    sensor: &Sensor,
    episodes: &ExperimentEpisodes,
    scan: &str,
    scene: &Scene,
    min_pixels: u64,
    frames: Option<&SensorFrames>,
    cmp: &mut VisibleComparison,
) -> Result<Scene, HarnessError> {
    let who = "`dataset.ideal = \"sensor\"`";
    let solids = scene_of(&episodes.geometry, scan, who)?;
    let table = scene.objects();
    if solids.object_count() as usize != table.objects().len() {
        return Err(HarnessError::Other(format!(
            "scan `{scan}`: the sensor's scene has {} objects, the object table {}: they must be the same table",
            solids.object_count(),
            table.objects().len()
        )));
    }
    let graph = scene.graph();
    let mut seen_by: Vec<Vec<String>> = vec![Vec::new(); table.objects().len()];
    for node in 0..graph.len() as u32 {
        let (vp, camera) = (graph.id(node), graph.position(node));
        let turn = sensor.render_turn(&solids, scan, vp, &camera).map_err(|e| HarnessError::Other(e.to_string()))?;
        let mut seen: Vec<u32> = visible_objects(&turn, min_pixels);
        let listed = table.visible_indices(vp);
        // Openings cannot be hit by a ray: they keep the table's visibility.
        seen.retain(|&i| !is_open_class(&table.objects()[i as usize].raw_name));
        seen.extend(listed.iter().copied().filter(|&i| is_open_class(&table.objects()[i as usize].raw_name)));
        seen.sort_unstable();
        seen.dedup();
        cmp.viewpoints += 1;
        cmp.table_pairs += listed.len();
        cmp.sensor_pairs += seen.len();
        cmp.common_pairs += seen.iter().filter(|i| listed.contains(i)).count();
        let distance = |i: &u32| table.objects()[*i as usize].bbox.distance_to(&camera);
        cmp.table_distances_m.extend(listed.iter().map(distance));
        cmp.sensor_distances_m.extend(seen.iter().map(distance));
        for i in seen {
            seen_by[i as usize].push(vp.to_string());
        }
        if let Some(f) = frames {
            f.seed(scan, vp, Frames::new(turn.frames));
        }
    }
    let objects: Vec<SceneObject> = table
        .objects()
        .iter()
        .zip(seen_by)
        .map(|(o, mut vps)| {
            vps.sort();
            SceneObject { visible_from: vps, ..o.clone() }
        })
        .collect();
    let rebuilt = Scene::new(graph.clone(), ObjectTable::new(scan, objects))
        .map_err(|e| HarnessError::Other(format!("scan `{scan}`: {e}")))?;
    Ok(rebuilt.with_ideal_vocabulary(scene.ideal_vocabulary()))
}
