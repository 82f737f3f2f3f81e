//! Data parallelism: the one place that touches `rayon`.
//!
//! Only outer loops are parallel, and every parallel loop writes each result to its own
//! slot, so results are bit-identical for any number of threads.

use rayon::prelude::*;

/// Runs `f` on a dedicated pool of `threads` worker threads (0 = one per core).
/// Falls back to the global pool when a pool cannot be created.
pub fn with_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(pool) => pool.install(f),
        Err(_) => f(),
    }
}

/// Number of threads parallel loops currently use.
pub fn current_threads() -> usize {
    rayon::current_num_threads()
}

/// Runs `a` and `b`, possibly in parallel, and returns both results (divide and
/// conquer: each half writes only its own data, so the result does not depend on the
/// number of threads).
pub fn join<A: Send, B: Send>(
    a: impl FnOnce() -> A + Send,
    b: impl FnOnce() -> B + Send,
) -> (A, B) {
    rayon::join(a, b)
}

/// Sorts `v` in parallel (unstable: equal elements may be reordered, so use it where
/// equal elements are indistinguishable or the key is unique, as then the result does
/// not depend on the number of threads).
pub fn sort_unstable<T: Ord + Send>(v: &mut [T]) {
    v.par_sort_unstable();
}

/// Sorts `v` in parallel by `cmp` (unstable; see [`sort_unstable`]).
pub fn sort_unstable_by<T: Send>(v: &mut [T], cmp: impl Fn(&T, &T) -> std::cmp::Ordering + Sync) {
    v.par_sort_unstable_by(cmp);
}

/// Sorts `v` in parallel by `key`, keeping the order of equal keys (stable: the result
/// does not depend on the number of threads).
pub fn sort_by_key<T: Send, K: Ord>(v: &mut [T], key: impl Fn(&T) -> K + Sync) {
    v.par_sort_by_key(key);
}

/// `(0..n).map(f)` evaluated in parallel, results in index order.
pub fn map_indexed<T: Send>(n: usize, f: impl Fn(usize) -> T + Sync + Send) -> Vec<T> {
    (0..n).into_par_iter().map(f).collect()
}

/// `items.iter().map(f)` evaluated in parallel, results in order.
pub fn map_slice<S: Sync, T: Send>(items: &[S], f: impl Fn(&S) -> T + Sync + Send) -> Vec<T> {
    items.par_iter().map(f).collect()
}

/// `items.iter_mut().for_each(f)` in parallel.
pub fn for_each_mut<S: Send>(items: &mut [S], f: impl Fn(&mut S) + Sync + Send) {
    items.par_iter_mut().for_each(f);
}

/// Calls `f(i, row_a, row_b)` for every row `i` of two arrays laid out as rows of
/// `width` items each (`a.len() == b.len() == n * width`), in parallel.
pub fn for_each_row_pair<A: Send, B: Send>(
    a: &mut [A],
    b: &mut [B],
    width: usize,
    f: impl Fn(usize, &mut [A], &mut [B]) + Sync + Send,
) {
    if width == 0 {
        return;
    }
    a.par_chunks_mut(width)
        .zip(b.par_chunks_mut(width))
        .enumerate()
        .for_each(|(i, (ra, rb))| f(i, ra, rb));
}

/// Calls `f(i, row_a, row_b)` for every row `i` of two arrays in compressed-sparse-row
/// layout (`offsets` `#rows+1`, row `i` is `offsets[i]..offsets[i+1]`), in parallel,
/// each call writing only its own rows.
pub fn for_each_csr_row<A: Send, B: Send>(
    offsets: &[usize],
    a: &mut [A],
    b: &mut [B],
    f: impl Fn(usize, &mut [A], &mut [B]) + Sync + Send,
) {
    let n = offsets.len().saturating_sub(1);
    let mut rows: Vec<(usize, &mut [A], &mut [B])> = Vec::with_capacity(n);
    let (mut ra, mut rb) = (a, b);
    for i in 0..n {
        let len = offsets[i + 1] - offsets[i];
        let (ha, ta) = ra.split_at_mut(len);
        let (hb, tb) = rb.split_at_mut(len);
        rows.push((i, ha, hb));
        ra = ta;
        rb = tb;
    }
    rows.into_par_iter()
        .with_min_len(256)
        .for_each(|(i, ra, rb)| f(i, ra, rb));
}
