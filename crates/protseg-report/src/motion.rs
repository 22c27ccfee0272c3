//! `protseg export --poses / --angles / --bvh`: a finished run's motion (each part's pose per
//! frame, the angle at each joint, the skeleton animated), from its frames and labels through
//! [`protseg_motion`].
//!
//! The skeleton is that of the first frame with two parts or more, its joints fitted to every
//! frame's stick model from then on ([`Skeleton::fit`]); frames before it, and
//! frames where a part is absent (a failed frame is labelled `-1` throughout), give that part
//! no pose row, and in the BVH it keeps its last pose.

use crate::export::RunFrames;
use protseg_motion::poses::quaternion;
use protseg_motion::{PartPose, PoseTracker, Rigid, Skeleton};
use protseg_voxel::fixture::FixtureDir;
use protseg_voxel::{Error, write_atomic};
use std::collections::BTreeMap;
use std::collections::BTreeSet;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// One labelled frame: its stem, the path its errors name, its points and their labels.
pub type Labelled = (String, PathBuf, Vec<[f64; 3]>, Vec<i32>);

/// A run's motion, frame by frame.
#[derive(Debug, Clone)]
pub struct Motion {
    /// Each frame's stem.
    pub stems: Vec<String>,
    /// Each frame's part poses, ascending id.
    pub poses: Vec<Vec<PartPose>>,
    /// The joint tree of the first frame with two parts or more (none when no frame has
    /// two parts).
    pub skeleton: Option<Skeleton>,
    /// The index of that frame (0 when there is none).
    pub rest: usize,
    /// Each frame's stick-model joints: where each two touching parts meet (the contact
    /// centre), keyed by their ids, smaller first. Empty for a frame of fewer than two parts.
    pub contacts: Vec<BTreeMap<[u32; 2], [f64; 3]>>,
    /// Each frame's voxel pitch.
    pub pitches: Vec<f64>,
    /// The skeleton as the rest frame's stick model has it, before its joints were fitted to
    /// every frame ([`Skeleton::fit`]).
    first: Option<Skeleton>,
    /// What names the run in messages.
    name: PathBuf,
}

fn motion_error(path: &Path, e: protseg_motion::Error) -> Error {
    Error::content(path, e.to_string())
}

impl Motion {
    /// The motion of the run in `dir`, its frames read from `input` or where the run read
    /// them; `on_frame(done, total)` after each frame.
    pub fn of(
        dir: &Path,
        input: Option<&Path>,
        on_frame: &mut dyn FnMut(usize, usize),
    ) -> Result<Motion, Error> {
        let run = RunFrames::open(dir, input)?;
        let frames = (0..run.len()).map(|t| {
            let (frame, labels) = run.labelled(t)?;
            on_frame(t + 1, run.len());
            let labels_path = dir.join("labels").join(format!("{}.npy", run.stem(t)));
            Ok((run.stem(t).to_string(), labels_path, frame.points, labels))
        });
        Motion::from_frames(frames, dir)
    }

    /// The motion of labelled frames; `dir` names them in messages.
    pub fn from_frames(
        frames: impl Iterator<Item = Result<Labelled, Error>>,
        dir: &Path,
    ) -> Result<Motion, Error> {
        let mut tracker = PoseTracker::new();
        let (mut stems, mut poses) = (Vec::new(), Vec::new());
        let mut skeleton = None;
        let (mut contacts, mut pitches) = (Vec::new(), Vec::new());
        for (t, frame) in frames.enumerate() {
            let (stem, path, points, labels) = frame?;
            let parts: BTreeSet<i32> = labels.iter().copied().filter(|&l| l >= 0).collect();
            let pitch = if points.len() >= 2 {
                protseg_model::pitch(&points).map_err(|e| Error::content(&path, e.to_string()))?
            } else {
                1.0
            };
            let mut joints = BTreeMap::new();
            if parts.len() >= 2 {
                let model = protseg_model::Model::recover(&points, &labels, pitch)
                    .map_err(|e| Error::content(&path, e.to_string()))?;
                if skeleton.is_none() {
                    let first = Skeleton::of(&model).map_err(|e| motion_error(&path, e))?;
                    skeleton = Some((first, t));
                }
                for j in &model.joints {
                    let [a, b] = j.clusters;
                    joints.insert([a.min(b), a.max(b)], j.position);
                }
            }
            contacts.push(joints);
            pitches.push(pitch);
            poses.push(
                tracker
                    .step(&points, &labels, pitch)
                    .map_err(|e| motion_error(&path, e))?,
            );
            stems.push(stem);
        }
        let rest = skeleton.as_ref().map_or(0, |s| s.1);
        let first = skeleton.map(|s| s.0);
        let mut motion = Motion {
            stems,
            poses,
            skeleton: first.clone(),
            rest,
            contacts,
            pitches,
            first,
            name: dir.to_path_buf(),
        };
        let poses = motion.relative_to_rest();
        if let Some(s) = &mut motion.skeleton {
            s.fit(&poses[rest..], &motion.contacts[rest..]);
        }
        Ok(motion)
    }

