//! k nearest neighbours by a uniform bucket grid.
//!
//! Points are bucketed into cubic cells (a counting sort into a dense cell array); a query
//! visits the cells in growing shells around its own and stops once the k-th distance found
//! is within the shell's reach. The cell edge is chosen from the data: a first pass at one
//! point per bounding-box cell measures how many points an occupied cell holds, which gives
//! the local density, and the final edge makes an occupied cell hold about `k / 2` points, so
//! a query usually ends after the first shell (27 cells).

use crate::{Error, Neighbours};
use rayon::prelude::*;

struct Buckets {
    lo: [f64; 3],
    edge: f64,
    dims: [usize; 3],
    /// `start[c] .. start[c + 1]` index `order` for cell `c`.
    start: Vec<u32>,
    /// Point indices sorted by cell, then by index.
    order: Vec<u32>,
}

impl Buckets {
    fn cell_of(&self, p: &[f64; 3]) -> [usize; 3] {
        [0, 1, 2].map(|k| (((p[k] - self.lo[k]) / self.edge) as usize).min(self.dims[k] - 1))
    }

    fn build(points: &[[f64; 3]], lo: [f64; 3], edge: f64, dims: [usize; 3]) -> Self {
        let mut b = Buckets {
            lo,
            edge,
            dims,
            start: vec![0; dims[0] * dims[1] * dims[2] + 1],
            order: vec![0; points.len()],
        };
        let flat: Vec<usize> = points
            .iter()
            .map(|p| {
                let c = b.cell_of(p);
                (c[0] * dims[1] + c[1]) * dims[2] + c[2]
            })
            .collect();
        for &c in &flat {
            b.start[c + 1] += 1;
        }
        for c in 0..b.start.len() - 1 {
            b.start[c + 1] += b.start[c];
        }
        let mut next = b.start.clone();
        for (i, &c) in flat.iter().enumerate() {
            b.order[next[c] as usize] = i as u32;
            next[c] += 1;
        }
        b
    }
}

fn grid_for(points: &[[f64; 3]], lo: [f64; 3], hi: [f64; 3], edge: f64) -> (f64, [usize; 3]) {
    // Keep the dense cell array within a few cells per point.
    let mut edge = edge.max(1e-300);
    loop {
        // Capped before the cast, so that a tiny edge over a wide span cannot overflow.
        let dims = [0, 1, 2].map(|k| ((hi[k] - lo[k]) / edge).min(1e15) as usize + 1);
        let cells = dims.iter().fold(1usize, |a, &d| a.saturating_mul(d));
        if cells <= 8 * points.len() + 64 {
            return (edge, dims);
        }
        edge *= 1.25;
    }
}

/// The `k` nearest neighbours of every point, the point itself excluded, each list sorted by
/// `(squared distance, index)`. Runs in parallel; the result does not depend on the number of
/// threads.
///
/// Errors: `k == 0`, fewer than `k + 1` points, a non-finite coordinate.
pub fn knn(points: &[[f64; 3]], k: usize) -> Result<Neighbours, Error> {
    knn_impl(points, points, k, true)
}

/// The `k` nearest points of `reference` to each point of `queries` (for the out-of-sample
/// extension), sorted by `(squared distance, index)`.
///
/// Errors: `k == 0`, fewer than `k` reference points, a non-finite coordinate.
pub fn knn_between(
    reference: &[[f64; 3]],
    queries: &[[f64; 3]],
    k: usize,
) -> Result<Neighbours, Error> {
    knn_impl(reference, queries, k, false)
}

