//! A seeded mutation fuzzer for parser tests that runs on the stable toolchain.
//!
//! cargo-fuzz needs nightly, so parser targets use this instead: a test hands [`run`] the real
//! files (or the synthetic world's) as seeds and a check; [`run`] feeds the check every seed
//! unchanged, then mutated copies (bit flips, truncation, deletions, duplications, splices of
//! two seeds, tokens such as `NaN`, `1e999`, `"` or huge integers, deep nesting). The check
//! says whether the input was accepted or rejected, or names a broken property (a rejection
//! that does not name the file). A panic or a broken property fails the test naming the case;
//! each case runs on a worker thread under a watchdog, so a hang fails it too instead of
//! stalling CI. The failing input is written to a file, for a regression test.
//!
//! Modes: by default every target runs a fixed number of cases (deterministic, a few seconds,
//! CI). `VLNBOUND_FUZZ_SECS=600` runs every target for that many seconds instead (by hand);
//! `VLNBOUND_FUZZ_SEED=n` draws another stream of cases; `VLNBOUND_FUZZ_CASE_SECS` (default 5)
//! is the time after which one case counts as hung. The report line (cases, time, slowest
//! case) goes to stderr: run with `--nocapture` to see it.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;
use std::sync::mpsc::{RecvTimeoutError, channel};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

mod mutate;

pub use mutate::{Rng, case_input, json_array, json_array_elements, mutate};

/// Seconds per target in long mode (unset: the default number of cases).
pub const SECS_ENV: &str = "VLNBOUND_FUZZ_SECS";
/// Base seed of the case stream (default 0).
pub const SEED_ENV: &str = "VLNBOUND_FUZZ_SEED";
/// Seconds after which one case counts as hung (default 5).
pub const CASE_SECS_ENV: &str = "VLNBOUND_FUZZ_CASE_SECS";

/// One seed input: its name (for reports) and its bytes.
#[derive(Debug, Clone)]
pub struct Seed {
    /// Where it came from (`R2R_val_unseen.json[0..4]`).
    pub name: String,
    /// The content.
    pub bytes: Vec<u8>,
}

impl Seed {
    /// A seed named `name`.
    pub fn new(name: impl Into<String>, bytes: impl Into<Vec<u8>>) -> Self {
        Seed { name: name.into(), bytes: bytes.into() }
    }
}

/// What a check made of one input.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// The parser accepted it.
    Accepted,
    /// The parser rejected it with an error that has every property the check asks for.
    Rejected,
    /// A broken property (say, an error that does not name the file): fails the test.
    Violation(String),
}

/// What one target's run did.
#[derive(Debug, Clone)]
pub struct Report {
    /// The target's name.
    pub target: String,
    /// Cases run, seeds included.
    pub cases: usize,
    /// Inputs accepted.
    pub accepted: usize,
    /// Inputs rejected.
    pub rejected: usize,
    /// Wall time of the run.
    pub elapsed: Duration,
    /// The slowest case: its number, time and input length.
    pub slowest: (usize, Duration, usize),
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (case, time, len) = self.slowest;
        write!(
            f,
            "fuzz `{}`: {} cases ({} accepted, {} rejected) in {:.1} s; slowest case #{case}: {:.2} ms for {len} bytes",
            self.target,
            self.cases,
            self.accepted,
            self.rejected,
            self.elapsed.as_secs_f64(),
            time.as_secs_f64() * 1e3
        )
    }
}

fn env_number(name: &str) -> Option<f64> {
    let v = std::env::var(name).ok()?;
    let n: f64 = v.trim().parse().unwrap_or_else(|_| panic!("{name}={v:?} is not a number"));
    Some(n)
}

/// A stable 64-bit hash (FNV-1a) of the target name, so each target has its own stream.
fn name_hash(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3))
}

/// How long a run lasts and which cases it draws.
#[derive(Debug, Clone)]
pub struct Options {
    /// Cases to run (seeds included) when `seconds` is `None`.
    pub cases: usize,
    /// Long mode: run for this long instead.
    pub seconds: Option<Duration>,
    /// Base seed of the case stream.
    pub seed: u64,
    /// Time after which one case counts as hung.
    pub case_limit: Duration,
}

impl Options {
    /// `default_cases` cases, or what [`SECS_ENV`], [`SEED_ENV`] and [`CASE_SECS_ENV`] say.
    pub fn from_env(default_cases: usize) -> Self {
        Options {
            cases: default_cases,
            seconds: env_number(SECS_ENV).map(Duration::from_secs_f64),
            seed: env_number(SEED_ENV).map_or(0, |s| s as u64),
            case_limit: Duration::from_secs_f64(env_number(CASE_SECS_ENV).unwrap_or(5.0)),
        }
    }
}

/// Runs target `name` for [`Options::from_env`]`(default_cases)`: see [`run_with`].
pub fn run<F>(name: &str, seeds: Vec<Seed>, tokens: &[&[u8]], default_cases: usize, check: F) -> Report
where
    F: Fn(&[u8]) -> Verdict + Send + 'static,
{
    run_with(name, seeds, tokens, Options::from_env(default_cases), check)
}

