//! Locally linear embedding (LLE) of voxel sets (docs/method.md 1; the paper's section 2.1).
//!
//! [`embed`] maps a frame's points into `R^d` where every protrusion of the body becomes a
//! thin branch:
//!
//! 1. the `k` nearest neighbours of every point (ties broken by index, [`protseg_graph::knn`]);
//! 2. reconstruction weights in scikit-learn's convention ([`weights`]);
//! 3. `M = (I - W)^T (I - W)`, sparse ([`matrix`]);
//! 4. the eigenvectors of `M` for its smallest eigenvalues, the constant one discarded, any
//!    selection of them (`[1, 2, 3]` by default; `d` above 3 is fine) ([`eigen`]);
//! 5. scaled to unit covariance, `(1/N) sum Y_i Y_i^T = I`, each eigenvector's sign fixed so
//!    that its largest entry is positive (signs are arbitrary; this makes outputs reproducible);
//! 6. a disconnected neighbourhood graph is split into components; the largest is embedded and
//!    the others' points are left out (reported as unassigned).
//!
//! [`extend`] places new points by the out-of-sample extension (docs/method.md 1.7).
//!
//! ```
//! use protseg_lle::{Params, embed};
//! // A noisy cylinder: its first LLE coordinate runs along the axis.
//! let points: Vec<[f64; 3]> = (0..600)
//!     .map(|i| {
//!         let (t, a) = (i as f64 / 30.0, i as f64 * 2.4);
//!         [a.cos(), a.sin(), t]
//!     })
//!     .collect();
//! let e = embed(&points, &Params { k: 10, ..Params::default() }).unwrap();
//! assert_eq!(e.dims, 3);
//! assert_eq!(e.coords.len(), 600 * 3);
//! ```

pub mod matrix;
pub mod weights;

use protseg_graph::{Neighbours, components, knn, knn_between};
#[cfg(feature = "arpack")]
use protseg_linalg::arpack;
pub use protseg_linalg::{EigenOptions, eigen};

/// What can go wrong computing an embedding.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// The neighbourhood graph could not be built.
    #[error(transparent)]
    Graph(#[from] protseg_graph::Error),
    /// Too few points for what was asked.
    #[error("{0}")]
    TooFewPoints(String),
    /// The points span no volume or surface.
    #[error("the points are {0}: LLE needs a set that spans at least two dimensions")]
    Degenerate(&'static str),
    /// An eigenvector index list was refused.
    #[error("{0}")]
    Selection(String),
    /// The factorisation of `M` or its eigen-solve failed.
    #[error(transparent)]
    Solver(#[from] protseg_linalg::Error),
}

/// LLE parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    /// Neighbours per point.
    pub k: usize,
    /// Indices of the eigenvectors kept, 1 = the first after the constant one.
    pub eigenvectors: Vec<usize>,
    /// Regularisation of the weights (scikit-learn's `reg`).
    pub reg: f64,
    /// Eigensolver options.
    pub eigen: EigenOptions,
    /// Which eigensolver.
    pub solver: Solver,
}

/// The eigensolvers for the smallest eigenpairs of `M`; both run on the same shift-inverted
/// operator with the same sparse Cholesky factor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Solver {
    /// Lanczos with full reorthogonalisation and Rayleigh-Ritz on `M` ([`eigen::smallest`]),
    /// pure Rust.
    #[default]
    Lanczos,
    /// ARPACK's implicitly restarted Lanczos (`dsaupd`, mode 3); needs the `arpack` feature.
    Arpack,
}

impl Solver {
    /// The solvers this build has.
    pub fn available() -> Vec<Solver> {
        if cfg!(feature = "arpack") {
            vec![Solver::Lanczos, Solver::Arpack]
        } else {
            vec![Solver::Lanczos]
        }
    }
}

impl Default for Params {
    fn default() -> Self {
        Params {
            k: 15,
            eigenvectors: vec![1, 2, 3],
            reg: 1e-3,
            eigen: EigenOptions::default(),
            solver: Solver::default(),
        }
    }
}

/// An embedded frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Embedding {
    /// Dimension of the embedding.
    pub dims: usize,
    /// `coords[i * dims .. (i + 1) * dims]`: the embedding of the `i`-th embedded point.
    pub coords: Vec<f64>,
    /// For each input point, its row in `coords`, or `None` when it was left out (not in the
    /// largest component).
    pub row_of: Vec<Option<u32>>,
    /// The selected eigenvalues of `M`, in the order of `Params::eigenvectors`.
    pub eigenvalues: Vec<f64>,
    /// `|M v - lambda v|` for each selected eigenvector.
    pub residuals: Vec<f64>,
    /// The unit eigenvectors 1..=max (over the embedded points), for warm starts.
    pub eigenvectors: Vec<Vec<f64>>,
    /// Number of connected components of the neighbourhood graph.
    pub components: usize,
    /// Matrix solves the eigensolver used.
    pub iterations: usize,
}

