//! A [`Skeleton`] animated by its parts' poses, as BVH (Biovision hierarchy) text.
//!
//! The rest pose is the skeleton's first frame: the root at its part's centre, every other
//! node at its joint ([`Skeleton::fit`] moves them to fit every frame), offsets in the input's
//! units. Channels: the root's position and every node's
//! rotation as `Zrotation Yrotation Xrotation` in degrees (the local rotation `Rz Ry Rx`), so
//! that forward kinematics, `G(node) = G(parent) T(offset) R(local)`, gives each node the
//! rotation of its part's pose and places it where its parent's pose carries the joint. A part
//! with no pose in a frame (lost for a while, or its frame failed) keeps its last one; until
//! its first, it keeps the rest pose.

use crate::{Rigid, Skeleton};
use nalgebra::{Matrix3, Rotation3};
use std::collections::BTreeMap;
use std::fmt::Write;

fn matrix(r: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| r[i][j])
}

/// `(z, y, x)` in degrees with `R = Rz(z) Ry(y) Rx(x)`.
fn zyx(r: &Matrix3<f64>) -> [f64; 3] {
    let (x, y, z) = Rotation3::from_matrix(r).euler_angles();
    [z, y, x].map(f64::to_degrees)
}

/// The BVH text of `skeleton` moved by `frames` (per frame, each part's pose: first frame ->
/// this one), `frame_time` seconds apart. Node names are `part_<id>`.
pub fn write(skeleton: &Skeleton, frames: &[BTreeMap<u32, Rigid>], frame_time: f64) -> String {
    let mut out = String::from("HIERARCHY\n");
    let joints = &skeleton.joints;
    let children = |i: usize| -> Vec<usize> {
        (0..joints.len())
            .filter(|&c| joints[c].parent == Some(i))
            .collect()
    };
    // The hierarchy, depth first; `order` is the nodes in the order their channels come.
    let mut order = Vec::with_capacity(joints.len());
    fn node(
        out: &mut String,
        order: &mut Vec<usize>,
        skeleton: &Skeleton,
        children: &dyn Fn(usize) -> Vec<usize>,
        i: usize,
        depth: usize,
    ) {
        let pad = "  ".repeat(depth);
        let j = &skeleton.joints[i];
        let offset = match j.parent {
            None => [0.0; 3],
            Some(p) => {
                let q = skeleton.joints[p].position;
                [
                    j.position[0] - q[0],
                    j.position[1] - q[1],
                    j.position[2] - q[2],
                ]
            }
        };
        let kind = if j.parent.is_none() { "ROOT" } else { "JOINT" };
        let _ = writeln!(out, "{pad}{kind} part_{}\n{pad}{{", j.id);
        let _ = writeln!(
            out,
            "{pad}  OFFSET {:.6} {:.6} {:.6}",
            offset[0], offset[1], offset[2]
        );
        if j.parent.is_none() {
            let _ = writeln!(
                out,
                "{pad}  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation"
            );
        } else {
            let _ = writeln!(out, "{pad}  CHANNELS 3 Zrotation Yrotation Xrotation");
        }
        order.push(i);
        let kids = children(i);
        if kids.is_empty() {
            let e = [0, 1, 2].map(|a| j.end[a] - j.position[a]);
            let _ = writeln!(
                out,
                "{pad}  End Site\n{pad}  {{\n{pad}    OFFSET {:.6} {:.6} {:.6}\n{pad}  }}",
                e[0], e[1], e[2]
            );
        }
        for c in kids {
            node(out, order, skeleton, children, c, depth + 1);
        }
        let _ = writeln!(out, "{pad}}}");
    }
    node(&mut out, &mut order, skeleton, &children, 0, 0);

    let _ = writeln!(
        out,
        "MOTION\nFrames: {}\nFrame Time: {frame_time:.6}",
        frames.len()
    );
    let mut held: BTreeMap<u32, Rigid> = BTreeMap::new();
    for poses in frames {
        for (id, m) in poses {
            held.insert(*id, *m);
        }
        let rotation =
            |i: usize| matrix(&held.get(&joints[i].id).unwrap_or(&Rigid::IDENTITY).rotation);
        let mut values: Vec<f64> = Vec::with_capacity(3 + 3 * order.len());
        for &i in &order {
            let global = rotation(i);
            let local = match joints[i].parent {
                None => {
                    let root = held.get(&joints[i].id).unwrap_or(&Rigid::IDENTITY);
                    values.extend(root.apply(joints[i].position));
                    global
                }
                Some(p) => rotation(p).transpose() * global,
            };
            values.extend(zyx(&local));
        }
        let line: Vec<String> = values.iter().map(|v| format!("{v:.6}")).collect();
        let _ = writeln!(out, "{}", line.join(" "));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::Joint;

    fn rz(degrees: f64) -> [[f64; 3]; 3] {
        let (c, s) = (degrees.to_radians().cos(), degrees.to_radians().sin());
        [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    }

    #[test]
    fn euler_angles_rebuild_the_rotation() {
        let r = Rotation3::from_euler_angles(0.3, -0.7, 1.1);
        let [z, y, x] = zyx(r.matrix()).map(f64::to_radians);
        let back = Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), z)
            * Rotation3::from_axis_angle(&nalgebra::Vector3::y_axis(), y)
            * Rotation3::from_axis_angle(&nalgebra::Vector3::x_axis(), x);
        assert!((back.matrix() - r.matrix()).abs().max() < 1e-12);
    }

    #[test]
    fn a_chain_writes_its_hierarchy_and_each_node_turns_relative_to_its_parent() {
        let skeleton = Skeleton {
            joints: vec![
                Joint {
                    id: 2,
                    parent: None,
                    position: [1.0, 0.0, 0.0],
                    end: [3.0, 0.0, 0.0],
                    axis: [1.0, 0.0, 0.0],
                    parent_axis: [0.0; 3],
                },
                Joint {
                    id: 5,
                    parent: Some(0),
                    position: [3.0, 0.0, 0.0],
                    end: [5.0, 0.0, 0.0],
                    axis: [1.0, 0.0, 0.0],
                    parent_axis: [1.0, 0.0, 0.0],
                },
            ],
            left_out: Vec::new(),
        };
        let frames = vec![
            BTreeMap::new(),
            BTreeMap::from([
                (
                    2,
                    Rigid {
                        rotation: rz(10.0),
                        translation: [0.0, 1.0, 0.0],
                    },
                ),
                (
                    5,
                    Rigid {
                        rotation: rz(40.0),
                        translation: [0.0; 3],
                    },
                ),
            ]),
            // Part 5 lost: it keeps its last pose.
            BTreeMap::from([(
                2,
                Rigid {
                    rotation: rz(10.0),
                    translation: [0.0, 1.0, 0.0],
                },
            )]),
        ];
        let text = write(&skeleton, &frames, 0.04);
        assert!(text.contains("ROOT part_2\n{\n  OFFSET 0.000000 0.000000 0.000000\n"));
        assert!(text.contains("  JOINT part_5\n  {\n    OFFSET 2.000000 0.000000 0.000000\n"));
        assert!(text.contains("End Site\n    {\n      OFFSET 2.000000 0.000000 0.000000"));
        assert!(text.contains("Frames: 3\nFrame Time: 0.040000\n"));
        let rows: Vec<Vec<f64>> = text
            .lines()
            .skip_while(|l| !l.starts_with("Frame Time"))
            .skip(1)
            .map(|l| l.split(' ').map(|v| v.parse().unwrap()).collect())
            .collect();
        assert_eq!(rows.len(), 3);
        assert_eq!(rows[0], [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let c = 10f64.to_radians().cos();
        let s = 10f64.to_radians().sin();
        let expected = [c, s + 1.0, 0.0, 10.0, 0.0, 0.0, 30.0, 0.0, 0.0];
        for row in &rows[1..] {
            for (a, b) in row.iter().zip(&expected) {
                assert!((a - b).abs() < 1e-5, "{row:?}");
            }
        }
    }
}
