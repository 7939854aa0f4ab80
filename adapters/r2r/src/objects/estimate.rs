//! Estimating an object's 3D box from its sightings: REVERIE's 2D boxes give the bearing from
//! each viewpoint, NavGPT gives the distance, and the sightings of all viewpoints are averaged.
//!
//! NavGPT lists, per viewpoint and per 45-degree heading sector, `{name: {heading, distance}}`.
//! Its names are REVERIE's (`#` as space, multi-word names with a trailing space) with `_k`
//! appended when a sector holds several objects of that name; the numbering is per sector, so
//! `chair_1` of one sector need not be `chair_1` of the next. `distance` is the 3D distance from
//! the camera to the object's centre (on 5q7pvUzZiYa it matches the annotated box centres to
//! about 1 cm) and is the same in every sector for one object, so the entries of one object are
//! found by (name, distance). `heading` is an absolute heading in degrees, clockwise from +y,
//! but only a rough per-sector direction (median error 23 degrees against the annotated boxes),
//! so it is used only to tell objects of the same name apart.

use std::collections::BTreeMap;
use std::f64::consts::FRAC_PI_2;

use nalgebra::{Point3, Vector2, Vector3};
use vlnbound_core::OrientedBox;
use vlnbound_core::text::normalize_label;

use super::sources::NavgptEntry;
use super::views::heading_elevation_rad;
use vlnbound_core::heading::wrap_pi;

/// Distance assumed when NavGPT has no entry for a sighting and the scan has no NavGPT
/// distances at all: the median NavGPT distance over the 90 scans (1.54 m).
pub const DEFAULT_DISTANCE_M: f64 = 1.54;

/// One object of one NavGPT viewpoint: its distance and the headings of its sector entries.
#[derive(Debug, Clone, PartialEq)]
pub struct NavgptObject {
    /// Metres from the camera to the object's centre.
    pub distance_m: f64,
    /// Heading of each sector entry, radians clockwise from +y.
    pub headings_rad: Vec<f64>,
}

/// Groups a NavGPT viewpoint's entries by normalised name and distance.
pub fn group_navgpt(sectors: &[BTreeMap<String, NavgptEntry>]) -> BTreeMap<String, Vec<NavgptObject>> {
    let mut out: BTreeMap<String, Vec<NavgptObject>> = BTreeMap::new();
    for sector in sectors {
        for (name, e) in sector {
            let objects = out.entry(normalize_label(name)).or_default();
            match objects.iter_mut().find(|o| o.distance_m == e.distance) {
                Some(o) => o.headings_rad.push(e.heading.to_radians()),
                None => {
                    objects.push(NavgptObject { distance_m: e.distance, headings_rad: vec![e.heading.to_radians()] })
                }
            }
        }
    }
    out
}

