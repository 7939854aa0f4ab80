//! Instances: per frame, the connected regions of one predicted class (ESAM's per-frame masks);
//! then their online merge across the frames of a turn and across the time nodes of an episode.

use serde::{Deserialize, Serialize};

use crate::features::FramePoints;
use crate::grid::{UnionFind, continuous};
use crate::hungarian;

/// One instance: a class, a score and the voxels its points fall in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Instance {
    /// Class index of the model.
    pub class: u32,
    /// Mean score (per-frame: the mean point score; merged: the mean over merges).
    pub score: f32,
    /// Merges so far (1 for a per-frame instance).
    pub merges: u32,
    /// Sampled points behind it.
    pub points: u32,
    /// Occupied voxels (integer coordinates at the merge voxel size), sorted, unique.
    pub voxels: Vec<[i32; 3]>,
    /// Axis-aligned bounds of its points, world frame, metres.
    pub min: [f32; 3],
    /// See `min`.
    pub max: [f32; 3],
}

/// Settings of instance extraction and merging.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InstanceSettings {
    /// Grid stride the points were sampled at (connectivity tolerance).
    pub stride: usize,
    /// Per-frame instances with fewer points are dropped.
    pub min_points: usize,
    /// Per-frame instances with a lower mean score are dropped.
    pub score_threshold: f32,
    /// Voxel size of the overlap test, metres.
    pub voxel_m: f64,
    /// Two instances of one class merge when their overlap reaches this.
    pub merge_threshold: f64,
}

/// The instances of one frame: 4-connected regions of one non-void class over depth-continuous
/// grid neighbours, with enough points and score.
pub fn frame_instances(
    points: &FramePoints,
    labels: &[i64],
    scores: &[f32],
    is_void: &[bool],
    s: &InstanceSettings,
) -> Vec<Instance> {
    let n = points.len();
    let (gw, gh) = points.grid;
    let (labels, scores) = &smooth_by_superpoint(points, labels, scores);
    let mut uf = UnionFind::new(n);
    let object = |i: usize| !is_void.get(labels[i] as usize).copied().unwrap_or(true);
    for i in 0..n {
        if !object(i) {
            continue;
        }
        let c = points.cell[i] as usize;
        let (u, v) = (c % gw, c / gw);
        for (du, dv) in [(1, 0), (0, 1)] {
            let (nu, nv) = (u + du, v + dv);
            if nu >= gw || nv >= gh {
                continue;
            }
            let j = points.cell_point[nv * gw + nu];
            if j == u32::MAX {
                continue;
            }
            let j = j as usize;
            if labels[j] == labels[i] && continuous(points.depth_m[i], points.depth_m[j], s.stride) {
                uf.union(i, j);
            }
        }
    }
    let region = uf.labels();
    let k = region.iter().map(|&r| r as usize + 1).max().unwrap_or(0);
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); k];
    for i in 0..n {
        if object(i) {
            members[region[i] as usize].push(i);
        }
    }
    members
        .into_iter()
        .filter(|m| m.len() >= s.min_points.max(1))
        .filter_map(|m| {
            let score = m.iter().map(|&i| scores[i]).sum::<f32>() / m.len() as f32;
            (score >= s.score_threshold).then(|| instance_of(points, &m, labels[m[0]] as u32, score, s.voxel_m))
        })
        .collect()
}

/// Each superpoint takes the class most of its points have (ties: the lower index) and their
/// mean score for it: a surface is one thing, so per-point label noise does not split it.
fn smooth_by_superpoint(points: &FramePoints, labels: &[i64], scores: &[f32]) -> (Vec<i64>, Vec<f32>) {
    if points.segment.len() != labels.len() {
        return (labels.to_vec(), scores.to_vec());
    }
    let k = points.segment.iter().map(|&s| s as usize + 1).max().unwrap_or(0);
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); k];
    for (i, &s) in points.segment.iter().enumerate() {
        members[s as usize].push(i);
    }
    let (mut out_l, mut out_s) = (labels.to_vec(), scores.to_vec());
    let mut votes: Vec<(i64, u32, f32)> = Vec::new();
    for m in members.iter().filter(|m| m.len() > 1) {
        votes.clear();
        for &i in m {
            match votes.iter_mut().find(|v| v.0 == labels[i]) {
                Some(v) => {
                    v.1 += 1;
                    v.2 += scores[i];
                }
                None => votes.push((labels[i], 1, scores[i])),
            }
        }
        let best = votes.iter().fold(votes[0], |b, v| if v.1 > b.1 || (v.1 == b.1 && v.0 < b.0) { *v } else { b });
        // The mean score of the winning class, scaled by its share of the superpoint.
        let score = best.2 / best.1 as f32 * best.1 as f32 / m.len() as f32;
        for &i in m {
            out_l[i] = best.0;
            out_s[i] = score;
        }
    }
    (out_l, out_s)
}

