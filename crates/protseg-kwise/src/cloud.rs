//! Embedded clouds: `n` points of `R^d`, and their neighbourhoods within a radius.

use crate::Error;
use nalgebra::{DMatrix, DVector, Dyn, SymmetricEigen};
use rayon::prelude::*;

/// `n` points of `R^d`, row-major.
#[derive(Debug, Clone, Copy)]
pub struct Cloud<'a> {
    /// Coordinates, `coords[i * dims .. (i + 1) * dims]` for point `i`.
    pub coords: &'a [f64],
    /// Dimension.
    pub dims: usize,
}

impl<'a> Cloud<'a> {
    /// A cloud over `coords` with `dims` coordinates per point.
    pub fn new(coords: &'a [f64], dims: usize) -> Result<Self, Error> {
        if dims == 0 || !coords.len().is_multiple_of(dims) {
            return Err(Error::Shape(format!(
                "{} numbers are not points of dimension {dims}",
                coords.len()
            )));
        }
        if let Some(i) = coords.iter().position(|c| !c.is_finite()) {
            return Err(Error::Shape(format!(
                "point {} has a non-finite coordinate",
                i / dims
            )));
        }
        Ok(Cloud { coords, dims })
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.coords.len() / self.dims
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.coords.is_empty()
    }

    /// Point `i`.
    pub fn point(&self, i: usize) -> &'a [f64] {
        &self.coords[i * self.dims..(i + 1) * self.dims]
    }

    /// Squared distance between points `i` and `j`.
    pub fn distance2(&self, i: usize, j: usize) -> f64 {
        self.point(i)
            .iter()
            .zip(self.point(j))
            .map(|(a, b)| (a - b) * (a - b))
            .sum()
    }

    /// The first three coordinates (zero-padded), where a grid can search.
    fn projected(&self) -> Vec<[f64; 3]> {
        (0..self.len())
            .map(|i| {
                let p = self.point(i);
                [0, 1, 2].map(|a| p.get(a).copied().unwrap_or(0.0))
            })
            .collect()
    }

    /// For every point, the other points within `radius` in `R^d`, in increasing index order.
    /// Candidates come from a grid on the first three coordinates (a point within `radius` in
    /// `R^d` is within it in any projection), then the full distance decides.
    pub fn within(&self, radius: f64) -> Result<Vec<Vec<u32>>, Error> {
        let candidates = protseg_graph::within(&self.projected(), radius)?;
        let r2 = radius * radius;
        Ok(candidates
            .into_iter()
            .enumerate()
            .map(|(i, c)| {
                c.into_iter()
                    .filter(|&j| self.distance2(i, j as usize) <= r2)
                    .collect()
            })
            .collect())
    }

    /// Radius neighbourhoods that join the cloud: from `radius`, the radius grows by half, at
    /// most `max_growth` times, while the largest component of the radius graph holds less
    /// than `fraction` of the points (LLE can collapse a limb's cross-sections into slices
    /// farther apart than the first radius).
    pub(crate) fn within_joined(
        &self,
        mut radius: f64,
        fraction: f64,
        max_growth: usize,
    ) -> Result<Joined, Error> {
        let mut near = self.within(radius)?;
        let (mut component, mut sizes) = components(&near);
        for _ in 0..max_growth {
            if sizes.iter().max().copied().unwrap_or(0) as f64 >= fraction * self.len() as f64 {
                break;
            }
            radius *= 1.5;
            near = self.within(radius)?;
            (component, sizes) = components(&near);
        }
        Ok(Joined {
            radius,
            near,
            component,
            sizes,
        })
    }

    /// A uniform random sample of `max` of the points (a seeded partial shuffle), in
    /// increasing index order, or `None` when the cloud has no more than `max` points.
    /// Uniform, so that the sample keeps the cloud's density ratios: the radii are measured
    /// on it (the median neighbour distance) and grow as its spacing does.
    pub(crate) fn sample(&self, max: usize, seed: u64) -> Option<Vec<usize>> {
        let n = self.len();
        if n <= max {
            return None;
        }
        let mut order: Vec<usize> = (0..n).collect();
        let mut rng = Rng::new(seed, n as u64);
        for k in 0..max {
            let j = k + rng.below(n - k);
            order.swap(k, j);
        }
        order.truncate(max);
        order.sort_unstable();
        Some(order)
    }

    /// The mean of the points `members` and the eigen-decomposition of their scatter matrix
    /// (the sum of their outer products about the mean).
    pub(crate) fn scatter(&self, members: &[usize]) -> (DVector<f64>, SymmetricEigen<f64, Dyn>) {
        let d = self.dims;
        let n = members.len().max(1) as f64;
        let mean = DVector::from_fn(d, |a, _| {
            members.iter().map(|&i| self.point(i)[a]).sum::<f64>() / n
        });
        let mut scatter = DMatrix::zeros(d, d);
        for &i in members {
            let x = DVector::from_row_slice(self.point(i)) - &mean;
            scatter += &x * x.transpose();
        }
        (mean, SymmetricEigen::new(scatter))
    }

    /// The coordinates of the points `indices`, row-major.
    pub(crate) fn gather(&self, indices: &[usize]) -> Vec<f64> {
        indices
            .iter()
            .flat_map(|&i| self.point(i))
            .copied()
            .collect()
    }

    /// For every point, the nearest point of `other` in `R^d`.
    /// Candidates are the nearest in the first three coordinates; when the best of them is
    /// farther in `R^d` than the last candidate is in the projection (a lower bound for every
    /// point not listed), every point of `other` is checked.
    pub(crate) fn nearest_in(&self, other: &Cloud) -> Result<Vec<usize>, Error> {
        if other.dims != self.dims {
            return Err(Error::Shape(format!(
                "points of dimension {} against points of dimension {}",
                self.dims, other.dims
            )));
        }
        if other.is_empty() {
            return Err(Error::TooFewPoints(0));
        }
        let k = 16.min(other.len());
        let candidates = protseg_graph::knn_between(&other.projected(), &self.projected(), k)?;
        let full = |i: usize, j: usize| -> f64 {
            self.point(i)
                .iter()
                .zip(other.point(j))
                .map(|(a, b)| (a - b) * (a - b))
                .sum()
        };
        let best_of = |i: usize, js: &mut dyn Iterator<Item = usize>| {
            js.map(|j| (full(i, j), j))
                .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
                .map_or(0, |(_, j)| j)
        };
        Ok((0..self.len())
            .into_par_iter()
            .map(|i| {
                let listed = candidates.of(i);
                let best = best_of(i, &mut listed.iter().map(|&j| j as usize));
                let bound = candidates.distances2_of(i).last().copied().unwrap_or(0.0);
                if full(i, best) < bound || k == other.len() {
                    best
                } else {
                    best_of(i, &mut (0..other.len()))
                }
            })
            .collect())
    }

    /// The median over points of the distance to their `m`-th nearest neighbour in `R^d`.
    pub fn median_knn_distance(&self, m: usize) -> Result<f64, Error> {
        let m = m.min(self.len().saturating_sub(1)).max(1);
        // Exact in R^d: search the projection for more candidates than needed, then re-rank.
        let projected = self.projected();
        let wide = (4 * m).min(self.len() - 1);
        let nb = protseg_graph::knn(&projected, wide)?;
        let mut d: Vec<f64> = (0..self.len())
            .map(|i| {
                let mut full: Vec<f64> = nb
                    .of(i)
                    .iter()
                    .map(|&j| self.distance2(i, j as usize))
                    .collect();
                full.sort_by(f64::total_cmp);
                full[m - 1].sqrt()
            })
            .collect();
        let mid = d.len() / 2;
        Ok(*d.select_nth_unstable_by(mid, f64::total_cmp).1)
    }
}

