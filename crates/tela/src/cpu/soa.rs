//! Structure-of-arrays storage: one contiguous array per component, so that the
//! spring kernel streams through memory and vectorises.

use crate::real::Real;

#[derive(Debug, Clone, Default)]
pub struct Soa<T> {
    pub c: [Vec<T>; 3],
}

impl<T: Real> Soa<T> {
    pub fn zeros(n: usize) -> Self {
        Self { c: std::array::from_fn(|_| vec![T::zero(); n]) }
    }
    pub fn from_f64(v: &[[f64; 3]]) -> Self {
        Self { c: std::array::from_fn(|d| v.iter().map(|p| T::of(p[d])).collect()) }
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
#[derive(Debug, Clone, Default)]
pub struct Compensated<T> {
    pub hi: Soa<T>,
    pub lo: Soa<T>,
}

impl<T: Real> Compensated<T> {
    pub fn from_f64(v: &[[f64; 3]]) -> Self {
        let hi: Soa<T> = Soa::from_f64(v);
        let lo =
            Soa { c: std::array::from_fn(|d| v.iter().zip(&hi.c[d]).map(|(p, h)| T::of(p[d] - h.f64())).collect()) };
        Self { hi, lo }
    }
    pub fn to_f64(&self, out: &mut Vec<[f64; 3]>) {
        out.clear();
        let n = self.hi.c[0].len();
        out.extend((0..n).map(|p| std::array::from_fn(|d| self.hi.c[d][p].f64() + self.lo.c[d][p].f64())));
    }
}
