//! Temporally coherent segmentation of the committed fixtures (64 voxels of height, 20
//! frames), scored against their ground truth.
#![allow(clippy::unwrap_used, clippy::print_stdout)]

use protseg_eval::{Apriori, Evaluator, MeanScores};
use protseg_track::{Event, EventKind, Options, Tracker};
use protseg_voxel::fixture::FixtureDir;

struct Run {
    mean: MeanScores,
    events: Vec<(usize, Event)>,
    labels: Vec<Vec<i32>>,
}

fn run(name: &str, options: Options, frames: usize) -> Run {
    let fx = FixtureDir::open(&protseg_tests::fixtures_dir().join(name)).unwrap();
    let m = &fx.manifest;
    let apriori = Apriori::all(&m.links, &m.apriori);
    let mut eval = Evaluator::new(apriori);
    let mut tracker = Tracker::new(options);
    let mut events = Vec::new();
    let mut labels = Vec::new();
    for (t, stem) in m.frames.iter().enumerate().take(frames) {
        let frame = fx.read_frame(t).unwrap();
        let points: Vec<[f64; 3]> = frame.points.iter().map(|p| p.map(f64::from)).collect();
        let r = tracker.step(&points).unwrap();
        assert_eq!(r.labels.len(), points.len());
        // Every label is a cluster of the frame, and the sizes add up.
        for c in &r.clusters {
            assert_eq!(
                r.labels.iter().filter(|&&l| l == c.id as i32).count(),
                c.voxels
            );
        }
        let assigned: usize = r.clusters.iter().map(|c| c.voxels).sum();
        assert_eq!(assigned + r.unassigned, points.len());
        eval.frame(
            stem,
            &r.labels,
            &frame.truth,
            m.visible_protrusions.get(t).copied(),
        )
        .unwrap();
        events.extend(r.events.into_iter().map(|e| (t, e)));
        labels.push(r.labels);
    }
    Run {
        mean: eval.mean(),
        events,
        labels,
    }
}

/// The paper reports consistency between 0.95 and 1 on motions where no parts touch; these
/// three fixtures keep every protrusion visible in every frame.
#[test]
fn identities_hold_while_nothing_touches() {
    for name in ["wave", "jumping-jack", "surf"] {
        let r = run(name, Options::default(), usize::MAX);
        let mean = r.mean.consistency.unwrap();
        println!("{name}: consistency {mean:.3}, events {:?}", r.events);
        assert!(mean >= 0.95, "{name}: mean consistency {mean}");
        assert!(r.events.is_empty(), "{name}: {:?}", r.events);
        // One cluster per visible protrusion plus the torso in every frame.
        assert_eq!(r.mean.clusters_match_protrusions, Some(1.0), "{name}");
    }
}

/// `arm-to-torso` with the tips checked in 3-D: the arm pressed on the chest merges into the
/// torso, within two frames of the contact starting. Once its branch is lost, the arm's
/// cluster takes torso voxels down to the thigh; the right leg it then touches is not its
/// partner, because the leg lies far from where the arm's branch ended.
#[test]
fn the_arm_on_the_chest_merges_into_the_torso() {
    let name = "arm-to-torso";
    let o = Options {
        extremity_reach: 0.1,
        ..Options::default()
    };
    let r = run(name, o, usize::MAX);
    let fx = FixtureDir::open(&protseg_tests::fixtures_dir().join(name)).unwrap();
    let m = &fx.manifest;
    let start = m
        .visible_protrusions
        .iter()
        .position(|&v| v < m.visible_protrusions[0]);
    let start = start.unwrap();
    // The `limbs` segment that holds most of each cluster's voxels at frame 0.
    let truth = fx.read_frame(0).unwrap().truth;
    let limb_of = |id: u32| {
        let mut counts: std::collections::BTreeMap<String, usize> = Default::default();
        for (&l, &link) in r.labels[0].iter().zip(&truth) {
            if l == id as i32 && link >= 0 {
                *counts
                    .entry(m.apriori["limbs"][&m.links[link as usize]].clone())
                    .or_default() += 1;
            }
        }
        counts.into_iter().max_by_key(|e| e.1).map(|e| e.0)
    };
    println!("{name}: contact from frame {start}; events {:?}", r.events);
    let (t, merge) = r
        .events
        .iter()
        .find(|(_, e)| e.kind == EventKind::Merge)
        .unwrap();
    assert!(t.abs_diff(start) <= 2, "{:?}", r.events);
    let mut limbs: Vec<String> = merge
        .clusters
        .iter()
        .filter_map(|&id| limb_of(id))
        .collect();
    limbs.sort();
    assert_eq!(limbs, ["r_arm", "torso"], "{:?}", r.events);
}

