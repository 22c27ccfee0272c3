//! LLE on synthetic bodies: against a dense eigen-decomposition, any eigenvector selection,
//! disconnected sets, failure modes, warm starts, out-of-sample extension.
#![allow(clippy::unwrap_used)]

use nalgebra::{DMatrix, SymmetricEigen};
use protseg_body::{Spec, generate};
use protseg_lle::{
    EigenOptions, Error, Params, Solver, embed, embed_warm, extend, matrix, weights,
};

fn body(name: &str, height: u32) -> Vec<[f64; 3]> {
    let mut spec = Spec::new(name);
    spec.height = height;
    spec.frames = Some(1);
    generate(&spec).unwrap().frames[0]
        .points
        .iter()
        .map(|c| c.map(f64::from))
        .collect()
}

#[test]
fn many_dimensions_match_a_dense_eigen_decomposition() {
    let points = body("walk", 34);
    let n = points.len();
    assert!(n > 300 && n < 700, "{n}");
    let k = 10;
    let nb = protseg_graph::knn(&points, k).unwrap();
    let w = weights::reconstruction_weights(&points, &nb, 1e-3);
    let m = matrix::assemble(&nb, &w);
    let dense = DMatrix::from_fn(n, n, |r, c| {
        let (a, b) = (m.row_ptr[r], m.row_ptr[r + 1]);
        m.cols[a..b]
            .iter()
            .position(|&j| j as usize == c)
            .map_or(0.0, |p| m.vals[a + p])
    });
    let eig = SymmetricEigen::new(dense);
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let selection = vec![1, 2, 3, 4, 5, 6, 7];
    for solver in Solver::available() {
        let params = Params {
            k,
            eigenvectors: selection.clone(),
            solver,
            ..Params::default()
        };
        let ours = embed(&points, &params).unwrap();
        for (c, &index) in selection.iter().enumerate() {
            let want = eig.eigenvalues[order[index]];
            let got = ours.eigenvalues[c];
            assert!(
                (got - want).abs() <= 1e-6 * want.abs() + 1e-14,
                "{solver:?} eigenvalue {index}: {got:e} vs {want:e}"
            );
            // The eigenvector, up to sign, where the eigenvalue is simple.
            let gap_below = want - eig.eigenvalues[order[index - 1]];
            let gap_above = eig.eigenvalues[order[index + 1]] - want;
            if gap_below.min(gap_above) > 0.05 * want {
                let v = eig.eigenvectors.column(order[index]);
                let dot: f64 = (0..n)
                    .map(|i| v[i] * ours.coords[i * selection.len() + c])
                    .sum::<f64>()
                    / (n as f64).sqrt();
                assert!(
                    dot.abs() > 1.0 - 1e-6,
                    "{solver:?} eigenvector {index}: |cos| = {}",
                    dot.abs()
                );
            }
        }
    }
    // Any selection: eigenvectors 2, 4, 3 are the same vectors as in the full run.
    let full = embed(
        &points,
        &Params {
            k,
            eigenvectors: selection.clone(),
            ..Params::default()
        },
    )
    .unwrap();
    let sub = embed(
        &points,
        &Params {
            k,
            eigenvectors: vec![2, 4, 3],
            ..Params::default()
        },
    )
    .unwrap();
    for (c, index) in [2usize, 4, 3].into_iter().enumerate() {
        for i in 0..n {
            let a = sub.coords[i * 3 + c];
            let b = full.coords[i * 7 + index - 1];
            assert!(
                (a - b).abs() < 1e-6 * (1.0 + b.abs()),
                "selected eigenvector {index}"
            );
        }
    }
}

#[test]
fn disconnected_sets_embed_the_largest_component() {
    let mut points = body("walk", 40);
    let n_body = points.len();
    for x in 0..4 {
        for y in 0..4 {
            points.push([200.0 + x as f64, y as f64, 0.0]);
        }
    }
    let e = embed(
        &points,
        &Params {
            k: 8,
            ..Params::default()
        },
    )
    .unwrap();
    assert_eq!(e.components, 2);
    assert_eq!(e.len(), n_body);
    assert!(e.row_of[..n_body].iter().all(Option::is_some));
    assert!(e.row_of[n_body..].iter().all(Option::is_none));
}

