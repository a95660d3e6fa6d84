//! A test's checks on a thread with a main thread's 8 MiB of stack, where a test thread's 2 MiB is
//! too little: deep recursion at a named limit, or a debug build's frames of kernels on lanes of
//! eight f64 (every temporary kept, 64 bytes each).

/// Runs `checks` on a thread with 8 MiB of stack, and fails as it fails.
pub fn with_main_stack(checks: fn()) {
    std::thread::Builder::new()
        .stack_size(8 << 20)
        .spawn(checks)
        .expect("a thread")
        .join()
        .expect("the checks pass");
}
