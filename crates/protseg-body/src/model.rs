//! Articulated models: links in a kinematic tree, poses and forward kinematics.

use crate::shape::{Primitive, Transform, axis_rotation};
use nalgebra::Vector3;

/// One rigid link: a solid made of primitives, attached to its parent at a joint.
#[derive(Debug, Clone)]
pub struct Link {
    /// Name written to manifests (`l_forearm`, `index_2`, ...).
    pub name: String,
    /// Parent link id; `None` for the root.
    pub parent: Option<usize>,
    /// Position of this link's joint in the parent's frame, at rest (for the root: in the world).
    pub offset: Vector3<f64>,
    /// `-1` for links on the right (`+x`) side, so that one set of joint angles means the same
    /// anatomical motion on both sides; `1` otherwise.
    pub mirror: f64,
    /// The solid, in the link's own frame (origin at its joint).
    pub shapes: Vec<Primitive>,
}

impl Link {
    /// A link from its parts; `offset` is the joint position in the parent's frame.
    pub fn new(
        name: impl Into<String>,
        parent: Option<usize>,
        offset: [f64; 3],
        mirror: f64,
        shapes: Vec<Primitive>,
    ) -> Self {
        Link {
            name: name.into(),
            parent,
            offset: offset.into(),
            mirror,
            shapes,
        }
    }
}

/// A protrusion: a chain of links that leaves the body (a limb, the head, a finger, a tail).
#[derive(Debug, Clone)]
pub struct Protrusion {
    /// Name (`l_arm`, `head`, `index`, ...).
    pub name: String,
    /// Link ids, the one attached to the body first.
    pub links: Vec<usize>,
}

/// Where a corruption acts on a model.
#[derive(Debug, Clone, Default)]
pub struct CorruptionSites {
    /// Holes: (link, position along its first primitive's axis in `[0, 1]`).
    pub holes: Vec<(usize, f64)>,
    /// Links removed by the "missing part" corruption.
    pub missing: Vec<usize>,
    /// Two chains of links bridged by the "fused legs" corruption.
    pub fuse: Option<(Vec<usize>, Vec<usize>)>,
}

/// An articulated model with its ground-truth annotations.
#[derive(Debug, Clone)]
pub struct Body {
    /// `human`, `hand` or `quadruped`.
    pub name: &'static str,
    /// Links; id = index. The root is link 0.
    pub links: Vec<Link>,
    /// The protrusions counted as "visible" when they touch nothing.
    pub protrusions: Vec<Protrusion>,
    /// A-priori segmentations: name, then (link name, segment name) for every link.
    pub apriori: Vec<(&'static str, Vec<(&'static str, &'static str)>)>,
    /// Where corruptions act.
    pub sites: CorruptionSites,
    /// The rest pose.
    pub rest: Pose,
}

/// A pose: root placement and one rotation per joint.
///
/// Joint rotations are `[flexion, abduction, twist]` in degrees, composed as
/// `Rx(flexion) · Ry(mirror · abduction) · Rz(mirror · twist)` in the parent's frame: a limb
/// that hangs along `-z` first turns about its own axis, then swings sideways, then forwards.
/// The root turns by `Rz(yaw) · Ry(roll) · Rx(pitch)` with `root_rotation = [pitch, roll, yaw]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Pose {
    /// Offset of the root joint from its rest position, metres.
    pub root_shift: Vector3<f64>,
    /// `[pitch, roll, yaw]` of the root, degrees.
    pub root_rotation: [f64; 3],
    /// One `[flexion, abduction, twist]` per link (the root's entry is unused).
    pub joints: Vec<[f64; 3]>,
}

impl Pose {
    /// All angles zero.
    pub fn zero(links: usize) -> Self {
        Pose {
            root_shift: Vector3::zeros(),
            root_rotation: [0.0; 3],
            joints: vec![[0.0; 3]; links],
        }
    }

    /// The pose as a flat list of numbers, for interpolation.
    pub fn to_vec(&self) -> Vec<f64> {
        let mut v = Vec::with_capacity(6 + 3 * self.joints.len());
        v.extend(self.root_shift.iter());
        v.extend(self.root_rotation);
        v.extend(self.joints.iter().flatten());
        v
    }

