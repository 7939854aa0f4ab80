//! The geometry of the fast navigator's skills, exactly as the paper writes them.
//!
//! - **Approach**: `u = (c - p_agent) / |c - p_agent|`, `p_target = c - u (r_coll + delta_safe)`.
//! - **Through**: `j = argmin s`, `n = R[:, j]`, `p_target = c + sgn(u . n) n (0.5 s_j + delta_pass)`.
//! - **Projection**: `v* = argmin_{v in V_nav} |p_target - pos(v)|`.
//!
//! Vectors are 3D in the world frame, as in the paper. `sgn(0)` is taken as `+1`; `argmin s` and
//! the projection break ties by the lowest index. When the agent stands exactly at the box
//! centre `u` is undefined and the agent's heading direction is used instead.

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};
use vlnbound_core::OrientedBox;
use vlnbound_core::modules::NavigableViewpoint;

/// How the collision radius `r_coll` of the Approach skill is derived from the box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CollisionRadius {
    /// Half the horizontal diagonal of the box's world-aligned footprint
    /// ([`OrientedBox::horizontal_radius`]).
    HorizontalHalfDiagonal,
    /// A fixed radius in metres, whatever the box.
    Fixed(f64),
}

impl CollisionRadius {
    /// `r_coll` of `bbox`, metres.
    pub fn of(&self, bbox: &OrientedBox) -> f64 {
        match *self {
            CollisionRadius::HorizontalHalfDiagonal => bbox.horizontal_radius(),
            CollisionRadius::Fixed(r) => r,
        }
    }
}

/// `sgn` with `sgn(0) = +1`.
pub fn sgn(x: f64) -> f64 {
    if x >= 0.0 { 1.0 } else { -1.0 }
}

/// The unit vector of the agent's heading in the horizontal plane (Matterport convention:
/// heading clockwise from +y, so heading 0 is +y and pi/2 is +x).
pub fn heading_vector(heading_rad: f64) -> Vector3<f64> {
    Vector3::new(heading_rad.sin(), heading_rad.cos(), 0.0)
}

/// `u`: the unit vector from `agent` to `center`, or `fallback` (normalised) when they coincide.
pub fn unit_towards(agent: &Point3<f64>, center: &Point3<f64>, fallback: &Vector3<f64>) -> Vector3<f64> {
    let d = center - agent;
    let n = d.norm();
    if n > 1e-9 {
        d / n
    } else {
        let f = fallback.norm();
        if f > 1e-12 { fallback / f } else { Vector3::y() }
    }
}

/// Approach: `p_target = c - u (r_coll + delta_safe)`, with `u` from the agent to the centre.
pub fn approach_point(
    agent: &Point3<f64>,
    bbox: &OrientedBox,
    r_coll_m: f64,
    delta_safe_m: f64,
    fallback_dir: &Vector3<f64>,
) -> Point3<f64> {
    let u = unit_towards(agent, &bbox.center, fallback_dir);
    bbox.center - u * (r_coll_m + delta_safe_m)
}

/// The result of the Through skill's geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThroughTarget {
    /// `p_target`.
    pub point: Point3<f64>,
    /// The traversal direction `sgn(u . n) n` (unit, world frame).
    pub direction: Vector3<f64>,
    /// `j = argmin s`, the box axis traversed.
    pub axis: usize,
}

/// `j = argmin s` (first index on ties).
pub fn thinnest_axis(bbox: &OrientedBox) -> usize {
    let s = bbox.size;
    let mut j = 0;
    for k in 1..3 {
        if s[k] < s[j] {
            j = k;
        }
    }
    j
}

/// Through: `p_target = c + sgn(forward . n) n (0.5 s_j + delta_pass)`.
///
/// `forward` is the paper's `u` (from the agent to the box centre) when the skill starts; while
/// the same subgoal continues, the navigator passes the direction chosen at the start, so that
/// the traversal keeps the agent's forward momentum instead of flipping back once the agent
/// stands beyond the door.
pub fn through_point(bbox: &OrientedBox, forward: &Vector3<f64>, delta_pass_m: f64) -> ThroughTarget {
    let j = thinnest_axis(bbox);
    let n = bbox.axis(j);
    let direction = n * sgn(forward.dot(&n));
    let point = bbox.center + direction * (0.5 * bbox.size[j] + delta_pass_m);
    ThroughTarget { point, direction, axis: j }
}

/// `v* = argmin_{v in V_nav} |p - pos(v)|`: the index into `navigable` (first on ties), `None`
/// when `navigable` is empty.
pub fn nearest_navigable(p: &Point3<f64>, navigable: &[NavigableViewpoint]) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for (k, v) in navigable.iter().enumerate() {
        let d = (v.position_in_world - p).norm_squared();
        if best.is_none_or(|(_, bd)| d < bd) {
            best = Some((k, d));
        }
    }
    best.map(|b| b.0)
}
