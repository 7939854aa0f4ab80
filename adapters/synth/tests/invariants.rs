//! Invariants of generated houses, checked independently of the generator's own tests: over
//! 50 seeds, every graph is connected, no edge crosses a wall or furniture, no two objects
//! overlap, doors are thin across their wall, observations follow the range and line-of-sight
//! rule, every path is a shortest path, and every instruction names two landmarks that the
//! path's viewpoints observe.

use std::collections::BTreeSet;

use nalgebra::{Point3, Vector3};
use parry3d::query::intersection_test;
use parry3d::shape::Cuboid;
use vlnbound_core::OrientedBox;
use vlnbound_synth::{House, MAX_PATH_M, MAX_PATH_VIEWPOINTS, MIN_PATH_M, MIN_PATH_VIEWPOINTS, SynthConfig, World};

/// Whether the segment `a`-`b` passes through the interior of `b0` (slab test in the box frame,
/// the box shrunk by `shrink` metres per side).
fn segment_hits_box(a: &Point3<f64>, b: &Point3<f64>, bx: &OrientedBox, shrink: f64) -> bool {
    let inv = bx.rotation.inverse();
    let (p, q) = (inv * (a - bx.center), inv * (b - bx.center));
    let d = q - p;
    let h = bx.half_size().map(|v| v - shrink);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for i in 0..3 {
        if d[i].abs() < 1e-15 {
            if p[i].abs() >= h[i] {
                return false;
            }
            continue;
        }
        let (mut s0, mut s1) = ((-h[i] - p[i]) / d[i], (h[i] - p[i]) / d[i]);
        if s0 > s1 {
            std::mem::swap(&mut s0, &mut s1);
        }
        t0 = t0.max(s0);
        t1 = t1.min(s1);
        if t0 >= t1 {
            return false;
        }
    }
    true
}

fn parry_box(b: &OrientedBox, shrink: f64) -> (nalgebra::Isometry3<f32>, Cuboid) {
    let q = nalgebra::UnitQuaternion::from_rotation_matrix(&b.rotation).cast::<f32>();
    let t = nalgebra::Translation3::new(b.center.x as f32, b.center.y as f32, b.center.z as f32);
    (nalgebra::Isometry3::from_parts(t, q), Cuboid::new(b.half_size().map(|v| (v - shrink) as f32)))
}

fn overlap(a: &OrientedBox, b: &OrientedBox) -> bool {
    // Shrunk by 1 mm: touching (a monitor on a desk, a door in its opening) is allowed.
    let (ia, sa) = parry_box(a, 1e-3);
    let (ib, sb) = parry_box(b, 1e-3);
    intersection_test(&ia, &sa, &ib, &sb).unwrap()
}

fn closest_distance(b: &OrientedBox, p: &Point3<f64>) -> f64 {
    b.distance_to(p)
}

/// Landmark names (raw names, longest first) found as whole phrases in `text`.
fn named_landmarks(text: &str, names: &BTreeSet<String>) -> BTreeSet<String> {
    let mut text = format!(" {} ", text.to_lowercase().replace(['.', ','], " "));
    let mut sorted: Vec<&String> = names.iter().collect();
    sorted.sort_by_key(|n| std::cmp::Reverse(n.len()));
    let mut found = BTreeSet::new();
    for n in sorted {
        let pat = format!(" {n} ");
        if text.contains(&pat) {
            found.insert(n.clone());
            text = text.replace(&pat, " | ");
        }
    }
    found
}