fn knn_impl(
    points: &[[f64; 3]],
    queries: &[[f64; 3]],
    k: usize,
    exclude_self: bool,
) -> Result<Neighbours, Error> {
    if k == 0 {
        return Err(Error::ZeroK);
    }
    if points.len() < k + usize::from(exclude_self) {
        return Err(Error::TooFewPoints {
            points: points.len(),
            k,
        });
    }
    if let Some(i) = points
        .iter()
        .chain(queries)
        .position(|p| p.iter().any(|c| !c.is_finite()))
    {
        return Err(Error::NonFinite(i % points.len().max(1)));
    }
    let (lo, hi) = bounds(points);
    if (0..3).any(|a| !(hi[a] - lo[a]).is_finite()) {
        return Err(Error::Span);
    }
    let extent = (0..3).map(|a| hi[a] - lo[a]).fold(0.0, f64::max);
    if extent == 0.0 && exclude_self {
        // All points coincide: every distance is zero, neighbours by index.
        return Ok(all_coincident(points.len(), k));
    }
    let index = NearestIndex::build(points, k);
    Ok(index.search(queries, k, exclude_self))
}

/// A bucket grid over reference points, built once and queried many times (an ICP's
/// iterations ask for the nearest reference point of moving sets again and again).
pub struct NearestIndex<'a> {
    points: &'a [[f64; 3]],
    buckets: Buckets,
}

impl<'a> NearestIndex<'a> {
    /// The index of `points`, its cells sized for queries of about `k` neighbours.
    ///
    /// Errors: no point, a non-finite coordinate.
    pub fn new(points: &'a [[f64; 3]], k: usize) -> Result<Self, Error> {
        if points.is_empty() {
            return Err(Error::TooFewPoints { points: 0, k: 1 });
        }
        if let Some(i) = points.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
            return Err(Error::NonFinite(i));
        }
        let (lo, hi) = bounds(points);
        if (0..3).any(|a| !(hi[a] - lo[a]).is_finite()) {
            return Err(Error::Span);
        }
        Ok(NearestIndex::build(points, k.max(1)))
    }

    fn build(points: &'a [[f64; 3]], k: usize) -> Self {
        let (lo, hi) = bounds(points);
        let extent = (0..3)
            .map(|a| hi[a] - lo[a])
            .fold(0.0, f64::max)
            .max(1e-300);
        // First pass: about one point per cell of the bounding box, to measure the local density.
        let volume: f64 = (0..3).map(|a| (hi[a] - lo[a]).max(extent * 1e-3)).product();
        let (edge0, dims0) = grid_for(points, lo, hi, (volume / points.len() as f64).cbrt());
        let first = Buckets::build(points, lo, edge0, dims0);
        let occupied = first
            .start
            .windows(2)
            .filter(|w| w[1] > w[0])
            .count()
            .max(1);
        let per_cell = points.len() as f64 / occupied as f64;
        // Points per unit volume where there are points; an edge holding about k/2 of them.
        let density = per_cell / edge0.powi(3);
        let edge = ((k as f64 * 0.5).max(1.0) / density).cbrt();
        let (edge, dims) = grid_for(points, lo, hi, edge);
        let buckets = Buckets::build(points, lo, edge, dims);
        NearestIndex { points, buckets }
    }

    /// The nearest reference point to each query and its squared distance (ties by index).
    ///
    /// Errors: a non-finite query coordinate.
    pub fn nearest(&self, queries: &[[f64; 3]]) -> Result<Vec<(u32, f64)>, Error> {
        if let Some(i) = queries
            .iter()
            .position(|p| p.iter().any(|c| !c.is_finite()))
        {
            return Err(Error::NonFinite(i));
        }
        let nb = self.search(queries, 1, false);
        Ok(nb.indices.into_iter().zip(nb.distances2).collect())
    }

    fn search(&self, queries: &[[f64; 3]], k: usize, exclude_self: bool) -> Neighbours {
        let mut indices = vec![0u32; queries.len() * k];
        let mut distances2 = vec![0f64; queries.len() * k];
        indices
            .par_chunks_mut(k)
            .zip(distances2.par_chunks_mut(k))
            .enumerate()
            .for_each(|(i, (idx, dist))| {
                let skip = exclude_self.then_some(i as u32);
                query(self.points, &self.buckets, queries[i], skip, k, idx, dist)
            });
        Neighbours {
            k,
            indices,
            distances2,
        }
    }
}

