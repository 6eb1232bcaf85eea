//! Deterministic parallel passes over the points: fixed chunks, results kept in chunk order, so
//! that a fit gives the same bits whatever the number of threads.

use std::ops::Range;

/// Points per chunk.
pub(crate) const CHUNK: usize = 4096;

/// `f` applied to each chunk `[i·CHUNK, (i+1)·CHUNK) ∩ [0, len)`, in parallel when asked, results
/// in chunk order (written into `out`, whose allocation is reused).
pub(crate) fn map_chunks_into<T, F>(len: usize, parallel: bool, f: F, out: &mut Vec<T>)
where
    T: Send,
    F: Fn(Range<usize>) -> T + Sync + Send,
{
    let range = |i: usize| i * CHUNK..((i + 1) * CHUNK).min(len);
    let n = len.div_ceil(CHUNK);
    out.clear();
    #[cfg(feature = "rayon")]
    if parallel {
        use rayon::prelude::*;
        (0..n).into_par_iter().map(|i| f(range(i))).collect_into_vec(out);
        return;
    }
    let _ = parallel;
    out.extend((0..n).map(|i| f(range(i))));
}

/// As [`map_chunks_into`], into a new vector.
pub(crate) fn map_chunks<T, F>(len: usize, parallel: bool, f: F) -> Vec<T>
where
    T: Send,
    F: Fn(Range<usize>) -> T + Sync + Send,
{
    let mut out = Vec::new();
    map_chunks_into(len, parallel, f, &mut out);
    out
}
