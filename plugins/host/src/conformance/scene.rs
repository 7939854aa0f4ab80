//! The scenes the conformance suite observes: a built-in room, or a real object table.

use nalgebra::{Point3, Vector3};
use vlnbound_core::geometry::Aabb;
use vlnbound_core::{BoxProvenance, ObjectTable, OrientedBox, PerceptionInput, SceneObject};

/// A scene to observe: the objects and the viewpoints (with camera positions) to stand at.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The objects and who sees them.
    pub table: ObjectTable,
    /// Viewpoint ids and camera positions in the world frame, in visiting order.
    pub viewpoints: Vec<(String, Point3<f64>)>,
}

/// Categories of the built-in room, cycled through.
const CATEGORIES: [&str; 8] = ["chair", "table", "door", "sofa", "bed", "cabinet", "plant", "picture"];

impl Scene {
    /// The built-in room: `n` objects on a grid in a 12 m x 8 m room, five viewpoints that see
    /// the objects within 4.5 m, and a viewpoint `all` at the centre that sees every object.
    /// Deterministic: the same `n` gives the same scene.
    pub fn room(n: usize) -> Self {
        let viewpoints: Vec<(String, Point3<f64>)> = [
            ("all", 6.0, 4.0),
            ("vp0", 2.0, 2.0),
            ("vp1", 6.0, 2.0),
            ("vp2", 10.0, 2.0),
            ("vp3", 4.0, 6.0),
            ("vp4", 8.0, 6.0),
        ]
        .into_iter()
        .map(|(id, x, y)| (id.to_string(), Point3::new(x, y, 1.5)))
        .collect();
        let objects = (0..n)
            .map(|i| {
                let category = CATEGORIES[i % CATEGORIES.len()];
                let center = Point3::new(
                    0.6 + (i % 6) as f64 * 2.1,
                    0.6 + ((i / 6) % 5) as f64 * 1.7,
                    0.3 + (i % 3) as f64 * 0.4,
                );
                let size =
                    Vector3::new(0.4 + 0.1 * (i % 3) as f64, 0.5 + 0.05 * (i % 4) as f64, 0.6 + 0.2 * (i % 2) as f64);
                let bbox = OrientedBox::from_yaw(center, size, i as f64 * 0.3);
                let mut visible_from: Vec<String> = viewpoints
                    .iter()
                    .filter(|(id, p)| id == "all" || (p.xy() - center.xy()).norm() <= 4.5)
                    .map(|(id, _)| id.clone())
                    .collect();
                visible_from.sort();
                SceneObject {
                    id: format!("obj{i:03}"),
                    raw_name: format!("{category} {}", i / CATEGORIES.len()),
                    category: category.into(),
                    nyu40: None,
                    bbox,
                    provenance: BoxProvenance::Synthetic,
                    visible_from,
                }
            })
            .collect();
        Self { table: ObjectTable::new("conformance-room", objects), viewpoints }
    }

    /// A scene from a real (or synthetic-world) object table and viewpoint positions.
    pub fn from_table(table: ObjectTable, viewpoints: Vec<(String, Point3<f64>)>) -> Self {
        Self { table, viewpoints }
    }

    /// The bounds of everything in the scene: every object's box corners and every camera.
    pub fn bounds(&self) -> Aabb {
        let points =
            self.table.objects().iter().flat_map(|o| o.bbox.corners()).chain(self.viewpoints.iter().map(|(_, p)| *p));
        let mut bounds: Option<Aabb> = None;
        for p in points {
            bounds = Some(match bounds {
                None => Aabb::new(p, p),
                Some(b) => Aabb::new(b.min.inf(&p), b.max.sup(&p)),
            });
        }
        bounds.unwrap_or_else(|| Aabb::new(Point3::origin(), Point3::origin()))
    }

    /// The perception input at viewpoint number `k` (modulo the number of viewpoints), time
    /// step `t`, heading `heading_rad`.
    pub fn input(&self, k: usize, t: u32, heading_rad: f64) -> PerceptionInput {
        let (viewpoint, position_in_world) = match self.viewpoints.get(k % self.viewpoints.len().max(1)) {
            Some((id, p)) => (id.clone(), *p),
            None => (String::new(), Point3::origin()),
        };
        PerceptionInput {
            scan: self.table.scan().to_string(),
            ideal: self.table.visible_from(&viewpoint).cloned().collect(),
            viewpoint,
            t,
            position_in_world,
            heading_rad,
            frames: vlnbound_core::Frames::default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_room_has_what_it_promises() {
        let s = Scene::room(30);
        assert_eq!(s.table.objects().len(), 30);
        assert_eq!(s.input(0, 0, 0.0).ideal.len(), 30, "viewpoint `all` sees every object");
        let partial = s.input(1, 1, 0.0).ideal.len();
        assert!(partial > 0 && partial < 30, "vp0 sees some objects: {partial}");
        let b = s.bounds();
        assert!(s.table.objects().iter().all(|o| b.contains(&o.bbox.center)));
        assert!(b.max.x > 11.0 && b.min.x < 1.0);
    }
}
