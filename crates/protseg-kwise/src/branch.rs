//! Branch terminations, tips and the number of clusters (docs/method.md 2; the paper's section 3.2).

use crate::Error;
use crate::cloud::Cloud;
use nalgebra::DVector;
use rayon::prelude::*;

/// How terminations are found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TipOptions {
    /// Neighbourhood radius, in multiples of the median distance to the `scale_neighbour`-th
    /// nearest neighbour (so that a neighbourhood holds enough points to fit a line).
    pub radius_factor: f64,
    /// Which neighbour sets the scale.
    pub scale_neighbour: usize,
    /// A neighbour counts as "on the other side" when its projection is beyond this fraction
    /// of the radius (absorbs the thickness of a branch's end).
    pub side_margin: f64,
    /// Tips with fewer terminations than this are dropped as noise (1 keeps every group: at a
    /// large enough radius only the extreme points of a branch pass the test).
    pub min_group: usize,
    /// The share of the points the radius graph must connect. LLE can collapse each
    /// cross-section of a limb to nearly one point, so that a branch becomes a ladder of
    /// slices farther apart than the radius and every slice looks like an end; while the
    /// largest component of the radius graph holds less than this share, the radius grows by
    /// half, at most [`TipOptions::max_growth`] times.
    pub connect_fraction: f64,
    /// How many times the radius may grow to connect the cloud.
    pub max_growth: usize,
    /// A tip's seed must be the point farthest from the centroid within this many radii, up
    /// to [`TipOptions::outward_margin`]: the end of a branch. LLE can cut a thick limb into a
    /// stack of flat slices, each wider than the radius, whose edges pass the termination
    /// test; the next slice is about a radius farther out (and may not be joined to this one
    /// in the radius graph), so their edges are no branch ends.
    pub outermost: f64,
    /// And within this many radii of geodesic distance along the radius graph, up to the same
    /// margin. The surface of the bulk passes the blunt-end test, with bumps that are
    /// outermost within two radii; within three, the bulk reaches farther out (by 0.4 to 0.7
    /// radii on jumping-jack at 120 voxels of height). Geodesic, so that a short branch's tip
    /// is not judged against points of its neighbour branches: on the 105 stars, a Euclidean
    /// window of 3 radii leaves 88 exact.
    pub outermost_geodesic: f64,
    /// How much farther from the centroid than a tip's seed, in radii, a point within
    /// [`TipOptions::outermost`] radii may be: a quarter, the same share of the radius as the
    /// inward shift of a blunt end's neighbours; the slices of a stack step out by a radius or
    /// more (1.0 to 1.3 on jumping-jack at 100 voxels of height).
    pub outward_margin: f64,
    /// Above this many points, terminations are sought on a uniform random sample of this
    /// many (a fixed seed): the radius is measured on the sample and spans as many of its
    /// points as it would of a sparser cloud, while the cost of the neighbourhoods grows with
    /// the points times their neighbours.
    pub max_points: usize,
}

impl Default for TipOptions {
    fn default() -> Self {
        TipOptions {
            radius_factor: 4.0,
            scale_neighbour: 16,
            side_margin: 0.1,
            min_group: 1,
            connect_fraction: 0.99,
            max_growth: 4,
            outermost: 2.0,
            outermost_geodesic: 3.0,
            outward_margin: 0.25,
            max_points: 5_000,
        }
    }
}

/// A tip: a group of terminations at the end of one branch.
#[derive(Debug, Clone, PartialEq)]
pub struct Tip {
    /// The termination farthest from the cloud's centroid: the tip's seed point.
    pub point: usize,
    /// All the terminations of the group.
    pub members: Vec<usize>,
}

/// The result of branch detection.
#[derive(Debug, Clone, PartialEq)]
pub struct Branches {
    /// The radius used.
    pub radius: f64,
    /// Whether each point is a termination.
    pub termination: Vec<bool>,
    /// The tips, farthest from the centroid first.
    pub tips: Vec<Tip>,
}

impl Branches {
    /// The number of clusters, `tips + 1` (the torso).
    pub fn clusters(&self) -> usize {
        self.tips.len() + 1
    }
}

/// The principal direction of a set of points (unit vector).
fn principal_direction(cloud: &Cloud, members: &[usize]) -> DVector<f64> {
    let (_, eig) = cloud.scatter(members);
    let top = eig.eigenvalues.imax();
    eig.eigenvectors.column(top).into_owned()
}

