//! Rigid carrying between frames: every labelled part of the previous frame is moved rigidly
//! onto the next frame by trimmed ICP, and each voxel of the next frame takes the label of the
//! nearest moved voxel.
//!
//! It never finds parts itself (its parts are those of the frame it starts from) and cannot
//! see one appear; it keeps identities through slow motion, where one propagated centroid per
//! part carries too little. Run alone it is the `transfer` method (protseg-baselines), which
//! shows what the embedding adds; the default names the embedding's parts with its labels.
//!
//! Per part, several starting motions are tried (none, the part's own last motion, the whole
//! body's translation), each refined by ICP (nearest points, the pairs beyond the
//! [`TRIM`] quantile left out, Kabsch's rotation; until a step would move no voxel by more
//! than [`SETTLED`] of the pitch), and the one with the lowest residual kept. ICP matches the
//! part's voxels on the body's surface to the next frame's surface voxels ([`on_surface`]):
//! matched to every voxel, a limb moved into the trunk fits as well as one moved to where it
//! went, since a voxel lies next to it either way.
//! Then each of the part's [`PIECES`] along its main axis is refined on its own from that
//! motion, against every voxel, and keeps its own motion when it fits better (a bent limb).
//! Every voxel here, not the surface: the piece starts where its part went, and where a hand
//! lies on the chest its surface voxels are buried; matched to the surface, they pull the
//! hand off it.

use crate::Error;
use nalgebra::{Matrix3, Vector3};
use protseg_graph::NearestIndex;
use serde::{Deserialize, Serialize};

/// The share of matched pairs an ICP step keeps (the nearest ones): the rest are points of the
/// part that the next frame no longer shows where the part went (a contact, an occlusion).
pub const TRIM: f64 = 0.8;

/// ICP steps per starting motion, at most.
pub const ICP_STEPS: usize = 12;

/// ICP stops once no point of the part moves by more than this share of the voxel pitch from
/// one step's motion to the next: its pairs then change only at the margin, and further steps
/// move the part by less than any voxel can show.
pub const SETTLED: f64 = 0.01;

/// At most this many voxels of a part drive its ICP (a grid-free regular sub-sample): enough
/// for a rigid fit, few enough for every part and start in a few milliseconds.
pub const ICP_POINTS: usize = 1500;

/// Pieces a part is cut into along its main axis, each moved by its own ICP from the part's
/// motion: a limb bends at one joint (an elbow, a knee), and one rigid motion for the whole
/// limb carries its end onto whatever lies where the rigid limb would be (the other hand in a
/// clap).
pub const PIECES: usize = 2;

/// The fewest voxels of a piece: fewer do not pin a rigid motion down.
pub const PIECE_VOXELS: usize = 60;

/// Which voxels lie on the body's surface: those touching fewer than the 26 others a voxel
/// inside the body touches (`touching` lists each voxel's touching voxels, as
/// [`protseg_graph::Geometry::touching`] does).
pub fn on_surface(touching: &[Vec<u32>]) -> Vec<bool> {
    touching.iter().map(|t| t.len() < 26).collect()
}

/// The voxels of `members` on the surface, or all of them when fewer than [`PIECE_VOXELS`]
/// are (a part buried in the body, or a surface not known; for a part of fewer voxels than
/// that, when any of them is off the surface).
fn surface_of(members: &[usize], surface: &[bool]) -> Vec<usize> {
    let on: Vec<usize> = members
        .iter()
        .copied()
        .filter(|&i| surface.get(i).copied().unwrap_or(true))
        .collect();
    if on.len() < PIECE_VOXELS.min(members.len()) {
        members.to_vec()
    } else {
        on
    }
}

/// A rigid motion `x -> R x + t`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Rigid {
    /// Rotation, row-major.
    pub rotation: [[f64; 3]; 3],
    /// Translation.
    pub translation: [f64; 3],
}

impl Rigid {
    /// No motion.
    pub const IDENTITY: Rigid = Rigid {
        rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        translation: [0.0; 3],
    };

    /// A translation.
    pub fn shift(t: [f64; 3]) -> Rigid {
        Rigid {
            translation: t,
            ..Rigid::IDENTITY
        }
    }

