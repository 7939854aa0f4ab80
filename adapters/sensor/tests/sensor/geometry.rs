//! Geometry: exact depth, door gaps, floor, agreement with the house's own ray caster,
//! back-projection onto the surfaces hit, visible objects.

use nalgebra::{Point3, Vector3};
use vlnbound_core::heading_of;
use vlnbound_sensor::{
    NO_RETURN, PinholeIntrinsics, Sensor, SensorConfig, SensorScene, backproject, instance_pixel_counts,
    visible_objects,
};

use crate::common::{CAMERA, box_scene, house, house_turn, small_config};

#[test]
fn depth_of_a_box_face_straight_ahead_is_exact() {
    let (_, scene) = box_scene();
    let turn = Sensor::new(SensorConfig::default()).unwrap().render_turn(&scene, "boxes", "vp", &CAMERA).unwrap();
    let (f, t) = (&turn.frames[0], &turn.truth[0]);
    let mut hits = 0;
    for i in 0..f.depth_m.len() {
        if t.instance[i] == 0 {
            // Every pixel on the cabinet's near face has z-depth 3.5 m, exactly.
            assert!((f64::from(f.depth_m[i]) - 3.5).abs() < 1e-9, "pixel {i}: {}", f.depth_m[i]);
            hits += 1;
        }
    }
    // The face spans 2 m x 2 m at 3.5 m with fx = 80: about 46 x 46 pixels.
    assert!((1800..2400).contains(&hits), "{hits} pixels on the cabinet");
    // The chair is seen at heading 90 degrees (frame 10 of 40), not at heading 270.
    assert!(turn.truth[10].instance.contains(&1));
    assert!(!turn.truth[30].instance.contains(&1) && !turn.truth[30].instance.contains(&0));
}

#[test]
fn floor_is_seen_below_the_horizon_and_ceiling_above_at_exact_depths() {
    let (_, scene) = box_scene();
    let sensor = Sensor::new(SensorConfig::default()).unwrap();
    let turn = sensor.render_turn(&scene, "boxes", "vp", &CAMERA).unwrap();
    let floor = turn.class_names.iter().position(|c| c == "floor").unwrap() as i32;
    let ceiling = turn.class_names.iter().position(|c| c == "ceiling").unwrap() as i32;
    let k = sensor.intrinsics();
    let (f, t) = (&turn.frames[20], &turn.truth[20]); // heading 180: nothing but floor and ceiling
    for v in 0..k.height {
        for u in 0..k.width {
            let i = (v * k.width + u) as usize;
            let ray = k.ray_in_camera(u, v);
            let (expected_class, z) = if ray.y > 0.0 { (floor, 1.5 / ray.y) } else { (ceiling, 1.5 / -ray.y) };
            if z * ray.norm() > 10.0 {
                assert_eq!(t.class_id[i], NO_RETURN, "pixel ({u}, {v}) is out of range");
                continue;
            }
            assert_eq!(t.class_id[i], expected_class, "pixel ({u}, {v})");
            assert!((f64::from(f.depth_m[i]) - z).abs() < 1e-5 * z, "pixel ({u}, {v}): {} vs {z}", f.depth_m[i]);
        }
    }
    // The bottom row is floor in every frame of the synthetic house too.
    let turn = house_turn(small_config(), 0);
    let floor = turn.class_names.iter().position(|c| c == "floor").unwrap() as i32;
    let bottom =
        |t: &vlnbound_sensor::FrameTruth| t.class_id[t.class_id.len() - 80..].iter().filter(|&&c| c == floor).count();
    let floor_pixels: usize = turn.truth.iter().map(bottom).sum();
    // Viewpoint 0 stands about half a metre from a wall, which hides the floor in a third of the turn.
    assert!(floor_pixels > 8 * 80 / 5, "{floor_pixels} of 640 bottom-row pixels are floor");
}

#[test]
fn a_ray_through_a_door_gap_sees_the_next_room() {
    let h = house();
    let scene = SensorScene::from_synth_house(h).unwrap();
    let sensor = Sensor::new(SensorConfig { frames_per_turn: 40, ..small_config() }).unwrap();
    let wall = scene.class_names().iter().position(|c| c == "wall").unwrap() as i32;
    let g = h.geometry();
    assert!(!g.doors.is_empty());
    for (d, door) in g.doors.iter().enumerate() {
        let n = door.normal_xy;
        let camera = Point3::new(door.center_xy.x - 1.2 * n.x, door.center_xy.y - 1.2 * n.y, g.floor_z_m + 1.2);
        let turn = sensor.render_turn(&scene, h.scan(), "door", &camera).unwrap();
        let want = heading_of(n.x, n.y);
        let k = (want / std::f64::consts::TAU * 40.0).round() as usize % 40;
        let (f, t) = (&turn.frames[k], &turn.truth[k]);
        let centre = (30 * 80 + 40) as usize;
        assert_ne!(t.instance[centre], wall, "door {d}: the centre ray hits a wall");
        let p =
            backproject(f).unwrap().into_iter().find(|p| (p.v * 80 + p.u) as usize == centre).unwrap().point_in_world;
        let beyond = (p.x - door.center_xy.x) * n.x + (p.y - door.center_xy.y) * n.y;
        assert!(
            beyond > g.wall_thickness_m / 2.0,
            "door {d}: the centre ray stops {beyond} m past the wall's centre line"
        );
    }
}

