//! numpy's reductions, reproduced where their rounding reaches a reported value.
//!
//! Box AP is stored in float32 by mmdet3d and its mAP is `np.mean` over those float32 values,
//! which numpy sums in float32 with its pairwise scheme: a plain f64 mean differs by ~1e-8.

use std::ops::Add;

/// numpy's `pairwise_sum` (`numpy/_core/src/umath/loops_utils.h.src`): sequential below 8
/// values, eight interleaved accumulators up to 128, halving (at a multiple of 8) above.
pub(crate) fn pairwise_sum<T: Copy + Default + Add<Output = T>>(values: &[T]) -> T {
    let n = values.len();
    if n < 8 {
        values.iter().fold(T::default(), |acc, &v| acc + v)
    } else if n <= 128 {
        let mut r = [T::default(); 8];
        r.copy_from_slice(&values[..8]);
        let full = n - n % 8;
        let mut i = 8;
        while i < full {
            for (j, acc) in r.iter_mut().enumerate() {
                *acc = *acc + values[i + j];
            }
            i += 8;
        }
        let mut res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for &v in &values[full..] {
            res = res + v;
        }
        res
    } else {
        let half = n / 2;
        let half = half - half % 8;
        pairwise_sum(&values[..half]) + pairwise_sum(&values[half..])
    }
}

/// `np.mean` of a float32 array: float32 pairwise sum, divided in float32.
pub(crate) fn mean_f32(values: &[f32]) -> f32 {
    pairwise_sum(values) / values.len() as f32
}

/// `np.mean` of a float64 array (NaN when empty, as numpy's 0/0).
pub(crate) fn mean_f64(values: &[f64]) -> f64 {
    pairwise_sum(values) / values.len() as f64
}

/// `np.nanmean`: the mean of the non-NaN values, NaN when there are none.
pub(crate) fn nanmean(values: &[f64]) -> f64 {
    let kept: Vec<f64> = values.iter().copied().filter(|v| !v.is_nan()).collect();
    mean_f64(&kept)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairwise_sum_small_is_sequential() {
        assert_eq!(pairwise_sum(&[1.0f64, 2.0, 3.0]), 6.0);
        assert_eq!(pairwise_sum::<f64>(&[]), 0.0);
    }

    #[test]
    fn pairwise_sum_uses_eight_accumulators() {
        // 1e8 + 15 ones in f32 (spacing 8 there): sequential summation loses every 1; the
        // interleaved accumulators add ones to ones first, so 8 of the 15 survive (numpy: 1e8 + 8).
        let mut v = vec![1.0f32; 16];
        v[0] = 1e8;
        let sequential = v.iter().fold(0.0f32, |a, &b| a + b);
        assert_eq!(sequential, 1e8);
        assert_eq!(pairwise_sum(&v), 1e8 + 8.0);
    }

    #[test]
    fn means_follow_numpy_on_empty_and_nan() {
        assert!(mean_f64(&[]).is_nan());
        assert!(nanmean(&[f64::NAN, f64::NAN]).is_nan());
        assert_eq!(nanmean(&[f64::NAN, 1.0, 0.0]), 0.5);
        assert_eq!(mean_f32(&[0.25, 0.75]), 0.5);
    }
}
