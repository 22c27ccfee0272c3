//! Boundary refit: the labels carried onto a frame moved a few voxels towards where each part's
//! Gaussians put them.
//!
//! Carried labels keep the boundaries of the frame they started from, and a rigid motion per
//! part cannot follow a joint that bends, so the cuts drift off the joints. Time-consistent EM
//! refits its Gaussians every frame and keeps them there. The refit does the same, with a
//! guard EM lacks: only a voxel on a boundary may change, and only to a label one of its
//! touching voxels has, so that each sweep moves a boundary by at most one voxel and no part
//! can jump across the body.
//!
//! One sweep: each part's two Gaussians, one per half of the part along its main axis (a
//! limb bends at one joint, and one Gaussian for a bent arm reaches past its hand into
//! whatever the hand touches; a part too small to halve has one), each with its mean,
//! covariance and share of the voxels; each boundary voxel takes, among its own label and
//! those of the voxels touching it, the one under one of whose Gaussians (weighted by its
//! share, as in EM) it is likeliest; all voxels change at once.

use crate::Error;
use nalgebra::{Cholesky, Matrix3, Vector3};
use rayon::prelude::*;
use std::collections::BTreeMap;

/// Sweeps per frame: a boundary moves by at most this many voxels per frame.
pub const SWEEPS: usize = 2;

/// Sweeps on the frame a sequence starts from, whose boundaries are the embedding's own: as
/// many as it takes to settle (no voxel changes), within the body's largest extent in voxels
/// (`spacing`), which no boundary can cross in fewer sweeps. Settled boundaries stay where the
/// next frames' two sweeps put them; a frame left ten sweeps short of settling kept moving its
/// boundaries for the rest of the sequence, and every move counted against consistency.
pub fn start_sweeps(points: &[[f64; 3]], spacing: f64) -> usize {
    let extent = (0..3)
        .map(|a| {
            let (lo, hi) = points
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    (lo.min(p[a]), hi.max(p[a]))
                });
            hi - lo
        })
        .fold(0.0, f64::max);
    if spacing.is_nan() || spacing <= 0.0 || !extent.is_finite() {
        return SWEEPS;
    }
    ((extent / spacing).ceil() as usize).max(SWEEPS)
}

/// A part's Gaussian, ready for log-densities.
struct Part {
    mean: Vector3<f64>,
    inverse_factor: Matrix3<f64>,
    log_norm: f64,
}

impl Part {
    fn log_density(&self, p: &[f64; 3]) -> f64 {
        let z = self.inverse_factor * (Vector3::from(*p) - self.mean);
        self.log_norm - 0.5 * z.norm_squared()
    }
}

/// A Gaussian from the sums of `n` points (their sum and the sum of their outer products),
/// with `floor` added to its covariance's diagonal and `n / total` as its weight; none when the
/// covariance cannot be factorised.
fn gaussian(
    n: f64,
    sum: Vector3<f64>,
    outer: Matrix3<f64>,
    floor: f64,
    total: f64,
) -> Option<Part> {
    let mean = sum / n;
    let cov = outer / n - mean * mean.transpose() + Matrix3::identity() * floor;
    let l_factor = Cholesky::new(cov)?.l();
    let inverse_factor = l_factor.try_inverse()?;
    let log_det: f64 = (0..3).map(|a| l_factor[(a, a)].ln()).sum::<f64>() * 2.0;
    let log_norm = (n / total).ln() - 0.5 * log_det;
    Some(Part {
        mean,
        inverse_factor,
        log_norm,
    })
}

/// The count, sum and sum of outer products of a set of points.
type Sums = (f64, Vector3<f64>, Matrix3<f64>);

