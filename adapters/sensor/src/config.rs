//! The sensor's settings: a flat serde struct with defaults and a `validate()` that names the
//! rejected field.

use serde::{Deserialize, Serialize};

use crate::SensorError;

/// Largest image side accepted, pixels (keeps a turn's buffers well below a gigabyte).
pub const MAX_IMAGE_SIDE_PX: u32 = 4096;
/// Most frames one turn may have.
pub const MAX_FRAMES_PER_TURN: u32 = 360;

/// How the ray-cast RGB-D sensor renders a viewpoint.
///
/// Defaults: 160 x 120 pixels, HFOV 90 degrees (so `fx = width / 2`), 40 frames per turn (9 degree
/// heading steps) at elevation 0, range 10 m, noise off. 160 x 120 gives 19,200 rays per frame,
/// about the 20k points a point-cloud detector samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorConfig {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Horizontal field of view, degrees, in `(0, 180)`. Pixels are square.
    pub hfov_deg: f64,
    /// Frames over a full turn (heading step `360 / frames_per_turn` degrees, starting at heading 0).
    pub frames_per_turn: u32,
    /// Camera elevations, degrees (up positive), each in `(-90, 90)`; one full turn per elevation.
    pub elevations_deg: Vec<f64>,
    /// Returns farther than this along the ray are dropped (depth 0), metres.
    pub range_m: f64,
    /// The depth noise model.
    pub noise: DepthNoise,
    /// Seed of the noise streams (mixed with scan, viewpoint and frame index).
    pub seed: u64,
}

impl Default for SensorConfig {
    fn default() -> Self {
        Self {
            width: 160,
            height: 120,
            hfov_deg: 90.0,
            frames_per_turn: 40,
            elevations_deg: vec![0.0],
            range_m: 10.0,
            noise: DepthNoise::Off,
            seed: 0,
        }
    }
}

/// Depth noise: none, or a Redwood/Kinect-style model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "kebab-case")]
pub enum DepthNoise {
    /// Exact depth.
    Off,
    /// Disparity-quantised noise, pixel jitter, grazing-angle and depth-edge dropout.
    Redwood(RedwoodNoise),
}

/// The Redwood depth model (Choi et al. 2015, as in habitat-sim's `RedwoodDepthNoiseModel`,
/// without its per-cell undistortion table) plus dropout.
///
/// Per pixel: the clean depth is read at a position jittered by `N(0, jitter_px)` pixels; its
/// disparity `baseline_focal / d` gets `N(0, 1) * disparity_sigma * multiplier` and is rounded to
/// `1 / quantisation_steps`; depth is `baseline_focal / disparity`. The error therefore grows
/// about with `d^2` (quantisation step about `d^2 / (baseline_focal * quantisation_steps)`: 2 cm
/// at 2 m, 9 cm at 5 m). Returns are dropped with probability `grazing_dropout * (1 - cos /
/// grazing_cos)` where the cosine between surface normal and ray is below `grazing_cos`, and
/// with probability `edge_dropout` next to a depth jump larger than `edge_jump_m`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RedwoodNoise {
    /// Standard deviation of the pixel jitter, pixels.
    pub jitter_px: f64,
    /// Disparity constant (baseline times focal length, in the model's units), metres.
    pub baseline_focal: f64,
    /// Standard deviation of the disparity noise (before `multiplier`).
    pub disparity_sigma: f64,
    /// Scales the disparity noise (habitat's `noise_multiplier`).
    pub multiplier: f64,
    /// Disparity is rounded to `1 / quantisation_steps`.
    pub quantisation_steps: f64,
    /// Below this cosine of the incidence angle returns start to drop out, in `[0, 1]`.
    pub grazing_cos: f64,
    /// Dropout probability at a fully grazing ray (cosine 0), in `[0, 1]`.
    pub grazing_dropout: f64,
    /// A 4-neighbour whose clean depth differs by more than this marks a depth edge, metres.
    pub edge_jump_m: f64,
    /// Dropout probability on a depth edge, in `[0, 1]`.
    pub edge_dropout: f64,
}