/// For every point, the other points within `radius` (inclusive), in increasing index order.
///
/// Errors: a negative or non-finite radius, a non-finite coordinate.
pub fn within(points: &[[f64; 3]], radius: f64) -> Result<Vec<Vec<u32>>, Error> {
    if !(radius.is_finite() && radius >= 0.0) {
        return Err(Error::BadRadius(radius));
    }
    if let Some(i) = points.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
        return Err(Error::NonFinite(i));
    }
    if points.is_empty() {
        return Ok(Vec::new());
    }
    let (lo, hi) = bounds(points);
    let extent = (0..3).map(|a| hi[a] - lo[a]).fold(0.0, f64::max);
    let (edge, dims) = grid_for(points, lo, hi, radius.max(extent * 1e-6).max(1e-300));
    let b = Buckets::build(points, lo, edge, dims);
    let reach = (radius / edge).ceil() as usize;
    let r2 = radius * radius;
    Ok(points
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            let home = b.cell_of(p);
            let mut out = Vec::new();
            let lo_c = [0, 1, 2].map(|a| home[a].saturating_sub(reach));
            let hi_c = [0, 1, 2].map(|a| (home[a] + reach).min(b.dims[a] - 1));
            for x in lo_c[0]..=hi_c[0] {
                for y in lo_c[1]..=hi_c[1] {
                    for z in lo_c[2]..=hi_c[2] {
                        let c = (x * b.dims[1] + y) * b.dims[2] + z;
                        for &j in &b.order[b.start[c] as usize..b.start[c + 1] as usize] {
                            let q = points[j as usize];
                            let d = (q[0] - p[0]).powi(2)
                                + (q[1] - p[1]).powi(2)
                                + (q[2] - p[2]).powi(2);
                            if j as usize != i && d <= r2 {
                                out.push(j);
                            }
                        }
                    }
                }
            }
            out.sort_unstable();
            out
        })
        .collect())
}

/// The bounding box of the points.
fn bounds(points: &[[f64; 3]]) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    (lo, hi)
}

fn all_coincident(n: usize, k: usize) -> Neighbours {
    let mut indices = Vec::with_capacity(n * k);
    for i in 0..n {
        indices.extend((0..n as u32).filter(|&j| j as usize != i).take(k));
    }
    Neighbours {
        k,
        indices,
        distances2: vec![0.0; n * k],
    }
}

/// Fills `idx` and `dist` with the k nearest points to `p`, passing over index `skip`.
fn query(
    points: &[[f64; 3]],
    b: &Buckets,
    p: [f64; 3],
    skip: Option<u32>,
    k: usize,
    idx: &mut [u32],
    dist: &mut [f64],
) {
    let home = b.cell_of(&p);
    let mut found = 0usize;
    let max_r = *b.dims.iter().max().unwrap_or(&1);
    for r in 0..=max_r {
        let lo = [0, 1, 2].map(|a| home[a].saturating_sub(r));
        let hi = [0, 1, 2].map(|a| (home[a] + r).min(b.dims[a] - 1));
        let mut visit = |x: usize, y: usize, z: usize| {
            let c = (x * b.dims[1] + y) * b.dims[2] + z;
            for &j in &b.order[b.start[c] as usize..b.start[c + 1] as usize] {
                if Some(j) == skip {
                    continue;
                }
                let q = points[j as usize];
                let d = (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) + (q[2] - p[2]).powi(2);
                insert(idx, dist, &mut found, k, d, j);
            }
        };
        // The cells of ring r (at Chebyshev distance r from the home cell), in (x, y, z)
        // order: whole columns where x or y is on the ring, else its two z ends.
        for x in lo[0]..=hi[0] {
            for y in lo[1]..=hi[1] {
                if x.abs_diff(home[0]) == r || y.abs_diff(home[1]) == r {
                    (lo[2]..=hi[2]).for_each(|z| visit(x, y, z));
                } else {
                    if let Some(z) = home[2].checked_sub(r).filter(|_| r > 0) {
                        visit(x, y, z);
                    }
                    if home[2] + r < b.dims[2] {
                        visit(x, y, home[2] + r);
                    }
                }
            }
        }
        if found == k && settled(b, &p, r, &lo, &hi, dist[k - 1]) {
            return;
        }
    }
}

