//! Gaussian mixtures in 3-D fitted by expectation-maximisation, in scikit-learn's
//! `GaussianMixture(covariance_type="full")` convention (so results can be compared with it):
//! `reg_covar` added to each covariance's diagonal, convergence when the mean log-likelihood
//! changes by less than `tol` between iterations.

use crate::Error;
use nalgebra::{Cholesky, Matrix3, Vector3};
use rayon::prelude::*;

/// A Gaussian mixture in 3-D.
#[derive(Debug, Clone, PartialEq)]
pub struct Mixture {
    /// Component weights, summing to 1.
    pub weights: Vec<f64>,
    /// Component means.
    pub means: Vec<[f64; 3]>,
    /// Component covariances, row-major 3x3.
    pub covariances: Vec<[[f64; 3]; 3]>,
}

/// Options of the EM fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EmOptions {
    /// Added to the diagonal of every covariance (scikit-learn's `reg_covar`).
    pub reg_covar: f64,
    /// Convergence threshold on the change of the mean log-likelihood.
    pub tol: f64,
    /// Most iterations.
    pub max_iter: usize,
}

impl Default for EmOptions {
    /// scikit-learn's defaults.
    fn default() -> Self {
        EmOptions {
            reg_covar: 1e-6,
            tol: 1e-3,
            max_iter: 100,
        }
    }
}

/// The outcome of a fit.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// The fitted mixture.
    pub mixture: Mixture,
    /// The mean log-likelihood at the last E-step (scikit-learn's `lower_bound_`).
    pub lower_bound: f64,
    /// Iterations run.
    pub iterations: usize,
    /// Whether the change fell below `tol`.
    pub converged: bool,
}

/// Per-component precomputations for log-densities.
struct Component {
    mean: Vector3<f64>,
    inverse_factor: Matrix3<f64>,
    log_norm: f64,
}

fn components(m: &Mixture) -> Result<Vec<Component>, Error> {
    m.means
        .iter()
        .zip(&m.covariances)
        .zip(&m.weights)
        .map(|((mean, cov), &w)| {
            let c = Matrix3::from_fn(|a, b| cov[a][b]);
            let chol = Cholesky::new(c).ok_or_else(|| {
                Error::Fit("a component's covariance is not positive definite".into())
            })?;
            let l = chol.l();
            let inverse_factor = l
                .try_inverse()
                .ok_or_else(|| Error::Fit("a singular covariance".into()))?;
            let log_det: f64 = (0..3).map(|a| l[(a, a)].ln()).sum::<f64>() * 2.0;
            let log_norm = w.ln() - 0.5 * (3.0 * (2.0 * std::f64::consts::PI).ln() + log_det);
            Ok(Component {
                mean: Vector3::from(*mean),
                inverse_factor,
                log_norm,
            })
        })
        .collect()
}

/// Log of `weight * N(x | mean, covariance)` for every point and component, row-major.
fn weighted_log_densities(points: &[[f64; 3]], m: &Mixture) -> Result<Vec<f64>, Error> {
    let comps = components(m)?;
    Ok(points
        .par_iter()
        .flat_map_iter(|p| {
            let x = Vector3::from(*p);
            comps.iter().map(move |c| {
                let z = c.inverse_factor * (x - c.mean);
                c.log_norm - 0.5 * z.norm_squared()
            })
        })
        .collect())
}

/// E-step: responsibilities (row-major) and the mean log-likelihood.
fn e_step(points: &[[f64; 3]], m: &Mixture) -> Result<(Vec<f64>, f64), Error> {
    let k = m.weights.len();
    let mut r = weighted_log_densities(points, m)?;
    let mut total = 0.0;
    for row in r.chunks_mut(k) {
        let top = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let sum: f64 = row.iter().map(|x| (x - top).exp()).sum();
        let norm = top + sum.ln();
        total += norm;
        row.iter_mut().for_each(|x| *x = (*x - norm).exp());
    }
    Ok((r, total / points.len() as f64))
}

/// The mixture whose parameters are the responsibility-weighted moments (the M-step).
pub fn m_step(points: &[[f64; 3]], resp: &[f64], k: usize, reg_covar: f64) -> Mixture {
    let n = points.len();
    let mut counts = vec![10.0 * f64::EPSILON; k];
    let mut sums = vec![[0.0; 3]; k];
    for (p, row) in points.iter().zip(resp.chunks(k)) {
        for j in 0..k {
            counts[j] += row[j];
            for a in 0..3 {
                sums[j][a] += row[j] * p[a];
            }
        }
    }
    let means: Vec<[f64; 3]> = (0..k).map(|j| sums[j].map(|s| s / counts[j])).collect();
    let mut covariances = vec![[[0.0; 3]; 3]; k];
    for (p, row) in points.iter().zip(resp.chunks(k)) {
        for j in 0..k {
            let d = [0, 1, 2].map(|a| p[a] - means[j][a]);
            for a in 0..3 {
                for b in 0..3 {
                    covariances[j][a][b] += row[j] * d[a] * d[b];
                }
            }
        }
    }
    for (cov, &count) in covariances.iter_mut().zip(&counts) {
        for (a, row) in cov.iter_mut().enumerate() {
            row.iter_mut().for_each(|x| *x /= count);
            row[a] += reg_covar;
        }
    }
    Mixture {
        weights: counts.iter().map(|c| c / n as f64).collect(),
        means,
        covariances,
    }
}

/// The mixture of hard labels `0..k` (the M-step of one-hot responsibilities).
pub fn from_labels(points: &[[f64; 3]], labels: &[usize], k: usize, reg_covar: f64) -> Mixture {
    let mut resp = vec![0.0; points.len() * k];
    for (i, &l) in labels.iter().enumerate() {
        resp[i * k + l] = 1.0;
    }
    m_step(points, &resp, k, reg_covar)
}

/// Fits a mixture to `points` by EM started from `init` (scikit-learn's loop: E-step, M-step,
/// stop when the mean log-likelihood changed by less than `tol`).
pub fn fit(points: &[[f64; 3]], init: Mixture, options: &EmOptions) -> Result<Fit, Error> {
    let k = init.weights.len();
    if k == 0 || points.len() < k {
        return Err(Error::Fit(format!(
            "{} points for {k} components",
            points.len()
        )));
    }
    let mut mixture = init;
    let mut lower_bound = f64::NEG_INFINITY;
    for iteration in 1..=options.max_iter.max(1) {
        let previous = lower_bound;
        let (resp, ll) = e_step(points, &mixture)?;
        mixture = m_step(points, &resp, k, options.reg_covar);
        lower_bound = ll;
        if (lower_bound - previous).abs() < options.tol {
            return Ok(Fit {
                mixture,
                lower_bound,
                iterations: iteration,
                converged: true,
            });
        }
    }
    Ok(Fit {
        mixture,
        lower_bound,
        iterations: options.max_iter.max(1),
        converged: false,
    })
}

/// The mean log-likelihood of `points` under `m` (scikit-learn's `score`).
pub fn score(points: &[[f64; 3]], m: &Mixture) -> Result<f64, Error> {
    Ok(e_step(points, m)?.1)
}

/// The most responsible component of each point.
pub fn predict(points: &[[f64; 3]], m: &Mixture) -> Result<Vec<usize>, Error> {
    let k = m.weights.len();
    let r = weighted_log_densities(points, m)?;
    Ok(r.chunks(k)
        .map(|row| {
            let mut best = 0;
            for (j, x) in row.iter().enumerate() {
                if *x > row[best] {
                    best = j;
                }
            }
            best
        })
        .collect())
}
