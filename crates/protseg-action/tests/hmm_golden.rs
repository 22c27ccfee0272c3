//! The Gaussian HMM against hmmlearn's `GaussianHMM(covariance_type="diag")` from the same
//! start on the same data (`fixtures/hmm/gaussian_diag.json`, written by
//! `scripts/make_hmm_goldens.py`, which CI reruns and compares).
#![allow(clippy::unwrap_used)]

use protseg_action::hmm::GaussianHmm;
use std::path::Path;

fn golden() -> serde_json::Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/hmm/gaussian_diag.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn model(v: &serde_json::Value) -> GaussianHmm {
    serde_json::from_value(v.clone()).unwrap()
}

fn close(a: f64, b: f64, relative: f64, what: &str) {
    assert!(
        (a - b).abs() <= relative * b.abs().max(1.0),
        "{what}: {a} against {b}"
    );
}

#[test]
fn baum_welch_gives_hmmlearns_models_and_scores() {
    let g = golden();
    let sequences: Vec<Vec<Vec<f64>>> = serde_json::from_value(g["sequences"].clone()).unwrap();
    let views: Vec<&[Vec<f64>]> = sequences.iter().map(Vec::as_slice).collect();
    let mut hmm = model(&g["start_model"]);
    let iterations = g["iterations"].as_u64().unwrap() as usize;
    let history = hmm.fit(&views, iterations, f64::NEG_INFINITY).unwrap();
    let want: Vec<f64> = serde_json::from_value(g["history"].clone()).unwrap();
    assert_eq!(history.len(), want.len());
    // Both sum the same terms in the same precision; the order of the sums differs, so the
    // figures agree to about 1e-12 relative, which 15 iterations of EM amplify little.
    for (i, (a, b)) in history.iter().zip(&want).enumerate() {
        close(
            *a,
            *b,
            1e-9,
            &format!("log-likelihood before iteration {i}"),
        );
    }
    let expected = model(&g["model"]);
    for (a, b) in hmm.start.iter().zip(&expected.start) {
        close(*a, *b, 1e-7, "start");
    }
    for (r, s) in hmm.trans.iter().zip(&expected.trans) {
        for (a, b) in r.iter().zip(s) {
            close(*a, *b, 1e-7, "transition");
        }
    }
    for (which, (ours, theirs)) in [
        ("mean", (&hmm.means, &expected.means)),
        ("variance", (&hmm.vars, &expected.vars)),
    ] {
        for (r, s) in ours.iter().zip(theirs) {
            for (a, b) in r.iter().zip(s) {
                close(*a, *b, 1e-7, which);
            }
        }
    }
    let scores: Vec<f64> = serde_json::from_value(g["scores"].clone()).unwrap();
    for (s, want) in views.iter().zip(&scores) {
        close(hmm.score(s).unwrap(), *want, 1e-9, "score");
    }
    let path: Vec<usize> = serde_json::from_value(g["viterbi_first"].clone()).unwrap();
    assert_eq!(hmm.viterbi(views[0]).unwrap().0, path);
}
