//! One interface for every segmentation method.
//!
//! A [`FrameSegmenter`] takes a sequence one frame at a time: a frame's [`Geometry`] in, one label
//! per point (a cluster id stable along the sequence, or `-1`), the frame's merge and split
//! events and its per-stage figures out. Our methods are the [`Tracker`]
//! ([`Method::LleKmeans`], [`Method::LleKwise`], [`Method::LleKlines`]), and the default,
//! [`Method::LleTransfer`] (`LleTransfer`): the tracker's parts named by labels carried from
//! frame to frame ([`protseg_carry::Carrier`]); the competing ones ([`Method::Em`],
//! [`Method::Isomap`], [`Method::Transfer`], in `protseg-baselines`) start from the tracker's
//! segmentation of their first good frame, so that every method has the same clusters at the
//! start (docs/method.md 7). [`segmenter`] builds any of them from a checked configuration
//! ([`Plan`]); the driver, `cargo xtask experiments` and `cargo xtask bench` hold nothing
//! method-specific.
//!
//! [`Snapshot`] is what a segmenter carries between frames, in a documented form that
//! `progress.json` stores so that an interrupted run can be resumed; its layout is part of the
//! run directory's format ([`protseg_run::run_dir::FORMAT`]).
//!
//! To add a method: a variant of [`Method`] (its name, and the clustering of the frame it
//! starts from), a type implementing [`FrameSegmenter`] here, its arm in
//! `segmenter_in_given_order`, which [`segmenter`] wraps, and a [`Competitor`] variant if it
//! carries a state of its own.

use crate::config::{Method, Plan};
use protseg_baselines::{EmTracker, IsomapTracker, TransferTracker};
use protseg_carry::Carrier;
use protseg_graph::Geometry;
pub use protseg_run::snapshot::{Competitor, Seconds, Snapshot};
use protseg_track::{Event, FrameResult, NextId, Tracker, Warning};
use std::time::Instant;

/// One frame segmented.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Segmented {
    /// One label per input point, in input order: a cluster id, or `-1`.
    pub labels: Vec<i32>,
    /// The merges and splits at this frame.
    pub events: Vec<Event>,
    /// Tips found in the embedding (0 for a method without one).
    pub tips: usize,
    /// The neighbourhood size used (0 for a method without one).
    pub k: usize,
    /// Connected components of the neighbourhood graph (0 when not computed).
    pub components: usize,
    /// Points segmented: all of them, or a grid sub-sample (0 when not reported).
    pub sampled: usize,
    /// Seconds per stage (`read` and `write` are the driver's).
    pub seconds: Seconds,
    /// What fell back to something else on this frame.
    pub warnings: Vec<Warning>,
}

