//! Seeded clustering of an embedded cloud: k-wise (hypergraph) clustering (docs/method.md 3; the
//! paper's section 3.1, after Agarwal et al., *Beyond Pairwise Partition*), and two simpler
//! alternatives behind the same call, seeded k-means and k-lines.

use crate::Error;
use crate::cloud::{Cloud, Rng};
use nalgebra::{DMatrix, DVector};
use protseg_graph::distance2;
use protseg_linalg::SymMatrix;
use protseg_linalg::eigen::{EigenOptions, Factor, smallest};
use rayon::prelude::*;

/// A clustering algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Clustering {
    /// d-wise affinities of collinear tuples, clique averaging, normalised spectral
    /// clustering, k-means started from the seeds.
    #[default]
    KWise,
    /// k-means in the embedding, started from the seeds.
    KMeans,
    /// k-lines: each cluster a line fitted by PCA, points reassigned to the nearest line,
    /// started from the seeded k-means partition.
    KLines,
}

/// Options of [`cluster`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClusterOptions {
    /// The clustering algorithm.
    pub clustering: Clustering,
    /// Tuples sampled per point (k-wise). Each point's tuples are drawn inside its own
    /// neighbourhood, so every point takes part in at least this many, and each of its
    /// neighbours in about `tuples_per_point * (d - 1) / |neighbourhood|` of them on its own
    /// account: 24 tuples give every neighbour pair a few samples, enough for the mean of
    /// `exp(-vol / sigma)` to settle (the crate docs show how results vary with it: flat from
    /// about 12 tuples on).
    pub tuples_per_point: usize,
    /// Neighbourhood radius of the tuples, in multiples of the median distance to the 16th
    /// nearest neighbour.
    pub radius_factor: f64,
    /// Seed of the tuple sampling.
    pub seed: u64,
    /// Most iterations of k-means or k-lines.
    pub max_iter: usize,
    /// The share of the points the tuples' radius graph must join (k-wise); while its
    /// largest component holds less, the radius grows by half, at most
    /// [`ClusterOptions::max_growth`] times.
    pub connect_fraction: f64,
    /// How many times the tuples' radius may grow.
    pub max_growth: usize,
    /// k-wise runs on a uniform random sample of at most this many points (drawn with
    /// [`ClusterOptions::seed`]), and every other point takes the cluster of its nearest
    /// sampled point: landmark spectral clustering. The cost of the spectral step grows
    /// faster than the cloud (its Laplacian's Cholesky factor fills as a 3-D mesh does),
    /// while a branch is cut as well from a few thousand of its points (the crate docs
    /// compare sampled and full partitions).
    pub max_points: usize,
    /// k-wise: start the spectral step's k-means from the mean spectral row of each cluster
    /// of the seeded k-means partition of the embedding, instead of from the rows of the
    /// points nearest the seeds. For seeds that may lie off their branch (the tracker's
    /// propagated centroids after a large motion): on jumping-jack at 200 voxels of height,
    /// every fourth frame, a seed on the hub made the arms one cluster and the ids of an arm
    /// and a leg swap (mean consistency 0.615), and this start gives 0.985. Not for seeds at
    /// the tips: on the stars it leaves 11 of 103 below ARI 0.95 instead of none (25 instead
    /// of 13 without the branch refinement), since seeded k-means from tips cuts the branches
    /// badly (ARI 0.556).
    pub start_from_kmeans: bool,
    /// k-wise: rounds of branch refinement after the spectral partition (0: none). Each
    /// cluster shaped like a branch (its variance along its principal axis at least
    /// [`BRANCH_ELONGATION`] times the rest) is modelled as the segment of that axis its
    /// points span, and each point of such a cluster moves to the branch whose segment is
    /// nearest, if it lies inside that branch's tube ([`BRANCH_TUBE`]); clusters of any other
    /// shape (a torso's blob) keep their points and take none. The spectral step mixes the
    /// points next to a junction, where every tuple is small whichever branches it spans; the
    /// segments cut there by geometry (the crate docs measure it on the stars and the
    /// bodies).
    pub branch_rounds: usize,
}

