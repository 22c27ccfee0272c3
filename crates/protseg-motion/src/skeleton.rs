//! The joint tree of a segmented body and the angle at each joint.
//!
//! The skeleton is the first frame's stick model ([`Model`]): its joints (the broadest contacts
//! between parts that make no cycle) form a forest; the skeleton is the tree of it that holds
//! the root, the part with the most joints (the torso: the part the others join; ties go to
//! the larger part, then the smaller id). Each node is a part: the root sits at its ellipsoid's
//! centre, every other part at its joint with its parent, and ends where its stick ends
//! farthest from that joint. Parts in another tree of the forest, or born after the first
//! frame, are left out ([`Skeleton::left_out`]). [`Skeleton::fit`] then moves the joints to
//! where they best fit every frame's contacts.
//!
//! The angle at a joint is the angle between the parent's stick, pointing towards the joint,
//! and the child's, pointing away from it, each turned by its part's pose: 0 degrees when the
//! child continues the parent in a straight line, 90 when it stands square to it.

use crate::{Error, Rigid};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use protseg_model::Model;
use std::collections::{BTreeMap, VecDeque};
use std::ops::AddAssign;

type V3 = [f64; 3];

/// How strongly [`Skeleton::fit`] holds each bone to its first frame's offset, against one
/// frame's contact: weak, so that the frames decide wherever they see the joint.
const PULL: f64 = 0.01;

/// A node of the skeleton: one part.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// The part's id.
    pub id: u32,
    /// The parent's index in [`Skeleton::joints`] (`None` at the root).
    pub parent: Option<usize>,
    /// Where the part meets its parent (the root: its centre), in the first frame.
    pub position: V3,
    /// Where the part's stick ends farthest from `position`, in the first frame.
    pub end: V3,
    /// The part's stick, unit, pointing away from its end nearer `position`.
    pub axis: V3,
    /// The parent's stick, unit, pointing towards `position` (zero at the root).
    pub parent_axis: V3,
}

/// A tree of parts, root first, each parent before its children.
#[derive(Debug, Clone, PartialEq)]
pub struct Skeleton {
    /// The nodes, `joints[0]` the root.
    pub joints: Vec<Joint>,
    /// Parts of the model not in the tree.
    pub left_out: Vec<u32>,
}

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn unit(v: V3) -> V3 {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if n > 0.0 { v.map(|c| c / n) } else { [0.0; 3] }
}

/// The stick's two ends, nearer `to` first.
fn ends_from(stick: &[V3; 2], to: V3) -> (V3, V3) {
    let d = |p: &V3| protseg_graph::distance2(p, &to);
    if d(&stick[0]) <= d(&stick[1]) {
        (stick[0], stick[1])
    } else {
        (stick[1], stick[0])
    }
}

impl Skeleton {
    /// The skeleton of a frame's stick model.
    ///
    /// Errors: a model with no part.
    pub fn of(model: &Model) -> Result<Skeleton, Error> {
        let mut degree: BTreeMap<u32, usize> = BTreeMap::new();
        for j in &model.joints {
            for c in j.clusters {
                *degree.entry(c).or_insert(0) += 1;
            }
        }
        let root = model
            .parts
            .iter()
            .max_by(|a, b| {
                let (da, db) = (degree.get(&a.id), degree.get(&b.id));
                da.cmp(&db)
                    .then(a.voxels.cmp(&b.voxels))
                    .then(b.id.cmp(&a.id))
            })
            .ok_or_else(|| {
                Error::NoSkeleton("the frame has no part to build a skeleton from".into())
            })?;
        let part_of = |id: u32| model.parts.iter().find(|p| p.id == id);
        let (_, root_far) = ends_from(&root.stick, root.stick[0]);
        let mut joints = vec![Joint {
            id: root.id,
            parent: None,
            position: root.ellipsoid.centre,
            end: root_far,
            axis: unit(sub(root.stick[1], root.stick[0])),
            parent_axis: [0.0; 3],
        }];
        let mut queue = VecDeque::from([0usize]);
        while let Some(at) = queue.pop_front() {
            let parent_id = joints[at].id;
            let Some(parent) = part_of(parent_id) else {
                continue;
            };
            let mut children: Vec<(u32, V3)> = model
                .joints
                .iter()
                .filter_map(|j| match j.clusters {
                    [a, b] if a == parent_id => Some((b, j.position)),
                    [a, b] if b == parent_id => Some((a, j.position)),
                    _ => None,
                })
                .filter(|(c, _)| joints.iter().all(|n| n.id != *c))
                .collect();
            children.sort_by_key(|c| c.0);
            for (child_id, position) in children {
                let Some(child) = part_of(child_id) else {
                    continue;
                };
                let (near, far) = ends_from(&child.stick, position);
                let (near_p, far_p) = ends_from(&parent.stick, position);
                joints.push(Joint {
                    id: child_id,
                    parent: Some(at),
                    position,
                    end: far,
                    axis: unit(sub(far, near)),
                    parent_axis: unit(sub(near_p, far_p)),
                });
                queue.push_back(joints.len() - 1);
            }
        }
        let left_out = model
            .parts
            .iter()
            .map(|p| p.id)
            .filter(|id| joints.iter().all(|n| n.id != *id))
            .collect();
        Ok(Skeleton { joints, left_out })
    }

