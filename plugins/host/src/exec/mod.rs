//! The executor: a pool of worker threads that run whole jobs (an episode, a conformance
//! check), and a watchdog that enforces per-call plugin deadlines without per-call overhead.
//!
//! Before each plugin call, the calling worker arms a per-thread deadline slot (a few atomic
//! stores, see `watch`); it disarms after. A supervisor thread scans the slots every
//! [`ExecOptions::scan_interval`]. When a deadline passes, the job is reported failed with
//! [`HostError::Timeout`], the stuck worker is abandoned (never joined; its plugin instance is
//! never called or destroyed again; if the call ever returns, the worker notices, drops the
//! result and exits), and a replacement worker is spawned, so the pool keeps its size and the
//! run goes on. A job that panics outside plugin code is reported as [`HostError::JobPanicked`].
//!
//! Plugin calls made off a worker thread have no deadline.

mod pool;
pub(crate) mod watch;

use std::sync::mpsc;
use std::time::Duration;

pub use pool::Executor;

use crate::HostError;

/// How the executor runs.
#[derive(Debug, Clone, PartialEq)]
pub struct ExecOptions {
    /// Number of worker threads (at least 1).
    pub workers: usize,
    /// How often the watchdog scans the deadline slots; a timeout is noticed at most this
    /// late.
    pub scan_interval: Duration,
}

impl Default for ExecOptions {
    fn default() -> Self {
        Self { workers: 1, scan_interval: Duration::from_millis(5) }
    }
}

/// The pending result of a job submitted with [`Executor::spawn`].
#[derive(Debug)]
pub struct JobHandle<R> {
    rx: mpsc::Receiver<Result<R, HostError>>,
}

impl<R> JobHandle<R> {
    /// Waits for the job: its value, or why it failed (timeout, panic).
    pub fn wait(self) -> Result<R, HostError> {
        self.rx
            .recv()
            .unwrap_or_else(|_| Err(HostError::Executor { detail: "the job was dropped without a result".into() }))
    }

    /// The result if the job has finished.
    pub fn try_wait(&self) -> Option<Result<R, HostError>> {
        self.rx.try_recv().ok()
    }
}

impl Executor {
    /// Runs `job` on a worker and returns a handle to its result.
    pub fn spawn<R, F>(&self, job: F) -> JobHandle<R>
    where
        R: Send + 'static,
        F: FnOnce() -> R + Send + 'static,
    {
        let (tx, rx) = mpsc::sync_channel(1);
        self.submit(job, move |result| {
            // The handle may have been dropped; then nobody wants the result.
            let _ = tx.send(result);
        });
        JobHandle { rx }
    }

    /// Runs `job` on a worker and waits for it.
    pub fn run<R, F>(&self, job: F) -> Result<R, HostError>
    where
        R: Send + 'static,
        F: FnOnce() -> R + Send + 'static,
    {
        self.spawn(job).wait()
    }

    /// Runs every job of `jobs` and returns their results in order.
    pub fn run_all<R, F>(&self, jobs: impl IntoIterator<Item = F>) -> Vec<Result<R, HostError>>
    where
        R: Send + 'static,
        F: FnOnce() -> R + Send + 'static,
    {
        let handles: Vec<_> = jobs.into_iter().map(|j| self.spawn(j)).collect();
        handles.into_iter().map(JobHandle::wait).collect()
    }
}

#[cfg(test)]
mod tests;
