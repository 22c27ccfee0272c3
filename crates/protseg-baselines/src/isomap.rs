//! ISOMAP (Tenenbaum, de Silva and Langford 2000): geodesic distances along the k-NN graph,
//! then classical multidimensional scaling, by landmarks (de Silva and Tenenbaum 2004) so that
//! no N x N matrix is formed. With as many landmarks as points it is exactly classical MDS, as
//! scikit-learn's `Isomap` computes it (the tests compare the two).

use crate::Error;
use nalgebra::{DMatrix, SymmetricEigen};
use protseg_graph::{Neighbours, components, geodesic_distances, knn};

/// An ISOMAP embedding.
#[derive(Debug, Clone, PartialEq)]
pub struct Isomap {
    /// Dimension.
    pub dims: usize,
    /// Row-major coordinates of the embedded points.
    pub coords: Vec<f64>,
    /// For each input point its row, or `None` outside the largest connected component.
    pub row_of: Vec<Option<u32>>,
    /// The eigenvalues of the landmarks' doubly-centred squared-distance matrix, descending.
    pub eigenvalues: Vec<f64>,
}

/// Options of [`isomap`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IsomapOptions {
    /// Neighbours per point of the graph.
    pub k: usize,
    /// Dimension of the embedding.
    pub dims: usize,
    /// Most landmarks (all points when there are fewer).
    pub landmarks: usize,
}

impl Default for IsomapOptions {
    fn default() -> Self {
        IsomapOptions {
            k: 12,
            dims: 3,
            landmarks: 256,
        }
    }
}

/// The ISOMAP embedding of the largest connected component of `points`. Landmarks are chosen
/// by farthest-point sampling along the graph from the component's first point, so the
/// result is deterministic.
pub fn isomap(points: &[[f64; 3]], options: &IsomapOptions) -> Result<Isomap, Error> {
    let all = knn(points, options.k)?;
    let (component, sizes) = components(&all);
    let largest = (0..sizes.len())
        .max_by(|&a, &b| sizes[a].cmp(&sizes[b]).then(b.cmp(&a)))
        .unwrap_or(0);
    let keep: Vec<bool> = component.iter().map(|&c| c as usize == largest).collect();
    let kept: Vec<[f64; 3]> = points
        .iter()
        .zip(&keep)
        .filter(|(_, k)| **k)
        .map(|(p, _)| *p)
        .collect();
    let n = kept.len();
    if n <= options.dims + 1 {
        return Err(Error::Fit(format!(
            "the largest connected component has {n} points, too few for an embedding of dimension {}",
            options.dims
        )));
    }
    let nb: Neighbours = if sizes.len() == 1 {
        all
    } else {
        all.restrict(&keep)
    };
    let l = options.landmarks.clamp(options.dims + 1, n);
    // Farthest-point sampling: each landmark's distances are needed anyway.
    let mut landmarks = Vec::with_capacity(l);
    let mut distances: Vec<Vec<f64>> = Vec::with_capacity(l);
    let mut nearest = vec![f64::INFINITY; n];
    let mut next = 0usize;
    for _ in 0..l {
        let d = geodesic_distances(&kept, &nb, &[next]);
        for (m, x) in nearest.iter_mut().zip(&d) {
            *m = m.min(*x);
        }
        landmarks.push(next);
        distances.push(d);
        next = (0..n)
            .max_by(|&a, &b| nearest[a].total_cmp(&nearest[b]).then(b.cmp(&a)))
            .unwrap_or(0);
    }
    // Squared geodesic distances between landmarks, doubly centred.
    let sq = DMatrix::from_fn(l, l, |a, b| {
        let x = 0.5 * (distances[a][landmarks[b]] + distances[b][landmarks[a]]);
        x * x
    });
    let column_means: Vec<f64> = (0..l).map(|b| sq.column(b).mean()).collect();
    let total_mean = column_means.iter().sum::<f64>() / l as f64;
    let centred = DMatrix::from_fn(l, l, |a, b| {
        -0.5 * (sq[(a, b)] - column_means[a] - column_means[b] + total_mean)
    });
    let eig = SymmetricEigen::new(centred);
    let mut order: Vec<usize> = (0..l).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let top: Vec<usize> = order[..options.dims].to_vec();
    if let Some(&bad) = top.iter().find(|&&c| eig.eigenvalues[c] <= 0.0) {
        return Err(Error::Fit(format!(
            "the landmark distances give only {} positive eigenvalues for {} dimensions",
            top.iter().position(|&c| c == bad).unwrap_or(0),
            options.dims
        )));
    }
    // Every point by distance-based triangulation: y = 1/2 L# (mean column - its distances).
    let mut coords = vec![0.0; n * options.dims];
    for (c, &col) in top.iter().enumerate() {
        let lambda = eig.eigenvalues[col];
        let v = eig.eigenvectors.column(col);
        // A deterministic sign: the largest-magnitude landmark entry positive.
        let mut best = 0;
        for a in 0..l {
            if v[a].abs() > v[best].abs() {
                best = a;
            }
        }
        let sign = if v[best] < 0.0 { -1.0 } else { 1.0 };
        for i in 0..n {
            let mut y = 0.0;
            for a in 0..l {
                let d = distances[a][i];
                y += v[a] * (column_means[a] - d * d);
            }
            coords[i * options.dims + c] = sign * 0.5 * y / lambda.sqrt();
        }
    }
    let mut row_of = vec![None; points.len()];
    let mut row = 0u32;
    for (i, k) in keep.iter().enumerate() {
        if *k {
            row_of[i] = Some(row);
            row += 1;
        }
    }
    Ok(Isomap {
        dims: options.dims,
        coords,
        row_of,
        eigenvalues: top.iter().map(|&c| eig.eigenvalues[c]).collect(),
    })
}
