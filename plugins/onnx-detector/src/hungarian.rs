//! Maximum-weight assignment (Kuhn-Munkres with potentials, O(n^2 m)), the matcher of ESAM's
//! online merge.

/// For a `rows x cols` weight matrix (row-major), the assignment maximising the total weight
/// among pairs whose weight is at least `min_weight`: `result[r] = Some(c)`. Pairs below the
/// threshold are never assigned, even when that lowers the total.
pub fn assign(weights: &[f64], rows: usize, cols: usize, min_weight: f64) -> Vec<Option<usize>> {
    if rows == 0 || cols == 0 {
        return vec![None; rows];
    }
    // Square cost matrix: a forbidden or padded pair costs 0 (never better than a real match).
    let n = rows.max(cols);
    let cost = |r: usize, c: usize| -> f64 {
        if r < rows && c < cols {
            let w = weights[r * cols + c];
            if w >= min_weight { -w } else { 0.0 }
        } else {
            0.0
        }
    };
    // e-maxx formulation, 1-based with a virtual column 0.
    let (mut u, mut v) = (vec![0.0f64; n + 1], vec![0.0f64; n + 1]);
    let (mut p, mut way) = (vec![0usize; n + 1], vec![0usize; n + 1]);
    for i in 1..=n {
        p[0] = i;
        let mut j0 = 0;
        let mut minv = vec![f64::INFINITY; n + 1];
        let mut used = vec![false; n + 1];
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let mut delta = f64::INFINITY;
            let mut j1 = 0;
            for j in 1..=n {
                if !used[j] {
                    let cur = cost(i0 - 1, j - 1) - u[i0] - v[j];
                    if cur < minv[j] {
                        minv[j] = cur;
                        way[j] = j0;
                    }
                    if minv[j] < delta {
                        delta = minv[j];
                        j1 = j;
                    }
                }
            }
            for j in 0..=n {
                if used[j] {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut out = vec![None; rows];
    for (j, &row) in p.iter().enumerate().skip(1) {
        let (r, c) = (row - 1, j - 1);
        if r < rows && c < cols && weights[r * cols + c] >= min_weight {
            out[r] = Some(c);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every assignment of a small matrix, by brute force, for comparison.
    fn best_total(w: &[f64], rows: usize, cols: usize, min: f64) -> f64 {
        fn go(r: usize, rows: usize, cols: usize, w: &[f64], min: f64, used: &mut Vec<bool>) -> f64 {
            if r == rows {
                return 0.0;
            }
            let mut best = go(r + 1, rows, cols, w, min, used);
            for c in 0..cols {
                if !used[c] && w[r * cols + c] >= min {
                    used[c] = true;
                    best = best.max(w[r * cols + c] + go(r + 1, rows, cols, w, min, used));
                    used[c] = false;
                }
            }
            best
        }
        go(0, rows, cols, w, min, &mut vec![false; cols])
    }

    #[test]
    fn matches_brute_force_on_random_rectangles() {
        let mut x: u64 = 12345;
        for trial in 0..200 {
            let (rows, cols) = (1 + trial % 5, 1 + (trial / 5) % 5);
            let w: Vec<f64> = (0..rows * cols)
                .map(|_| {
                    x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                    (x >> 33) as f64 / (1u64 << 31) as f64
                })
                .collect();
            let a = assign(&w, rows, cols, 0.3);
            let total: f64 = a.iter().enumerate().filter_map(|(r, c)| c.map(|c| w[r * cols + c])).sum();
            assert!((total - best_total(&w, rows, cols, 0.3)).abs() < 1e-9, "trial {trial}");
            let mut seen: Vec<usize> = a.iter().flatten().copied().collect();
            seen.sort();
            seen.dedup();
            assert_eq!(seen.len(), a.iter().flatten().count(), "a column used twice");
        }
    }

    #[test]
    fn pairs_below_the_threshold_stay_unassigned() {
        assert_eq!(assign(&[0.1, 0.2], 1, 2, 0.5), vec![None]);
        assert_eq!(assign(&[0.9, 0.2, 0.8, 0.95], 2, 2, 0.5), vec![Some(0), Some(1)]);
    }
}