    /// The same motion with the skeleton's joints where the rest frame's stick model has
    /// them, not fitted to every frame: what the fit is measured against.
    pub fn first_frame_joints(mut self) -> Motion {
        self.skeleton = self.first.clone();
        self
    }

    /// `poses.csv`: `frame,stem,id,qw,qx,qy,qz,tx,ty,tz,residual`, a row per part per frame
    /// it has a pose in.
    pub fn poses_csv(&self) -> String {
        let mut out = String::from("frame,stem,id,qw,qx,qy,qz,tx,ty,tz,residual\n");
        for (t, (stem, poses)) in self.stems.iter().zip(&self.poses).enumerate() {
            for p in poses {
                let [w, x, y, z] = quaternion(&p.motion.rotation);
                let [tx, ty, tz] = p.motion.translation;
                let _ = writeln!(
                    out,
                    "{t},{stem},{},{w:.9},{x:.9},{y:.9},{z:.9},{tx:.9},{ty:.9},{tz:.9},{:.6}",
                    p.id, p.residual
                );
            }
        }
        out
    }

    /// Each frame's poses held: a part absent from a frame keeps its last pose.
    fn held(&self) -> Vec<BTreeMap<u32, Rigid>> {
        let mut held: BTreeMap<u32, Rigid> = BTreeMap::new();
        self.poses
            .iter()
            .map(|poses| {
                for p in poses {
                    held.insert(p.id, p.motion);
                }
                held.clone()
            })
            .collect()
    }

    /// The skeleton, or why there is none.
    pub fn skeleton(&self) -> Result<&Skeleton, Error> {
        self.skeleton.as_ref().ok_or_else(|| {
            Error::content(
                &self.name,
                "no frame has two parts: there is no joint to animate",
            )
        })
    }

    /// Each frame's poses relative to the skeleton's rest frame (a part's pose there undone), a
    /// part absent from a frame holding its last pose.
    pub fn relative_to_rest(&self) -> Vec<BTreeMap<u32, Rigid>> {
        let held = self.held();
        let rest = held[self.rest].clone();
        held.iter()
            .map(|frame| {
                frame
                    .iter()
                    .map(|(id, m)| {
                        let at_rest = rest.get(id).copied().unwrap_or(Rigid::IDENTITY);
                        (*id, at_rest.inverse().then(m))
                    })
                    .collect()
            })
            .collect()
    }

    /// `joint_angles.csv`: `frame,stem,parent,child,degrees`, a row per joint per frame from
    /// the skeleton's rest frame on.
    pub fn angles_csv(&self) -> Result<String, Error> {
        let skeleton = self.skeleton()?;
        let mut out = String::from("frame,stem,parent,child,degrees\n");
        let joints = &skeleton.joints;
        for (t, angles) in self.angles(skeleton) {
            for (j, degrees) in joints.iter().skip(1).zip(angles) {
                let parent = joints[j.parent.unwrap_or(0)].id;
                let stem = &self.stems[t];
                let _ = writeln!(out, "{t},{stem},{parent},{},{degrees:.4}", j.id);
            }
        }
        Ok(out)
    }

    /// Per frame from the skeleton's rest frame on, its index and the angle in degrees at
    /// each joint but the root's ([`Skeleton::angles`]).
    fn angles(&self, skeleton: &Skeleton) -> Vec<(usize, Vec<f64>)> {
        let poses = self.relative_to_rest();
        let frames = poses.iter().enumerate().skip(self.rest);
        frames
            .map(|(t, poses)| (t, skeleton.angles(poses)))
            .collect()
    }

    /// Per part with a parent in the skeleton, its joint's angle in degrees in every frame:
    /// `None` before the skeleton's rest frame and where the part has no pose (the angle is
    /// not held). Empty for a run with no skeleton.
    pub fn joint_angles(&self) -> BTreeMap<u32, Vec<Option<f64>>> {
        let Some(skeleton) = &self.skeleton else {
            return BTreeMap::new();
        };
        let children = &skeleton.joints[1..];
        let mut out: BTreeMap<u32, Vec<Option<f64>>> = children
            .iter()
            .map(|j| (j.id, vec![None; self.stems.len()]))
            .collect();
        for (t, angles) in self.angles(skeleton) {
            let posed: BTreeSet<u32> = self.poses[t].iter().map(|p| p.id).collect();
            for (j, degrees) in children.iter().zip(angles) {
                if let Some(track) = out.get_mut(&j.id).filter(|_| posed.contains(&j.id)) {
                    track[t] = Some(degrees);
                }
            }
        }
        out
    }

