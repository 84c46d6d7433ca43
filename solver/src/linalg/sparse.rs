//! Sparse LU (placeholder: dense fallback until the faer path lands).

use super::{Csc, DenseLu};

pub(crate) struct SparseLu {
    inner: DenseLu,
}

impl SparseLu {
    pub fn new(n: usize) -> Self {
        SparseLu {
            inner: DenseLu::new(n),
        }
    }
    pub fn factor(&mut self, csc: &Csc, vals: &[f64]) -> Result<(), ()> {
        self.inner.factor(csc, vals)
    }
    pub fn solve(&mut self, b: &mut [f64]) {
        self.inner.solve(b)
    }
}
