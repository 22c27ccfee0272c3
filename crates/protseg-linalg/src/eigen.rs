//! The smallest eigenpairs of `M` (docs/method.md 1.4) by shift-invert Lanczos.
//!
//! `A = M + shift I` (a tiny shift: `M` is semi-definite) is factorised once by faer's
//! supernodal sparse Cholesky (AMD ordering); Lanczos with full reorthogonalisation then builds
//! a Krylov space of `A^-1` restricted to the complement of the constant vector (the known null
//! vector of `M`, deflated exactly), where the wanted eigenvalues `lambda` of `M` become the
//! largest ones, `1 / (lambda + shift)`. The eigenpairs are extracted from that space by
//! Rayleigh-Ritz with `M` itself, and accepted on their true residuals (see [`smallest`]).

use crate::Error;
use crate::SymMatrix;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{
    LltRef, SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, Mat, Side};
use nalgebra::{DMatrix, SymmetricEigen};

/// Options of the eigensolver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EigenOptions {
    /// Residual floor, relative to the largest diagonal entry of `M` (rounding's reach).
    pub tol: f64,
    /// Largest Krylov subspace (matrix solves) before giving up.
    pub max_iter: usize,
    /// The shift, relative to the mean diagonal of `M`, that makes `M + shift I` definite.
    pub relative_shift: f64,
}

impl Default for EigenOptions {
    fn default() -> Self {
        EigenOptions {
            tol: 1e-14,
            max_iter: 400,
            relative_shift: 1e-12,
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

/// Hands the heap's free pages back to the system before the factor, the largest allocation
/// of the embedding, is made. glibc keeps what the neighbour search, the weights and `M`
/// freed (in every worker thread's arena) and counts it as resident: 290 MB at 100k voxels,
/// so that the peak of one embedding falls from 1516 to 1241 MiB with it (`cargo xtask
/// bench-embed-peak 215`).
fn release_free_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: malloc_trim only returns unused pages of glibc's heap; it touches no live
    // allocation and has no precondition.
    #[allow(unsafe_code)]
    unsafe {
        libc::malloc_trim(0);
    }
}

/// The lower triangle of a symmetric matrix, column by column (faer's input), and its
/// diagonal apart (the factorisation adds its shift to the stored one).
struct Lower {
    pattern: SymbolicSparseColMat<usize>,
    values: Vec<f64>,
    /// Where each column's diagonal entry is in `values`.
    diagonal_at: Vec<usize>,
    diagonal: Vec<f64>,
}

impl Lower {
    /// The rows of `M` with column index >= row index are the columns of its lower triangle
    /// (`M` is symmetric).
    fn of(m: &SymMatrix) -> Result<Lower, Error> {
        let n = m.n;
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::with_capacity(m.nnz() / 2 + n);
        let mut values = Vec::with_capacity(m.nnz() / 2 + n);
        let mut diagonal_at = Vec::with_capacity(n);
        col_ptr.push(0usize);
        for i in 0..n {
            for p in m.row_ptr[i]..m.row_ptr[i + 1] {
                let j = m.cols[p] as usize;
                if j >= i {
                    if j == i {
                        diagonal_at.push(values.len());
                    }
                    row_idx.push(j);
                    values.push(m.vals[p]);
                }
            }
            col_ptr.push(row_idx.len());
        }
        if diagonal_at.len() != n {
            return Err(Error::Factorisation("M has an empty diagonal entry".into()));
        }
        Ok(Lower {
            pattern: SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx),
            diagonal: diagonal_at.iter().map(|&d| values[d]).collect(),
            values,
            diagonal_at,
        })
    }

    /// Both triangles again, by rows with sorted columns, with the diagonal as it was. Row `r`
    /// holds column `c < r` where column `c` of the lower triangle holds row `r`, then column
    /// `r` itself; columns are visited in order, so every row comes out sorted.
    fn full(self) -> SymMatrix {
        let n = self.diagonal.len();
        let (col_ptr, row_idx) = (self.pattern.col_ptr(), self.pattern.row_idx());
        let mut count = vec![0usize; n];
        for c in 0..n {
            for &r in &row_idx[col_ptr[c]..col_ptr[c + 1]] {
                count[c] += 1;
                if r != c {
                    count[r] += 1;
                }
            }
        }
        let mut row_ptr = Vec::with_capacity(n + 1);
        row_ptr.push(0usize);
        for c in &count {
            row_ptr.push(row_ptr.last().copied().unwrap_or(0) + c);
        }
        let total = row_ptr[n];
        let mut cols = vec![0u32; total];
        let mut vals = vec![0.0; total];
        let mut next = row_ptr[..n].to_vec();
        for c in 0..n {
            let span = col_ptr[c]..col_ptr[c + 1];
            for (&r, &stored) in row_idx[span.clone()].iter().zip(&self.values[span]) {
                let v = if r == c { self.diagonal[c] } else { stored };
                cols[next[c]] = r as u32;
                vals[next[c]] = v;
                next[c] += 1;
                if r != c {
                    cols[next[r]] = c as u32;
                    vals[next[r]] = v;
                    next[r] += 1;
                }
            }
        }
        SymMatrix {
            n,
            row_ptr,
            cols,
            vals,
        }
    }
}

/// What the numeric factorisation computes ([`Factor::work`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FactorWork {
    /// Supernodes.
    pub supernodes: usize,
    /// Floating-point operations of the dense kernels.
    pub flops: f64,
    /// The most rows of a supernode's front (its columns and the rows below them): the
    /// largest dense matrix the factorisation works on.
    pub largest_front: usize,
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
    /// entries against AMD's 44M for a 50k-voxel body). `M` is only semi-definite, and rounding
    /// can make a pivot of `M + shift I` non-positive when the shift is tiny: the shift is then
    /// multiplied by 100, up to four times.
    pub fn new(m: &SymMatrix, relative_shift: f64) -> Result<Self, Error> {
        Factor::of_lower(Lower::of(m)?, relative_shift).map(|(factor, _)| factor)
    }

