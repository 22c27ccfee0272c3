//! The motion outputs (`protseg export --poses / --angles / --bvh`) on the committed fixtures:
//! the angle at each joint of our segmentation against the same angle on the generator's
//! ground-truth parts, and each part's pose against its voxels.
#![allow(clippy::unwrap_used)]

use protseg::config::Config;
use protseg::motion::Motion;
use protseg_eval::Apriori;
use protseg_voxel::fixture::FixtureDir;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// The fixtures measured: a walk, a jumping-jack (limbs swung far from the body) and a
/// quadruped (another body).
const FIXTURES: [&str; 3] = ["walk", "jumping-jack", "quadruped"];

/// The most mean absolute error in degrees of our joint angles against the truth's, per
/// fixture: a little above what was measured (1.09, 0.90 and 1.67 degrees; docs/experiments/2026-12-23-motion.md).
const ANGLE_ERROR: [f64; 3] = [1.3, 1.1, 1.9];

/// The largest mean pose residual in voxels (a rigid part fitted to its own voxels is within
/// half a voxel, the grid's rounding, wherever the segmentation holds).
const RESIDUAL: f64 = 0.5;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("protseg-motion-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// The fixture's frames with the truth grouped into limbs.
fn truth_motion(fx: &FixtureDir, root: &std::path::Path) -> (Motion, Vec<Vec<i32>>) {
    let m = &fx.manifest;
    let limbs = Apriori::all(&m.links, &m.apriori)
        .into_iter()
        .find(|a| a.name == "limbs")
        .unwrap();
    let mut labels_of = Vec::new();
    let frames: Vec<_> = (0..m.frames.len())
        .map(|t| {
            let frame = fx.read_frame(t).unwrap();
            let points: Vec<[f64; 3]> = frame.points.iter().map(|p| p.map(f64::from)).collect();
            let labels = limbs.groups(&frame.truth);
            labels_of.push(labels.clone());
            Ok((m.frames[t].clone(), root.to_path_buf(), points, labels))
        })
        .collect();
    (
        Motion::from_frames(frames.into_iter(), root).unwrap(),
        labels_of,
    )
}

/// Our part ids, each named by the truth limb it overlaps most in frame `t`.
fn names(ours: &[i32], truth: &[i32]) -> BTreeMap<u32, u32> {
    let mut count: BTreeMap<(u32, u32), usize> = BTreeMap::new();
    for (&o, &t) in ours.iter().zip(truth) {
        if let (Ok(o), Ok(t)) = (u32::try_from(o), u32::try_from(t)) {
            *count.entry((o, t)).or_insert(0) += 1;
        }
    }
    let mut best: BTreeMap<u32, (usize, u32)> = BTreeMap::new();
    for ((o, t), n) in count {
        let e = best.entry(o).or_insert((0, t));
        if n > e.0 {
            *e = (n, t);
        }
    }
    best.into_iter().map(|(o, (_, t))| (o, t)).collect()
}

/// Per joint (parent, child) of `motion`'s skeleton, its angle per frame.
fn angles(motion: &Motion) -> BTreeMap<(u32, u32), Vec<f64>> {
    let mut out: BTreeMap<(u32, u32), Vec<f64>> = BTreeMap::new();
    for line in motion.angles_csv().unwrap().lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let key = (f[2].parse().unwrap(), f[3].parse().unwrap());
        out.entry(key).or_default().push(f[4].parse().unwrap());
    }
    out
}

/// Our joint angles follow the truth's: on each fixture, every joint of our skeleton whose two
/// parts name a joint of the truth's skeleton is compared frame by frame, and the mean
/// absolute difference stays under its floor; most of our joints are matched.
#[test]
fn joint_angles_follow_the_ground_truth() {
    for (name, floor) in FIXTURES.iter().zip(ANGLE_ERROR) {
        let root = protseg_tests::fixtures_dir().join(name);
        let fx = FixtureDir::open(&root).unwrap();
        let out = scratch(name);
        protseg::segment::segment(
            &root.join("frames"),
            &out,
            &Config::default().check().unwrap(),
            false,
            &mut |_, _, _| {},
        )
        .unwrap();
        let ours = Motion::of(&out, None, &mut |_, _| {}).unwrap();
        let (truth, truth_labels) = truth_motion(&fx, &root);
        assert_eq!((ours.rest, truth.rest), (0, 0), "{name}");
        let first = protseg_voxel::npy::read_labels(
            &out.join("labels").join(format!("{}.npy", ours.stems[0])),
        )
        .unwrap();
        let limb_of = names(&first, &truth_labels[0]);
        let truth_angles = angles(&truth);
        let mut errors = Vec::new();
        let mut matched = 0;
        let our_angles = angles(&ours);
        for ((p, c), series) in &our_angles {
            let (lp, lc) = (limb_of[p], limb_of[c]);
            let Some(expected) = truth_angles
                .get(&(lp, lc))
                .or_else(|| truth_angles.get(&(lc, lp)))
            else {
                continue;
            };
            matched += 1;
            errors.extend(series.iter().zip(expected).map(|(a, b)| (a - b).abs()));
        }
        let mae = errors.iter().sum::<f64>() / errors.len().max(1) as f64;
        let residuals: Vec<f64> = ours.poses.iter().flatten().map(|p| p.residual).collect();
        let residual = residuals.iter().sum::<f64>() / residuals.len() as f64;
        println!(
            "motion: {name:<14} {matched} of {} joints matched, angle error {mae:.2} degrees (floor {floor}), mean pose residual {residual:.3} voxels",
            our_angles.len()
        );
        assert!(
            2 * matched > our_angles.len(),
            "{name}: {matched} of {} joints matched",
            our_angles.len()
        );
        assert!(mae <= floor, "{name}: angle error {mae:.2} above {floor}");
        assert!(
            residual <= RESIDUAL,
            "{name}: mean pose residual {residual:.3}"
        );
        let _ = std::fs::remove_dir_all(&out);
    }
}