/// Why a method could not segment a frame (the frame is then labelled `-1`, and the next one
/// is seeded from the last good one).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// The tracker: the frame, its embedding or its clustering.
    #[error(transparent)]
    Track(#[from] protseg_track::Error),
    /// The default's carrying stage.
    #[error(transparent)]
    Carry(#[from] protseg_carry::Error),
    /// A competing method.
    #[error(transparent)]
    Competitor(#[from] protseg_baselines::Error),
}

impl Error {
    /// Whether the frame is the cause (too few points for the neighbours, points that span no
    /// volume) rather than a solver or a fit that failed on a frame it should segment.
    pub fn is_input(&self) -> bool {
        use protseg_track::Error as T;
        match self {
            Error::Track(T::Input(_) | T::Graph(_)) => true,
            Error::Track(T::Embed(e)) => !matches!(e, protseg_lle::Error::Solver(_)),
            Error::Carry(protseg_carry::Error::Graph(_))
            | Error::Competitor(protseg_baselines::Error::Graph(_)) => true,
            _ => false,
        }
    }
}

/// A method that segments a sequence frame by frame with stable cluster ids.
pub trait FrameSegmenter {
    /// Segments the next frame, whose [`Geometry`] the caller may share with later stages (the
    /// stick model). On error the segmenter is unchanged as far as the next frame is
    /// concerned: it is seeded from the last good frame.
    fn step(&mut self, frame: &Geometry) -> Result<Segmented, Error>;

    /// What the next frame will start from.
    fn snapshot(&self) -> Snapshot;
}

/// The segmenter of the plan's method, continuing from `snapshot`
/// ([`Snapshot::default`] for a new sequence). Its labels follow the points: the same voxels in
/// another order get the same labels, permuted alike ([`protseg_graph::canonical_order`]).
pub fn segmenter(plan: &Plan, snapshot: Snapshot) -> Box<dyn FrameSegmenter> {
    Box::new(InOrder(segmenter_in_given_order(plan, snapshot)))
}

/// A segmenter that sees every frame in the order of its coordinates
/// ([`protseg_graph::canonical_order`]) and gives the labels back in the caller's order.
struct InOrder(Box<dyn FrameSegmenter>);

impl FrameSegmenter for InOrder {
    fn step(&mut self, frame: &Geometry) -> Result<Segmented, Error> {
        let Some(order) = protseg_graph::canonical_order(frame.points()) else {
            return self.0.step(frame);
        };
        let sorted: Vec<[f64; 3]> = order.iter().map(|&i| frame.points()[i]).collect();
        let mut out = self.0.step(&Geometry::new(&sorted))?;
        out.labels = in_input_order(&order, &out.labels);
        Ok(out)
    }

    fn snapshot(&self) -> Snapshot {
        self.0.snapshot()
    }
}

/// Labels of points taken in `order` (the `k`-th label is that of point `order[k]`), given
/// back in the points' own order.
pub fn in_input_order(order: &[usize], labels: &[i32]) -> Vec<i32> {
    let mut out = vec![-1; order.len()];
    for (&i, &l) in order.iter().zip(labels) {
        out[i] = l;
    }
    out
}

/// The plan's method, taking each frame's points in the order given: for frames already in
/// their canonical order (the frame loop of [`crate::segment`] sorts them itself).
pub(crate) fn segmenter_in_given_order(plan: &Plan, snapshot: Snapshot) -> Box<dyn FrameSegmenter> {
    let config = plan.config();
    let tracker = Tracker::resume(plan.tracker().clone(), snapshot.tracker);
    let dims = config.lle.selection().len();
    match config.method {
        Method::LleKmeans | Method::LleKwise | Method::LleKlines => Box::new(Ours { tracker }),
        Method::LleTransfer => Box::new(LleTransfer {
            tracker,
            carrier: snapshot.carrier,
            persistence: config.persistence,
        }),
        Method::Em | Method::Isomap | Method::Transfer => Box::new(Competing {
            first: tracker,
            method: config.method,
            state: snapshot.competitor,
            dims,
            seed: config.seed,
        }),
    }
}

/// Our method: the tracker.
struct Ours {
    tracker: Tracker,
}

/// Our frame's figures, with `labels` and `events`.
fn ours(r: FrameResult, labels: Vec<i32>, events: Vec<Event>) -> Segmented {
    Segmented {
        labels,
        events,
        tips: r.tips,
        k: r.k,
        components: r.components,
        sampled: r.sampled,
        seconds: Seconds {
            stages: r.timings,
            ..Seconds::default()
        },
        warnings: r.warnings,
    }
}

/// The default: our parts, named by labels carried from the previous frame
/// ([`protseg_carry`]).
struct LleTransfer {
    tracker: Tracker,
    /// Once the first frame is segmented.
    carrier: Option<Carrier>,
    persistence: usize,
}

impl FrameSegmenter for LleTransfer {
    fn step(&mut self, frame: &Geometry) -> Result<Segmented, Error> {
        let r = self.tracker.step_in(frame)?;
        let Some(carrier) = self.carrier.as_mut() else {
            let ids = NextId::after(&r.labels);
            let (carrier, labels) = Carrier::start(frame, r.labels.clone(), ids, self.persistence)?;
            self.carrier = Some(carrier);
            return Ok(ours(r, labels, Vec::new()));
        };
        let clock = Instant::now();
        let (labels, events) = carrier.step(frame, &r.labels, &r.tipped)?;
        let mut out = ours(r, labels, events);
        out.seconds.carry = clock.elapsed().as_secs_f64();
        Ok(out)
    }

    fn snapshot(&self) -> Snapshot {
        Snapshot {
            tracker: self.tracker.state().clone(),
            carrier: self.carrier.clone(),
            competitor: None,
        }
    }
}

impl FrameSegmenter for Ours {
    fn step(&mut self, frame: &Geometry) -> Result<Segmented, Error> {
        let r = self.tracker.step_in(frame)?;
        let (labels, events) = (r.labels.clone(), r.events.clone());
        Ok(ours(r, labels, events))
    }

    fn snapshot(&self) -> Snapshot {
        Snapshot {
            tracker: self.tracker.state().clone(),
            ..Snapshot::default()
        }
    }
}

/// A competing method, started from our segmentation of its first good frame.
struct Competing {
    first: Tracker,
    method: Method,
    state: Option<Competitor>,
    dims: usize,
    seed: u64,
}

impl FrameSegmenter for Competing {
    fn step(&mut self, frame: &Geometry) -> Result<Segmented, Error> {
        let points = frame.points();
        let clock = Instant::now();
        let mut out = Segmented::default();
        out.labels = match self.state.as_mut() {
            Some(Competitor::Em(em)) => {
                let (labels, unsettled) = em.step(points)?;
                out.warnings.extend(unsettled.map(|what| Warning {
                    stage: "em".into(),
                    what,
                    instead: "the last iteration's mixture labels the frame".into(),
                }));
                labels
            }
            Some(Competitor::Isomap(iso)) => iso.step(points)?,
            Some(Competitor::Transfer(t)) => t.step(frame)?,
            None => {
                let r = self.first.step_in(frame)?;
                out.k = r.k;
                out.sampled = r.sampled;
                out.warnings.clone_from(&r.warnings);
                let (state, labels) = self.start(frame, &r)?;
                self.state = Some(state);
                labels
            }
        };
        out.seconds.method = clock.elapsed().as_secs_f64();
        Ok(out)
    }

    fn snapshot(&self) -> Snapshot {
        Snapshot {
            tracker: self.first.state().clone(),
            carrier: None,
            competitor: self.state.clone(),
        }
    }
}

impl Competing {
    /// The competing method started from our segmentation `r` of `points`, and its labels of
    /// that frame.
    fn start(
        &self,
        frame: &Geometry,
        r: &FrameResult,
    ) -> Result<(Competitor, Vec<i32>), protseg_baselines::Error> {
        let points = frame.points();
        match self.method {
            Method::Em => {
                let em = EmTracker::start(points, &r.labels)?;
                let labels = em.labels(points)?;
                Ok((Competitor::Em(em), labels))
            }
            Method::Transfer => {
                let (transfer, labels) = TransferTracker::start(frame, &r.labels)?;
                Ok((Competitor::Transfer(transfer), labels))
            }
            _ => {
                let seeds = r.clusters.iter().map(|c| (c.id, c.seed_point)).collect();
                let mut iso = IsomapTracker::new(seeds, r.k, self.dims, self.seed);
                let labels = iso.step(points)?;
                Ok((Competitor::Isomap(iso), labels))
            }
        }
    }
}