fn check_house(h: &House) {
    let scan = h.scan();
    let g = h.graph();
    let geo = h.geometry();
    let objs = h.objects().objects();
    assert!(g.len() >= 10, "{scan}: {} viewpoints", g.len());
    assert_eq!(g.component_count(), 1, "{scan}: graph not connected");
    let rooms_with_vp: BTreeSet<usize> = h.viewpoints().iter().map(|v| v.room).collect();
    assert_eq!(rooms_with_vp.len(), geo.rooms.len(), "{scan}: a room has no viewpoint");

    // Viewpoints: camera height about 1.5 m, on free floor, inside their room.
    let furniture: Vec<&OrientedBox> = objs.iter().filter(|o| o.category != "door").map(|o| &o.bbox).collect();
    for v in h.viewpoints() {
        let p = v.position_in_world;
        assert!(
            (p.z - geo.floor_z_m - v.height_m).abs() < 1e-6 && (v.height_m - 1.5).abs() <= 0.05,
            "{scan}: height of {}",
            v.id
        );
        assert!(geo.rooms[v.room].contains_xy(p.x, p.y, 0.3), "{scan}: {} not inside its room", v.id);
        let foot = Point3::new(p.x, p.y, geo.floor_z_m + 0.5);
        assert!(furniture.iter().all(|b| !b.contains(&foot)), "{scan}: {} stands in furniture", v.id);
    }

    // Edges: the straight segment at knee and chest height crosses no wall and no furniture
    // that reaches that height.
    for a in 0..g.len() as u32 {
        for &(b, _) in g.neighbors(a) {
            if b < a {
                continue;
            }
            for z in [0.3, 1.0, 1.7] {
                let (pa, pb) = (g.position(a), g.position(b));
                let (sa, sb) = (Point3::new(pa.x, pa.y, geo.floor_z_m + z), Point3::new(pb.x, pb.y, geo.floor_z_m + z));
                for w in &geo.walls {
                    assert!(
                        !segment_hits_box(&sa, &sb, w, 1e-4),
                        "{scan}: edge {}-{} crosses a wall at z={z}",
                        g.id(a),
                        g.id(b)
                    );
                }
                for f in &furniture {
                    assert!(
                        !segment_hits_box(&sa, &sb, f, 1e-4),
                        "{scan}: edge {}-{} crosses furniture at z={z}",
                        g.id(a),
                        g.id(b)
                    );
                }
            }
        }
    }

    // Objects: valid boxes, no interpenetration among themselves or with walls.
    for (i, a) in objs.iter().enumerate() {
        a.bbox.validate().unwrap();
        for b in &objs[i + 1..] {
            assert!(
                !overlap(&a.bbox, &b.bbox),
                "{scan}: objects {} ({}) and {} ({}) overlap",
                a.id,
                a.raw_name,
                b.id,
                b.raw_name
            );
            // Core's exact intersection volume agrees: at most rounding-level contact.
            let v = vlnbound_core::geometry::intersection_volume(&a.bbox, &b.bbox);
            assert!(v < 1e-6, "{scan}: objects {} and {} share {v} m3", a.id, b.id);
        }
        for w in &geo.walls {
            assert!(!overlap(&a.bbox, w), "{scan}: object {} ({}) is inside a wall", a.id, a.raw_name);
        }
    }

    // Doors: the thinnest axis is horizontal and across the wall (the Through skill's normal).
    for d in &geo.doors {
        let o = &objs[d.object];
        assert_eq!(o.category, "door");
        let j = (0..3).min_by(|&x, &y| o.bbox.size[x].total_cmp(&o.bbox.size[y])).unwrap();
        let n = o.bbox.axis(j);
        assert!(
            n.z.abs() < 1e-9 && (n.x * d.normal_xy.x + n.y * d.normal_xy.y).abs() > 1.0 - 1e-9,
            "{scan}: door {} normal",
            o.id
        );
        assert!(o.bbox.size[j] < 0.5 * d.width_m);
    }

    // Observations: within 3 m of the camera (closest point), and a wall-free line of sight to
    // the centre or just inside the closest point; every object in the viewpoint's own room
    // within 2 m is observed (rooms are convex, so nothing blocks it).
    for (vi, v) in h.viewpoints().iter().enumerate() {
        let cam = v.position_in_world;
        let seen: BTreeSet<u32> = h.objects().visible_indices(&v.id).iter().copied().collect();
        for &i in &seen {
            let b = &objs[i as usize].bbox;
            assert!(closest_distance(b, &cam) <= 3.0 + 1e-9, "{scan}: {} sees object {} beyond 3 m", v.id, i);
            let blocked = |t: &Point3<f64>| geo.walls.iter().any(|w| segment_hits_box(&cam, t, w, 1e-3));
            let local = b.rotation.inverse() * (cam - b.center);
            let near = b.center + b.rotation * local.zip_map(&b.half_size(), |x, hh| x.clamp(-hh, hh));
            let inside = near + (b.center - near) * 0.05;
            assert!(!blocked(&b.center) || !blocked(&inside), "{scan}: {} sees object {} through a wall", v.id, i);
        }
        for (i, o) in objs.iter().enumerate() {
            if h.object_room(i) == Some(v.room) && closest_distance(&o.bbox, &cam) <= 2.0 {
                assert!(
                    seen.contains(&(i as u32)),
                    "{scan}: {} misses object {} ({}) in its room",
                    v.id,
                    o.id,
                    o.raw_name
                );
            }
        }
        assert!(h.mutually_visible(vi, vi));
    }

    // Paths: shortest, 4-7 viewpoints, 5-20 m, across rooms; instructions name two observed
    // landmarks.
    assert!(!h.paths().is_empty(), "{scan}: no paths");
    let mut seen_pairs = BTreeSet::new();
    for p in h.paths() {
        let idx: Vec<u32> = p.path.iter().map(|id| g.index_of(id).unwrap()).collect();
        assert!(
            (MIN_PATH_VIEWPOINTS..=MAX_PATH_VIEWPOINTS).contains(&idx.len()),
            "path {}: {} viewpoints",
            p.path_id,
            idx.len()
        );
        let len: f64 =
            idx.windows(2).map(|w| g.edge_length(w[0], w[1]).expect("consecutive viewpoints share an edge")).sum();
        let shortest = g.distance(idx[0], idx[idx.len() - 1]);
        assert!((len - shortest).abs() < 1e-9, "path {}: length {len} but shortest {shortest}", p.path_id);
        assert!((p.distance_m - shortest).abs() < 1e-6, "path {}: distance field", p.path_id);
        assert!((MIN_PATH_M..=MAX_PATH_M).contains(&shortest), "path {}: {shortest} m", p.path_id);
        let room = |i: u32| h.viewpoints()[i as usize].room;
        assert_ne!(room(idx[0]), room(idx[idx.len() - 1]), "path {}: start and goal in one room", p.path_id);
        assert!(seen_pairs.insert((idx[0], idx[idx.len() - 1])), "path {}: duplicate", p.path_id);
        assert!((0.0..std::f64::consts::TAU).contains(&p.heading_rad));
        let observed: BTreeSet<String> = p
            .path
            .iter()
            .flat_map(|vp| h.objects().visible_from(vp))
            .filter(|o| o.category != "door")
            .map(|o| o.raw_name.clone())
            .collect();
        assert_eq!(p.instructions.len(), 3);
        let distinct: BTreeSet<&String> = p.instructions.iter().collect();
        assert_eq!(distinct.len(), 3, "path {}: instructions repeat", p.path_id);
        for text in &p.instructions {
            let named = named_landmarks(text, &observed);
            assert!(named.len() >= 2, "path {}: `{text}` names {named:?} of observed {observed:?}", p.path_id);
        }
    }
}

