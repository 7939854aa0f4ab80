//! Random evaluation cases for the reference and property tests.
#![allow(dead_code)] // each test binary uses a part

use rand::Rng;
use rand::seq::{IndexedRandom, SliceRandom};
use serde_json::{Value, json};
use vlnbound_perception_eval::{AxisBox, ClassEntry, GroundTruth, GtScene, PredInstance, PredScene, Predictions};

/// A generated case: both files, plus each scene's instances (id, point indices).
pub struct Case {
    pub gt: GroundTruth,
    pub preds: Predictions,
    pub instances: Vec<Vec<(u32, Vec<u32>)>>,
}

fn sorted(mut v: Vec<u32>) -> Vec<u32> {
    v.sort_unstable();
    v.dedup();
    v
}

fn box_of(points: &[[f64; 3]], idx: &[u32]) -> AxisBox {
    AxisBox::around(idx.iter().map(|&i| points[i as usize])).unwrap()
}

fn jitter_box(rng: &mut impl Rng, b: &AxisBox) -> [f64; 6] {
    let mut out = [0.0; 6];
    for k in 0..3 {
        let e = (b.max[k] - b.min[k]).max(0.05);
        let (lo, hi) = (b.min[k] + rng.random_range(-0.3..0.3) * e, b.max[k] + rng.random_range(-0.3..0.3) * e);
        out[k] = lo.min(hi);
        out[k + 3] = lo.max(hi);
    }
    out
}

/// A scene of instances with scattered point indices; some tiny, some void, some groups.
fn random_scene(rng: &mut impl Rng, name: String, gt_classes: &[u32]) -> (GtScene, Vec<(u32, Vec<u32>)>) {
    let mut ids: Vec<u32> = vec![0; rng.random_range(50..300)];
    let mut boxes = vec![None; ids.len()];
    let mut next = [0u32; 64];
    for _ in 0..rng.random_range(0..=8) {
        let roll = rng.random::<f64>();
        let id = if roll < 0.75 && !gt_classes.is_empty() {
            let class = *gt_classes.choose(rng).unwrap();
            next[class as usize] += 1;
            1000 * class + next[class as usize]
        } else if roll < 0.9 {
            1000 * rng.random_range(41..46) + rng.random_range(0..999)
        } else {
            rng.random_range(1..999) // a group id
        };
        let n = if rng.random_bool(0.2) { rng.random_range(10..100) } else { rng.random_range(100..400) };
        let center: [f64; 3] = std::array::from_fn(|_| rng.random_range(0.0..10.0));
        let half: [f64; 3] = std::array::from_fn(|_| rng.random_range(0.2..1.0));
        for _ in 0..n {
            ids.push(id);
            boxes.push(Some((center, half)));
        }
    }
    let mut order: Vec<usize> = (0..ids.len()).collect();
    order.shuffle(rng);
    let ids: Vec<u32> = order.iter().map(|&i| ids[i]).collect();
    let points: Vec<[f64; 3]> = order
        .iter()
        .map(|&i| match boxes[i] {
            Some((c, h)) => std::array::from_fn(|k| c[k] + rng.random_range(-h[k]..h[k])),
            None => std::array::from_fn(|_| rng.random_range(0.0..10.0)),
        })
        .collect();
    let mut members: std::collections::BTreeMap<u32, Vec<u32>> = Default::default();
    for (i, &id) in ids.iter().enumerate() {
        if id != 0 {
            members.entry(id).or_default().push(i as u32);
        }
    }
    let scene = GtScene { scene_id: name, num_points: ids.len(), instance_ids: ids, points: Some(points) };
    (scene, members.into_iter().collect())
}

fn random_preds(
    rng: &mut impl Rng,
    gt: &GtScene,
    instances: &[(u32, Vec<u32>)],
    labels: &[String],
    names: &[(u32, String)],
) -> PredScene {
    let points = gt.points.as_ref().unwrap();
    let n = gt.num_points as u32;
    let mut out: Vec<PredInstance> = Vec::new();
    let label_of = |rng: &mut _, id: u32| -> String {
        let own = names.iter().find(|(c, _)| *c == id / 1000 && id >= 1000).map(|(_, name)| name.clone());
        match own {
            Some(name) if Rng::random_bool(rng, 0.8) => name,
            _ => labels.choose(rng).unwrap().clone(),
        }
    };
    for (id, idx) in instances {
        if !rng.random_bool(0.7) {
            continue;
        }
        for _ in 0..rng.random_range(1..=3) {
            let keep = rng.random_range(0.2..1.0);
            let mut mask: Vec<u32> = idx.iter().copied().filter(|_| rng.random_bool(keep)).collect();
            let extra = rng.random_range(0..=idx.len() / 2);
            mask.extend((0..extra).map(|_| rng.random_range(0..n)));
            if let (true, Some(prev)) = (rng.random_bool(0.2), out.last()) {
                mask = prev.mask.clone().unwrap_or_default(); // an exact tie in overlap
            }
            let bbox = jitter_box(rng, &box_of(points, idx));
            let label = label_of(rng, *id);
            out.push(PredInstance { label, score: rng.random(), bbox, mask: Some(sorted(mask)) });
        }
    }
    for _ in 0..rng.random_range(0..=3) {
        let size = rng.random_range(20..300);
        let mask = sorted((0..size).map(|_| rng.random_range(0..n)).collect());
        let bbox = jitter_box(rng, &box_of(points, &mask));
        out.push(PredInstance {
            label: labels.choose(rng).unwrap().clone(),
            score: rng.random(),
            bbox,
            mask: Some(mask),
        });
    }
    for p in &mut out {
        if rng.random_bool(0.1) {
            p.mask = None; // box-only prediction
        }
    }
    out.shuffle(rng);
    PredScene { scene_id: gt.scene_id.clone(), instances: out }
}

