//! Synthetic articulated bodies with ground truth, for testing and measuring protseg.
//!
//! The paper's first experiment (section 4.1) segments synthetic sequences of a kinematic
//! human whose voxels carry the label of the link that generated them. This crate builds
//! such sequences: a [`Body`] is a tree of rigid links, each a union of solid capsules and
//! ellipsoids; a [`Motion`] interpolates keyframed joint angles; [`generate`] voxelises every
//! frame on a regular grid, labels each voxel with its closest generating link, counts the
//! visible protrusions, applies the requested [`Corruptions`] and returns the frames with
//! their [`Manifest`](protseg_voxel::fixture::Manifest).
//!
//! Models: a 15-link human (seven motions), a 16-link hand opening and closing, and a
//! 17-link quadruped walking, so that nothing downstream is tuned to one body.
//!
//! ```
//! use protseg_body::{Spec, generate};
//! let mut spec = Spec::new("walk");
//! spec.height = 40;
//! spec.frames = Some(2);
//! let seq = generate(&spec).unwrap();
//! assert_eq!(seq.frames.len(), 2);
//! assert_eq!(seq.manifest.links.len(), 15);
//! assert_eq!(seq.manifest.visible_protrusions[0], 5);
//! ```
//!
//! Everything is deterministic: the same [`Spec`] gives the same frames, bit for bit.

pub mod actions;
pub mod contact;
pub mod corrupt;
pub mod grid;
pub mod hand;
pub mod human;
pub mod model;
pub mod motion;
pub mod quadruped;
pub mod rng;
pub mod sequence;
pub mod shape;

pub use actions::{ActionSpec, Set, action_set};
pub use corrupt::{Corruption, Corruptions};
pub use model::{Body, Pose};
pub use motion::{Motion, Style};
pub use sequence::{
    FIXTURES, Generated, Spec, Up, VALIDATION_IN_TESTS, Variation, generate, validation_set,
};

/// What can go wrong when asking for a sequence.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// No fixture of that name.
    #[error(
        "unknown fixture '{0}' (known: walk, wave, clap, wake-up, jumping-jack, surf, arm-to-torso, hand, quadruped)"
    )]
    UnknownFixture(String),
    /// The specification cannot be generated.
    #[error("{0}")]
    Spec(String),
}
