//! The default method's carrying stage (docs/method.md 4): each frame's labels are the last
//! frame's, carried voxel by voxel onto it, and the parts the embedding finds in it are named
//! by them.
//!
//! Takes, per frame, its [`Geometry`] and the tracker's labels of it (`found`: one cluster per
//! propagated seed, `-1` off the largest component) with the found parts that hold a tip.
//! On the first frame ([`Carrier::start`]) the limbs' clusters give the body's thick core back
//! to the part holding most of it ([`thick`]) and the labels are refitted until they settle.
//! [`Carrier::step`] then, on every later frame, in this order:
//!
//! 1. **carries** the last frame's labels onto the frame ([`rigid`]: every part moved by trimmed
//!    ICP, surface to surface, each half on its own, then each voxel labelled as the nearest
//!    moved voxel; a part whose fit fails, carried along the body instead: [`geodesic`]);
//! 2. **refits** their boundaries ([`refit`]: boundary voxels to the likeliest touching part,
//!    a Gaussian per half of each part, [`refit::SWEEPS`] sweeps);
//! 3. **names** the found parts by the carried labels and decides **births** ([`naming`]: a
//!    found part that no carried id names becomes a new part when it comes off the body's core,
//!    holds a tip, lies mostly outside the thick core ([`thick::off_core`]) and persists; ids
//!    survive contacts; a vanished part's id comes back).
//!
//! Guarantees: every voxel the embedding labels gets a carried id or a new part's; the ids a
//! new part takes come from one allocator ([`protseg_track::NextId`]) and the persistence
//! rule is the tracker's ([`protseg_track::Pending`]); deterministic whatever the thread count;
//! the state ([`Carrier`]) is serialisable, and a failed frame leaves it untouched.
//! Deliberately embeds nothing and reports no contacts (the driver's
//! [`protseg_track::Contacts`] reads the labels of any method).

pub mod geodesic;
pub mod naming;
pub mod refit;
pub mod rigid;
pub mod thick;

pub use naming::Naming;
pub use rigid::RigidCarry;

use protseg_graph::Geometry;
use protseg_track::{Event, NextId};
use serde::{Deserialize, Serialize};

/// What can go wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A fit that cannot be made (mismatched lengths, no labelled voxel).
    #[error("{0}")]
    Fit(String),
    /// A neighbourhood search failed.
    #[error(transparent)]
    Graph(#[from] protseg_graph::Error),
}

/// Which labels a refit moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Settle {
    /// The embedding's labels of a sequence's first frame: refitted until they settle
    /// ([`refit::start_sweeps`]).
    Start,
    /// Labels carried from the previous frame: [`refit::SWEEPS`] sweeps.
    Carried,
}

/// `labels` refitted to the frame's boundaries ([`refit`]).
pub fn refit_in(frame: &Geometry, labels: &mut [i32], settle: Settle) -> Result<(), Error> {
    let spacing = frame.spacing()?;
    let touching = frame.touching()?;
    let sweeps = match settle {
        Settle::Start => refit::start_sweeps(frame.points(), spacing),
        Settle::Carried => refit::SWEEPS,
    };
    refit::refit(frame.points(), touching, spacing, labels, sweeps)?;
    Ok(())
}

/// The first frame's `labels` as carrying starts from them: the body's thick core given back
/// by the limbs' clusters ([`thick`]), then refitted until they settle.
pub fn start_labels(frame: &Geometry, labels: &mut [i32]) -> Result<(), Error> {
    thick::give_core_back(frame, labels)?;
    refit_in(frame, labels, Settle::Start)
}

/// A carrier started on a frame labelled `labels` (already refitted).
pub fn rigid_start(frame: &Geometry, labels: &[i32]) -> Result<RigidCarry, Error> {
    let surface = rigid::on_surface(frame.touching()?);
    RigidCarry::start(frame.points(), labels, &surface)
}

/// The labels `rigid` carries onto the frame, those of the parts its rigid motion lost
/// carried along the body instead ([`geodesic`]), refitted to the frame's boundaries; `rigid`
/// then holds the frame and the rigid labels (to be replaced with [`RigidCarry::relabel`]).
pub fn carry(rigid: &mut RigidCarry, frame: &Geometry) -> Result<Vec<i32>, Error> {
    let spacing = frame.spacing()?;
    let touching = frame.touching()?;
    let surface = rigid::on_surface(touching);
    let before = Geometry::new(rigid.points());
    let labels_before = rigid.labels().to_vec();
    let mut next = rigid.clone();
    let mut labels = next.step(frame.points(), spacing, &surface)?;
    // The parts whose rigid fit failed, but the core (never replaced, and it moves the
    // landmarks).
    let core = geodesic::largest(&labels_before);
    let far: Vec<u32> = next
        .residuals()
        .iter()
        // A residual that is not a number (no pair kept) counts as failed.
        .filter(|(l, r)| (r.is_nan() || *r > geodesic::FAR) && Some(*l) != core)
        .map(|(l, _)| *l)
        .collect();
    let core_motion = next
        .motions()
        .iter()
        .find(|m| Some(m.0) == core)
        .map(|m| m.1);
    if let (false, Some(core_motion)) = (far.is_empty(), core_motion) {
        let from = geodesic::Frame {
            points: before.points(),
            touching: before.touching()?,
        };
        let onto = geodesic::Frame {
            points: frame.points(),
            touching,
        };
        geodesic::rescue(
            &from,
            &labels_before,
            &onto,
            &core_motion,
            &far,
            &mut labels,
        )?;
    }
    refit_in(frame, &mut labels, Settle::Carried)?;
    *rigid = next;
    Ok(labels)
}

/// The default's state between frames: the last frame's voxels and labels with each part's
/// last motion, and the naming's (ids, births pending, parts lost).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Carrier {
    /// The labels carried from frame to frame.
    pub rigid: RigidCarry,
    /// The names of the found parts.
    pub naming: Naming,
}

impl Carrier {
    /// Starts a sequence on its first frame, labelled `found` by the tracker: the labels are
    /// made ready ([`start_labels`]) and returned; new parts take ids from `ids`, and must stay
    /// unnamed for `persistence` consecutive frames.
    pub fn start(
        frame: &Geometry,
        mut found: Vec<i32>,
        ids: NextId,
        persistence: usize,
    ) -> Result<(Carrier, Vec<i32>), Error> {
        start_labels(frame, &mut found)?;
        let rigid = rigid_start(frame, &found)?;
        let naming = Naming::new(ids, persistence);
        Ok((Carrier { rigid, naming }, found))
    }

    /// The frame's labels and its split events: the last frame's labels carried and refitted
    /// onto it, naming the parts `found` in it (of which those in `tipped` hold a tip). On
    /// error the carrier is unchanged.
    pub fn step(
        &mut self,
        frame: &Geometry,
        found: &[i32],
        tipped: &[u32],
    ) -> Result<(Vec<i32>, Vec<Event>), Error> {
        let mut rigid = self.rigid.clone();
        let carried = carry(&mut rigid, frame)?;
        let core = thick::thick_core(frame.points(), frame.touching()?, frame.spacing()?);
        let tipped = thick::off_core(found, tipped, &core);
        let mut naming = self.naming.clone();
        let (labels, events) = naming.name(frame.points(), found, &carried, &tipped);
        rigid.relabel(&labels)?;
        (self.rigid, self.naming) = (rigid, naming);
        Ok((labels, events))
    }
}