/// Gives each candidate (the bearing heading of a same-named REVERIE object, radians) the
/// distance of the NavGPT object whose headings agree best. Assignment is greedy by mean absolute
/// heading difference, one-to-one while both sides last; candidates left over (NavGPT merged two
/// objects at the same distance) take their best match. Deterministic: ties go to the lower index.
pub fn assign_distances(candidate_headings_rad: &[f64], objects: &[NavgptObject]) -> Vec<Option<f64>> {
    let mut out = vec![None; candidate_headings_rad.len()];
    if objects.is_empty() {
        return out;
    }
    let mut pairs: Vec<(f64, usize, usize)> = Vec::with_capacity(candidate_headings_rad.len() * objects.len());
    for (i, &h) in candidate_headings_rad.iter().enumerate() {
        for (g, o) in objects.iter().enumerate() {
            let cost =
                o.headings_rad.iter().map(|x| wrap_pi(x - h).abs()).sum::<f64>() / o.headings_rad.len().max(1) as f64;
            pairs.push((cost, i, g));
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut used = vec![false; objects.len()];
    for &(_, i, g) in &pairs {
        if out[i].is_none() && !used[g] {
            out[i] = Some(objects[g].distance_m);
            used[g] = true;
        }
    }
    for &(_, i, g) in &pairs {
        if out[i].is_none() {
            out[i] = Some(objects[g].distance_m);
        }
    }
    out
}

/// One viewpoint's observation of an object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sighting {
    /// Camera position, world frame.
    pub camera_in_world: Point3<f64>,
    /// Unit bearing from the camera to the object, world frame.
    pub bearing: Vector3<f64>,
    /// NavGPT's distance, if it lists the object at this viewpoint.
    pub distance_m: Option<f64>,
}

/// The centroid: the mean over sightings of `camera + distance * bearing` (`fallback_m` where a
/// sighting has no distance). `None` without sightings.
///
/// A least-squares fit of the distances and bearings was tried and did not beat the mean on
/// 5q7pvUzZiYa: most objects are seen from one or two viewpoints only.
pub fn centroid(sightings: &[Sighting], fallback_m: f64) -> Option<Point3<f64>> {
    if sightings.is_empty() {
        return None;
    }
    let sum = sightings.iter().fold(Vector3::zeros(), |acc, s| {
        acc + s.camera_in_world.coords + s.bearing * s.distance_m.unwrap_or(fallback_m)
    });
    Some(Point3::from(sum / sightings.len() as f64))
}

/// Yaw (radians, counter-clockwise from +x, as [`OrientedBox::from_yaw`]) of an estimated box:
/// its long side across the mean horizontal line of sight, because most landmarks (pictures,
/// cabinets, counters, beds) are seen face-on. On 5q7pvUzZiYa this puts the long axis of the
/// elongated objects within 24 degrees (median) of the annotation, against 57 degrees for a
/// fixed yaw of 0 and 45 for a random one. 0 when the lines of sight cancel out.
pub fn yaw_across_sight(sightings: &[Sighting]) -> f64 {
    let m = sightings.iter().fold(Vector2::zeros(), |acc, s| {
        let h = Vector2::new(s.bearing.x, s.bearing.y);
        let n = h.norm();
        if n > 1e-9 { acc + h / n } else { acc }
    });
    if m.norm() < 1e-6 { 0.0 } else { wrap_pi(m.y.atan2(m.x) + FRAC_PI_2) }
}

/// The estimated box: centroid, the prior size (long side along the box x axis) and
/// [`yaw_across_sight`].
pub fn estimate_box(sightings: &[Sighting], fallback_m: f64, size: Vector3<f64>) -> Option<OrientedBox> {
    centroid(sightings, fallback_m).map(|c| OrientedBox::from_yaw(c, size, yaw_across_sight(sightings)))
}

/// Heading (radians, clockwise from +y) of a bearing.
pub fn bearing_heading_rad(bearing: &Vector3<f64>) -> f64 {
    heading_elevation_rad(bearing).0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obj(d: f64, headings_deg: &[f64]) -> NavgptObject {
        NavgptObject { distance_m: d, headings_rad: headings_deg.iter().map(|h| h.to_radians()).collect() }
    }

    #[test]
    fn navgpt_entries_group_by_name_and_distance() {
        let e = |h, d| NavgptEntry { heading: h, distance: d };
        let s0 = BTreeMap::from([("chair_1".to_string(), e(10.0, 1.5)), ("chair_2".to_string(), e(20.0, 1.9))]);
        let s1 = BTreeMap::from([("chair".to_string(), e(40.0, 1.9)), ("sofa chair ".to_string(), e(50.0, 1.2))]);
        let g = group_navgpt(&[s0, s1]);
        assert_eq!(g["chair"].len(), 2);
        assert_eq!(g["chair"][1].headings_rad.len(), 2);
        assert_eq!(g["sofa chair"][0].distance_m, 1.2);
    }

    #[test]
    fn distances_follow_headings() {
        let objects = [obj(1.0, &[350.0, 10.0]), obj(2.0, &[90.0])];
        let got = assign_distances(&[95f64.to_radians(), (-2f64).to_radians()], &objects);
        assert_eq!(got, vec![Some(2.0), Some(1.0)]);
        // More candidates than NavGPT objects: the leftover takes its best match.
        let got = assign_distances(&[0.0, 0.1, 1.5], &objects[..1]);
        assert_eq!(got, vec![Some(1.0), Some(1.0), Some(1.0)]);
        assert_eq!(assign_distances(&[0.0], &[]), vec![None]);
    }

    #[test]
    fn centroid_and_yaw_from_two_sightings() {
        let s = |cam: [f64; 3], b: [f64; 3], d| Sighting {
            camera_in_world: Point3::from(cam),
            bearing: Vector3::from(b).normalize(),
            distance_m: d,
        };
        // Object at (0, 2, 1): seen along +y from the origin and along -x from (2, 2, 1).
        let sightings = [s([0.0, 0.0, 1.0], [0.0, 1.0, 0.0], Some(2.0)), s([2.0, 2.0, 1.0], [-1.0, 0.0, 0.0], None)];
        let c = centroid(&sightings, 2.0).unwrap();
        assert!((c - Point3::new(0.0, 2.0, 1.0)).norm() < 1e-12);
        // Seen along +y only: the long side runs along x.
        assert!(yaw_across_sight(&sightings[..1]).sin().abs() < 1e-12);
        assert!(centroid(&[], 1.0).is_none());
    }
}
