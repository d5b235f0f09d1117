//! Work spread over threads with results that do not depend on how many: a slice's independent
//! pieces (one minor's curve, one grid cell's pairs, one block of arcs) are taken by the threads
//! from a shared counter, and their results are put back in index order.
//!
//! **Guaranteed:** with any number of threads the results are the ones a single thread gives,
//! in the same order (each piece is a pure function of its index; nothing is shared but the
//! counter). **Not guaranteed:** a speed-up; the threads are started for each call (some tens of
//! microseconds), so callers use one thread for small work.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// `f(i)` for every `i` in `0..n`, in order, computed on up to `jobs` threads (scoped, started
/// for this call) that take blocks of `block` consecutive indices at a time. One thread (no
/// thread started) when `jobs <= 1` or the work fits in one block.
pub(crate) fn map_indexed<T: Send>(
    n: usize,
    jobs: usize,
    block: usize,
    f: impl Fn(usize) -> T + Sync,
) -> Vec<T> {
    let block = block.max(1);
    if jobs <= 1 || n <= block {
        return (0..n).map(f).collect();
    }
    let next = AtomicUsize::new(0);
    let mut parts: Vec<(usize, Vec<T>)> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..jobs.min(n.div_ceil(block)))
            .map(|_| {
                s.spawn(|| {
                    let mut mine = Vec::new();
                    loop {
                        let start = next.fetch_add(block, Ordering::Relaxed);
                        if start >= n {
                            break mine;
                        }
                        mine.push((start, (start..(start + block).min(n)).map(&f).collect()));
                    }
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| match w.join() {
                Ok(parts) => parts,
                Err(panic) => std::panic::resume_unwind(panic),
            })
            .collect()
    });
    parts.sort_unstable_by_key(|p| p.0);
    parts.into_iter().flat_map(|p| p.1).collect()
}

/// `f(chunk)` on every chunk of `items` of `block` consecutive elements, on up to `jobs` threads
/// (scoped, started for this call). One thread when `jobs <= 1` or `items` fits in one block.
/// `f` may change its chunk; it must not depend on which chunks came before.
pub(crate) fn for_each_chunk<T: Send>(
    items: &mut [T],
    jobs: usize,
    block: usize,
    f: impl Fn(&mut [T]) + Sync,
) {
    let block = block.max(1);
    if jobs <= 1 || items.len() <= block {
        f(items);
        return;
    }
    let threads = jobs.min(items.len().div_ceil(block));
    let queue = Mutex::new(items.chunks_mut(block));
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| loop {
                // A poisoned lock means another thread panicked: the scope re-raises that.
                let chunk = match queue.lock() {
                    Ok(mut q) => q.next(),
                    Err(_) => None,
                };
                match chunk {
                    Some(c) => f(c),
                    None => break,
                }
            });
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_are_in_index_order_for_any_number_of_threads() {
        let one = map_indexed(1000, 1, 7, |i| i * i);
        for jobs in [2, 3, 8] {
            assert_eq!(map_indexed(1000, jobs, 7, |i| i * i), one);
        }
        assert_eq!(map_indexed(0, 4, 7, |i| i), Vec::<usize>::new());
        assert_eq!(map_indexed(5, 4, 100, |i| i), vec![0, 1, 2, 3, 4]);
    }

    #[test]
    fn every_chunk_is_visited_once() {
        for jobs in [1, 2, 5] {
            let mut v: Vec<usize> = (0..1003).collect();
            for_each_chunk(&mut v, jobs, 10, |c| c.iter_mut().for_each(|x| *x += 1));
            assert!(v.iter().enumerate().all(|(i, &x)| x == i + 1), "{jobs}");
        }
    }
}
