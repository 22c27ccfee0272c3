//! The sparse linear algebra of protseg: a symmetric sparse matrix ([`SymMatrix`]), its
//! sparse Cholesky factor ([`eigen::Factor`], faer's supernodal factorisation with an AMD
//! ordering) and the smallest eigenpairs by shift-invert Lanczos ([`eigen::smallest`]), or by
//! ARPACK's `dsaupd` on the same operator behind the `arpack` feature.
//!
//! Both users need the bottom of a positive semi-definite spectrum with a known null space:
//! LLE's `M = (I - W)^T (I - W)` (docs/method.md 1.4), whose null vector is the constant one,
//! and the k-wise clustering's graph Laplacian (docs/method.md 3.4). The known null vectors are
//! deflated exactly rather than searched for.
//!
//! This crate knows nothing of points, neighbours or embeddings: a matrix in, eigenpairs out.
//!
//! ```
//! use protseg_linalg::{SymMatrix, eigen::{EigenOptions, Factor, smallest}};
//! // The Laplacian of a path of 6 nodes; its null vector is the constant one.
//! let n = 6;
//! let (mut row_ptr, mut cols, mut vals) = (vec![0], Vec::new(), Vec::new());
//! for i in 0..n {
//!     let degree = if i == 0 || i == n - 1 { 1.0 } else { 2.0 };
//!     if i > 0 { cols.push(i as u32 - 1); vals.push(-1.0); }
//!     cols.push(i as u32); vals.push(degree);
//!     if i + 1 < n { cols.push(i as u32 + 1); vals.push(-1.0); }
//!     row_ptr.push(cols.len());
//! }
//! let m = SymMatrix { n, row_ptr, cols, vals };
//! let factor = Factor::new(&m, 1e-12).unwrap();
//! let constant = vec![1.0 / (n as f64).sqrt(); n];
//! let pairs = smallest(&m, &factor, 1, &[constant], None, &EigenOptions::default()).unwrap();
//! // The path's second eigenvalue is 2 - 2 cos(pi / n).
//! let expected = 2.0 - 2.0 * (std::f64::consts::PI / n as f64).cos();
//! assert!((pairs.values[0] - expected).abs() < 1e-10);
//! ```

#[cfg(feature = "arpack")]
pub mod arpack;
pub mod eigen;
mod sym;

pub use eigen::{EigenOptions, Eigenpairs};
pub use sym::SymMatrix;

/// What can go wrong in a factorisation or an eigen-solve.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// More eigenpairs asked than the matrix has outside the deflated space.
    #[error("{0}")]
    TooSmall(String),
    /// The sparse Cholesky factorisation failed.
    #[error("the factorisation of M failed: {0}")]
    Factorisation(String),
    /// The eigensolver did not converge.
    #[error(
        "the eigensolver did not converge in {iterations} iterations: residuals (eigenvalue, |Mv - λv|) {pairs:?} above {tolerance:e}"
    )]
    NotConverged {
        /// Matrix solves used.
        iterations: usize,
        /// The best (eigenvalue, residual) pairs reached.
        pairs: Vec<(f64, f64)>,
        /// The residual asked for.
        tolerance: f64,
    },
}
