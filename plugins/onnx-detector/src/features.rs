//! Per-point features of one depth frame: the detector's input contract (see CONTRACT.md).
//!
//! A frame is sampled on a regular pixel grid (every `stride`-th pixel in both directions, at
//! the cell centres), each sample with a return is back-projected into the world, and gets
//! [`FEATURE_COUNT`] features: local ones (height against the camera, range, surface normal,
//! colour, depth discontinuity) and the statistics of its *superpoint*, the region grown over
//! grid neighbours that lie on one smooth surface and are nearly coplanar (the role of ESAM's 2D-mask
//! superpoints: context that one point alone does not have).
//!
//! Architecture Invariant: the training exporter and the plugin call this one function, so a
//! model always sees at inference exactly the features it was trained on.

use nalgebra::{Point3, Vector3};
use vlnbound_plugin_sdk::core::SensorFrame;

use crate::grid::{UnionFind, smooth};

/// The feature names, in input order; a model's `vlnbound.features` metadata must equal this.
pub const FEATURE_NAMES: [&str; FEATURE_COUNT] = [
    "height_m",
    "range_m",
    "normal_z",
    "normal_h",
    "r",
    "g",
    "b",
    "depth_edge",
    "seg_log_points",
    "seg_extent_z_m",
    "seg_extent_major_m",
    "seg_extent_minor_m",
    "seg_top_m",
    "seg_bottom_m",
    "seg_normal_z",
    "seg_r",
    "seg_g",
    "seg_b",
];

/// Features per point.
pub const FEATURE_COUNT: usize = 18;

/// Returns closer than this are dropped (ESAM drops depth below 0.1 m).
pub const MIN_DEPTH_M: f32 = 0.1;

/// Two neighbouring normals join a superpoint when their angle is below this (cosine).
const COPLANAR_COS: f64 = 0.906; // 25 degrees

/// The sampled points of one frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FramePoints {
    /// Grid width and height (samples).
    pub grid: (usize, usize),
    /// For each grid cell (row-major), the index of its point, or `u32::MAX` without a return.
    pub cell_point: Vec<u32>,
    /// Per point: its grid cell (row-major).
    pub cell: Vec<u32>,
    /// Per point: the pixel index in the frame (row-major), for ground-truth lookups.
    pub pixel: Vec<u32>,
    /// Per point: world position, metres.
    pub point_in_world: Vec<[f32; 3]>,
    /// Per point: z-depth, metres.
    pub depth_m: Vec<f32>,
    /// Row-major `points x FEATURE_COUNT`, not standardised.
    pub features: Vec<f32>,
    /// Per point: its superpoint (dense ids from 0).
    pub segment: Vec<u32>,
}

impl FramePoints {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.cell.len()
    }

    /// Whether the frame gave no point.
    pub fn is_empty(&self) -> bool {
        self.cell.is_empty()
    }
}