/// Each labelled part's Gaussians, with `floor` added to their covariances' diagonals: one
/// per half of the part along its main axis (a part of fewer than twice [`HALF_VOXELS`] voxels
/// has one for the whole).
fn parts(points: &[[f64; 3]], labels: &[i32], floor: f64) -> BTreeMap<i32, Vec<Part>> {
    let add = |s: &mut Sums, x: Vector3<f64>| {
        s.0 += 1.0;
        s.1 += x;
        s.2 += x * x.transpose();
    };
    let zero = || (0.0, Vector3::zeros(), Matrix3::zeros());
    let mut sums: BTreeMap<i32, Sums> = BTreeMap::new();
    for (p, &l) in points.iter().zip(labels) {
        if l >= 0 {
            add(sums.entry(l).or_insert_with(zero), Vector3::from(*p));
        }
    }
    let total: f64 = sums.values().map(|s| s.0).sum();
    let half = HALF_VOXELS as f64;
    // Each part's mean and main axis.
    let axes: BTreeMap<i32, (Vector3<f64>, Vector3<f64>)> = sums
        .iter()
        .filter(|(_, s)| s.0 >= 2.0 * half)
        .map(|(&l, s)| {
            let mean = s.1 / s.0;
            let cov = s.2 / s.0 - mean * mean.transpose();
            let eigen = cov.symmetric_eigen();
            let axis = eigen
                .eigenvectors
                .column(eigen.eigenvalues.imax())
                .into_owned();
            (l, (mean, axis))
        })
        .collect();
    let mut split: BTreeMap<(i32, bool), Sums> = BTreeMap::new();
    for (p, &l) in points.iter().zip(labels) {
        if let Some((mean, axis)) = axes.get(&l) {
            let x = Vector3::from(*p);
            add(
                split
                    .entry((l, axis.dot(&(x - mean)) > 0.0))
                    .or_insert_with(zero),
                x,
            );
        }
    }
    sums.into_iter()
        .map(|(l, whole)| {
            let pieces: Vec<Sums> = [false, true]
                .iter()
                .filter_map(|side| split.get(&(l, *side)).copied())
                .filter(|s| s.0 >= half)
                .collect();
            let pieces = if pieces.len() == 2 {
                pieces
            } else {
                vec![whole]
            };
            let gaussians = pieces
                .into_iter()
                .filter_map(|(n, sum, outer)| gaussian(n, sum, outer, floor, total))
                .collect();
            (l, gaussians)
        })
        .collect()
}

/// The fewest voxels of a part's half that gets a Gaussian of its own: the transfer's fewest
/// voxels of a piece moved on its own, for the same reason (fewer do not pin it down).
pub const HALF_VOXELS: usize = crate::rigid::PIECE_VOXELS;

