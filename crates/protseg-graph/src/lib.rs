//! Neighbourhood graphs of voxel sets.
//!
//! - [`knn`]: the `k` nearest neighbours of every point, the point itself excluded (docs/method.md
//!   1.1), by a uniform bucket grid whose cell size is chosen from the data's own density.
//!   Ties (frequent on voxel grids) are broken by the lower index, so the result never depends
//!   on thread timing: each point's list is sorted by `(squared distance, index)`.
//! - [`within`]: every point's neighbours within a radius (the embedding-space neighbourhoods
//!   of branch terminations and k-wise tuples, docs/method.md 2 and 3).
//! - [`components`]: connected components of the symmetrised k-NN graph (docs/method.md 1.6),
//!   by the workspace's one [`UnionFind`]; [`components_of`], the same over any graph.
//! - [`Geometry`]: a frame's spacing, touching voxels, nearest neighbours and mean, each
//!   computed once, on first use, and borrowed by every stage; [`label_means`], the one place
//!   that computes clusters' means.
//! - [`geodesic_distances`]: shortest paths along the k-NN graph from a set of sources (the
//!   ISOMAP competitor, docs/method.md 7); [`shortest_paths`], the same over any graph from
//!   given start distances (the body's depth through its touching voxels), and
//!   [`EdgeLengths`] for many searches over one graph.
//! - [`subsample`] and [`subsample_to`]: one point per cell of a coarser grid, to segment a
//!   large frame at a lower resolution (the paper's section 4.4.3).
//! - [`anomalous_fraction`] and [`admissible_k`]: neighbourhoods that span two body parts, and
//!   the values of `k` that give none (docs/method.md 7; the paper's section 4.4.1).
//!
//! ```
//! use protseg_graph::knn;
//! let points: Vec<[f64; 3]> = (0..10).map(|i| [i as f64, 0.0, 0.0]).collect();
//! let nb = knn(&points, 2).unwrap();
//! assert_eq!(nb.of(0), &[1, 2]);
//! assert_eq!(nb.of(5), &[4, 6]); // 4 and 6 tie at distance 1: the lower index first
//! ```

mod geometry;
mod grid;
mod sample;
mod union_find;

pub use geometry::{Geometry, TOUCHING, label_means};
pub use grid::{NearestIndex, knn, knn_between, within};
pub use sample::{Subsample, subsample, subsample_to};
pub use union_find::UnionFind;

/// What can go wrong building a neighbourhood graph.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// Fewer points than `k + 1`: some point would have fewer than `k` neighbours.
    #[error(
        "the frame has {points} points, too few for {k} neighbours each (at least {} points are needed): lower the neighbours (--neighbors), or give a larger frame",
        k + 1
    )]
    TooFewPoints {
        /// Number of points.
        points: usize,
        /// Neighbours asked for.
        k: usize,
    },
    /// `k` must be at least 1.
    #[error("the number of neighbours must be at least 1")]
    ZeroK,
    /// A radius must be a finite number >= 0.
    #[error("radius {0} must be a finite number >= 0")]
    BadRadius(f64),
    /// A coordinate is NaN or infinite.
    #[error("point {0} has a non-finite coordinate")]
    NonFinite(usize),
    /// Finite coordinates whose differences overflow (near ±1.8e308): no distance between
    /// them can be computed.
    #[error("the points span more than a 64-bit float can hold (coordinates near ±1.8e308)")]
    Span,
}

/// The `k` nearest neighbours of every point.
#[derive(Debug, Clone, PartialEq)]
pub struct Neighbours {
    /// Neighbours per point.
    pub k: usize,
    /// `indices[i * k .. (i + 1) * k]`: the neighbours of point `i`, nearest first.
    pub indices: Vec<u32>,
    /// The matching squared distances.
    pub distances2: Vec<f64>,
}