    /// [`Factor::new`] without `M` in memory while the factor is computed, which is the peak
    /// of the whole embedding: `M` is rebuilt afterwards from its lower triangle, to the same
    /// bits, and returned with the factor.
    pub fn new_dropping(m: SymMatrix, relative_shift: f64) -> Result<(Self, SymMatrix), Error> {
        let lower = Lower::of(&m)?;
        drop(m);
        let (factor, lower) = Factor::of_lower(lower, relative_shift)?;
        Ok((factor, lower.full()))
    }

    fn of_lower(mut lower: Lower, relative_shift: f64) -> Result<(Self, Lower), Error> {
        let n = lower.diagonal.len();
        let mean = lower.diagonal.iter().sum::<f64>() / n.max(1) as f64;
        let failed = |e: String| Error::Factorisation(e);
        let symbolic = factorize_symbolic_cholesky(
            lower.pattern.as_ref(),
            Side::Lower,
            SymmetricOrdering::Amd,
            Default::default(),
        )
        .map_err(|e| failed(format!("{e:?}")))?;
        let par = faer::get_global_parallelism();
        let mut buffer = MemBuffer::try_new(
            symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default()),
        )
        .map_err(|e| failed(format!("{e:?}")))?;
        release_free_memory();
        let mut l_values = vec![0.0; symbolic.len_val()];
        let mut shift = relative_shift * mean.max(f64::MIN_POSITIVE);
        let mut last_error = String::new();
        // The shift is added in place (no copy of M's lower triangle): on a retry only the
        // difference to the previous shift is added.
        let mut applied = 0.0;
        for _ in 0..5 {
            for &d in &lower.diagonal_at {
                lower.values[d] += shift - applied;
            }
            applied = shift;
            let a = SparseColMatRef::new(lower.pattern.as_ref(), &lower.values);
            match symbolic.factorize_numeric_llt(
                &mut l_values,
                a,
                Side::Lower,
                Default::default(),
                par,
                MemStack::new(&mut buffer),
                Default::default(),
            ) {
                Ok(_) => {
                    drop(buffer);
                    let factor = Factor {
                        symbolic,
                        values: l_values,
                        shift,
                    };
                    return Ok((factor, lower));
                }
                Err(e) => last_error = format!("{e:?}"),
            }
            shift *= 100.0;
        }
        Err(failed(format!(
            "M + shift I is not positive definite even at shift {shift:e}: {last_error}"
        )))
    }

    /// Stored entries of the Cholesky factor.
    pub fn factor_entries(&self) -> usize {
        self.values.len()
    }

    /// The work of the numeric factorisation, counted from the supernodal structure:
    /// floating-point operations (a multiply and an add are two) of each supernode's dense
    /// kernels, with `w` its columns and `m` its rows below them: `w³/3` to factorise its
    /// diagonal block, `m w²` for the triangular solve of the panel below it and `m² w` for the
    /// update of its ancestors. `None` for a simplicial factor (small matrices).
    pub fn work(&self) -> Option<FactorWork> {
        use faer::sparse::linalg::cholesky::SymbolicCholeskyRaw;
        let SymbolicCholeskyRaw::Supernodal(s) = self.symbolic.raw() else {
            return None;
        };
        let (begin, end) = (s.supernode_begin(), s.supernode_end());
        let rows = s.col_ptr_for_row_idx();
        let mut work = FactorWork {
            supernodes: s.n_supernodes(),
            flops: 0.0,
            largest_front: 0,
        };
        for i in 0..s.n_supernodes() {
            let w = (end[i] - begin[i]) as f64;
            let m = (rows[i + 1] - rows[i]) as f64;
            work.flops += w * w * w / 3.0 + m * w * w + m * m * w;
            work.largest_front = work
                .largest_front
                .max(end[i] - begin[i] + rows[i + 1] - rows[i]);
        }
        Some(work)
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

/// The residual below which rounding alone can put an eigenpair of `m`: [`EigenOptions::tol`]
/// times the largest diagonal entry.
pub(crate) fn residual_floor(m: &SymMatrix, options: &EigenOptions) -> f64 {
    let scale = m
        .diagonal()
        .iter()
        .fold(0.0f64, |a, &b| a.max(b.abs()))
        .max(f64::MIN_POSITIVE);
    options.tol * scale
}

/// Whether an eigenpair with eigenvalue `lambda` and true residual `|M v - λ v|` = `residual`
/// is accepted: both finite, the residual within 1e-3 |λ| plus `floor` (NaN never passes).
pub(crate) fn accepted(lambda: f64, residual: f64, floor: f64) -> bool {
    lambda.is_finite() && residual <= 1e-3 * lambda.abs() + floor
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
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        })
        .collect()
}