    /// The ids of node `i`'s part and its parent's, smaller first: how a frame's contacts are
    /// keyed (the root's own id twice).
    pub fn pair(&self, i: usize) -> [u32; 2] {
        let j = &self.joints[i];
        let parent = self.joints[j.parent.unwrap_or(i)].id;
        [parent.min(j.id), parent.max(j.id)]
    }

    /// Moves the joints to where they fit every frame, not the first alone: the root's
    /// position and each node's offset from its parent (the bones, rigid as a BVH's are) that
    /// bring the forward kinematics closest to each frame's contact between the two parts
    /// (`contacts[t]`, keyed by the pair's ids, smaller first), the parts moved by
    /// `frames[t]` (each part's pose from the skeleton's frame; a part with none keeps its
    /// first orientation). The root is held near its centre, and every offset is pulled
    /// weakly towards the first frame's (what a joint no frame sees keeps). Frames of
    /// `frames` and `contacts` pair up; the longer's tail is ignored.
    ///
    /// Forward kinematics puts node `i` at `P_root(x_root) + sum over the chain of
    /// R_parent d_k`, linear in the unknowns: one linear least-squares solve finds them
    /// (docs/experiments/2026-12-23-fitted-joints.md: reweighting it robustly did not help).
    pub fn fit(&mut self, frames: &[BTreeMap<u32, Rigid>], contacts: &[BTreeMap<[u32; 2], V3>]) {
        let n = self.joints.len();
        let identity = Matrix3::identity();
        let v = |p: V3| Vector3::new(p[0], p[1], p[2]);
        let rotation = |frame: &BTreeMap<u32, Rigid>, id: u32| {
            let r = frame.get(&id).copied().unwrap_or(Rigid::IDENTITY).rotation;
            Matrix3::from_fn(|i, j| r[i][j])
        };
        let rest_offset = |i: usize| match self.joints[i].parent {
            None => v(self.joints[i].position),
            Some(p) => v(sub(self.joints[i].position, self.joints[p].position)),
        };
        // The normal equations of the terms `sum_k blocks_k z_k = b`, each weighted.
        let mut normal = DMatrix::<f64>::zeros(3 * n, 3 * n);
        let mut rhs = DVector::<f64>::zeros(3 * n);
        let mut add = |blocks: &[(usize, Matrix3<f64>)], b: Vector3<f64>, weight: f64| {
            for (k, a) in blocks {
                rhs.fixed_rows_mut::<3>(3 * k)
                    .add_assign(a.transpose() * b * weight);
                for (l, c) in blocks {
                    normal
                        .fixed_view_mut::<3, 3>(3 * k, 3 * l)
                        .add_assign(a.transpose() * c * weight);
                }
            }
        };
        let count = frames.len().min(contacts.len()).max(1) as f64;
        add(&[(0, identity)], rest_offset(0), count);
        for i in 1..n {
            add(&[(i, identity)], rest_offset(i), count * PULL);
        }
        for (frame, seen) in frames.iter().zip(contacts) {
            let root = frame
                .get(&self.joints[0].id)
                .copied()
                .unwrap_or(Rigid::IDENTITY);
            for i in 1..n {
                let Some(c) = seen.get(&self.pair(i)) else {
                    continue;
                };
                // The root's rotation on its position, each bone's parent's on the bone.
                let mut blocks = vec![(0, rotation(frame, self.joints[0].id))];
                let mut at = i;
                while let Some(p) = self.joints[at].parent {
                    blocks.push((at, rotation(frame, self.joints[p].id)));
                    at = p;
                }
                add(&blocks, v(sub(*c, root.translation)), 1.0);
            }
        }
        // The priors make the system positive definite; a solve that still fails, or gives a
        // non-finite point, leaves the first frame's joints.
        let Some(z) = normal
            .cholesky()
            .map(|c| c.solve(&rhs))
            .filter(|z| z.iter().all(|x| x.is_finite()))
        else {
            return;
        };
        for i in 0..n {
            let d = [z[3 * i], z[3 * i + 1], z[3 * i + 2]];
            self.joints[i].position = match self.joints[i].parent {
                None => d,
                Some(p) => {
                    let q = self.joints[p].position;
                    [q[0] + d[0], q[1] + d[1], q[2] + d[2]]
                }
            };
        }
    }

