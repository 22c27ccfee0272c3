//! Branch terminations on the LLE embedding of fixture frames: the number of tips equals the
//! number of visible protrusions (the kwise issue's acceptance), for k chosen from the data
//! and the four first eigenvectors (with three, the head is usually no branch of its own:
//! docs/method.md 9 and the paper's figure 12).
#![allow(clippy::unwrap_used, clippy::print_stdout)]

use protseg_graph::{DEFAULT_JUMP, DEFAULT_K_CANDIDATES, DEFAULT_TOLERANCE, choose_k};
use protseg_kwise::{Cloud, TipOptions, find_tips};
use protseg_lle::{Params, embed};
use protseg_voxel::fixture::FixtureDir;

fn tips(name: &str) -> (usize, u32, usize) {
    let fx = FixtureDir::open(&protseg_tests::fixtures_dir().join(name)).unwrap();
    let frame = fx.read_frame(0).unwrap();
    let points: Vec<[f64; 3]> = frame.points.iter().map(|c| c.map(f64::from)).collect();
    let k = choose_k(
        &points,
        &DEFAULT_K_CANDIDATES,
        DEFAULT_JUMP,
        DEFAULT_TOLERANCE,
    )
    .unwrap()
    .k;
    let e = embed(
        &points,
        &Params {
            k,
            eigenvectors: vec![1, 2, 3, 4],
            ..Params::default()
        },
    )
    .unwrap();
    let cloud = Cloud::new(&e.coords, e.dims).unwrap();
    let found = find_tips(&cloud, &TipOptions::default())
        .unwrap()
        .tips
        .len();
    println!(
        "{name}: k = {k}, {found} tips, {} visible protrusions",
        fx.manifest.visible_protrusions[0]
    );
    (found, fx.manifest.visible_protrusions[0], k)
}

#[test]
fn tips_equal_visible_protrusions() {
    // The hand's count is sensitive to k (5 tips at k = 10 and 22, 6 at 15 and 20 on the
    // committed 64-voxel hand): the test uses the k the data chooses, as the driver will.
    for name in ["walk", "wave", "jumping-jack", "hand"] {
        let (found, visible, _) = tips(name);
        assert_eq!(found as u32, visible, "{name}");
    }
}
