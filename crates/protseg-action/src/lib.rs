//! Action recognition from the trajectories of tracked body parts (the paper's section 5
//! proposes them as features): hidden Markov models with Gaussian emissions ([`hmm`]) and,
//! as the baseline, nearest neighbours under dynamic time warping ([`dtw`]).
//!
//! A sequence is a list of frames, each a feature vector of the same length: [`features`]
//! makes them from the parts' centroids; [`classify`] trains and applies the classifiers.

pub mod classify;
pub mod dtw;
pub mod features;
pub mod hmm;

/// What can go wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// No sequence, or a sequence without frames.
    #[error("{0}")]
    Empty(String),
    /// Feature vectors of different lengths, or a model of another dimension.
    #[error("{0}")]
    Dimension(String),
    /// A non-finite feature or parameter.
    #[error("{0}")]
    NotFinite(String),
}

/// Checks that `sequences` are non-empty, finite and all of dimension `dim` (the first
/// frame's when `None`); returns the dimension.
pub fn check(sequences: &[&[Vec<f64>]], dim: Option<usize>) -> Result<usize, Error> {
    let first = sequences
        .iter()
        .find_map(|s| s.first())
        .ok_or_else(|| Error::Empty("no frames to learn or score".into()))?;
    let dim = dim.unwrap_or(first.len());
    for (i, s) in sequences.iter().enumerate() {
        if s.is_empty() {
            return Err(Error::Empty(format!("sequence {i} has no frames")));
        }
        for (t, x) in s.iter().enumerate() {
            if x.len() != dim {
                return Err(Error::Dimension(format!(
                    "sequence {i}, frame {t}: {} features where {dim} are expected",
                    x.len()
                )));
            }
            if x.iter().any(|v| !v.is_finite()) {
                return Err(Error::NotFinite(format!(
                    "sequence {i}, frame {t}: a feature is not a finite number"
                )));
            }
        }
    }
    Ok(dim)
}
