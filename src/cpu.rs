//! CPU time of this process (user + system, all threads), the clock that benchmarks on a
//! shared machine compare: other processes' load stretches wall time, not this.

/// User + system CPU seconds this process has used so far (NaN if the OS refuses).
pub fn process_seconds() -> f64 {
    // SAFETY: getrusage writes into the zeroed struct it is given.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut usage) } != 0 {
        return f64::NAN;
    }
    let t = |tv: libc::timeval| tv.tv_sec as f64 + tv.tv_usec as f64 * 1e-6;
    t(usage.ru_utime) + t(usage.ru_stime)
}