/// The least ratio of the variance along a cluster's principal axis to the rest of its
/// variance for [`ClusterOptions::branch_rounds`] to treat it as a branch. A segment of
/// length `L` and width `w` in the plane has the ratio `(L / w)^2`, and an isotropic blob in
/// `R^d` has `1 / (d - 1)`: 5 asks for a cluster a little over twice as long as wide (the
/// crate docs show how the results vary with it).
pub const BRANCH_ELONGATION: f64 = 5.0;

/// The radius of a branch's tube in [`ClusterOptions::branch_rounds`], in root mean square
/// distances of the branch's points to its axis: a point joins a branch only from inside
/// it. Without the tube, a straight segment's end can creep along a curved neighbour, one
/// round after another: on an embedded 50k-voxel walk whose spectral partition had lost a
/// limb (before the spectral k-means started from neighbourhood means), a leg gave 464 of
/// its 899 sampled points to the other leg in 10 rounds.
pub const BRANCH_TUBE: f64 = 5.0;

impl Default for ClusterOptions {
    fn default() -> Self {
        ClusterOptions {
            clustering: Clustering::KWise,
            tuples_per_point: 24,
            radius_factor: 1.5,
            seed: 0,
            max_iter: 100,
            connect_fraction: 0.99,
            max_growth: 4,
            max_points: 5_000,
            start_from_kmeans: false,
            branch_rounds: 10,
        }
    }
}

/// A partition of the cloud into as many clusters as seeds, cluster `j` grown from seed `j`.
#[derive(Debug, Clone, PartialEq)]
pub struct Partition {
    /// The cluster of each point.
    pub labels: Vec<u32>,
    /// The mean of each cluster's points (the seed's position for an empty cluster).
    pub centroids: Vec<Vec<f64>>,
    /// For each cluster, the point nearest to its centroid (docs/method.md 4's "3-D centroid": the
    /// data point whose embedding is nearest to the cluster's centroid).
    pub representatives: Vec<usize>,
    /// Points per cluster.
    pub sizes: Vec<usize>,
    /// Why k-wise clustering gave way to seeded k-means in the embedding for this partition,
    /// if it did (fewer points in the tuples' largest component than seeds, or no tuple).
    pub fallback: Option<String>,
}

/// The index of the nearest of `centres` to `x` (lowest index on ties).
fn nearest(x: &[f64], centres: &[Vec<f64>]) -> usize {
    let mut best = (f64::INFINITY, 0);
    for (j, c) in centres.iter().enumerate() {
        let d = distance2(x, c);
        if d < best.0 {
            best = (d, j);
        }
    }
    best.1
}

/// Lloyd's k-means over `rows` (`n x dims`) from the given centres; returns the labels.
fn lloyd(rows: &[f64], dims: usize, mut centres: Vec<Vec<f64>>, max_iter: usize) -> Vec<u32> {
    let n = rows.len() / dims;
    let mut labels = vec![u32::MAX; n];
    for _ in 0..max_iter.max(1) {
        let new: Vec<u32> = (0..n)
            .into_par_iter()
            .map(|i| nearest(&rows[i * dims..(i + 1) * dims], &centres) as u32)
            .collect();
        if new == labels {
            break;
        }
        labels = new;
        for (j, c) in centres.iter_mut().enumerate() {
            let members: Vec<usize> = (0..n).filter(|&i| labels[i] as usize == j).collect();
            if members.is_empty() {
                continue; // an empty cluster keeps its centre
            }
            for (a, slot) in c.iter_mut().enumerate() {
                *slot =
                    members.iter().map(|&i| rows[i * dims + a]).sum::<f64>() / members.len() as f64;
            }
        }
    }
    labels
}