#[test]
fn failure_modes_are_errors() {
    let few: Vec<[f64; 3]> = (0..10).map(|i| [i as f64, (i * i) as f64, 0.0]).collect();
    assert!(matches!(
        embed(
            &few,
            &Params {
                k: 15,
                ..Params::default()
            }
        ),
        Err(Error::Graph(_))
    ));
    let line: Vec<[f64; 3]> = (0..100).map(|i| [0.0, 0.0, i as f64]).collect();
    assert!(matches!(
        embed(&line, &Params::default()),
        Err(Error::Degenerate("collinear"))
    ));
    let same = vec![[1.0, 2.0, 3.0]; 100];
    assert!(matches!(
        embed(&same, &Params::default()),
        Err(Error::Degenerate(_))
    ));
    let points = body("walk", 40);
    for bad in [vec![], vec![0, 1], vec![1, 1]] {
        assert!(matches!(
            embed(
                &points,
                &Params {
                    eigenvectors: bad,
                    ..Params::default()
                }
            ),
            Err(Error::Selection(_))
        ));
    }
    let starved = Params {
        eigen: EigenOptions {
            max_iter: 3,
            ..EigenOptions::default()
        },
        ..Params::default()
    };
    match embed(&points, &starved) {
        Err(Error::Solver(protseg_linalg::Error::NotConverged { pairs, .. })) => {
            assert_eq!(pairs.len(), 3, "residuals of every asked pair")
        }
        other => panic!(
            "expected NotConverged, got {:?}",
            other.map(|e| e.eigenvalues)
        ),
    }
    // Two blobs of 12 points: no component large enough for k = 10 and 3 eigenvectors.
    let mut blobs = Vec::new();
    for (x0, count) in [(0.0, 12), (100.0, 12)] {
        for i in 0..count {
            blobs.push([x0 + (i % 3) as f64, (i / 3) as f64, (i % 2) as f64]);
        }
    }
    assert!(matches!(
        embed(
            &blobs,
            &Params {
                k: 10,
                ..Params::default()
            }
        ),
        Err(Error::TooFewPoints(_)) | Err(Error::Graph(_))
    ));
}

#[test]
fn results_do_not_depend_on_the_thread_count_and_warm_starts_agree() {
    let points = body("jumping-jack", 60);
    let params = Params::default();
    let many = embed(&points, &params).unwrap();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| embed(&points, &params).unwrap());
    assert_eq!(many.coords, one.coords);
    let warm = embed_warm(&points, &params, Some(&many.eigenvectors)).unwrap();
    for (a, b) in warm.eigenvalues.iter().zip(&many.eigenvalues) {
        assert!((a - b).abs() <= 1e-6 * b.abs());
    }
}

#[test]
fn out_of_sample_extension_lands_near_the_embedding() {
    let points = body("walk", 60);
    let params = Params::default();
    let e = embed(&points, &params).unwrap();
    // Points nudged off their voxels land near the embedding of the voxel they came from.
    let probes: Vec<[f64; 3]> = points
        .iter()
        .step_by(37)
        .map(|p| [p[0] + 0.2, p[1] - 0.1, p[2] + 0.15])
        .collect();
    let placed = extend(&points, &e.coords, 3, &probes, params.k, params.reg).unwrap();
    let spread: f64 = (0..3)
        .map(|c| {
            e.coords
                .iter()
                .skip(c)
                .step_by(3)
                .map(|v| v * v)
                .sum::<f64>()
                / e.len() as f64
        })
        .sum::<f64>()
        .sqrt();
    for (j, i) in (0..points.len()).step_by(37).enumerate() {
        let d: f64 = (0..3)
            .map(|c| (placed[j * 3 + c] - e.coords[i * 3 + c]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(
            d < 0.1 * spread,
            "probe {j}: {d} from its voxel's embedding (spread {spread})"
        );
    }
}
