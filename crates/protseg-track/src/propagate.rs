//! Propagation: the previous frame's 3-D centroids placed in this frame's embedding
//! (docs/method.md 4; the paper's section 3.3).
//!
//! Takes the frame's points, the live clusters' 3-D centroids and the LLE parameters; returns
//! the embedding and one embedded position per live cluster, in the order of
//! [`crate::State::live`]. With [`crate::Propagation::Append`] (the paper's way) the centroids are
//! appended to the points and embedded with them; with [`crate::Propagation::Extend`], or for
//! a centroid that fell outside the largest component, they are placed by out-of-sample
//! extension. Deliberately does not cluster or decide anything about identities.

use crate::{Error, Propagation, Tracker};
use protseg_lle::{Embedding, Params, embed, extend};

impl Tracker {
    /// The embedding of the frame (with the previous 3-D centroids appended when propagating
    /// by appending) and the embedded position of each previous centroid.
    pub(crate) fn embed_with_seeds(
        &self,
        points: &[[f64; 3]],
        params: &Params,
    ) -> Result<(Embedding, Vec<Vec<f64>>), Error> {
        let previous: Vec<[f64; 3]> = self.state.live.iter().map(|(_, p)| *p).collect();
        let append = self.options.propagation == Propagation::Append && !previous.is_empty();
        let embedding = if append {
            let mut extended = points.to_vec();
            extended.extend_from_slice(&previous);
            embed(&extended, params)?
        } else {
            embed(points, params)?
        };
        let propagated = self.place_previous(points, &embedding, &previous, params)?;
        Ok((embedding, propagated))
    }

    /// The embedding of each previous 3-D centroid in this frame's embedding.
    fn place_previous(
        &self,
        points: &[[f64; 3]],
        embedding: &Embedding,
        previous: &[[f64; 3]],
        params: &Params,
    ) -> Result<Vec<Vec<f64>>, Error> {
        if previous.is_empty() {
            return Ok(Vec::new());
        }
        let dims = embedding.dims;
        let append = self.options.propagation == Propagation::Append;
        let appended = |j: usize| {
            let row = embedding.row_of.get(points.len() + j).copied().flatten();
            row.filter(|_| append)
        };
        // Extension for every seed not appended (or appended outside the largest component),
        // in one search over the embedded input points.
        let missing: Vec<usize> = (0..previous.len())
            .filter(|&j| appended(j).is_none())
            .collect();
        let mut placed = Vec::new();
        if !missing.is_empty() {
            let mut reference = Vec::new();
            let mut rows = Vec::new();
            for (i, row) in embedding.rows().take_while(|&(i, _)| i < points.len()) {
                reference.push(points[i]);
                rows.extend_from_slice(embedding.row(row));
            }
            let new: Vec<[f64; 3]> = missing.iter().map(|&j| previous[j]).collect();
            let k = params.k.min(reference.len());
            placed = extend(&reference, &rows, dims, &new, k, params.reg)?;
        }
        let mut out = Vec::with_capacity(previous.len());
        let mut next = 0;
        for j in 0..previous.len() {
            match appended(j) {
                Some(r) => out.push(embedding.row(r as usize).to_vec()),
                None => {
                    out.push(placed[next * dims..(next + 1) * dims].to_vec());
                    next += 1;
                }
            }
        }
        Ok(out)
    }
}