    /// The angle in degrees at each joint but the root's (in [`Skeleton::joints`] order, from
    /// index 1), the parts turned by `rotations` (a part with none keeps its first frame's
    /// orientation).
    pub fn angles(&self, rotations: &BTreeMap<u32, Rigid>) -> Vec<f64> {
        let pose = |id: u32| rotations.get(&id).copied().unwrap_or(Rigid::IDENTITY);
        self.joints
            .iter()
            .skip(1)
            .map(|j| {
                let parent = self.joints[j.parent.unwrap_or(0)].id;
                let a = pose(parent).turn(j.parent_axis);
                let b = pose(j.id).turn(j.axis);
                let dot = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]).clamp(-1.0, 1.0);
                dot.acos().to_degrees()
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A torso (a 6 x 3 x 3 block) with two 6-voxel arms, one along x and one along y.
    fn body() -> (Vec<V3>, Vec<i32>) {
        let mut points = Vec::new();
        let mut labels = Vec::new();
        for x in 0..6 {
            for y in 0..3 {
                for z in 0..3 {
                    points.push([f64::from(x), f64::from(y), f64::from(z)]);
                    labels.push(0);
                }
            }
        }
        for x in 6..12 {
            points.push([f64::from(x), 1.0, 1.0]);
            labels.push(4);
        }
        for y in 3..9 {
            points.push([2.0, f64::from(y), 1.0]);
            labels.push(7);
        }
        (points, labels)
    }

    #[test]
    fn the_root_is_the_part_the_others_join_and_each_child_sits_at_its_joint() {
        let (points, labels) = body();
        let model = Model::recover(&points, &labels, 1.0).unwrap();
        let s = Skeleton::of(&model).unwrap();
        let ids: Vec<u32> = s.joints.iter().map(|j| j.id).collect();
        assert_eq!(ids, [0, 4, 7]);
        assert_eq!(s.joints[1].parent, Some(0));
        assert!((s.joints[1].position[0] - 5.5).abs() < 1e-9);
        assert!(s.left_out.is_empty());
        // The arm along x continues the torso's main axis (x): about 0 degrees; the arm along
        // y stands square to it.
        let angles = s.angles(&BTreeMap::new());
        assert!(angles[0] < 1.0, "{angles:?}");
        assert!((angles[1] - 90.0).abs() < 1.0, "{angles:?}");
        // Turn the first arm by 30 degrees about z: its angle follows.
        let (c, sn) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
        let turned = Rigid {
            rotation: [[c, -sn, 0.0], [sn, c, 0.0], [0.0, 0.0, 1.0]],
            translation: [0.0; 3],
        };
        let angles = s.angles(&BTreeMap::from([(4, turned)]));
        assert!((angles[0] - 30.0).abs() < 1.0, "{angles:?}");
    }

    #[test]
    fn fitted_joints_find_the_point_both_parts_turn_about() {
        // A root part and a child turning about the point (4, 0, 0) while the root turns and
        // moves; the first frame's contact is a voxel off, the others are on the point.
        let pivot = [4.0, 0.0, 0.0];
        let mut skeleton = Skeleton {
            joints: vec![
                Joint {
                    id: 1,
                    parent: None,
                    position: [0.0; 3],
                    end: [4.0, 0.0, 0.0],
                    axis: [1.0, 0.0, 0.0],
                    parent_axis: [0.0; 3],
                },
                Joint {
                    id: 2,
                    parent: Some(0),
                    position: [5.0, 0.0, 0.0],
                    end: [9.0, 0.0, 0.0],
                    axis: [1.0, 0.0, 0.0],
                    parent_axis: [1.0, 0.0, 0.0],
                },
            ],
            left_out: Vec::new(),
        };
        let turn = |degrees: f64, about: V3, shift: V3| {
            let (c, s) = (degrees.to_radians().cos(), degrees.to_radians().sin());
            let r = Rigid {
                rotation: [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
                translation: [0.0; 3],
            };
            // About `about`, then shifted.
            let back = Rigid::shift(about.map(|x| -x));
            let there = Rigid::shift([about[0] + shift[0], about[1] + shift[1], about[2]]);
            back.then(&r).then(&there)
        };
        let (mut frames, mut contacts) = (Vec::new(), Vec::new());
        for t in 0..12 {
            let t = f64::from(t);
            let root = turn(5.0 * t, [0.0; 3], [0.3 * t, 0.0, 0.0]);
            let child = turn(12.0 * t, pivot, [0.0; 3]).then(&root);
            let contact = if t == 0.0 {
                [5.0, 0.0, 0.0]
            } else {
                root.apply(pivot)
            };
            frames.push(BTreeMap::from([(1, root), (2, child)]));
            contacts.push(BTreeMap::from([([1, 2], contact)]));
        }
        skeleton.fit(&frames, &contacts);
        let at = skeleton.joints[1].position;
        assert!(
            protseg_graph::distance2(&at, &pivot).sqrt() < 0.15,
            "{at:?}"
        );
        // The root stays at its centre (held there as strongly as all the contacts pull):
        // what the fit moves is the joint.
        let root = skeleton.joints[0].position;
        assert!(
            protseg_graph::distance2(&root, &[0.0; 3]).sqrt() < 0.05,
            "{root:?}"
        );
    }

    #[test]
    fn a_model_with_no_part_has_no_skeleton() {
        let model = Model {
            parts: Vec::new(),
            joints: Vec::new(),
            contacts: Vec::new(),
        };
        assert!(matches!(Skeleton::of(&model), Err(Error::NoSkeleton(_))));
    }
}
