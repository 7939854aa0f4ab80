//! Multilinear interpolation on a rectilinear grid and its inverse, for the explained-gap
//! analysis ([`super::gap`]).
//!
//! A grid has `dims[j]` levels on axis `j`; values are stored one per cell in row-major order
//! (the last axis fastest). Positions are fractional level indices `u[j]` in `[0, dims[j] - 1]`
//! (level `i` at `u = i`), so the interpolation is exact at the grid points and linear along each
//! axis between them. Positions outside the grid are clamped onto it: nothing is extrapolated.

/// The cells of the multilinear interpolation at position `u` with their weights (which are
/// non-negative and sum to 1), `u` clamped into the grid. An axis of one level contributes
/// its only level.
pub fn weights(dims: &[usize], u: &[f64]) -> Vec<(usize, f64)> {
    let mut out = vec![(0usize, 1.0f64)];
    for (j, &n) in dims.iter().enumerate() {
        let stride: usize = dims[j + 1..].iter().product();
        let x = u.get(j).copied().unwrap_or(0.0);
        let x = if x.is_finite() { x.clamp(0.0, n.saturating_sub(1) as f64) } else { 0.0 };
        let (i0, t) = if n < 2 {
            (0, 0.0)
        } else {
            let i0 = (x.floor() as usize).min(n - 2);
            (i0, x - i0 as f64)
        };
        let mut next = Vec::with_capacity(out.len() * 2);
        for (idx, w) in out {
            // Zero weights are left out: exact at a grid point means that point's cell alone.
            if t < 1.0 {
                next.push((idx + i0 * stride, w * (1.0 - t)));
            }
            if t > 0.0 {
                next.push((idx + (i0 + 1) * stride, w * t));
            }
        }
        out = next;
    }
    out
}

/// The multilinear interpolation of `values` (one per cell) at `u`.
pub fn interpolate(dims: &[usize], values: &[f64], u: &[f64]) -> f64 {
    weights(dims, u).iter().map(|&(i, w)| w * values.get(i).copied().unwrap_or(0.0)).sum()
}

/// [`interpolate`] of vector values (one vector of `k` components per cell).
pub fn interpolate_vec(dims: &[usize], values: &[Vec<f64>], u: &[f64], k: usize) -> Vec<f64> {
    let mut out = vec![0.0; k];
    for (i, w) in weights(dims, u) {
        if let Some(v) = values.get(i) {
            for (o, x) in out.iter_mut().zip(v) {
                *o += w * x;
            }
        }
    }
    out
}

/// The fractional level index of `x` among sorted `levels` (linear between levels), clamped to
/// the first and last level.
pub fn level_index(levels: &[f64], x: f64) -> f64 {
    let Some((&first, &last)) = levels.first().zip(levels.last()) else { return 0.0 };
    if levels.len() < 2 || x <= first {
        return 0.0;
    }
    if x >= last {
        return (levels.len() - 1) as f64;
    }
    let i = levels.windows(2).position(|w| x <= w[1]).unwrap_or(levels.len() - 2);
    let span = levels[i + 1] - levels[i];
    i as f64 + if span > 0.0 { (x - levels[i]) / span } else { 0.0 }
}

/// Where [`invert`] placed a target.
#[derive(Debug, Clone, PartialEq)]
pub struct Placement {
    /// The position, fractional level indices.
    pub u: Vec<f64>,
    /// Euclidean distance between the target and the map at `u` (0 inside the grid's hull).
    pub residual: f64,
    /// Per axis: whether `u` sits on the grid's edge with the target beyond it (clamped).
    pub clamped: Vec<bool>,
}

