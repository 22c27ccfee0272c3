//! Temporally coherent segmentation of a sequence: seeds, propagation, merge and split of
//! clusters, stable cluster identities and events (METHOD.md 4; the paper's sections 3.3 to
//! 3.5).
//!
//! A [`Tracker`] takes the frames one at a time ([`Tracker::step`]) and keeps only what the
//! next frame needs (the live clusters' ids and 3-D centroids), so memory does not grow with
//! the length of the sequence.
//!
//! - Frame 0: the seeds are the branch tips of the embedding plus a torso seed (the embedded
//!   point nearest to the embedding's centroid, METHOD.md 4).
//! - Frame `t > 0`: the 3-D centroids of frame `t - 1` (for each cluster the data point whose
//!   embedding is nearest to the cluster's centroid in the embedding) are appended to the
//!   frame's points and embedded with them; their embeddings are the propagated seeds
//!   ([`Propagation::Append`], the paper's way), or they are placed by out-of-sample extension
//!   ([`Propagation::Extend`]).
//! - Optionally ([`Options::extremity_reach`], off by default), tips are checked in 3-D: a
//!   tip from which another, higher tip can be reached along the body without descending (in
//!   geodesic distance from the centre) lies on the way to it, not at an end, and is dropped.
//!   A knee on the way to the foot (walk) and, while the hands are joined, a shoulder on the
//!   way to them (clap) pass the embedding's tests.
//! - Merge and split (section 3.4, read for robustness; the paper's test is "two propagated
//!   seeds in one k-means part of the tips"): the frame is first clustered from the
//!   propagated seeds alone. A limb's cluster that holds no tip has lost its branch end;
//!   when its voxels also touch another cluster over more than their usual contact, the two
//!   *merge* under the older id (of several such clusters, the one touched most among those
//!   near the voxel where the limb's last tip was). A tip that falls in the torso's cluster, or in a cluster
//!   that already holds a nearer tip, is a branch without a seed: it seeds a new cluster, a
//!   *split*, with an id never used before. Both must be seen for
//!   [`Options::persistence`] consecutive frames, because tips flicker on coarse frames.
//! - A part takes the identity of the oldest seed that ends up inside it (the clustering can
//!   carry a part away from the seed it started from when a contact changes the embedding).
//!   Under seeded k-means, when a seed ends outside the part named after it (an arm leaving
//!   the chest pulls the torso's cluster onto it, the torso's onto the head's), the torso's
//!   tip nearest to that seed anchors a provisional seed, the frame is clustered again, and
//!   the provisional part goes back to the torso, to be split off when the split is due.
//! - Clustering from the seeds: seeded k-means by default, k-wise behind
//!   [`protseg_kwise::Method::KWise`] (see below).
//!
//! Mean (minimum) consistency on the committed fixtures (64 voxels of height, 20 frames,
//! k from the data, eigenvectors 1..4; `cargo test -p protseg-tests --test track --
//! --ignored --nocapture` prints the table):
//!
//! | fixture | k-means, persistence 2 | k-means, 1 | k-means, 3 | k-wise, 2 | k-means, 2, tips checked in 3-D |
//! | --- | --- | --- | --- | --- | --- |
//! | walk | 0.937 (0.860) | 0.765 (0.632) | 0.972 (0.895) | 0.965 (0.893) | 0.972 (0.895) |
//! | wave | 0.981 (0.965) | 0.981 (0.965) | 0.981 (0.965) | 0.993 (0.991) | 0.981 (0.965) |
//! | jumping-jack | 0.966 (0.946) | 0.966 (0.946) | 0.966 (0.946) | 0.987 (0.969) | 0.966 (0.946) |
//! | clap | 0.918 (0.773) | 0.882 (0.703) | 0.931 (0.842) | 0.915 (0.620) | 0.898 (0.768) |
//! | arm-to-torso | 0.950 (0.817) | 0.848 (0.562) | 0.950 (0.817) | 0.936 (0.551) | 0.940 (0.776) |
//! | wake-up | 0.950 (0.719) | 0.950 (0.713) | 0.950 (0.717) | 0.912 (0.700) | 0.950 (0.719) |
//! | surf | 0.991 (0.988) | 0.991 (0.988) | 0.991 (0.988) | 0.988 (0.975) | 0.991 (0.988) |
//! | hand | 0.759 (0.267) | 0.712 (0.049) | 0.766 (0.285) | 0.606 (0.209) | 0.762 (0.259) |
//! | quadruped | 0.864 (0.742) | 0.584 (0.481) | 0.864 (0.742) | 0.892 (0.692) | 0.864 (0.742) |
//!
//! With the tips checked in 3-D, clap and arm-to-torso merge their arms on contact; each
//! merge and split lowers the consistency of the parts it touches for the rest of the run (an
//! id is never reused). At their full lengths (64 voxels of height) both also split the arm
//! off again within two frames of the contact ending, and no other id changes.
//!
//! The segmentation itself, k-means against k-wise (persistence 2): adjusted Rand index and
//! purity against the `limbs` segmentation, mean over frames, and seconds for the 20 frames
//! (`protseg segment FIXTURE --clustering kmeans|kwise`, then `protseg eval`):
//!
//! | fixture | ARI, k-means | ARI, k-wise | purity, k-means | purity, k-wise | s, k-means | s, k-wise |
//! | --- | --- | --- | --- | --- | --- | --- |
//! | walk | 0.735 | 0.822 | 0.912 | 0.938 | 2.3 | 4.3 |
//! | wave | 0.782 | 0.903 | 0.921 | 0.965 | 2.0 | 4.1 |
//! | jumping-jack | 0.763 | 0.934 | 0.916 | 0.976 | 1.9 | 4.4 |
//! | clap | 0.717 | 0.849 | 0.904 | 0.952 | 2.2 | 4.4 |
//! | arm-to-torso | 0.710 | 0.845 | 0.901 | 0.943 | 2.1 | 4.6 |
//! | wake-up | 0.779 | 0.622 | 0.907 | 0.847 | 2.5 | 4.8 |
//! | surf | 0.750 | 0.888 | 0.910 | 0.962 | 1.9 | 3.9 |
//! | hand | 0.442 | 0.671 | 0.837 | 0.892 | 7.6 | 13.6 |
//! | quadruped | 0.632 | 0.838 | 0.907 | 0.939 | 5.7 | 10.6 |
//!
//! A frame that fails (too few points, a solver that does not converge) returns its error and
//! leaves the tracker as it was, so the next good frame is seeded from the last good one.
//!
//! ```
//! use protseg_body::{Spec, generate};
//! use protseg_track::{Options, Tracker};
//! let mut spec = Spec::new("walk");
//! spec.height = 48;
//! spec.frames = Some(2);
//! let walk = generate(&spec).unwrap();
//! let mut tracker = Tracker::new(Options::default());
//! for frame in &walk.frames {
//!     let points: Vec<[f64; 3]> = frame.points.iter().map(|p| p.map(f64::from)).collect();
//!     let result = tracker.step(&points).unwrap();
//!     assert_eq!(result.labels.len(), points.len());
//! }
//! ```

