//! Boxes in the world frame and their overlap.
//!
//! [`OrientedBox`] is the box every perception module reports: a centre, a size along the box's
//! own axes, and a rotation `world_from_box` whose column `j` is the world direction of box axis
//! `j` (so `size[j]` is the extent along `rotation[:, j]`, as in the paper's Through skill).
//!
//! [`iou()`] and [`intersection_volume`] are exact for oriented boxes (convex clipping, see
//! `iou.rs`); [`Aabb::iou`] is the closed form for axis-aligned boxes.

mod clip;
mod iou;
#[cfg(test)]
mod iou_tests;
mod obb;

pub use iou::{intersection_volume, iou};
pub use obb::{Aabb, OrientedBox};
