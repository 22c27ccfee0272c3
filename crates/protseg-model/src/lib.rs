//! Bottom-up model recovery (docs/method.md 8, the paper's section 5): from one segmented frame,
//! per cluster the moment ellipsoid and a stick along its main axis, and the joints between
//! clusters that touch.
//!
//! - **Ellipsoid**: centre the mean of the cluster's voxels, axes the eigenvectors of their
//!   covariance. A solid ellipsoid of semi-axis `a` has variance `a² / 5` along it; a voxel
//!   set is a union of cubes of edge `s`, whose centres' variance is `s² / 12` short of the
//!   cubes' (Sheppard's correction), so `a = sqrt(5 (λ + s² / 12))`.
//! - **Stick**: the segment `centre ± a₁ e₁` along the main axis.
//! - **Contacts**: two clusters touch where a voxel of one is a 26-neighbour of a voxel of the
//!   other; the contact's position is the mean of the midpoints of those voxel pairs.
//! - **Joints**: an articulated body is a tree of links, but touching is not articulation (a
//!   hand resting on a hip, legs pressed together). The joints are the maximum spanning
//!   forest of the contacts weighted by their number of voxel pairs: the broadest contacts
//!   that make no cycle. Every contact is kept beside them.
//!
//! ```
//! use protseg_model::Model;
//! // Two 3 x 3 x 3 blocks side by side along x: two parts and one joint between them.
//! let mut points = Vec::new();
//! let mut labels = Vec::new();
//! for x in 0..6 {
//!     for y in 0..3 {
//!         for z in 0..3 {
//!             points.push([x as f64, y as f64, z as f64]);
//!             labels.push(i32::from(x >= 3));
//!         }
//!     }
//! }
//! let model = Model::recover(&points, &labels, 1.0).unwrap();
//! assert_eq!(model.parts.len(), 2);
//! assert_eq!(model.joints.len(), 1);
//! assert!((model.joints[0].position[0] - 2.5).abs() < 1e-12);
//! ```

use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use protseg_graph::Geometry;
use protseg_voxel::mesh::Mesh;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

type V3 = [f64; 3];

/// What can go wrong recovering a model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// Points and labels differ in number.
    #[error("{labels} labels for {points} points")]
    Mismatch {
        /// Points given.
        points: usize,
        /// Labels given.
        labels: usize,
    },
    /// The voxel pitch must be a positive number.
    #[error("voxel pitch {0} must be a positive number")]
    BadPitch(f64),
    /// The neighbourhood search refused the points.
    #[error(transparent)]
    Graph(#[from] protseg_graph::Error),
}

/// A solid ellipsoid: centre, orthonormal right-handed axes (longest first) and semi-axes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Ellipsoid {
    /// Centre.
    pub centre: V3,
    /// Unit axes, longest first; `axes[2] = axes[0] × axes[1]`.
    pub axes: [V3; 3],
    /// Semi-axis lengths, in decreasing order.
    pub semi_axes: V3,
}

/// One cluster's part of the model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Part {
    /// Cluster id.
    pub id: u32,
    /// Its voxels.
    pub voxels: usize,
    /// Its moment ellipsoid.
    pub ellipsoid: Ellipsoid,
    /// The ellipsoid's main axis, end to end.
    pub stick: [V3; 2],
}

/// Two clusters that touch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    /// The two cluster ids, smaller first.
    pub clusters: [u32; 2],
    /// Mean of the midpoints of the touching voxel pairs.
    pub position: V3,
    /// Touching voxel pairs.
    pub pairs: usize,
}

/// The stick model of one frame.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Model {
    /// One part per cluster, by ascending id.
    pub parts: Vec<Part>,
    /// The joints: the maximum spanning forest of the contacts by their number of pairs.
    pub joints: Vec<Contact>,
    /// Every pair of clusters that touch, by ascending ids.
    pub contacts: Vec<Contact>,
}

