//! Boxes in the world frame and their overlap.
//!
//! [`OrientedBox`] is the box every perception module reports: a centre, a size along the box's
//! own axes, and a rotation `world_from_box` whose column `j` is the world direction of box axis
//! `j` (so `size[j]` is the extent along `rotation[:, j]`, as in the paper's Through skill).

mod obb;

pub use obb::{Aabb, OrientedBox};