/// Clusters `cloud` into `seeds.len()` clusters, cluster `j` started from the seed position
/// `seeds[j]` (docs/method.md 3.4 and 4). Deterministic for a given `options.seed`.
pub fn cluster(
    cloud: &Cloud,
    seeds: &[Vec<f64>],
    options: &ClusterOptions,
) -> Result<Partition, Error> {
    if seeds.is_empty() {
        return Err(Error::NoSeeds);
    }
    if let Some(s) = seeds.iter().find(|s| s.len() != cloud.dims) {
        return Err(Error::Shape(format!(
            "a seed of dimension {} for a cloud of dimension {}",
            s.len(),
            cloud.dims
        )));
    }
    if cloud.len() < seeds.len() {
        return Err(Error::TooFewPoints(cloud.len()));
    }
    let mut fallback = None;
    let labels = match options.clustering {
        Clustering::KMeans => lloyd(cloud.coords, cloud.dims, seeds.to_vec(), options.max_iter),
        Clustering::KLines => klines(cloud, seeds, options.max_iter),
        Clustering::KWise => kwise(cloud, seeds, options, &mut fallback)?,
    };
    let mut partition = summarise(cloud, seeds, labels);
    partition.fallback = fallback;
    Ok(partition)
}

fn summarise(cloud: &Cloud, seeds: &[Vec<f64>], labels: Vec<u32>) -> Partition {
    let k = seeds.len();
    let mut sizes = vec![0usize; k];
    let mut sums = vec![vec![0.0; cloud.dims]; k];
    for (i, &l) in labels.iter().enumerate() {
        sizes[l as usize] += 1;
        for (s, x) in sums[l as usize].iter_mut().zip(cloud.point(i)) {
            *s += x;
        }
    }
    let centroids: Vec<Vec<f64>> = (0..k)
        .map(|j| {
            if sizes[j] == 0 {
                seeds[j].clone()
            } else {
                sums[j].iter().map(|s| s / sizes[j] as f64).collect()
            }
        })
        .collect();
    let mut representatives = vec![usize::MAX; k];
    let mut best = vec![f64::INFINITY; k];
    for (i, &l) in labels.iter().enumerate() {
        let l = l as usize;
        let d = distance2(cloud.point(i), &centroids[l]);
        if d < best[l] {
            best[l] = d;
            representatives[l] = i;
        }
    }
    for (j, r) in representatives.iter_mut().enumerate() {
        if *r == usize::MAX {
            *r = (0..cloud.len())
                .min_by(|&a, &b| {
                    distance2(cloud.point(a), &seeds[j])
                        .total_cmp(&distance2(cloud.point(b), &seeds[j]))
                })
                .unwrap_or(0);
        }
    }
    Partition {
        labels,
        centroids,
        representatives,
        sizes,
        fallback: None,
    }
}

/// k-lines from the seeded k-means partition.
fn klines(cloud: &Cloud, seeds: &[Vec<f64>], max_iter: usize) -> Vec<u32> {
    let d = cloud.dims;
    let start = lloyd(cloud.coords, d, seeds.to_vec(), max_iter);
    until_stable(start, max_iter, |labels| {
        let lines: Vec<(DVector<f64>, DVector<f64>)> = (0..seeds.len())
            .map(|j| {
                let members: Vec<usize> = (0..cloud.len())
                    .filter(|&i| labels[i] as usize == j)
                    .collect();
                if members.len() < 2 {
                    let c = DVector::from_column_slice(&seeds[j]);
                    let u = if c.norm() > 0.0 {
                        c.normalize()
                    } else {
                        DVector::from_element(d, 1.0 / (d as f64).sqrt())
                    };
                    return (c, u);
                }
                let (mean, eig) = cloud.scatter(&members);
                (
                    mean,
                    eig.eigenvectors.column(eig.eigenvalues.imax()).into_owned(),
                )
            })
            .collect();
        (0..cloud.len())
            .into_par_iter()
            .map(|i| {
                let x = DVector::from_row_slice(cloud.point(i));
                let mut best = (f64::INFINITY, 0u32);
                for (j, (c, u)) in lines.iter().enumerate() {
                    let r = &x - c;
                    let along = r.dot(u);
                    let off = (r.norm_squared() - along * along).max(0.0);
                    if off < best.0 {
                        best = (off, j as u32);
                    }
                }
                best.1
            })
            .collect()
    })
}

/// Applies `step` to the labels until they no longer change, at most `rounds` times.
fn until_stable(
    mut labels: Vec<u32>,
    rounds: usize,
    step: impl Fn(&[u32]) -> Vec<u32>,
) -> Vec<u32> {
    for _ in 0..rounds {
        let new = step(&labels);
        if new == labels {
            break;
        }
        labels = new;
    }
    labels
}

