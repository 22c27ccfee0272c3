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
    /// Every frame failed: `first` is the first failure, `input` whether every failure was
    /// the input's (status 2) rather than a solver's, `left` what the run left behind.
    #[error("no frame could be segmented; the first failure: {first}; {left}")]
    AllFailed {
        /// The first frame's error.
        first: String,
        /// Whether the failures were the frames' (too small, degenerate) and not a solver's.
        input: bool,
        /// What was kept or removed.
        left: String,
    },
    /// `--resume` on a run that is finished, with the same options and frames: nothing to do.
    #[error("{0}")]
    Finished(String),
    /// A frame that could not be read or written stopped the run.
    #[error("{source}; {left}")]
    Stopped {
        /// Why.
        source: Box<Error>,
        /// What the run left behind, and how to go on.
        left: String,
    },
}
