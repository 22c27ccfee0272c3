//! A sparse symmetric matrix stored by rows.

use rayon::prelude::*;

/// A symmetric sparse matrix stored by rows (both triangles), columns sorted in each row.
#[derive(Debug, Clone, PartialEq)]
pub struct SymMatrix {
    /// Order of the matrix.
    pub n: usize,
    /// `row_ptr[i] .. row_ptr[i + 1]` index `cols` and `vals` for row `i`.
    pub row_ptr: Vec<usize>,
    /// Column indices.
    pub cols: Vec<u32>,
    /// Values.
    pub vals: Vec<f64>,
}

impl SymMatrix {
    /// `y = M x`.
    pub fn mul(&self, x: &[f64], y: &mut [f64]) {
        y.par_iter_mut().enumerate().for_each(|(i, yi)| {
            let (a, b) = (self.row_ptr[i], self.row_ptr[i + 1]);
            *yi = self.cols[a..b]
                .iter()
                .zip(&self.vals[a..b])
                .map(|(&j, &v)| v * x[j as usize])
                .sum();
        });
    }

    /// The diagonal.
    pub fn diagonal(&self) -> Vec<f64> {
        (0..self.n)
            .map(|i| {
                let (a, b) = (self.row_ptr[i], self.row_ptr[i + 1]);
                self.cols[a..b]
                    .iter()
                    .position(|&j| j as usize == i)
                    .map_or(0.0, |p| self.vals[a + p])
            })
            .collect()
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.vals.len()
    }
}