/// Samples `frame` every `stride` pixels and computes the features. `stride` is at least 1; a
/// frame whose depth does not match its size gives an error naming both.
pub fn frame_points(frame: &SensorFrame, stride: usize) -> Result<FramePoints, String> {
    let (w, h) = (frame.width as usize, frame.height as usize);
    if frame.depth_m.len() != w * h {
        return Err(format!("frame depth has {} values for {w} x {h} pixels", frame.depth_m.len()));
    }
    if let Some(rgb) = &frame.rgb
        && rgb.len() != 3 * w * h
    {
        return Err(format!("frame colour has {} bytes for {w} x {h} pixels", rgb.len()));
    }
    let stride = stride.max(1);
    let (gw, gh) = (w / stride, h / stride);
    let fy = 0.5 * h as f64 / (0.5 * frame.vfov_rad).tan();
    let (fx, cx, cy) = (fy, 0.5 * w as f64, 0.5 * h as f64);
    let rotation = frame.world_from_camera.rotation.to_rotation_matrix();
    let camera = frame.world_from_camera.translation.vector;

    let mut out = FramePoints { grid: (gw, gh), cell_point: vec![u32::MAX; gw * gh], ..FramePoints::default() };
    let mut camera_points: Vec<Vector3<f64>> = Vec::new();
    for gv in 0..gh {
        for gu in 0..gw {
            let (u, v) = (gu * stride + stride / 2, gv * stride + stride / 2);
            let pixel = v * w + u;
            let z = frame.depth_m[pixel];
            if !(z >= MIN_DEPTH_M && z.is_finite()) {
                continue;
            }
            let ray = Vector3::new((u as f64 + 0.5 - cx) / fx, (v as f64 + 0.5 - cy) / fy, 1.0);
            let p_camera = ray * f64::from(z);
            let p_world = rotation * p_camera + camera;
            out.cell_point[gv * gw + gu] = out.cell.len() as u32;
            out.cell.push((gv * gw + gu) as u32);
            out.pixel.push(pixel as u32);
            out.point_in_world.push([p_world.x as f32, p_world.y as f32, p_world.z as f32]);
            out.depth_m.push(z);
            camera_points.push(p_camera);
        }
    }
    let n = out.len();
    let normals = normals_in_world(&out, &camera_points, &rotation, stride);
    let colour = |i: usize| -> [f32; 3] {
        frame.rgb.as_ref().map_or([0.0; 3], |rgb| {
            let p = out.pixel[i] as usize * 3;
            [f32::from(rgb[p]) / 255.0, f32::from(rgb[p + 1]) / 255.0, f32::from(rgb[p + 2]) / 255.0]
        })
    };
    let segments = superpoints(&out, &normals, stride);
    let stats = segment_stats(&out, &normals, &segments, &colour);
    let camera_z = camera.z as f32;
    out.features.reserve(n * FEATURE_COUNT);
    for i in 0..n {
        let p = out.point_in_world[i];
        let range =
            ((p[0] - camera.x as f32).powi(2) + (p[1] - camera.y as f32).powi(2) + (p[2] - camera_z).powi(2)).sqrt();
        let nz = normals[i].map_or(0.0, |n| n.z as f32);
        let nh = normals[i].map_or(0.0, |n| (n.x * n.x + n.y * n.y).sqrt() as f32);
        let [r, g, b] = colour(i);
        let s = &stats[segments[i] as usize];
        out.features.extend_from_slice(&[
            p[2] - camera_z,
            range,
            nz,
            nh,
            r,
            g,
            b,
            depth_edge(&out, i),
            (1.0 + s.count as f32).ln(),
            s.max[2] - s.min[2],
            (s.max[0] - s.min[0]).max(s.max[1] - s.min[1]),
            (s.max[0] - s.min[0]).min(s.max[1] - s.min[1]),
            s.max[2] - camera_z,
            s.min[2] - camera_z,
            s.normal_z,
            s.rgb[0],
            s.rgb[1],
            s.rgb[2],
        ]);
    }
    out.segment = segments;
    Ok(out)
}

/// The grid neighbours of cell `c` (right, left, down, up) that have points.
fn neighbour(points: &FramePoints, c: usize, du: isize, dv: isize) -> Option<usize> {
    let (gw, gh) = points.grid;
    let (u, v) = ((c % gw) as isize + du, (c / gw) as isize + dv);
    if u < 0 || v < 0 || u >= gw as isize || v >= gh as isize {
        return None;
    }
    let p = points.cell_point[v as usize * gw + u as usize];
    (p != u32::MAX).then_some(p as usize)
}

