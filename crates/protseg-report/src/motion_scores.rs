//! How good a run's motion is: its joint angles against the same angles on a fixture's
//! ground-truth parts ([`angle_error`]), and where the skeleton's forward kinematics puts
//! each joint against where each frame's own stick model finds it ([`joint_drift`]; how
//! near rigid bones can come: [`contact_wander`]) and against the generator's true joints
//! ([`true_joint_error`]).

use crate::motion::{Labelled, Motion};
use protseg_eval::Apriori;
use protseg_motion::Rigid;
use protseg_voxel::Error;
use protseg_voxel::fixture::FixtureDir;
use std::collections::BTreeMap;
use std::path::Path;

/// The motion of a fixture's ground truth, its links grouped into limbs (the fixture's
/// `limbs` grouping), and those labels frame by frame.
pub fn truth_motion(root: &Path) -> Result<(Motion, Vec<Vec<i32>>), Error> {
    let fx = FixtureDir::open(root)?;
    let m = &fx.manifest;
    let limbs = Apriori::all(&m.links, &m.apriori)
        .into_iter()
        .find(|a| a.name == "limbs")
        .ok_or_else(|| Error::content(root, "the fixture has no `limbs` grouping"))?;
    let mut labels_of = Vec::new();
    let mut frames: Vec<Result<Labelled, Error>> = Vec::new();
    for t in 0..m.frames.len() {
        let frame = fx.read_frame(t)?;
        let points: Vec<[f64; 3]> = frame.points.iter().map(|p| p.map(f64::from)).collect();
        let labels = limbs.groups(&frame.truth);
        labels_of.push(labels.clone());
        frames.push(Ok((
            m.frames[t].clone(),
            root.to_path_buf(),
            points,
            labels,
        )));
    }
    Ok((Motion::from_frames(frames.into_iter(), root)?, labels_of))
}

/// Each of our part ids named by the truth label it overlaps most.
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

/// Our joint angles against the truth's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AngleError {
    /// Our joints (but the root) whose two parts name a joint of the truth's skeleton.
    pub matched: usize,
    /// Our joints but the root.
    pub joints: usize,
    /// The mean absolute difference in degrees over the matched joints and every frame both
    /// have an angle in.
    pub degrees: f64,
}

/// Compares `ours` with `truth` joint by joint: each of our parts is named by the truth part
/// it overlaps most in the first frame (`our_labels` and `truth_labels`, the first frame's),
/// and a joint of ours is matched when its two parts name the two parts of one of the
/// truth's joints (in either order).
pub fn angle_error(
    ours: &Motion,
    our_labels: &[i32],
    truth: &Motion,
    truth_labels: &[i32],
) -> AngleError {
    let named = names(our_labels, truth_labels);
    let ours_by_joint = ours.joint_angles_by_pair();
    let truth_by_joint = truth.joint_angles_by_pair();
    let mut errors = Vec::new();
    let mut matched = 0;
    for ((p, c), series) in &ours_by_joint {
        let (Some(lp), Some(lc)) = (named.get(p), named.get(c)) else {
            continue;
        };
        let Some(expected) = truth_by_joint
            .get(&(*lp, *lc))
            .or_else(|| truth_by_joint.get(&(*lc, *lp)))
        else {
            continue;
        };
        matched += 1;
        let both = series.iter().zip(expected);
        errors.extend(both.filter_map(|(a, b)| Some((a.as_ref()? - b.as_ref()?).abs())));
    }
    AngleError {
        matched,
        joints: ours_by_joint.len(),
        degrees: errors.iter().sum::<f64>() / errors.len().max(1) as f64,
    }
}

