//! Temporally coherent segmentation of a sequence: seeds, propagation, merge and split of
//! clusters, stable cluster identities and events (docs/method.md 4; the paper's sections 3.3 to
//! 3.5).
//!
//! A [`Tracker`] takes the frames one at a time ([`Tracker::step`]) and keeps only what the
//! next frame needs (the live clusters' ids and 3-D centroids), so memory does not grow with
//! the length of the sequence.
//!
//! - Frame 0: the seeds are the branch tips of the embedding plus a torso seed (the embedded
//!   point nearest to the embedding's centroid, docs/method.md 4).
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
//! - Partition from the seeds: seeded k-means by default, k-wise behind
//!   [`protseg_kwise::Clustering::KWise`] (see below).
//!
//! Mean (minimum) consistency of the tracker's own ids on the committed fixtures (64 voxels
//! of height, 20 frames, k from the data, eigenvectors 1..4; measured by a table test since
//! replaced by the quality floors of `tests/tests/floors.rs`, which guard the default,
//! `lle-transfer`, whose ids come from `protseg-carry`'s naming):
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

use ids::Seed;
use protseg_graph::{Geometry, choose_k_from_data, label_means};
use protseg_kwise::{
    Branches, Cloud, ClusterOptions, Clustering, TipOptions, find_tips, torso_seed,
};
use protseg_lle::Params;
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

/// How the seeds are carried from one frame to the next (docs/method.md 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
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
    /// Neighbours per point, fixed; `None` chooses k on the first frame from the data
    /// (docs/method.md 7) and keeps it for the sequence.
    pub fixed_k: Option<usize>,
    /// LLE parameters (their `k` is the one fixed or chosen).
    pub lle: Params,
    /// Branch detection.
    pub tips: TipOptions,
    /// Partition.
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
    /// (docs/experiments/2026-12-18-extremity-reach.md).
    pub extremity_reach: f64,
}

impl Default for Options {
    /// Eigenvectors 1..4: with 1..3 the head is usually no branch of its own (docs/method.md 9, the
    /// paper's figure 12), and the fourth resolves it on every fixture motion.
    ///
    /// Partition by seeded k-means, with k-wise behind [`Clustering::KWise`]. On the nine 64-voxel
    /// fixtures k-wise cuts the limbs better (adjusted Rand index against the `limbs`
    /// segmentation higher on eight of them, e.g. jumping-jack 0.934 against 0.763, wave 0.903
    /// against 0.782) but keeps identities less well on four (consistency on `hand` 0.606
    /// against 0.759, `wake-up` 0.912 against 0.950, the lowest `arm-to-torso` frame 0.551
    /// against 0.817 and `clap` frame 0.620 against 0.773) and takes twice the time: the
    /// tables in the crate docs. At 200 voxels of height it is the better one on clean
    /// bodies, but on large motions at 64 voxels and on corrupted data at 64 and 200 it loses
    /// identities that k-means keeps (docs/experiments/2026-12-18-kmeans-vs-kwise.md). A persistence of two
    /// frames: one frame of evidence makes spurious merges and splits of flickering tips
    /// (walk: mean consistency 0.765 at 1, 0.937 at 2, 0.972 at 3); three acts later on a
    /// contact than the two frames a user would accept.
    fn default() -> Self {
        Options {
            fixed_k: None,
            lle: Params {
                eigenvectors: vec![1, 2, 3, 4],
                ..Params::default()
            },
            tips: TipOptions::default(),
            cluster: ClusterOptions {
                clustering: Clustering::KMeans,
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
    /// Clustering from the seeds (k-means, k-wise or k-lines, as `Options::cluster` says), both
    /// passes.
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
    /// The ids of the clusters that hold a tip (the end of a protrusion), ascending.
    pub tipped: Vec<u32>,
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
    /// What fell back to something else on this frame.
    pub warnings: Vec<Warning>,
}

/// A stage that could not do what it was asked on a frame and did something else: reported
/// per frame in `summary.json` and summed up at the end of a run, never silent.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Warning {
    /// The stage (`cluster`, `em`, ...).
    pub stage: String,
    /// What happened.
    pub what: String,
    /// What was done instead.
    pub instead: String,
}

impl Warning {
    /// k-wise clustering's fallback to seeded k-means, if `parts` tells of one.
    fn of_clustering(parts: &protseg_kwise::Partition) -> Option<Warning> {
        parts.fallback.as_ref().map(|what| Warning {
            stage: "cluster".into(),
            what: format!("k-wise clustering impossible: {what}"),
            instead: "seeded k-means in the embedding".into(),
        })
    }
}

/// A frame as the embedding found it: what the merge and split decisions read.
struct Found<'a> {
    frame: &'a Geometry<'a>,
    cloud: &'a Cloud<'a>,
    branches: &'a Branches,
    input_of_row: &'a [usize],
    torso_row: usize,
    cluster_options: &'a ClusterOptions,
}

/// What merges and splits make of a later frame's clustering.
struct Topology {
    /// Each embedded row's group (a cluster, or the clusters merged into one).
    row_labels: Vec<u32>,
    /// The seeds, with those of new parts.
    seeds: Vec<Seed>,
    /// The merges (splits get theirs when their ids are given).
    events: Vec<Event>,
    /// Fallbacks of the second clustering.
    warnings: Vec<Warning>,
}

/// Refuses an empty frame or one with a coordinate that is not finite.
fn check_points(points: &[[f64; 3]]) -> Result<(), Error> {
    if points.is_empty() {
        return Err(Error::Input("the frame has no points".into()));
    }
    if let Some(i) = points.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
        return Err(Error::Input(format!("point {i} is not finite")));
    }
    Ok(())
}