    /// [`Motion::joint_angles`] keyed by each joint's (parent, child) ids.
    pub fn joint_angles_by_pair(&self) -> BTreeMap<(u32, u32), Vec<Option<f64>>> {
        let Some(skeleton) = &self.skeleton else {
            return BTreeMap::new();
        };
        let joints = &skeleton.joints;
        let mut by_part = self.joint_angles();
        joints
            .iter()
            .skip(1)
            .filter_map(|j| {
                let parent = joints[j.parent.unwrap_or(0)].id;
                Some(((parent, j.id), by_part.remove(&j.id)?))
            })
            .collect()
    }

    /// Per frame, the skeleton's bones as segments (each node's joint from its parent's, and
    /// each leaf's end) where the BVH's forward kinematics puts them: the root where its pose
    /// carries it, every other node its rest offset from its parent's node turned by the
    /// parent's rotation. Empty before the skeleton's first frame, and for a run with no
    /// skeleton.
    pub fn bones(&self) -> Vec<Vec<[[f64; 3]; 2]>> {
        let Some(skeleton) = &self.skeleton else {
            return vec![Vec::new(); self.stems.len()];
        };
        let joints = &skeleton.joints;
        let poses = self.relative_to_rest();
        self.joint_positions()
            .iter()
            .zip(&poses)
            .map(|(at, frame)| {
                let mut bones = Vec::new();
                if at.is_empty() {
                    return bones;
                }
                let pose = |id: u32| frame.get(&id).copied().unwrap_or(Rigid::IDENTITY);
                for (i, j) in joints.iter().enumerate() {
                    if let Some(p) = j.parent {
                        bones.push([at[p], at[i]]);
                    }
                    if joints.iter().all(|c| c.parent != Some(i)) {
                        let end = pose(j.id).turn(sub(j.end, j.position));
                        bones.push([at[i], add(at[i], end)]);
                    }
                }
                bones
            })
            .collect()
    }

    /// Per frame, where the BVH's forward kinematics puts each node of the skeleton (in
    /// [`Skeleton::joints`] order): the root where its pose carries it, every other node its
    /// rest offset from its parent's node turned by the parent's rotation. Empty before the
    /// skeleton's first frame, and for a run with no skeleton.
    pub fn joint_positions(&self) -> Vec<Vec<[f64; 3]>> {
        let Some(skeleton) = &self.skeleton else {
            return vec![Vec::new(); self.stems.len()];
        };
        let joints = &skeleton.joints;
        self.relative_to_rest()
            .iter()
            .enumerate()
            .map(|(t, frame)| {
                if t < self.rest {
                    return Vec::new();
                }
                let pose = |id: u32| frame.get(&id).copied().unwrap_or(Rigid::IDENTITY);
                // Parents come before their children.
                let mut at: Vec<[f64; 3]> = Vec::with_capacity(joints.len());
                for j in joints {
                    at.push(match j.parent {
                        None => pose(j.id).apply(j.position),
                        Some(p) => {
                            let parent = &joints[p];
                            add(
                                at[p],
                                pose(parent.id).turn(sub(j.position, parent.position)),
                            )
                        }
                    });
                }
                at
            })
            .collect()
    }

    /// Draws `angles_csv`'s angles over the frames to a PNG at `path`, a line per joint
    /// (`parent-child`).
    pub fn plot_angles(&self, path: &Path) -> Result<(), Error> {
        let skeleton = self.skeleton()?;
        let poses = self.relative_to_rest();
        let joints = &skeleton.joints;
        let mut series: Vec<(String, Vec<Option<f64>>)> = joints
            .iter()
            .skip(1)
            .map(|j| {
                (
                    format!("{}-{}", joints[j.parent.unwrap_or(0)].id, j.id),
                    Vec::new(),
                )
            })
            .collect();
        for (t, frame) in poses.iter().enumerate() {
            let angles = skeleton.angles(frame);
            for (line, angle) in series.iter_mut().zip(angles) {
                line.1.push((t >= self.rest).then_some(angle));
            }
        }
        crate::report::plot_angles(&series, path).map_err(|e| Error::content(path, e.to_string()))
    }