impl Embedding {
    /// The number of embedded points.
    pub fn len(&self) -> usize {
        self.coords.len() / self.dims.max(1)
    }

    /// Whether no point was embedded.
    pub fn is_empty(&self) -> bool {
        self.coords.is_empty()
    }

    /// `(input point, row)` for every input point that was embedded, in input order (the
    /// inverse of [`Embedding::row_of`]).
    pub fn rows(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.row_of
            .iter()
            .enumerate()
            .filter_map(|(i, row)| row.map(|r| (i, r as usize)))
    }

    /// The embedding of embedded point `row`.
    pub fn row(&self, row: usize) -> &[f64] {
        &self.coords[row * self.dims..(row + 1) * self.dims]
    }
}

/// Checks that the points span at least two dimensions.
fn check_spread(points: &[[f64; 3]]) -> Result<(), Error> {
    let n = points.len() as f64;
    let mean = [0, 1, 2].map(|a| points.iter().map(|p| p[a]).sum::<f64>() / n);
    let cov = nalgebra::Matrix3::from_fn(|a, b| {
        points
            .iter()
            .map(|p| (p[a] - mean[a]) * (p[b] - mean[b]))
            .sum::<f64>()
            / n
    });
    let mut ev: Vec<f64> = cov.symmetric_eigenvalues().iter().copied().collect();
    ev.sort_by(|a, b| b.total_cmp(a));
    if ev[0] <= 0.0 {
        return Err(Error::Degenerate("all at one place (duplicates)"));
    }
    if ev[1] <= 1e-12 * ev[0] {
        return Err(Error::Degenerate("collinear"));
    }
    Ok(())
}

/// The LLE embedding of `points` (docs/method.md 1).
pub fn embed(points: &[[f64; 3]], params: &Params) -> Result<Embedding, Error> {
    embed_warm(points, params, None)
}

/// [`embed`] with an optional warm start: `warm` is the previous frame's
/// [`Embedding::eigenvectors`] mapped onto these points (one value per embedded point of this
/// frame, in this frame's order), to start the eigensolver near the answer. (It saves solves,
/// not the factorisation, which dominates: `cargo xtask bench`.)
pub fn embed_warm(
    points: &[[f64; 3]],
    params: &Params,
    warm: Option<&[Vec<f64>]>,
) -> Result<Embedding, Error> {
    let max_index = check_selection(params)?;
    let nb_all = knn(points, params.k)?;
    check_spread(points)?;
    let (component, sizes) = components(&nb_all);
    let largest = (0..sizes.len())
        .max_by(|&a, &b| sizes[a].cmp(&sizes[b]).then(b.cmp(&a)))
        .unwrap_or(0);
    let keep: Vec<bool> = component.iter().map(|&c| c as usize == largest).collect();
    let n = sizes[largest];
    if n < params.k + 1 + max_index {
        return Err(Error::TooFewPoints(format!(
            "the largest connected part of the frame has {n} points, too few for {} neighbours and eigenvector {max_index} (at least {} points are needed): lower the neighbours (--neighbors) or the eigenvectors (--dims, --eigenvectors)",
            params.k,
            params.k + 1 + max_index
        )));
    }
    let (nb, kept_points): (Neighbours, Vec<[f64; 3]>) = if sizes.len() == 1 {
        (nb_all, points.to_vec())
    } else {
        let p = points
            .iter()
            .zip(&keep)
            .filter(|(_, k)| **k)
            .map(|(p, _)| *p)
            .collect();
        (nb_all.restrict(&keep), p)
    };
    let w = weights::reconstruction_weights(&kept_points, &nb, params.reg);
    let m = matrix::assemble(&nb, &w);
    drop((w, nb, kept_points)); // only M is needed from here on
    let (factor, m) = eigen::Factor::new_dropping(m, params.eigen.relative_shift)?;
    let pairs = smallest_pairs(&m, &factor, max_index, warm, params)?;
    let dims = params.eigenvectors.len();
    let mut vectors = pairs.vectors;
    vectors.iter_mut().for_each(|v| fix_sign(v));
    let coords = scaled_coords(&vectors, &params.eigenvectors, n);
    let mut row_of = vec![None; points.len()];
    let mut next = 0u32;
    for (i, &k) in keep.iter().enumerate() {
        if k {
            row_of[i] = Some(next);
            next += 1;
        }
    }
    Ok(Embedding {
        dims,
        coords,
        row_of,
        eigenvalues: params
            .eigenvectors
            .iter()
            .map(|&i| pairs.values[i - 1])
            .collect(),
        residuals: params
            .eigenvectors
            .iter()
            .map(|&i| pairs.residuals[i - 1])
            .collect(),
        eigenvectors: vectors,
        components: sizes.len(),
        iterations: pairs.iterations,
    })
}