impl Default for RedwoodNoise {
    fn default() -> Self {
        Self {
            jitter_px: 0.25,
            baseline_focal: 35.130,
            disparity_sigma: 0.027778,
            multiplier: 1.0,
            quantisation_steps: 8.0,
            grazing_cos: 0.15,
            grazing_dropout: 1.0,
            edge_jump_m: 0.15,
            edge_dropout: 0.5,
        }
    }
}

fn finite(field: &'static str, v: f64) -> Result<f64, SensorError> {
    if v.is_finite() { Ok(v) } else { Err(SensorError::config(field, format!("is {v}, must be finite"))) }
}

fn in_range(field: &'static str, v: f64, lo: f64, hi: f64) -> Result<(), SensorError> {
    if (lo..=hi).contains(&finite(field, v)?) {
        Ok(())
    } else {
        Err(SensorError::config(field, format!("is {v}, must be in [{lo}, {hi}]")))
    }
}

impl SensorConfig {
    /// Checks every setting; the error names the first field at fault.
    pub fn validate(&self) -> Result<(), SensorError> {
        for (field, v) in [("width", self.width), ("height", self.height)] {
            if v == 0 || v > MAX_IMAGE_SIDE_PX {
                return Err(SensorError::config(field, format!("is {v}, must be 1..={MAX_IMAGE_SIDE_PX}")));
            }
        }
        let hfov = finite("hfov_deg", self.hfov_deg)?;
        if hfov <= 0.0 || hfov >= 180.0 {
            return Err(SensorError::config("hfov_deg", format!("is {hfov}, must be in (0, 180)")));
        }
        if self.frames_per_turn == 0 || self.frames_per_turn > MAX_FRAMES_PER_TURN {
            return Err(SensorError::config(
                "frames_per_turn",
                format!("is {}, must be 1..={MAX_FRAMES_PER_TURN}", self.frames_per_turn),
            ));
        }
        if self.elevations_deg.is_empty() {
            return Err(SensorError::config("elevations_deg", "is empty, must list at least one elevation"));
        }
        for &e in &self.elevations_deg {
            if finite("elevations_deg", e)?.abs() >= 90.0 {
                return Err(SensorError::config("elevations_deg", format!("has {e}, each must be in (-90, 90)")));
            }
        }
        let range = finite("range_m", self.range_m)?;
        if range <= 0.0 {
            return Err(SensorError::config("range_m", format!("is {range}, must be positive")));
        }
        if let DepthNoise::Redwood(n) = &self.noise {
            n.validate()?;
        }
        Ok(())
    }

    /// Frames per turn times elevations.
    pub fn frame_count(&self) -> usize {
        self.frames_per_turn as usize * self.elevations_deg.len()
    }
}

impl RedwoodNoise {
    fn validate(&self) -> Result<(), SensorError> {
        in_range("noise.jitter_px", self.jitter_px, 0.0, 8.0)?;
        if finite("noise.baseline_focal", self.baseline_focal)? <= 0.0 {
            return Err(SensorError::config(
                "noise.baseline_focal",
                format!("is {}, must be positive", self.baseline_focal),
            ));
        }
        in_range("noise.disparity_sigma", self.disparity_sigma, 0.0, 10.0)?;
        in_range("noise.multiplier", self.multiplier, 0.0, 100.0)?;
        if finite("noise.quantisation_steps", self.quantisation_steps)? <= 0.0 {
            return Err(SensorError::config(
                "noise.quantisation_steps",
                format!("is {}, must be positive", self.quantisation_steps),
            ));
        }
        in_range("noise.grazing_cos", self.grazing_cos, 0.0, 1.0)?;
        in_range("noise.grazing_dropout", self.grazing_dropout, 0.0, 1.0)?;
        if finite("noise.edge_jump_m", self.edge_jump_m)? <= 0.0 {
            return Err(SensorError::config("noise.edge_jump_m", format!("is {}, must be positive", self.edge_jump_m)));
        }
        in_range("noise.edge_dropout", self.edge_dropout, 0.0, 1.0)
    }
}
