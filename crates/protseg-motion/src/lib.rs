//! Motion capture from a segmentation (docs/method.md 10): what the tracked parts do, frame by
//! frame, in the forms motion-analysis tools read.
//!
//! - [`poses`]: each part's rigid pose in every frame, relative to the frame where it was
//!   first seen (trimmed ICP of those first voxels onto the part's voxels now), with the fit's
//!   residual in voxels.
//! - [`skeleton`]: the joint tree of the first frame's stick model ([`protseg_model::Model`]),
//!   rooted at the part most others join, its joints fitted to every frame's contacts, and the
//!   angle at each joint over time.
//! - [`bvh`]: that skeleton animated by the poses, as a BVH file.
//!
//! Knows nothing of files or runs: points, labels and poses in, rows and text out.

pub mod bvh;
pub mod poses;
pub mod skeleton;

pub use poses::{PartPose, PoseTracker};
pub use protseg_carry::rigid::Rigid;
pub use skeleton::{Joint, Skeleton};

/// What can go wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// The neighbourhood search refused the points (a non-finite coordinate).
    #[error(transparent)]
    Graph(#[from] protseg_graph::Error),
    /// The stick model could not be recovered, or the frame is not one (points and labels
    /// that differ in number, a pitch that is not a positive number).
    #[error(transparent)]
    Model(#[from] protseg_model::Error),
    /// Nothing to build a skeleton from.
    #[error("{0}")]
    NoSkeleton(String),
}
