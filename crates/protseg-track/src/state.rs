//! State: what the tracker carries from one frame to the next, and nothing else.
//!
//! [`State`] holds the live clusters (id and 3-D centroid), the next new id, the merge and split
//! evidence not yet acted on, the least contact seen between each pair of clusters and where
//! each cluster's branch last ended. It is small (a few numbers per cluster), so memory does not
//! grow with the length of a sequence, and it is public so that a run can be resumed.
//!
//! Deliberately holds no points, embedding or labels of past frames.

use crate::birth::{NextId, Pending};
use crate::{FrameResult, Tracker, distance2};
use protseg_kwise::Branches;
use serde::{Deserialize, Serialize};

/// What the tracker carries between frames: enough to resume a sequence.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct State {
    /// The neighbourhood size, once chosen.
    pub k: Option<usize>,
    /// The live clusters: id and 3-D centroid (seed point).
    pub live: Vec<(u32, [f64; 3])>,
    /// The ids splits take.
    pub next_id: NextId,
    /// Merges seen in the last frames but not yet made: the ids and for how many
    /// consecutive frames.
    pub pending_merges: Pending<Vec<u32>>,
    /// Splits seen but not yet made: the parent id and for how many consecutive frames.
    pub pending_splits: Pending<Vec<u32>>,
    /// For each pair of clusters (ids ascending), the fewest touching voxel pairs seen
    /// between them.
    pub least_contact: Vec<((u32, u32), usize)>,
    /// For each live cluster that has held a tip, the voxel of its last tip: where its
    /// branch ended.
    #[serde(default)]
    pub ends: Vec<(u32, [f64; 3])>,
}

impl Tracker {
    /// Keeps, for each live cluster, the voxel of its tip farthest from its centroid in this
    /// frame, or the end it had when it holds no tip ([`State::ends`]).
    pub(crate) fn record_ends(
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
}
