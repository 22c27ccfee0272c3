//! Neighbourhood graphs on synthetic bodies: anomalous neighbourhoods and the choice of k.
#![allow(clippy::unwrap_used)]

use protseg_body::{Spec, generate};
use protseg_graph::{DEFAULT_JUMP, admissible_k, anomalous_fraction};

fn frame(name: &str, height: u32, index: usize) -> Vec<[f64; 3]> {
    let mut spec = Spec::new(name);
    spec.height = height;
    let seq = generate(&spec).unwrap();
    seq.frames[index]
        .points
        .iter()
        .map(|c| c.map(f64::from))
        .collect()
}

#[test]
fn arms_down_makes_large_k_anomalous_and_arms_out_does_not() {
    // wave frame 0: standing, arms hanging 10 degrees from the trunk; jumping-jack frame 12:
    // arms held out sideways at the top of the jump (a T-like pose, legs apart).
    let down = frame("wave", 100, 0);
    let out = frame("jumping-jack", 100, 12);
    for k in [8, 12] {
        assert_eq!(
            anomalous_fraction(&down, k, DEFAULT_JUMP).unwrap(),
            0.0,
            "k {k}, arms down"
        );
        assert_eq!(
            anomalous_fraction(&out, k, DEFAULT_JUMP).unwrap(),
            0.0,
            "k {k}, arms out"
        );
    }
    let table = admissible_k(&down, [8, 16, 32, 64, 128], DEFAULT_JUMP, 0.0).unwrap();
    let table_out = admissible_k(&out, [8, 16, 32, 64, 128], DEFAULT_JUMP, 0.0).unwrap();
    for (a, b) in table.iter().zip(&table_out) {
        println!(
            "k = {:3}: anomalous arms down {:.4}, arms out {:.4}",
            a.0, a.1, b.1
        );
    }
    let large = table.last().unwrap();
    let large_out = table_out.last().unwrap();
    assert!(large.1 > 0.0, "a large k reaches from the arm to the trunk");
    assert!(
        large.1 > 2.0 * large_out.1,
        "arms down {} against arms out {}",
        large.1,
        large_out.1
    );
}