/// The largest index of `params`' eigenvector selection; an error for an empty selection,
/// the constant eigenvector (0), an index selected twice or a `reg` that is not a positive
/// number.
fn check_selection(params: &Params) -> Result<usize, Error> {
    let max_index = *params
        .eigenvectors
        .iter()
        .max()
        .ok_or_else(|| Error::Selection("no eigenvector selected".into()))?;
    if params.eigenvectors.contains(&0) {
        return Err(Error::Selection(
            "eigenvector 0 is the constant one; indices start at 1".into(),
        ));
    }
    let mut seen = params.eigenvectors.clone();
    seen.sort_unstable();
    seen.dedup();
    if seen.len() != params.eigenvectors.len() {
        return Err(Error::Selection("an eigenvector is selected twice".into()));
    }
    if !(params.reg.is_finite() && params.reg > 0.0) {
        return Err(Error::Selection(format!(
            "reg {} must be a positive number",
            params.reg
        )));
    }
    Ok(max_index)
}

/// The `max_index` smallest eigenpairs of `m` (factorised as `factor`) above its constant
/// eigenvector, by `params.solver` (the Lanczos one started from `warm`, when given); an
/// error if the solver fails or this build lacks it.
fn smallest_pairs(
    m: &protseg_linalg::SymMatrix,
    factor: &eigen::Factor,
    max_index: usize,
    warm: Option<&[Vec<f64>]>,
    params: &Params,
) -> Result<protseg_linalg::Eigenpairs, Error> {
    let n = m.n;
    let constant = vec![1.0 / (n as f64).sqrt(); n];
    Ok(match params.solver {
        Solver::Lanczos => eigen::smallest(m, factor, max_index, &[constant], warm, &params.eigen)?,
        #[cfg(feature = "arpack")]
        Solver::Arpack => arpack::smallest(m, factor, max_index, &[constant], &params.eigen)?,
        #[cfg(not(feature = "arpack"))]
        Solver::Arpack => {
            return Err(Error::Selection(
                "this build has no ARPACK backend (feature `arpack`)".into(),
            ));
        }
    })
}

/// Flips `v` to the sign that makes its largest-magnitude entry positive (lowest index on
/// ties).
fn fix_sign(v: &mut [f64]) {
    let mut best = 0;
    for (i, x) in v.iter().enumerate() {
        if x.abs() > v[best].abs() {
            best = i;
        }
    }
    if v[best] < 0.0 {
        v.iter_mut().for_each(|x| *x = -*x);
    }
}

/// The embedding's coordinates (`n x selection.len()`, row-major): the selected `vectors`
/// (index 1 is the first), over `n` points, scaled by `sqrt(n)` to unit covariance.
fn scaled_coords(vectors: &[Vec<f64>], selection: &[usize], n: usize) -> Vec<f64> {
    let dims = selection.len();
    let scale = (n as f64).sqrt();
    let mut coords = vec![0.0; n * dims];
    for (c, &index) in selection.iter().enumerate() {
        for (i, x) in vectors[index - 1].iter().enumerate() {
            coords[i * dims + c] = x * scale;
        }
    }
    coords
}

/// The out-of-sample extension (Bengio et al. 2003; docs/method.md 1.7): each new point's
/// embedding is the weighted sum of the embeddings of its `k` nearest reference points, with
/// its own reconstruction weights (scikit-learn's convention, `reg`).
pub fn extend(
    reference: &[[f64; 3]],
    embedding: &[f64],
    dims: usize,
    new_points: &[[f64; 3]],
    k: usize,
    reg: f64,
) -> Result<Vec<f64>, Error> {
    let nb = knn_between(reference, new_points, k)?;
    let mut out = vec![0.0; new_points.len() * dims];
    for (i, p) in new_points.iter().enumerate() {
        // Reconstruction weights of p from its reference neighbours (same formula as weights).
        let pts: Vec<[f64; 3]> = std::iter::once(*p)
            .chain(nb.of(i).iter().map(|&j| reference[j as usize]))
            .collect();
        let local = Neighbours {
            k,
            indices: (1..=k as u32).collect(),
            distances2: nb.distances2_of(i).to_vec(),
        };
        let w = weights::reconstruction_weights(&pts, &local, reg);
        for (slot, &j) in nb.of(i).iter().enumerate() {
            for c in 0..dims {
                out[i * dims + c] += w[slot] * embedding[j as usize * dims + c];
            }
        }
    }
    Ok(out)
}