/// Runs target `name`: the seeds first, then mutated inputs (`tokens` join the built-in
/// dictionary), each through `check`. Panics naming the case, and writing its input to a file,
/// when a case panics, hangs or breaks a property; returns the report otherwise (also printed).
pub fn run_with<F>(name: &str, seeds: Vec<Seed>, tokens: &[&[u8]], options: Options, check: F) -> Report
where
    F: Fn(&[u8]) -> Verdict + Send + 'static,
{
    assert!(!seeds.is_empty(), "fuzz target `{name}` has no seeds");
    let Options { cases, seconds, seed, case_limit } = options;
    let base = seed ^ name_hash(name);
    let dictionary: Vec<Vec<u8>> = mutate::TOKENS.iter().chain(tokens).map(|t| t.to_vec()).collect();
    // The current case, for the hang report (the worker cannot report while it hangs).
    let current = Arc::new(Mutex::new((0usize, Vec::new())));
    let (tx, rx) = channel::<Result<(usize, Duration, usize, bool), String>>();
    let worker_current = Arc::clone(&current);
    let start = Instant::now();
    std::thread::spawn(move || {
        let max_len = 2 * seeds.iter().map(|s| s.bytes.len()).max().unwrap_or(0) + 64 * 1024;
        for case in 0usize.. {
            let done = match seconds {
                Some(s) => start.elapsed() >= s,
                None => case >= cases.max(seeds.len()),
            };
            if done {
                break;
            }
            let input = case_input(base, case, &seeds, &dictionary, max_len);
            if let Ok(mut c) = worker_current.lock() {
                *c = (case, input.clone());
            }
            let t0 = Instant::now();
            let outcome = match catch_unwind(AssertUnwindSafe(|| check(&input))) {
                Ok(Verdict::Accepted) => Ok((case, t0.elapsed(), input.len(), true)),
                Ok(Verdict::Rejected) => Ok((case, t0.elapsed(), input.len(), false)),
                Ok(Verdict::Violation(why)) => Err(why),
                Err(_) => Err("panicked (message above)".to_string()),
            };
            let failed = outcome.is_err();
            if tx.send(outcome).is_err() || failed {
                return;
            }
        }
    });
    let mut report = Report {
        target: name.to_string(),
        cases: 0,
        accepted: 0,
        rejected: 0,
        elapsed: Duration::ZERO,
        slowest: (0, Duration::ZERO, 0),
    };
    loop {
        match rx.recv_timeout(case_limit) {
            Ok(Ok((case, time, len, accepted))) => {
                report.cases += 1;
                if accepted {
                    report.accepted += 1;
                } else {
                    report.rejected += 1;
                }
                if time > report.slowest.1 {
                    report.slowest = (case, time, len);
                }
            }
            Ok(Err(why)) => fail(name, &current, &why),
            Err(RecvTimeoutError::Timeout) => fail(name, &current, &format!("hung (no answer within {case_limit:?})")),
            Err(RecvTimeoutError::Disconnected) => break,
        }
    }
    report.elapsed = start.elapsed();
    eprintln!("{report}");
    report
}

/// Writes the current case's input to a file and fails the test naming both.
fn fail(name: &str, current: &Mutex<(usize, Vec<u8>)>, why: &str) -> ! {
    let (case, input) = current.lock().map(|c| c.clone()).unwrap_or_default();
    let dir = std::env::temp_dir().join("vlnbound-fuzz");
    let file: PathBuf = dir.join(format!("{name}-case{case}.bin"));
    let saved = std::fs::create_dir_all(&dir).and_then(|()| std::fs::write(&file, &input));
    let at = if saved.is_ok() { file.display().to_string() } else { "(could not be saved)".into() };
    let preview = String::from_utf8_lossy(&input[..input.len().min(300)]).into_owned();
    panic!("fuzz `{name}` case #{case} {why}; input ({} bytes) at {at}; starts {preview:?}", input.len());
}

#[cfg(test)]
mod tests {
    use super::*;

    fn options(cases: usize, case_limit: Duration) -> Options {
        Options { cases, seconds: None, seed: 3, case_limit }
    }

    fn abc_only(bytes: &[u8]) -> Verdict {
        if bytes == b"abc" { Verdict::Accepted } else { Verdict::Rejected }
    }

    fn failure_of(f: impl FnOnce() -> Report + std::panic::UnwindSafe) -> String {
        let payload = catch_unwind(f).expect_err("the run must fail");
        payload.downcast_ref::<String>().cloned().unwrap_or_default()
    }

    #[test]
    fn a_run_counts_cases_and_verdicts() {
        let seeds = vec![Seed::new("s", b"abc".to_vec())];
        let r = run_with("self-test", seeds, &[], options(50, Duration::from_secs(5)), abc_only);
        assert_eq!(r.cases, 50);
        assert!(r.accepted >= 1 && r.accepted + r.rejected == 50, "{r}");
    }

    #[test]
    fn a_panic_or_a_hang_fails_the_run_naming_the_case_and_its_file() {
        let seeds = || vec![Seed::new("s", b"abc".to_vec())];
        let panic = failure_of(|| {
            run_with("self-panic", seeds(), &[], options(50, Duration::from_secs(5)), |b| {
                assert!(b == b"abc", "boom");
                Verdict::Accepted
            })
        });
        assert!(panic.contains("case #1 panicked") && panic.contains("self-panic-case1.bin"), "{panic}");
        let hang = failure_of(|| {
            run_with("self-hang", seeds(), &[], options(50, Duration::from_millis(100)), |b| {
                if b != b"abc" {
                    std::thread::sleep(Duration::from_secs(2));
                }
                Verdict::Accepted
            })
        });
        assert!(hang.contains(" hung (no answer within 100ms)") && hang.contains("self-hang-case"), "{hang}");
    }
}
