use super::*;

fn settings() -> InstanceSettings {
    InstanceSettings { stride: 1, min_points: 2, score_threshold: 0.3, voxel_m: 0.05, merge_threshold: 0.25 }
}

/// A 6 x 1 grid of points at depth 2 m, x = 0.0 .. 0.5 m.
fn strip() -> FramePoints {
    let n = 6;
    FramePoints {
        grid: (n, 1),
        cell_point: (0..n as u32).collect(),
        cell: (0..n as u32).collect(),
        pixel: (0..n as u32).collect(),
        point_in_world: (0..n).map(|i| [i as f32 * 0.1, 2.0, 1.0]).collect(),
        depth_m: vec![2.0; n],
        features: Vec::new(),
        segment: Vec::new(),
    }
}

#[test]
fn a_frame_splits_where_the_class_changes_and_drops_void_and_weak_regions() {
    let points = strip();
    // void, chair x3, table x2 (weak)
    let labels = [0, 1, 1, 1, 2, 2];
    let scores = [0.9, 0.8, 0.6, 0.7, 0.2, 0.25];
    let found = frame_instances(&points, &labels, &scores, &[true, false, false], &settings());
    assert_eq!(found.len(), 1, "{found:?}");
    let chair = &found[0];
    assert_eq!((chair.class, chair.points), (1, 3));
    assert!((chair.score - 0.7).abs() < 1e-6);
    assert_eq!(chair.min, [0.1, 2.0, 1.0]);
    assert!((chair.max[0] - 0.3).abs() < 1e-6);
}

#[test]
fn a_depth_jump_separates_one_class_into_two_instances() {
    let mut points = strip();
    points.depth_m[3] = 3.0;
    points.depth_m[4] = 3.0;
    points.depth_m[5] = 3.0;
    let found = frame_instances(&points, &[1; 6], &[0.9; 6], &[true, false], &settings());
    assert_eq!(found.iter().map(|i| i.points).collect::<Vec<_>>(), vec![3, 3]);
}

fn block(class: u32, x0: f32, x1: f32, score: f32) -> Instance {
    let voxels: Vec<[i32; 3]> = ((x0 / 0.05).floor() as i32..(x1 / 0.05).floor() as i32).map(|x| [x, 0, 0]).collect();
    Instance {
        class,
        score,
        merges: 1,
        points: voxels.len() as u32,
        voxels,
        min: [x0, 0.0, 0.0],
        max: [x1, 0.04, 0.04],
    }
}

#[test]
fn partial_views_of_one_object_merge_and_average_their_scores() {
    let mut map = vec![block(1, 0.0, 1.0, 0.9)];
    let slots = merge_into(&mut map, vec![block(1, 0.5, 1.5, 0.5), block(2, 0.5, 1.5, 0.5)], &settings());
    assert_eq!(slots, vec![0, 1]);
    assert_eq!(map.len(), 2, "another class never merges");
    assert_eq!((map[0].merges, map[0].min[0], map[0].max[0]), (2, 0.0, 1.5));
    assert!((map[0].score - 0.7).abs() < 1e-6);
    assert_eq!(map[0].voxels.len(), 30);
}

#[test]
fn separate_objects_of_one_class_stay_apart() {
    let mut map = vec![block(1, 0.0, 1.0, 0.9)];
    merge_into(&mut map, vec![block(1, 2.0, 3.0, 0.9)], &settings());
    assert_eq!(map.len(), 2);
    assert_eq!(merge_score(&map[0], &map[1], 0.05), 0.0);
}

#[test]
fn hungarian_gives_each_map_instance_at_most_one_incoming() {
    // Two incoming halves both overlap the one map instance: only the better one merges.
    let mut map = vec![block(1, 0.0, 1.0, 0.9)];
    let slots = merge_into(&mut map, vec![block(1, 0.0, 0.6, 0.9), block(1, 0.8, 1.0, 0.9)], &settings());
    assert_eq!(slots.len(), 2);
    assert_ne!(slots[0], slots[1]);
    assert_eq!(map.len(), 2);
}
