//! The competing methods against scikit-learn (golden files written by
//! `scripts/make_baseline_goldens.py`, rerun and compared in CI).
#![allow(clippy::unwrap_used, clippy::needless_range_loop)]

use protseg_baselines::em::{self, EmOptions};
use protseg_baselines::isomap::{IsomapOptions, isomap};
use protseg_voxel::npy;

fn dir() -> std::path::PathBuf {
    protseg_tests::fixtures_dir().join("baselines")
}

fn points(name: &str) -> Vec<[f64; 3]> {
    let bytes = std::fs::read(dir().join(name)).unwrap();
    let array = npy::decode(&bytes).unwrap();
    array.data.chunks(3).map(|c| [c[0], c[1], c[2]]).collect()
}

#[test]
fn em_matches_scikit_learn_from_the_same_start() {
    let pts = points("em_points.npy");
    let labels: Vec<usize> = npy::read_labels(&dir().join("em_labels.npy"))
        .unwrap()
        .into_iter()
        .map(|l| l as usize)
        .collect();
    let golden: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir().join("em.json")).unwrap()).unwrap();
    let k = golden["components"].as_u64().unwrap() as usize;
    let options = EmOptions::default();
    let init = em::from_labels(&pts, &labels, k, options.reg_covar);
    let fit = em::fit(&pts, init, &options).unwrap();
    // Same algorithm, same start: the same iterations, and log-likelihoods (sums of a few
    // thousand terms of order 10) equal to a relative 1e-9.
    assert_eq!(
        fit.iterations as u64,
        golden["iterations"].as_u64().unwrap()
    );
    let lb = golden["lower_bound"].as_f64().unwrap();
    assert!(
        (fit.lower_bound - lb).abs() < 1e-9 * lb.abs(),
        "{} vs {lb}",
        fit.lower_bound
    );
    let score = em::score(&pts, &fit.mixture).unwrap();
    let want = golden["score"].as_f64().unwrap();
    assert!(
        (score - want).abs() < 1e-9 * want.abs(),
        "{score} vs {want}"
    );
}

#[test]
fn isomap_matches_scikit_learn_with_every_point_a_landmark() {
    let pts = points("isomap_points.npy");
    let golden = points("isomap.npy");
    let e = isomap(
        &pts,
        &IsomapOptions {
            k: 10,
            dims: 3,
            landmarks: pts.len(),
        },
    )
    .unwrap();
    assert!(e.row_of.iter().all(|r| r.is_some()));
    // Each column up to its sign; the eigenvalue gaps of this body are wide, so the columns
    // are defined to rounding: 1e-6 of the embedding's extent.
    let extent = golden.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    for c in 0..3 {
        let dot: f64 = (0..pts.len())
            .map(|i| e.coords[i * 3 + c] * golden[i][c])
            .sum();
        let sign = dot.signum();
        let worst = (0..pts.len())
            .map(|i| (sign * e.coords[i * 3 + c] - golden[i][c]).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-6 * extent, "column {c}: {worst} of {extent}");
    }
    // With fewer landmarks (de Silva and Tenenbaum's triangulation) the embedding
    // approximates the same one: at 128 of 314 points each axis correlates above 0.99 with
    // scikit-learn's (a NumPy transcription of landmark MDS gives 0.996, 0.993, 0.999; at 64
    // landmarks the two leading axes, of close eigenvalues, rotate: 0.91, 0.85).
    let coarse = isomap(
        &pts,
        &IsomapOptions {
            k: 10,
            dims: 3,
            landmarks: 128,
        },
    )
    .unwrap();
    let n = pts.len() as f64;
    for axis in 0..3 {
        let gm = golden.iter().map(|g| g[axis]).sum::<f64>() / n;
        let cm = (0..pts.len())
            .map(|i| coarse.coords[i * 3 + axis])
            .sum::<f64>()
            / n;
        let (mut dot, mut g, mut c) = (0.0, 0.0, 0.0);
        for i in 0..pts.len() {
            let (x, y) = (coarse.coords[i * 3 + axis] - cm, golden[i][axis] - gm);
            dot += x * y;
            g += y * y;
            c += x * x;
        }
        let correlation = dot.abs() / (g.sqrt() * c.sqrt());
        assert!(correlation > 0.99, "axis {axis}: correlation {correlation}");
    }
}
