//! protseg: model-free, temporally coherent protrusion segmentation of moving 3-D articulated
//! bodies, after Cuzzolin, Mateus and Horaud, *Robust Temporally Coherent Laplacian Protrusion
//! Segmentation of 3D Articulated Bodies*.
//!
//! This crate composes the stages, each a crate of its own that is useful alone:
//!
//! | stage | crate |
//! | --- | --- |
//! | voxel and fixture I/O | [`voxel`] |
//! | neighbourhood graphs | [`graph`] |
//! | sparse factorisation and eigen-solves | [`linalg`] |
//! | locally linear embedding | [`lle`] |
//! | branch terminations, k-wise clustering | [`kwise`] |
//! | propagation, merge and split | [`track`] |
//! | the default's carrying: labels moved, refitted, naming the parts | [`carry`] |
//! | scores | [`eval`] |
//! | competing methods (EM, ISOMAP, transfer alone) | [`baselines`] |
//! | synthetic bodies with ground truth | [`body`] |
//! | stick models: ellipsoids, joints | [`model`] |
//! | actions from the parts' trajectories | [`action`] |
//! | pictures | [`render`] |
//!
//! The `protseg` binary is the command line over them; see `protseg --help`.

pub use protseg_action as action;
pub use protseg_baselines as baselines;
pub use protseg_body as body;
pub use protseg_carry as carry;
pub use protseg_eval as eval;
pub use protseg_graph as graph;
pub use protseg_kwise as kwise;
pub use protseg_linalg as linalg;
pub use protseg_lle as lle;
pub use protseg_model as model;
pub use protseg_render as render;
pub use protseg_track as track;
pub use protseg_voxel as voxel;

pub mod actions;
pub mod cli;
pub mod method;
pub mod segment;

pub use protseg_report::{export, motion, motion_scores, pictures, report, viewer};
pub use protseg_run::{VERSION, config, run_dir, target};
