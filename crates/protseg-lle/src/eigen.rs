//! The smallest eigenpairs of `M` (METHOD.md 1.4) by shift-invert Lanczos.
//!
//! `A = M + shift I` is factorised once by faer's supernodal sparse Cholesky (AMD ordering);
//! Lanczos with full reorthogonalisation then runs on `A^-1` restricted to the complement of
//! the constant vector (the known null vector of `M`, deflated exactly), where the wanted
//! eigenvalues `lambda` of `M` become the largest, well separated ones, `1 / (lambda + shift)`.
//! Each Ritz pair is refined by its Rayleigh quotient on `M` itself and accepted when its true
//! residual `|M v - lambda v|` is below `tol` times the largest diagonal entry of `M` (a bound on
//! its norm's scale).

use crate::Error;
use crate::matrix::SymMatrix;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{LltRef, SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky};
use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::{Conj, Mat, Side};
use nalgebra::{DMatrix, SymmetricEigen};

/// Options of the eigensolver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EigenOptions {
    /// Relative residual tolerance.
    pub tol: f64,
    /// Largest Krylov subspace (matrix solves) before giving up.
    pub max_iter: usize,
    /// The shift, relative to the mean diagonal of `M`, that makes `M + shift I` definite.
    pub relative_shift: f64,
}

impl Default for EigenOptions {
    fn default() -> Self {
        EigenOptions {
            tol: 1e-10,
            max_iter: 400,
            relative_shift: 1e-9,
        }
    }
}

/// Eigenpairs, ascending.
#[derive(Debug, Clone, PartialEq)]
pub struct Eigenpairs {
    /// Eigenvalues, ascending.
    pub values: Vec<f64>,
    /// Unit eigenvectors, one per value.
    pub vectors: Vec<Vec<f64>>,
    /// `|M v - lambda v|` for each pair.
    pub residuals: Vec<f64>,
    /// Matrix solves used.
    pub iterations: usize,
}

/// The Cholesky factor of `M + shift I`.
pub struct Factor {
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
    /// The shift.
    pub shift: f64,
}

impl Factor {
    /// Factorises `M + shift I`, `shift = relative_shift * mean(diag M)`, in faer's approximate
    /// minimum degree order (a geometric nested dissection was tried and filled more: 48M
    /// entries against AMD's 44M for a 50k-voxel body).
    pub fn new(m: &SymMatrix, relative_shift: f64) -> Result<Self, Error> {
        let n = m.n;
        let diag = m.diagonal();
        let mean = diag.iter().sum::<f64>() / n.max(1) as f64;
        let shift = relative_shift * mean.max(f64::MIN_POSITIVE);
        // Lower triangle, column by column: the rows of M with column index >= row index are
        // the columns of its lower triangle (M is symmetric).
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::with_capacity(m.nnz() / 2 + n);
        let mut values = Vec::with_capacity(m.nnz() / 2 + n);
        col_ptr.push(0usize);
        for i in 0..n {
            for p in m.row_ptr[i]..m.row_ptr[i + 1] {
                let j = m.cols[p] as usize;
                if j >= i {
                    row_idx.push(j);
                    values.push(if j == i { m.vals[p] + shift } else { m.vals[p] });
                }
            }
            col_ptr.push(row_idx.len());
        }
        let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        let a = SparseColMat::new(symbolic, values);
        let failed = |e: String| Error::Factorisation(e);
        let symbolic =
            factorize_symbolic_cholesky(a.symbolic(), Side::Lower, SymmetricOrdering::Amd, Default::default())
        .map_err(|e| failed(format!("{e:?}")))?;
        let par = faer::get_global_parallelism();
        let mut l_values = vec![0.0; symbolic.len_val()];
        let mut buffer = MemBuffer::try_new(symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default()))
            .map_err(|e| failed(format!("{e:?}")))?;
        symbolic
            .factorize_numeric_llt(&mut l_values, a.as_ref(), Side::Lower, Default::default(), par, MemStack::new(&mut buffer), Default::default())
            .map_err(|e| failed(format!("{e:?}")))?;
        Ok(Factor {
            symbolic,
            values: l_values,
            shift,
        })
    }

    /// Stored entries of the Cholesky factor.
    pub fn factor_entries(&self) -> usize {
        self.values.len()
    }

    /// `x <- (M + shift I)^-1 x`.
    pub fn solve(&self, x: &mut [f64]) {
        let par = faer::get_global_parallelism();
        let mut rhs = Mat::from_fn(x.len(), 1, |i, _| x[i]);
        let mut buffer = MemBuffer::new(self.symbolic.solve_in_place_scratch::<f64>(1, par));
        LltRef::<'_, usize, f64>::new(&self.symbolic, &self.values).solve_in_place_with_conj(
            Conj::No,
            rhs.as_mut(),
            par,
            MemStack::new(&mut buffer),
        );
        for (i, v) in x.iter_mut().enumerate() {
            *v = rhs[(i, 0)];
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

fn normalise(x: &mut [f64]) -> f64 {
    let n = dot(x, x).sqrt();
    if n > 0.0 {
        for v in x.iter_mut() {
            *v /= n;
        }
    }
    n
}

/// Removes the components of `x` along the orthonormal `basis` (twice: "twice is enough").
fn orthogonalise(x: &mut [f64], basis: &[Vec<f64>]) {
    for _ in 0..2 {
        for q in basis {
            let c = dot(q, x);
            axpy(-c, q, x);
        }
    }
}

/// A deterministic pseudo-random unit vector.
fn random_vector(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed ^ 0x9e37_79b9_7f4a_7c15;
    (0..n)
        .map(|_| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        })
        .collect()
}

