//! The exit codes of `vlnbound`, one documented set for every subcommand (the README's
//! "Exit codes" table is this list).
//!
//! | code | meaning |
//! |---|---|
//! | 0 | success |
//! | 1 | an error: bad input (named with its file and item), I/O, a plugin that cannot load |
//! | 2 | a usage error on the command line (clap's own code) |
//! | 3 | `run` or `merge` finished and wrote every output, but an arm failed: more than `--max-failed-share` of its episode runs failed |
//! | 4 | as 3, and an arm was stopped by its circuit breaker (`experiment.max_consecutive_failures` failed runs in a row); `--resume` runs what it skipped |
//!
//! Code 3 comes after the outputs are written, so nothing computed is lost: the failed arms
//! are marked failed in the table, the summary and the report.

use std::fmt;

/// Success.
pub const SUCCESS: u8 = 0;
/// An error: nothing (more) was run.
pub const ERROR: u8 = 1;
/// A command-line usage error (clap's code).
pub const USAGE: u8 = 2;
/// The run finished and its outputs are written, but at least one arm failed.
pub const ARMS_FAILED: u8 = 3;
/// As [`ARMS_FAILED`], and at least one arm was stopped by its circuit breaker.
pub const ARM_STOPPED: u8 = 4;

/// The default `--max-failed-share`: an arm most of whose episode runs failed measured the
/// failures, not the perception, so its numbers cannot be compared with the others'.
pub const DEFAULT_MAX_FAILED_SHARE: f64 = 0.5;

/// The failed episode runs of one arm.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmFailures {
    /// The arm.
    pub arm: String,
    /// Failed episode runs.
    pub failed: usize,
    /// All episode runs of the arm (this shard).
    pub total: usize,
    /// The first failure's reason, in canonical episode order.
    pub first_reason: String,
    /// When the circuit breaker stopped the arm: its note (why, and the last failure).
    pub stopped: Option<String>,
}

impl ArmFailures {
    /// The share of failed runs (0 for an arm without runs).
    pub fn share(&self) -> f64 {
        if self.total == 0 { 0.0 } else { self.failed as f64 / self.total as f64 }
    }
}

/// A run whose arms failed beyond the allowed share: the error `run` returns after writing its
/// outputs, mapped to [`ARMS_FAILED`] by the binary.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmsFailed {
    /// The arms over the limit, in experiment order.
    pub arms: Vec<ArmFailures>,
    /// The limit that was exceeded.
    pub max_failed_share: f64,
}

impl ArmsFailed {
    /// The arms of `per_arm` that a circuit breaker stopped or whose failed share exceeds
    /// `max_failed_share`, or `None`.
    pub fn check(per_arm: Vec<ArmFailures>, max_failed_share: f64) -> Option<Self> {
        let arms: Vec<ArmFailures> = per_arm
            .into_iter()
            .filter(|a| a.stopped.is_some() || (a.failed > 0 && a.share() > max_failed_share))
            .collect();
        (!arms.is_empty()).then_some(Self { arms, max_failed_share })
    }

    /// The exit code: [`ARM_STOPPED`] when a breaker stopped an arm, else [`ARMS_FAILED`].
    pub fn code(&self) -> u8 {
        if self.arms.iter().any(|a| a.stopped.is_some()) { ARM_STOPPED } else { ARMS_FAILED }
    }
}

impl fmt::Display for ArmsFailed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} arm(s) failed (more than {:.0}% of their episode runs failed; outputs were written):",
            self.arms.len(),
            100.0 * self.max_failed_share
        )?;
        for a in &self.arms {
            match &a.stopped {
                Some(note) => write!(f, "\n  arm `{}`: {note}", a.arm)?,
                None => write!(
                    f,
                    "\n  arm `{}`: {} of {} episode runs failed; first: {}",
                    a.arm, a.failed, a.total, a.first_reason
                )?,
            }
        }
        Ok(())
    }
}

impl std::error::Error for ArmsFailed {}

#[cfg(test)]
mod tests {
    use super::*;

    fn arm(name: &str, failed: usize, total: usize) -> ArmFailures {
        ArmFailures { arm: name.into(), failed, total, first_reason: "perception: boom".into(), stopped: None }
    }

    #[test]
    fn only_arms_over_the_share_fail_the_run() {
        assert_eq!(ArmsFailed::check(vec![arm("a", 0, 4), arm("b", 2, 4)], 0.5), None);
        let failed = ArmsFailed::check(vec![arm("a", 4, 4), arm("b", 3, 4), arm("c", 1, 4)], 0.5).unwrap();
        let names: Vec<&str> = failed.arms.iter().map(|a| a.arm.as_str()).collect();
        assert_eq!(names, ["a", "b"]);
        assert!(failed.to_string().contains("arm `a`: 4 of 4 episode runs failed; first: perception: boom"));
        // A share of 1 only tolerates everything; 0 tolerates nothing.
        assert_eq!(ArmsFailed::check(vec![arm("a", 4, 4)], 1.0), None);
        assert!(ArmsFailed::check(vec![arm("a", 1, 100)], 0.0).is_some());
    }
}
