//! Retry delays: exponential backoff with jitter, or the server's `Retry-After`.

use std::time::Duration;

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::config::LlmConfig;

/// The retry policy taken from an [`LlmConfig`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RetryPolicy {
    /// Retries after the first attempt.
    pub max_retries: u32,
    /// First delay, seconds.
    pub initial_s: f64,
    /// Delay ceiling, seconds.
    pub max_s: f64,
    /// Longest `Retry-After` honoured, seconds.
    pub retry_after_max_s: f64,
}

impl RetryPolicy {
    /// The policy of a (validated) config.
    pub fn of(config: &LlmConfig) -> Self {
        Self {
            max_retries: config.max_retries,
            initial_s: config.backoff_initial_s,
            max_s: config.backoff_max_s,
            retry_after_max_s: config.retry_after_max_s,
        }
    }

    /// The delay before retry number `retry` (0 for the first retry). A `Retry-After` from
    /// the server wins (capped at `retry_after_max_s`); otherwise `min(max, initial * 2^retry)`
    /// scaled by a jitter factor drawn uniformly from `[0.5, 1.0]`, so that clients that failed
    /// together do not retry together.
    pub fn delay(&self, retry: u32, retry_after: Option<Duration>, rng: &mut ChaCha8Rng) -> Duration {
        if let Some(ra) = retry_after {
            return ra.min(Duration::from_secs_f64(self.retry_after_max_s));
        }
        let base = (self.initial_s * 2f64.powi(retry.min(30) as i32)).min(self.max_s);
        let jitter: f64 = rng.random_range(0.5..=1.0);
        Duration::from_secs_f64(base * jitter)
    }
}

/// Parses a `Retry-After` value given in seconds (integer or decimal). HTTP dates are not
/// honoured (`None`: the backoff applies).
pub fn parse_retry_after(value: &str) -> Option<Duration> {
    let v: f64 = value.trim().parse().ok()?;
    (v.is_finite() && v >= 0.0).then(|| Duration::from_secs_f64(v))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn policy() -> RetryPolicy {
        RetryPolicy { max_retries: 5, initial_s: 0.5, max_s: 4.0, retry_after_max_s: 10.0 }
    }

    #[test]
    fn backoff_doubles_within_jitter_and_is_capped() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let p = policy();
        for retry in 0..8 {
            let base = (0.5 * 2f64.powi(retry as i32)).min(4.0);
            for _ in 0..50 {
                let d = p.delay(retry, None, &mut rng).as_secs_f64();
                assert!(d >= 0.5 * base - 1e-9 && d <= base + 1e-9, "retry {retry}: {d} vs base {base}");
            }
        }
    }

    #[test]
    fn jitter_is_seeded() {
        let p = policy();
        let draw = |seed| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            (0..5).map(|r| p.delay(r, None, &mut rng)).collect::<Vec<_>>()
        };
        assert_eq!(draw(1), draw(1));
        assert_ne!(draw(1), draw(2));
    }

    #[test]
    fn retry_after_wins_and_is_capped() {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let p = policy();
        assert_eq!(p.delay(3, Some(Duration::from_secs(2)), &mut rng), Duration::from_secs(2));
        assert_eq!(p.delay(0, Some(Duration::from_secs(3600)), &mut rng), Duration::from_secs(10));
        assert_eq!(parse_retry_after(" 3 "), Some(Duration::from_secs(3)));
        assert_eq!(parse_retry_after("0.25"), Some(Duration::from_millis(250)));
        assert_eq!(parse_retry_after("Wed, 21 Oct 2015 07:28:00 GMT"), None);
        assert_eq!(parse_retry_after("-1"), None);
    }
}