/// Refits the boundaries of `labels` (one per point, `-1` for none, which never changes) for
/// `sweeps` sweeps; `touching` lists each point's touching points and `spacing` is the voxel
/// pitch (a voxel's own spread, `spacing² / 12` per axis, floors every covariance). Returns
/// how many voxels changed label, or an error when `labels` or `touching` do not have one entry
/// per point or a touching index is out of range.
pub fn refit(
    points: &[[f64; 3]],
    touching: &[Vec<u32>],
    spacing: f64,
    labels: &mut [i32],
    sweeps: usize,
) -> Result<usize, Error> {
    let n = points.len();
    if labels.len() != n || touching.len() != n {
        return Err(Error::Fit(format!(
            "{n} points, {} labels and {} touching lists",
            labels.len(),
            touching.len()
        )));
    }
    if touching.iter().flatten().any(|&j| j as usize >= n) {
        return Err(Error::Fit(format!(
            "a touching index beyond the {n} points"
        )));
    }
    let floor = spacing * spacing / 12.0;
    let mut changed = 0;
    for _ in 0..sweeps {
        let gaussians = parts(points, labels, floor);
        let current: &[i32] = labels;
        let next: Vec<i32> = (0..points.len())
            .into_par_iter()
            .map(|i| {
                let own = current[i];
                let density = |parts: &Vec<Part>| {
                    parts
                        .iter()
                        .map(|g| g.log_density(&points[i]))
                        .fold(f64::NEG_INFINITY, f64::max)
                };
                let Some(mine) = gaussians.get(&own).filter(|g| !g.is_empty()) else {
                    return own;
                };
                let mut best = (own, density(mine));
                for &j in &touching[i] {
                    let l = current[j as usize];
                    if l < 0 || l == own || l == best.0 {
                        continue;
                    }
                    if let Some(g) = gaussians.get(&l).filter(|g| !g.is_empty()) {
                        let d = density(g);
                        if d > best.1 {
                            best = (l, d);
                        }
                    }
                }
                best.0
            })
            .collect();
        let moved = next
            .iter()
            .zip(labels.iter())
            .filter(|(a, b)| a != b)
            .count();
        labels.copy_from_slice(&next);
        changed += moved;
        if moved == 0 {
            break;
        }
    }
    Ok(changed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_boundary_moves_towards_where_two_parts_meet_one_voxel_a_sweep() {
        // A thick slab (x < 10) and a thin rod along x (x >= 10), with the rod's first three
        // slices labelled as the slab's.
        let mut points = Vec::new();
        let mut truth = Vec::new();
        for x in 0..20 {
            let half = if x < 10 { 4 } else { 1 };
            for y in -half..=half {
                for z in -half..=half {
                    points.push([x as f64, y as f64, z as f64]);
                    truth.push(i32::from(x >= 10));
                }
            }
        }
        let touching = protseg_graph::Geometry::new(&points)
            .touching()
            .map(<[Vec<u32>]>::to_vec)
            .unwrap_or_else(|e| panic!("{e}"));
        let start: Vec<i32> = points.iter().map(|p| i32::from(p[0] >= 13.0)).collect();
        let wrong = |labels: &[i32]| labels.iter().zip(&truth).filter(|(a, b)| a != b).count();
        // One sweep changes only voxels that touched the other part: the slice x = 12.
        let mut labels = start.clone();
        refit(&points, &touching, 1.0, &mut labels, 1).unwrap_or_else(|e| panic!("{e}"));
        for ((p, &l), &s) in points.iter().zip(&labels).zip(&start) {
            assert!(l == s || p[0] == 12.0, "{p:?} changed in the first sweep");
        }
        // The rod's Gaussian is the likelier for the rod's first slices, the slab's for the
        // slab: the boundary moves back towards x = 10 (the Gaussians of the two parts, not
        // their shapes, say where: it need not reach it).
        let mut labels = start.clone();
        assert!(
            refit(&points, &touching, 1.0, &mut labels, 4).unwrap_or_else(|e| panic!("{e}")) > 0
        );
        assert!(
            3 * wrong(&labels) <= 2 * wrong(&start),
            "{} wrong",
            wrong(&labels)
        );
        assert!(labels.iter().zip(&truth).all(|(l, t)| l == t || *t == 1));
        // Unlabelled voxels stay so.
        let mut none = vec![-1; points.len()];
        assert_eq!(refit(&points, &touching, 1.0, &mut none, 2), Ok(0));
        // Labels that do not match the points are an error, not a panic.
        assert!(refit(&points, &touching, 1.0, &mut none[1..], 2).is_err());
    }

    #[test]
    fn a_part_of_two_halves_worth_of_voxels_gets_a_gaussian_per_half() {
        // A rod along x of 2 * HALF_VOXELS voxels (label 0) and one of fewer (label 1).
        let n = 2 * HALF_VOXELS;
        let mut points: Vec<[f64; 3]> = (0..n).map(|x| [x as f64, 0.0, 0.0]).collect();
        points.extend((0..n - 1).map(|x| [x as f64, 5.0, 0.0]));
        let labels: Vec<i32> = (0..points.len()).map(|i| i32::from(i >= n)).collect();
        let gaussians = parts(&points, &labels, 1.0 / 12.0);
        assert_eq!(gaussians[&0].len(), 2);
        assert_eq!(gaussians[&1].len(), 1);
        // Each half's mean is the middle of its half.
        let mut means: Vec<f64> = gaussians[&0].iter().map(|g| g.mean[0]).collect();
        means.sort_by(f64::total_cmp);
        let quarter = (n as f64 - 1.0) / 4.0;
        assert!((means[0] - quarter).abs() < 1.0 && (means[1] - 3.0 * quarter).abs() < 1.0);
    }

    #[test]
    fn the_first_frame_settles_within_the_bodys_extent_in_voxels() {
        let rod: Vec<[f64; 3]> = (0..40).map(|x| [x as f64 * 0.5, 0.0, 0.0]).collect();
        assert_eq!(start_sweeps(&rod, 0.5), 39);
        // Nothing to measure by: the carried frames' sweeps.
        assert_eq!(start_sweeps(&rod, 0.0), SWEEPS);
        assert_eq!(start_sweeps(&[], 1.0), SWEEPS);
    }
}
