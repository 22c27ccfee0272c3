//! The LLE against scikit-learn's (golden files from `scripts/make_lle_goldens.py`).
#![allow(clippy::unwrap_used)]

use nalgebra::DMatrix;
use protseg_lle::{Params, Solver, embed};
use protseg_tests::fixtures_dir;
use protseg_voxel::npy;

fn load(path: &std::path::Path) -> (Vec<usize>, Vec<f64>) {
    let a = npy::decode(&std::fs::read(path).unwrap()).unwrap();
    (a.shape, a.data)
}

/// The largest principal angle between the column spaces of two `n x d` matrices.
fn principal_angle(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    let qa = a.clone().qr().q();
    let qb = b.clone().qr().q();
    let s = (qa.transpose() * qb).singular_values();
    s.min().clamp(-1.0, 1.0).acos()
}

#[test]
fn eigenvalues_and_subspaces_match_scikit_learn() {
    for (solver, case) in Solver::available()
        .into_iter()
        .flat_map(|s| ["walk", "quadruped", "wave"].map(move |c| (s, c)))
    {
        let dir = fixtures_dir().join("lle").join(case);
        let params: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("params.json")).unwrap()).unwrap();
        let k = params["k"].as_u64().unwrap() as usize;
        let d = params["d"].as_u64().unwrap() as usize;
        let (shape, data) = load(&dir.join("points.npy"));
        let points: Vec<[f64; 3]> = data.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        assert_eq!(shape[0], points.len());
        let (_, golden_values) = load(&dir.join("eigenvalues.npy")); // eigenvalues 1..=d+1
        let (eshape, golden_embedding) = load(&dir.join("embedding.npy"));
        let ours = embed(
            &points,
            &Params {
                k,
                eigenvectors: (1..=d + 1).collect(),
                reg: params["reg"].as_f64().unwrap(),
                solver,
                ..Params::default()
            },
        )
        .unwrap();
        for (i, (a, b)) in ours.eigenvalues.iter().zip(&golden_values).enumerate() {
            let rel = (a - b).abs() / b.abs();
            assert!(
                rel < 1e-6,
                "{case}: eigenvalue {}: ours {a:e}, scikit-learn {b:e}, relative {rel:e}",
                i + 1
            );
        }
        // The subspace of eigenvectors 1..d is defined as well as the gap after it allows:
        // by Davis and Kahan, an error r in M v moves it by about r / gap.
        let gap = (golden_values[d] - golden_values[d - 1]) / golden_values[d];
        let n = points.len();
        let ours_d = DMatrix::from_fn(n, d, |i, c| ours.coords[i * (d + 1) + c]);
        let theirs = DMatrix::from_row_slice(eshape[0], eshape[1], &golden_embedding);
        let angle = principal_angle(&ours_d, &theirs);
        println!("{solver:?} {case}: relative gap {gap:.3}, largest principal angle {angle:.2e}");
        // Measured: at most 7.7e-8 (Lanczos) and 5.6e-8 (ARPACK) on these goldens; 1e-6 leaves
        // a factor 13 for another machine's rounding, and the README quotes it.
        if gap > 0.05 {
            assert!(
                angle < 1e-6,
                "{case}: principal angle {angle:e} with relative gap {gap}"
            );
        }
        // Unit covariance (docs/method.md 1.5).
        let cov = ours_d.transpose() * &ours_d / n as f64;
        assert!((cov - DMatrix::identity(d, d)).amax() < 1e-8);
    }
}