fn instance_of(points: &FramePoints, members: &[usize], class: u32, score: f32, voxel_m: f64) -> Instance {
    let (mut min, mut max) = ([f32::MAX; 3], [f32::MIN; 3]);
    let mut voxels: Vec<[i32; 3]> = Vec::with_capacity(members.len());
    for &i in members {
        let p = points.point_in_world[i];
        for a in 0..3 {
            min[a] = min[a].min(p[a]);
            max[a] = max[a].max(p[a]);
        }
        voxels.push(p.map(|x| (f64::from(x) / voxel_m).floor() as i32));
    }
    voxels.sort_unstable();
    voxels.dedup();
    Instance { class, score, merges: 1, points: members.len() as u32, voxels, min, max }
}

/// The merge score of two instances: 0 across classes or without box overlap, else the larger
/// of their box IoU and their voxel overlap (shared voxels over the smaller set): partial views
/// of one object overlap in voxels long before their boxes agree.
pub fn merge_score(a: &Instance, b: &Instance, voxel_m: f64) -> f64 {
    if a.class != b.class {
        return 0.0;
    }
    let pad = voxel_m as f32;
    let mut inter = 1.0f64;
    for k in 0..3 {
        let lo = a.min[k].max(b.min[k]) - pad;
        let hi = a.max[k].min(b.max[k]) + pad;
        if hi <= lo {
            return 0.0;
        }
        inter *= f64::from(hi - lo);
    }
    let vol = |x: &Instance| (0..3).map(|k| f64::from(x.max[k] - x.min[k]) + 2.0 * voxel_m).product::<f64>();
    let iou = inter / (vol(a) + vol(b) - inter).max(1e-12);
    let shared = shared_voxels(&a.voxels, &b.voxels);
    let overlap = shared as f64 / a.voxels.len().min(b.voxels.len()).max(1) as f64;
    iou.min(1.0).max(overlap)
}

fn shared_voxels(a: &[[i32; 3]], b: &[[i32; 3]]) -> usize {
    let (mut i, mut j, mut n) = (0, 0, 0);
    while i < a.len() && j < b.len() {
        match a[i].cmp(&b[j]) {
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => j += 1,
            std::cmp::Ordering::Equal => {
                n += 1;
                i += 1;
                j += 1;
            }
        }
    }
    n
}

/// Merges `b` into `a`: voxel union, box union, scores averaged by merge count.
pub fn absorb(a: &mut Instance, b: &Instance) {
    let mut voxels = Vec::with_capacity(a.voxels.len() + b.voxels.len());
    voxels.extend_from_slice(&a.voxels);
    voxels.extend_from_slice(&b.voxels);
    voxels.sort_unstable();
    voxels.dedup();
    a.voxels = voxels;
    for k in 0..3 {
        a.min[k] = a.min[k].min(b.min[k]);
        a.max[k] = a.max[k].max(b.max[k]);
    }
    let (wa, wb) = (a.merges as f32, b.merges as f32);
    a.score = (a.score * wa + b.score * wb) / (wa + wb);
    a.merges += b.merges;
    a.points += b.points;
}

/// Merges every pair of `map` of one class whose merge score reaches the threshold, best pair
/// first, until none is left: views added late can join two instances that began apart.
pub fn consolidate(map: &mut Vec<Instance>, s: &InstanceSettings) {
    loop {
        let mut best: Option<(f64, usize, usize)> = None;
        for i in 0..map.len() {
            for j in i + 1..map.len() {
                let w = merge_score(&map[i], &map[j], s.voxel_m);
                if w >= s.merge_threshold && best.is_none_or(|b| w > b.0) {
                    best = Some((w, i, j));
                }
            }
        }
        let Some((_, i, j)) = best else { return };
        let other = map.swap_remove(j);
        absorb(&mut map[i], &other);
    }
}

/// Online merge of `incoming` into `map` (ESAM's instance merge without embeddings): Hungarian
/// assignment on the merge scores; matched pairs merge, the rest are appended. Returns, per
/// incoming instance, its index in `map`.
pub fn merge_into(map: &mut Vec<Instance>, incoming: Vec<Instance>, s: &InstanceSettings) -> Vec<usize> {
    let (rows, cols) = (incoming.len(), map.len());
    let mut weights = vec![0.0; rows * cols];
    for (r, a) in incoming.iter().enumerate() {
        for (c, b) in map.iter().enumerate() {
            weights[r * cols + c] = merge_score(a, b, s.voxel_m);
        }
    }
    let assignment = hungarian::assign(&weights, rows, cols, s.merge_threshold.max(1e-9));
    let mut slots = Vec::with_capacity(rows);
    for (inst, target) in incoming.into_iter().zip(assignment) {
        match target {
            Some(c) => {
                absorb(&mut map[c], &inst);
                slots.push(c);
            }
            None => {
                map.push(inst);
                slots.push(map.len() - 1);
            }
        }
    }
    slots
}

#[cfg(test)]
mod tests;