/// `clap` at its full length (32 frames; the committed fixture stops at 20, as the hands
/// part): the hands touch over the frames where one protrusion fewer is visible. The two arms'
/// clusters merge within two frames of the contact starting, a cluster is split
/// off within two frames of its ending, and those are the only events: the head's and the
/// legs' ids never change.
#[test]
fn the_clapping_hands_merge_and_part_within_two_frames() {
    merge_and_part_within_two_frames(protseg_body::Spec::new("clap"));
}

/// `arm-to-torso` at its full length (44 frames at 64 voxels of height; the committed fixture
/// stops at 20, with the arm on the chest): the arm merges into the torso and is split off
/// again within two frames of the contact's start and end, and the head's, the other arm's
/// and the legs' ids never change. As the arm leaves the chest, seeded k-means carries the
/// torso's cluster onto it and the head's onto the torso; without the provisional seed at
/// the head's tip, the arm's part took the head's id and the split gave the head a new one.
#[test]
fn the_arm_leaves_the_chest_and_the_head_keeps_its_id() {
    let mut spec = protseg_body::Spec::new("arm-to-torso");
    spec.height = 64;
    merge_and_part_within_two_frames(spec);
}

/// Segments `spec` with the tips checked in 3-D, and checks that the contact (the frames where
/// one protrusion fewer is visible) brings one merge within two frames of its start and one
/// split within two frames of its end, and that every `limbs` segment whose cluster no event
/// involves is held mostly by that cluster in every frame.
fn merge_and_part_within_two_frames(spec: protseg_body::Spec) {
    let seq = protseg_body::generate(&spec).unwrap();
    let visible = &seq.manifest.visible_protrusions;
    let all = visible[0];
    let start = visible.iter().position(|&v| v < all).unwrap();
    let end = start + visible[start..].iter().position(|&v| v == all).unwrap();
    let limbs = &seq.manifest.apriori["limbs"];
    let limb_of = |link: i32| limbs[&seq.manifest.links[link as usize]].clone();
    let mut tracker = Tracker::new(Options {
        extremity_reach: 0.1,
        ..Options::default()
    });
    let mut events = Vec::new();
    // Per frame, the cluster that holds most of each `limbs` segment's voxels.
    let mut majority: Vec<std::collections::BTreeMap<String, u32>> = Vec::new();
    for (t, frame) in seq.frames.iter().enumerate() {
        let points: Vec<[f64; 3]> = frame.points.iter().map(|p| p.map(f64::from)).collect();
        let r = tracker.step(&points).unwrap();
        events.extend(r.events.into_iter().map(|e| (t, e)));
        let mut counts: std::collections::BTreeMap<(String, u32), usize> = Default::default();
        for (&l, &link) in r.labels.iter().zip(&frame.truth) {
            if l >= 0 && link >= 0 {
                *counts.entry((limb_of(link), l as u32)).or_default() += 1;
            }
        }
        let mut best: std::collections::BTreeMap<String, (usize, u32)> = Default::default();
        for ((limb, id), c) in counts {
            if best.get(&limb).is_none_or(|b| b.0 < c) {
                best.insert(limb, (c, id));
            }
        }
        majority.push(best.into_iter().map(|(limb, (_, id))| (limb, id)).collect());
    }
    println!("contact from frame {start} to {end}; events {events:?}");
    let involved: Vec<u32> = events
        .iter()
        .flat_map(|(_, e)| e.clusters.clone())
        .collect();
    for (limb, id) in majority[0].iter().filter(|(_, id)| !involved.contains(id)) {
        for (t, frame) in majority.iter().enumerate() {
            assert_eq!(frame.get(limb), Some(id), "{limb} at frame {t}");
        }
    }
    let merges: Vec<&(usize, Event)> = events
        .iter()
        .filter(|(_, e)| e.kind == EventKind::Merge)
        .collect();
    let splits: Vec<&(usize, Event)> = events
        .iter()
        .filter(|(_, e)| e.kind == EventKind::Split)
        .collect();
    assert_eq!(merges.len(), 1, "{events:?}");
    assert_eq!(splits.len(), 1, "{events:?}");
    assert!(merges[0].0.abs_diff(start) <= 2, "{events:?}");
    assert!(splits[0].0.abs_diff(end) <= 2, "{events:?}");
}