impl Neighbours {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.indices.len() / self.k.max(1)
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }

    /// The neighbours of point `i`, nearest first.
    pub fn of(&self, i: usize) -> &[u32] {
        &self.indices[i * self.k..(i + 1) * self.k]
    }

    /// The squared distances to the neighbours of point `i`.
    pub fn distances2_of(&self, i: usize) -> &[f64] {
        &self.distances2[i * self.k..(i + 1) * self.k]
    }

    /// For every point, the points that have it as a neighbour: with [`Neighbours::of`], the
    /// symmetrised graph.
    pub fn reverse(&self) -> Vec<Vec<u32>> {
        let mut reverse: Vec<Vec<u32>> = vec![Vec::new(); self.len()];
        for i in 0..self.len() {
            for &j in self.of(i) {
                reverse[j as usize].push(i as u32);
            }
        }
        reverse
    }

    /// The graph restricted to the points where `keep` is true, re-indexed in order; every
    /// neighbour of a kept point must be kept (true within a connected component).
    pub fn restrict(&self, keep: &[bool]) -> Neighbours {
        let mut new_index = vec![u32::MAX; keep.len()];
        let mut next = 0;
        for (i, &k) in keep.iter().enumerate() {
            if k {
                new_index[i] = next;
                next += 1;
            }
        }
        let mut indices = Vec::with_capacity(next as usize * self.k);
        let mut distances2 = Vec::with_capacity(next as usize * self.k);
        for i in (0..keep.len()).filter(|&i| keep[i]) {
            indices.extend(self.of(i).iter().map(|&j| new_index[j as usize]));
            distances2.extend_from_slice(self.distances2_of(i));
        }
        Neighbours {
            k: self.k,
            indices,
            distances2,
        }
    }
}

/// Connected components of the symmetrised k-NN graph: a component id per point (ids in order
/// of first appearance) and the size of each component.
pub fn components(nb: &Neighbours) -> (Vec<u32>, Vec<usize>) {
    components_of(nb.len(), |i| nb.of(i).iter().copied())
}

/// [`components`] of the graph over `n` points whose edges from `i` lead to `neighbours(i)`
/// (taken both ways), such as a frame's touching voxels.
pub fn components_of<I: Iterator<Item = u32>>(
    n: usize,
    neighbours: impl Fn(usize) -> I,
) -> (Vec<u32>, Vec<usize>) {
    let mut sets = UnionFind::new(n);
    for i in 0..n {
        for j in neighbours(i) {
            sets.union(i, j as usize);
        }
    }
    let mut id_of_root = vec![u32::MAX; n];
    let mut ids = Vec::with_capacity(n);
    let mut sizes = Vec::new();
    for i in 0..n {
        let r = sets.find(i);
        if id_of_root[r] == u32::MAX {
            id_of_root[r] = sizes.len() as u32;
            sizes.push(0);
        }
        ids.push(id_of_root[r]);
        sizes[id_of_root[r] as usize] += 1;
    }
    (ids, sizes)
}

/// The order that sorts `points` by their coordinates (x, then y, then z; exact duplicates in
/// input order), or `None` when they already are in it.
///
/// Every stage breaks ties (equal neighbour distances, which a voxel grid is full of) by point
/// index, so the same voxels given in another order would get other labels. Segmenting them in
/// this order, which only the coordinates decide, makes the labels follow the points.
pub fn canonical_order(points: &[[f64; 3]]) -> Option<Vec<usize>> {
    let before = |a: &[f64; 3], b: &[f64; 3]| {
        a[0].total_cmp(&b[0])
            .then(a[1].total_cmp(&b[1]))
            .then(a[2].total_cmp(&b[2]))
    };
    if points.windows(2).all(|w| before(&w[0], &w[1]).is_le()) {
        return None;
    }
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&i, &j| before(&points[i], &points[j]));
    Some(order)
}

/// The squared Euclidean distance between two points of the same dimension (3-D points or
/// embedded rows); the one every crate uses.
pub fn distance2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// The typical spacing of the points: the median distance to the nearest neighbour.
pub fn spacing(nb: &Neighbours) -> f64 {
    let mut d: Vec<f64> = (0..nb.len())
        .map(|i| nb.distances2_of(i)[0].sqrt())
        .collect();
    if d.is_empty() {
        return 0.0;
    }
    let mid = d.len() / 2;
    *d.select_nth_unstable_by(mid, f64::total_cmp).1
}

