//! Reconstruction weights (docs/method.md 1.2), in scikit-learn's convention.

use nalgebra::{Matrix3, Vector3};
use protseg_graph::Neighbours;
use rayon::prelude::*;

/// The weights that best reconstruct each point from its `k` neighbours, `k` per point in the
/// order of `nb`, each row summing to 1.
///
/// With `Z` the neighbours minus the point (`k x 3`) and `C = Z Z^T`, scikit-learn solves
/// `(C + R I) w = 1` with `R = reg * trace(C)` (or `reg` when the trace is 0) and normalises
/// `w` to sum 1. `C` has rank at most 3, so by the Woodbury identity
/// `(R I + Z Z^T)^-1 1 = (1 - Z (R I_3 + Z^T Z)^-1 Z^T 1) / R`: a 3 x 3 solve instead of a
/// `k x k` one, the same vector up to rounding.
pub fn reconstruction_weights(points: &[[f64; 3]], nb: &Neighbours, reg: f64) -> Vec<f64> {
    let k = nb.k;
    let mut w = vec![0.0; nb.len() * k];
    w.par_chunks_mut(k).enumerate().for_each(|(i, row)| {
        let p = Vector3::from(points[i]);
        let z: Vec<Vector3<f64>> = nb
            .of(i)
            .iter()
            .map(|&j| Vector3::from(points[j as usize]) - p)
            .collect();
        let trace: f64 = z.iter().map(|v| v.norm_squared()).sum();
        let r = if trace > 0.0 { reg * trace } else { reg };
        // Z^T Z and Z^T 1.
        let mut ztz = Matrix3::zeros();
        let mut zt1 = Vector3::zeros();
        for v in &z {
            ztz += v * v.transpose();
            zt1 += v;
        }
        let small = ztz + Matrix3::identity() * r;
        let y = small
            .cholesky()
            .map_or_else(Vector3::zeros, |c| c.solve(&zt1));
        let mut sum = 0.0;
        for (slot, v) in row.iter_mut().zip(&z) {
            *slot = (1.0 - v.dot(&y)) / r;
            sum += *slot;
        }
        for slot in row.iter_mut() {
            *slot /= sum;
        }
    });
    w
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    #[test]
    fn woodbury_matches_the_direct_k_by_k_solve() {
        let points: Vec<[f64; 3]> = (0..40)
            .map(|i| {
                let t = i as f64 * 0.37;
                [
                    t.sin() * 2.0,
                    (t * 1.3).cos(),
                    t * 0.1 + (t * 3.1).sin() * 0.05,
                ]
            })
            .collect();
        let k = 9;
        let nb = protseg_graph::knn(&points, k).unwrap();
        let w = reconstruction_weights(&points, &nb, 1e-3);
        for i in 0..points.len() {
            let z = DMatrix::from_fn(k, 3, |a, b| points[nb.of(i)[a] as usize][b] - points[i][b]);
            let mut c = &z * z.transpose();
            let r = 1e-3 * c.trace();
            for d in 0..k {
                c[(d, d)] += r;
            }
            let direct = c.cholesky().unwrap().solve(&DVector::from_element(k, 1.0));
            let direct = &direct / direct.sum();
            for a in 0..k {
                assert!(
                    (w[i * k + a] - direct[a]).abs() < 1e-9 * direct.amax().max(1.0),
                    "point {i}"
                );
            }
            let sum: f64 = w[i * k..(i + 1) * k].iter().sum();
            assert!((sum - 1.0).abs() < 1e-12);
        }
    }
}
