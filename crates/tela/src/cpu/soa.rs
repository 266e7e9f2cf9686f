//! Structure-of-arrays storage: one contiguous array per component, so that the
//! spring kernel streams through memory and vectorises.
//!
//! Each array starts at its own offset within a 4 KiB page ([`Lane`]). A
//! spring reads 18 streams at once (9 arrays at both ends); arrays that start
//! at the same page offset (every large allocation does: the allocator maps
//! them page-aligned) put all of them into the same few L1 sets, more lines
//! than the set has ways, and their loads into false dependences on the
//! stores to the force arrays (4 KiB aliasing).

use std::cell::Cell;
use std::ops::{Deref, DerefMut};

use crate::real::Real;

/// Cache lines in a 4 KiB page.
const PAGE_LINES: usize = 64;
/// Lines between the starts of two arrays allocated one after the other: odd,
/// so successive arrays go through every line of the page.
const STAGGER_LINES: usize = 7;

/// A `Vec` whose data starts at a page offset of its own (see the module
/// doc): the values are `buf[start..]`.
pub struct Lane<T> {
    buf: Vec<T>,
    start: usize,
}

impl<T: Real> Lane<T> {
    /// The values of `it`, at the next page offset.
    pub fn from_iter_staggered(it: impl ExactSizeIterator<Item = T>) -> Self {
        thread_local! {
            // Per thread, so that what one thread allocates is staggered whatever others do.
            static NEXT: Cell<usize> = const { Cell::new(0) };
        }
        let size = std::mem::size_of::<T>();
        let page = PAGE_LINES * 64 / size;
        let mut buf = Vec::with_capacity(it.len() + page);
        let line = NEXT.with(|k| k.replace(k.get() + STAGGER_LINES)) % PAGE_LINES;
        let at = buf.as_ptr() as usize;
        let want = (line * 64 + PAGE_LINES * 64 - at % (PAGE_LINES * 64)) % (PAGE_LINES * 64);
        // Allocations are aligned to 16 bytes at least, so `want` is a whole
        // number of values (else the nearest below).
        let start = want / size;
        buf.resize(start, T::zero());
        buf.extend(it);
        Self { buf, start }
    }
    pub fn zeros(n: usize) -> Self {
        Self::from_iter_staggered(std::iter::repeat_n(T::zero(), n))
    }
}

impl<T: Real> FromIterator<T> for Lane<T> {
    fn from_iter<I: IntoIterator<Item = T>>(it: I) -> Self {
        let v: Vec<T> = it.into_iter().collect();
        Self::from_iter_staggered(v.into_iter())
    }
}

impl<T> Deref for Lane<T> {
    type Target = [T];
    #[inline(always)]
    fn deref(&self) -> &[T] {
        &self.buf[self.start..]
    }
}

impl<T> DerefMut for Lane<T> {
    #[inline(always)]
    fn deref_mut(&mut self) -> &mut [T] {
        &mut self.buf[self.start..]
    }
}

impl<'a, T> IntoIterator for &'a Lane<T> {
    type Item = &'a T;
    type IntoIter = std::slice::Iter<'a, T>;
    fn into_iter(self) -> Self::IntoIter {
        self.deref().iter()
    }
}

impl<'a, T> IntoIterator for &'a mut Lane<T> {
    type Item = &'a mut T;
    type IntoIter = std::slice::IterMut<'a, T>;
    fn into_iter(self) -> Self::IntoIter {
        self.deref_mut().iter_mut()
    }
}

impl<T: std::fmt::Debug> std::fmt::Debug for Lane<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

#[derive(Debug)]
pub struct Soa<T> {
    pub c: [Lane<T>; 3],
}

impl<T: Real> Soa<T> {
    pub fn zeros(n: usize) -> Self {
        Self { c: std::array::from_fn(|_| Lane::zeros(n)) }
    }
    pub fn from_f64(v: &[[f64; 3]]) -> Self {
        Self { c: std::array::from_fn(|d| Lane::from_iter_staggered(v.iter().map(|p| T::of(p[d])))) }
    }
    pub fn fill_zero(&mut self) {
        self.c.iter_mut().for_each(|c| c.fill(T::zero()));
    }
    pub fn copy_from(&mut self, o: &Self) {
        self.c.iter_mut().zip(&o.c).for_each(|(a, b)| a.copy_from_slice(b));
    }
    pub fn refs(&self) -> [&[T]; 3] {
        [&self.c[0], &self.c[1], &self.c[2]]
    }
    pub fn muts(&mut self) -> [&mut [T]; 3] {
        self.c.each_mut().map(|c| &mut c[..])
    }
}

/// Position or velocity as an unevaluated sum `hi + lo` (two-sum compensated).
#[derive(Debug)]
pub struct Compensated<T> {
    pub hi: Soa<T>,
    pub lo: Soa<T>,
}

impl<T: Real> Compensated<T> {
    pub fn from_f64(v: &[[f64; 3]]) -> Self {
        let hi: Soa<T> = Soa::from_f64(v);
        let lo = Soa {
            c: std::array::from_fn(|d| v.iter().zip(hi.c[d].iter()).map(|(p, h)| T::of(p[d] - h.f64())).collect()),
        };
        Self { hi, lo }
    }
    pub fn to_f64(&self, out: &mut Vec<[f64; 3]>) {
        out.clear();
        let n = self.hi.c[0].len();
        out.extend((0..n).map(|p| std::array::from_fn(|d| self.hi.c[d][p].f64() + self.lo.c[d][p].f64())));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn page_offset<T>(c: &[T]) -> usize {
        c.as_ptr() as usize % (PAGE_LINES * 64)
    }

    #[test]
    fn lanes_hold_their_values_and_start_at_different_page_offsets() {
        let n = 300_000; // large enough for the allocator to map it page-aligned
        let lanes: Vec<Lane<f32>> = (0..9).map(|k| (0..n).map(|i| (i + k) as f32).collect()).collect();
        for (k, l) in lanes.iter().enumerate() {
            assert_eq!(l.len(), n);
            assert!(l.iter().enumerate().all(|(i, &x)| x == (i + k) as f32));
        }
        let mut offsets: Vec<usize> = lanes.iter().map(|l| page_offset(l)).collect();
        assert!(offsets.iter().all(|o| o % 64 == 0), "each starts on a cache line: {offsets:?}");
        offsets.sort_unstable();
        offsets.dedup();
        assert_eq!(offsets.len(), 9, "nine arrays allocated in a row share no page offset");
        let z = Soa::<f64>::zeros(1000);
        assert!(z.c.iter().all(|c| c.len() == 1000 && c.iter().all(|&x| x == 0.0)));
    }
}