#[test]
fn depth_agrees_with_the_house_ray_caster() {
    let h = house();
    let turn = house_turn(small_config(), 1);
    let k = PinholeIntrinsics::of_frame(&turn.frames[0]);
    let (mut agree, mut total) = (0, 0);
    for f in &turn.frames {
        let m = f.world_from_camera.rotation.to_rotation_matrix();
        for v in (0..k.height).step_by(3) {
            for u in (0..k.width).step_by(3) {
                let ray = k.ray_in_camera(u, v);
                let d = m * ray;
                let expected = h.cast_ray(&turn.position_in_world, &d, 10.0).map(|hit| hit.distance_m / ray.norm());
                let got = f64::from(f.depth_m[(v * k.width + u) as usize]);
                total += 1;
                match expected {
                    Some(z) if (got - z).abs() < 2e-3 => agree += 1,
                    None if got == 0.0 => agree += 1,
                    _ => {}
                }
            }
        }
    }
    // parry3d casts in f32; rays grazing a box edge may disagree.
    assert!(agree * 1000 >= total * 995, "{agree} of {total} rays agree");
}

#[test]
fn back_projected_points_lie_on_the_surfaces_hit() {
    let house_scene = SensorScene::from_synth_house(house()).unwrap();
    let (_, boxes) = box_scene();
    let box_turn = Sensor::new(small_config()).unwrap().render_turn(&boxes, "boxes", "vp", &CAMERA).unwrap();
    for (turn, scene) in [(house_turn(small_config(), 2), &house_scene), (box_turn, &boxes)] {
        let mut checked = 0;
        for (f, t) in turn.frames.iter().zip(&turn.truth) {
            for p in backproject(f).unwrap() {
                let inst = t.instance[(p.v * f.width + p.u) as usize];
                let gap = surface_gap(scene, inst as u32, &p.point_in_world);
                assert!(gap < 1e-6, "instance {inst}: point {:?} is {gap} m off its surface", p.point_in_world);
                checked += 1;
            }
        }
        assert!(checked > 1000);
    }
}

/// Distance from `p` to the nearest surface of instance `inst` (its box or plane).
fn surface_gap(scene: &SensorScene, inst: u32, p: &Point3<f64>) -> f64 {
    let plane = scene.planes().iter().filter(|pl| pl.instance == inst).map(|pl| (p.z - pl.z_m).abs());
    let boxes = scene.solids().iter().filter(|s| s.instance == inst).map(|s| {
        let local = s.bbox.rotation.inverse() * (p - s.bbox.center);
        let h = s.bbox.half_size();
        // On the surface: inside or on every slab and on at least one face.
        let outside = Vector3::from_fn(|k, _| (local[k].abs() - h[k]).max(0.0)).norm();
        let to_face = (0..3).map(|k| (local[k].abs() - h[k]).abs()).fold(f64::INFINITY, f64::min);
        outside.max(to_face)
    });
    plane.chain(boxes).fold(f64::INFINITY, f64::min)
}

#[test]
fn pixel_counts_and_visible_objects_match_the_images() {
    let turn = house_turn(small_config(), 0);
    let counts = instance_pixel_counts(&turn);
    let total: u64 = counts.iter().map(|c| c.pixels).sum();
    let hits = turn.truth.iter().flat_map(|t| &t.instance).filter(|&&i| i >= 0).count() as u64;
    assert_eq!(total, hits);
    let scene = SensorScene::from_synth_house(house()).unwrap();
    for c in &counts {
        let manual = turn.truth.iter().flat_map(|t| &t.instance).filter(|&&i| i == c.instance).count() as u64;
        assert_eq!(manual, c.pixels);
        assert_eq!(c.object_index.is_some(), (c.instance as u32) < turn.object_count);
    }
    // Class images agree with the instances' classes.
    for t in &turn.truth {
        for (i, c) in t.instance.iter().zip(&t.class_id) {
            let want = if *i < 0 { NO_RETURN } else { scene.instances()[*i as usize].class_id as i32 };
            assert_eq!(*c, want);
        }
    }
    let seen = visible_objects(&turn, 1);
    assert!(!seen.is_empty());
    assert!(seen.windows(2).all(|w| w[0] < w[1]) && seen.iter().all(|&i| i < turn.object_count));
    let strict = visible_objects(&turn, 50);
    assert!(strict.iter().all(|i| seen.contains(i)) && strict.len() <= seen.len());
    assert!(visible_objects(&turn, u64::MAX).is_empty());
    // Doors are openings: never seen.
    let table = house().objects();
    assert!(seen.iter().all(|&i| table.objects()[i as usize].raw_name != "door"));
}