/// The ids of the clusters that hold a tip, ascending.
fn tipped(branches: &Branches, input_of_row: &[usize], labels: &[i32]) -> Vec<u32> {
    let mut ids: Vec<u32> = branches
        .tips
        .iter()
        .filter_map(|t| input_of_row.get(t.point).filter(|&&i| i != usize::MAX))
        .filter_map(|&i| u32::try_from(labels[i]).ok())
        .collect();
    ids.sort_unstable();
    ids.dedup();
    ids
}

pub mod birth;
mod cluster;
pub mod contacts;
mod ids;
mod propagate;
mod state;
mod topology;

pub use birth::{NextId, Pending};
pub use contacts::{Contact, Contacts};
pub use state::State;

/// Segments a sequence frame by frame with stable cluster ids (docs/method.md 4).
#[derive(Debug, Clone)]
pub struct Tracker {
    options: Options,
    state: State,
}

pub(crate) use protseg_graph::distance2;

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
        self.step_in(&Geometry::new(points))
    }

    /// [`Tracker::step`] on a frame whose [`Geometry`] the caller shares with other stages.
    pub fn step_in(&mut self, frame: &Geometry) -> Result<FrameResult, Error> {
        let saved = self.state.clone();
        let result = self.segment_sampled(frame);
        if result.is_err() {
            self.state = saved;
        }
        result
    }

    /// Segments the frame, or its grid sub-sample when it has more than
    /// [`Options::max_points`] points, and carries the sub-sample's labels to every point.
    fn segment_sampled(&mut self, frame: &Geometry) -> Result<FrameResult, Error> {
        let points = frame.points();
        let too_many = self.options.max_points.filter(|&m| points.len() > m);
        let Some(max_points) = too_many else {
            let mut result = self.segment_frame(frame)?;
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
        let sampled = sample.points(points);
        let mut result = self.segment_frame(&Geometry::new(&sampled))?;
        result.timings.sample = sampling;
        let labels: Vec<i32> = sample
            .cell_of
            .iter()
            .map(|&c| result.labels[c as usize])
            .collect();
        // Every cluster's voxels and mean over the whole frame; the seed points stay sampled
        // voxels, which are input voxels too.
        let means = label_means(points, &labels);
        for cluster in &mut result.clusters {
            let (_, mean, voxels) = means
                .iter()
                .find(|m| m.0 == cluster.id)
                .copied()
                .unwrap_or((cluster.id, [0.0; 3], 0));
            cluster.voxels = voxels;
            cluster.centroid = mean;
        }
        result.unassigned = labels.iter().filter(|&&l| l < 0).count();
        result.sampled = sample.kept.len();
        result.stride = sample.stride;
        result.labels = labels;
        Ok(result)
    }

    fn segment_frame(&mut self, frame: &Geometry) -> Result<FrameResult, Error> {
        let points = frame.points();
        check_points(points)?;
        let mut timings = Timings::default();
        let clock = Instant::now();
        // The frame's own size, before any seed is appended to it, is what a message names.
        let dims = self
            .options
            .lle
            .eigenvectors
            .iter()
            .max()
            .copied()
            .unwrap_or(1);
        if points.len() < dims + 2 {
            return Err(Error::Input(format!(
                "the frame has {} points, too few to segment: an embedding of {dims} dimensions needs at least {}",
                points.len(),
                dims + 2
            )));
        }
        let k = match self.options.fixed_k.or(self.state.k) {
            Some(k) => k,
            None => choose_k_from_data(points)?.k,
        };
        if points.len() <= k {
            return Err(protseg_graph::Error::TooFewPoints {
                points: points.len(),
                k,
            }
            .into());
        }
        timings.choose_k = clock.elapsed().as_secs_f64();
        let params = Params {
            k,
            ..self.options.lle.clone()
        };

        // Embed, with the propagated seeds (docs/method.md 4).
        let clock = Instant::now();
        let (embedding, propagated) = self.embed_with_seeds(points, &params)?;
        timings.embed = clock.elapsed().as_secs_f64();

        // Rows of the embedding that are input points (appended seeds come last).
        let mut input_of_row = vec![usize::MAX; embedding.len()];
        for (i, row) in embedding.rows().take_while(|&(i, _)| i < points.len()) {
            input_of_row[row] = i;
        }

        let cloud = Cloud::new(&embedding.coords, embedding.dims)?;
        let clock = Instant::now();
        let branches = self.branches(frame, &cloud, &input_of_row)?;
        let torso_row = torso_seed(&cloud);
        timings.tips = clock.elapsed().as_secs_f64();

        let clock = Instant::now();
        let seeds = self.seeds(&cloud, &branches, torso_row, &propagated);
        // Propagated seeds are last frame's 3-D centroids, which a large motion can carry off
        // their part: k-wise then starts its spectral k-means from their seeded k-means
        // partition rather than from the rows of the points nearest them.
        let mut cluster_options = self.options.cluster;
        cluster_options.start_from_kmeans = !propagated.is_empty();
        let (parts, seeds) = cluster::first_pass(
            &cloud,
            &branches,
            seeds,
            torso_row,
            !propagated.is_empty(),
            &cluster_options,
        )?;
        timings.cluster = clock.elapsed().as_secs_f64();
        let mut warnings: Vec<Warning> = Warning::of_clustering(&parts).into_iter().collect();

        let (row_labels, seeds, mut events) = if propagated.is_empty() {
            (parts.labels, seeds, Vec::new())
        } else {
            let found = Found {
                frame,
                cloud: &cloud,
                branches: &branches,
                input_of_row: &input_of_row,
                torso_row,
                cluster_options: &cluster_options,
            };
            let t = self.merge_and_split(&found, parts, seeds, &mut timings)?;
            warnings.extend(t.warnings);
            (t.row_labels, t.seeds, t.events)
        };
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
        result.tipped = tipped(&branches, &input_of_row, &result.labels);
        result.k = k;
        result.components = embedding.components;
        result.timings = timings;
        warnings.dedup();
        result.warnings = warnings;
        self.state.k = Some(k);
        Ok(result)
    }

    /// The embedding's branches and their tips, less those that do not end a protrusion in
    /// 3-D when [`Options::extremity_reach`] asks for the check.
    fn branches(
        &self,
        frame: &Geometry,
        cloud: &Cloud,
        input_of_row: &[usize],
    ) -> Result<Branches, Error> {
        let mut branches = find_tips(cloud, &self.options.tips)?;
        if self.options.extremity_reach > 0.0 {
            let ends = topology::extremities(
                frame,
                &branches,
                input_of_row,
                self.options.extremity_reach,
            )?;
            let mut keep = ends.into_iter();
            branches.tips.retain(|_| keep.next().unwrap_or(true));
        }
        Ok(branches)
    }

    /// The seeds of the frame's clusters: on the first frame (or when nothing survived) the
    /// torso's row and the tips, new parts all; afterwards the live clusters' propagated
    /// positions, with their ids.
    fn seeds(
        &self,
        cloud: &Cloud,
        branches: &Branches,
        torso_row: usize,
        propagated: &[Vec<f64>],
    ) -> Vec<Seed> {
        if propagated.is_empty() {
            return std::iter::once(torso_row)
                .chain(branches.tips.iter().map(|t| t.point))
                .map(|row| Seed {
                    id: None,
                    parent: None,
                    position: cloud.point(row).to_vec(),
                })
                .collect();
        }
        self.state
            .live
            .iter()
            .zip(propagated)
            .map(|((id, _), position)| Seed {
                id: Some(*id),
                parent: None,
                position: position.clone(),
            })
            .collect()
    }

    /// Splits (new seeds, then clustered again) and merges (groups of parts) of a later frame
    /// (docs/method.md 4).
    fn merge_and_split(
        &mut self,
        found: &Found<'_>,
        mut parts: protseg_kwise::Partition,
        mut seeds: Vec<Seed>,
        timings: &mut Timings,
    ) -> Result<Topology, Error> {
        let clock = Instant::now();
        let (mut events, mut warnings) = (Vec::new(), Vec::new());
        let mut recluster = 0.0;
        let torso_part = parts.labels[found.torso_row] as usize;
        let splits = self.find_splits(
            found.cloud,
            found.branches,
            &parts.labels,
            &seeds,
            torso_part,
        );
        if !splits.is_empty() {
            seeds.extend(splits);
            let again = Instant::now();
            (parts, seeds) = cluster::from_seeds(found.cloud, seeds, found.cluster_options)?;
            warnings.extend(Warning::of_clustering(&parts));
            recluster = again.elapsed().as_secs_f64();
            timings.cluster += recluster;
        }
        let torso_part = parts.labels[found.torso_row] as usize;
        let group_of_part = self.find_merges(
            found.frame,
            found.input_of_row,
            &parts.labels,
            found.branches,
            &seeds,
            torso_part,
            &mut events,
        )?;
        let row_labels = parts
            .labels
            .iter()
            .map(|&l| group_of_part[l as usize] as u32)
            .collect();
        timings.merge_split = clock.elapsed().as_secs_f64() - recluster;
        Ok(Topology {
            row_labels,
            seeds,
            events,
            warnings,
        })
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
