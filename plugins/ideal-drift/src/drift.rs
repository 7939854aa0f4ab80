//! The `ideal-drift` perception module: every ideal box translated to a target IoU.

use nalgebra::Vector3;
use vlnbound_plugin_sdk::core::{
    Detection, EpisodeContext, ModuleError, Observation, OrientedBox, Perception, PerceptionInput,
};
use vlnbound_plugin_sdk::{Manifest, PluginInfo};

use crate::calibrate::calibrate;
use crate::params::{DriftAxes, DriftParams};
use crate::signs::drift_signs;

/// A drifted box and the IoU it achieves against the ideal one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriftedBox {
    /// The translated box (same size and rotation).
    pub bbox: OrientedBox,
    /// World-frame translation applied, metres.
    pub delta_in_world: Vector3<f64>,
    /// Closed-form IoU against the ideal box; `None` when undefined (zero-volume or
    /// non-finite box), in which case the box is left where it is.
    pub achieved_iou: Option<f64>,
}

/// Translates `ideal` along the sign vector `signs` (`{-1, +1}^3`, world or box axes) so that
/// the IoU with `ideal` is `target_iou`.
///
/// With world axes the translation is `t * signs`; with box axes `t * R signs`. At
/// `target_iou = 1` the box is returned bit-identical to `ideal` (IoU 1, no translation). A box
/// of zero volume (or with a non-finite coordinate) has no defined IoU: it is returned unmoved
/// with `achieved_iou = None` (the calibrated drift goes to 0 as a side shrinks to 0 anyway).
pub fn drift_box(ideal: &OrientedBox, signs: &Vector3<f64>, axes: DriftAxes, target_iou: f64) -> DriftedBox {
    let unmoved = DriftedBox { bbox: *ideal, delta_in_world: Vector3::zeros(), achieved_iou: None };
    let placed = ideal.center.iter().chain(ideal.rotation.matrix().iter()).all(|v| v.is_finite());
    if !placed {
        return unmoved;
    }
    let r = ideal.rotation.matrix();
    let (dir_in_world, dir_in_box) = match axes {
        DriftAxes::World => (*signs, r.transpose() * signs),
        DriftAxes::Box => (r * signs, *signs),
    };
    match calibrate(&ideal.size, &dir_in_box, target_iou) {
        // No drift (phi = 1) leaves the box as it is, bit for bit: adding a zero translation
        // would turn a centre coordinate of -0.0 into 0.0, and phi = 1 must be the ideal
        // observation exactly.
        Some(c) if c.t == 0.0 => DriftedBox { achieved_iou: Some(c.achieved_iou), ..unmoved },
        Some(c) => {
            let delta_in_world = dir_in_world * c.t;
            DriftedBox { bbox: ideal.translated(&delta_in_world), delta_in_world, achieved_iou: Some(c.achieved_iou) }
        }
        None => unmoved,
    }
}

/// Ideal perception with box drift (the paper's fast-navigator probe).
///
/// Input: whatever objects arrive in [`PerceptionInput::ideal`] (the harness may feed the
/// objects kept by `ideal-masking`); output: one detection per object in the same order, in
/// the `matterport-raw` vocabulary, with the drifted box and `achieved_iou`.
#[derive(Debug, Clone)]
pub struct IdealDrift {
    params: DriftParams,
    episode_seed: u64,
}

impl IdealDrift {
    /// A module with checked parameters.
    pub fn new(params: DriftParams) -> Result<Self, ModuleError> {
        params.validate()?;
        Ok(Self { params, episode_seed: 0 })
    }

    /// The parameters.
    pub fn params(&self) -> &DriftParams {
        &self.params
    }

    /// The drift of one object of `scan`, as this module applies it.
    pub fn drift_object(&self, scan: &str, object_id: &str, ideal: &OrientedBox) -> DriftedBox {
        let signs = drift_signs(scan, object_id, self.params.seed, self.episode_seed);
        drift_box(ideal, &signs, self.params.axes, self.params.target_iou)
    }
}

impl Perception for IdealDrift {
    fn reset(&mut self, ctx: &EpisodeContext) -> Result<(), ModuleError> {
        self.episode_seed = ctx.seed;
        Ok(())
    }

    fn observe(&mut self, input: &PerceptionInput) -> Result<Observation, ModuleError> {
        let detections = input
            .ideal
            .iter()
            .map(|o| {
                let drifted = self.drift_object(&input.scan, &o.id, &o.bbox);
                Detection { bbox: drifted.bbox, achieved_iou: drifted.achieved_iou, ..Detection::ideal(o) }
            })
            .collect();
        Ok(Observation { vocabulary: "matterport-raw".into(), detections })
    }
}

impl PluginInfo for IdealDrift {
    fn manifest() -> Manifest {
        crate::params::manifest()
    }

    fn from_params(params: &serde_json::Value) -> Result<Self, ModuleError> {
        Self::new(DriftParams::from_table(params)?)
    }
}
