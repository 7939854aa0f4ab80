//! Grid connectivity shared by superpoints and per-frame instances: a union-find and the depth
//! continuity test between grid neighbours.

/// Whether two grid-neighbour depths lie on one surface: the jump is below a floor plus a part
/// that grows with depth and sample spacing (a slanted surface jumps more between samples
/// that are further apart).
pub fn continuous(a_m: f32, b_m: f32, stride: usize) -> bool {
    (a_m - b_m).abs() < 0.02 + 0.015 * stride as f32 * a_m.min(b_m)
}

/// Whether two grid-neighbour depths lie on one smooth surface, for normals and superpoints:
/// a plane's inverse depth is linear in the image, and the steepest one a camera sees is the
/// floor at grazing angles (about 0.008 per pixel for a camera 1.5 m up with fy = 80), so the
/// inverse-depth step may grow to 0.012 per pixel of spacing: floors stay one surface far
/// away, where a depth threshold would cut them into rows.
pub fn smooth(a_m: f32, b_m: f32, stride: usize) -> bool {
    (1.0 / a_m - 1.0 / b_m).abs() < 0.012 * stride as f32
}

/// Disjoint sets over `0..n` with path halving and union by size.
#[derive(Debug, Clone)]
pub struct UnionFind {
    parent: Vec<u32>,
    size: Vec<u32>,
}

impl UnionFind {
    /// `n` singleton sets.
    pub fn new(n: usize) -> Self {
        Self { parent: (0..n as u32).collect(), size: vec![1; n] }
    }

    /// The representative of `i`'s set.
    pub fn find(&mut self, mut i: usize) -> usize {
        while self.parent[i] as usize != i {
            let grand = self.parent[self.parent[i] as usize];
            self.parent[i] = grand;
            i = grand as usize;
        }
        i
    }

    /// Joins the sets of `a` and `b`.
    pub fn union(&mut self, a: usize, b: usize) {
        let (mut a, mut b) = (self.find(a), self.find(b));
        if a == b {
            return;
        }
        if self.size[a] < self.size[b] {
            std::mem::swap(&mut a, &mut b);
        }
        self.parent[b] = a as u32;
        self.size[a] += self.size[b];
    }

    /// Dense set labels `0..k`, numbered in order of each set's first element.
    pub fn labels(&mut self) -> Vec<u32> {
        let n = self.parent.len();
        let mut dense = vec![u32::MAX; n];
        let mut next = 0;
        (0..n)
            .map(|i| {
                let r = self.find(i);
                if dense[r] == u32::MAX {
                    dense[r] = next;
                    next += 1;
                }
                dense[r]
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_are_dense_and_in_first_seen_order() {
        let mut uf = UnionFind::new(5);
        uf.union(3, 4);
        uf.union(1, 3);
        assert_eq!(uf.labels(), vec![0, 1, 2, 1, 1]);
    }

    #[test]
    fn continuity_allows_more_jump_far_away_and_between_sparse_samples() {
        assert!(continuous(1.0, 1.03, 1));
        assert!(!continuous(1.0, 1.2, 1));
        assert!(continuous(4.0, 4.2, 4));
        assert!(!continuous(1.0, 1.5, 4));
    }

    #[test]
    fn a_far_floor_is_smooth_where_depth_jumps_a_lot() {
        // Camera 1.5 m up, fy = 80 px: floor depth z = 120 / (v - cy); rows 4 px apart at 5 m.
        let (v1, v2) = (24.0f32, 28.0f32);
        let (z1, z2) = (120.0 / v1, 120.0 / v2);
        assert!(smooth(z1, z2, 4) && !continuous(z1, z2, 4), "{z1} {z2}");
        // A chair 2 m away in front of a wall at 3 m is not one surface.
        assert!(!smooth(2.0, 3.0, 4));
    }
}
