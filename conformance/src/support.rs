//! Test support that is not FMI: a timeout, the process's memory, and the
//! switch for long budgets.

/// Runs `f` on its own thread and fails if it does not finish within `secs`
/// (the thread is then left running: a hang is a failure, not a wait).
pub fn within<T: Send + 'static>(secs: f64, what: &str, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::Builder::new()
        .name(what.into())
        .spawn(move || {
            let _ = tx.send(std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)));
        })
        .unwrap();
    match rx.recv_timeout(std::time::Duration::from_secs_f64(secs)) {
        Ok(Ok(v)) => v,
        Ok(Err(p)) => std::panic::resume_unwind(p),
        Err(_) => panic!("{what}: did not return within {secs} s (hang)"),
    }
}

/// The process's resident set size in kB, from /proc/self/status.
pub fn vm_rss_kb() -> u64 {
    let s = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status");
    s.lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .expect("VmRSS in /proc/self/status")
}

/// An environment variable that turns on a long budget (`CONFORMANCE_LONG=1`).
pub fn long() -> bool {
    std::env::var("CONFORMANCE_LONG").is_ok_and(|v| !v.is_empty() && v != "0")
}