/// Whether the neighbourhood of point `i` is anomalous (docs/method.md 7; the paper's section
/// 4.4.1): it spans two body parts. Take the neighbourhood's farthest member and its distances
/// to all the other members, sorted: inside one part they grow by small steps (a lattice's
/// distances), while a member that lies on another part is separated from the rest by a gap,
/// which shows as a step larger than `jump` times the point spacing.
pub fn is_anomalous(
    points: &[[f64; 3]],
    nb: &Neighbours,
    i: usize,
    spacing: f64,
    jump: f64,
) -> bool {
    let members = nb.of(i);
    let far = points[members[members.len() - 1] as usize];
    let mut d: Vec<f64> = std::iter::once(i as u32)
        .chain(members[..members.len() - 1].iter().copied())
        .map(|j| {
            let p = points[j as usize];
            ((p[0] - far[0]).powi(2) + (p[1] - far[1]).powi(2) + (p[2] - far[2]).powi(2)).sqrt()
        })
        .collect();
    d.sort_by(f64::total_cmp);
    let mut previous = 0.0;
    for x in d {
        if x - previous > jump * spacing {
            return true;
        }
        previous = x;
    }
    false
}

/// The default jump: 1.5 spacings. On a lattice, consecutive distances from one point to the
/// points around it grow by less than one spacing; two parts closer than half a spacing are
/// not separable at this resolution anyway.
pub const DEFAULT_JUMP: f64 = 1.5;

/// The fraction of anomalous neighbourhoods among all points for `k` neighbours.
pub fn anomalous_fraction(points: &[[f64; 3]], k: usize, jump: f64) -> Result<f64, Error> {
    let nb = knn(points, k)?;
    let h = spacing(&nb);
    let bad = (0..nb.len())
        .filter(|&i| is_anomalous(points, &nb, i, h, jump))
        .count();
    Ok(bad as f64 / nb.len() as f64)
}

/// For each `k` of `ks`, the fraction of anomalous neighbourhoods and whether `k` is
/// admissible: at most `tolerance` of the neighbourhoods anomalous (the paper asks for none; a
/// small tolerance absorbs isolated noisy voxels of real reconstructions).
pub fn admissible_k(
    points: &[[f64; 3]],
    ks: impl IntoIterator<Item = usize>,
    jump: f64,
    tolerance: f64,
) -> Result<Vec<(usize, f64, bool)>, Error> {
    ks.into_iter()
        .map(|k| {
            let f = anomalous_fraction(points, k, jump)?;
            Ok((k, f, f <= tolerance))
        })
        .collect()
}

/// The neighbourhood size chosen from the data (docs/method.md 7): the largest of `candidates`
/// whose fraction of anomalous neighbourhoods is at most `tolerance`, or the smallest
/// candidate when none is admissible (then `admissible` is false). One k-NN search at the
/// largest candidate serves all: the first `k` entries of each sorted list are its k-NN.
pub fn choose_k(
    points: &[[f64; 3]],
    candidates: &[usize],
    jump: f64,
    tolerance: f64,
) -> Result<KChoice, Error> {
    let largest = *candidates.iter().max().ok_or(Error::ZeroK)?;
    let full = knn(points, largest)?;
    let h = spacing(&full);
    let mut fractions = Vec::with_capacity(candidates.len());
    for &k in candidates {
        let prefix = Neighbours {
            k,
            indices: (0..full.len())
                .flat_map(|i| full.of(i)[..k].to_vec())
                .collect(),
            distances2: (0..full.len())
                .flat_map(|i| full.distances2_of(i)[..k].to_vec())
                .collect(),
        };
        let bad = (0..prefix.len())
            .filter(|&i| is_anomalous(points, &prefix, i, h, jump))
            .count();
        fractions.push((k, bad as f64 / prefix.len() as f64));
    }
    let best = fractions
        .iter()
        .filter(|(_, f)| *f <= tolerance)
        .map(|(k, _)| *k)
        .max();
    let smallest = *candidates.iter().min().unwrap_or(&largest);
    Ok(KChoice {
        k: best.unwrap_or(smallest),
        admissible: best.is_some(),
        fractions,
    })
}

