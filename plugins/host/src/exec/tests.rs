use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use super::watch;
use super::*;

fn fast(workers: usize) -> Executor {
    Executor::new(ExecOptions { workers, scan_interval: Duration::from_millis(1) }).unwrap()
}

/// A stand-in for a plugin call: arms the slot like `RawInstance::call`, then blocks.
fn fake_call(plugin: &str, block: Duration, timeout: Duration) -> bool {
    let site = u64::from(watch::intern(plugin)) << 32 | vlnbound_plugin_sdk::abi::Method::Observe as u64;
    let armed = watch::arm(site, timeout);
    std::thread::sleep(block);
    armed.finish()
}

#[test]
fn a_call_past_its_deadline_fails_the_job_and_the_pool_keeps_its_size() {
    let exec = fast(2);
    let noticed = Arc::new(AtomicBool::new(false));
    let n = noticed.clone();
    let stuck = exec.spawn(move || {
        let abandoned = fake_call("fake-hang", Duration::from_millis(300), Duration::from_millis(20));
        n.store(abandoned, Ordering::SeqCst);
        "late result"
    });
    let started = Instant::now();
    match stuck.wait() {
        Err(HostError::Timeout { plugin, method, elapsed }) => {
            assert_eq!((plugin.as_str(), method.as_str()), ("fake-hang", "observe"));
            assert!(elapsed >= Duration::from_millis(20), "{elapsed:?}");
        }
        other => panic!("expected a timeout, got {other:?}"),
    }
    assert!(started.elapsed() < Duration::from_millis(250), "reported before the call returned");
    // The pool still has two workers: two jobs that each wait for the other can both run.
    let barrier = Arc::new(std::sync::Barrier::new(2));
    let jobs: Vec<_> = (0..2)
        .map(|i| {
            let b = barrier.clone();
            move || {
                b.wait();
                i
            }
        })
        .collect();
    let results: Vec<_> = exec.run_all(jobs).into_iter().map(|r| r.unwrap()).collect();
    assert_eq!(results, [0, 1]);
    assert_eq!(exec.replaced_workers(), 1);
    // When the stuck call finally returns, the abandoned thread learns it was abandoned.
    std::thread::sleep(Duration::from_millis(400));
    assert!(noticed.load(Ordering::SeqCst));
}

#[test]
fn calls_within_their_deadline_are_untouched() {
    let exec = fast(1);
    let r = exec.run(|| fake_call("fake-quick", Duration::from_millis(5), Duration::from_secs(5)));
    assert!(!r.unwrap(), "not abandoned");
    assert_eq!(exec.replaced_workers(), 0);
}

#[test]
fn a_job_that_panics_outside_plugin_code_is_reported_not_propagated() {
    let exec = fast(1);
    let r: Result<(), _> = exec.run(|| panic!("harness bug"));
    match r {
        Err(HostError::JobPanicked { message }) => assert_eq!(message, "harness bug"),
        other => panic!("expected JobPanicked, got {other:?}"),
    }
    assert_eq!(exec.run(|| 41 + 1).unwrap(), 42, "the worker survives");
}

#[test]
fn calls_off_a_worker_have_no_deadline() {
    assert!(!fake_call("fake-off-worker", Duration::from_millis(30), Duration::from_millis(1)));
}

#[test]
fn dropping_the_executor_runs_the_queued_jobs_first() {
    let done = Arc::new(AtomicUsize::new(0));
    {
        let exec = fast(2);
        for _ in 0..8 {
            let d = done.clone();
            exec.submit(
                move || std::thread::sleep(Duration::from_millis(5)),
                move |_: Result<(), HostError>| {
                    d.fetch_add(1, Ordering::SeqCst);
                },
            );
        }
    }
    assert_eq!(done.load(Ordering::SeqCst), 8);
}