impl Ellipsoid {
    /// The moment ellipsoid of voxels of edge `pitch` centred at `points` (at least one).
    pub fn of(points: &[V3], pitch: f64) -> Ellipsoid {
        let n = points.len().max(1) as f64;
        let mut mean = Vector3::zeros();
        for p in points {
            mean += Vector3::from(*p);
        }
        mean /= n;
        let mut cov = Matrix3::zeros();
        for p in points {
            let d = Vector3::from(*p) - mean;
            cov += d * d.transpose();
        }
        cov /= n;
        let eigen = SymmetricEigen::new(cov);
        let mut order = [0, 1, 2];
        order.sort_by(|&a, &b| eigen.eigenvalues[b].total_cmp(&eigen.eigenvalues[a]));
        let axis = |i: usize| {
            let v: Vector3<f64> = eigen.eigenvectors.column(order[i]).into_owned();
            // A fixed sign: the largest component positive.
            let big = (0..3)
                .max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs()))
                .unwrap_or(0);
            if v[big] < 0.0 { -v } else { v }
        };
        let (e0, e1) = (axis(0), axis(1));
        let e2 = e0.cross(&e1);
        let semi =
            |i: usize| (5.0 * (eigen.eigenvalues[order[i]].max(0.0) + pitch * pitch / 12.0)).sqrt();
        Ellipsoid {
            centre: mean.into(),
            axes: [e0.into(), e1.into(), e2.into()],
            semi_axes: [semi(0), semi(1), semi(2)],
        }
    }

    /// The point of the ellipsoid's surface at unit direction `u` of its own frame.
    fn at(&self, u: V3) -> V3 {
        let mut p = self.centre;
        for (i, axis) in self.axes.iter().enumerate() {
            for (pc, ac) in p.iter_mut().zip(axis) {
                *pc += self.semi_axes[i] * u[i] * ac;
            }
        }
        p
    }

    /// The surface as a closed triangle mesh: an icosahedron subdivided `subdivisions` times
    /// (20 · 4^s triangles), triangles counter-clockwise seen from outside.
    pub fn mesh(&self, subdivisions: u32) -> Mesh {
        let sphere = icosphere(subdivisions);
        Mesh {
            vertices: sphere.vertices.iter().map(|&u| self.at(u)).collect(),
            triangles: sphere.triangles,
        }
    }
}

/// The unit sphere as a subdivided icosahedron, outward counter-clockwise triangles.
fn icosphere(subdivisions: u32) -> Mesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut vertices: Vec<V3> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .map(normalised)
    .to_vec();
    let mut triangles: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut middle: BTreeMap<(u32, u32), u32> = BTreeMap::new();
        let mut mid = |a: u32, b: u32, vertices: &mut Vec<V3>| {
            *middle.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let (p, q) = (vertices[a as usize], vertices[b as usize]);
                vertices.push(normalised([p[0] + q[0], p[1] + q[1], p[2] + q[2]]));
                (vertices.len() - 1) as u32
            })
        };
        let mut finer = Vec::with_capacity(triangles.len() * 4);
        for [a, b, c] in triangles {
            let ab = mid(a, b, &mut vertices);
            let bc = mid(b, c, &mut vertices);
            let ca = mid(c, a, &mut vertices);
            finer.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        triangles = finer;
    }
    Mesh {
        vertices,
        triangles,
    }
}

fn normalised(p: V3) -> V3 {
    let n = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    p.map(|x| x / n)
}

/// The voxel edge of a voxel set: the median distance from a point to its nearest neighbour
/// ([`Geometry::spacing`]).
pub fn pitch(points: &[V3]) -> Result<f64, Error> {
    Ok(Geometry::new(points).spacing()?)
}

impl Model {
    /// The model of a frame: voxel centres `points` of edge `pitch`, one label per voxel
    /// (negative labels, unassigned voxels, belong to no part). Voxels touch within
    /// [`protseg_graph::TOUCHING`] pitches (the 26-neighbourhood).
    pub fn recover(points: &[V3], labels: &[i32], pitch: f64) -> Result<Model, Error> {
        Model::check(points, labels, pitch)?;
        let near = protseg_graph::within(points, protseg_graph::TOUCHING * pitch)?;
        Model::of(points, labels, pitch, &near)
    }

    /// [`Model::recover`] on a frame whose [`Geometry`] (its pitch, the spacing, and its
    /// touching voxels) is shared with other stages.
    pub fn recover_in(frame: &Geometry, labels: &[i32]) -> Result<Model, Error> {
        let pitch = frame.spacing()?;
        Model::check(frame.points(), labels, pitch)?;
        Model::of(frame.points(), labels, pitch, frame.touching()?)
    }

    /// Checks that `points` and `labels` pair up and that `pitch` is a positive number (what
    /// [`Model::recover`] asks, and other per-part fits of a labelled frame with it).
    pub fn check(points: &[V3], labels: &[i32], pitch: f64) -> Result<(), Error> {
        if points.len() != labels.len() {
            return Err(Error::Mismatch {
                points: points.len(),
                labels: labels.len(),
            });
        }
        if !(pitch.is_finite() && pitch > 0.0) {
            return Err(Error::BadPitch(pitch));
        }
        Ok(())
    }