/// The neighbourhood size chosen from the data with the defaults ([`DEFAULT_K_CANDIDATES`],
/// [`DEFAULT_JUMP`], [`DEFAULT_TOLERANCE`]): what `protseg segment` and `protseg embed` take
/// for `--neighbors auto`.
pub fn choose_k_from_data(points: &[[f64; 3]]) -> Result<KChoice, Error> {
    choose_k(
        points,
        &DEFAULT_K_CANDIDATES,
        DEFAULT_JUMP,
        DEFAULT_TOLERANCE,
    )
}

/// The outcome of [`choose_k`].
#[derive(Debug, Clone, PartialEq)]
pub struct KChoice {
    /// The chosen neighbourhood size.
    pub k: usize,
    /// Whether it is admissible (else no candidate was, and the smallest was taken).
    pub admissible: bool,
    /// The anomalous fraction of every candidate.
    pub fractions: Vec<(usize, f64)>,
}

/// The candidates [`choose_k`] tries by default: the range the paper's sensitivity analysis
/// found good (14 to 22, section 4.4.2), widened down to 10 for coarse or thin bodies.
pub const DEFAULT_K_CANDIDATES: [usize; 7] = [10, 12, 14, 16, 18, 20, 22];

/// The default tolerance: one neighbourhood in a thousand (isolated noisy voxels).
pub const DEFAULT_TOLERANCE: f64 = 1e-3;

/// Shortest-path (geodesic) distances along the symmetrised k-NN graph, edges weighted by
/// Euclidean length, from the nearest of `sources` (Dijkstra; `f64::INFINITY` for points in
/// other components).
pub fn geodesic_distances(points: &[[f64; 3]], nb: &Neighbours, sources: &[usize]) -> Vec<f64> {
    // Symmetrised adjacency: i's neighbours plus the points that have i as a neighbour.
    let reverse = nb.reverse();
    shortest_paths(
        points,
        |i| nb.of(i).iter().chain(&reverse[i]).copied(),
        sources.iter().map(|&s| (s, 0.0)),
    )
}

/// Shortest-path distances over the graph whose edges from point `i` lead to
/// `neighbours(i)`, each as long as its Euclidean length, from the `starts` (a point and the
/// distance it starts at, not negative; points out of range are ignored): Dijkstra, with
/// `f64::INFINITY` where no start reaches.
pub fn shortest_paths<I: Iterator<Item = u32>>(
    points: &[[f64; 3]],
    neighbours: impl Fn(usize) -> I,
    starts: impl IntoIterator<Item = (usize, f64)>,
) -> Vec<f64> {
    dijkstra(
        points.len(),
        |i| neighbours(i).map(move |j| (j, distance2(&points[i], &points[j as usize]).sqrt())),
        starts,
    )
}

/// A graph's edges with their Euclidean lengths, row after row: for many shortest-path
/// searches over one graph (the landmarks of geodesic carrying), each length is computed once
/// and each row read in one run of memory.
pub struct EdgeLengths {
    /// Where each point's edges begin in `to` and `length` (one more entry than points).
    start: Vec<usize>,
    to: Vec<u32>,
    length: Vec<f64>,
    /// The shortest and the longest edge.
    shortest: f64,
    longest: f64,
}

impl EdgeLengths {
    /// The edges from each point `i` to `neighbours(i)`.
    pub fn new<I: Iterator<Item = u32>>(
        points: &[[f64; 3]],
        neighbours: impl Fn(usize) -> I,
    ) -> EdgeLengths {
        let mut edges = EdgeLengths {
            start: vec![0],
            to: Vec::new(),
            length: Vec::new(),
            shortest: f64::INFINITY,
            longest: 0.0,
        };
        for (i, p) in points.iter().enumerate() {
            for j in neighbours(i) {
                let length = distance2(p, &points[j as usize]).sqrt();
                edges.to.push(j);
                edges.length.push(length);
                edges.shortest = edges.shortest.min(length);
                edges.longest = edges.longest.max(length);
            }
            edges.start.push(edges.to.len());
        }
        edges
    }