/// The (d-1)-volume of the simplex spanned by `tuple` in `R^d`.
fn simplex_volume(cloud: &Cloud, tuple: &[usize]) -> f64 {
    let d = cloud.dims;
    let m = tuple.len() - 1;
    let base = cloud.point(tuple[0]);
    let g = DMatrix::from_fn(d, m, |a, c| cloud.point(tuple[c + 1])[a] - base[a]);
    let det = (g.transpose() * g).determinant().max(0.0);
    let factorial: f64 = (1..=m).map(|x| x as f64).product();
    det.sqrt() / factorial
}

/// k-wise clustering (docs/method.md 3). The tuples are drawn inside radius neighbourhoods,
/// grown like the tips' (by half, at most `max_growth` times) until they join
/// `connect_fraction` of the points: LLE collapses a limb's cross-sections into slices
/// farther apart than the first radius, and a component of the graph that the tuples leave
/// apart takes an eigenvector of its own, so that the partition follows the gaps instead of
/// the branches (on the walk fixture, 358 of 2,597 points lay outside the largest component
/// at the first radius). The spectral partition is made on the largest component; a point
/// outside it takes the cluster of its nearest point inside.
///
/// Above [`ClusterOptions::max_points`] points this runs on a uniform sample, and every
/// other point takes the cluster of its nearest sampled point.
/// A fallback to seeded k-means is told in `fallback`.
fn kwise(
    cloud: &Cloud,
    seeds: &[Vec<f64>],
    options: &ClusterOptions,
    fallback: &mut Option<String>,
) -> Result<Vec<u32>, Error> {
    let mut refined = |cloud: &Cloud| -> Result<Vec<u32>, Error> {
        let labels = kwise_all(cloud, seeds, options, fallback)?;
        Ok(refine_branches(
            cloud,
            labels,
            seeds.len(),
            options.branch_rounds,
        ))
    };
    let Some(kept) = cloud.sample(options.max_points.max(seeds.len()), options.seed) else {
        return refined(cloud);
    };
    let coords = cloud.gather(&kept);
    let sample = Cloud::new(&coords, cloud.dims)?;
    let labels = refined(&sample)?;
    Ok(cloud
        .nearest_in(&sample)?
        .into_iter()
        .map(|j| labels[j])
        .collect())
}

fn kwise_all(
    cloud: &Cloud,
    seeds: &[Vec<f64>],
    options: &ClusterOptions,
    fallback: &mut Option<String>,
) -> Result<Vec<u32>, Error> {
    let n = cloud.len();
    let joined = cloud.within_joined(
        options.radius_factor * cloud.median_knn_distance(16)?,
        options.connect_fraction,
        options.max_growth,
    )?;
    let (near, component, sizes) = (joined.near, joined.component, joined.sizes);
    let largest = (0..sizes.len())
        .max_by_key(|&c| (sizes[c], usize::MAX - c))
        .unwrap_or(0);
    if sizes.len() == 1 {
        return spectral(cloud, &near, seeds, options, fallback);
    }
    let members: Vec<usize> = (0..n)
        .filter(|&i| component[i] as usize == largest)
        .collect();
    if members.len() < seeds.len() {
        *fallback = Some(format!(
            "the tuples' largest component holds {} points for {} seeds",
            members.len(),
            seeds.len()
        ));
        return Ok(lloyd(
            cloud.coords,
            cloud.dims,
            seeds.to_vec(),
            options.max_iter,
        ));
    }
    let mut index = vec![u32::MAX; n];
    for (k, &i) in members.iter().enumerate() {
        index[i] = k as u32;
    }
    let coords = cloud.gather(&members);
    let inner = Cloud::new(&coords, cloud.dims)?;
    let inner_near: Vec<Vec<u32>> = members
        .iter()
        .map(|&i| near[i].iter().map(|&j| index[j as usize]).collect())
        .collect();
    let inner_labels = spectral(&inner, &inner_near, seeds, options, fallback)?;
    let outside: Vec<usize> = (0..n).filter(|&i| index[i] == u32::MAX).collect();
    let outside_coords = cloud.gather(&outside);
    let nearest = Cloud::new(&outside_coords, cloud.dims)?.nearest_in(&inner)?;
    let mut labels: Vec<u32> = index
        .iter()
        .map(|&k| inner_labels.get(k as usize).copied().unwrap_or(0))
        .collect();
    for (&i, &j) in outside.iter().zip(&nearest) {
        labels[i] = inner_labels[j];
    }
    Ok(labels)
}

