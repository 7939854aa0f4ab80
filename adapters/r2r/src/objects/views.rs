//! The 36 discretised views of a Matterport3D panorama and the bearing of a REVERIE 2D box.
//!
//! View `k = row * 12 + step` looks at heading `30 * step` degrees (clockwise from world +y, as
//! everywhere in vlnbound) and elevation `-30 + 30 * row` degrees. Images are 640 x 480 pixels
//! with a vertical field of view of 60 degrees (pinhole, square pixels, principal point at the
//! image centre, `v` growing downwards). These conventions were checked on the annotated scan
//! 5q7pvUzZiYa (`scripts/explore_object_conventions.py`): box centres back-projected this way
//! point at the annotated 3D boxes with a median heading error of 4.5 degrees, against 87 degrees
//! for a counter-clockwise heading and 97 for one relative to the panorama's camera pose.

use std::sync::OnceLock;

use nalgebra::Vector3;
use vlnbound_core::heading::wrap_pi;

/// Number of discretised views per viewpoint.
pub const VIEW_COUNT: u32 = 36;
/// Image width in pixels.
pub const IMAGE_WIDTH_PX: f64 = 640.0;
/// Image height in pixels.
pub const IMAGE_HEIGHT_PX: f64 = 480.0;
/// Vertical field of view in degrees.
pub const VERTICAL_FOV_DEG: f64 = 60.0;

/// Heading (radians, clockwise from +y) and elevation (radians, up positive) of view `index`.
pub fn view_direction_rad(index: u32) -> (f64, f64) {
    let (row, step) = (index / 12, index % 12);
    ((30.0 * step as f64).to_radians(), (-30.0 + 30.0 * row as f64).to_radians())
}

/// Focal length in pixels: half the image height over tan(30 deg) = 240 * sqrt(3).
const FOCAL_PX: f64 = 0.5 * IMAGE_HEIGHT_PX * 1.732_050_807_568_877_2;

/// The camera axes (forward, right, up; world frame) of each view, computed once.
fn view_axes(index: u32) -> &'static [Vector3<f64>; 3] {
    static AXES: OnceLock<Vec<[Vector3<f64>; 3]>> = OnceLock::new();
    let all = AXES.get_or_init(|| {
        (0..VIEW_COUNT)
            .map(|k| {
                let (heading, elevation) = view_direction_rad(k);
                let forward = direction(heading, elevation);
                let right = Vector3::new(heading.cos(), -heading.sin(), 0.0);
                [forward, right, right.cross(&forward)]
            })
            .collect()
    });
    &all[(index % VIEW_COUNT) as usize]
}

/// Unit world-frame ray through pixel `(u_px, v_px)` of view `index` (taken modulo 36).
pub fn pixel_ray_in_world(index: u32, u_px: f64, v_px: f64) -> Vector3<f64> {
    let [forward, right, up] = view_axes(index);
    let f = FOCAL_PX;
    let d = right * ((u_px - 0.5 * IMAGE_WIDTH_PX) / f) - up * ((v_px - 0.5 * IMAGE_HEIGHT_PX) / f) + forward;
    d.normalize()
}

/// Heading (radians, clockwise from +y, in `(-pi, pi]`) and elevation (radians) of a direction.
pub fn heading_elevation_rad(d: &Vector3<f64>) -> (f64, f64) {
    let horizontal = (d.x * d.x + d.y * d.y).sqrt();
    (d.x.atan2(d.y), d.z.atan2(horizontal))
}

/// Unit direction of a heading and an elevation (radians).
pub fn direction(heading_rad: f64, elevation_rad: f64) -> Vector3<f64> {
    Vector3::new(heading_rad.sin() * elevation_rad.cos(), heading_rad.cos() * elevation_rad.cos(), elevation_rad.sin())
}