    fn of(points: &[V3], labels: &[i32], pitch: f64, near: &[Vec<u32>]) -> Result<Model, Error> {
        let mut by_id: BTreeMap<u32, Vec<V3>> = BTreeMap::new();
        for (p, &l) in points.iter().zip(labels) {
            if let Ok(id) = u32::try_from(l) {
                by_id.entry(id).or_default().push(*p);
            }
        }
        let parts = by_id
            .into_iter()
            .map(|(id, members)| {
                let ellipsoid = Ellipsoid::of(&members, pitch);
                let [c, e] = [ellipsoid.centre, ellipsoid.axes[0]];
                let a = ellipsoid.semi_axes[0];
                Part {
                    id,
                    voxels: members.len(),
                    ellipsoid,
                    stick: [
                        [c[0] - a * e[0], c[1] - a * e[1], c[2] - a * e[2]],
                        [c[0] + a * e[0], c[1] + a * e[1], c[2] + a * e[2]],
                    ],
                }
            })
            .collect();
        let mut touching: BTreeMap<(u32, u32), (usize, V3)> = BTreeMap::new();
        for (i, others) in near.iter().enumerate() {
            let Ok(a) = u32::try_from(labels[i]) else {
                continue;
            };
            for &j in others.iter().filter(|&&j| j as usize > i) {
                let Ok(b) = u32::try_from(labels[j as usize]) else {
                    continue;
                };
                if a == b {
                    continue;
                }
                let slot = touching
                    .entry((a.min(b), a.max(b)))
                    .or_insert((0, [0.0; 3]));
                slot.0 += 1;
                let (p, q) = (points[i], points[j as usize]);
                for (s, (x, y)) in slot.1.iter_mut().zip(p.iter().zip(&q)) {
                    *s += (x + y) / 2.0;
                }
            }
        }
        let contacts: Vec<Contact> = touching
            .into_iter()
            .map(|((a, b), (pairs, sum))| Contact {
                clusters: [a, b],
                position: sum.map(|s| s / pairs as f64),
                pairs,
            })
            .collect();
        let joints = spanning_forest(&contacts);
        Ok(Model {
            parts,
            joints,
            contacts,
        })
    }
}

