//! Helpers of the benches: the clock they read, the median they report, and the release
//! cdylib they load (built beside the bench's `deps/`).

use std::path::PathBuf;
use std::time::Duration;

/// CPU time of the calling thread: unlike wall time, it does not count the time the thread
/// waits for a core, which matters on a shared machine.
#[cfg(target_os = "linux")]
pub fn thread_cpu_time() -> Duration {
    #[repr(C)]
    struct Timespec {
        sec: i64,
        nsec: i64,
    }
    unsafe extern "C" {
        fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
    }
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut t = Timespec { sec: 0, nsec: 0 };
    // SAFETY: `t` is a valid out-pointer; the clock id is Linux's.
    unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut t) };
    Duration::new(t.sec as u64, t.nsec as u32)
}

/// Wall time since the epoch where no thread clock is known.
#[cfg(not(target_os = "linux"))]
pub fn thread_cpu_time() -> Duration {
    std::time::UNIX_EPOCH.elapsed().unwrap_or_default()
}

/// The median of `v` (the upper one of an even count); zero for none.
pub fn median(v: &[Duration]) -> Duration {
    let mut v = v.to_vec();
    v.sort();
    v.get(v.len() / 2).copied().unwrap_or_default()
}

/// The cdylib of crate `lib_name` (`vlnbound_nearest_k`) in the bench's profile directory (or
/// its `deps/`); panics naming the file and what builds it when it is missing.
pub fn cdylib(lib_name: &str) -> PathBuf {
    let file = format!("{}{lib_name}{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX);
    let exe = std::env::current_exe().unwrap_or_default();
    let deps = exe.parent().map(PathBuf::from).unwrap_or_default();
    let candidates = [deps.parent().map(|p| p.join(&file)), Some(deps.join(&file))];
    candidates.into_iter().flatten().find(|p| p.is_file()).unwrap_or_else(|| {
        panic!(
            "{file} is missing beside {}: build the release cdylibs first (`cargo build --release --workspace`)",
            deps.display()
        )
    })
}