/// A case with several scenes and classes, classes without GT or without predictions.
pub fn random_case(rng: &mut impl Rng, _min_region_size: usize) -> Case {
    let mut ids: Vec<u32> = (1..=40).collect();
    ids.shuffle(rng);
    ids.truncate(rng.random_range(2..=5));
    let with_zero = rng.random_bool(0.2);
    let gt_classes: Vec<u32> = ids.iter().copied().filter(|_| rng.random_bool(0.8)).collect();
    let pred_ids: Vec<u32> = ids.iter().copied().filter(|_| rng.random_bool(0.8)).collect();
    let mut labels: Vec<String> = pred_ids.iter().map(|c| format!("c{c}")).collect();
    if labels.is_empty() {
        labels.push(format!("c{}", ids[0]));
    }
    if with_zero {
        ids.push(0);
    }
    let names: Vec<(u32, String)> = ids.iter().map(|&c| (c, format!("c{c}"))).collect();
    let classes = names.iter().map(|(id, name)| ClassEntry { id: *id, name: name.clone() }).collect();
    let mut scenes = Vec::new();
    let mut pred_scenes = Vec::new();
    let mut instances = Vec::new();
    for s in 0..rng.random_range(1..=4) {
        let (scene, members) = random_scene(rng, format!("scene{s:04}"), &gt_classes);
        pred_scenes.push(random_preds(rng, &scene, &members, &labels, &names));
        scenes.push(scene);
        instances.push(members);
    }
    if !pred_scenes.iter().any(|s| s.instances.iter().any(|p| p.mask.is_some())) {
        let mask: Vec<u32> = (0..scenes[0].num_points as u32).take(120).collect();
        let label = labels[0].clone();
        pred_scenes[0].instances.push(PredInstance {
            label,
            score: 0.5,
            bbox: [0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
            mask: Some(mask),
        });
    }
    let gt = GroundTruth { classes, scenes, source: "generated-gt".into() };
    let preds = Predictions { scenes: pred_scenes, source: "generated-preds".into() };
    Case { gt, preds, instances }
}

impl Case {
    fn class_id(&self, label: &str) -> u32 {
        self.gt.classes.iter().find(|c| c.name == label).unwrap().id
    }

    /// The case as `scripts/reference/mmdet3d_ap.py` reads it.
    pub fn reference_json(&self, min_region_size: usize) -> Value {
        let class_ids: Vec<u32> = self.gt.classes.iter().map(|c| c.id).collect();
        let class_names: Vec<&str> = self.gt.classes.iter().map(|c| c.name.as_str()).collect();
        let mut inst_scenes = Vec::new();
        let mut box_scenes = Vec::new();
        for ((gt, preds), members) in self.gt.scenes.iter().zip(&self.preds.scenes).zip(&self.instances) {
            let masked: Vec<Value> = preds
                .instances
                .iter()
                .filter_map(|p| {
                    p.mask.as_ref().map(|m| json!({"label_id": self.class_id(&p.label), "conf": p.score, "mask": m}))
                })
                .collect();
            inst_scenes.push(json!({"gt_ids": gt.instance_ids, "preds": masked}));
            let points = gt.points.as_ref().unwrap();
            let gt_boxes: Vec<Value> = members
                .iter()
                .filter(|(id, _)| *id >= 1000 && class_ids.contains(&(id / 1000)))
                .map(|(id, idx)| {
                    let b = box_of(points, idx);
                    json!({"label": id / 1000, "box": [b.min[0], b.min[1], b.min[2], b.max[0], b.max[1], b.max[2]]})
                })
                .collect();
            let pred_boxes: Vec<Value> = preds
                .instances
                .iter()
                .map(|p| json!({"label": self.class_id(&p.label), "score": p.score, "box": p.bbox}))
                .collect();
            box_scenes.push(json!({"gt": gt_boxes, "pred": pred_boxes}));
        }
        json!({
            "instance": {"class_ids": class_ids, "class_names": class_names, "min_region_size": min_region_size, "scenes": inst_scenes},
            "box": {"class_ids": class_ids, "class_names": class_names, "scenes": box_scenes},
        })
    }
}