/// Radius neighbourhoods from [`Cloud::within_joined`].
pub(crate) struct Joined {
    /// The radius used.
    pub radius: f64,
    /// For every point, the other points within the radius.
    pub near: Vec<Vec<u32>>,
    /// The component of each point in the radius graph.
    pub component: Vec<u32>,
    /// The size of each component.
    pub sizes: Vec<usize>,
}

/// The connected components of a neighbourhood graph: the component of each point, and the
/// size of each component.
fn components(near: &[Vec<u32>]) -> (Vec<u32>, Vec<usize>) {
    let mut component = vec![u32::MAX; near.len()];
    let mut sizes = Vec::new();
    let mut stack = Vec::new();
    for start in 0..near.len() {
        if component[start] != u32::MAX {
            continue;
        }
        let id = sizes.len() as u32;
        component[start] = id;
        stack.push(start);
        let mut size = 0;
        while let Some(i) = stack.pop() {
            size += 1;
            for &j in &near[i] {
                if component[j as usize] == u32::MAX {
                    component[j as usize] = id;
                    stack.push(j as usize);
                }
            }
        }
        sizes.push(size);
    }
    (component, sizes)
}

/// A deterministic generator per point (SplitMix64).
pub(crate) struct Rng(u64);

impl Rng {
    pub(crate) fn new(seed: u64, i: u64) -> Self {
        Rng(seed ^ i.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ 0xd1b5_4a32_d192_ed03)
    }

    pub(crate) fn below(&mut self, n: usize) -> usize {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        ((z as u128 * n as u128) >> 64) as usize
    }
}