/// The `count` smallest eigenpairs of `m` orthogonal to the orthonormal vectors `deflate`
/// (the constant vector of each component).
///
/// Lanczos builds a Krylov space of `(M + shift I)^-1` (full reorthogonalisation, `deflate`
/// projected out); the eigenpairs are then taken by Rayleigh-Ritz with `M` itself over that
/// space, which separates close eigenvalues that the shifted operator blurs. A pair is
/// accepted when `|M v - lambda v| <= 1e-3 lambda + tol * max|diag M|`: the eigenvalue error of
/// a Ritz pair is about `|r|^2 / gap`, so this keeps it near `1e-6 lambda` whenever the gap is
/// of the order of `lambda` (LLE's eigenvalues of voxel sets lie between 1e-11 and 1e-6).
/// `start`, when given, is a guess of the wanted eigenvectors (the previous frame's
/// embedding): the Krylov space starts from their sum.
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
        return Err(Error::TooSmall(format!(
            "{count} eigenvectors asked of a matrix of order {n} with {} deflated",
            deflate.len()
        )));
    }
    let floor = residual_floor(m, options);
    let mut space = Krylov {
        basis: vec![first_vector(n, deflate, start)],
        m_basis: Vec::new(),
        h: Vec::new(),
    };
    let max_iter = options.max_iter.min(available);
    let mut best: Vec<(f64, f64)> = Vec::new();
    let mut restarts = 0u64;
    for j in 0..max_iter {
        let mut mq = vec![0.0; n];
        m.mul(&space.basis[j], &mut mq);
        space
            .h
            .push(space.basis.iter().map(|q| dot(q, &mq)).collect());
        space.m_basis.push(mq);
        let dim = j + 1;
        let last = dim == max_iter;
        // Rayleigh-Ritz costs `count * dim` vector updates: at every step while the space
        // is small, where a voxel body's eigenpairs converge, then every fourth.
        if dim >= count && (dim <= 16 || dim % 4 == 0 || last) {
            let ritz = space.ritz_pairs(count, n);
            let ok = ritz
                .values
                .iter()
                .zip(&ritz.residuals)
                .all(|(&l, &r)| accepted(l, r, floor));
            if ok {
                return Ok(Eigenpairs {
                    values: ritz.values,
                    vectors: ritz.vectors,
                    residuals: ritz.residuals,
                    // The first vector of the space takes no solve.
                    iterations: dim - 1,
                });
            }
            best = ritz.values.into_iter().zip(ritz.residuals).collect();
        }
        if last {
            break;
        }
        let w = space.next_vector(j, factor, deflate, &mut restarts);
        space.basis.push(w);
    }
    Err(Error::NotConverged {
        iterations: max_iter,
        pairs: best,
        tolerance: floor,
    })
}

/// The Lanczos start of a space of order `n`: a pseudo-random vector plus the `start` guess
/// (each guessed vector weighted less than the one before), orthogonal to `deflate`, of unit
/// length.
fn first_vector(n: usize, deflate: &[Vec<f64>], start: Option<&[Vec<f64>]>) -> Vec<f64> {
    let mut q0 = random_vector(n, 1);
    if let Some(guess) = start {
        for (i, v) in guess.iter().enumerate() {
            let c = 1.0 / (1.0 + i as f64);
            axpy(c * 1e3 / (dot(v, v).sqrt() + f64::MIN_POSITIVE), v, &mut q0);
        }
    }
    orthogonalise(&mut q0, deflate);
    normalise(&mut q0);
    q0
}

