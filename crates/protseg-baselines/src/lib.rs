//! The competing methods the paper measures against (docs/method.md 7; the paper's section 4.1),
//! made time-consistent the same way:
//!
//! - [`EmTracker`]: a Gaussian mixture in 3-D fitted by EM ([`em`]), each frame's fit started
//!   from the previous frame's means, covariances and weights.
//! - [`IsomapTracker`]: geodesic k-NN distances and classical MDS ([`mod@isomap`]), then k-means
//!   in the embedding seeded from the previous frame's 3-D centroids, propagated by appending
//!   them to the frame as our method does.
//!
//! - [`TransferTracker`]: no embedding at all: each part of the previous frame moved rigidly
//!   by trimmed ICP, each voxel labelled as the nearest moved voxel, the boundaries refitted
//!   (`protseg-carry`, the default's carrying stage, run alone). Not one of the paper's
//!   competitors: it shows what the embedding adds to dense label transfer.
//!
//! All start from a given first-frame segmentation (the driver gives them ours, so all
//! methods have the same clusters at `t = 0`) and keep its ids; none merges or splits.
//!
//! ```
//! use protseg_baselines::EmTracker;
//! // Two blobs, labelled at the first frame; the second frame moves them.
//! let blob = |c: f64, shift: f64| (0..60).map(move |i| {
//!     let t = i as f64;
//!     [c + shift + (t * 0.37).sin(), (t * 0.91).cos(), (t * 0.53).sin()]
//! });
//! let first: Vec<[f64; 3]> = blob(0.0, 0.0).chain(blob(10.0, 0.0)).collect();
//! let labels: Vec<i32> = (0..120).map(|i| if i < 60 { 3 } else { 7 }).collect();
//! let mut em = EmTracker::start(&first, &labels).unwrap();
//! let second: Vec<[f64; 3]> = blob(0.0, 0.5).chain(blob(10.0, 0.5)).collect();
//! let (next, unsettled) = em.step(&second).unwrap();
//! assert!(unsettled.is_none()); // EM converged
//! assert_eq!(next[0], 3);
//! assert_eq!(next[119], 7);
//! ```

pub mod em;
pub mod isomap;

use em::{EmOptions, Mixture};
use isomap::{IsomapOptions, isomap};
use protseg_carry::{RigidCarry, carry, rigid_start, start_labels};
use protseg_graph::Geometry;
use protseg_kwise::{Cloud, ClusterOptions, Clustering, cluster};
use serde::{Deserialize, Serialize};

/// What can go wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A fit that cannot be made (too few points, degenerate covariances).
    #[error("{0}")]
    Fit(String),
    /// A neighbourhood search failed.
    #[error(transparent)]
    Graph(#[from] protseg_graph::Error),
    /// The seeded k-means failed.
    #[error(transparent)]
    Cluster(#[from] protseg_kwise::Error),
    /// Carrying the labels failed.
    #[error(transparent)]
    Carry(#[from] protseg_carry::Error),
}

/// The ids of a first-frame segmentation, ascending, and each voxel's index among them
/// (`None` for unassigned voxels).
fn index_labels(labels: &[i32]) -> (Vec<u32>, Vec<Option<usize>>) {
    let mut ids: Vec<u32> = labels
        .iter()
        .filter(|&&l| l >= 0)
        .map(|&l| l as u32)
        .collect();
    ids.sort_unstable();
    ids.dedup();
    let index = labels
        .iter()
        .map(|&l| {
            (l >= 0)
                .then(|| ids.binary_search(&(l as u32)).ok())
                .flatten()
        })
        .collect();
    (ids, index)
}

/// Time-consistent EM (docs/method.md 7): one Gaussian per cluster of the first frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EmTracker {
    ids: Vec<u32>,
    weights: Vec<f64>,
    means: Vec<[f64; 3]>,
    covariances: Vec<[[f64; 3]; 3]>,
}

impl EmTracker {
    /// Fits the first frame from its given labels (the hard-assignment moments as the
    /// starting point) and returns the tracker. Every fit uses scikit-learn's defaults
    /// ([`EmOptions::default`]).
    pub fn start(points: &[[f64; 3]], labels: &[i32]) -> Result<Self, Error> {
        let options = EmOptions::default();
        let (ids, index) = index_labels(labels);
        let (pts, idx): (Vec<[f64; 3]>, Vec<usize>) = points
            .iter()
            .zip(&index)
            .filter_map(|(p, i)| i.map(|i| (*p, i)))
            .unzip();
        if ids.is_empty() {
            return Err(Error::Fit("the first frame has no labelled voxel".into()));
        }
        let init = em::from_labels(&pts, &idx, ids.len(), options.reg_covar);
        let fit = em::fit(&pts, init, &options)?;
        Ok(EmTracker::from_mixture(ids, fit.mixture))
    }

    fn from_mixture(ids: Vec<u32>, m: Mixture) -> Self {
        EmTracker {
            ids,
            weights: m.weights,
            means: m.means,
            covariances: m.covariances,
        }
    }

    fn mixture(&self) -> Mixture {
        Mixture {
            weights: self.weights.clone(),
            means: self.means.clone(),
            covariances: self.covariances.clone(),
        }
    }

    /// The labels of the first frame's own fit.
    pub fn labels(&self, points: &[[f64; 3]]) -> Result<Vec<i32>, Error> {
        Ok(em::predict(points, &self.mixture())?
            .into_iter()
            .map(|j| self.ids[j] as i32)
            .collect())
    }

    /// Fits the next frame from the previous fit; its labels (cluster ids of the first frame)
    /// and, when EM reached its iteration limit before its log-likelihood settled, what it
    /// reached (the labels are then those of the last iteration's mixture).
    pub fn step(&mut self, points: &[[f64; 3]]) -> Result<(Vec<i32>, Option<String>), Error> {
        let options = EmOptions::default();
        let fit = em::fit(points, self.mixture(), &options)?;
        let unsettled = (!fit.converged).then(|| {
            format!(
                "EM did not converge in {} iterations (mean log-likelihood {:.6}, tolerance {:e})",
                fit.iterations, fit.lower_bound, options.tol
            )
        });
        let ids = std::mem::take(&mut self.ids);
        *self = EmTracker::from_mixture(ids, fit.mixture);
        Ok((self.labels(points)?, unsettled))
    }
}

/// Time-consistent ISOMAP (docs/method.md 7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IsomapTracker {
    /// The cluster ids and their 3-D centroids (propagated seeds).
    live: Vec<(u32, [f64; 3])>,
    k: usize,
    dims: usize,
    seed: u64,
}