    /// The edges from `i`, with their lengths.
    fn of(&self, i: usize) -> impl Iterator<Item = (u32, f64)> + '_ {
        let (a, b) = (self.start[i], self.start[i + 1]);
        self.to[a..b]
            .iter()
            .copied()
            .zip(self.length[a..b].iter().copied())
    }

    /// [`shortest_paths`] over these edges: the same distances, to the bit. Where no edge is
    /// much longer than the shortest (touching voxels: at most the cube's diagonal, 1.73 times
    /// the pitch), by buckets as wide as the shortest edge (Dial's): a point's distance is
    /// final once its bucket comes, because any edge leads at least one bucket on, so the
    /// buckets replace the heap's ordering; otherwise by the heap ([`shortest_paths`]).
    pub fn shortest_paths(&self, starts: impl IntoIterator<Item = (usize, f64)>) -> Vec<f64> {
        let n = self.start.len() - 1;
        // A hair under the shortest edge, so that rounding never leaves an edge's far end in
        // its own bucket.
        let width = self.shortest * (1.0 - 1e-9);
        let span = self.longest / width;
        if !(width > 0.0 && span < BUCKETS_AT_MOST as f64) {
            return dijkstra(n, |i| self.of(i), starts);
        }
        // Live distances lie within `span` buckets of the one being emptied: a ring of them.
        let ring = span as usize + 2;
        let bucket = |d: f64| (d / width) as usize;
        let mut dist = vec![f64::INFINITY; n];
        let mut done = vec![false; n];
        let mut buckets: Vec<Vec<u32>> = vec![Vec::new(); ring];
        let mut pending = 0usize;
        for (s, d) in starts {
            if s < n && d < dist[s] {
                dist[s] = d;
            }
        }
        // Starts at any distances: they enter the ring as it reaches their bucket.
        let mut starting: Vec<usize> = (0..n).filter(|&i| dist[i].is_finite()).collect();
        starting.sort_by(|&a, &b| dist[b].total_cmp(&dist[a]));
        let mut at = 0;
        while pending > 0 || !starting.is_empty() {
            if pending == 0 {
                at = at.max(starting.last().map_or(at, |&s| bucket(dist[s])));
            }
            while let Some(&s) = starting.last()
                && bucket(dist[s]) <= at
            {
                buckets[bucket(dist[s]) % ring].push(s as u32);
                pending += 1;
                starting.pop();
            }
            while let Some(i) = buckets[at % ring].pop() {
                pending -= 1;
                let i = i as usize;
                if done[i] {
                    continue;
                }
                done[i] = true;
                let d = dist[i];
                for (j, length) in self.of(i) {
                    let j = j as usize;
                    let candidate = d + length;
                    if candidate < dist[j] {
                        dist[j] = candidate;
                        buckets[bucket(candidate) % ring].push(j as u32);
                        pending += 1;
                    }
                }
            }
            at += 1;
        }
        dist
    }
}

/// The widest ratio of the longest edge to the shortest that [`EdgeLengths::shortest_paths`]
/// takes by buckets.
const BUCKETS_AT_MOST: usize = 64;

