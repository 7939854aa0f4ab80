//! Assembling one scan's object table from its REVERIE listings, NavGPT distances, viewpoint
//! positions and (where the scan has them) annotated boxes.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use vlnbound_core::text::normalize_label;
use vlnbound_core::{BoxProvenance, ObjectTable, OrientedBox, SceneObject};

use super::TableStats;
use super::annotated::{AnnotatedObject, SizePriors, median, unlisted_objects};
use super::estimate::{
    DEFAULT_DISTANCE_M, Sighting, assign_distances, bearing_heading_rad, estimate_box, group_navgpt,
};
use super::sources::{Camera, NavgptFile, ReverieFile};
use super::views::bearing_of_boxes;
use crate::R2rError;
use crate::labels::MatterportLabels;

/// Everything one scan's table is built from.
pub(crate) struct ScanInputs<'a> {
    pub scan: &'a str,
    pub reverie_path: &'a Path,
    pub reverie: &'a ReverieFile,
    pub navgpt: Option<&'a NavgptFile>,
    pub connectivity_path: &'a Path,
    pub cameras: &'a BTreeMap<String, Camera>,
    pub annotated: Option<&'a [AnnotatedObject]>,
    /// Add the annotated objects REVERIE does not list ([`unlisted_objects`]).
    pub unlisted: bool,
    pub labels: &'a MatterportLabels,
    pub sizes: &'a SizePriors,
}

struct Accumulator<'a> {
    name: &'a str,
    first_viewpoint: &'a str,
    visible_from: Vec<String>,
    sightings: Vec<Sighting>,
}

/// Builds the table. Objects that REVERIE lists only with an empty `visible_pos` (within range
/// of some viewpoints but visible in none of their 36 views) have no sighting and no viewpoint
/// that sees them: they are left out and counted in [`TableStats::never_visible`].
pub(crate) fn build_table(inp: &ScanInputs<'_>) -> Result<(ObjectTable, TableStats), R2rError> {
    let mut acc: BTreeMap<&str, Accumulator<'_>> = BTreeMap::new();
    let fallback_m = inp.navgpt.map_or(DEFAULT_DISTANCE_M, |n| {
        let all: Vec<f64> = n.values().flatten().flat_map(|s| s.values().map(|e| e.distance)).collect();
        if all.is_empty() { DEFAULT_DISTANCE_M } else { median(all) }
    });
    let mut stats = TableStats { scan: inp.scan.to_string(), ..TableStats::default() };
    let annotated: Option<BTreeMap<&str, OrientedBox>> =
        inp.annotated.map(|a| a.iter().map(|o| (o.id.as_str(), o.bbox)).collect());
    for (vp, listings) in inp.reverie {
        let camera = inp.cameras.get(vp).map(|c| c.position).ok_or_else(|| {
            R2rError::invalid(
                inp.reverie_path,
                format!("viewpoint `{vp}` is not in the scan's connectivity file {}", inp.connectivity_path.display()),
            )
        })?;
        // Same-named visible objects of this viewpoint compete for NavGPT's distances.
        let mut by_name: BTreeMap<String, Vec<(&str, Sighting)>> = BTreeMap::new();
        for (id, listing) in listings {
            let a = acc.entry(id.as_str()).or_insert_with(|| Accumulator {
                name: &listing.name,
                first_viewpoint: vp,
                visible_from: Vec::new(),
                sightings: Vec::new(),
            });
            if normalize_label(a.name) != normalize_label(&listing.name) {
                return Err(R2rError::invalid(
                    inp.reverie_path,
                    format!(
                        "object `{id}` is `{}` at viewpoint `{}` but `{}` at viewpoint `{vp}`",
                        a.name, a.first_viewpoint, listing.name
                    ),
                ));
            }
            let boxes = listing.visible_pos.iter().copied().zip(listing.bbox2d.iter().copied());
            let Some(bearing) = bearing_of_boxes(boxes) else { continue };
            a.visible_from.push(vp.clone());
            let sighting = Sighting { camera_in_world: camera, bearing, distance_m: None };
            by_name.entry(normalize_label(&listing.name)).or_default().push((id.as_str(), sighting));
        }
        let navgpt = inp.navgpt.and_then(|n| n.get(vp)).map(|sectors| group_navgpt(sectors)).unwrap_or_default();
        for (name, mut candidates) in by_name {
            let headings: Vec<f64> = candidates.iter().map(|(_, s)| bearing_heading_rad(&s.bearing)).collect();
            let distances = navgpt.get(&name).map(|objs| assign_distances(&headings, objs)).unwrap_or_default();
            for (k, (id, sighting)) in candidates.iter_mut().enumerate() {
                sighting.distance_m = distances.get(k).copied().flatten();
                stats.sightings += 1;
                stats.sightings_without_distance += usize::from(sighting.distance_m.is_none());
                if let Some(a) = acc.get_mut(id) {
                    a.sightings.push(*sighting);
                }
            }
        }
    }
    let listed: BTreeSet<&str> = acc.keys().copied().collect();
    let mut objects = Vec::with_capacity(acc.len());
    for (id, a) in acc {
        if a.sightings.is_empty() {
            stats.never_visible += 1;
            continue;
        }
        let raw_name = a.name.replace('#', " ").trim().to_string();
        let label = inp.labels.get(&raw_name);
        let category = inp.labels.mpcat40_of(&raw_name).to_string();
        let (bbox, provenance) = match annotated.as_ref().and_then(|m| m.get(id)) {
            Some(b) => (*b, BoxProvenance::Annotated),
            None => {
                let size = inp.sizes.size_of(&raw_name, &category);
                let b = estimate_box(&a.sightings, fallback_m, size).ok_or_else(|| {
                    R2rError::invalid(inp.reverie_path, format!("object `{id}`: no sighting to estimate a box from"))
                })?;
                (b, BoxProvenance::Estimated)
            }
        };
        let mut visible_from = a.visible_from;
        visible_from.sort();
        objects.push(SceneObject {
            id: id.to_string(),
            raw_name,
            nyu40: label.and_then(|l| l.nyu40.clone()),
            category,
            bbox,
            provenance,
            visible_from,
        });
    }
    if let (true, Some(a)) = (inp.unlisted, inp.annotated) {
        let extra = unlisted_objects(a, &listed, inp.cameras, inp.labels);
        stats.unlisted_annotated = extra.len();
        objects.extend(extra);
    }
    // Matterport ids are integers: order numerically so tables read naturally and stay stable.
    objects.sort_by(|a, b| id_key(&a.id).cmp(&id_key(&b.id)));
    stats.objects = objects.len();
    stats.annotated = objects.iter().filter(|o| o.provenance == BoxProvenance::Annotated).count();
    stats.estimated = objects.len() - stats.annotated;
    stats.unknown_category = objects.iter().filter(|o| o.category == crate::labels::UNKNOWN_CATEGORY).count();
    Ok((ObjectTable::new(inp.scan, objects), stats))
}

fn id_key(id: &str) -> (u64, &str) {
    (id.parse::<u64>().unwrap_or(u64::MAX), id)
}