/// A branch-shaped cluster's model: the segment of its principal axis its points span.
struct Segment {
    mean: DVector<f64>,
    axis: DVector<f64>,
    /// The span along the axis, from the mean: the 1st and 99th percentiles of the points'
    /// projections, so that a few stray points do not stretch it.
    from: f64,
    to: f64,
    /// The mean squared distance of the cluster's points to its axis.
    tube: f64,
}

impl Segment {
    /// The segment of a branch-shaped cluster, `None` for any other shape or fewer than three
    /// points.
    fn fit(cloud: &Cloud, members: &[usize]) -> Option<Segment> {
        if members.len() < 3 {
            return None;
        }
        let (mean, eig) = cloud.scatter(members);
        let along = eig.eigenvalues.max();
        let across = eig.eigenvalues.sum() - along;
        if along < BRANCH_ELONGATION * across {
            return None;
        }
        let axis = eig.eigenvectors.column(eig.eigenvalues.imax()).into_owned();
        let mut at: Vec<f64> = members
            .iter()
            .map(|&i| (DVector::from_row_slice(cloud.point(i)) - &mean).dot(&axis))
            .collect();
        at.sort_by(f64::total_cmp);
        let cut = at.len() / 100;
        Some(Segment {
            mean,
            axis,
            from: at[cut],
            to: at[at.len() - 1 - cut],
            tube: across / members.len() as f64,
        })
    }

    fn distance2(&self, x: &[f64]) -> f64 {
        let r = DVector::from_row_slice(x) - &self.mean;
        let at = r.dot(&self.axis).clamp(self.from, self.to);
        (r - &self.axis * at).norm_squared()
    }
}

/// [`ClusterOptions::branch_rounds`] rounds of branch refinement of a partition into `k`
/// clusters.
fn refine_branches(cloud: &Cloud, labels: Vec<u32>, k: usize, rounds: usize) -> Vec<u32> {
    until_stable(labels, rounds, |labels| {
        let mut members = vec![Vec::new(); k];
        for (i, &l) in labels.iter().enumerate() {
            members[l as usize].push(i);
        }
        let segments: Vec<Option<Segment>> =
            members.iter().map(|m| Segment::fit(cloud, m)).collect();
        (0..cloud.len())
            .into_par_iter()
            .map(|i| {
                if segments[labels[i] as usize].is_none() {
                    return labels[i];
                }
                let mut best = (f64::INFINITY, labels[i]);
                for (j, segment) in segments.iter().enumerate() {
                    if let Some(segment) = segment {
                        let d = segment.distance2(cloud.point(i));
                        let inside =
                            j as u32 == labels[i] || d <= BRANCH_TUBE.powi(2) * segment.tube;
                        if d < best.0 && inside {
                            best = (d, j as u32);
                        }
                    }
                }
                best.1
            })
            .collect()
    })
}

