//! What the examples share: the thread's CPU time, the figure they print beside the wall time
//! (less sensitive to a loaded machine).

/// User CPU time of this thread, s, from `/proc/thread-self/stat` (Linux; `None` elsewhere).
pub fn thread_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    // Fields after the parenthesised command name; utime is field 14 (index 11 here).
    let rest = stat.rsplit_once(')')?.1;
    let utime: f64 = rest.split_whitespace().nth(11)?.parse().ok()?;
    Some(utime / 100.0)
}