/// Unit normals in the world frame (facing the camera) from central differences over grid
/// neighbours on the same smooth surface; `None` where a direction has no such neighbour.
fn normals_in_world(
    points: &FramePoints,
    camera_points: &[Vector3<f64>],
    rotation: &nalgebra::Rotation3<f64>,
    stride: usize,
) -> Vec<Option<Vector3<f64>>> {
    (0..points.len())
        .map(|i| {
            let c = points.cell[i] as usize;
            let near =
                |du, dv| neighbour(points, c, du, dv).filter(|&j| smooth(points.depth_m[i], points.depth_m[j], stride));
            let span = |a: Option<usize>, b: Option<usize>| match (a, b) {
                (Some(a), Some(b)) => Some(camera_points[a] - camera_points[b]),
                (Some(a), None) => Some(camera_points[a] - camera_points[i]),
                (None, Some(b)) => Some(camera_points[i] - camera_points[b]),
                (None, None) => None,
            };
            let du = span(near(1, 0), near(-1, 0))?;
            let dv = span(near(0, 1), near(0, -1))?;
            let mut n = du.cross(&dv).try_normalize(1e-12)?;
            // Face the camera (at the origin of the camera frame).
            if n.dot(&camera_points[i]) > 0.0 {
                n = -n;
            }
            Some(rotation * n)
        })
        .collect()
}

/// Largest relative depth jump to a grid neighbour (0 on smooth surfaces).
fn depth_edge(points: &FramePoints, i: usize) -> f32 {
    let c = points.cell[i] as usize;
    let d = points.depth_m[i];
    [(1, 0), (-1, 0), (0, 1), (0, -1)]
        .into_iter()
        .filter_map(|(du, dv)| neighbour(points, c, du, dv))
        .map(|j| (points.depth_m[j] - d).abs() / d)
        .fold(0.0f32, f32::max)
        .min(1.0)
}

/// Superpoint index per point: region growing over right and down grid neighbours that are on
/// one smooth surface and nearly coplanar.
fn superpoints(points: &FramePoints, normals: &[Option<Vector3<f64>>], stride: usize) -> Vec<u32> {
    let n = points.len();
    let mut uf = UnionFind::new(n);
    for i in 0..n {
        let c = points.cell[i] as usize;
        for (du, dv) in [(1, 0), (0, 1)] {
            let Some(j) = neighbour(points, c, du, dv) else { continue };
            if !smooth(points.depth_m[i], points.depth_m[j], stride) {
                continue;
            }
            let coplanar = match (normals[i], normals[j]) {
                (Some(a), Some(b)) => a.dot(&b) > COPLANAR_COS,
                _ => false,
            };
            if coplanar {
                uf.union(i, j);
            }
        }
    }
    uf.labels()
}

/// Statistics of one superpoint.
#[derive(Debug, Clone)]
struct SegmentStats {
    count: usize,
    min: [f32; 3],
    max: [f32; 3],
    normal_z: f32,
    rgb: [f32; 3],
}

fn segment_stats(
    points: &FramePoints,
    normals: &[Option<Vector3<f64>>],
    segments: &[u32],
    colour: &dyn Fn(usize) -> [f32; 3],
) -> Vec<SegmentStats> {
    let k = segments.iter().map(|&s| s as usize + 1).max().unwrap_or(0);
    let mut stats =
        vec![SegmentStats { count: 0, min: [f32::MAX; 3], max: [f32::MIN; 3], normal_z: 0.0, rgb: [0.0; 3] }; k];
    for (i, &s) in segments.iter().enumerate() {
        let st = &mut stats[s as usize];
        let p = Point3::from(points.point_in_world[i]);
        st.count += 1;
        for a in 0..3 {
            st.min[a] = st.min[a].min(p[a]);
            st.max[a] = st.max[a].max(p[a]);
        }
        st.normal_z += normals[i].map_or(0.0, |n| n.z as f32);
        for (sum, c) in st.rgb.iter_mut().zip(colour(i)) {
            *sum += c;
        }
    }
    for st in &mut stats {
        let n = st.count.max(1) as f32;
        st.normal_z /= n;
        for c in &mut st.rgb {
            *c /= n;
        }
    }
    stats
}
