//! Bottom-up model recovery (docs/method.md 8) on the committed fixtures: the stick model of a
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

/// Our segmentation of the hand, with the paper's k-wise clustering, at twice the committed
/// fixture's resolution (128 voxels of length): one cluster per finger and one for the palm,
/// and the joint graph a star on the palm. At 64 voxels k-wise gives the model in 10 of the
/// motion's 30 frames with five fingers visible but not at frame 0 (the palm is cut in two),
/// and seeded k-means in none at either resolution (measured by a table test since removed;
/// docs/experiments/2026-12-18-palm-and-hand.md).
#[test]
fn our_segmentation_of_the_hand_is_a_star_on_the_palm() {
    let spec = protseg_body::Spec {
        height: 128,
        frames: Some(1),
        ..protseg_body::Spec::new("hand")
    };
    let seq = protseg_body::generate(&spec).unwrap();
    let m = &seq.manifest;
    let frame = &seq.frames[0];
    let points: Vec<[f64; 3]> = frame.points.iter().map(|p| p.map(f64::from)).collect();
    let mut options = Options::default();
    options.cluster.clustering = protseg_kwise::Clustering::KWise;
    let r = Tracker::new(options).step(&points).unwrap();
    let limbs = Apriori::all(&m.links, &m.apriori)
        .into_iter()
        .find(|a| a.name == "limbs")
        .unwrap();
    let (palm, model) = hand_model(&limbs, &frame.truth, &r.labels, &points)
        .expect("one cluster per finger and one for the palm");
    // Six clusters, and the joints a star on the palm: no finger cut at a phalanx.
    assert_eq!(r.clusters.len(), 6);
    assert_eq!(model.joints.len(), 5);
    assert!(
        model.joints.iter().all(|j| j.clusters.contains(&palm)),
        "{:?}",
        model.joints
    );
}

/// The palm's cluster and the stick model of one frame's segmentation of the hand, when it is
/// the hand's model: the palm held by one cluster (at least 90% of its voxels, and no other
/// cluster mostly palm), each finger's dominant cluster its own, and every joint on the
/// palm's cluster or between two clusters of one finger (a finger cut at a phalanx).
fn hand_model(
    limbs: &Apriori,
    truth: &[i32],
    labels: &[i32],
    points: &[[f64; 3]],
) -> Option<(u32, Model)> {
    let segment = limbs.groups(truth);
    let n = limbs.segments.len();
    let mut counts = std::collections::BTreeMap::<(i32, i32), usize>::new();
    for (&l, &s) in labels.iter().zip(&segment) {
        if l >= 0 && s >= 0 {
            *counts.entry((s, l)).or_default() += 1;
        }
    }
    // Each segment's dominant cluster and its share; each cluster's majority segment.
    let mut dominant = vec![(-1, 0.0); n];
    let mut majority = std::collections::BTreeMap::<i32, (usize, i32)>::new();
    for s in 0..n as i32 {
        let total: usize = counts.iter().filter(|e| e.0.0 == s).map(|e| e.1).sum();
        if let Some(((_, c), k)) = counts
            .iter()
            .filter(|e| e.0.0 == s)
            .max_by_key(|e| (*e.1, -e.0.1))
        {
            dominant[s as usize] = (*c, *k as f64 / total as f64);
        }
    }
    for (&(s, c), &k) in &counts {
        if majority.get(&c).is_none_or(|m| m.0 < k) {
            majority.insert(c, (k, s));
        }
    }
    let palm = limbs.segments.iter().position(|s| s == "palm").unwrap();
    let palm_cluster = dominant[palm].0;
    let mostly_palm = majority.values().filter(|m| m.1 == palm as i32).count();
    let mut fingers: Vec<i32> = (0..n)
        .filter(|&s| s != palm)
        .map(|s| dominant[s].0)
        .collect();
    fingers.sort();
    fingers.dedup();
    if dominant[palm].1 < 0.9
        || mostly_palm != 1
        || fingers.len() != n - 1
        || fingers.contains(&palm_cluster)
    {
        return None;
    }
    let model = Model::recover(points, labels, 1.0).unwrap();
    let tree = model.joints.len() + 1 == model.parts.len();
    let on_palm_or_finger = model.joints.iter().all(|j| {
        let [a, b] = j.clusters.map(|c| c as i32);
        a == palm_cluster || b == palm_cluster || majority[&a].1 == majority[&b].1
    });
    (tree && on_palm_or_finger).then_some((palm_cluster as u32, model))
}

/// The default method (`lle-transfer`) on the whole hand motion at the committed fixtures'
/// resolution (64 voxels): in how many of the frames with five fingers visible its
/// segmentation is the hand's model (one cluster per finger, one for the palm, a star of
/// joints on the palm). The floor sits just under the count measured when it was set
/// (`cargo test -p protseg-tests --test model -- --nocapture` prints it); the goal is 27 of
/// 30.
#[test]
fn the_defaults_give_the_hand_model_in_most_frames_with_five_fingers() {
    use protseg::config::Config;
    use protseg::method::{Snapshot, segmenter};
    let seq = protseg_body::generate(&protseg_body::Spec::new("hand")).unwrap();
    let m = &seq.manifest;
    let limbs = Apriori::all(&m.links, &m.apriori)
        .into_iter()
        .find(|a| a.name == "limbs")
        .unwrap();
    let mut method = segmenter(&Config::default().check().unwrap(), Snapshot::default());
    let (mut five, mut held) = (0, 0);
    for (t, frame) in seq.frames.iter().enumerate() {
        let points: Vec<[f64; 3]> = frame.points.iter().map(|p| p.map(f64::from)).collect();
        let r = method.step(&protseg_graph::Geometry::new(&points)).unwrap();
        if m.visible_protrusions[t] == 5 {
            five += 1;
            held += usize::from(hand_model(&limbs, &frame.truth, &r.labels, &points).is_some());
        }
    }
    eprintln!("hand model: {held} of {five} frames with five fingers visible");
    assert!(held >= HAND_MODEL_FLOOR, "{held} of {five} frames");
}

/// Frames of the hand motion with five fingers visible in which the defaults give the hand's
/// model, less one (measured: see the test above).
const HAND_MODEL_FLOOR: usize = 33;