/// The spectral step of k-wise clustering on a cloud whose radius graph `near` is connected.
fn spectral(
    cloud: &Cloud,
    near: &[Vec<u32>],
    seeds: &[Vec<f64>],
    options: &ClusterOptions,
    fallback: &mut Option<String>,
) -> Result<Vec<u32>, Error> {
    let n = cloud.len();
    let d = cloud.dims;
    // d-tuples, and triples in the plane or on a line: the 1-volume of a pair is its length,
    // which measures no collinearity (on the 2-D stars, pairs leave 8 more of the 103 below
    // ARI 0.95).
    let size = d.max(3);
    // 1. Sample tuples inside neighbourhoods and measure their simplex volumes.
    let tuples = sampled_tuples(cloud, near, size, options);
    let mut volumes: Vec<f64> = tuples.iter().flatten().map(|t| t.1).collect();
    if volumes.is_empty() {
        *fallback = Some(format!(
            "no {size}-tuple fits in the neighbourhoods of the {n} points"
        ));
        return Ok(lloyd(cloud.coords, d, seeds.to_vec(), options.max_iter));
    }
    let mid = volumes.len() / 2;
    let sigma = *volumes.select_nth_unstable_by(mid, f64::total_cmp).1;
    let sigma = sigma.max(f64::MIN_POSITIVE);
    // 2. Clique averaging: w_ij = mean affinity of the sampled tuples holding both i and j.
    let merged = clique_averages(&tuples, sigma, n);
    // 3. The normalised Laplacian L = I - D^-1/2 W D^-1/2 and its smallest eigenvectors
    //    (the leading ones of the normalised affinity, Ng-Jordan-Weiss).
    let laplacian = normalised_laplacian(&merged);
    let k = seeds.len();
    let e = k;
    let spectral = spectral_rows(&laplacian, e)?;
    // 4. k-means in the spectral space, started from the mean row of the neighbourhood of the
    //    point nearest each seed (a single row can be an outlier: on a 5,000-point sample of
    //    a 50k-voxel walk, the row of a tip's point held its cluster to that one point, ARI
    //    against the limbs 0.767 against 0.862 from the mean), or from the mean rows of the
    //    seeded k-means partition's clusters (an empty one keeps its seed's row).
    let mut centres = neighbourhood_centres(cloud, near, seeds, &spectral, e);
    if options.start_from_kmeans {
        let start = lloyd(cloud.coords, d, seeds.to_vec(), options.max_iter);
        kmeans_centres(&mut centres, &start, &spectral, e);
    }
    Ok(lloyd(&spectral, e, centres, options.max_iter))
}

/// `options.tuples_per_point` tuples of `size` points for each point of `cloud`, the point
/// and others drawn from its neighbourhood in `near` (none for a point with too few
/// neighbours), each with its simplex volume: per point, in the points' order.
fn sampled_tuples(
    cloud: &Cloud,
    near: &[Vec<u32>],
    size: usize,
    options: &ClusterOptions,
) -> Vec<Vec<(Vec<usize>, f64)>> {
    (0..cloud.len())
        .into_par_iter()
        .map(|i| {
            let nb = &near[i];
            if nb.len() < size - 1 {
                return Vec::new();
            }
            let mut rng = Rng::new(options.seed, i as u64);
            let mut out = Vec::with_capacity(options.tuples_per_point);
            for _ in 0..options.tuples_per_point {
                let mut t = vec![i];
                let mut guard = 0;
                while t.len() < size && guard < 64 {
                    let j = nb[rng.below(nb.len())] as usize;
                    if !t.contains(&j) {
                        t.push(j);
                    }
                    guard += 1;
                }
                if t.len() == size {
                    let v = simplex_volume(cloud, &t);
                    out.push((t, v));
                }
            }
            out
        })
        .collect()
}

/// The clique-averaged affinities of `n` points from their sampled `tuples` (a tuple of
/// volume `v` has the affinity `exp(-v / sigma)`): for each point, the points it shares a
/// tuple with, in increasing order, and the mean affinity of those tuples.
fn clique_averages(
    tuples: &[Vec<(Vec<usize>, f64)>],
    sigma: f64,
    n: usize,
) -> Vec<(Vec<u32>, Vec<f64>)> {
    let mut rows: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
    for (t, v) in tuples.iter().flatten() {
        let h = (-v / sigma).exp();
        for a in 0..t.len() {
            for b in 0..t.len() {
                if a != b {
                    rows[t[a]].push((t[b] as u32, h));
                }
            }
        }
    }
    rows.into_par_iter()
        .map(|mut r| {
            r.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
            let mut cols = Vec::new();
            let mut vals: Vec<f64> = Vec::new();
            let mut counts: Vec<f64> = Vec::new();
            for (j, h) in r {
                if cols.last() == Some(&j) {
                    *vals.last_mut().unwrap_or(&mut 0.0) += h;
                    *counts.last_mut().unwrap_or(&mut 0.0) += 1.0;
                } else {
                    cols.push(j);
                    vals.push(h);
                    counts.push(1.0);
                }
            }
            for (v, c) in vals.iter_mut().zip(&counts) {
                *v /= c;
            }
            (cols, vals)
        })
        .collect()
}