use protseg_graph::{DEFAULT_JUMP, DEFAULT_K_CANDIDATES, DEFAULT_TOLERANCE, choose_k};
use protseg_kwise::{
    Branches, Cloud, ClusterOptions, Method, TipOptions, cluster, find_tips, torso_seed,
};
use protseg_lle::{Embedding, Params, embed, extend};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// What can go wrong with a frame.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// Points that cannot be segmented as given (empty, not finite).
    #[error("{0}")]
    Input(String),
    /// Choosing k failed.
    #[error(transparent)]
    Graph(#[from] protseg_graph::Error),
    /// The embedding failed.
    #[error(transparent)]
    Embed(#[from] protseg_lle::Error),
    /// Branch detection or clustering failed.
    #[error(transparent)]
    Cluster(#[from] protseg_kwise::Error),
}

/// How the seeds are carried from one frame to the next (METHOD.md 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Propagation {
    /// Append the previous 3-D centroids to the frame before embedding it (the paper's way).
    #[default]
    Append,
    /// Embed the frame alone and place the previous 3-D centroids by out-of-sample extension.
    Extend,
}

/// Options of the tracker.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Neighbours per point; `None` chooses k on the first frame from the data (METHOD.md 7)
    /// and keeps it for the sequence.
    pub k: Option<usize>,
    /// LLE parameters (`k` is overridden by the field above).
    pub lle: Params,
    /// Branch detection.
    pub tips: TipOptions,
    /// Clustering.
    pub cluster: ClusterOptions,
    /// Seed propagation.
    pub propagation: Propagation,
    /// Consecutive frames a merge or split must be seen in before it is made. Tips flicker
    /// on coarse or noisy frames (a hand that grazes the thigh for a frame); 1 is the paper's
    /// rule, acting on every frame's evidence.
    pub persistence: usize,
    /// Frames with more points than this are segmented on a grid sub-sample of at most this
    /// many points ([`protseg_graph::subsample_to`]; the paper sub-samples to save time,
    /// section 4.4.3), and every point takes the label of its cell's sampled point. `None`
    /// segments every point.
    pub max_points: Option<usize>,
    /// A tip must end a protrusion of its own in 3-D. With `g` the geodesic distance from
    /// the voxel nearest the centroid and `h` this share of the largest `g`, a tip is dropped
    /// when the voxel of another tip more than `h` higher can be reached from its voxel
    /// without descending more than `h`: it lies on the way to that tip. The joined arms of a
    /// clap embed as one branch plus a bump at a shoulder, which passes the embedding's tests
    /// and keeps the arm's cluster alive, so that the merge is never made; in 3-D the arm
    /// climbs on from the shoulder to the joined hands' tip. `0` keeps every tip.
    ///
    /// Off (`0`) by default. At 0.1 clap merges and splits on time and walk's knees stop
    /// splitting its legs (the 64-voxel walk 0.937 to 0.972), but every merge and split
    /// brings new ids, some early or wrong: arm-to-torso 0.950 to 0.940, crane at pitch 0.018
    /// 0.949 to 0.879 (at 0.009 0.942 to 0.905), walk with holes at the wrists 0.932 to 0.813
    /// (ARCHITECTURE.md, `protseg-track`).
    pub extremity_reach: f64,
}

impl Default for Options {
    /// Eigenvectors 1..4: with 1..3 the head is usually no branch of its own (METHOD.md 9, the
    /// paper's figure 12), and the fourth resolves it on every fixture motion.
    ///
    /// Clustering by seeded k-means, with k-wise behind [`Method::KWise`]. On the nine 64-voxel
    /// fixtures k-wise cuts the limbs better (adjusted Rand index against the `limbs`
    /// segmentation higher on eight of them, e.g. jumping-jack 0.934 against 0.763, wave 0.903
    /// against 0.782) but keeps identities less well on four (consistency on `hand` 0.606
    /// against 0.759, `wake-up` 0.912 against 0.950, the lowest `arm-to-torso` frame 0.551
    /// against 0.817 and `clap` frame 0.620 against 0.773) and takes twice the time: the
    /// tables in the crate docs. At 200 voxels of height it is the better one on clean
    /// bodies, but on large motions at 64 voxels and on corrupted data at 64 and 200 it loses
    /// identities that k-means keeps (ARCHITECTURE.md, `protseg-track`). A persistence of two
    /// frames: one frame of evidence makes spurious merges and splits of flickering tips
    /// (walk: mean consistency 0.765 at 1, 0.937 at 2, 0.972 at 3); three acts later on a
    /// contact than the two frames a user would accept.
    fn default() -> Self {
        Options {
            k: None,
            lle: Params {
                eigenvectors: vec![1, 2, 3, 4],
                ..Params::default()
            },
            tips: TipOptions::default(),
            cluster: ClusterOptions {
                method: Method::KMeans,
                ..ClusterOptions::default()
            },
            propagation: Propagation::default(),
            persistence: 2,
            max_points: Some(DEFAULT_MAX_POINTS),
            extremity_reach: 0.0,
        }
    }
}