/// Whether no point of a cell beyond rings `0..=r` (the box of cells `lo..=hi`) can be nearer
/// to `p` than `worst`. Every point of an unvisited cell is at least `r` cell edges away from
/// `p`'s cell; and beyond a face of the box (one with cells past it: none once the box is the
/// whole grid) it is at least the distance to that face away along its axis and, along each
/// other axis, at least as far as `p` lies outside the grid. The second bound is strict, so
/// that ties are settled as by the first alone.
fn settled(
    b: &Buckets,
    p: &[f64; 3],
    r: usize,
    lo: &[usize; 3],
    hi: &[usize; 3],
    worst: f64,
) -> bool {
    let reach = r as f64 * b.edge;
    if worst <= reach * reach {
        return true;
    }
    let outside = [0, 1, 2].map(|a| {
        let (start, end) = (b.lo[a], b.lo[a] + b.dims[a] as f64 * b.edge);
        (start - p[a]).max(p[a] - end).max(0.0)
    });
    let mut bound = f64::INFINITY;
    for a in 0..3 {
        let across: f64 = (0..3).filter(|&o| o != a).map(|o| outside[o].powi(2)).sum();
        let mut gaps = Vec::with_capacity(2);
        if lo[a] > 0 {
            gaps.push(p[a] - (b.lo[a] + lo[a] as f64 * b.edge));
        }
        if hi[a] + 1 < b.dims[a] {
            gaps.push(b.lo[a] + (hi[a] + 1) as f64 * b.edge - p[a]);
        }
        for gap in gaps {
            bound = bound.min(if gap > 0.0 { gap * gap + across } else { 0.0 });
        }
    }
    worst < bound
}

