//! Branch terminations, the number of clusters and seeded k-wise clustering of an embedded
//! cloud (docs/method.md 2 and 3; the paper's sections 3.1 and 3.2).
//!
//! - [`find_tips`]: each embedded point whose neighbours all project on one side of it along
//!   their best line is a *termination*; terminations group into *tips*; the number of
//!   clusters is `tips + 1` (the torso, seeded by [`torso_seed`]).
//! - [`cluster`]: a seeded partition into as many clusters as seeds, by k-wise (hypergraph)
//!   clustering (d-tuples sampled inside neighbourhoods, affinity `exp(-vol / sigma)` of the
//!   simplex they span, clique averaging, normalised spectral clustering, k-means from the
//!   seeds), or by seeded k-means or k-lines for comparison.
//!
//! How the three methods compare on 105 synthetic stars (m = 2..8 noisy segments from a common
//! centre in `R^d`, d = 2..6, uneven lengths and densities; seeds at the detected tips, over
//! the 103 stars where they are exact): `cargo test --release -p protseg-kwise --test stars --
//! --nocapture star_segments` (times with the test run alone).
//!
//! | method | mean adjusted Rand index | stars below 0.95 | mean time |
//! | --- | --- | --- | --- |
//! | k-wise | 0.999 | 0 | 41.2 ms |
//! | k-wise without the branch refinement | 0.974 | 13 | 39.2 ms |
//! | seeded k-means | 0.556 | | 0.6 ms |
//! | k-lines | 0.923 | | 2.7 ms |
//!
//! k-wise is the only one that also cuts two opposite branches through the centre (collinear,
//! so one line for k-lines). Its spectral step alone mixes the points next to the centre
//! (all its errors lay within 0.8 of the centre, on segments 1 to 2 long that start at 0.12:
//! near the junction every tuple is small, whichever branches it spans); the branch
//! refinement that follows it ([`ClusterOptions::branch_rounds`]) cuts there by the branches'
//! segments. In the plane it uses triples (the 1-volume of a pair is its length, which
//! measures no collinearity): pairs left 21 stars below 0.95.
//!
//! How the refinement's two constants move the stars and the k-wise consistency of the track
//! crate's fixtures (its table; wave, jumping-jack, surf and quadruped stay at 0.993, 0.987,
//! 0.988 and 0.892 throughout; measured before the neighbourhood-mean start below, which
//! leaves the stars and this table's defaults as they were):
//!
//! | [`BRANCH_ELONGATION`], [`BRANCH_TUBE`] | stars below 0.95 | walk | clap | arm-to-torso | wake-up | hand |
//! | --- | --- | --- | --- | --- | --- | --- |
//! | no refinement | 13 | 0.928 | 0.914 | 0.939 | 0.909 | 0.596 |
//! | 3, 5 | 0 | 0.971 | 0.911 | 0.936 | 0.912 | 0.530 |
//! | 5, 5 (the defaults) | 0 | 0.965 | 0.915 | 0.936 | 0.912 | 0.606 |
//! | 10, 5 | 2 | 0.929 | 0.915 | 0.939 | 0.912 | 0.596 |
//! | 5, 3 | 1 | 0.965 | 0.915 | 0.936 | 0.912 | 0.596 |
//! | 5, no tube | 0 | 0.965 | 0.915 | 0.936 | 0.912 | 0.606 |
//!
//! Without the tube the fixtures, the stars and the 49,654-point embedded walk of `cargo
//! xtask bench clustering` do as well. It is a guard: on that walk's sample, when the spectral
//! k-means still started from single rows and had left one limb's cluster a single point, one
//! leg's segment crept along the other's points round after round without it (ARI against the
//! `limbs` 0.767 to 0.685; with a tube of 5, 8 or 12 it stayed at 0.767). Every cluster
//! refined as a segment, whatever its shape, takes the torso's points into the limbs (walk
//! 0.701, hand 0.501).
//!
//! Tuples per point (`PROTSEG_KWISE_TUPLES=N` with the command above): the mean ARI is 1.000
//! at 4, 0.999 at 12, 0.999 at 24 (the default) and 0.999 at 48, for 22, 31, 43 and 66 ms,
//! with no star below 0.95 (before the branch refinement: 19, 17, 13 and 16 stars): past a
//! few tuples the clique averages have settled, and 24 leaves a margin for clouds with uneven
//! density.
//!
//! Clouds of more than 5,000 points (`max_points` of [`TipOptions`] and [`ClusterOptions`])
//! are searched for tips and clustered on a uniform random sample of 5,000, and every other
//! point takes the cluster of its nearest sampled point. On a 49,654-point embedded walk the
//! stage takes 0.35 s sampled against 11.3 s on every point, with the same 5 tips and an
//! adjusted Rand index against the fixture's `limbs` of 0.862 sampled and 0.838 on every point
//! (0.832 and 0.825 on a 14,949-point one; `cargo xtask bench clustering`, which prints both).
//! The spectral k-means starts from the mean row of each seed's neighbourhood: from the row
//! of the single point nearest the seed, that sample's partition left one limb's cluster a
//! single point (ARI 0.767). On 24 stars of eight times the sweep's density the sample finds
//! the exact tips 17 times and cuts at ARI 0.95 or more 17 times, every point 14 and 13 times
//! (the `dense_stars` test of `tests/stars.rs`).
//!
//! ```
//! use protseg_kwise::{Cloud, ClusterOptions, TipOptions, cluster, find_tips};
//! // Three segments from a common centre in the plane.
//! let mut coords = Vec::new();
//! for (dx, dy) in [(1.0, 0.0), (-0.5, 0.87), (-0.5, -0.87)] {
//!     for i in 1..=120 {
//!         let t = i as f64 / 40.0;
//!         let wiggle = ((i * 7919) % 13) as f64 / 13.0 * 0.04;
//!         coords.extend([dx * t - dy * wiggle, dy * t + dx * wiggle]);
//!     }
//! }
//! let cloud = Cloud::new(&coords, 2).unwrap();
//! let branches = find_tips(&cloud, &TipOptions::default()).unwrap();
//! assert_eq!(branches.tips.len(), 3);
//! let seeds: Vec<Vec<f64>> = branches.tips.iter().map(|t| cloud.point(t.point).to_vec()).collect();
//! let parts = cluster(&cloud, &seeds, &ClusterOptions::default()).unwrap();
//! assert_eq!(parts.sizes.len(), 3);
//! ```

mod branch;
mod cloud;
mod cluster;

pub use branch::{Branches, Tip, TipOptions, find_tips, torso_seed};
pub use cloud::Cloud;
pub use cluster::{BRANCH_ELONGATION, BRANCH_TUBE, ClusterOptions, Clustering, Partition, cluster};

/// What can go wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// Coordinates that are not points of the stated dimension, or not finite.
    #[error("{0}")]
    Shape(String),
    /// Too few points for the neighbourhoods the method needs.
    #[error("{0} embedded points are too few to find branches or clusters")]
    TooFewPoints(usize),
    /// No seed was given.
    #[error("clustering needs at least one seed")]
    NoSeeds,
    /// A neighbourhood search failed.
    #[error(transparent)]
    Graph(#[from] protseg_graph::Error),
    /// The spectral step's eigensolver failed.
    #[error("spectral clustering: {0}")]
    Eigen(#[from] protseg_linalg::Error),
}
