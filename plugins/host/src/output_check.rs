//! Every perception output is checked on the host side before anything uses it: a plugin's bad
//! data fails the episode with the plugin's name and the reason, instead of reaching the agent
//! (ARCHITECTURE.md: a bad plugin never takes the run down, nor corrupts it silently).

use vlnbound_plugin_sdk::core::{Observation, PerceptionInput};

/// Farthest a detection may reach from the camera, metres: beyond any house a viewpoint sees
/// and any sensor's range (the ray-cast sensor stops at 10 m, REVERIE's objects at 3 m).
pub const MAX_DETECTION_RANGE_M: f64 = 50.0;

/// The first problem of `obs` for `input`: a box that is not finite, has a negative size or an
/// improper rotation, or reaches beyond [`MAX_DETECTION_RANGE_M`]; a score or achieved IoU
/// outside [0, 1]; an `object_id` that is not one of the viewpoint's ideal objects (the field
/// names ground-truth objects, which a module only knows through its input).
pub fn check_observation(input: &PerceptionInput, obs: &Observation) -> Result<(), String> {
    for (j, d) in obs.detections.iter().enumerate() {
        let at = || format!("detection #{j} ({})", d.label);
        d.bbox.validate().map_err(|e| format!("{}: {e}", at()))?;
        if !(d.score.is_finite() && (0.0..=1.0).contains(&d.score)) {
            return Err(format!("{}: score {} outside [0, 1]", at(), d.score));
        }
        if let Some(iou) = d.achieved_iou.filter(|v| !(v.is_finite() && (0.0..=1.0).contains(v))) {
            return Err(format!("{}: achieved IoU {iou} outside [0, 1]", at()));
        }
        if let Some(id) = d.object_id.as_deref().filter(|id| !input.ideal.iter().any(|o| o.id == *id)) {
            return Err(format!(
                "{}: object id `{id}` is not one of viewpoint {}'s objects (object ids name ground-truth objects)",
                at(),
                input.viewpoint
            ));
        }
        let reach = d.bbox.corners().iter().map(|c| (c - input.position_in_world).norm()).fold(0.0, f64::max);
        if reach > MAX_DETECTION_RANGE_M {
            return Err(format!(
                "{}: box reaches {reach:.1} m from the camera (at most {MAX_DETECTION_RANGE_M} m)",
                at()
            ));
        }
    }
    Ok(())
}