/// The default of [`Options::max_points`]. The cost of a frame grows faster than its size
/// (the sparse Cholesky factor of LLE's `M` fills as a 3-D mesh does), while the segmentation
/// of a body is as good at 64 to 128 voxels of height as at any finer resolution (`cargo xtask
/// experiments`, resolution with `k x s` constant): 25,000 voxels is a body about 110 voxels
/// tall.
pub const DEFAULT_MAX_POINTS: usize = 25_000;

/// A merge or a split.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Event {
    /// `"merge"` or `"split"`.
    pub kind: EventKind,
    /// A merge: the merged ids, ascending. A split: the cluster split from, then the new one.
    pub clusters: Vec<u32>,
    /// A merge: the id kept (the oldest). A split: the new id.
    pub into: u32,
}

/// The kind of an [`Event`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EventKind {
    /// Clusters joined (parts touch).
    Merge,
    /// A new cluster appeared (parts separated).
    Split,
}

/// One cluster of a frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cluster {
    /// Its id, stable over the sequence.
    pub id: u32,
    /// The mean of its voxels.
    pub centroid: [f64; 3],
    /// Its 3-D centroid in the paper's sense: the voxel whose embedding is nearest to the
    /// cluster's centroid in the embedding; propagated to the next frame.
    pub seed_point: [f64; 3],
    /// Its number of voxels.
    pub voxels: usize,
}

/// Seconds spent per stage of a frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Timings {
    /// The grid sub-sample of a frame above [`Options::max_points`].
    #[serde(default)]
    pub sample: f64,
    /// Choosing k (first frame only).
    pub choose_k: f64,
    /// The LLE embedding (neighbours, weights, eigen-solve) and the seed placement.
    pub embed: f64,
    /// Branch terminations and tips.
    pub tips: f64,
    /// Merge and split.
    pub merge_split: f64,
    /// k-wise clustering.
    pub cluster: f64,
}

/// The segmentation of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameResult {
    /// One label per input point, in input order: the cluster id, or `-1` for points left out
    /// of the embedding (not in the largest connected component).
    pub labels: Vec<i32>,
    /// The clusters, by ascending id.
    pub clusters: Vec<Cluster>,
    /// The merges and splits at this frame.
    pub events: Vec<Event>,
    /// The number of tips found.
    pub tips: usize,
    /// The neighbourhood size used.
    pub k: usize,
    /// Connected components of the neighbourhood graph.
    pub components: usize,
    /// Points labelled `-1`.
    pub unassigned: usize,
    /// Points segmented: all of them, or the grid sub-sample of [`Options::max_points`].
    pub sampled: usize,
    /// The sub-sample's grid edge in voxel spacings (1: every point).
    pub stride: usize,
    /// Time per stage.
    pub timings: Timings,
}

/// What the tracker carries between frames: enough to resume a sequence.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct State {
    /// The neighbourhood size, once chosen.
    pub k: Option<usize>,
    /// The live clusters: id and 3-D centroid (seed point).
    pub live: Vec<(u32, [f64; 3])>,
    /// The next id a split will take.
    pub next_id: u32,
    /// Merges seen in the last frames but not yet made: the ids and for how many
    /// consecutive frames.
    pub pending_merges: Vec<(Vec<u32>, usize)>,
    /// Splits seen but not yet made: the parent id and for how many consecutive frames.
    pub pending_splits: Vec<(Vec<u32>, usize)>,
    /// For each pair of clusters (ids ascending), the fewest touching voxel pairs seen
    /// between them.
    pub least_contact: Vec<((u32, u32), usize)>,
    /// For each live cluster that has held a tip, the voxel of its last tip: where its
    /// branch ended.
    #[serde(default)]
    pub ends: Vec<(u32, [f64; 3])>,
}

/// For each tip, whether it ends a protrusion of its own in 3-D ([`Options::extremity_reach`]).
/// With `g` the geodesic distance along the 8-neighbour graph from the voxel nearest the
/// centroid, and `h` the reach (`reach` times the largest finite `g`), a tip is dropped when,
/// from its voxel, the voxel of another tip more than `h` higher can be reached without
/// descending more than `h`: it lies on the way to that tip, not at an end. A tip on an
/// appended seed, or off the centre's component, is kept.
fn extremities(
    points: &[[f64; 3]],
    branches: &Branches,
    input_of_row: &[usize],
    reach: f64,
) -> Result<Vec<bool>, Error> {
    let n = points.len();
    if branches.tips.len() < 2 || n < 9 {
        return Ok(vec![true; branches.tips.len()]);
    }
    let centroid = [0, 1, 2].map(|a| points.iter().map(|p| p[a]).sum::<f64>() / n as f64);
    let d2 = |p: &[f64; 3], q: &[f64; 3]| (0..3).map(|a| (p[a] - q[a]).powi(2)).sum::<f64>();
    let centre = (0..n)
        .min_by(|&a, &b| d2(&points[a], &centroid).total_cmp(&d2(&points[b], &centroid)))
        .unwrap_or(0);
    let nb = protseg_graph::knn(points, 8)?;
    let g = protseg_graph::geodesic_distances(points, &nb, &[centre]);
    let reverse = nb.reverse();
    let h = reach
        * g.iter()
            .copied()
            .filter(|x| x.is_finite())
            .fold(0.0, f64::max);
    let voxel: Vec<Option<usize>> = branches
        .tips
        .iter()
        .map(|tip| {
            input_of_row
                .get(tip.point)
                .copied()
                .filter(|&i| i != usize::MAX && g[i].is_finite())
        })
        .collect();
    Ok(voxel
        .iter()
        .map(|&start| {
            let Some(start) = start else { return true };
            let higher: Vec<usize> = voxel
                .iter()
                .flatten()
                .copied()
                .filter(|&j| g[j] > g[start] + h)
                .collect();
            if higher.is_empty() {
                return true;
            }
            // The voxels reachable from the tip's without descending more than h below it.
            let floor = g[start] - h;
            let mut seen = vec![false; n];
            let mut stack = vec![start];
            seen[start] = true;
            while let Some(a) = stack.pop() {
                for &b in nb.of(a).iter().chain(&reverse[a]) {
                    let b = b as usize;
                    if !seen[b] && g[b] >= floor {
                        seen[b] = true;
                        stack.push(b);
                    }
                }
            }
            !higher.iter().any(|&j| seen[j])
        })
        .collect())
}

