//! The committed fixtures, read back through the voxel crate as a user's program would.
#![allow(clippy::unwrap_used)]

use protseg_tests::fixtures_dir;
use protseg_voxel::fixture::FixtureDir;

const COMMITTED: [&str; 10] = [
    "walk",
    "wave",
    "clap",
    "wake-up",
    "jumping-jack",
    "surf",
    "arm-to-torso",
    "hand",
    "quadruped",
    "walk-corrupted",
];

#[test]
fn committed_fixtures_read_back_and_agree_with_their_manifests() {
    for name in COMMITTED {
        let fx = FixtureDir::open(&fixtures_dir().join(name)).unwrap();
        let m = &fx.manifest;
        assert!(!m.frames.is_empty(), "{name}");
        assert_eq!(m.visible_protrusions.len(), m.frames.len(), "{name}");
        for t in 0..m.frames.len() {
            let frame = fx.read_frame(t).unwrap();
            assert!(!frame.points.is_empty(), "{name} frame {t}");
            let n_links = m.links.len() as i32;
            assert!(
                frame
                    .truth
                    .iter()
                    .all(|&l| l == -1 || (0..n_links).contains(&l)),
                "{name} frame {t}: label out of range"
            );
            if t == 0 && name != "walk-corrupted" {
                for l in 0..n_links {
                    assert!(
                        frame.truth.contains(&l),
                        "{name}: link {} missing in frame 0",
                        m.links[l as usize]
                    );
                }
            }
        }
        for (segmentation, map) in &m.apriori {
            for link in &m.links {
                assert!(
                    map.contains_key(link),
                    "{name}: {segmentation} does not map {link}"
                );
            }
        }
    }
}

#[test]
fn corrupted_walk_has_clutter_and_holes() {
    let fx = FixtureDir::open(&fixtures_dir().join("walk-corrupted")).unwrap();
    let clean = FixtureDir::open(&fixtures_dir().join("walk")).unwrap();
    let frame = fx.read_frame(0).unwrap();
    assert!(frame.truth.contains(&-1), "no clutter voxels");
    assert_ne!(frame.points, clean.read_frame(0).unwrap().points);
    assert_eq!(fx.manifest.links, clean.manifest.links);
}