/// A frame above `max_points` is segmented on its grid sub-sample and every voxel takes its
/// cell's label: wave at 128 voxels of height (about 20,000 voxels) on at most 5,000 keeps
/// the guarantees of the 64-voxel fixture (the same resolution once sub-sampled by 2).
#[test]
fn a_large_frame_segments_on_its_sub_sample() {
    let mut spec = protseg_body::Spec::new("wave");
    spec.height = 128;
    spec.frames = Some(6);
    let seq = protseg_body::generate(&spec).unwrap();
    let m = &seq.manifest;
    let mut eval = Evaluator::new(Apriori::all(&m.links, &m.apriori));
    let mut tracker = Tracker::new(Options {
        max_points: Some(5000),
        ..Options::default()
    });
    for (t, frame) in seq.frames.iter().enumerate() {
        let points: Vec<[f64; 3]> = frame.points.iter().map(|p| p.map(f64::from)).collect();
        let r = tracker.step(&points).unwrap();
        assert!(
            r.stride >= 2 && r.sampled <= 5000,
            "{} {}",
            r.stride,
            r.sampled
        );
        assert_eq!(r.labels.len(), points.len());
        for c in &r.clusters {
            let mine = r.labels.iter().filter(|&&l| l == c.id as i32).count();
            assert_eq!(mine, c.voxels);
        }
        let assigned: usize = r.clusters.iter().map(|c| c.voxels).sum();
        assert_eq!(assigned + r.unassigned, points.len());
        eval.frame(
            &m.frames[t],
            &r.labels,
            &frame.truth,
            m.visible_protrusions.get(t).copied(),
        )
        .unwrap();
        assert!(r.events.is_empty(), "frame {t}: {:?}", r.events);
    }
    let mean = eval.mean();
    assert!(mean.consistency.unwrap() >= 0.95, "{mean:?}");
    assert_eq!(mean.clusters_match_protrusions, Some(1.0), "{mean:?}");
}

#[test]
fn events_are_well_formed_and_ids_are_never_reused() {
    let r = run("clap", Options::default(), usize::MAX);
    let mut born = std::collections::BTreeSet::new();
    for labels in &r.labels {
        born.extend(labels.iter().copied().filter(|&l| l >= 0));
    }
    let mut dead = std::collections::BTreeSet::new();
    for (_, e) in &r.events {
        match e.kind {
            EventKind::Merge => {
                assert!(e.clusters.len() >= 2);
                assert_eq!(e.into, *e.clusters.iter().min().unwrap(), "oldest id kept");
                dead.extend(e.clusters.iter().copied().filter(|&c| c != e.into));
            }
            EventKind::Split => {
                assert_eq!(e.clusters.len(), 2);
                assert_eq!(e.into, e.clusters[1]);
                assert!(!dead.contains(&e.into), "a split reused id {}", e.into);
            }
        }
    }
    // A merged id never comes back.
    for (t, e) in &r.events {
        if e.kind == EventKind::Merge {
            for gone in e.clusters.iter().filter(|&&c| c != e.into) {
                for labels in &r.labels[t + 1..] {
                    assert!(
                        !labels.contains(&(*gone as i32)),
                        "id {gone} back after its merge"
                    );
                }
            }
        }
    }
}

#[test]
fn same_input_same_labels() {
    let a = run("walk", Options::default(), 4);
    let b = run("walk", Options::default(), 4);
    assert_eq!(a.labels, b.labels);
}
