//! Deterministic parallel helpers.
//!
//! Every parallel loop in the engine writes each output element from exactly one task and sums
//! in a fixed order, so results are bit-identical for any thread count. Reductions go through
//! fixed-size chunks ([`REDUCTION_CHUNK`]) whose partial results are combined sequentially, never
//! through rayon's adaptive splitting.

use rayon::prelude::*;

/// Smallest number of elements one parallel task gets: below it the thread hand-off costs more
/// than the work (a 10-staple scene runs on one thread; a 1000-staple one uses all of them).
pub const MIN_LEN: usize = 256;

/// Elements per chunk of a deterministic reduction.
pub const REDUCTION_CHUNK: usize = 2048;

struct SendPtr<T>(*mut T);
impl<T> Clone for SendPtr<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for SendPtr<T> {}
// SAFETY: the pointer is only used to build disjoint sub-slices, see `for_each_segment_mut`.
unsafe impl<T: Send> Send for SendPtr<T> {}
unsafe impl<T: Send> Sync for SendPtr<T> {}
impl<T> SendPtr<T> {
    fn get(self) -> *mut T {
        self.0
    }
}

/// A slice that parallel tasks write disjoint ranges of, each task taking its own range.
pub struct DisjointMut<'a, T> {
    ptr: SendPtr<T>,
    len: usize,
    _borrow: std::marker::PhantomData<&'a mut [T]>,
}

// SAFETY: the tasks reach the elements only through `range`, whose callers promise disjoint
// ranges, so no element is shared between threads.
unsafe impl<T: Send> Send for DisjointMut<'_, T> {}
unsafe impl<T: Send> Sync for DisjointMut<'_, T> {}

impl<'a, T> DisjointMut<'a, T> {
    /// `data`, mutably borrowed for as long as the ranges live.
    pub fn new(data: &'a mut [T]) -> Self {
        Self {
            ptr: SendPtr(data.as_mut_ptr()),
            len: data.len(),
            _borrow: std::marker::PhantomData,
        }
    }

    /// Elements `r` of the slice.
    ///
    /// # Safety
    /// No two ranges taken from one `DisjointMut` and alive at the same time may overlap.
    ///
    /// # Panics
    /// If `r` is not inside the slice.
    #[allow(clippy::mut_from_ref)]
    pub unsafe fn range(&self, r: std::ops::Range<usize>) -> &'a mut [T] {
        assert!(
            r.start <= r.end && r.end <= self.len,
            "range {r:?} past {}",
            self.len
        );
        // SAFETY: inside the slice (checked above), and disjoint from every other live range
        // (the caller's promise), while the slice stays mutably borrowed.
        unsafe { std::slice::from_raw_parts_mut(self.ptr.get().add(r.start), r.end - r.start) }
    }
}

/// Calls `f(k, &mut data[offsets[k]..offsets[k+1]])` for every k, in parallel.
///
/// # Panics
/// If `offsets` is not non-decreasing or its last entry exceeds `data.len()`.
pub fn for_each_segment_mut<T, F>(data: &mut [T], offsets: &[u32], f: F)
where
    T: Send,
    F: Fn(usize, &mut [T]) + Sync + Send,
{
    assert!(
        offsets.windows(2).all(|w| w[0] <= w[1]),
        "offsets must be sorted"
    );
    assert!(
        offsets.last().is_none_or(|&e| e as usize <= data.len()),
        "offsets past the end"
    );
    let ptr = SendPtr(data.as_mut_ptr());
    (0..offsets.len().saturating_sub(1))
        .into_par_iter()
        .for_each(|k| {
            let (a, b) = (offsets[k] as usize, offsets[k + 1] as usize);
            // SAFETY: sorted offsets make the ranges [a, b) pairwise disjoint and inside `data`,
            // and `data` is mutably borrowed for the whole call.
            let seg = unsafe { std::slice::from_raw_parts_mut(ptr.get().add(a), b - a) };
            f(k, seg);
        });
}

/// Collects `f(k, &mut a[offsets[k]..offsets[k+1]], &mut b[offsets[k]..offsets[k+1]])` for
/// every k into `out`, in parallel, k in order.
///
/// # Panics
/// If `offsets` is not non-decreasing or its last entry exceeds either slice's length.
pub fn map_segments_mut2<A, B, R, F>(
    a: &mut [A],
    b: &mut [B],
    offsets: &[u32],
    min_len: usize,
    out: &mut Vec<R>,
    f: F,
) where
    A: Send,
    B: Send,
    R: Send,
    F: Fn(usize, &mut [A], &mut [B]) -> R + Sync + Send,
{
    assert!(
        offsets.windows(2).all(|w| w[0] <= w[1]),
        "offsets must be sorted"
    );
    assert!(
        offsets
            .last()
            .is_none_or(|&e| e as usize <= a.len() && e as usize <= b.len()),
        "offsets past the end"
    );
    let (pa, pb) = (SendPtr(a.as_mut_ptr()), SendPtr(b.as_mut_ptr()));
    (0..offsets.len().saturating_sub(1))
        .into_par_iter()
        .with_min_len(min_len)
        .map(|k| {
            let (lo, hi) = (offsets[k] as usize, offsets[k + 1] as usize);
            // SAFETY: as in `for_each_segment_mut`, the ranges are disjoint and inside both
            // slices, which stay mutably borrowed for the whole call.
            let (sa, sb) = unsafe {
                (
                    std::slice::from_raw_parts_mut(pa.get().add(lo), hi - lo),
                    std::slice::from_raw_parts_mut(pb.get().add(lo), hi - lo),
                )
            };
            f(k, sa, sb)
        })
        .collect_into_vec(out);
}

/// Sum of `f(x)` over `items` in a thread-count-independent order.
pub fn par_sum<T: Sync>(items: &[T], f: impl Fn(usize, &T) -> f64 + Sync + Send) -> f64 {
    let partial: Vec<f64> = items
        .par_chunks(REDUCTION_CHUNK)
        .enumerate()
        .map(|(c, chunk)| {
            chunk
                .iter()
                .enumerate()
                .map(|(k, x)| f(c * REDUCTION_CHUNK + k, x))
                .sum::<f64>()
        })
        .collect();
    partial.iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_are_disjoint_and_complete() {
        let mut data = vec![0u32; 10];
        let offsets = [0, 3, 3, 7, 10];
        for_each_segment_mut(&mut data, &offsets, |k, seg| {
            seg.iter_mut().for_each(|x| *x = k as u32)
        });
        assert_eq!(data, vec![0, 0, 0, 2, 2, 2, 2, 3, 3, 3]);
    }

    #[test]
    fn sum_is_independent_of_thread_count() {
        let xs: Vec<f64> = (0..100_000)
            .map(|k| ((k * 7919) % 1000) as f64 * 1e-3 + 1e-17)
            .collect();
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let two = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let a = one.install(|| par_sum(&xs, |_, x| *x));
        let b = two.install(|| par_sum(&xs, |_, x| *x));
        assert_eq!(a.to_bits(), b.to_bits());
    }
}
