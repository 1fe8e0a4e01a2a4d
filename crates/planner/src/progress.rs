//! Progress reports and memory limits for long preparations.

use std::sync::Arc;

/// A callback for long preparations, called from any thread with a stage name, the work done
/// and the work in all; the command line draws it as a progress bar. `Progress::default()`
/// reports nothing.
///
/// ```
/// use std::sync::atomic::{AtomicU64, Ordering};
/// use std::sync::Arc;
/// use viaplan_planner::Progress;
/// let last = Arc::new(AtomicU64::new(0));
/// let seen = last.clone();
/// let p = Progress::new(move |_stage, done, _total| seen.store(done, Ordering::Relaxed));
/// p.report("visibility", 3, 10);
/// assert_eq!(last.load(Ordering::Relaxed), 3);
/// ```
#[derive(Clone, Default)]
pub struct Progress(Option<Arc<ProgressFn>>);

/// The callback a [`Progress`] holds: stage, done, total.
type ProgressFn = dyn Fn(&str, u64, u64) + Send + Sync;

impl Progress {
    /// Reports through `f`.
    pub fn new(f: impl Fn(&str, u64, u64) + Send + Sync + 'static) -> Self {
        Progress(Some(Arc::new(f)))
    }

    /// Reports `done` of `total` in `stage`.
    pub fn report(&self, stage: &str, done: u64, total: u64) {
        if let Some(f) = &self.0 {
            f(stage, done, total);
        }
    }
}

impl std::fmt::Debug for Progress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_some() { "Progress(on)" } else { "Progress(off)" })
    }
}

/// Options compare equal whatever their progress callbacks.
impl PartialEq for Progress {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// The memory a preparation may take by default: three quarters of what the system reports
/// available (`MemAvailable` of `/proc/meminfo`), or no limit where that is unknown.
pub fn default_memory_limit() -> Option<usize> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let kb: usize = text.lines().find(|l| l.starts_with("MemAvailable:"))?.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 4 * 3 * 1024)
}
