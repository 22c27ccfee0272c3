//! A protseg run's configuration and its directory: the options of a segmentation, checked
//! once ([`config`]), what each method carries between frames ([`snapshot`]), the files of a
//! run directory and how it resumes ([`run_dir`]), and the one overwrite rule ([`target`]).
//!
//! Deliberately segments nothing: the driver (`protseg`) runs the frame loop and writes
//! through here; the commands that read a finished run (`protseg-report`'s render, view,
//! export and scores, the classifier, the Python package) read through here.

pub mod config;
pub mod run_dir;
pub mod snapshot;
pub mod target;

/// The version of protseg that writes the files.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// What can go wrong with a run.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Unusable options or an output directory that holds something else.
    #[error("{0}")]
    Usage(String),
    /// A configuration the checks refuse.
    #[error(transparent)]
    Config(#[from] crate::config::Error),
    /// A file could not be read or written.
    #[error(transparent)]
    Voxel(#[from] protseg_voxel::Error),
    /// Every frame failed.
    #[error("no frame could be segmented; the first failure: {0}")]
    AllFailed(String),
}
