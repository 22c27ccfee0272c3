//! Bottom-up model recovery (METHOD.md 8) on the committed fixtures: the stick model of a
//! segmentation is a tree whose joints sit at the articulations.
#![allow(clippy::unwrap_used)]

use protseg_eval::Apriori;
use protseg_model::Model;
use protseg_track::{Options, Tracker};
use protseg_voxel::fixture::FixtureDir;

/// Whether `joints` link all of `ids` into one tree.
fn is_spanning_tree(ids: &[u32], joints: &[[u32; 2]]) -> bool {
    if joints.len() + 1 != ids.len() {
        return false;
    }
    let mut reached = vec![ids[0]];
    let mut grew = true;
    while grew {
        grew = false;
        for [a, b] in joints {
            let (ha, hb) = (reached.contains(a), reached.contains(b));
            if ha != hb {
                reached.push(if ha { *b } else { *a });
                grew = true;
            }
        }
    }
    ids.iter().all(|i| reached.contains(i))
}

fn frame0(name: &str) -> (FixtureDir, Vec<[f64; 3]>, Vec<i32>) {
    let fx = FixtureDir::open(&protseg_tests::fixtures_dir().join(name)).unwrap();
    let frame = fx.read_frame(0).unwrap();
    let points = frame.points.iter().map(|p| p.map(f64::from)).collect();
    (fx, points, frame.truth)
}

/// Our segmentation of walk's frame 0 gives a stick model that is one tree over every
/// cluster, with the torso (the largest cluster) linked to every other part.
#[test]
fn the_joint_graph_of_walk_is_a_tree() {
    let (_, points, _) = frame0("walk");
    let r = Tracker::new(Options::default()).step(&points).unwrap();
    let pitch = protseg_model::pitch(&points).unwrap();
    assert_eq!(pitch, 1.0);
    let model = Model::recover(&points, &r.labels, pitch).unwrap();
    let ids: Vec<u32> = model.parts.iter().map(|p| p.id).collect();
    assert_eq!(ids.len(), r.clusters.len());
    let joints: Vec<[u32; 2]> = model.joints.iter().map(|j| j.clusters).collect();
    assert!(is_spanning_tree(&ids, &joints), "{joints:?}");
    let torso = model.parts.iter().max_by_key(|p| p.voxels).unwrap().id;
    assert!(joints.iter().all(|j| j.contains(&torso)), "{joints:?}");
}

/// The hand's ground-truth fingers and palm: one ellipsoid each, the joints a star on the
/// palm, each joint within two voxels of the finger's generating base joint, and each
/// finger's stick along the line from its base to its last phalanx.
#[test]
fn the_hand_is_a_star_on_the_palm_with_joints_at_the_knuckles() {
    let (fx, points, truth) = frame0("hand");
    let m = &fx.manifest;
    let limbs = Apriori::all(&m.links, &m.apriori)
        .into_iter()
        .find(|a| a.name == "limbs")
        .unwrap();
    let labels = limbs.groups(&truth);
    let model = Model::recover(&points, &labels, 1.0).unwrap();
    assert_eq!(model.parts.len(), 6);
    let palm = limbs.segments.iter().position(|s| s == "palm").unwrap() as u32;
    assert_eq!(model.joints.len(), 5);
    for joint in &model.joints {
        assert!(joint.clusters.contains(&palm), "{:?}", joint.clusters);
        let finger = joint.clusters[0] + joint.clusters[1] - palm;
        let name = &limbs.segments[finger as usize];
        let base = m
            .links
            .iter()
            .position(|l| *l == format!("{name}_1"))
            .unwrap();
        let truth = m.joint_positions[0][base];
        let d: f64 = (0..3)
            .map(|a| (joint.position[a] - truth[a]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(
            d < 2.0,
            "{name}: joint {:?}, base {truth:?}, {d:.2} voxels",
            joint.position
        );
        let part = &model.parts[finger as usize];
        let tip = m.joint_positions[0][base + 2];
        let along: Vec<f64> = (0..3).map(|a| tip[a] - truth[a]).collect();
        let norm = along.iter().map(|x| x * x).sum::<f64>().sqrt();
        let cos: f64 = (0..3)
            .map(|a| part.ellipsoid.axes[0][a] * along[a] / norm)
            .sum();
        assert!(
            cos.abs() > 0.95,
            "{name}: stick at cos {cos:.3} to the finger"
        );
    }
}