/// Per frame from the skeleton's rest frame, the distance in voxels (the frame's voxel
/// pitch) from each joint of the skeleton's forward kinematics ([`Motion::joint_positions`])
/// to the same joint of that frame's own stick model (the contact centre between the two
/// parts, [`Motion::contacts`]), for the joints that frame's model has.
pub fn joint_drift(motion: &Motion) -> Vec<f64> {
    let Some(skeleton) = &motion.skeleton else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for (t, at) in motion.joint_positions().iter().enumerate() {
        if at.is_empty() {
            continue;
        }
        for (i, fk) in at.iter().enumerate().skip(1) {
            if let Some(c) = motion.contacts[t].get(&skeleton.pair(i)) {
                out.push(protseg_graph::distance2(fk, c).sqrt() / motion.pitches[t]);
            }
        }
    }
    out
}

/// How far each frame's contact between two joined parts wanders within the parent part:
/// per joint of the skeleton and frame that sees it, the distance in voxels from the contact,
/// carried back to the rest frame by the parent's pose, to the mean of those points. A joint
/// whose bones are rigid and fixed in the parent (a BVH's) can follow the contacts no more
/// closely than this.
pub fn contact_wander(motion: &Motion) -> Vec<f64> {
    let Some(skeleton) = &motion.skeleton else {
        return Vec::new();
    };
    let poses = motion.relative_to_rest();
    let joints = &skeleton.joints;
    let mut out = Vec::new();
    for (i, j) in joints.iter().enumerate().skip(1) {
        let parent = joints[j.parent.unwrap_or(0)].id;
        let pair = skeleton.pair(i);
        let back: Vec<([f64; 3], f64)> = (motion.rest..poses.len())
            .filter_map(|t| {
                let c = motion.contacts[t].get(&pair)?;
                let pose = poses[t].get(&parent).copied().unwrap_or(Rigid::IDENTITY);
                Some((pose.inverse().apply(*c), motion.pitches[t]))
            })
            .collect();
        let n = back.len().max(1) as f64;
        let centre = [0, 1, 2].map(|a| back.iter().map(|(q, _)| q[a]).sum::<f64>() / n);
        out.extend(
            back.iter()
                .map(|(q, pitch)| protseg_graph::distance2(q, &centre).sqrt() / pitch),
        );
    }
    out
}

/// Per frame from the skeleton's rest frame, the distance in voxels from each joint of the
/// skeleton's forward kinematics to the generator's true joint: our part named by the limb
/// (the fixture's `limbs` grouping) it overlaps most in the first frame (`our_labels`, the
/// first frame's), the true joint at the base of that limb's first link. Our joints whose
/// part names no limb with a joint (the torso, say) are left out; a fixture without a
/// `limbs` grouping gives none. A fixture's points are on the voxel grid, so its units are
/// voxels.
pub fn true_joint_error(
    motion: &Motion,
    our_labels: &[i32],
    root: &Path,
) -> Result<Vec<f64>, Error> {
    let Some(skeleton) = &motion.skeleton else {
        return Ok(Vec::new());
    };
    let fx = FixtureDir::open(root)?;
    let m = &fx.manifest;
    let Some(limbs) = Apriori::all(&m.links, &m.apriori)
        .into_iter()
        .find(|a| a.name == "limbs")
    else {
        return Ok(Vec::new());
    };
    let named = names(our_labels, &limbs.groups(&fx.read_frame(0)?.truth));
    let joint_of = |id: u32| -> Option<usize> {
        let limb = limbs
            .segments
            .get(usize::try_from(*named.get(&id)?).ok()?)?;
        let base = m.protrusions.get(limb)?.first()?;
        m.joints.iter().position(|j| j == base)
    };
    let mut out = Vec::new();
    for (t, at) in motion.joint_positions().iter().enumerate() {
        let Some(truth) = m.joint_positions.get(t).filter(|_| !at.is_empty()) else {
            continue;
        };
        for (i, j) in skeleton.joints.iter().enumerate().skip(1) {
            if let Some(p) = joint_of(j.id).and_then(|k| truth.get(k)) {
                out.push(protseg_graph::distance2(&at[i], p).sqrt());
            }
        }
    }
    Ok(out)
}