/// The points within geodesic distance `reach` of `source` along the radius graph `near`
/// (edges weighted by their length), by Dijkstra's algorithm stopped at `reach`.
fn within_geodesic(cloud: &Cloud, near: &[Vec<u32>], source: usize, reach: f64) -> Vec<usize> {
    use std::cmp::Reverse;
    use std::collections::{BinaryHeap, HashMap};
    // Non-negative floats order as their bits do.
    let mut best: HashMap<usize, f64> = HashMap::from([(source, 0.0)]);
    let mut done = Vec::new();
    let mut heap = BinaryHeap::from([(Reverse(0f64.to_bits()), source)]);
    while let Some((Reverse(bits), i)) = heap.pop() {
        let d = f64::from_bits(bits);
        if d > best[&i] {
            continue;
        }
        done.push(i);
        for &j in &near[i] {
            let j = j as usize;
            let dj = d + cloud.distance2(i, j).sqrt();
            if dj <= reach && best.get(&j).is_none_or(|&b| dj < b) {
                best.insert(j, dj);
                heap.push((Reverse(dj.to_bits()), j));
            }
        }
    }
    done
}

/// Finds the terminations and tips of an embedded cloud.
///
/// A point is a termination when, in its neighbourhood (radius from the data: `radius_factor`
/// times the median distance to the `scale_neighbour`-th neighbour, grown until the radius
/// graph connects `connect_fraction` of the points), all neighbours project on one side of it
/// along their best-fitting line, or (a blunt end wider than the radius, across which the
/// best line lies) their mean is at least a quarter of the radius inward and none is on the
/// other side of it. Terminations within one radius of each other form a tip; groups smaller
/// than `min_group` are dropped, and so are groups whose seed is not the point farthest from
/// the centroid within `outermost` radii and within `outermost_geodesic` radii of geodesic
/// distance, up to `outward_margin` (no branch end).
///
/// A cloud of more than [`TipOptions::max_points`] points is sampled first: its tips are the
/// sample's, by their indices in the cloud, and only sampled points can be terminations.
pub fn find_tips(cloud: &Cloud, options: &TipOptions) -> Result<Branches, Error> {
    let Some(kept) = cloud.sample(options.max_points.max(options.scale_neighbour + 2), 0) else {
        return tips_of(cloud, options);
    };
    let coords = cloud.gather(&kept);
    let sampled = tips_of(&Cloud::new(&coords, cloud.dims)?, options)?;
    let mut termination = vec![false; cloud.len()];
    for (&i, &t) in kept.iter().zip(&sampled.termination) {
        termination[i] = t;
    }
    let tips = sampled
        .tips
        .into_iter()
        .map(|tip| Tip {
            point: kept[tip.point],
            members: tip.members.into_iter().map(|m| kept[m]).collect(),
        })
        .collect();
    Ok(Branches {
        radius: sampled.radius,
        termination,
        tips,
    })
}

/// The terminations and tips of a cloud of at least `scale_neighbour + 2` points (an error
/// for fewer): [`find_tips`] on the whole cloud.
fn tips_of(cloud: &Cloud, options: &TipOptions) -> Result<Branches, Error> {
    let n = cloud.len();
    if n < options.scale_neighbour + 2 {
        return Err(Error::TooFewPoints(n));
    }
    let joined = cloud.within_joined(
        options.radius_factor * cloud.median_knn_distance(options.scale_neighbour)?,
        options.connect_fraction,
        options.max_growth,
    )?;
    let (radius, near) = (joined.radius, joined.near);
    let termination: Vec<bool> = (0..n)
        .into_par_iter()
        .map(|i| is_termination(cloud, &near, i, radius, options.side_margin))
        .collect();
    let groups = termination_groups(&termination, &near);
    let tips = ranked_tips(cloud, &near, groups, radius, options);
    Ok(Branches {
        radius,
        termination,
        tips,
    })
}

/// Whether point `i` of `cloud`, with its neighbours `near[i]` within `radius`, is a
/// termination: its neighbours all on one side of it along their best-fitting line (beyond
/// `side_margin` of the radius), or a blunt end.
fn is_termination(
    cloud: &Cloud,
    near: &[Vec<u32>],
    i: usize,
    radius: f64,
    side_margin: f64,
) -> bool {
    let members: Vec<usize> = std::iter::once(i)
        .chain(near[i].iter().map(|&j| j as usize))
        .collect();
    if members.len() < 4 {
        return false;
    }
    let u = principal_direction(cloud, &members);
    let at = |j: usize| {
        cloud
            .point(j)
            .iter()
            .zip(u.iter())
            .map(|(a, b)| a * b)
            .sum::<f64>()
    };
    let here = at(i);
    let margin = side_margin * radius;
    let (mut before, mut after) = (0, 0);
    for &j in &near[i] {
        let t = at(j as usize) - here;
        if t < -margin {
            before += 1;
        } else if t > margin {
            after += 1;
        }
    }
    if before == 0 || after == 0 {
        return true;
    }
    is_blunt_end(cloud, &near[i], i, radius, margin)
}