impl IsomapTracker {
    /// A tracker whose first propagated seeds are `seeds` (id and 3-D point, e.g. the 3-D
    /// centroids of our method's first frame), with `k` neighbours and `dims` dimensions.
    pub fn new(seeds: Vec<(u32, [f64; 3])>, k: usize, dims: usize, seed: u64) -> Self {
        IsomapTracker {
            live: seeds,
            k,
            dims,
            seed,
        }
    }

    /// Segments the next frame: the seeds appended and embedded with it, seeded k-means in
    /// the embedding, new 3-D centroids (the voxel whose embedding is nearest to its cluster's
    /// mean). Points outside the largest connected component are `-1`.
    pub fn step(&mut self, points: &[[f64; 3]]) -> Result<Vec<i32>, Error> {
        let mut extended = points.to_vec();
        extended.extend(self.live.iter().map(|(_, p)| *p));
        let options = IsomapOptions {
            k: self.k,
            dims: self.dims,
            ..IsomapOptions::default()
        };
        let e = isomap(&extended, &options)?;
        let cloud = Cloud::new(&e.coords, e.dims)?;
        let seeds: Vec<Vec<f64>> = (0..self.live.len())
            .map(|j| {
                let row = e.row_of[points.len() + j]
                    .map_or_else(|| nearest_row(&e, points, &self.live[j].1), |r| r as usize);
                cloud.point(row).to_vec()
            })
            .collect();
        let parts = cluster(
            &cloud,
            &seeds,
            &ClusterOptions {
                clustering: Clustering::KMeans,
                seed: self.seed,
                ..ClusterOptions::default()
            },
        )?;
        let mut labels = vec![-1; points.len()];
        let mut best = vec![(f64::INFINITY, usize::MAX); self.live.len()];
        for (i, row) in e.row_of.iter().enumerate().take(points.len()) {
            let Some(r) = row else { continue };
            let j = parts.labels[*r as usize] as usize;
            labels[i] = self.live[j].0 as i32;
            let d: f64 = cloud
                .point(*r as usize)
                .iter()
                .zip(&parts.centroids[j])
                .map(|(a, b)| (a - b) * (a - b))
                .sum();
            if d < best[j].0 {
                best[j] = (d, i);
            }
        }
        for (slot, (d, i)) in self.live.iter_mut().zip(best) {
            if d.is_finite() {
                slot.1 = points[i];
            }
        }
        Ok(labels)
    }
}

/// Dense label transfer alone (the `transfer` method): the labels of a first frame carried
/// from frame to frame by per-part rigid motion and refitted to each frame's boundaries
/// ([`protseg_carry::carry`]), with no embedding after the first frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct TransferTracker(RigidCarry);

impl TransferTracker {
    /// Starts from the first frame's given labels, made ready as the default's are
    /// ([`protseg_carry::start_labels`]); returns the tracker and those labels.
    pub fn start(frame: &Geometry, labels: &[i32]) -> Result<(Self, Vec<i32>), Error> {
        let mut labels = labels.to_vec();
        start_labels(frame, &mut labels)?;
        Ok((TransferTracker(rigid_start(frame, &labels)?), labels))
    }

    /// The labels of the next frame.
    pub fn step(&mut self, frame: &Geometry) -> Result<Vec<i32>, Error> {
        let labels = carry(&mut self.0, frame)?;
        self.0.relabel(&labels)?;
        Ok(labels)
    }
}

/// The embedded row of the input point nearest (in 3-D) to `p`.
fn nearest_row(e: &isomap::Isomap, points: &[[f64; 3]], p: &[f64; 3]) -> usize {
    let d2 = |q: &[f64; 3]| protseg_graph::distance2(q, p);
    points
        .iter()
        .zip(&e.row_of)
        .filter_map(|(q, r)| r.map(|r| (d2(q), r as usize)))
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map_or(0, |(_, r)| r)
}
