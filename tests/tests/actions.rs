//! The action classifier's floor: a quarter of the action tuning set (every action by all six
//! bodies, every second frame, the first of the two repetitions: 54 sequences), segmented by
//! the defaults, cross-validated leaving one body out, as `cargo xtask actions` does on the
//! whole sets. The accuracies are printed on every run (`cargo test -p protseg-tests --test
//! actions -- --nocapture`, the command that measured the floor: the measured figure less
//! about 0.02, one sequence of 54, rounded down to the hundredth).
#![allow(clippy::unwrap_used, clippy::print_stderr)]

use protseg::action::classify::{Classifier, Options, nearest_neighbour};
use protseg::config::Config;
use protseg_body::{Set, action_set, generate};
use rayon::prelude::*;
use std::path::PathBuf;

/// The HMMs' accuracy on unseen bodies: measured 0.870 (47 of 54; the DTW baseline 0.833),
/// less a sequence (0.889 and 0.852 when the floor was first set, at 0.87).
const HMM_FLOOR: f64 = 0.85;

fn scratch() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("actions-floor");
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn the_classifier_holds_its_floor_on_unseen_bodies() {
    let dir = scratch();
    let mut chosen = action_set(Set::Tuning, protseg_body::actions::HEIGHT);
    chosen.retain(|s| s.spec.every == 2);
    // The first repetition of each (action, body).
    chosen.dedup_by(|b, a| a.action == b.action && a.body == b.body);
    assert_eq!(chosen.len(), 54);
    let data: Vec<(usize, String, Vec<Vec<f64>>)> = chosen
        .par_iter()
        .map(|s| {
            let g = generate(&s.spec).unwrap();
            let input = dir.join("in").join(&s.name);
            protseg_voxel::fixture::write_fixture(&input, &g.manifest, &g.frames).unwrap();
            let run = dir.join("runs").join(&s.name);
            protseg::segment::segment(
                &input.join("frames"),
                &run,
                &Config::default().check().unwrap(),
                false,
                &mut |_, _, _| {},
            )
            .unwrap_or_else(|e| panic!("{}: {e}", s.name));
            let kind = protseg::action::features::Kind::Positions;
            let features = protseg::actions::run_features(&run, Some(2), kind).unwrap();
            (s.body, s.action.to_string(), features)
        })
        .collect();
    let (mut hmm, mut dtw) = (0, 0);
    for held in 0..6 {
        let (train, test): (Vec<_>, Vec<_>) = data.iter().partition(|d| d.0 != held);
        let x: Vec<Vec<Vec<f64>>> = train.iter().map(|d| d.2.clone()).collect();
        let y: Vec<String> = train.iter().map(|d| d.1.clone()).collect();
        let classifier = Classifier::train(&x, &y, &Options::default()).unwrap();
        let standard: Vec<Vec<Vec<f64>>> = x.iter().map(|s| classifier.standardised(s)).collect();
        let views: Vec<&[Vec<f64>]> = standard.iter().map(Vec::as_slice).collect();
        for (_, action, features) in test {
            hmm += usize::from(classifier.predict(features).unwrap().action == *action);
            let nn = nearest_neighbour(&classifier, &views, &y, features).unwrap();
            dtw += usize::from(nn.action == *action);
        }
    }
    let (hmm, dtw) = (hmm as f64 / 54.0, dtw as f64 / 54.0);
    eprintln!("actions: HMM {hmm:.3}, DTW baseline {dtw:.3} on unseen bodies (54 sequences)");
    assert!(
        hmm >= HMM_FLOOR,
        "the HMMs' accuracy {hmm:.3} is under its floor {HMM_FLOOR}"
    );
}