/// The `count` smallest eigenpairs of `m` orthogonal to the orthonormal vectors `deflate`
/// (the constant vector of each component), by shift-invert Lanczos. `start`, when given, is a
/// guess of the wanted eigenvectors (the previous frame's embedding): the Krylov space starts
/// from their sum.
pub fn smallest(
    m: &SymMatrix,
    factor: &Factor,
    count: usize,
    deflate: &[Vec<f64>],
    start: Option<&[Vec<f64>]>,
    options: &EigenOptions,
) -> Result<Eigenpairs, Error> {
    let n = m.n;
    let available = n.saturating_sub(deflate.len());
    if count == 0 || count > available {
        return Err(Error::TooFewPoints(format!(
            "{count} eigenvectors asked of a matrix of order {n} with {} deflated",
            deflate.len()
        )));
    }
    let scale = m.diagonal().iter().fold(0.0f64, |a, &b| a.max(b.abs())).max(f64::MIN_POSITIVE);
    let mut q0 = random_vector(n, 1);
    if let Some(guess) = start {
        for (i, v) in guess.iter().enumerate() {
            let c = 1.0 / (1.0 + i as f64);
            axpy(c * 1e3 / (dot(v, v).sqrt() + f64::MIN_POSITIVE), v, &mut q0);
        }
    }
    orthogonalise(&mut q0, deflate);
    normalise(&mut q0);
    let mut basis: Vec<Vec<f64>> = vec![q0];
    let mut alphas: Vec<f64> = Vec::new();
    let mut betas: Vec<f64> = Vec::new();
    let mut mv = vec![0.0; n];
    let mut last_residuals = Vec::new();
    let max_iter = options.max_iter.min(available);
    let mut restarts = 0u64;
    for j in 0..max_iter {
        let mut w = basis[j].clone();
        factor.solve(&mut w);
        orthogonalise(&mut w, deflate);
        let alpha = dot(&w, &basis[j]);
        orthogonalise(&mut w, &basis);
        alphas.push(alpha);
        let beta = dot(&w, &w).sqrt();
        let dim = j + 1;
        let check = dim >= count && (dim % 4 == 0 || dim == max_iter || beta < 1e-14 * alpha.abs());
        if check {
            // Ritz pairs of the tridiagonal matrix.
            let t = DMatrix::from_fn(dim, dim, |r, c| {
                if r == c {
                    alphas[r]
                } else if r + 1 == c || c + 1 == r {
                    betas[r.min(c)]
                } else {
                    0.0
                }
            });
            let eig = SymmetricEigen::new(t);
            let mut order: Vec<usize> = (0..dim).collect();
            order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
            // Cheap Lanczos estimates first: |beta * s_last| relative to theta.
            let converged_estimate = order[..count].iter().all(|&c| {
                let theta = eig.eigenvalues[c];
                (beta * eig.eigenvectors[(dim - 1, c)]).abs() <= 1e-6 * theta.abs()
            });
            if converged_estimate || dim == max_iter {
                let mut values = Vec::with_capacity(count);
                let mut vectors = Vec::with_capacity(count);
                let mut residuals = Vec::with_capacity(count);
                for &c in &order[..count] {
                    let mut v = vec![0.0; n];
                    for (r, q) in basis.iter().enumerate().take(dim) {
                        axpy(eig.eigenvectors[(r, c)], q, &mut v);
                    }
                    orthogonalise(&mut v, deflate);
                    normalise(&mut v);
                    m.mul(&v, &mut mv);
                    let lambda = dot(&v, &mv);
                    axpy(-lambda, &v, &mut mv);
                    residuals.push(dot(&mv, &mv).sqrt());
                    values.push(lambda);
                    vectors.push(v);
                }
                let ok = residuals.iter().all(|&r| r <= options.tol * scale);
                if ok {
                    let mut idx: Vec<usize> = (0..count).collect();
                    idx.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
                    return Ok(Eigenpairs {
                        values: idx.iter().map(|&i| values[i]).collect(),
                        vectors: idx.iter().map(|&i| vectors[i].clone()).collect(),
                        residuals: idx.iter().map(|&i| residuals[i]).collect(),
                        iterations: dim,
                    });
                }
                last_residuals = values.into_iter().zip(residuals).collect();
            }
        }
        if dim == max_iter {
            break;
        }
        if beta < 1e-14 * alpha.abs().max(f64::MIN_POSITIVE) {
            // An invariant subspace: continue from a fresh direction.
            restarts += 1;
            let mut fresh = random_vector(n, 1 + restarts);
            orthogonalise(&mut fresh, deflate);
            orthogonalise(&mut fresh, &basis);
            normalise(&mut fresh);
            betas.push(0.0);
            basis.push(fresh);
        } else {
            for v in w.iter_mut() {
                *v /= beta;
            }
            betas.push(beta);
            basis.push(w);
        }
    }
    Err(Error::NotConverged {
        iterations: max_iter,
        pairs: last_residuals,
        tolerance: options.tol * scale,
    })
}
