//! Rendering a full turn at a viewpoint: per frame a pinhole image of z-depth, RGB8 and the
//! ground-truth instance and class images.

use nalgebra::{Point3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use vlnbound_core::SensorFrame;
use vlnbound_core::hash::stable_hash;

use crate::bins::ViewBoxes;
use crate::camera::{PinholeIntrinsics, world_from_camera};
use crate::noise::apply_redwood;
use crate::scene::{MIN_CAMERA_HEIGHT_M, NO_RETURN, SensorScene};
use crate::{DepthNoise, SensorConfig, SensorError};

/// Fixed light direction (towards the light), world frame: from above, slightly off-axis, so
/// that the faces of a box differ in brightness.
const LIGHT_IN_WORLD: [f64; 3] = [0.34, 0.51, 0.79];
/// Shading weights: ambient, Lambertian term from the light, head-light term `|n . v|`.
const AMBIENT: f64 = 0.30;
const DIFFUSE: f64 = 0.45;
const HEADLIGHT: f64 = 0.25;
/// Distance at which brightness has fallen to one half, metres.
const ATTENUATION_HALF_M: f64 = 12.0;

/// What the harness never gives detectors: clean depth and the instance and class images.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameTruth {
    /// Noise-free z-depth, metres, row-major; 0 means no return.
    pub depth_m: Vec<f32>,
    /// Instance id per pixel (object-table index below [`Turn::object_count`], else structural);
    /// [`NO_RETURN`] without a return. Independent of depth noise and dropout.
    pub instance: Vec<i32>,
    /// Class id per pixel (index into [`Turn::class_names`]); [`NO_RETURN`] without a return.
    pub class_id: Vec<i32>,
}

/// One viewpoint's full turn.
#[derive(Debug, Clone, PartialEq)]
pub struct Turn {
    /// Scan id.
    pub scan: String,
    /// Viewpoint id.
    pub viewpoint_id: String,
    /// Camera position, world frame, metres.
    pub position_in_world: Point3<f64>,
    /// The intrinsics shared by every frame.
    pub intrinsics: PinholeIntrinsics,
    /// The sensor's range, metres.
    pub range_m: f64,
    /// Detector-facing frames: for each elevation, `frames_per_turn` headings from 0 clockwise.
    pub frames: Vec<SensorFrame>,
    /// Ground truth, one per frame.
    pub truth: Vec<FrameTruth>,
    /// Class names (sorted); class ids index into it.
    pub class_names: Vec<String>,
    /// Instance ids below this are object-table indices.
    pub object_count: u32,
}

/// A ray-cast RGB-D sensor with validated settings.
#[derive(Debug, Clone)]
pub struct Sensor {
    config: SensorConfig,
    intrinsics: PinholeIntrinsics,
    /// Per pixel: the camera ray with unit z and its length.
    rays_in_camera: Vec<(Vector3<f64>, f64)>,
}

impl Sensor {
    /// A sensor with `config`, checked by [`SensorConfig::validate`].
    pub fn new(config: SensorConfig) -> Result<Self, SensorError> {
        config.validate()?;
        let intrinsics = PinholeIntrinsics::from_hfov(config.width, config.height, config.hfov_deg.to_radians());
        let mut rays_in_camera = Vec::with_capacity(config.width as usize * config.height as usize);
        for v in 0..config.height {
            for u in 0..config.width {
                let r = intrinsics.ray_in_camera(u, v);
                rays_in_camera.push((r, r.norm()));
            }
        }
        Ok(Self { config, intrinsics, rays_in_camera })
    }

    /// The settings.
    pub fn config(&self) -> &SensorConfig {
        &self.config
    }

    /// The intrinsics of every frame.
    pub fn intrinsics(&self) -> &PinholeIntrinsics {
        &self.intrinsics
    }

    /// Renders the full turn (every elevation, `frames_per_turn` headings each) at
    /// `position_in_world`. Frames render in parallel; noise streams are seeded per
    /// (seed, scan, viewpoint, frame index), so the output is identical for any thread count.
    pub fn render_turn(
        &self,
        scene: &SensorScene,
        scan: &str,
        viewpoint_id: &str,
        position_in_world: &Point3<f64>,
    ) -> Result<Turn, SensorError> {
        if !position_in_world.iter().all(|c| c.is_finite()) {
            return Err(SensorError::Scene(format!("viewpoint `{viewpoint_id}`: non-finite camera position")));
        }
        let boxes = ViewBoxes::build(scene.solids(), position_in_world, self.config.range_m);
        let n = self.config.frames_per_turn;
        let poses: Vec<(f64, f64)> = self
            .config
            .elevations_deg
            .iter()
            .flat_map(|e| (0..n).map(move |k| (f64::from(k) * std::f64::consts::TAU / f64::from(n), e.to_radians())))
            .collect();
        let rendered: Vec<(SensorFrame, FrameTruth)> = poses
            .par_iter()
            .enumerate()
            .map(|(index, &(heading_rad, elevation_rad))| {
                let view = View { scene, boxes: &boxes, camera: *position_in_world };
                let (frame, truth) = self.render_frame(&view, heading_rad, elevation_rad);
                (self.add_noise(frame, &truth, scan, viewpoint_id, index), truth.truth)
            })
            .collect();
        let (frames, truth) = rendered.into_iter().unzip();
        Ok(Turn {
            scan: scan.to_string(),
            viewpoint_id: viewpoint_id.to_string(),
            position_in_world: *position_in_world,
            intrinsics: self.intrinsics,
            range_m: self.config.range_m,
            frames,
            truth,
            class_names: scene.class_names().to_vec(),
            object_count: scene.object_count(),
        })
    }