/// The normalised Laplacian `I - D^-1/2 W D^-1/2` of the affinities `merged` (each row's
/// columns in increasing order, as [`clique_averages`] gives them).
fn normalised_laplacian(merged: &[(Vec<u32>, Vec<f64>)]) -> SymMatrix {
    let degree: Vec<f64> = merged.iter().map(|(_, v)| v.iter().sum::<f64>()).collect();
    let inv_sqrt: Vec<f64> = degree
        .iter()
        .map(|&g| if g > 0.0 { 1.0 / g.sqrt() } else { 0.0 })
        .collect();
    let mut row_ptr = vec![0usize];
    let mut cols = Vec::new();
    let mut vals = Vec::new();
    for (i, (c, v)) in merged.iter().enumerate() {
        let mut diagonal_done = false;
        for (&j, &w) in c.iter().zip(v) {
            if !diagonal_done && j as usize > i {
                cols.push(i as u32);
                vals.push(1.0);
                diagonal_done = true;
            }
            cols.push(j);
            vals.push(-w * inv_sqrt[i] * inv_sqrt[j as usize]);
        }
        if !diagonal_done {
            cols.push(i as u32);
            vals.push(1.0);
        }
        row_ptr.push(cols.len());
    }
    SymMatrix {
        n: merged.len(),
        row_ptr,
        cols,
        vals,
    }
}

/// The rows (`n x e`, row-major) of the matrix of the `e` smallest eigenvectors of
/// `laplacian`, each normalised to unit length (a zero row stays zero).
fn spectral_rows(laplacian: &SymMatrix, e: usize) -> Result<Vec<f64>, Error> {
    let n = laplacian.n;
    let eigen_options = EigenOptions::default();
    let factor = Factor::new(laplacian, 1e-10)?;
    let pairs = smallest(laplacian, &factor, e, &[], None, &eigen_options)?;
    let mut spectral = vec![0.0; n * e];
    for i in 0..n {
        let norm = pairs
            .vectors
            .iter()
            .map(|v| v[i] * v[i])
            .sum::<f64>()
            .sqrt();
        for (c, v) in pairs.vectors.iter().enumerate() {
            spectral[i * e + c] = if norm > 0.0 { v[i] / norm } else { 0.0 };
        }
    }
    Ok(spectral)
}

/// For each seed, the mean of the `spectral` rows (`e` wide) of the point of `cloud` nearest
/// it (lowest index on ties) and of that point's neighbours in `near`.
fn neighbourhood_centres(
    cloud: &Cloud,
    near: &[Vec<u32>],
    seeds: &[Vec<f64>],
    spectral: &[f64],
    e: usize,
) -> Vec<Vec<f64>> {
    let n = cloud.len();
    seeds
        .iter()
        .map(|s| {
            let i = (0..n)
                .min_by(|&a, &b| {
                    distance2(cloud.point(a), s)
                        .total_cmp(&distance2(cloud.point(b), s))
                        .then(a.cmp(&b))
                })
                .unwrap_or(0);
            let mut centre = spectral[i * e..(i + 1) * e].to_vec();
            for &j in &near[i] {
                let row = &spectral[j as usize * e..(j as usize + 1) * e];
                for (c, x) in centre.iter_mut().zip(row) {
                    *c += x;
                }
            }
            let count = (1 + near[i].len()) as f64;
            centre.iter().map(|c| c / count).collect()
        })
        .collect()
}

/// Replaces each of `centres` by the mean `spectral` row (`e` wide) of its cluster in the
/// partition `start`; the centre of an empty cluster stays as it is.
fn kmeans_centres(centres: &mut [Vec<f64>], start: &[u32], spectral: &[f64], e: usize) {
    let k = centres.len();
    let mut sums = vec![vec![0.0; e]; k];
    let mut counts = vec![0usize; k];
    for (i, &j) in start.iter().enumerate() {
        counts[j as usize] += 1;
        for (sum, x) in sums[j as usize]
            .iter_mut()
            .zip(&spectral[i * e..(i + 1) * e])
        {
            *sum += x;
        }
    }
    for ((centre, sum), &count) in centres.iter_mut().zip(sums).zip(&counts) {
        if count > 0 {
            *centre = sum.iter().map(|x| x / count as f64).collect();
        }
    }
}
