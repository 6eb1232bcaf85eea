//! Where the engine's rayon work runs.
//!
//! rayon's global pool does not survive `fork()`: a child process (multiprocessing's default on
//! Linux) would wait forever for threads that do not exist. `attn/__init__.py` registers
//! [`_after_fork`] with `os.register_at_fork`, and from then on the child runs the engine in a
//! private pool it builds itself. `ATTN_NUM_THREADS` sets the number of threads (default: one
//! per core), read once, when the first pool is built.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, Ordering};

use pyo3::prelude::*;

static FORKED: AtomicBool = AtomicBool::new(false);
static POOL: OnceLock<Option<rayon::ThreadPool>> = OnceLock::new();
static CHILD_POOL: OnceLock<Option<rayon::ThreadPool>> = OnceLock::new();

/// Threads asked for by `ATTN_NUM_THREADS`, if set to a positive number.
fn requested_threads() -> Option<usize> {
    std::env::var("ATTN_NUM_THREADS").ok()?.trim().parse().ok().filter(|&n| n > 0)
}

fn build(threads: Option<usize>) -> Option<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        b = b.num_threads(n);
    }
    b.build().ok()
}

/// Runs `f` in attn's pool (the global one unless `ATTN_NUM_THREADS` or a fork says otherwise).
pub fn run<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    let pool = if FORKED.load(Ordering::Relaxed) {
        CHILD_POOL.get_or_init(|| build(requested_threads()))
    } else {
        POOL.get_or_init(|| requested_threads().and_then(|n| build(Some(n))))
    };
    match pool {
        Some(p) => p.install(f),
        None => f(),
    }
}

/// The number of threads the engine uses.
#[pyfunction]
pub fn num_threads() -> usize {
    run(rayon::current_num_threads)
}

/// Called in a child process after `fork()`; not for direct use.
#[pyfunction]
pub fn _after_fork() {
    FORKED.store(true, Ordering::Relaxed);
}