/// Kruskal's maximum spanning forest: contacts by decreasing pairs (ties by ids), each kept
/// unless it closes a cycle.
fn spanning_forest(contacts: &[Contact]) -> Vec<Contact> {
    let mut order: Vec<&Contact> = contacts.iter().collect();
    order.sort_by(|a, b| b.pairs.cmp(&a.pairs).then(a.clusters.cmp(&b.clusters)));
    // The clusters' ids, as indices of a union-find.
    let mut ids: Vec<u32> = contacts.iter().flat_map(|c| c.clusters).collect();
    ids.sort_unstable();
    ids.dedup();
    let index = |id: u32| ids.binary_search(&id).unwrap_or(0);
    let mut trees = protseg_graph::UnionFind::new(ids.len());
    let mut joints: Vec<Contact> = Vec::new();
    for c in order {
        if trees.union(index(c.clusters[0]), index(c.clusters[1])) {
            joints.push(*c);
        }
    }
    joints.sort_by_key(|c| c.clusters);
    joints
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The voxel centres (pitch `s`) inside an ellipsoid of semi-axes `a` rotated by 30
    /// degrees about z and 20 about x.
    fn voxelised(a: V3, s: f64) -> (Vec<V3>, Ellipsoid) {
        let (s30, c30) = 30f64.to_radians().sin_cos();
        let (s20, c20) = 20f64.to_radians().sin_cos();
        let rz = Matrix3::new(c30, -s30, 0.0, s30, c30, 0.0, 0.0, 0.0, 1.0);
        let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, c20, -s20, 0.0, s20, c20);
        let r = rx * rz;
        let truth = Ellipsoid {
            centre: [0.3, -0.2, 0.1],
            axes: [0, 1, 2].map(|i| r.column(i).into_owned().into()),
            semi_axes: a,
        };
        let reach = (a[0] / s).ceil() as i32 + 1;
        let mut points = Vec::new();
        for i in -reach..=reach {
            for j in -reach..=reach {
                for k in -reach..=reach {
                    let p = Vector3::new(i as f64, j as f64, k as f64) * s;
                    let local = r.transpose() * (p - Vector3::from(truth.centre));
                    let q: f64 = (0..3).map(|d| (local[d] / a[d]).powi(2)).sum();
                    if q <= 1.0 {
                        points.push(p.into());
                    }
                }
            }
        }
        (points, truth)
    }

    #[test]
    fn a_voxelised_ellipsoid_gives_back_its_semi_axes_and_axes() {
        for s in [0.5, 1.0] {
            let (points, truth) = voxelised([12.0, 7.0, 4.0], s);
            let got = Ellipsoid::of(&points, s);
            for d in 0..3 {
                // Voxelisation moves the surface by up to half a voxel; the moments average
                // that out, so a quarter of a voxel is a fair bound.
                assert!(
                    (got.semi_axes[d] - truth.semi_axes[d]).abs() < 0.25 * s,
                    "pitch {s}, axis {d}: {:?} vs {:?}",
                    got.semi_axes,
                    truth.semi_axes
                );
                let cos: f64 = (0..3).map(|c| got.axes[d][c] * truth.axes[d][c]).sum();
                assert!(cos.abs() > 0.999, "pitch {s}, axis {d}: cos {cos}");
            }
            let e = got.axes;
            let cross = Vector3::from(e[0]).cross(&Vector3::from(e[1]));
            assert!((cross - Vector3::from(e[2])).norm() < 1e-12, "right-handed");
        }
    }

    #[test]
    fn the_mesh_is_closed_outward_and_on_the_surface() {
        let (_, e) = voxelised([3.0, 2.0, 1.0], 1.0);
        let mesh = e.mesh(2);
        assert_eq!(mesh.triangles.len(), 320);
        assert_eq!(mesh.vertices.len(), 162);
        // Closed: every edge in exactly two triangles, once each way.
        let mut edges = BTreeMap::new();
        for t in &mesh.triangles {
            for k in 0..3 {
                *edges.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
            }
        }
        assert!(
            edges
                .iter()
                .all(|(&(a, b), &n)| n == 1 && edges.get(&(b, a)) == Some(&1))
        );
        // Outward: the signed volume is positive and close to 4/3 pi abc.
        let v: f64 = mesh
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| Vector3::from(mesh.vertices[i as usize]));
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum();
        let exact = 4.0 / 3.0 * std::f64::consts::PI * 6.0;
        assert!(v > 0.9 * exact && v <= exact, "{v} vs {exact}");
    }

    #[test]
    fn joints_are_a_tree_even_when_contacts_make_a_cycle() {
        // Three blocks in an L: 0 touches 1 broadly and 2 broadly, 1 and 2 touch at one edge.
        let mut points = Vec::new();
        let mut labels = Vec::new();
        for x in 0..8 {
            for y in 0..8 {
                for z in 0..2 {
                    let l = match (x < 4, y < 4) {
                        (true, true) => 0,
                        (false, true) => 1,
                        (true, false) => 2,
                        (false, false) => continue,
                    };
                    points.push([x as f64, y as f64, z as f64]);
                    labels.push(l);
                }
            }
        }
        let model = Model::recover(&points, &labels, 1.0).unwrap();
        assert_eq!(model.contacts.len(), 3);
        let joined: Vec<_> = model.joints.iter().map(|j| j.clusters).collect();
        assert_eq!(joined, vec![[0, 1], [0, 2]]);
        let json = serde_json::to_string(&model).unwrap();
        assert_eq!(serde_json::from_str::<Model>(&json).unwrap(), model);
    }

    #[test]
    fn bad_input_is_an_error() {
        let p = [[0.0; 3], [1.0, 0.0, 0.0]];
        assert!(matches!(
            Model::recover(&p, &[0], 1.0),
            Err(Error::Mismatch { .. })
        ));
        assert!(matches!(
            Model::recover(&p, &[0, 1], 0.0),
            Err(Error::BadPitch(_))
        ));
        let nan = [[f64::NAN, 0.0, 0.0], [1.0, 0.0, 0.0]];
        assert!(matches!(
            Model::recover(&nan, &[0, 1], 1.0),
            Err(Error::Graph(_))
        ));
        assert!(pitch(&[[0.0; 3]]).is_err());
        let none = Model::recover(&p, &[-1, -1], 1.0).unwrap();
        assert!(none.parts.is_empty() && none.joints.is_empty());
    }
}
