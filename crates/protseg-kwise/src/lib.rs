//! Branch terminations, the number of clusters and seeded k-wise clustering of an embedded
//! cloud (METHOD.md 2 and 3; the paper's sections 3.1 and 3.2).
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
//! --ignored --nocapture`.
//!
//! | method | mean adjusted Rand index | mean time |
//! | --- | --- | --- |
//! | k-wise | 0.974 | 54.3 ms |
//! | seeded k-means | 0.556 | 0.8 ms |
//! | k-lines | 0.923 | 4.5 ms |
//!
//! k-wise is the only one that also cuts two opposite branches through the centre (collinear,
//! so one line for k-lines); but it falls below 0.95 on 13 of the 103 stars, where the
//! spectral step mixes the points next to the centre (all its errors lie within 0.8 of the
//! centre, on segments 1 to 2 long that start at 0.12: near the junction every tuple is
//! small, whichever branches it spans). In the plane it uses triples (the 1-volume of a pair
//! is its length, which measures no collinearity): pairs left 21 stars below 0.95.
//!
//! Tuples per point (`PROTSEG_KWISE_TUPLES=N` with the command above): the mean ARI is 0.973
//! at 4, 0.974 at 12, 0.974 at 24 (the default) and 0.974 at 48, for 26, 38, 54 and 83 ms,
//! with 19, 17, 13 and 16 stars below 0.95: past a few tuples the clique averages have
//! settled, and 24 leaves a margin for clouds with uneven density.
//!
//! Clouds of more than 5,000 points (`max_points` of [`TipOptions`] and [`ClusterOptions`])
//! are searched for tips and clustered on a uniform random sample of 5,000, and every other
//! point takes the cluster of its nearest sampled point. On a 49,654-point embedded walk the
//! stage takes 0.64 s sampled against 15.0 s on every point, with the same 5 tips and an
//! adjusted Rand index against the fixture's `limbs` of 0.862 sampled and 0.838 on every point
//! (`cargo xtask bench clustering`, which prints both); on 24 stars of eight times the sweep's
//! density the sample finds the exact tips 17 times and cuts at ARI 0.95 or more 14 times,
//! every point 14 and 10 times (the `dense_stars` test of `tests/stars.rs`).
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
pub use cluster::{ClusterOptions, Clustering, Method, cluster};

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
    Eigen(#[from] protseg_lle::Error),
}