/// The bearing of an object seen in several views: the middle of the angular extent (heading
/// and elevation) of the union of its 2D boxes `[x, y, w, h]`.
///
/// A box clipped at an image border has a biased centre; the union over all views in which the
/// object appears usually covers the whole object, so its middle is a better bearing than the
/// mean of the box centres (measured on 5q7pvUzZiYa: median centroid error 0.09 m against
/// 0.11 m). Returns `None` when there is no box.
pub fn bearing_of_boxes(boxes: impl IntoIterator<Item = (u32, [f64; 4])>) -> Option<Vector3<f64>> {
    let mut reference: Option<f64> = None;
    let (mut h_lo, mut h_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    // Elevation is monotonic in the unit ray's z, so its extremes need no trigonometry.
    let (mut z_lo, mut z_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (view, [x, y, w, h]) in boxes {
        // Corners, then the points of the top and bottom edges nearest the image's centre column.
        let uc = (0.5 * IMAGE_WIDTH_PX).clamp(x, x + w);
        let points = [(x, y), (x + w, y), (x, y + h), (x + w, y + h), (uc, y), (uc, y + h)];
        for (k, (u, v)) in points.into_iter().enumerate() {
            let d = pixel_ray_in_world(view, u, v);
            // Along a vertical image edge the heading is monotonic (the views are pitched by at
            // most 30 degrees), so its extremes are corners. Along a horizontal edge |elevation|
            // is largest nearest the centre column and falls off monotonically either side.
            if k < 4 {
                let heading = d.x.atan2(d.y);
                // Unwrap relative to the first point so that an object across heading 0 stays contiguous.
                let r = *reference.get_or_insert(heading);
                let unwrapped = r + wrap_pi(heading - r);
                h_lo = h_lo.min(unwrapped);
                h_hi = h_hi.max(unwrapped);
            }
            z_lo = z_lo.min(d.z);
            z_hi = z_hi.max(d.z);
        }
    }
    reference
        .map(|_| direction(0.5 * (h_lo + h_hi), 0.5 * (z_lo.clamp(-1.0, 1.0).asin() + z_hi.clamp(-1.0, 1.0).asin())))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn focal_length_matches_the_field_of_view() {
        let expected = 0.5 * IMAGE_HEIGHT_PX / (0.5 * VERTICAL_FOV_DEG).to_radians().tan();
        assert!((FOCAL_PX - expected).abs() < 1e-9, "{FOCAL_PX} vs {expected}");
    }

    #[test]
    fn image_centre_looks_along_the_view() {
        // View 13: row 1 (level), step 1 (30 degrees clockwise from +y, towards +x).
        let d = pixel_ray_in_world(13, 320.0, 240.0);
        let (h, e) = heading_elevation_rad(&d);
        assert!((h - 30f64.to_radians()).abs() < 1e-12 && e.abs() < 1e-12);
        assert!(d.x > 0.0 && d.y > 0.0);
        // The top edge of a level view is 30 degrees up; the right edge is clockwise.
        let (_, e_top) = heading_elevation_rad(&pixel_ray_in_world(12, 320.0, 0.0));
        assert!((e_top - 30f64.to_radians()).abs() < 1e-12);
        let (h_right, _) = heading_elevation_rad(&pixel_ray_in_world(12, 640.0, 240.0));
        assert!(h_right > 0.0 && (h_right.to_degrees() - 37.59).abs() < 0.01, "{}", h_right.to_degrees());
        // Row 0 looks 30 degrees down.
        let (_, e_low) = heading_elevation_rad(&pixel_ray_in_world(5, 320.0, 240.0));
        assert!((e_low + 30f64.to_radians()).abs() < 1e-12);
    }

    #[test]
    fn bearing_spans_views_across_heading_zero() {
        // An object spanning headings -10..+10 degrees: clipped at the right border of view 23
        // (330 deg: x from 320 + f tan 20 deg = 471), whole in view 12 (x 247..393).
        let b = bearing_of_boxes([(23, [471.3, 200.0, 168.7, 80.0]), (12, [246.7, 200.0, 146.6, 80.0])]).unwrap();
        let (h, _) = heading_elevation_rad(&b);
        assert!(wrap_pi(h).abs() < 0.2f64.to_radians(), "{}", h.to_degrees());
        // The clipped box alone misses 7.6..10 degrees and is biased by about 1.2 degrees.
        let clipped = bearing_of_boxes([(23, [471.3, 200.0, 168.7, 80.0])]).unwrap();
        assert!(wrap_pi(heading_elevation_rad(&clipped).0).to_degrees() < -1.0);
        assert!(bearing_of_boxes(std::iter::empty()).is_none());
    }
}
