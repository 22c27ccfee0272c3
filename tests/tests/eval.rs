//! The clustering indices of protseg-eval against scikit-learn's (golden values written by
//! `scripts/make_eval_goldens.py`, rerun and compared in CI).
#![allow(clippy::unwrap_used)]

use protseg_eval::{adjusted_rand_index, normalised_mutual_information};

fn labels(v: &serde_json::Value) -> Vec<i32> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_i64().unwrap() as i32)
        .collect()
}

#[test]
fn indices_match_scikit_learn() {
    let path = protseg_tests::fixtures_dir().join("eval/indices.json");
    let cases: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let cases = cases.as_array().unwrap();
    assert!(cases.len() > 30);
    for (i, case) in cases.iter().enumerate() {
        let pred = labels(&case["pred"]);
        let groups = labels(&case["groups"]);
        // Both are sums of a few thousand terms of order one: agreement to 1e-12 leaves room
        // for the different summation orders and nothing else.
        let ari = adjusted_rand_index(&pred, &groups).unwrap().unwrap();
        let nmi = normalised_mutual_information(&pred, &groups)
            .unwrap()
            .unwrap();
        let want_ari = case["ari"].as_f64().unwrap();
        let want_nmi = case["nmi"].as_f64().unwrap();
        assert!(
            (ari - want_ari).abs() < 1e-12,
            "case {i}: ARI {ari} vs {want_ari}"
        );
        assert!(
            (nmi - want_nmi).abs() < 1e-12,
            "case {i}: NMI {nmi} vs {want_nmi}"
        );
    }
}