    /// The image of `p`.
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let r = &self.rotation;
        [0, 1, 2].map(|a| r[a][0] * p[0] + r[a][1] * p[1] + r[a][2] * p[2] + self.translation[a])
    }

    /// The direction `v` turned by the rotation alone.
    pub fn turn(&self, v: [f64; 3]) -> [f64; 3] {
        let r = &self.rotation;
        [0, 1, 2].map(|a| r[a][0] * v[0] + r[a][1] * v[1] + r[a][2] * v[2])
    }

    /// This motion, then `second`.
    pub fn then(&self, second: &Rigid) -> Rigid {
        let (a, b) = (&self.rotation, &second.rotation);
        Rigid {
            rotation: [0, 1, 2].map(|i| [0, 1, 2].map(|j| (0..3).map(|k| b[i][k] * a[k][j]).sum())),
            translation: second.apply(self.translation),
        }
    }

    /// The motion that undoes this one.
    pub fn inverse(&self) -> Rigid {
        let r = &self.rotation;
        let rotation = [0, 1, 2].map(|i| [0, 1, 2].map(|j| r[j][i]));
        let back = Rigid {
            rotation,
            translation: [0.0; 3],
        }
        .apply(self.translation);
        Rigid {
            rotation,
            translation: back.map(|c| -c),
        }
    }
}

/// The rigid motion that best maps `from` onto `to` in least squares (Kabsch), or `None` when
/// fewer than three pairs are given.
fn kabsch(from: &[[f64; 3]], to: &[[f64; 3]]) -> Option<Rigid> {
    if from.len() < 3 {
        return None;
    }
    let n = from.len() as f64;
    let mean = |s: &[[f64; 3]]| {
        let sum = s
            .iter()
            .fold(Vector3::zeros(), |acc, p| acc + Vector3::from(*p));
        sum / n
    };
    let (cf, ct) = (mean(from), mean(to));
    let mut h = Matrix3::zeros();
    for (p, q) in from.iter().zip(to) {
        h += (Vector3::from(*p) - cf) * (Vector3::from(*q) - ct).transpose();
    }
    let svd = h.svd(true, true);
    let (u, v_t) = (svd.u?, svd.v_t?);
    let mut d = Matrix3::identity();
    if (v_t.transpose() * u.transpose()).determinant() < 0.0 {
        d[(2, 2)] = -1.0;
    }
    let r = v_t.transpose() * d * u.transpose();
    let t = ct - r * cf;
    Some(Rigid {
        rotation: [0, 1, 2].map(|a| [r[(a, 0)], r[(a, 1)], r[(a, 2)]]),
        translation: [t[0], t[1], t[2]],
    })
}

/// Trimmed ICP of `part` onto the points of `index` from `start`, at most [`ICP_STEPS`] steps,
/// fewer once settled (no point moves by more than [`SETTLED`] times `spacing` in a step): the
/// motion and its residual (mean squared distance of the kept pairs).
pub fn icp(
    part: &[[f64; 3]],
    index: &NearestIndex,
    to: &[[f64; 3]],
    start: Rigid,
    spacing: f64,
) -> (Rigid, f64) {
    icp_steps(part, index, to, start, ICP_STEPS, spacing)
}

/// [`icp`] for at most `steps` steps, stopping before a step that would move no point by more
/// than [`SETTLED`] times `spacing`; the residual is that of the last motion the pairs were
/// found for (with one step, that of `start`).
pub fn icp_steps(
    part: &[[f64; 3]],
    index: &NearestIndex,
    to: &[[f64; 3]],
    start: Rigid,
    steps: usize,
    spacing: f64,
) -> (Rigid, f64) {
    let settled = (SETTLED * spacing).powi(2);
    let mut motion = start;
    let mut residual = f64::INFINITY;
    for _ in 0..steps {
        let moved: Vec<[f64; 3]> = part.iter().map(|p| motion.apply(*p)).collect();
        let Ok(nearest) = index.nearest(&moved) else {
            break;
        };
        let mut order: Vec<usize> = (0..part.len()).collect();
        order.sort_by(|&a, &b| nearest[a].1.total_cmp(&nearest[b].1).then(a.cmp(&b)));
        order.truncate(((part.len() as f64 * TRIM).ceil() as usize).max(3));
        residual = order.iter().map(|&i| nearest[i].1).sum::<f64>() / order.len() as f64;
        let from: Vec<[f64; 3]> = order.iter().map(|&i| part[i]).collect();
        let onto: Vec<[f64; 3]> = order.iter().map(|&i| to[nearest[i].0 as usize]).collect();
        let Some(next) = kabsch(&from, &onto) else {
            break;
        };
        let shift = part
            .iter()
            .map(|p| protseg_graph::distance2(&next.apply(*p), &motion.apply(*p)))
            .fold(0.0, f64::max);
        if shift <= settled {
            break;
        }
        motion = next;
    }
    (motion, residual)
}

