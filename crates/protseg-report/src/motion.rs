//! `protseg export --poses / --angles / --bvh`: a finished run's motion (each part's pose per
//! frame, the angle at each joint, the skeleton animated), from its frames and labels through
//! [`protseg_motion`].
//!
//! The skeleton is that of the first frame with two parts or more; frames before it, and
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

/// A run's motion, frame by frame.
pub struct Motion {
    /// Each frame's stem.
    pub stems: Vec<String>,
    /// Each frame's part poses, ascending id.
    pub poses: Vec<Vec<PartPose>>,
    /// The joint tree of the first frame with two parts or more.
    pub skeleton: Skeleton,
    /// The index of that frame.
    pub rest: usize,
    /// Frames per second of the input, when its manifest says.
    pub frame_rate: Option<f64>,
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
        let mut motion = Motion::from_frames(frames, dir)?;
        motion.frame_rate = frame_rate(&run.input);
        Ok(motion)
    }

    /// The motion of labelled frames: (stem, the path errors name, points, labels); `dir`
    /// names the whole when no frame has two parts.
    pub fn from_frames(
        frames: impl Iterator<Item = Result<(String, PathBuf, Vec<[f64; 3]>, Vec<i32>), Error>>,
        dir: &Path,
    ) -> Result<Motion, Error> {
        let mut tracker = PoseTracker::new();
        let (mut stems, mut poses) = (Vec::new(), Vec::new());
        let mut skeleton = None;
        for (t, frame) in frames.enumerate() {
            let (stem, path, points, labels) = frame?;
            let parts: BTreeSet<i32> = labels.iter().copied().filter(|&l| l >= 0).collect();
            let pitch = if points.len() >= 2 {
                protseg_model::pitch(&points).map_err(|e| Error::content(&path, e.to_string()))?
            } else {
                1.0
            };
            if skeleton.is_none() && parts.len() >= 2 {
                let model = protseg_model::Model::recover(&points, &labels, pitch)
                    .map_err(|e| Error::content(&path, e.to_string()))?;
                skeleton = Some((Skeleton::of(&model).map_err(|e| motion_error(&path, e))?, t));
            }
            poses.push(
                tracker
                    .step(&points, &labels, pitch)
                    .map_err(|e| motion_error(&path, e))?,
            );
            stems.push(stem);
        }
        let Some((skeleton, rest)) = skeleton else {
            return Err(Error::content(
                dir,
                "no frame has two parts: there is no joint to animate",
            ));
        };
        Ok(Motion {
            stems,
            poses,
            skeleton,
            rest,
            frame_rate: None,
        })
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

    /// The poses relative to the skeleton's rest frame (a part's pose there undone).
    fn relative_to_rest(&self) -> Vec<BTreeMap<u32, Rigid>> {
        let held = self.held();
        let rest = held[self.rest].clone();
        held.iter()
            .map(|frame| {
                frame
                    .iter()
                    .map(|(id, m)| {
                        let at_rest = rest.get(id).copied().unwrap_or(Rigid::IDENTITY);
                        (*id, after_inverse(*m, at_rest))
                    })
                    .collect()
            })
            .collect()
    }

    /// `joint_angles.csv`: `frame,stem,parent,child,degrees`, a row per joint per frame from
    /// the skeleton's rest frame on.
    pub fn angles_csv(&self) -> String {
        let mut out = String::from("frame,stem,parent,child,degrees\n");
        let poses = self.relative_to_rest();
        let joints = &self.skeleton.joints;
        let frames = self.stems.iter().zip(&poses).enumerate().skip(self.rest);
        for (t, (stem, poses)) in frames {
            for (j, degrees) in joints.iter().skip(1).zip(self.skeleton.angles(poses)) {
                let parent = joints[j.parent.unwrap_or(0)].id;
                let _ = writeln!(out, "{t},{stem},{parent},{},{degrees:.4}", j.id);
            }
        }
        out
    }

    /// The BVH text, from the skeleton's rest frame on, `fps` frames per second.
    pub fn bvh(&self, fps: f64) -> String {
        let poses = self.relative_to_rest();
        protseg_motion::bvh::write(&self.skeleton, &poses[self.rest..], 1.0 / fps)
    }
}

/// `m` after undoing `first`: `m ∘ first⁻¹`.
fn after_inverse(m: Rigid, first: Rigid) -> Rigid {
    let r = first.rotation;
    let rt = [0, 1, 2].map(|i| [0, 1, 2].map(|j| r[j][i]));
    let back = [0, 1, 2].map(|i| -(0..3).map(|k| rt[i][k] * first.translation[k]).sum::<f64>());
    let inverse = Rigid {
        rotation: rt,
        translation: back,
    };
    let a = inverse.rotation;
    let b = m.rotation;
    Rigid {
        rotation: [0, 1, 2].map(|i| [0, 1, 2].map(|j| (0..3).map(|k| b[i][k] * a[k][j]).sum())),
        translation: m.apply(inverse.translation),
    }
}

/// The frame rate a fixture folder's (or a manifest's) `frame_rate` says.
fn frame_rate(input: &Path) -> Option<f64> {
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
