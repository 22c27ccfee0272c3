//! Each part's rigid pose per frame.
//!
//! A part's pose in frame `t` is the rigid motion that maps its voxels in the frame where it
//! was first seen onto its voxels in frame `t`: trimmed ICP of those first voxels (a sample of
//! at most [`ICP_POINTS`]) onto the part's voxels now, started from the better of its last pose
//! and that pose shifted so that the first voxels' mean lands on the part's mean now (a part
//! that moved far between frames), and replaced by a fit started from the part's principal
//! axes turned onto the frame's (by at most [`MAX_TURN`]) when that is [`CLEARLY`] better. Fitted to the first voxels directly rather than composed
//! frame to frame, so that errors do not add up along the sequence
//! (docs/experiments/2026-12-23-motion.md). The residual is the root mean square distance of
//! the kept pairs, in voxel pitches.

use crate::{Error, Rigid};
use protseg_carry::rigid::{ICP_POINTS, icp_steps};
use protseg_graph::NearestIndex;
use std::collections::BTreeMap;

/// Parts of fewer voxels get no pose (three points fix a rigid motion; a few more keep the
/// fit from spinning about a line).
pub const MIN_VOXELS: usize = 4;

/// ICP steps at most per fit (fewer once settled): a part's fit starts from its pose in the
/// last frame, which a fast limb leaves tens of degrees behind.
pub const STEPS: usize = 60;

/// One part's pose in one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PartPose {
    /// The part's id.
    pub id: u32,
    /// First frame's voxels -> this frame's.
    pub motion: Rigid,
    /// Root mean square distance of the fit's kept pairs, in voxel pitches (0 in the frame
    /// where the part was first seen).
    pub residual: f64,
}

/// A part as first seen: the sample fitted every frame, and its last pose.
#[derive(Debug, Clone)]
struct Tracked {
    reference: Vec<[f64; 3]>,
    mean: [f64; 3],
    last: Rigid,
}

/// Poses frame after frame ([`PoseTracker::step`]).
#[derive(Debug, Clone, Default)]
pub struct PoseTracker {
    parts: BTreeMap<u32, Tracked>,
}

fn mean(points: &[[f64; 3]]) -> [f64; 3] {
    let n = points.len().max(1) as f64;
    let sum = points
        .iter()
        .fold([0.0; 3], |s, p| [s[0] + p[0], s[1] + p[1], s[2] + p[2]]);
    sum.map(|c| c / n)
}

impl PoseTracker {
    /// A tracker that has seen no frame.
    pub fn new() -> Self {
        PoseTracker::default()
    }