/// The pieces of a part (the voxels `members` of `points`) that move better on their own: the
/// part cut into [`PIECES`] equal shares along its main axis, each refined by ICP from the
/// part's `motion`, kept when that lowers the piece's residual. A part with fewer than
/// [`PIECE_VOXELS`] voxels per piece is not cut.
fn pieces(
    points: &[[f64; 3]],
    members: &[usize],
    index: &NearestIndex,
    to: &[[f64; 3]],
    motion: Rigid,
    spacing: f64,
) -> Vec<(Vec<usize>, Rigid)> {
    if members.len() < PIECE_VOXELS * PIECES {
        return Vec::new();
    }
    let n = members.len() as f64;
    let mean = members
        .iter()
        .fold(Vector3::zeros(), |acc, &i| acc + Vector3::from(points[i]))
        / n;
    let mut spread = Matrix3::zeros();
    for &i in members {
        let d = Vector3::from(points[i]) - mean;
        spread += d * d.transpose();
    }
    let eigen = spread.symmetric_eigen();
    let main = eigen.eigenvalues.imax();
    let axis = eigen.eigenvectors.column(main).into_owned();
    let along = |i: usize| axis.dot(&Vector3::from(points[i]));
    let mut order = members.to_vec();
    order.sort_by(|&a, &b| along(a).total_cmp(&along(b)).then(a.cmp(&b)));
    let mut out = Vec::new();
    for piece in order.chunks(order.len().div_ceil(PIECES)) {
        let stride = piece.len().div_ceil(ICP_POINTS).max(1);
        let sample: Vec<[f64; 3]> = piece.iter().step_by(stride).map(|&i| points[i]).collect();
        let (_, before) = icp_steps(&sample, index, to, motion, 1, spacing);
        let (refined, after) = icp(&sample, index, to, motion, spacing);
        if after < before {
            out.push((piece.to_vec(), refined));
        }
    }
    out
}

/// What rigid carrying keeps between frames: the last frame's labelled voxels, which of them
/// lie on the surface, and each part's last motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RigidCarry {
    points: Vec<[f64; 3]>,
    labels: Vec<i32>,
    motions: Vec<(u32, Rigid)>,
    /// Empty when not known (every voxel counts as on the surface).
    #[serde(default)]
    surface: Vec<bool>,
    /// Each part's ICP residual in the last step, in voxel pitches (root mean square of the
    /// kept pairs' distances): not kept between runs, read right after a step.
    #[serde(skip)]
    residuals: Vec<(u32, f64)>,
}

impl RigidCarry {
    /// A tracker that starts from a labelled frame, with its voxels on the `surface`
    /// ([`on_surface`]).
    pub fn start(points: &[[f64; 3]], labels: &[i32], surface: &[bool]) -> Result<Self, Error> {
        if points.len() != labels.len() || points.len() != surface.len() {
            return Err(Error::Fit(format!(
                "{} points, {} labels and {} surface flags",
                points.len(),
                labels.len(),
                surface.len()
            )));
        }
        if !labels.iter().any(|&l| l >= 0) {
            return Err(Error::Fit("the first frame has no labelled voxel".into()));
        }
        Ok(RigidCarry {
            points: points.to_vec(),
            labels: labels.to_vec(),
            motions: Vec::new(),
            surface: surface.to_vec(),
            residuals: Vec::new(),
        })
    }

    /// The last frame's voxels.
    pub fn points(&self) -> &[[f64; 3]] {
        &self.points
    }

    /// The last frame's labels.
    pub fn labels(&self) -> &[i32] {
        &self.labels
    }

    /// Each part's rigid motion in the last step.
    pub fn motions(&self) -> &[(u32, Rigid)] {
        &self.motions
    }

    /// Each part's ICP residual in the last step, in voxel pitches (the root mean square
    /// distance of its kept pairs); empty before the first step.
    pub fn residuals(&self) -> &[(u32, f64)] {
        &self.residuals
    }

