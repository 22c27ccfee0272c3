//! The motion outputs (`protseg export --poses / --angles / --bvh`) on the committed fixtures:
//! the angle at each joint of our segmentation against the same angle on the generator's
//! ground-truth parts, and each part's pose against its voxels.
#![allow(clippy::unwrap_used)]

use protseg::config::Config;
use protseg::motion::Motion;
use protseg::motion_scores::{
    angle_error, contact_wander, joint_drift, true_joint_error, truth_motion,
};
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

/// The most mean distance in voxels from the skeleton's joints (fitted to every frame) to each
/// frame's stick model, per fixture: a little above what was measured (0.61, 0.93 and 1.29;
/// docs/experiments/2026-12-23-fitted-joints.md).
const DRIFT: [f64; 3] = [0.7, 1.0, 1.4];

/// The most mean distance in voxels from the skeleton's joints to the generator's true joints:
/// a little above what was measured (2.01, 1.89 and 1.52).
const TRUE_JOINTS: [f64; 3] = [2.2, 2.1, 1.7];

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("protseg-motion-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Our joint angles follow the truth's: on each fixture, every joint of our skeleton whose two
/// parts name a joint of the truth's skeleton is compared frame by frame
/// ([`angle_error`]), and the mean absolute difference stays under its floor; most of our
/// joints are matched. The skeleton's joints stay near each frame's stick model, as near as
/// rigid bones can (the contacts' own wander in their parent part, which a least-squares fit
/// reaches up to how the chain's errors add), nearer than the first frame's joints, and near
/// the generator's true joints.
#[test]
fn joint_angles_follow_the_ground_truth() {
    let floors = ANGLE_ERROR.iter().zip(DRIFT).zip(TRUE_JOINTS);
    for (name, ((&floor, drift_floor), true_floor)) in FIXTURES.iter().zip(floors) {
        let root = protseg_tests::fixtures_dir().join(name);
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
        let (truth, truth_labels) = truth_motion(&root).unwrap();
        assert_eq!((ours.rest, truth.rest), (0, 0), "{name}");
        let first = protseg_voxel::npy::read_labels(
            &out.join("labels").join(format!("{}.npy", ours.stems[0])),
        )
        .unwrap();
        let error = angle_error(&ours, &first, &truth, &truth_labels[0]);
        // The truth against itself: every joint matched, no error.
        let itself = angle_error(&truth, &truth_labels[0], &truth, &truth_labels[0]);
        assert!(
            itself.matched == itself.joints && itself.degrees == 0.0,
            "{name}"
        );
        // The angles the classifier reads are the CSV's, where the part has a pose.
        let csv = ours.angles_csv().unwrap();
        let by_part = ours.joint_angles();
        for line in csv.lines().skip(1) {
            let f: Vec<&str> = line.split(',').collect();
            let (t, child): (usize, u32) = (f[0].parse().unwrap(), f[3].parse().unwrap());
            let degrees: f64 = f[4].parse().unwrap();
            if let Some(a) = by_part[&child][t] {
                assert!(
                    (a - degrees).abs() < 1e-4,
                    "{name}: frame {t}, part {child}"
                );
            }
        }
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
        let mean_drift = mean(&joint_drift(&ours));
        let wander = mean(&contact_wander(&ours));
        let first_frame = mean(&joint_drift(&ours.clone().first_frame_joints()));
        let off_truth = mean(&true_joint_error(&ours, &first, &root).unwrap());
        let residuals: Vec<f64> = ours.poses.iter().flatten().map(|p| p.residual).collect();
        let residual = residuals.iter().sum::<f64>() / residuals.len() as f64;
        println!(
            "motion: {name:<14} {} of {} joints matched, angle error {:.2} degrees (floor {floor}), mean pose residual {residual:.3} voxels, joints {mean_drift:.2} voxels from each frame's stick model (contacts wander {wander:.2}), {off_truth:.2} from the true joints",
            error.matched, error.joints, error.degrees
        );
        assert!(
            2 * error.matched > error.joints,
            "{name}: {} of {} joints matched",
            error.matched,
            error.joints
        );
        assert!(
            error.degrees <= floor,
            "{name}: angle error {:.2} above {floor}",
            error.degrees
        );
        assert!(
            residual <= RESIDUAL,
            "{name}: mean pose residual {residual:.3}"
        );
        assert!(
            mean_drift <= drift_floor,
            "{name}: joints {mean_drift:.2} voxels from the stick model"
        );
        assert!(
            mean_drift <= 1.05 * wander + 0.02 && mean_drift < first_frame,
            "{name}: joints {mean_drift:.2} voxels from the stick model, whose contacts wander {wander:.2}; the first frame's joints {first_frame:.2}"
        );
        assert!(
            off_truth <= true_floor,
            "{name}: joints {off_truth:.2} voxels from the true joints"
        );
        let _ = std::fs::remove_dir_all(&out);
    }
}
