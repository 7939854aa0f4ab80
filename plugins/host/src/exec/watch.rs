//! Per-thread deadline slots: what a plugin call arms and the supervisor scans.
//!
//! Arming costs one thread-local read, one clock read and three relaxed/release stores;
//! disarming one atomic swap. Whether the watchdog won is decided by that swap against the
//! watchdog's compare-exchange on the same word, so a call is either finished or abandoned,
//! never both.

use std::cell::Cell;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

/// `deadline_ns` value of a slot with no call in flight.
const IDLE: u64 = 0;
/// `deadline_ns` value of a call the watchdog gave up on.
pub(crate) const EXPIRED: u64 = u64::MAX;

/// Reports the failure of the job running on a slot (a timeout, from the watchdog).
pub(crate) type FailJob = Box<dyn FnOnce(crate::HostError) + Send>;

/// The deadline slot of one worker thread.
#[derive(Default)]
pub(crate) struct Slot {
    /// Deadline of the call in flight, ns since [`epoch`]; [`IDLE`] or [`EXPIRED`].
    pub(crate) deadline_ns: AtomicU64,
    /// Start of the call in flight, ns since [`epoch`].
    pub(crate) started_ns: AtomicU64,
    /// `plugin id << 32 | method id` of the call in flight: the plugin id from [`intern`], the
    /// method id a `Method` code or [`CREATE_ID`].
    pub(crate) site: AtomicU64,
    /// Set once the watchdog abandoned this thread.
    pub(crate) abandoned: AtomicBool,
    /// The failure reporter of the job in progress; whoever takes it reports the job.
    pub(crate) job: Mutex<Option<FailJob>>,
}

thread_local! {
    /// The slot of this thread when it is an executor worker (kept alive by the worker).
    static CURRENT: Cell<*const Slot> = const { Cell::new(std::ptr::null()) };
}

/// Makes `slot` the current thread's slot. The caller keeps `slot` alive for the thread's life.
pub(crate) fn install(slot: &Slot) {
    CURRENT.with(|c| c.set(slot as *const Slot));
}

/// The process-wide time origin of the slots.
pub(crate) fn epoch() -> Instant {
    static EPOCH: OnceLock<Instant> = OnceLock::new();
    *EPOCH.get_or_init(Instant::now)
}

/// Nanoseconds since [`epoch`] (at least 1, so that 0 can mean idle).
pub(crate) fn now_ns() -> u64 {
    (epoch().elapsed().as_nanos() as u64).max(1)
}

/// Method id of instance creation (the `Method` codes start at 1).
pub(crate) const CREATE_ID: u32 = 0;

/// The name of a method id.
fn method_name(id: u32) -> &'static str {
    match vlnbound_plugin_sdk::abi::Method::from_code(id) {
        Some(m) => m.name(),
        None if id == CREATE_ID => "create",
        None => "?",
    }
}

/// Interns a plugin name, returning a small id valid for the life of the process. Names are plugin
/// names: few, so they are leaked.
pub(crate) fn intern(name: &str) -> u32 {
    let mut names = names().lock().unwrap_or_else(|e| e.into_inner());
    if let Some(i) = names.iter().position(|n| *n == name) {
        return i as u32;
    }
    names.push(Box::leak(name.to_string().into_boxed_str()));
    (names.len() - 1) as u32
}

/// The name of an interned id.
pub(crate) fn name_of(id: u32) -> &'static str {
    let names = names().lock().unwrap_or_else(|e| e.into_inner());
    names.get(id as usize).copied().unwrap_or("?")
}

fn names() -> &'static Mutex<Vec<&'static str>> {
    static NAMES: OnceLock<Mutex<Vec<&'static str>>> = OnceLock::new();
    NAMES.get_or_init(|| Mutex::new(Vec::new()))
}

/// An armed deadline; [`Armed::finish`] disarms it.
pub(crate) struct Armed {
    slot: *const Slot,
}

/// Arms the current thread's slot for a call of `site` (`plugin id << 32 | method id`) that
/// may last `timeout`. Off an executor worker this does nothing and the call has no deadline.
#[inline]
pub(crate) fn arm(site: u64, timeout: Duration) -> Armed {
    let slot = CURRENT.with(Cell::get);
    if !slot.is_null() {
        // SAFETY: the worker that installed the slot keeps it alive while it runs.
        let s = unsafe { &*slot };
        let now = now_ns();
        let deadline = now.saturating_add(timeout.as_nanos().min(u64::MAX as u128) as u64).min(EXPIRED - 1);
        s.site.store(site, Ordering::Relaxed);
        s.started_ns.store(now, Ordering::Relaxed);
        // Release: the watchdog that reads the deadline also sees the site and start.
        s.deadline_ns.store(deadline, Ordering::Release);
    }
    Armed { slot }
}

impl Armed {
    /// Disarms; returns `true` if the watchdog abandoned the call meanwhile (its job was
    /// already reported as timed out).
    #[inline]
    pub(crate) fn finish(self) -> bool {
        if self.slot.is_null() {
            return false;
        }
        // SAFETY: as in `arm`.
        let s = unsafe { &*self.slot };
        s.deadline_ns.swap(IDLE, Ordering::AcqRel) == EXPIRED
    }
}

/// What the watchdog found on an expired slot.
pub(crate) struct Expiry {
    /// Plugin name.
    pub(crate) plugin: &'static str,
    /// Method name.
    pub(crate) method: &'static str,
    /// Time in the call so far.
    pub(crate) elapsed: Duration,
}

impl Slot {
    /// If the call in flight passed its deadline at `now`, marks it expired (unless the worker
    /// disarmed first) and the thread abandoned, and returns what it was.
    pub(crate) fn expire(&self, now: u64) -> Option<Expiry> {
        let deadline = self.deadline_ns.load(Ordering::Acquire);
        if deadline == IDLE || deadline == EXPIRED || now < deadline {
            return None;
        }
        let site = self.site.load(Ordering::Relaxed);
        let started = self.started_ns.load(Ordering::Relaxed);
        self.deadline_ns.compare_exchange(deadline, EXPIRED, Ordering::AcqRel, Ordering::Acquire).ok()?;
        self.abandoned.store(true, Ordering::Release);
        Some(Expiry {
            plugin: name_of((site >> 32) as u32),
            method: method_name(site as u32),
            elapsed: Duration::from_nanos(now.saturating_sub(started)),
        })
    }
}