    /// Replaces the labels of the last frame (same voxels, in the same order) by `labels`: the
    /// next frame is carried from these.
    pub fn relabel(&mut self, labels: &[i32]) -> Result<(), Error> {
        if labels.len() != self.labels.len() {
            return Err(Error::Fit(format!(
                "{} labels for {} voxels",
                labels.len(),
                self.labels.len()
            )));
        }
        self.labels = labels.to_vec();
        Ok(())
    }

    /// The labels of the next frame, whose voxel pitch is `spacing` and whose voxels on the
    /// `surface` are flagged ([`on_surface`]): each voxel takes the label of the nearest voxel
    /// of the previous frame once every part has been moved by its ICP motion.
    pub fn step(
        &mut self,
        points: &[[f64; 3]],
        spacing: f64,
        surface: &[bool],
    ) -> Result<Vec<i32>, Error> {
        if surface.len() != points.len() {
            return Err(Error::Fit(format!(
                "{} points and {} surface flags",
                points.len(),
                surface.len()
            )));
        }
        let all: Vec<usize> = (0..points.len()).collect();
        let to: Vec<[f64; 3]> = surface_of(&all, surface)
            .into_iter()
            .map(|i| points[i])
            .collect();
        let index = NearestIndex::new(&to, 1)?;
        let every = NearestIndex::new(points, 1)?;
        let mean = |s: &[[f64; 3]]| {
            let n = s.len().max(1) as f64;
            [0, 1, 2].map(|a| s.iter().map(|p| p[a]).sum::<f64>() / n)
        };
        let (before, now) = (mean(&self.points), mean(points));
        let body = Rigid::shift([0, 1, 2].map(|a| now[a] - before[a]));
        let mut ids: Vec<u32> = self
            .labels
            .iter()
            .filter_map(|&l| u32::try_from(l).ok())
            .collect();
        ids.sort_unstable();
        ids.dedup();
        let mut motions = Vec::with_capacity(ids.len());
        let mut residuals = Vec::with_capacity(ids.len());
        let mut refined = Vec::new();
        for &id in &ids {
            let members: Vec<usize> = (0..self.points.len())
                .filter(|&i| self.labels[i] == id as i32)
                .collect();
            let fitted = surface_of(&members, &self.surface);
            let stride = fitted.len().div_ceil(ICP_POINTS).max(1);
            let part: Vec<[f64; 3]> = fitted
                .iter()
                .step_by(stride)
                .map(|&i| self.points[i])
                .collect();
            let own = self.motions.iter().find(|m| m.0 == id).map(|m| m.1);
            let starts = [Some(Rigid::IDENTITY), own, Some(body)];
            let (best, residual) = starts
                .into_iter()
                .flatten()
                .map(|start| icp(&part, &index, &to, start, spacing))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap_or((Rigid::IDENTITY, f64::INFINITY));
            motions.push((id, best));
            residuals.push((id, residual.sqrt() / spacing));
            refined.extend(pieces(
                &self.points,
                &members,
                &every,
                points,
                best,
                spacing,
            ));
        }
        let mut moved: Vec<[f64; 3]> = self
            .points
            .iter()
            .zip(&self.labels)
            .map(|(p, &l)| {
                // Unassigned voxels (stray pieces) move with the whole body.
                let m = motions
                    .iter()
                    .find(|m| m.0 as i32 == l)
                    .map_or(body, |m| m.1);
                m.apply(*p)
            })
            .collect();
        for (piece, motion) in refined {
            for i in piece {
                moved[i] = motion.apply(self.points[i]);
            }
        }
        let labelled = NearestIndex::new(&moved, 1)?;
        let labels: Vec<i32> = labelled
            .nearest(points)?
            .into_iter()
            .map(|(j, _)| self.labels[j as usize])
            .collect();
        self.points = points.to_vec();
        self.labels = labels.clone();
        self.motions = motions;
        self.residuals = residuals;
        self.surface = surface.to_vec();
        Ok(labels)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn motions_compose_in_order_and_invert() {
        let (c, s) = (0.6f64, 0.8f64);
        let a = Rigid {
            rotation: [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
            translation: [1.0, -2.0, 3.0],
        };
        let b = Rigid {
            rotation: [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]],
            translation: [0.5, 0.0, -1.0],
        };
        let p = [0.3, -1.7, 2.2];
        let close = |x: [f64; 3], y: [f64; 3]| (0..3).all(|k| (x[k] - y[k]).abs() < 1e-12);
        assert!(close(a.then(&b).apply(p), b.apply(a.apply(p))));
        assert!(close(a.then(&a.inverse()).apply(p), p));
        assert!(close(a.inverse().then(&a).apply(p), p));
        assert!(close(
            a.turn(p),
            [c * 0.3 + s * 1.7, s * 0.3 - c * 1.7, 2.2]
        ));
    }

    fn rod(n: usize, at: [f64; 3], along: [f64; 3]) -> Vec<[f64; 3]> {
        (0..n)
            .flat_map(|i| {
                (0..3).flat_map(move |y| {
                    (0..3).map(move |z| {
                        let s = i as f64;
                        [
                            at[0] + s * along[0],
                            at[1] + s * along[1] + y as f64,
                            at[2] + s * along[2] + z as f64,
                        ]
                    })
                })
            })
            .collect()
    }

    #[test]
    fn kabsch_recovers_a_rigid_motion() {
        let from = rod(8, [0.0; 3], [1.0, 0.0, 0.0]);
        let (c, s) = (0.3f64.cos(), 0.3f64.sin());
        let truth = Rigid {
            rotation: [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
            translation: [1.0, -2.0, 0.5],
        };
        let to: Vec<[f64; 3]> = from.iter().map(|p| truth.apply(*p)).collect();
        let found = kabsch(&from, &to).unwrap_or(Rigid::IDENTITY);
        for (a, b) in from.iter().map(|p| found.apply(*p)).zip(&to) {
            assert!((0..3).all(|k| (a[k] - b[k]).abs() < 1e-9));
        }
    }

    #[test]
    fn a_part_moved_into_the_body_fits_worse_than_one_moved_where_it_went() {
        // A block (label 0) and a rod (label 1) out of its side along x; both move 4 voxels
        // along x, so that the block now fills where the rod was. Matched to every voxel, the
        // rod left where it was fits as well as the rod moved with the body; matched surface
        // to surface, it does not.
        let frame = |dx: f64| {
            let mut points = Vec::new();
            let mut labels = Vec::new();
            for x in 0..12 {
                for y in 0..8 {
                    for z in 0..8 {
                        let rod = x >= 8;
                        if !rod || ((3..6).contains(&y) && (3..6).contains(&z)) {
                            points.push([x as f64 + dx, y as f64, z as f64]);
                            labels.push(i32::from(rod));
                        }
                    }
                }
            }
            (points, labels)
        };
        let surface = |points: &[[f64; 3]]| {
            let near = protseg_graph::Geometry::new(points)
                .touching()
                .map(on_surface)
                .unwrap_or_else(|e| panic!("{e}"));
            assert!(near.iter().any(|s| !s) && near.iter().any(|s| *s));
            near
        };
        let (first, labels) = frame(0.0);
        let (second, truth) = frame(4.0);
        let mut tracker =
            RigidCarry::start(&first, &labels, &surface(&first)).unwrap_or_else(|e| panic!("{e}"));
        let next = tracker
            .step(&second, 1.0, &surface(&second))
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(next, truth);
        // Flags that do not match the points are an error.
        assert!(tracker.step(&second, 1.0, &[true]).is_err());
    }

    #[test]
    fn two_rods_keep_their_labels_as_one_moves() {
        let a = rod(10, [0.0; 3], [1.0, 0.0, 0.0]);
        let b = rod(10, [0.0, 10.0, 0.0], [1.0, 0.0, 0.0]);
        let first: Vec<[f64; 3]> = a.iter().chain(&b).copied().collect();
        let labels: Vec<i32> = (0..first.len())
            .map(|i| if i < a.len() { 4 } else { 9 })
            .collect();
        let surface = vec![true; first.len()];
        let mut tracker =
            RigidCarry::start(&first, &labels, &surface).unwrap_or_else(|e| panic!("{e}"));
        // The second rod slides by two voxels along itself and one across.
        let moved: Vec<[f64; 3]> = b.iter().map(|p| [p[0] + 2.0, p[1] + 1.0, p[2]]).collect();
        let second: Vec<[f64; 3]> = a.iter().chain(&moved).copied().collect();
        let next = tracker
            .step(&second, 1.0, &surface)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(next, labels);
    }
}