/// Finds the position `u` whose interpolated `measured` vector (`dims.len()` components per
/// cell, one per axis) equals `target`, by damped Gauss-Newton (Levenberg-Marquardt) from
/// `start`, kept inside the grid. A target outside the hull of the map ends on the grid's edge
/// at the nearest reachable value; the axes where that happened are marked clamped.
pub fn invert(dims: &[usize], measured: &[Vec<f64>], target: &[f64], start: &[f64]) -> Placement {
    let d = dims.len();
    let hi: Vec<f64> = dims.iter().map(|&n| n.saturating_sub(1) as f64).collect();
    let clamp = |u: &mut [f64]| {
        for (x, h) in u.iter_mut().zip(&hi) {
            *x = x.clamp(0.0, *h);
        }
    };
    let resid = |u: &[f64]| -> Vec<f64> {
        let m = interpolate_vec(dims, measured, u, d);
        target.iter().zip(&m).map(|(t, m)| t - m).collect()
    };
    let norm = |r: &[f64]| r.iter().map(|x| x * x).sum::<f64>().sqrt();
    let mut u: Vec<f64> = start.to_vec();
    u.resize(d, 0.0);
    clamp(&mut u);
    let mut r = resid(&u);
    let mut lambda = 1e-6;
    for _ in 0..200 {
        if norm(&r) < 1e-12 {
            break;
        }
        // Numerical Jacobian; a one-sided step that stays in the grid (the map has kinks at
        // levels, so the side matters little).
        let h = 1e-6;
        let mut jac = vec![vec![0.0; d]; d];
        for j in 0..d {
            let mut v = u.clone();
            let step = if u[j] + h <= hi[j] { h } else { -h };
            v[j] += step;
            let rv = resid(&v);
            for q in 0..d {
                jac[q][j] = (r[q] - rv[q]) / step;
            }
        }
        let mut improved = false;
        while lambda < 1e6 {
            let Some(delta) = lm_step(&jac, &r, lambda) else { break };
            let mut v: Vec<f64> = u.iter().zip(&delta).map(|(a, b)| a + b).collect();
            clamp(&mut v);
            let rv = resid(&v);
            if norm(&rv) < norm(&r) - 1e-15 {
                (u, r) = (v, rv);
                lambda = (lambda / 10.0).max(1e-9);
                improved = true;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    let residual = norm(&r);
    // An axis is clamped when it sits on an edge and the target lies beyond it, i.e. moving
    // inward would not help: the residual along its own factor points outward.
    let clamped = (0..d)
        .map(|j| {
            if residual < 1e-6 {
                return false;
            }
            let at_edge = u[j] <= 0.0 || u[j] >= hi[j];
            at_edge && r[j].abs() > 1e-6
        })
        .collect();
    Placement { u, residual, clamped }
}

/// Solves `(J^T J + lambda I) delta = J^T r` by Gaussian elimination; `None` if singular.
fn lm_step(jac: &[Vec<f64>], r: &[f64], lambda: f64) -> Option<Vec<f64>> {
    let d = r.len();
    let mut a = vec![vec![0.0; d + 1]; d];
    for i in 0..d {
        for k in 0..d {
            a[i][k] = (0..d).map(|q| jac[q][i] * jac[q][k]).sum::<f64>() + if i == k { lambda } else { 0.0 };
        }
        a[i][d] = (0..d).map(|q| jac[q][i] * r[q]).sum();
    }
    for c in 0..d {
        let p = (c..d).max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs()))?;
        if a[p][c].abs() < 1e-300 {
            return None;
        }
        a.swap(c, p);
        let pivot = a[c].clone();
        for (row, line) in a.iter_mut().enumerate() {
            if row != c {
                let f = line[c] / pivot[c];
                for (x, p) in line.iter_mut().zip(&pivot).skip(c) {
                    *x -= f * p;
                }
            }
        }
    }
    Some((0..d).map(|i| a[i][d] / a[i][i]).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bilinear function of the level values: multilinear interpolation reproduces it.
    fn f(x: f64, y: f64) -> f64 {
        0.3 + 2.0 * x - 0.5 * y + 0.7 * x * y
    }

    fn grid() -> (Vec<usize>, Vec<f64>, Vec<f64>, Vec<f64>) {
        let xs = vec![0.0, 0.25, 1.0];
        let ys = vec![0.0, 2.0, 4.0, 8.0];
        let values = xs.iter().flat_map(|&x| ys.iter().map(move |&y| f(x, y))).collect();
        (vec![xs.len(), ys.len()], xs, ys, values)
    }

    #[test]
    fn exact_at_grid_points() {
        let (dims, xs, ys, values) = grid();
        for (i, &x) in xs.iter().enumerate() {
            for (j, &y) in ys.iter().enumerate() {
                let v = interpolate(&dims, &values, &[i as f64, j as f64]);
                assert!((v - f(x, y)).abs() < 1e-12, "({x}, {y}): {v}");
                let w = weights(&dims, &[i as f64, j as f64]);
                assert_eq!(w, vec![(i * ys.len() + j, 1.0)]);
            }
        }
    }

    #[test]
    fn linear_between_grid_points_and_clamped_outside() {
        let (dims, xs, ys, values) = grid();
        for (x, y) in [(0.1, 1.0), (0.6, 3.0), (0.9, 7.5), (0.25, 5.0)] {
            let u = [level_index(&xs, x), level_index(&ys, y)];
            let v = interpolate(&dims, &values, &u);
            assert!((v - f(x, y)).abs() < 1e-12, "({x}, {y}): {v} vs {}", f(x, y));
        }
        // Along one axis, halfway between two levels is the mean of their values.
        let mid = interpolate(&dims, &values, &[0.5, 1.0]);
        assert!((mid - 0.5 * (f(0.0, 2.0) + f(0.25, 2.0))).abs() < 1e-12);
        // Outside: the value at the nearest edge, not an extrapolation.
        assert_eq!(interpolate(&dims, &values, &[-3.0, 9.0]), interpolate(&dims, &values, &[0.0, 3.0]));
        assert_eq!(level_index(&xs, 2.0), 2.0);
        assert_eq!(level_index(&xs, -1.0), 0.0);
        let total: f64 = weights(&dims, &[1.3, 2.7]).iter().map(|w| w.1).sum();
        assert!((total - 1.0).abs() < 1e-12);
    }

    #[test]
    fn one_level_axes_and_exact_inversion() {
        // A single-level axis is a constant.
        assert_eq!(weights(&[1, 2], &[0.7, 1.0]), vec![(1, 1.0)]);
        // A coupled map (the second measured factor depends on both axes) is inverted exactly.
        let dims = [3usize, 2];
        let measured: Vec<Vec<f64>> = (0..3)
            .flat_map(|i| (0..2).map(move |j| vec![0.2 + 0.4 * i as f64, 1.0 + 3.0 * j as f64 - 0.2 * i as f64]))
            .collect();
        for u in [[0.0, 0.0], [1.0, 1.0], [1.5, 0.25], [2.0, 0.9]] {
            let target = interpolate_vec(&dims, &measured, &u, 2);
            let p = invert(&dims, &measured, &target, &[1.0, 0.5]);
            assert!(p.residual < 1e-9 && (p.u[0] - u[0]).abs() < 1e-6 && (p.u[1] - u[1]).abs() < 1e-6, "{u:?}: {p:?}");
            assert_eq!(p.clamped, vec![false, false]);
        }
        // Beyond the hull on the first factor: clamped to its edge, the other still met.
        let p = invert(&dims, &measured, &[1.5, 2.0], &[1.0, 0.5]);
        assert!((p.u[0] - 2.0).abs() < 1e-9 && p.clamped == vec![true, false], "{p:?}");
    }
}