    /// The poses of the parts labelled in this frame (`-1`: no part), whose voxel pitch is
    /// `pitch`, in ascending id. A part seen for the first time has the identity; a part
    /// absent from the frame has no pose in it, and is fitted from its last pose when it
    /// comes back.
    pub fn step(
        &mut self,
        points: &[[f64; 3]],
        labels: &[i32],
        pitch: f64,
    ) -> Result<Vec<PartPose>, Error> {
        protseg_model::Model::check(points, labels, pitch)?;
        let mut members: BTreeMap<u32, Vec<[f64; 3]>> = BTreeMap::new();
        for (p, &l) in points.iter().zip(labels) {
            if let Ok(l) = u32::try_from(l) {
                members.entry(l).or_default().push(*p);
            }
        }
        let mut out = Vec::with_capacity(members.len());
        for (id, voxels) in members {
            if voxels.len() < MIN_VOXELS {
                continue;
            }
            let Some(part) = self.parts.get_mut(&id) else {
                let stride = voxels.len().div_ceil(ICP_POINTS).max(1);
                let reference: Vec<[f64; 3]> = voxels.iter().step_by(stride).copied().collect();
                let tracked = Tracked {
                    mean: mean(&reference),
                    reference,
                    last: Rigid::IDENTITY,
                };
                self.parts.insert(id, tracked);
                out.push(PartPose {
                    id,
                    motion: Rigid::IDENTITY,
                    residual: 0.0,
                });
                continue;
            };
            let index = NearestIndex::new(&voxels, 1)?;
            let at = part.last.apply(part.mean);
            let now = mean(&voxels);
            let mut shifted = part.last;
            for a in 0..3 {
                shifted.translation[a] += now[a] - at[a];
            }
            let fit =
                |start: Rigid| icp_steps(&part.reference, &index, &voxels, start, STEPS, pitch);
            let better = |a: (Rigid, f64), b: (Rigid, f64)| if b.1 < a.1 { b } else { a };
            let mut best = better(fit(part.last), fit(shifted));
            if best.1 > 0.0 {
                // Perhaps left behind (a fast limb, a fit that crept to a halt): restart from
                // the principal axes, but keep that only for a clearly better fit, as a part
                // symmetric about an axis fits as well turned half round it.
                let moved: Vec<[f64; 3]> =
                    part.reference.iter().map(|p| part.last.apply(*p)).collect();
                let mut turned = (best.0, f64::INFINITY);
                let turns = axis_turns(&moved, &voxels).into_iter();
                for turn in turns.filter(|t| turn_degrees(&t.rotation) <= MAX_TURN) {
                    turned = better(turned, fit(part.last.then(&turn)));
                }
                if turned.1 < CLEARLY * best.1 {
                    best = turned;
                }
            }
            let (motion, squared) = best;
            part.last = motion;
            out.push(PartPose {
                id,
                motion,
                residual: squared.max(0.0).sqrt() / pitch,
            });
        }
        Ok(out)
    }
}

/// A fit from the principal axes replaces the fit from the last pose only when its mean
/// squared residual is below this share of it.
pub const CLEARLY: f64 = 0.5;

/// The principal axes turned onto the frame's are a start only when that turns the part by
/// at most this many degrees from its last pose: between two frames a limb swings, it does not
/// flip end for end (a part symmetric about an axis fits as well turned half round it).
pub const MAX_TURN: f64 = 90.0;

/// The angle of a rotation, in degrees.
fn turn_degrees(r: &[[f64; 3]; 3]) -> f64 {
    (((r[0][0] + r[1][1] + r[2][2]) - 1.0) / 2.0)
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

/// The principal axes of `points`, as the columns of a matrix, and their mean.
fn axes(points: &[[f64; 3]]) -> (nalgebra::Matrix3<f64>, nalgebra::Vector3<f64>) {
    let m = nalgebra::Vector3::from(mean(points));
    let mut spread = nalgebra::Matrix3::zeros();
    for p in points {
        let d = nalgebra::Vector3::from(*p) - m;
        spread += d * d.transpose();
    }
    let e = spread.symmetric_eigen();
    let mut order = [0, 1, 2];
    order.sort_by(|&a, &b| e.eigenvalues[b].total_cmp(&e.eigenvalues[a]));
    let columns = order.map(|i| e.eigenvectors.column(i).into_owned());
    (nalgebra::Matrix3::from_columns(&columns), m)
}

/// The four rigid motions that turn the principal axes of `from` onto those of `to` (each
/// axis either way, the turn proper) and its mean onto theirs: starts for a fit the last
/// pose left too far behind.
fn axis_turns(from: &[[f64; 3]], to: &[[f64; 3]]) -> Vec<Rigid> {
    let (a, ma) = axes(from);
    let (b, mb) = axes(to);
    [[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]]
        .into_iter()
        .map(|[s0, s1]| {
            let mut flip = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(s0, s1, 1.0));
            if (b * flip * a.transpose()).determinant() < 0.0 {
                flip[(2, 2)] = -1.0;
            }
            let r = b * flip * a.transpose();
            let t = mb - r * ma;
            Rigid {
                rotation: [0, 1, 2].map(|i| [r[(i, 0)], r[(i, 1)], r[(i, 2)]]),
                translation: [t[0], t[1], t[2]],
            }
        })
        .collect()
}