/// Dijkstra over `n` points whose edges from `i`, with their lengths, are `edges(i)`.
fn dijkstra<I: Iterator<Item = (u32, f64)>>(
    n: usize,
    edges: impl Fn(usize) -> I,
    starts: impl IntoIterator<Item = (usize, f64)>,
) -> Vec<f64> {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    let mut dist = vec![f64::INFINITY; n];
    let mut heap = BinaryHeap::new();
    for (s, d) in starts {
        if s < n && d < dist[s] {
            dist[s] = d;
            heap.push(Reverse((d.to_bits(), s as u32)));
        }
    }
    // Non-negative f64 distances order like their bit patterns.
    while let Some(Reverse((bits, i))) = heap.pop() {
        let i = i as usize;
        let d = f64::from_bits(bits);
        if d > dist[i] {
            continue;
        }
        for (j, length) in edges(i) {
            let j = j as usize;
            let candidate = d + length;
            if candidate < dist[j] {
                dist[j] = candidate;
                heap.push(Reverse((candidate.to_bits(), j as u32)));
            }
        }
    }
    dist
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn geodesics_follow_the_shape() {
        // A U-shaped strip: the two arm tips are close in space, far along the strip.
        let mut points = Vec::new();
        for i in 0..40 {
            points.push([0.0, i as f64, 0.0]);
            points.push([10.0, i as f64, 0.0]);
        }
        for x in 1..10 {
            points.push([x as f64, 0.0, 0.0]);
        }
        let nb = knn(&points, 2).unwrap();
        let d = geodesic_distances(&points, &nb, &[78]); // [0, 39, 0]
        let other_tip = points.iter().position(|p| *p == [10.0, 39.0, 0.0]).unwrap();
        assert!(
            (d[other_tip] - (39.0 + 10.0 + 39.0)).abs() < 1e-9,
            "{}",
            d[other_tip]
        );
        assert_eq!(d[78], 0.0);
    }

    #[test]
    fn bucketed_paths_equal_the_heap_to_the_bit() {
        // A ball of voxels with a hole, slightly jittered (no two edges quite alike), and its
        // 26-neighbour touching graph; starts at several distances, one out of range.
        let mut points = Vec::new();
        let mut jitter = 0.37f64;
        for x in -8i32..=8 {
            for y in -8i32..=8 {
                for z in -8i32..=8 {
                    let r2 = x * x + y * y + z * z;
                    if r2 <= 64 && !(x.abs() < 3 && y.abs() < 3) {
                        jitter = (jitter * 997.0).fract();
                        points.push([x as f64 + 0.1 * jitter, y as f64, z as f64 - 0.05 * jitter]);
                    }
                }
            }
        }
        let all = &points;
        let touching = |i: usize| {
            let p = all[i];
            (0..all.len() as u32).filter(move |&j| {
                let q = all[j as usize];
                j as usize != i && (0..3).all(|a| (p[a] - q[a]).abs() < 1.5)
            })
        };
        let edges = EdgeLengths::new(&points, touching);
        for starts in [
            vec![(0, 0.0)],
            vec![(5, 2.5), (400, 0.0), (77, 9.75), (usize::MAX, 0.0)],
        ] {
            let heap = shortest_paths(&points, touching, starts.clone());
            let buckets = edges.shortest_paths(starts);
            assert!(heap.iter().all(|d| d.is_finite()));
            assert_eq!(
                heap.iter().map(|d| d.to_bits()).collect::<Vec<_>>(),
                buckets.iter().map(|d| d.to_bits()).collect::<Vec<_>>()
            );
        }
        // A graph with one edge far longer than the shortest goes by the heap, the same.
        let line = [[0.0, 0.0, 0.0], [1e-3, 0.0, 0.0], [10.0, 0.0, 0.0]];
        let chain = |i: usize| {
            [i.checked_sub(1), (i < 2).then_some(i + 1)]
                .into_iter()
                .flatten()
                .map(|j| j as u32)
        };
        assert_eq!(
            EdgeLengths::new(&line, chain).shortest_paths([(0, 0.0)]),
            shortest_paths(&line, chain, [(0, 0.0)])
        );
    }

    #[test]
    fn radius_neighbourhoods() {
        let points: Vec<[f64; 3]> = (0..20).map(|i| [i as f64 * 0.5, 0.0, 0.0]).collect();
        let near = within(&points, 1.0).unwrap();
        assert_eq!(near[0], vec![1, 2]);
        assert_eq!(near[5], vec![3, 4, 6, 7]);
        assert!(within(&points, -1.0).is_err());
    }

    #[test]
    fn components_of_two_blobs() {
        let mut points: Vec<[f64; 3]> = (0..10).map(|i| [i as f64, 0.0, 0.0]).collect();
        points.extend((0..5).map(|i| [100.0 + i as f64, 0.0, 0.0]));
        let (ids, sizes) = components(&knn(&points, 2).unwrap());
        assert_eq!(sizes, vec![10, 5]);
        assert_eq!(ids[12], 1);
    }
}
