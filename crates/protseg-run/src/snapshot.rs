//! What a run carries between frames and records per frame: each method's state
//! ([`Snapshot`], stored in `progress.json`) and the seconds per stage ([`Seconds`]).

use protseg_baselines::{EmTracker, IsomapTracker, TransferTracker};
use protseg_carry::Carrier;
use protseg_track::{State, Timings};
use serde::{Deserialize, Serialize};

/// Seconds per stage of a frame; a stage a method does not have stays 0.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Seconds {
    /// Reading the frame file.
    pub read: f64,
    /// Our method's stages (sub-sample, choose k, embed, tips, merge and split, cluster).
    #[serde(flatten)]
    pub stages: Timings,
    /// A competing method's whole step (EM, ISOMAP and its k-means, or the transfer).
    pub method: f64,
    /// The default's carrying stage: the last frame's labels carried, refitted and naming
    /// the parts ([`Carrier::step`]).
    #[serde(default, alias = "transfer")]
    pub carry: f64,
    /// Writing the labels.
    pub write: f64,
}

impl Seconds {
    /// The time spent segmenting (without reading, sub-sampling and writing).
    pub fn segmenting(&self) -> f64 {
        let s = self.stages;
        s.choose_k + s.embed + s.tips + s.merge_split + s.cluster + self.method + self.carry
    }
}

/// What a segmenter carries between frames (stored in `progress.json`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Snapshot {
    /// The tracker's state: the live clusters (id and 3-D centroid), the next new id, the
    /// pending merge and split evidence, the least contacts and the branch ends
    /// ([`protseg_track::State`]). For a competing method, that of its first frame.
    pub tracker: State,
    /// The default's carrying stage once its first frame is segmented: the last frame's
    /// voxels, labels, which of them lie on the surface and each part's last rigid motion, and
    /// the naming's ids, pending births and lost parts ([`Carrier`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub carrier: Option<Carrier>,
    /// A competing method's own state once it has started.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub competitor: Option<Competitor>,
}

/// A competing method's state between frames.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Competitor {
    /// Time-consistent EM: ids, weights, means and covariances of the mixture.
    Em(EmTracker),
    /// Time-consistent ISOMAP: the live ids and 3-D centroids, k, the dimension and the seed.
    Isomap(IsomapTracker),
    /// Dense label transfer alone: as the default's carrying stage holds it.
    Transfer(TransferTracker),
}