/// The Krylov space built so far.
struct Krylov {
    /// Its orthonormal basis `q_j`.
    basis: Vec<Vec<f64>>,
    /// `M q_j` for each basis vector whose column of `h` is made.
    m_basis: Vec<Vec<f64>>,
    /// `h[j][i] = q_i^T M q_j` for `i <= j`.
    h: Vec<Vec<f64>>,
}

/// Ritz pairs, ascending.
struct Ritz {
    values: Vec<f64>,
    vectors: Vec<Vec<f64>>,
    /// `|M v - lambda v|` for each pair.
    residuals: Vec<f64>,
}

impl Krylov {
    /// The `count` smallest Ritz pairs of `M` (of order `n`) over the space, by
    /// Rayleigh-Ritz on its `h`.
    fn ritz_pairs(&self, count: usize, n: usize) -> Ritz {
        let (h, basis, m_basis) = (&self.h, &self.basis, &self.m_basis);
        let dim = h.len();
        let hm = DMatrix::from_fn(dim, dim, |r, c| if r <= c { h[c][r] } else { h[r][c] });
        let eig = SymmetricEigen::new(hm);
        let mut order: Vec<usize> = (0..dim).collect();
        order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
        let mut values = Vec::with_capacity(count);
        let mut vectors = Vec::with_capacity(count);
        let mut residuals = Vec::with_capacity(count);
        for &c in &order[..count] {
            let mut v = vec![0.0; n];
            let mut mv = vec![0.0; n];
            for r in 0..dim {
                let s = eig.eigenvectors[(r, c)];
                axpy(s, &basis[r], &mut v);
                axpy(s, &m_basis[r], &mut mv);
            }
            let norm = normalise(&mut v);
            mv.iter_mut().for_each(|x| *x /= norm);
            let lambda = dot(&v, &mv);
            axpy(-lambda, &v, &mut mv);
            residuals.push(dot(&mv, &mv).sqrt());
            values.push(lambda);
            vectors.push(v);
        }
        Ritz {
            values,
            vectors,
            residuals,
        }
    }

    /// The next basis vector: `(M + shift I)^-1 q_j` by `factor`, orthogonal to `deflate` and
    /// to the basis, of unit length; a fresh pseudo-random direction (the `restarts`-th,
    /// counted up) when the space is invariant.
    fn next_vector(
        &self,
        j: usize,
        factor: &Factor,
        deflate: &[Vec<f64>],
        restarts: &mut u64,
    ) -> Vec<f64> {
        let basis = &self.basis;
        let mut w = basis[j].clone();
        factor.solve(&mut w);
        orthogonalise(&mut w, deflate);
        orthogonalise(&mut w, basis);
        let norm = dot(&w, &w).sqrt();
        if norm < 1e-12 * (1.0 / factor.shift.max(f64::MIN_POSITIVE)).min(1e12) {
            // An invariant subspace: continue from a fresh direction.
            *restarts += 1;
            w = random_vector(w.len(), 1 + *restarts);
            orthogonalise(&mut w, deflate);
            orthogonalise(&mut w, basis);
        }
        normalise(&mut w);
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A path graph's Laplacian plus a few long-range couplings: symmetric, sorted rows.
    fn matrix(n: usize) -> SymMatrix {
        let mut rows: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
        let mut couple = |i: usize, j: usize, w: f64| {
            rows[i].push((j as u32, -w));
            rows[j].push((i as u32, -w));
            rows[i].push((i as u32, w));
            rows[j].push((j as u32, w));
        };
        for i in 0..n - 1 {
            couple(i, i + 1, 1.0 + i as f64 / 7.0);
        }
        for i in (0..n - 5).step_by(3) {
            couple(i, i + 5, 0.25);
        }
        let (mut row_ptr, mut cols, mut vals) = (vec![0], Vec::new(), Vec::new());
        for mut r in rows {
            r.sort_by_key(|e| e.0);
            let mut merged: Vec<(u32, f64)> = Vec::new();
            for (j, v) in r {
                match merged.last_mut() {
                    Some(last) if last.0 == j => last.1 += v,
                    _ => merged.push((j, v)),
                }
            }
            cols.extend(merged.iter().map(|e| e.0));
            vals.extend(merged.iter().map(|e| e.1));
            row_ptr.push(cols.len());
        }
        SymMatrix {
            n,
            row_ptr,
            cols,
            vals,
        }
    }

    #[test]
    fn dropping_m_gives_it_back_to_the_bit_and_the_same_factor() {
        let m = matrix(40);
        let kept = Factor::new(&m, 1e-6).unwrap();
        let (dropped, back) = Factor::new_dropping(m.clone(), 1e-6).unwrap();
        assert_eq!(back, m);
        assert_eq!(kept.values, dropped.values);
        assert_eq!(kept.shift, dropped.shift);
    }
}
