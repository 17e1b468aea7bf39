//! How many cores one learner uses, chosen deliberately.
//!
//! Measured on this project's 2-core machine: for 64-wide MLPs one thread is
//! about twice as fast as candle's default pool for updates (the products are
//! far below the size where splitting pays), so every learner computes on one
//! thread and independent seeds run on separate cores instead. Only batched
//! inference of many inputs (a planner's distance table) splits rows across
//! cores, and only when a run is given more than one compute thread.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Once;

static COMPUTE_THREADS: AtomicUsize = AtomicUsize::new(1);

/// Threads a single network computation may use (default 1).
pub fn compute_threads() -> usize {
    COMPUTE_THREADS.load(Ordering::Relaxed)
}

/// Set the threads a single network computation may use (at least 1).
pub fn set_compute_threads(n: usize) {
    COMPUTE_THREADS.store(n.max(1), Ordering::Relaxed);
}

/// The gemm parallelism for one layer product.
pub fn gemm_parallelism() -> gemm::Parallelism {
    match compute_threads() {
        1 => gemm::Parallelism::None,
        n => gemm::Parallelism::Rayon(n),
    }
}

/// The cores of this machine.
pub fn cores() -> usize {
    std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
}

static TUNE: Once = Once::new();

/// Keep freed memory instead of returning it to the kernel. candle allocates a
/// fresh buffer per op; with glibc's defaults the ~256 KB buffers of a
/// 1,000-row forward pass are mmapped and unmapped every call, which measured
/// 2.4× slower on one thread and 5× on two. Idempotent; call it before
/// training.
pub fn tune_allocator() {
    TUNE.call_once(|| {
        #[cfg(all(target_os = "linux", target_env = "gnu"))]
        // SAFETY: mallopt only changes allocator thresholds; it is called once,
        // before the learners allocate.
        unsafe {
            libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
            libc::mallopt(libc::M_TRIM_THRESHOLD, 256 << 20);
        }
    });
}

/// The host's CPU model, core count and the vector flags that decide the
/// learners' speed, for benchmark output: figures mean nothing without them.
pub fn host() -> String {
    let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let field = |name: &str| {
        info.lines()
            .find(|l| l.starts_with(name))
            .and_then(|l| l.split_once(':'))
            .map(|(_, v)| v.trim().to_string())
    };
    let model = field("model name").unwrap_or_else(|| std::env::consts::ARCH.to_string());
    let flags = field("flags").unwrap_or_default();
    let wanted = ["avx2", "fma", "avx512f", "avx512vl", "avx512_bf16", "amx_tile"];
    let has: Vec<&str> = wanted
        .iter()
        .copied()
        .filter(|w| flags.split_whitespace().any(|f| f == *w))
        .collect();
    format!(
        "{model}; {} cores; flags {}",
        cores(),
        if has.is_empty() {
            "none of avx2/fma/avx512".to_string()
        } else {
            has.join(" ")
        }
    )
}