/// Inserts `(d, j)` into the sorted top-k lists, ordered by distance then index.
fn insert(idx: &mut [u32], dist: &mut [f64], found: &mut usize, k: usize, d: f64, j: u32) {
    let worse = |a: (f64, u32), b: (f64, u32)| a.0 > b.0 || (a.0 == b.0 && a.1 > b.1);
    if *found == k && !worse((dist[k - 1], idx[k - 1]), (d, j)) {
        return;
    }
    let mut pos = if *found == k { k - 1 } else { *found };
    if *found < k {
        *found += 1;
    }
    while pos > 0 && worse((dist[pos - 1], idx[pos - 1]), (d, j)) {
        dist[pos] = dist[pos - 1];
        idx[pos] = idx[pos - 1];
        pos -= 1;
    }
    dist[pos] = d;
    idx[pos] = j;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiny_and_huge_coordinates_find_the_same_neighbours() {
        // A 4x4x4 block scaled by 2^-500 (about 3e-151) once overflowed the bucket grid's
        // size. Powers of two keep every distance, and so every tie, exact.
        let block: Vec<[f64; 3]> = (0..64)
            .map(|i| [(i % 4) as f64, (i / 4 % 4) as f64, (i / 16) as f64])
            .collect();
        let unit = knn(&block, 6).unwrap();
        for scale in [2f64.powi(-500), 2f64.powi(500)] {
            let scaled: Vec<[f64; 3]> = block.iter().map(|p| p.map(|x| x * scale)).collect();
            let found = knn(&scaled, 6).unwrap();
            assert!((0..64).all(|i| found.of(i) == unit.of(i)), "scale {scale}");
        }
        // A span that overflows (the grid once looped for ever on it): an error.
        let mut apart = block.clone();
        apart.extend([[1.7e308, 0.0, 0.0], [-1.7e308, 0.0, 0.0]]);
        assert!(matches!(knn(&apart, 6), Err(Error::Span)));
        assert!(matches!(NearestIndex::new(&apart, 1), Err(Error::Span)));
    }

    fn brute(points: &[[f64; 3]], k: usize) -> Vec<Vec<u32>> {
        (0..points.len())
            .map(|i| {
                let mut c: Vec<(f64, u32)> = (0..points.len())
                    .filter(|&j| j != i)
                    .map(|j| {
                        let d: f64 = (0..3).map(|a| (points[i][a] - points[j][a]).powi(2)).sum();
                        (d, j as u32)
                    })
                    .collect();
                c.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                c.into_iter().take(k).map(|x| x.1).collect()
            })
            .collect()
    }

    #[test]
    fn queries_far_outside_the_points_find_their_nearest() {
        // A body moved far between frames puts ICP's queries well outside the grid of the
        // next frame's voxels: the nearest is still exact (distance, then index).
        let mut points = Vec::new();
        for x in 0..30 {
            for y in 0..12 {
                for z in 0..8 {
                    if (x * 7 + y * 3 + z) % 5 != 0 {
                        points.push([x as f64, y as f64, z as f64]);
                    }
                }
            }
        }
        let index = NearestIndex::new(&points, 1).unwrap();
        let queries: Vec<[f64; 3]> = (0..200)
            .map(|i| {
                let t = i as f64;
                [
                    (t * 0.37).sin() * 90.0 + 15.0,
                    (t * 0.91).cos() * 60.0,
                    (t * 0.53).sin() * 40.0 + (i % 3) as f64 * 0.5,
                ]
            })
            .collect();
        let found = index.nearest(&queries).unwrap();
        for (q, (j, d)) in queries.iter().zip(found) {
            let best = points
                .iter()
                .enumerate()
                .map(|(i, p)| ((0..3).map(|a| (p[a] - q[a]).powi(2)).sum::<f64>(), i as u32))
                .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
                .unwrap();
            assert_eq!((j, d), (best.1, best.0), "query {q:?}");
        }
    }

    #[test]
    fn matches_brute_force_with_ties_on_a_lattice_and_on_random_points() {
        let mut lattice = Vec::new();
        for x in 0..9 {
            for y in 0..5 {
                for z in 0..7 {
                    if (x + y * z) % 4 != 0 {
                        lattice.push([x as f64, y as f64, z as f64]);
                    }
                }
            }
        }
        let mut state = 12345u64;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let random: Vec<[f64; 3]> = (0..400)
            .map(|_| [rnd() * 10.0, rnd(), rnd() * 0.1])
            .collect();
        for points in [lattice, random] {
            for k in [1, 6, 15, 30] {
                let nb = knn(&points, k).unwrap();
                let want = brute(&points, k);
                for (i, w) in want.iter().enumerate() {
                    assert_eq!(nb.of(i), w.as_slice(), "point {i}, k {k}");
                }
            }
        }
    }

    #[test]
    fn degenerate_inputs() {
        assert!(matches!(
            knn(&[[0.0; 3]; 3], 3),
            Err(Error::TooFewPoints { .. })
        ));
        assert!(matches!(knn(&[[0.0; 3]; 3], 0), Err(Error::ZeroK)));
        assert!(matches!(
            knn(&[[0.0, f64::NAN, 0.0]; 3], 1),
            Err(Error::NonFinite(0))
        ));
        let same = knn(&[[1.0; 3]; 5], 2).unwrap();
        assert_eq!(same.of(0), &[1, 2]);
        assert_eq!(same.of(4), &[0, 1]);
        let line: Vec<[f64; 3]> = (0..50).map(|i| [0.0, 0.0, i as f64]).collect();
        let nb = knn(&line, 4).unwrap();
        assert_eq!(nb.of(0), &[1, 2, 3, 4]);
        assert_eq!(nb.of(25), &[24, 26, 23, 27]);
    }
}