    /// The BVH text, from the skeleton's rest frame on, `fps` frames per second.
    pub fn bvh(&self, fps: f64) -> Result<String, Error> {
        let skeleton = self.skeleton()?;
        let poses = self.relative_to_rest();
        Ok(protseg_motion::bvh::write(
            skeleton,
            &poses[self.rest..],
            1.0 / fps,
        ))
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// The frame rate a fixture folder's (or a manifest's) `frame_rate` says.
pub fn frame_rate(input: &Path) -> Option<f64> {
    let root = if input.file_name().is_some_and(|n| n == "manifest.json") {
        input.parent()?.to_path_buf()
    } else {
        input.to_path_buf()
    };
    if !root.join("manifest.json").is_file() {
        return None;
    }
    FixtureDir::open(&root)
        .ok()?
        .manifest
        .frame_rate
        .filter(|f| f.is_finite() && *f > 0.0)
}

/// Writes `text` to `path` (refused when it exists, unless `force`; `flag` names it).
pub fn write_text(path: &Path, text: &str, force: bool, flag: &str) -> Result<(), Error> {
    protseg_run::target::file(path, force, flag)?;
    write_atomic(path, text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A torso block with an arm along x: two parts, one joint.
    fn body(turn: f64) -> (Vec<[f64; 3]>, Vec<i32>) {
        let (c, s) = (turn.cos(), turn.sin());
        let mut points = Vec::new();
        let mut labels = Vec::new();
        for x in 0..8 {
            for y in 0..4 {
                for z in 0..4 {
                    points.push([f64::from(x), f64::from(y), f64::from(z)]);
                    labels.push(0);
                }
            }
        }
        for x in 1..9 {
            for y in 0..2 {
                for z in 0..2 {
                    // Turned about the joint at (8, 1.5, 1.5) in the x-y plane.
                    let (dx, dy) = (f64::from(x) - 0.5, f64::from(y) - 0.5);
                    points.push([
                        8.0 + c * dx - s * dy,
                        1.5 + s * dx + c * dy,
                        f64::from(z) + 1.0,
                    ]);
                    labels.push(1);
                }
            }
        }
        (points, labels)
    }

    fn frames(
        labelled: Vec<(Vec<[f64; 3]>, Vec<i32>)>,
    ) -> impl Iterator<Item = Result<Labelled, Error>> {
        labelled
            .into_iter()
            .enumerate()
            .map(|(t, (p, l))| Ok((format!("{t:04}"), PathBuf::from("x"), p, l)))
    }

    #[test]
    fn failed_frames_and_a_lost_part_leave_valid_files() {
        let (p0, l0) = body(0.0);
        let failed = vec![-1; p0.len()];
        let (p2, mut l2) = body(0.3);
        // The first frame failed; in the third the arm is lost.
        let lost: Vec<i32> = l2.iter().map(|&l| if l == 1 { -1 } else { l }).collect();
        let motion = Motion::from_frames(
            frames(vec![
                (p0.clone(), failed),
                (p0.clone(), l0.clone()),
                (p2.clone(), lost),
                (p2.clone(), std::mem::take(&mut l2)),
            ]),
            Path::new("run"),
        )
        .unwrap();
        assert_eq!(motion.rest, 1);
        assert_eq!(motion.poses[0].len(), 0);
        assert_eq!(motion.poses[2].len(), 1);
        // The BVH and the angles start at the skeleton's first frame; the lost arm keeps its
        // last pose, then comes back turned.
        let bvh = motion.bvh(25.0).unwrap();
        assert!(bvh.contains("Frames: 3\n"), "{bvh}");
        let angles: Vec<f64> = motion
            .angles_csv()
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.rsplit(',').next().unwrap().parse().unwrap())
            .collect();
        assert_eq!(angles.len(), 3);
        assert!((angles[0] - angles[1]).abs() < 1e-9);
        assert!(
            ((angles[2] - angles[0]).abs() - 0.3f64.to_degrees()).abs() < 3.0,
            "{angles:?}"
        );
        // The header, then no part, two, the torso alone, two.
        assert_eq!(motion.poses_csv().lines().count(), 1 + 2 + 1 + 2);
    }

    #[test]
    fn a_run_with_no_two_parts_has_poses_but_no_skeleton() {
        let (p0, _) = body(0.0);
        let one = vec![0; p0.len()];
        let motion = Motion::from_frames(frames(vec![(p0, one)]), Path::new("run")).unwrap();
        assert_eq!(motion.poses_csv().lines().count(), 2);
        let e = motion.bvh(25.0).err().unwrap();
        assert!(e.to_string().contains("no joint to animate"), "{e}");
    }
}