/// The root of `p` in a union-find forest.
fn root(parent: &mut [usize], mut p: usize) -> usize {
    while parent[p] != p {
        parent[p] = parent[parent[p]];
        p = parent[p];
    }
    p
}

/// Touching voxel pairs between parts: `(a, b)` with `a < b` to the number of pairs of input
/// points, one in each, closer than 1.75 times the voxel spacing (the 26-neighbourhood on a
/// grid, whose farthest neighbour is at sqrt 3).
fn contacts(
    points: &[[f64; 3]],
    input_of_row: &[usize],
    part_of_row: &[u32],
    n_parts: usize,
) -> Result<std::collections::HashMap<(usize, usize), usize>, Error> {
    let mut part_of_input = vec![usize::MAX; points.len()];
    for (row, &input) in input_of_row.iter().enumerate() {
        if input != usize::MAX {
            part_of_input[input] = part_of_row[row] as usize;
        }
    }
    let nearest = protseg_graph::knn(points, 1)?;
    let radius = 1.75 * protseg_graph::spacing(&nearest);
    let around = protseg_graph::within(points, radius)?;
    let mut out = std::collections::HashMap::new();
    for (i, others) in around.iter().enumerate() {
        let a = part_of_input[i];
        for &j in others {
            let b = part_of_input[j as usize];
            if (j as usize) > i && a != b && a < n_parts && b < n_parts {
                *out.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
        }
    }
    Ok(out)
}

/// For how many consecutive frames up to the last one `key` has been pending.
fn streak_of(pending: &[(Vec<u32>, usize)], key: &[u32]) -> usize {
    pending
        .iter()
        .find(|(k, _)| k == key)
        .map_or(0, |(_, n)| *n)
}

/// Segments a sequence frame by frame with stable cluster ids (METHOD.md 4).
#[derive(Debug, Clone)]
pub struct Tracker {
    options: Options,
    state: State,
}

fn distance2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// The seeds reordered so that `seeds[p]` names part `p`: a part takes the identity of the
/// oldest seed that lies inside it, because the clustering may
/// carry a part away from the seed it started from (when the embedding changes with a
/// contact, a torso started at the chest can end on the head). Parts that hold no seed keep
/// their own, or any seed left over. Only a permutation: nothing is merged or split here.
#[allow(clippy::needless_range_loop)] // parts and seeds are matched by index
fn follow_seeds(cloud: &Cloud, part_of_row: &[u32], seeds: Vec<Seed>) -> Vec<Seed> {
    let m = seeds.len();
    let inside = part_of_seeds(cloud, part_of_row, &seeds);
    let mut seed_of_part: Vec<Option<usize>> = vec![None; m];
    let mut taken = vec![false; m];
    let age = |j: usize| seeds[j].id.unwrap_or(u32::MAX);
    for p in 0..m {
        let oldest = (0..m)
            .filter(|&j| inside[j] == p)
            .min_by_key(|&j| (age(j), j));
        if let Some(j) = oldest {
            seed_of_part[p] = Some(j);
            taken[j] = true;
        }
    }
    for p in 0..m {
        if seed_of_part[p].is_none() {
            let j = if taken[p] {
                (0..m).find(|&j| !taken[j])
            } else {
                Some(p)
            };
            if let Some(j) = j {
                seed_of_part[p] = Some(j);
                taken[j] = true;
            }
        }
    }
    let mut slots: Vec<Option<Seed>> = seeds.into_iter().map(Some).collect();
    seed_of_part
        .into_iter()
        .map(|j| j.and_then(|j| slots[j].take()))
        .collect::<Option<Vec<Seed>>>()
        .unwrap_or_default()
}

/// The part each seed lies in: the part of the embedded row nearest to it.
fn part_of_seeds(cloud: &Cloud, part_of_row: &[u32], seeds: &[Seed]) -> Vec<usize> {
    seeds
        .iter()
        .map(|s| {
            let row = (0..cloud.len())
                .min_by(|&a, &b| {
                    distance2(cloud.point(a), &s.position)
                        .total_cmp(&distance2(cloud.point(b), &s.position))
                })
                .unwrap_or(0);
            part_of_row[row] as usize
        })
        .collect()
}

/// Provisional seeds for the parts that seeded k-means carried off (METHOD.md 4). When a
/// branch comes back (an arm leaving the chest) with no seed on it, Lloyd's iterations can
/// move a seed's cluster onto it: the torso's cluster moves onto the arm, the head's onto
/// the torso, and the part left without a seed of its own takes the head's
/// ([`follow_seeds`]). For each seed whose part does not hold it, the tip of the torso's part
/// nearest to the seed anchors a provisional seed, whose part [`fold_anchors`] gives back
/// to the torso once the frame is clustered again.
fn anchors_of_carried(
    cloud: &Cloud,
    branches: &Branches,
    part_of_row: &[u32],
    seeds: &[Seed],
    torso_part: usize,
) -> Vec<Seed> {
    let Some(torso_id) = seeds.get(torso_part).and_then(|s| s.id) else {
        return Vec::new();
    };
    let inside = part_of_seeds(cloud, part_of_row, seeds);
    let mut rows: Vec<usize> = Vec::new();
    for (p, seed) in seeds.iter().enumerate() {
        if inside[p] == p {
            continue;
        }
        let nearest = branches
            .tips
            .iter()
            .map(|t| t.point)
            .filter(|&r| part_of_row[r] as usize == torso_part)
            .min_by(|&a, &b| {
                distance2(cloud.point(a), &seed.position)
                    .total_cmp(&distance2(cloud.point(b), &seed.position))
            });
        if let Some(r) = nearest.filter(|r| !rows.contains(r)) {
            rows.push(r);
        }
    }
    rows.into_iter()
        .map(|r| Seed {
            id: None,
            parent: Some(torso_id),
            position: cloud.point(r).to_vec(),
        })
        .collect()
}

/// Gives the parts of the provisional seeds of [`anchors_of_carried`] back to their parent's
/// part, and drops those seeds.
fn fold_anchors(part_of_row: &mut [u32], seeds: &mut Vec<Seed>) {
    let m = seeds.len();
    let mut target: Vec<usize> = (0..m).collect();
    for (q, seed) in seeds.iter().enumerate() {
        let parent = seed.parent.filter(|_| seed.id.is_none());
        if let Some(p) = parent.and_then(|pid| seeds.iter().position(|s| s.id == Some(pid))) {
            target[q] = p;
        }
    }
    let kept: Vec<usize> = (0..m).filter(|&q| target[q] == q).collect();
    let mut new_index = vec![0u32; m];
    for (i, &q) in kept.iter().enumerate() {
        new_index[q] = i as u32;
    }
    for l in part_of_row.iter_mut() {
        *l = new_index[target[*l as usize]];
    }
    *seeds = std::mem::take(seeds)
        .into_iter()
        .enumerate()
        .filter_map(|(q, seed)| (target[q] == q).then_some(seed))
        .collect();
}

fn positions_of(seeds: &[Seed]) -> Vec<Vec<f64>> {
    seeds.iter().map(|s| s.position.clone()).collect()
}

/// A seed of the frame being segmented: its id (`None` for a split not yet numbered) and
/// position in the embedding.
struct Seed {
    id: Option<u32>,
    /// For a split: the cluster it splits from.
    parent: Option<u32>,
    position: Vec<f64>,
}

impl Tracker {
    /// A tracker at the start of a sequence.
    pub fn new(options: Options) -> Tracker {
        Tracker::resume(options, State::default())
    }

    /// A tracker that continues from a saved [`State`].
    pub fn resume(options: Options, state: State) -> Tracker {
        Tracker { options, state }
    }

    /// What the next frame will be seeded from.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Segments the next frame. On error the tracker is unchanged.
    pub fn step(&mut self, points: &[[f64; 3]]) -> Result<FrameResult, Error> {
        let saved = self.state.clone();
        let result = self.segment_sampled(points);
        if result.is_err() {
            self.state = saved;
        }
        result
    }

    /// Segments the frame, or its grid sub-sample when it has more than
    /// [`Options::max_points`] points, and carries the sub-sample's labels to every point.
    fn segment_sampled(&mut self, points: &[[f64; 3]]) -> Result<FrameResult, Error> {
        let too_many = self.options.max_points.filter(|&m| points.len() > m);
        let Some(max_points) = too_many else {
            let mut result = self.segment_frame(points)?;
            result.sampled = points.len();
            result.stride = 1;
            return Ok(result);
        };
        if let Some(i) = points.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
            return Err(Error::Input(format!("point {i} is not finite")));
        }
        let clock = Instant::now();
        let sample = protseg_graph::subsample_to(points, max_points)?;
        let sampling = clock.elapsed().as_secs_f64();
        let mut result = self.segment_frame(&sample.points(points))?;
        result.timings.sample = sampling;
        let labels: Vec<i32> = sample
            .cell_of
            .iter()
            .map(|&c| result.labels[c as usize])
            .collect();
        // Every cluster's voxels and mean over the whole frame; the seed points stay sampled
        // voxels, which are input voxels too.
        for cluster in &mut result.clusters {
            let mut sum = [0.0; 3];
            let mut count = 0usize;
            for (p, _) in points
                .iter()
                .zip(&labels)
                .filter(|(_, l)| **l == cluster.id as i32)
            {
                for a in 0..3 {
                    sum[a] += p[a];
                }
                count += 1;
            }
            cluster.voxels = count;
            cluster.centroid = sum.map(|s| s / count.max(1) as f64);
        }
        result.unassigned = labels.iter().filter(|&&l| l < 0).count();
        result.sampled = sample.kept.len();
        result.stride = sample.stride;
        result.labels = labels;
        Ok(result)
    }

    fn segment_frame(&mut self, points: &[[f64; 3]]) -> Result<FrameResult, Error> {
        if points.is_empty() {
            return Err(Error::Input("the frame has no points".into()));
        }
        if let Some(i) = points.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
            return Err(Error::Input(format!("point {i} is not finite")));
        }
        let mut timings = Timings::default();
        let clock = Instant::now();
        let k = match self.options.k.or(self.state.k) {
            Some(k) => k,
            None => {
                choose_k(
                    points,
                    &DEFAULT_K_CANDIDATES,
                    DEFAULT_JUMP,
                    DEFAULT_TOLERANCE,
                )?
                .k
            }
        };
        timings.choose_k = clock.elapsed().as_secs_f64();
        let params = Params {
            k,
            ..self.options.lle.clone()
        };

        // Embed, with the propagated seeds (METHOD.md 4).
        let clock = Instant::now();
        let previous: Vec<[f64; 3]> = self.state.live.iter().map(|(_, p)| *p).collect();
        let append = self.options.propagation == Propagation::Append && !previous.is_empty();
        let embedding = if append {
            let mut extended = points.to_vec();
            extended.extend_from_slice(&previous);
            embed(&extended, &params)?
        } else {
            embed(points, &params)?
        };
        let propagated = self.place_previous(points, &embedding, &previous, &params)?;
        timings.embed = clock.elapsed().as_secs_f64();

        // Rows of the embedding that are input points (appended seeds come last).
        let mut input_of_row = vec![usize::MAX; embedding.len()];
        for (i, row) in embedding.row_of.iter().enumerate().take(points.len()) {
            if let Some(r) = row {
                input_of_row[*r as usize] = i;
            }
        }

        let cloud = Cloud::new(&embedding.coords, embedding.dims)?;
        let clock = Instant::now();
        let mut branches = find_tips(&cloud, &self.options.tips)?;
        if self.options.extremity_reach > 0.0 {
            let ends = extremities(
                points,
                &branches,
                &input_of_row,
                self.options.extremity_reach,
            )?;
            let mut keep = ends.into_iter();
            branches.tips.retain(|_| keep.next().unwrap_or(true));
        }
        let torso_row = torso_seed(&cloud);
        timings.tips = clock.elapsed().as_secs_f64();

        let clock = Instant::now();
        let mut events = Vec::new();
        let mut seeds: Vec<Seed> = if propagated.is_empty() {
            // Frame 0 (or nothing survived): the torso seed, then the tips.
            std::iter::once(torso_row)
                .chain(branches.tips.iter().map(|t| t.point))
                .map(|row| Seed {
                    id: None,
                    parent: None,
                    position: cloud.point(row).to_vec(),
                })
                .collect()
        } else {
            self.state
                .live
                .iter()
                .zip(&propagated)
                .map(|((id, _), position)| Seed {
                    id: Some(*id),
                    parent: None,
                    position: position.clone(),
                })
                .collect()
        };
        // Propagated seeds are last frame's 3-D centroids, which a large motion can carry off
        // their part: k-wise then starts its spectral k-means from their seeded k-means
        // partition rather than from the rows of the points nearest them.
        let mut cluster_options = self.options.cluster;
        cluster_options.start_from_kmeans = !propagated.is_empty();
        let mut parts = cluster(&cloud, &positions_of(&seeds), &cluster_options)?;
        seeds = follow_seeds(&cloud, &parts.labels, seeds);
        // Seeds that Lloyd's iterations carried off their parts are anchored at a tip and the
        // frame clustered again. Not under k-wise, whose spectral step carries seeds off for
        // other reasons: there the quadruped's legs traded ids (ARCHITECTURE.md).
        if self.options.cluster.method == Method::KMeans && !propagated.is_empty() {
            let torso_part = parts.labels[torso_row] as usize;
            let anchors = anchors_of_carried(&cloud, &branches, &parts.labels, &seeds, torso_part);
            if !anchors.is_empty() {
                seeds.extend(anchors);
                parts = cluster(&cloud, &positions_of(&seeds), &cluster_options)?;
                seeds = follow_seeds(&cloud, &parts.labels, seeds);
                fold_anchors(&mut parts.labels, &mut seeds);
            }
        }
        timings.cluster = clock.elapsed().as_secs_f64();

        let clock = Instant::now();
        let mut group_of_part: Vec<usize> = (0..seeds.len()).collect();
        let mut recluster = 0.0;
        if !propagated.is_empty() {
            let torso_part = parts.labels[torso_row] as usize;
            let splits = self.find_splits(&cloud, &branches, &parts.labels, &seeds, torso_part);
            if !splits.is_empty() {
                seeds.extend(splits);
                let again = Instant::now();
                parts = cluster(&cloud, &positions_of(&seeds), &cluster_options)?;
                seeds = follow_seeds(&cloud, &parts.labels, seeds);
                recluster = again.elapsed().as_secs_f64();
                timings.cluster += recluster;
            }
            let torso_part = parts.labels[torso_row] as usize;
            group_of_part = self.find_merges(
                points,
                &input_of_row,
                &parts.labels,
                &branches,
                &seeds,
                torso_part,
                &mut events,
            )?;
        }
        let row_labels: Vec<u32> = parts
            .labels
            .iter()
            .map(|&l| group_of_part[l as usize] as u32)
            .collect();
        timings.merge_split = clock.elapsed().as_secs_f64() - recluster;
        let mut result = self.summarise(
            points,
            &embedding,
            &input_of_row,
            &row_labels,
            &seeds,
            &mut events,
        );
        self.record_ends(points, &branches, &input_of_row, &result);
        result.events = events;
        result.tips = branches.tips.len();
        result.k = k;
        result.components = embedding.components;
        result.timings = timings;
        self.state.k = Some(k);
        Ok(result)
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
            for (i, row) in embedding.row_of.iter().enumerate().take(points.len()) {
                if let Some(r) = row {
                    reference.push(points[i]);
                    rows.extend_from_slice(embedding.row(*r as usize));
                }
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

    /// Splits (METHOD.md 4; the paper's section 3.4, read for robustness): a tip that falls in
    /// the torso's cluster, or in a cluster that already holds a nearer tip, is a branch
    /// without a seed of its own. Seen for `persistence` consecutive frames (keyed by the
    /// cluster it falls in), it becomes the seed of a new cluster.
    fn find_splits(
        &mut self,
        cloud: &Cloud,
        branches: &Branches,
        part_of_row: &[u32],
        seeds: &[Seed],
        torso_part: usize,
    ) -> Vec<Seed> {
        let persistence = self.options.persistence.max(1);
        let mut claimed: Vec<Option<(f64, usize)>> = vec![None; seeds.len()];
        let mut orphans = Vec::new();
        for tip in &branches.tips {
            let part = part_of_row[tip.point] as usize;
            if part == torso_part {
                orphans.push((part, tip.point));
                continue;
            }
            let d = distance2(cloud.point(tip.point), &seeds[part].position);
            match claimed[part] {
                Some((best, _)) if best <= d => orphans.push((part, tip.point)),
                Some((_, other)) => {
                    orphans.push((part, other));
                    claimed[part] = Some((d, tip.point));
                }
                None => claimed[part] = Some((d, tip.point)),
            }
        }
        let mut pending = Vec::new();
        let mut out = Vec::new();
        for (part, row) in orphans {
            let Some(parent) = seeds[part].id else {
                continue;
            };
            let streak = 1 + streak_of(&self.state.pending_splits, &[parent]);
            if pending
                .iter()
                .any(|(k, _): &(Vec<u32>, usize)| k == &vec![parent])
            {
                continue; // one split per cluster and frame
            }
            pending.push((vec![parent], streak));
            if streak >= persistence {
                out.push(Seed {
                    id: None,
                    parent: Some(parent),
                    position: cloud.point(row).to_vec(),
                });
            }
        }
        self.state.pending_splits = pending;
        out
    }

    /// Merges (METHOD.md 4): a limb's cluster that holds no tip has lost its branch end,
    /// because it touches another part. Seen for `persistence` consecutive frames, it joins a
    /// cluster its voxels touch over more than their usual contact (three times the least
    /// contact seen between the two, plus three voxel pairs: a limb always touches the torso
    /// at its base, two hands never do until they meet), under the older id: of those, the
    /// one touched most among the ones that come near where its branch ended. A tip that
    /// merely flickers (a hand that grazes the thigh on a coarse frame) brings no new contact
    /// and makes no merge. Returns the group (the part whose id the group keeps) of each
    /// part, and updates the least contacts.
    #[allow(clippy::too_many_arguments)]
    fn find_merges(
        &mut self,
        points: &[[f64; 3]],
        input_of_row: &[usize],
        part_of_row: &[u32],
        branches: &Branches,
        seeds: &[Seed],
        torso_part: usize,
        events: &mut Vec<Event>,
    ) -> Result<Vec<usize>, Error> {
        let n_parts = seeds.len();
        let persistence = self.options.persistence.max(1);
        let contacts = contacts(points, input_of_row, part_of_row, n_parts)?;
        let id_of = |p: usize| seeds[p].id;
        let count = |a: usize, b: usize| contacts.get(&(a.min(b), a.max(b))).copied().unwrap_or(0);
        let least = |a: u32, b: u32| {
            self.state
                .least_contact
                .iter()
                .find(|(k, _)| *k == (a.min(b), a.max(b)))
                .map(|(_, c)| *c)
        };
        let mut has_tip = vec![false; n_parts];
        for tip in &branches.tips {
            has_tip[part_of_row[tip.point] as usize] = true;
        }
        let mut group: Vec<usize> = (0..n_parts).collect();
        let mut pending = Vec::new();
        for (p, &tipped) in has_tip.iter().enumerate() {
            let Some(id) = id_of(p) else { continue };
            if p == torso_part || tipped {
                continue;
            }
            let streak = 1 + streak_of(&self.state.pending_merges, &[id]);
            pending.push((vec![id], streak));
            if streak < persistence {
                continue;
            }
            // The partner: of the parts it touches beyond their usual contact (three times
            // the least contact seen, plus three voxel pairs), the one it touches most. Once
            // its branch is lost, the cluster can take voxels of parts that never met the
            // limb (an arm pressed on the chest takes torso down to the thigh, and so touches
            // the leg beyond their usual nothing), so when the branch's end is known, only
            // parts that come within twice the distance to the end of the nearest one
            // compete: the one the limb met lies at its end.
            let mut touched: Vec<(usize, usize)> = (0..n_parts)
                .filter(|&q| q != p)
                .filter_map(|q| {
                    let usual = least(id, id_of(q)?)?;
                    (count(p, q) >= 3 * usual + 3).then_some((count(p, q), q))
                })
                .collect();
            if let Some(end) = self.state.ends.iter().find(|e| e.0 == id).map(|e| e.1) {
                let mut nearest = vec![f64::INFINITY; n_parts];
                for (row, &input) in input_of_row.iter().enumerate() {
                    if input != usize::MAX {
                        let q = part_of_row[row] as usize;
                        nearest[q] = nearest[q].min(distance2(&points[input], &end).sqrt());
                    }
                }
                let reach = 2.0
                    * touched
                        .iter()
                        .map(|&(_, q)| nearest[q])
                        .fold(f64::INFINITY, f64::min);
                touched.retain(|&(_, q)| nearest[q] <= reach);
            }
            let partner = touched.into_iter().max().map(|(_, q)| q);
            if let Some(q) = partner {
                let (gp, gq) = (root(&mut group, p), root(&mut group, q));
                if gp != gq {
                    // The group keeps the part of the older (lower) id.
                    let (keep, gone) = if id_of(gp) < id_of(gq) {
                        (gp, gq)
                    } else {
                        (gq, gp)
                    };
                    group[gone] = keep;
                }
            }
        }
        self.state.pending_merges = pending;
        let roots: Vec<usize> = (0..n_parts).map(|p| root(&mut group, p)).collect();
        for r in 0..n_parts {
            let mut ids: Vec<u32> = (0..n_parts)
                .filter(|&p| roots[p] == r)
                .filter_map(id_of)
                .collect();
            if ids.len() >= 2 {
                ids.sort_unstable();
                events.push(Event {
                    kind: EventKind::Merge,
                    clusters: ids.clone(),
                    into: ids[0],
                });
            }
        }
        // The least contact of every pair of clusters that exist in this frame.
        let mut least_contact = std::mem::take(&mut self.state.least_contact);
        for a in 0..n_parts {
            for b in a + 1..n_parts {
                let (Some(ia), Some(ib)) = (id_of(a), id_of(b)) else {
                    continue;
                };
                let key = (ia.min(ib), ia.max(ib));
                let c = count(a, b);
                match least_contact.iter_mut().find(|(k, _)| *k == key) {
                    Some((_, old)) => *old = (*old).min(c),
                    None => least_contact.push((key, c)),
                }
            }
        }
        least_contact.sort_unstable();
        self.state.least_contact = least_contact;
        Ok(roots)
    }

    /// Keeps, for each live cluster, the voxel of its tip farthest from its centroid in this
    /// frame, or the end it had when it holds no tip ([`State::ends`]).
    fn record_ends(
        &mut self,
        points: &[[f64; 3]],
        branches: &Branches,
        input_of_row: &[usize],
        result: &FrameResult,
    ) {
        let mut ends: Vec<(u32, [f64; 3], f64)> = Vec::new();
        for tip in &branches.tips {
            let Some(&input) = input_of_row.get(tip.point).filter(|&&i| i != usize::MAX) else {
                continue;
            };
            let Ok(id) = u32::try_from(result.labels[input]) else {
                continue;
            };
            let Some(cluster) = result.clusters.iter().find(|c| c.id == id) else {
                continue;
            };
            let d = distance2(&points[input], &cluster.centroid);
            match ends.iter_mut().find(|e| e.0 == id) {
                Some(e) if e.2 >= d => {}
                Some(e) => *e = (id, points[input], d),
                None => ends.push((id, points[input], d)),
            }
        }
        let mut next: Vec<(u32, [f64; 3])> = Vec::new();
        for (id, _) in &self.state.live {
            let now = ends.iter().find(|e| e.0 == *id).map(|e| e.1);
            let before = self.state.ends.iter().find(|e| e.0 == *id).map(|e| e.1);
            if let Some(end) = now.or(before) {
                next.push((*id, end));
            }
        }
        self.state.ends = next;
    }

    /// Labels, clusters and the next state from the clustering of this frame: `group_of_row`
    /// is the group (a part index) of each embedded row.
    fn summarise(
        &mut self,
        points: &[[f64; 3]],
        embedding: &Embedding,
        input_of_row: &[usize],
        group_of_row: &[u32],
        seeds: &[Seed],
        events: &mut Vec<Event>,
    ) -> FrameResult {
        let n_parts = seeds.len();
        let dims = embedding.dims;
        let mut sums = vec![[0.0f64; 3]; n_parts];
        let mut sizes = vec![0usize; n_parts];
        let mut centres = vec![vec![0.0; dims]; n_parts];
        for (row, &input) in input_of_row.iter().enumerate() {
            if input == usize::MAX {
                continue;
            }
            let j = group_of_row[row] as usize;
            sizes[j] += 1;
            for a in 0..3 {
                sums[j][a] += points[input][a];
            }
            for (c, x) in centres[j].iter_mut().zip(embedding.row(row)) {
                *c += x;
            }
        }
        for (c, &n) in centres.iter_mut().zip(&sizes) {
            c.iter_mut().for_each(|x| *x /= n.max(1) as f64);
        }
        let mut best = vec![(f64::INFINITY, usize::MAX); n_parts];
        for (row, &input) in input_of_row.iter().enumerate() {
            if input == usize::MAX {
                continue;
            }
            let j = group_of_row[row] as usize;
            let d = distance2(embedding.row(row), &centres[j]);
            if d < best[j].0 {
                best[j] = (d, input);
            }
        }
        let in_group: Vec<bool> = {
            let mut seen = vec![false; n_parts];
            group_of_row.iter().for_each(|&g| seen[g as usize] = true);
            seen
        };
        let mut id_by_part: Vec<Option<u32>> = vec![None; n_parts];
        let mut clusters = Vec::new();
        for (j, seed) in seeds.iter().enumerate() {
            if sizes[j] == 0 {
                continue;
            }
            let centroid = sums[j].map(|s| s / sizes[j] as f64);
            let id = match seed.id {
                Some(id) => id,
                None => {
                    let id = self.state.next_id;
                    self.state.next_id += 1;
                    if let Some(pid) = seed.parent {
                        events.push(Event {
                            kind: EventKind::Split,
                            clusters: vec![pid, id],
                            into: id,
                        });
                    }
                    id
                }
            };
            id_by_part[j] = Some(id);
            clusters.push(Cluster {
                id,
                centroid,
                seed_point: points[best[j].1],
                voxels: sizes[j],
            });
        }
        // A propagated seed that won no voxel (and was not merged): its cluster ends, absorbed
        // by the nearest one.
        let merged: Vec<u32> = events
            .iter()
            .filter(|e| e.kind == EventKind::Merge)
            .flat_map(|e| e.clusters.clone())
            .collect();
        for (j, seed) in seeds.iter().enumerate() {
            let Some(id) = seed
                .id
                .filter(|id| sizes[j] == 0 && !in_group[j] && !merged.contains(id))
            else {
                continue;
            };
            let into = (0..n_parts).filter(|&o| sizes[o] > 0).min_by(|&a, &b| {
                distance2(&seed.position, &centres[a])
                    .total_cmp(&distance2(&seed.position, &centres[b]))
            });
            if let Some(into) = into.and_then(|o| id_by_part[o]) {
                let mut ids = vec![id, into];
                ids.sort_unstable();
                events.push(Event {
                    kind: EventKind::Merge,
                    clusters: ids,
                    into,
                });
            }
        }
        let mut labels = vec![-1i32; points.len()];
        for (row, &input) in input_of_row.iter().enumerate() {
            if input != usize::MAX {
                labels[input] = id_by_part[group_of_row[row] as usize].map_or(-1, |id| id as i32);
            }
        }
        let unassigned = labels.iter().filter(|&&l| l < 0).count();
        clusters.sort_by_key(|c| c.id);
        self.state.live = clusters.iter().map(|c| (c.id, c.seed_point)).collect();
        FrameResult {
            labels,
            clusters,
            events: Vec::new(),
            tips: 0,
            k: 0,
            components: 0,
            unassigned,
            sampled: 0,
            stride: 1,
            timings: Timings::default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protseg_body::{Spec, generate};

    fn walk(frames: usize) -> Vec<Vec<[f64; 3]>> {
        let mut spec = Spec::new("walk");
        spec.height = 48;
        spec.frames = Some(frames);
        let seq = generate(&spec).expect("the walk generates");
        seq.frames
            .iter()
            .map(|f| f.points.iter().map(|p| p.map(f64::from)).collect())
            .collect()
    }

    #[test]
    fn a_failed_frame_leaves_the_tracker_as_it_was() {
        let frames = walk(2);
        let mut tracker = Tracker::new(Options::default());
        let first = tracker.step(&frames[0]).expect("frame 0 segments");
        let before = tracker.state().clone();
        let tiny = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        assert!(tracker.step(&tiny).is_err());
        assert!(tracker.step(&[[f64::NAN, 0.0, 0.0]]).is_err());
        assert!(tracker.step(&[]).is_err());
        assert_eq!(tracker.state(), &before);
        // The next good frame is seeded from the last good one: the same ids go on.
        let next = tracker.step(&frames[1]).expect("frame 1 segments");
        let ids = |r: &FrameResult| r.clusters.iter().map(|c| c.id).collect::<Vec<_>>();
        assert_eq!(ids(&next), ids(&first));
    }
}