/// A rotation as a unit quaternion `[w, x, y, z]` with `w >= 0`.
pub fn quaternion(rotation: &[[f64; 3]; 3]) -> [f64; 4] {
    let m = nalgebra::Matrix3::from_fn(|r, c| rotation[r][c]);
    let q = nalgebra::UnitQuaternion::from_matrix(&m);
    let (w, v) = (q.w, q.imag());
    let s = if w < 0.0 { -1.0 } else { 1.0 };
    [s * w, s * v[0], s * v[1], s * v[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An L-shaped limb of voxels (no symmetry a fit could slip along).
    fn block() -> Vec<[f64; 3]> {
        let mut points = Vec::new();
        for x in 0..20 {
            for y in 0..4 {
                for z in 0..3 {
                    points.push([f64::from(x), f64::from(y), f64::from(z)]);
                }
            }
        }
        for y in 4..12 {
            for x in 0..3 {
                for z in 0..3 {
                    points.push([f64::from(x), f64::from(y), f64::from(z)]);
                }
            }
        }
        points
    }

    fn turned(points: &[[f64; 3]], angle: f64, shift: [f64; 3]) -> (Vec<[f64; 3]>, Rigid) {
        let (c, s) = (angle.cos(), angle.sin());
        let motion = Rigid {
            rotation: [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
            translation: shift,
        };
        (points.iter().map(|p| motion.apply(*p)).collect(), motion)
    }

    #[test]
    fn a_part_turned_and_moved_far_is_given_its_motion() {
        let first = block();
        let mut tracker = PoseTracker::new();
        let labels = vec![3; first.len()];
        let start = tracker.step(&first, &labels, 1.0).unwrap();
        assert_eq!(start.len(), 1);
        assert_eq!(start[0].motion, Rigid::IDENTITY);
        // Moved by more than the part's own length between frames, and turned.
        let (second, truth) = turned(&first, 0.3, [20.0, -5.0, 1.0]);
        let poses = tracker.step(&second, &labels, 1.0).unwrap();
        let got = poses[0].motion;
        for p in &first {
            let (a, b) = (got.apply(*p), truth.apply(*p));
            let d = protseg_graph::distance2(&a, &b).sqrt();
            assert!(d < 1e-6, "{p:?}: {a:?} against {b:?}");
        }
        assert!(poses[0].residual < 1e-6);
    }

    #[test]
    fn an_absent_part_has_no_pose_and_is_fitted_again_when_it_comes_back() {
        let first = block();
        let mut tracker = PoseTracker::new();
        tracker.step(&first, &vec![0; first.len()], 1.0).unwrap();
        assert!(
            tracker
                .step(&first, &vec![-1; first.len()], 1.0)
                .unwrap()
                .is_empty()
        );
        let (back, truth) = turned(&first, -0.2, [1.0, 2.0, 0.0]);
        let poses = tracker.step(&back, &vec![0; back.len()], 1.0).unwrap();
        let q = quaternion(&poses[0].motion.rotation);
        let t = quaternion(&truth.rotation);
        for a in 0..4 {
            assert!((q[a] - t[a]).abs() < 1e-6, "{q:?} against {t:?}");
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        let mut tracker = PoseTracker::new();
        assert!(matches!(
            tracker.step(&[[0.0; 3]], &[0, 1], 1.0),
            Err(Error::Model(protseg_model::Error::Mismatch { .. }))
        ));
        assert!(matches!(
            tracker.step(&[], &[], 0.0),
            Err(Error::Model(protseg_model::Error::BadPitch(_)))
        ));
        let nan = vec![[f64::NAN, 0.0, 0.0]; 5];
        let mut tracker = PoseTracker::new();
        tracker.step(&block()[..5], &[0; 5], 1.0).unwrap();
        assert!(tracker.step(&nan, &[0; 5], 1.0).is_err());
    }

    #[test]
    fn quaternions_have_a_non_negative_w() {
        let half_turn = [[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]];
        let q = quaternion(&half_turn);
        assert!(q[0] >= 0.0);
        assert!((q[3].abs() - 1.0).abs() < 1e-12);
    }
}