#[test]
fn invariants_hold_over_50_seeds() {
    let mut rooms = 0;
    let mut paths = 0;
    for seed in 0..50u64 {
        let w =
            World::generate(&SynthConfig { seed, houses: 1, paths_per_house: 6, ..SynthConfig::default() }).unwrap();
        for h in w.houses() {
            check_house(h);
            rooms += h.geometry().rooms.len();
            paths += h.paths().len();
        }
    }
    assert!(rooms >= 50 * 5, "houses have at least 5 rooms on average: {rooms}");
    assert!(paths >= 50 * 5, "most houses reach the path target: {paths}");
}

#[test]
fn houses_that_ran_out_of_layout_attempts_are_built() {
    // Regression: these houses failed with "no layout gave a connected graph reaching every
    // room in 12 attempts" (11 to 12 rejected plans in a row).
    for (seed, k) in [(11u64, 25u32), (1, 57), (4, 54)] {
        let cfg = SynthConfig { seed, paths_per_house: 6, ..SynthConfig::default() };
        let h = World::generate_house(&cfg, k).unwrap_or_else(|e| panic!("seed {seed} house {k}: {e}"));
        check_house(&h);
    }
}

#[test]
fn houses_are_varied() {
    let w =
        World::generate(&SynthConfig { seed: 3, houses: 12, paths_per_house: 4, ..SynthConfig::default() }).unwrap();
    let kinds: BTreeSet<_> = w.houses().iter().flat_map(|h| h.geometry().rooms.iter().map(|r| r.kind)).collect();
    assert_eq!(kinds.len(), 8, "every room kind appears in 12 houses: {kinds:?}");
    let names: BTreeSet<_> =
        w.houses().iter().flat_map(|h| h.objects().objects().iter().map(|o| o.raw_name.clone())).collect();
    assert!(names.len() >= 30, "{} object kinds", names.len());
    let plans: BTreeSet<String> = w
        .houses()
        .iter()
        .map(|h| {
            format!(
                "{:?}",
                h.geometry().rooms.iter().map(|r| (r.kind, (r.area_m2() * 10.0) as i64)).collect::<Vec<_>>()
            )
        })
        .collect();
    assert_eq!(plans.len(), 12, "every house has its own plan");
}

#[test]
fn house_k_does_not_depend_on_the_number_of_houses() {
    let small = World::generate(&SynthConfig { seed: 9, houses: 2, ..SynthConfig::default() }).unwrap();
    let large = World::generate(&SynthConfig { seed: 9, houses: 6, ..SynthConfig::default() }).unwrap();
    for (a, b) in small.houses().iter().zip(large.houses()) {
        assert_eq!(a.objects(), b.objects());
        assert_eq!(a.paths(), b.paths());
        assert_eq!(a.graph().ids(), b.graph().ids());
    }
}

#[test]
fn rays_hit_walls_and_furniture() {
    let w = World::generate(&SynthConfig { seed: 5, houses: 1, paths_per_house: 1, ..SynthConfig::default() }).unwrap();
    let h = &w.houses()[0];
    let v = &h.viewpoints()[0];
    let mut kinds = BTreeSet::new();
    // A full turn of 40 horizontal rays and a downward ray from the first viewpoint.
    for k in 0..40 {
        let a = k as f64 * std::f64::consts::TAU / 40.0;
        let hit =
            h.cast_ray(&v.position_in_world, &Vector3::new(a.sin(), a.cos(), -0.2), 50.0).expect("a closed house");
        assert!(hit.distance_m > 0.25 && hit.distance_m < 30.0);
        kinds.insert(format!("{:?}", hit.surface).split('(').next().unwrap().to_string());
    }
    let down = h.cast_ray(&v.position_in_world, &Vector3::new(0.0, 0.0, -1.0), 5.0).unwrap();
    assert_eq!(down.surface, vlnbound_synth::Surface::Floor);
    assert!((down.distance_m - v.height_m).abs() < 1e-6);
    assert!(kinds.contains("Wall"), "{kinds:?}");
}
