//! The worker pool and its supervisor thread.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::thread::JoinHandle;

use super::ExecOptions;
use super::watch::{self, FailJob, Slot};
use crate::HostError;

/// A job, type-erased: `run` returns the closure that delivers its result.
struct Job {
    run: Box<dyn FnOnce() -> Box<dyn FnOnce() + Send> + Send>,
    fail: FailJob,
}

type Queue = Arc<Mutex<mpsc::Receiver<Job>>>;

struct Shared {
    shutdown: AtomicBool,
    replaced: AtomicUsize,
    spawned: AtomicUsize,
}

/// A pool of worker threads with a deadline watchdog (see the [module docs](super)).
///
/// Dropping the executor closes its queue and waits until the queued jobs have finished or
/// timed out (a job stuck outside plugin code would keep it waiting).
pub struct Executor {
    sender: Option<mpsc::Sender<Job>>,
    supervisor: Option<JoinHandle<()>>,
    shared: Arc<Shared>,
    workers: usize,
}

impl Executor {
    /// Starts `options.workers` workers (at least 1) and the watchdog.
    pub fn new(options: ExecOptions) -> Result<Self, HostError> {
        let workers = options.workers.max(1);
        let (sender, receiver) = mpsc::channel::<Job>();
        let queue: Queue = Arc::new(Mutex::new(receiver));
        let shared = Arc::new(Shared {
            shutdown: AtomicBool::new(false),
            replaced: AtomicUsize::new(0),
            spawned: AtomicUsize::new(0),
        });
        let mut live = Vec::with_capacity(workers);
        for _ in 0..workers {
            live.push(spawn_worker(&queue, &shared)?);
        }
        let sup_shared = shared.clone();
        let supervisor = std::thread::Builder::new()
            .name("vlnbound-watchdog".into())
            .spawn(move || supervise(live, queue, sup_shared, options.scan_interval))
            .map_err(|e| HostError::Executor { detail: format!("cannot start the watchdog thread: {e}") })?;
        Ok(Self { sender: Some(sender), supervisor: Some(supervisor), shared, workers })
    }

    /// Number of workers the pool keeps.
    pub fn workers(&self) -> usize {
        self.workers
    }

    /// Number of workers abandoned after a timeout and replaced so far.
    pub fn replaced_workers(&self) -> usize {
        self.shared.replaced.load(Ordering::Acquire)
    }

    /// Runs `job` on a worker; `done` receives its result exactly once: from the worker
    /// (value or [`HostError::JobPanicked`]) or from the watchdog ([`HostError::Timeout`]).
    /// `done` must be quick (it may run on the watchdog thread).
    pub fn submit<R, F, D>(&self, job: F, done: D)
    where
        R: Send + 'static,
        F: FnOnce() -> R + Send + 'static,
        D: FnOnce(Result<R, HostError>) + Send + 'static,
    {
        let done = Arc::new(Mutex::new(Some(done)));
        let on_fail = done.clone();
        let fail: FailJob = Box::new(move |e| {
            if let Some(d) = on_fail.lock().unwrap_or_else(|p| p.into_inner()).take() {
                d(Err(e));
            }
        });
        let run: Box<dyn FnOnce() -> Box<dyn FnOnce() + Send> + Send> = Box::new(move || {
            let value = job();
            Box::new(move || {
                if let Some(d) = done.lock().unwrap_or_else(|p| p.into_inner()).take() {
                    d(Ok(value));
                }
            })
        });
        let sent = self.sender.as_ref().map(|s| s.send(Job { run, fail }));
        if let Some(Err(mpsc::SendError(job))) = sent {
            (job.fail)(HostError::Executor { detail: "the executor has shut down".into() });
        }
    }
}

impl Drop for Executor {
    fn drop(&mut self) {
        // Closing the queue lets idle workers exit once it is drained.
        self.sender = None;
        self.shared.shutdown.store(true, Ordering::Release);
        if let Some(s) = self.supervisor.take() {
            let _ = s.join();
        }
    }
}

fn spawn_worker(queue: &Queue, shared: &Arc<Shared>) -> Result<(Arc<Slot>, JoinHandle<()>), HostError> {
    let slot = Arc::new(Slot::default());
    let n = shared.spawned.fetch_add(1, Ordering::AcqRel);
    let (q, s) = (queue.clone(), slot.clone());
    let handle = std::thread::Builder::new()
        .name(format!("vlnbound-worker-{n}"))
        .spawn(move || work(q, s))
        .map_err(|e| HostError::Executor { detail: format!("cannot start a worker thread: {e}") })?;
    Ok((slot, handle))
}

fn work(queue: Queue, slot: Arc<Slot>) {
    watch::install(&slot);
    loop {
        let next = queue.lock().unwrap_or_else(|p| p.into_inner()).recv();
        let Ok(job) = next else { return };
        *slot.job.lock().unwrap_or_else(|p| p.into_inner()) = Some(job.fail);
        let outcome = catch_unwind(AssertUnwindSafe(job.run));
        let fail = slot.job.lock().unwrap_or_else(|p| p.into_inner()).take();
        match (fail, outcome) {
            // The watchdog reported this job as timed out and abandoned the thread: drop the
            // late result and leave (a replacement worker already runs).
            (None, _) => return,
            (Some(_), Ok(deliver)) => deliver(),
            (Some(fail), Err(payload)) => {
                let message = vlnbound_plugin_sdk::wire::panic_message(payload.as_ref());
                fail(HostError::JobPanicked { message });
            }
        }
        if slot.abandoned.load(Ordering::Acquire) {
            return;
        }
    }
}

fn supervise(mut live: Vec<(Arc<Slot>, JoinHandle<()>)>, queue: Queue, shared: Arc<Shared>, scan: std::time::Duration) {
    loop {
        std::thread::sleep(scan);
        let now = watch::now_ns();
        for entry in live.iter_mut() {
            // Taking the reporter under the slot's lock decides the race with the worker
            // finishing the job: exactly one of them reports it.
            let expired = {
                let mut job = entry.0.job.lock().unwrap_or_else(|p| p.into_inner());
                entry.0.expire(now).map(|expiry| (expiry, job.take()))
            };
            if entry.0.abandoned.load(Ordering::Acquire) {
                // Replace the abandoned worker before reporting, so a caller that sees the
                // timeout sees the pool at full size. Its JoinHandle is dropped, never joined;
                // if no thread can be started now, the entry stays abandoned and is retried.
                match spawn_worker(&queue, &shared) {
                    Ok(fresh) => {
                        *entry = fresh;
                        shared.replaced.fetch_add(1, Ordering::AcqRel);
                    }
                    Err(e) => tracing::error!("{e}"),
                }
            }
            if let Some((expiry, Some(fail))) = expired {
                let (plugin, method) = (expiry.plugin.to_string(), expiry.method.to_string());
                fail(HostError::Timeout { plugin, method, elapsed: expiry.elapsed });
            }
        }
        if shared.shutdown.load(Ordering::Acquire) && live.iter().all(|(_, h)| h.is_finished()) {
            return;
        }
    }
}
