//! CPU time of the running thread, and the fastest of repeated runs: on a machine shared with
//! other builds, wall-clock time measures the others' load more than the work timed.

use std::time::Duration;

/// The CPU time this thread has run.
pub fn cpu_time() -> Duration {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec through a pointer to a live one.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
}

/// The fastest of at least three runs of `f`, and of as many as fit in about half a second of
/// CPU time.
pub fn fastest<T>(mut f: impl FnMut() -> T) -> Duration {
    let start = cpu_time();
    let mut best = Duration::MAX;
    let mut runs = 0;
    while runs < 3 || (cpu_time() - start < Duration::from_millis(500) && runs < 1000) {
        let t = cpu_time();
        std::hint::black_box(f());
        best = best.min(cpu_time() - t);
        runs += 1;
    }
    best
}
