//! Embedded clouds: `n` points of `R^d`, and their neighbourhoods within a radius.

use crate::Error;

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