    /// The inverse of [`Pose::to_vec`].
    pub fn from_slice(v: &[f64]) -> Self {
        Pose {
            root_shift: Vector3::new(v[0], v[1], v[2]),
            root_rotation: [v[3], v[4], v[5]],
            joints: v[6..].chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
        }
    }
}

impl Body {
    /// The id of the link called `name`.
    ///
    /// # Panics
    /// If there is no such link: model and motion tables are written together, so this is a
    /// programming error.
    pub fn link(&self, name: &str) -> usize {
        self.links
            .iter()
            .position(|l| l.name == name)
            .unwrap_or_else(|| panic!("model {} has no link {name}", self.name))
    }

    /// Ids of links that belong to no protrusion (torso, palm, trunk).
    pub fn core_links(&self) -> Vec<usize> {
        (0..self.links.len())
            .filter(|i| !self.protrusions.iter().any(|p| p.links.contains(i)))
            .collect()
    }

    /// Link-to-world transforms for `pose` (forward kinematics).
    pub fn forward(&self, pose: &Pose) -> Vec<Transform> {
        let mut world: Vec<Transform> = Vec::with_capacity(self.links.len());
        for (i, link) in self.links.iter().enumerate() {
            let t = match link.parent {
                None => {
                    let [pitch, roll, yaw] = pose.root_rotation;
                    Transform {
                        rotation: axis_rotation(2, yaw)
                            * axis_rotation(1, roll)
                            * axis_rotation(0, pitch),
                        translation: link.offset + pose.root_shift,
                    }
                }
                Some(parent) => {
                    let [flex, abd, twist] = pose.joints[i];
                    let local = Transform {
                        rotation: axis_rotation(0, flex)
                            * axis_rotation(1, link.mirror * abd)
                            * axis_rotation(2, link.mirror * twist),
                        translation: link.offset,
                    };
                    world[parent].then(&local)
                }
            };
            world.push(t);
        }
        world
    }

    /// The posed primitives, each with its link id.
    pub fn posed_primitives(&self, transforms: &[Transform]) -> Vec<(usize, Primitive)> {
        self.links
            .iter()
            .enumerate()
            .flat_map(|(i, link)| {
                link.shapes
                    .iter()
                    .map(move |s| (i, s.transformed(&transforms[i])))
            })
            .collect()
    }

    /// The bounding box of the model in `pose`.
    pub fn bounds(&self, pose: &Pose) -> (Vector3<f64>, Vector3<f64>) {
        let prims = self.posed_primitives(&self.forward(pose));
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for (_, p) in &prims {
            let (a, b) = p.aabb();
            lo = lo.inf(&a);
            hi = hi.sup(&b);
        }
        (lo, hi)
    }

    /// The largest extent of the rest pose, metres: the reference for `--height`.
    pub fn extent(&self) -> f64 {
        let (lo, hi) = self.bounds(&self.rest);
        (hi - lo).max()
    }

    /// For each protrusion, the distance from its base joint to its farthest point at rest.
    pub fn protrusion_lengths(&self) -> Vec<f64> {
        let world = self.forward(&self.rest);
        self.protrusions
            .iter()
            .map(|p| {
                let base = world[p.links[0]].translation;
                p.links
                    .iter()
                    .flat_map(|&l| self.links[l].shapes.iter().map(move |s| (l, s)))
                    .map(|(l, s)| {
                        let (lo, hi) = s.transformed(&world[l]).aabb();
                        let corners = (0..8).map(|c| {
                            Vector3::new(
                                if c & 1 == 0 { lo.x } else { hi.x },
                                if c & 2 == 0 { lo.y } else { hi.y },
                                if c & 4 == 0 { lo.z } else { hi.z },
                            )
                        });
                        corners.map(|c| (c - base).norm()).fold(0.0, f64::max)
                    })
                    .fold(0.0, f64::max)
            })
            .collect()
    }
}