/// Whether point `i` of `cloud`, with its neighbours `near_i` within `radius`, is a blunt end
/// wider than the radius: the best line lies across it, but the neighbours' mean lies well
/// inward (a half-ball's mean is 3/8 of the radius from its centre, a half-segment's 1/2; a
/// point inside a thin branch has it within the branch's thickness), and every neighbour is
/// on that side (to within `margin`).
fn is_blunt_end(cloud: &Cloud, near_i: &[u32], i: usize, radius: f64, margin: f64) -> bool {
    let p = cloud.point(i);
    let mut inward = vec![0.0; cloud.dims];
    for &j in near_i {
        for (v, (a, b)) in inward.iter_mut().zip(cloud.point(j as usize).iter().zip(p)) {
            *v += a - b;
        }
    }
    let norm = inward.iter().map(|v| v * v).sum::<f64>().sqrt();
    norm > 0.25 * radius * near_i.len() as f64
        && near_i.iter().all(|&j| {
            let t: f64 = cloud
                .point(j as usize)
                .iter()
                .zip(p)
                .zip(&inward)
                .map(|((a, b), v)| (a - b) * v)
                .sum();
            t >= -margin * norm
        })
}

/// The groups of terminations: the connected components of the terminations' radius graph
/// `near`, each in the order of its breadth-first search from its lowest point, lowest first.
fn termination_groups(termination: &[bool], near: &[Vec<u32>]) -> Vec<Vec<usize>> {
    let n = termination.len();
    let mut group = vec![usize::MAX; n];
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for start in 0..n {
        if !termination[start] || group[start] != usize::MAX {
            continue;
        }
        let id = groups.len();
        let mut members = vec![start];
        group[start] = id;
        let mut k = 0;
        while k < members.len() {
            let i = members[k];
            for &j in &near[i] {
                let j = j as usize;
                if termination[j] && group[j] == usize::MAX {
                    group[j] = id;
                    members.push(j);
                }
            }
            k += 1;
        }
        groups.push(members);
    }
    groups
}

/// The tips of the termination `groups` of `cloud` (radius graph `near` of `radius`): the
/// groups of at least `min_group` terminations, each with its members sorted and its point
/// farthest from the centroid as its seed, whose seed is the outermost point around it; the
/// farthest from the centroid first.
fn ranked_tips(
    cloud: &Cloud,
    near: &[Vec<u32>],
    groups: Vec<Vec<usize>>,
    radius: f64,
    options: &TipOptions,
) -> Vec<Tip> {
    let n = cloud.len();
    let centroid: Vec<f64> = (0..cloud.dims)
        .map(|a| (0..n).map(|i| cloud.point(i)[a]).sum::<f64>() / n as f64)
        .collect();
    let from_centre = |i: usize| {
        cloud
            .point(i)
            .iter()
            .zip(&centroid)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
    };
    let reach2 = (options.outermost * radius).powi(2);
    let geodesic = options.outermost_geodesic * radius;
    let outermost = |p: usize| {
        let bound = (from_centre(p).sqrt() + options.outward_margin * radius).powi(2);
        (0..n).all(|j| cloud.distance2(p, j) > reach2 || from_centre(j) <= bound)
            && within_geodesic(cloud, near, p, geodesic)
                .into_iter()
                .all(|j| from_centre(j) <= bound)
    };
    let mut tips: Vec<Tip> = groups
        .into_iter()
        .filter(|g| g.len() >= options.min_group)
        .map(|mut members| {
            members.sort_unstable();
            let point = *members
                .iter()
                .max_by(|&&a, &&b| from_centre(a).total_cmp(&from_centre(b)).then(b.cmp(&a)))
                .unwrap_or(&members[0]);
            Tip { point, members }
        })
        .filter(|tip| outermost(tip.point))
        .collect();
    tips.sort_by(|a, b| {
        from_centre(b.point)
            .total_cmp(&from_centre(a.point))
            .then(a.point.cmp(&b.point))
    });
    tips
}

/// The torso seed (docs/method.md 4): the embedded point nearest to the origin of the embedding
/// (its centroid, for a unit-covariance LLE embedding).
pub fn torso_seed(cloud: &Cloud) -> usize {
    let norm = |i: usize| cloud.point(i).iter().map(|x| x * x).sum::<f64>();
    (0..cloud.len())
        .min_by(|&a, &b| norm(a).total_cmp(&norm(b)).then(a.cmp(&b)))
        .unwrap_or(0)
}