    fn render_frame(&self, view: &View<'_>, heading_rad: f64, elevation_rad: f64) -> (SensorFrame, CleanFrame) {
        let pose = world_from_camera(&view.camera, heading_rad, elevation_rad);
        let m = pose.rotation.to_rotation_matrix().into_inner();
        let o = view.camera;
        let (below, above) = planes_around(view.scene, o.z);
        let light = Vector3::from(LIGHT_IN_WORLD).normalize();
        let bins = view.boxes.bin(&m, &self.intrinsics);
        let width = self.config.width;
        let pixels = self.rays_in_camera.len();
        let mut depth_m = vec![0.0f32; pixels];
        let mut rgb = vec![0u8; 3 * pixels];
        let mut instance = vec![NO_RETURN; pixels];
        let mut class_id = vec![NO_RETURN; pixels];
        let mut cos_incidence = vec![0.0f32; pixels];
        for (i, (ray, len)) in self.rays_in_camera.iter().enumerate() {
            let d = m * ray;
            let t_max = self.config.range_m / len;
            // (t, instance, unit normal)
            let mut best: Option<(f64, u32, Vector3<f64>)> = None;
            let plane = if d.z < 0.0 {
                below.map(|p| (p, 1.0))
            } else if d.z > 0.0 {
                above.map(|p| (p, -1.0))
            } else {
                None
            };
            if let Some(((z, inst), nz)) = plane {
                let t = (z - o.z) / d.z;
                if t > 0.0 && t < t_max {
                    best = Some((t, inst, Vector3::new(0.0, 0.0, nz)));
                }
            }
            let t_limit = best.map_or(t_max, |b| b.0);
            let pixel = (i as u32 % width, i as u32 / width);
            if let Some(h) = view.boxes.first_hit(&bins, pixel, &[d.x, d.y, d.z], t_limit) {
                let solid = &view.scene.solids()[h.solid as usize];
                let normal = solid.bbox.rotation.matrix().column(h.axis as usize) * h.sign;
                best = Some((h.t, solid.instance, normal));
            }
            let Some((t, inst, normal)) = best else { continue };
            let Some(info) = view.scene.instances().get(inst as usize) else { continue };
            let dist = t * len;
            let to_camera = -d / dist * t;
            let ndv = normal.dot(&to_camera).abs();
            let shade = (AMBIENT + DIFFUSE * normal.dot(&light).max(0.0) + HEADLIGHT * ndv)
                / (1.0 + (dist / ATTENUATION_HALF_M).powi(2));
            depth_m[i] = t as f32;
            instance[i] = inst as i32;
            class_id[i] = info.class_id as i32;
            cos_incidence[i] = ndv as f32;
            for c in 0..3 {
                rgb[3 * i + c] = (f64::from(info.albedo[c]) * shade * 255.0).round().clamp(0.0, 255.0) as u8;
            }
        }
        let frame = SensorFrame {
            heading_rad,
            elevation_rad,
            world_from_camera: pose,
            width: self.config.width,
            height: self.config.height,
            vfov_rad: self.intrinsics.vfov_rad(),
            depth_m: depth_m.clone(),
            rgb: Some(rgb),
        };
        (frame, CleanFrame { truth: FrameTruth { depth_m, instance, class_id }, cos_incidence })
    }

    fn add_noise(
        &self,
        mut frame: SensorFrame,
        clean: &CleanFrame,
        scan: &str,
        viewpoint: &str,
        index: usize,
    ) -> SensorFrame {
        if let DepthNoise::Redwood(model) = &self.config.noise {
            let seed = stable_hash(&[
                b"vlnbound-sensor/depth-noise",
                scan.as_bytes(),
                viewpoint.as_bytes(),
                &(index as u64).to_le_bytes(),
                &self.config.seed.to_le_bytes(),
            ]);
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            frame.depth_m = apply_redwood(
                model,
                &clean.truth.depth_m,
                &clean.cos_incidence,
                (self.config.width, self.config.height),
                self.config.range_m,
                &self.rays_in_camera,
                &mut rng,
            );
        }
        frame
    }
}

/// What one frame's rendering needs besides the sensor.
struct View<'a> {
    scene: &'a SensorScene,
    boxes: &'a ViewBoxes,
    camera: Point3<f64>,
}

/// A frame's truth plus what the noise model reads.
struct CleanFrame {
    truth: FrameTruth,
    /// `|cos|` of the angle between the surface normal and the ray, per pixel.
    cos_incidence: Vec<f32>,
}

/// A plane's height (metres) and instance id.
type PlaneAt = (f64, u32);

/// The planes a camera at height `z` sees below and above it: `(height, instance)` (see
/// [`crate::HorizontalPlane`] for the rule).
fn planes_around(scene: &SensorScene, z: f64) -> (Option<PlaneAt>, Option<PlaneAt>) {
    let mut below: Option<PlaneAt> = None;
    let mut above: Option<PlaneAt> = None;
    for p in scene.planes() {
        if p.is_floor && p.z_m <= z - MIN_CAMERA_HEIGHT_M && below.is_none_or(|b| p.z_m > b.0) {
            below = Some((p.z_m, p.instance));
        } else if p.z_m > z && above.is_none_or(|a| p.z_m < a.0) {
            above = Some((p.z_m, p.instance));
        }
    }
    (below, above)
}

/// Number of boxes the sensor keeps for a viewpoint (in range, not containing the camera).
pub fn boxes_in_range(scene: &SensorScene, position_in_world: &Point3<f64>, range_m: f64) -> usize {
    ViewBoxes::build(scene.solids(), position_in_world, range_m).len()
}
